//! `isac-planner plan SCENARIO --out DIR [--scheme S|all] [--export DIR]
//! [--plots] [--upload URL]`: solve, write the plan(s), and optionally the
//! mission files, the plots and the upload of the mission.

use std::path::Path;

use crate::app::args::{PlanArgs, SchemeArg};
use crate::app::error::AppError;
use crate::app::progress::CliProgress;
use crate::error::Result;
use crate::figures::plan_plots::write_plan_plots;
use crate::mission::{build_mission, export_all, MissionOptions};
use crate::plan::Plan;
use crate::planner;
use crate::scenario::Scenario;
use crate::scheme::Scheme;
use crate::util::create_dir_all;

/// The plans a `--scheme` makes, each with the stem of its file in `--out`:
/// `plan` for one scheme; for `all` the paper's three, `plan-<scheme>`.
fn runs(scheme: SchemeArg) -> Vec<(Scheme, String)> {
    match scheme {
        SchemeArg::All => Scheme::PAPER
            .iter()
            .map(|s| (*s, format!("plan-{s}")))
            .collect(),
        SchemeArg::One(s) => vec![(s, "plan".to_string())],
    }
}

/// Runs `plan`; with `all` the mission (--export, --upload) is the proposed plan's.
pub fn run(a: &PlanArgs, quiet: bool) -> Result<(), AppError> {
    let sc = Scenario::from_path(&a.scenario)?;
    create_dir_all(&a.out)?;
    let mut plans = make_plans(&sc, a, quiet)?;
    let plan = plans.swap_remove(0);
    if let Some(dir) = &a.export {
        create_dir_all(dir)?;
        let m = build_mission(&plan, &MissionOptions::for_autopilot(a.autopilot))?;
        let files = export_all(&m, dir, "plan")?;
        if !quiet {
            for f in files {
                println!("wrote {}", f.display());
            }
        }
    }
    if let Some(url) = &a.upload {
        super::upload::upload_plan(&plan, a.autopilot, url, quiet)?;
    }
    Ok(())
}

/// Plans every run of `--scheme`, writes each plan (and its plots) and, for
/// more than one, the comparison table. A scheme that cannot plan does not
/// cost the others: its error is printed and the first one is returned at
/// the end.
fn make_plans(sc: &Scenario, a: &PlanArgs, quiet: bool) -> Result<Vec<Plan>, AppError> {
    let progress = CliProgress::new(quiet);
    let runs = runs(a.scheme);
    let mut plans = Vec::with_capacity(runs.len());
    let mut failed: Option<AppError> = None;
    for (s, stem) in &runs {
        let plan = match planner::plan(sc, *s, &progress) {
            Ok(p) => p,
            Err(e) if runs.len() > 1 => {
                eprintln!("error: {s}: {e}");
                failed.get_or_insert(e.into());
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        let path = a.out.join(format!("{stem}.json"));
        plan.write(&path)?;
        if !quiet {
            print_summary(&plan);
            println!("wrote {}", path.display());
        }
        if a.plots {
            plot(sc, &plan, &a.out, stem, quiet)?;
        }
        plans.push(plan);
    }
    if plans.len() > 1 && !quiet {
        print_comparison(&plans);
    }
    match failed {
        Some(e) => Err(e),
        None => Ok(plans),
    }
}

/// `--plots`: the plan's trajectory map, speed and propulsion power per slot
/// and transmit power per slot as `DIR/STEM-*.svg` and `.png`.
fn plot(sc: &Scenario, plan: &Plan, dir: &Path, stem: &str, quiet: bool) -> Result<()> {
    let files = write_plan_plots(sc, plan, dir, stem)?;
    if !quiet {
        for f in files {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}

/// The comparison table of `plan --scheme all` (stdout).
pub fn print_comparison(plans: &[Plan]) {
    println!(
        "{:<10} {:>12} {:>14} {:>12} {:>10} {:>9}",
        "scheme", "average W", "propulsion W", "transmit W", "energy J", "solve s"
    );
    for p in plans {
        println!(
            "{:<10} {:>12.4} {:>14.4} {:>12.6} {:>10.1} {:>9.2}",
            p.scheme,
            p.average_power_w,
            p.propulsion_power_w,
            p.transmit_power_w,
            p.energy_j,
            p.solve_seconds
        );
    }
}

/// The short human summary of a plan (stdout).
pub fn print_summary(plan: &Plan) {
    println!(
        "{} plan for {}: average power {:.3} W (propulsion {:.3} W, transmit {:.4} W), energy {:.1} J, solved in {:.2} s",
        plan.scheme, plan.scenario, plan.average_power_w, plan.propulsion_power_w, plan.transmit_power_w, plan.energy_j, plan.solve_seconds
    );
    if let (Some(b), Some(g)) = (plan.lower_bound_w, plan.gap_to_bound) {
        println!("  lower bound {b:.3} W: {:.2} % above it", 100.0 * g);
    }
    for u in &plan.users {
        println!("  user {}: {:.4} bps/Hz", u.name, u.rate_bps_hz);
    }
    for t in &plan.targets {
        println!(
            "  target {}: SNR {:.3} dB, hover slots {:?}",
            t.name, t.snr_db, t.sensing_slots
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_is_the_papers_three_in_their_own_files() {
        let stems: Vec<String> = runs(SchemeArg::All).into_iter().map(|r| r.1).collect();
        assert_eq!(stems, ["plan-proposed", "plan-baseline1", "plan-baseline2"]);
        assert_eq!(
            runs(SchemeArg::One(Scheme::Best)),
            [(Scheme::Best, "plan".to_string())]
        );
    }
}
