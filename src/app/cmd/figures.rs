//! `isac-planner figures SCENARIO --out DIR [--snr-db FROM:TO:STEP]
//! [--schemes S,...]`: makes the plans behind the paper's Fig. 3, in
//! parallel, and hands them to [`crate::figures`].
//!
//! Files in `--out DIR`:
//! - `fig3a-trajectories`, `fig3b-speed`, `fig3c-power-vs-snr`, each `.svg`,
//!   `.png` and `.csv`;
//! - `plan-<scheme>.json` (each scheme at the scenario's own thresholds, for
//!   (a) and (b)), `plan-<reference>-no-targets.json` with its
//!   `scenario-no-targets.toml`;
//! - `sweep/plan-<scheme>-snr<db>.json` for every point of (c), with
//!   `sweep/scenario-snr<db>.toml`, the scenario it was planned for (every
//!   target's `snr_min_db` set to the point), so that
//!   `isac-planner evaluate sweep/plan-proposed-snr4.json sweep/scenario-snr4.toml`
//!   checks the curve point by point.
//!
//! A plan that cannot be made (infeasible, solver failure) is a missing
//! curve or point: noted on stderr (even with `-q`), in the figure's legend
//! and notes, as an empty CSV cell, and its stale plan file, if any, is
//! removed. The command exits 0 when at least one plan was made; when none
//! was, it fails with the first point's error (exit 3 for an infeasible
//! scenario).

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::app::args::{FiguresArgs, SchemeArg};
use crate::app::error::AppError;
use crate::app::progress::SweepProgress;
use crate::error::{Error, Result};
use crate::figures::fig3::{write_fig3, Fig3};
use crate::figures::sweep::PowerSweep;
use crate::figures::{num, Run};
use crate::plan::Plan;
use crate::scenario::Scenario;
use crate::scheme::Scheme;
use crate::util::{create_dir_all, remove_file_if_exists, write_atomic};

/// What one job plans.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Variant {
    /// The scenario as given: (a), (b).
    AsIs,
    /// Without targets: the extra trajectory of (a).
    NoTargets,
    /// Every target's threshold at this many dB: a point of (c).
    Snr(f64),
}

struct Job {
    scheme: Scheme,
    variant: Variant,
    scenario: Scenario,
}

impl Job {
    /// Where its plan goes, relative to the output directory.
    fn plan_file(&self) -> PathBuf {
        let s = self.scheme.name();
        match self.variant {
            Variant::AsIs => PathBuf::from(format!("plan-{s}.json")),
            Variant::NoTargets => PathBuf::from(format!("plan-{s}-no-targets.json")),
            Variant::Snr(db) => Path::new("sweep").join(format!("plan-{s}-snr{}.json", num(db))),
        }
    }

    fn describe(&self) -> String {
        let s = self.scheme.name();
        match self.variant {
            Variant::AsIs => format!("{s} (scenario as given)"),
            Variant::NoTargets => format!("{s} without sensing targets"),
            Variant::Snr(db) => format!("{s} at SNR threshold {} dB", num(db)),
        }
    }
}

/// The jobs of a figures run and the plans they made, in the same order.
struct Sweep {
    jobs: Vec<Job>,
    results: Vec<Result<Plan>>,
    /// The schemes drawn, without repeats.
    schemes: Vec<Scheme>,
    /// The scheme of the "without sensing targets" trajectory.
    reference: Scheme,
    /// The thresholds of (c), dB.
    points: Vec<f64>,
    /// The sweep point that is the scenario as given, if one is.
    as_is_point: Option<usize>,
}

impl Sweep {
    /// The plan of `scheme` for `variant`, or the short reason it has none.
    fn find(&self, scheme: Scheme, variant: Variant) -> Result<&Plan, String> {
        let i = self
            .jobs
            .iter()
            .position(|j| j.scheme == scheme && j.variant == variant)
            .ok_or_else(|| "not planned".to_string())?;
        self.results[i].as_ref().map_err(short_reason)
    }

    /// The variant whose plans (a) and (b) draw.
    fn as_is(&self) -> Variant {
        match self.as_is_point {
            Some(i) => Variant::Snr(self.points[i]),
            None => Variant::AsIs,
        }
    }
}

/// The short reason for a figure's legend; the full error goes to stderr.
fn short_reason(e: &Error) -> String {
    match e {
        Error::Infeasible(_) => "infeasible".into(),
        Error::NotFound(_) | Error::NoPlanFound { .. } => "no plan found".into(),
        Error::Solver(_) => "solver failed".into(),
        other => {
            let s = other.to_string();
            let first: String = s.chars().take(60).collect();
            if first.len() < s.len() {
                format!("{first}…")
            } else {
                first
            }
        }
    }
}

fn write_scenario(path: &Path, sc: &Scenario) -> Result<(), AppError> {
    let text = toml::to_string(sc)
        .map_err(|e| AppError::internal(format!("writing {}: {e}", path.display())))?;
    Ok(write_atomic(path, text.as_bytes())?)
}

/// `--schemes` without repeats (default [`Scheme::PAPER`]); `all` is not one.
fn scheme_list(schemes: &[SchemeArg]) -> Result<Vec<Scheme>, AppError> {
    let mut list: Vec<Scheme> = Vec::new();
    for s in schemes {
        match *s {
            SchemeArg::All => {
                return Err(AppError::bad_input(
                    "--schemes takes proposed, baseline1, baseline2 or heuristic, not all",
                ))
            }
            SchemeArg::One(s) if !list.contains(&s) => list.push(s),
            SchemeArg::One(_) => {}
        }
    }
    if list.is_empty() {
        list = Scheme::PAPER.to_vec();
    }
    Ok(list)
}

/// Runs `figures`: the paper's Fig. 3 (a)–(c) for `--schemes`. The "without
/// sensing targets" trajectory of (a) is planned with `proposed` when it is
/// among them, else with the first.
pub fn run(a: &FiguresArgs, quiet: bool) -> Result<(), AppError> {
    let sc = Scenario::from_path(&a.scenario)?;
    let schemes = scheme_list(&a.schemes)?;
    let out = &a.out;
    let reference = if schemes.contains(&Scheme::Proposed) {
        Scheme::Proposed
    } else {
        schemes[0]
    };
    let points = a.snr_db.points();
    // The scenario as given is one of the sweep's points when all its
    // targets already have that threshold: (a) and (b) reuse that plan.
    let as_is_point = points
        .iter()
        .position(|&db| sc.with_snr_threshold_db(db) == sc);
    let jobs = jobs(&sc, &schemes, reference, &points, as_is_point.is_none());
    write_scenarios(&sc, out, &points)?;
    let results = plan_all(&jobs, quiet);
    let sweep = Sweep {
        jobs,
        results,
        schemes,
        reference,
        points,
        as_is_point,
    };
    let made = write_plans(&sweep, out)?;
    if made == 0 {
        // Nothing to draw: the first job's error, with its own exit code.
        return Err(sweep
            .results
            .into_iter()
            .find_map(Result::err)
            .unwrap_or_else(|| Error::Internal("no plan to draw".into()))
            .into());
    }
    let files = draw(&sc, &sweep, out)?;
    if !quiet {
        for f in files {
            println!("wrote {}", f.display());
        }
        println!(
            "{made} of {} plans made (plans in {} and {})",
            sweep.jobs.len(),
            out.display(),
            out.join("sweep").display()
        );
    }
    Ok(())
}

/// Every plan to make: the scenario as given (unless a sweep point is it),
/// the reference without targets, and every scheme at every point.
fn jobs(
    sc: &Scenario,
    schemes: &[Scheme],
    reference: Scheme,
    points: &[f64],
    as_is: bool,
) -> Vec<Job> {
    let mut jobs = Vec::new();
    if as_is {
        jobs.extend(schemes.iter().map(|&scheme| Job {
            scheme,
            variant: Variant::AsIs,
            scenario: sc.clone(),
        }));
    }
    jobs.push(Job {
        scheme: reference,
        variant: Variant::NoTargets,
        scenario: sc.without_targets(),
    });
    for &db in points {
        let point = sc.with_snr_threshold_db(db);
        jobs.extend(schemes.iter().map(|&scheme| Job {
            scheme,
            variant: Variant::Snr(db),
            scenario: point.clone(),
        }));
    }
    jobs
}

/// The scenarios the plans were made for, beside them.
fn write_scenarios(sc: &Scenario, out: &Path, points: &[f64]) -> Result<(), AppError> {
    create_dir_all(&out.join("sweep"))?;
    write_scenario(&out.join("scenario-no-targets.toml"), &sc.without_targets())?;
    for &db in points {
        write_scenario(
            &out.join("sweep")
                .join(format!("scenario-snr{}.toml", num(db))),
            &sc.with_snr_threshold_db(db),
        )?;
    }
    Ok(())
}

/// Plans every job on the rayon pool, with a bar of plans made.
fn plan_all(jobs: &[Job], quiet: bool) -> Vec<Result<Plan>> {
    let progress = SweepProgress::new(jobs.len(), quiet);
    let results = jobs
        .par_iter()
        .map(|job| {
            let r = crate::planner::plan(&job.scenario, job.scheme, &progress);
            progress.job_done();
            r
        })
        .collect();
    progress.finish();
    results
}

/// Writes every plan made, removes the stale file of every plan not made
/// (with a note on stderr); returns how many were made.
fn write_plans(sweep: &Sweep, out: &Path) -> Result<usize, AppError> {
    let mut made = 0;
    for (job, r) in sweep.jobs.iter().zip(&sweep.results) {
        let path = out.join(job.plan_file());
        match r {
            Ok(plan) => {
                plan.write(&path)?;
                made += 1;
            }
            Err(e) => {
                remove_file_if_exists(&path)?;
                eprintln!("note: {}: no plan, drawn as missing: {e}", job.describe());
            }
        }
    }
    Ok(made)
}

/// Draws Fig. 3 (a)–(c); when a sweep point is the scenario as given, its
/// plans are also written under the names of (a) and (b).
fn draw(sc: &Scenario, sweep: &Sweep, out: &Path) -> Result<Vec<PathBuf>, AppError> {
    let runs: Vec<Run> = sweep
        .schemes
        .iter()
        .map(|&s| Run {
            label: s.name().into(),
            plan: sweep.find(s, sweep.as_is()),
        })
        .collect();
    if sweep.as_is_point.is_some() {
        for (s, run) in sweep.schemes.iter().zip(&runs) {
            let path = out.join(format!("plan-{}.json", s.name()));
            match run.plan {
                Ok(p) => p.write(&path)?,
                Err(_) => remove_file_if_exists(&path)?,
            }
        }
    }
    let power = PowerSweep {
        snr_db: sweep.points.clone(),
        schemes: sweep.schemes.iter().map(|s| s.name().to_string()).collect(),
        average_power_w: sweep
            .schemes
            .iter()
            .map(|&s| {
                sweep
                    .points
                    .iter()
                    .map(|&db| sweep.find(s, Variant::Snr(db)).map(|p| p.average_power_w))
                    .collect()
            })
            .collect(),
    };
    let fig = Fig3 {
        scenario: sc,
        runs,
        no_targets: Run {
            label: format!("{} without sensing targets", sweep.reference.name()),
            plan: sweep.find(sweep.reference, Variant::NoTargets),
        },
        sweep: &power,
    };
    Ok(write_fig3(out, &fig)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemes_without_repeats_and_not_all() {
        let one = |s| SchemeArg::One(s);
        assert_eq!(
            scheme_list(&[one(Scheme::Heuristic), one(Scheme::Heuristic)]).unwrap(),
            [Scheme::Heuristic]
        );
        assert_eq!(scheme_list(&[]).unwrap(), Scheme::PAPER);
        let e = scheme_list(&[one(Scheme::Proposed), SchemeArg::All]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().ends_with("not all"), "{e}");
    }

    #[test]
    fn short_reasons_name_the_outcome() {
        assert_eq!(short_reason(&Error::Infeasible("t1".into())), "infeasible");
        assert_eq!(
            short_reason(&Error::Solver(crate::error::SolverFailure::DataRejected {
                reason: "x".into()
            })),
            "solver failed"
        );
        let long = Error::Internal("x".repeat(100));
        assert!(short_reason(&long).ends_with('…'));
    }
}
