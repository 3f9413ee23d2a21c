//! P4's trust-region SCA loop: solve the convex problem around the current
//! plan, judge the candidate by the exact evaluator, accept it only if it
//! is feasible and not worse; grow the trust region after an accepted step,
//! halve it after a rejected one, stop when the model predicts (next to) no gain.
//! Then, on a free trajectory, one lengthening step
//! ([`lengthen`](crate::optimize::p4::lengthen)) and, if it is taken, the
//! SCA again from there.

use std::time::Instant;

use crate::decision::{finish_plan, Decision};
use crate::error::Result;
use crate::model::power::propulsion_power;
use crate::observe::checkpoint;
use crate::observe::{Event, Observer};
use crate::optimize::geometry::vec2;
use crate::optimize::p4::build::{build_p4, decision_of, surrogate_propulsion_w};
use crate::optimize::p4::lengthen::lengthened;
use crate::optimize::p4::options::P4Options;
use crate::optimize::p4::outcome::{P4Result, P4Step, StepKind, StepOutcome};
use crate::optimize::termination::Termination;
use crate::scenario::Scenario;

/// The shares of the V* cruise's extra length that lengthening tries, in
/// order, until the exact evaluator takes one.
const LENGTHEN_SHARES: [f64; 2] = [1.0, 0.5];

/// A step whose predicted gain is at most this share of `rel_tol` (relative)
/// finds the model stationary: a smaller trust region cannot gain either.
/// (Small gains can still add up over shrinking radii, so only a model
/// that predicts next to nothing ends the loop.)
const STATIONARY: f64 = 1e-3;

/// Solves P4 by trust-region SCA from `d`, whose exact objective is `obj`.
/// Reports every step as [`Event::P4Step`] and stops with the cancelled
/// solve's error when `observer` asks (checked before every step).
pub fn solve_p4(
    sc: &Scenario,
    d: &Decision,
    obj: f64,
    opts: &P4Options,
    observer: &dyn Observer,
) -> Result<P4Result> {
    let mut run = Sca {
        sc,
        opts,
        observer,
        cur: d.clone(),
        cur_obj: obj,
        steps: Vec::new(),
    };
    let mut termination = run.trust_region()?;
    if opts.path.is_none() {
        for share in LENGTHEN_SHARES {
            if run.steps.len() >= opts.max_steps {
                break;
            }
            let min_gain = opts.rel_tol * run.cur_obj;
            let Some(seed) = lengthened(sc, &run.cur, share, min_gain) else {
                break;
            };
            checkpoint(observer)?;
            if run
                .step(&seed, opts.trust_radius_m, StepKind::Lengthening)
                .0
            {
                termination = run.trust_region()?;
                break;
            }
        }
    }
    Ok(P4Result {
        decision: run.cur,
        objective_w: run.cur_obj,
        steps: run.steps,
        termination,
    })
}

/// The state of one P4 solve: the current plan and the steps so far.
struct Sca<'a> {
    sc: &'a Scenario,
    opts: &'a P4Options,
    observer: &'a dyn Observer,
    cur: Decision,
    cur_obj: f64,
    steps: Vec<P4Step>,
}

impl Sca<'_> {
    /// Trust-region steps around the current plan until the gain (taken
    /// or predicted) is at most `rel_tol`, the radius falls below its
    /// smallest or the step budget is spent.
    fn trust_region(&mut self) -> Result<Termination> {
        let opts = self.opts;
        let mut rho = opts.trust_radius_m;
        loop {
            if self.steps.len() >= opts.max_steps {
                return Ok(Termination::RoundLimit);
            }
            if rho < opts.min_radius_m {
                return Ok(Termination::Stalled);
            }
            checkpoint(self.observer)?;
            let around = self.cur.clone();
            let (accepted, predicted) = self.step(&around, rho, StepKind::TrustRegion);
            let tol = opts.rel_tol * self.cur_obj;
            let gain = self.steps.last().and_then(|s| match s.outcome {
                StepOutcome::Accepted { gain_w, .. } => Some(gain_w),
                _ => None,
            });
            if gain.is_some_and(|g| g <= tol) || predicted.is_some_and(|p| p <= STATIONARY * tol) {
                return Ok(Termination::Converged);
            }
            rho = if accepted {
                (rho * 1.5).min(4.0 * opts.trust_radius_m)
            } else {
                rho * 0.5
            };
        }
    }

    /// One step solved around `around` with trust radius ρ, judged against
    /// the current plan and taken if accepted; reported to the observer.
    /// Returns whether it was taken and the model's predicted gain.
    fn step(&mut self, around: &Decision, rho: f64, kind: StepKind) -> (bool, Option<f64>) {
        let t0 = Instant::now();
        let (candidate, outcome, predicted, solver_seconds) =
            trial(self.sc, around, self.cur_obj, rho, self.opts);
        let step = P4Step {
            kind,
            outcome,
            predicted_gain_w: predicted,
            trust_radius_m: rho,
            seconds: t0.elapsed().as_secs_f64(),
            solver_seconds,
        };
        self.observer.observe(&Event::P4Step {
            step: self.steps.len() + 1,
            trust_radius_m: rho,
            objective_w: step.objective_w(),
            accepted: step.accepted(),
        });
        let taken = match (&step.outcome, candidate) {
            (StepOutcome::Accepted { objective_w, .. }, Some(cand)) => {
                self.cur = cand;
                self.cur_obj = *objective_w;
                true
            }
            _ => false,
        };
        self.steps.push(step);
        (taken, predicted)
    }
}

/// The exact average propulsion power of `d`'s velocities, W.
fn propulsion_w(sc: &Scenario, d: &Decision) -> f64 {
    let total: f64 = d
        .velocities
        .iter()
        .map(|v| propulsion_power(&sc.uav.rotor, vec2(*v).norm()))
        .sum();
    total / d.velocities.len().max(1) as f64
}

/// One trust-region step around `around` judged against the current plan's
/// exact objective `cur_obj`: the candidate (when accepted), the step's
/// outcome, the predicted gain (the exact propulsion of `around` minus the
/// surrogate's at the solution) and Clarabel's time.
fn trial(
    sc: &Scenario,
    around: &Decision,
    cur_obj: f64,
    rho: f64,
    opts: &P4Options,
) -> (Option<Decision>, StepOutcome, Option<f64>, f64) {
    let (prob, vars) = build_p4(sc, around, rho, opts.path.as_deref());
    let sol = match prob.solve("P4", &opts.settings) {
        Ok(sol) => sol,
        Err(failure) => {
            let failure = std::sync::Arc::new(failure);
            return (None, StepOutcome::SolverFailed { failure }, None, 0.0);
        }
    };
    let solver_seconds = sol.seconds + sol.failed_seconds;
    let predicted = propulsion_w(sc, around) - surrogate_propulsion_w(sc, &vars, &sol.x);
    let cand = decision_of(sc, around, &vars, &sol.x);
    let outcome = match finish_plan(sc, "p4", &cand) {
        Err(e) => StepOutcome::EvaluationFailed {
            message: e.to_string(),
        },
        // Feasible: no violation.
        Ok((plan, ev)) => match ev.violations.first() {
            Some(v) => StepOutcome::Infeasible {
                violation: v.clone(),
            },
            None if plan.average_power_w <= cur_obj => StepOutcome::Accepted {
                objective_w: plan.average_power_w,
                gain_w: cur_obj - plan.average_power_w,
            },
            None => StepOutcome::Worse {
                objective_w: plan.average_power_w,
            },
        },
    };
    let cand = outcome.accepted().then_some(cand);
    (cand, outcome, Some(predicted), solver_seconds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::Silent;
    use crate::optimize::heuristic::{heuristic_decision, Via};

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn p4_leaves_paper_fig3s_straight_legs_by_lengthening() {
        // paper-fig3's heuristic: straight legs between the start, one hover
        // slot above each target and the end, cruising at 9.4–10.1 m/s
        // (483 m in 51 moving slots), P(V) lowest at 10.21 m/s. The
        // trust-region steps can only move the hover slots within D = 5 m
        // (legs a few metres longer); the lengthening step bends the legs
        // (≈510 m at ≈10.2 m/s) and is taken: issue 15 measured a feasible
        // plan 0.21 W below the straight one.
        let sc = fig3();
        let d = heuristic_decision(&sc, Via::Targets).expect("heuristic");
        let (plan, ev) = finish_plan(&sc, "t", &d).expect("evaluates");
        assert!(ev.feasible());
        let r = solve_p4(
            &sc,
            &d,
            plan.average_power_w,
            &P4Options::default(),
            &Silent,
        )
        .expect("P4");
        let lengthened = r
            .steps
            .iter()
            .any(|s| s.kind == StepKind::Lengthening && s.accepted());
        assert!(lengthened, "{:?}", r.steps);
        assert!(
            r.objective_w < plan.average_power_w - 0.15,
            "{} from {}",
            r.objective_w,
            plan.average_power_w
        );
        let path: f64 = r.decision.velocities.iter().map(|v| vec2(*v).norm()).sum();
        assert!(path > 500.0, "{path} m");
        let (p, ev) = finish_plan(&sc, "t", &r.decision).expect("evaluates");
        assert!(ev.feasible() && (p.average_power_w - r.objective_w).abs() < 1e-9);
    }
}
