//! `isac-planner evaluate PLAN SCENARIO`: recompute every figure and
//! constraint of a plan; exit 0 only when it is feasible and its stated
//! figures match.

use crate::app::args::EvaluateArgs;
use crate::app::error::AppError;
use crate::evaluate::{evaluate, Evaluation};
use crate::plan::Plan;
use crate::scenario::Scenario;

/// Evaluates the plan against its scenario and prints the figures, the
/// violated constraints and the mismatched figures.
pub fn run(a: &EvaluateArgs) -> Result<(), AppError> {
    let sc = Scenario::from_path(&a.scenario)?;
    let plan = Plan::from_path(&a.plan)?;
    let ev = evaluate(&plan, &sc)?;
    print_evaluation(&plan, &ev);
    if ev.accepted() {
        Ok(())
    } else {
        Err(AppError::PlanRejected(format!(
            "{}: {} violated constraint(s), {} mismatched figure(s)",
            a.plan.display(),
            ev.violations.len(),
            ev.mismatches.len()
        )))
    }
}

fn print_evaluation(plan: &Plan, ev: &Evaluation) {
    let f = &ev.figures;
    println!(
        "{} plan for {}: average power {:.6} W (propulsion {:.6} W, transmit {:.6} W), energy {:.3} J",
        plan.scheme, plan.scenario, f.average_power_w, f.propulsion_power_w, f.transmit_power_w, f.energy_j
    );
    println!(
        "  lower bound {:.6} W: {:.4} % above it",
        f.lower_bound_w,
        100.0 * f.gap_to_bound
    );
    for (u, r) in plan.users.iter().zip(&f.rates_bps_hz) {
        println!("  user {}: {:.6} bps/Hz", u.name, r);
    }
    for (e, t) in plan.targets.iter().enumerate() {
        if e < f.snr.len() {
            println!(
                "  target {}: SNR {:.4} dB in slots {:?}",
                t.name,
                f.snr_db(e),
                f.sensing_slots[e]
            );
        }
    }
    if ev.violations.is_empty() {
        println!("feasible: every constraint holds (1e-6 relative)");
    } else {
        println!("NOT feasible:");
        for v in &ev.violations {
            println!("  {v}");
        }
    }
    if ev.mismatches.is_empty() {
        println!("stated figures match the recomputed ones");
    } else {
        println!("stated figures that do not match:");
        for m in &ev.mismatches {
            println!("  {m}");
        }
    }
}
