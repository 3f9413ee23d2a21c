//! `isac-planner figures` and `plan ... --plots` (shared/spec/cli.md): makes
//! the plans behind the paper's Fig. 3, in parallel, and hands them to
//! [`crate::figures`]. An orchestrator like [`crate::cli`].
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
//! A plan that cannot be made (infeasible, solver failure, scheme not
//! available) is a missing curve or point: noted on stderr (even with `-q`),
//! in the figure's legend and notes, as an empty CSV cell, and its stale
//! plan file, if any, is removed. The command exits 0 when at least one plan
//! was made; when none was, it fails with the first point's error (exit 2 for
//! a scheme not available, 3 for an infeasible scenario).

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::cli::{plan_scheme, Scheme};
use crate::error::{Error, Result};
use crate::figures::fig3::{write_fig3, Fig3};
use crate::figures::plan_plots::write_plan_plots;
use crate::figures::sweep::{PowerSweep, SnrSweep};
use crate::figures::{num, Run};
use crate::plan::Plan;
use crate::scenario::Scenario;
use crate::util::write_atomic;

/// The schemes of the paper's Fig. 3, the default of `--schemes`.
pub const PAPER_SCHEMES: [Scheme; 3] = [Scheme::Proposed, Scheme::Baseline1, Scheme::Baseline2];

/// The name a scheme has on the command line and in plan.json.
pub fn scheme_name(s: Scheme) -> &'static str {
    match s {
        Scheme::Proposed => "proposed",
        Scheme::Baseline1 => "baseline1",
        Scheme::Baseline2 => "baseline2",
        Scheme::Heuristic => "heuristic",
        Scheme::All => "all",
        Scheme::Best => "best",
    }
}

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
        let s = scheme_name(self.scheme);
        match self.variant {
            Variant::AsIs => PathBuf::from(format!("plan-{s}.json")),
            Variant::NoTargets => PathBuf::from(format!("plan-{s}-no-targets.json")),
            Variant::Snr(db) => Path::new("sweep").join(format!("plan-{s}-snr{}.json", num(db))),
        }
    }

    fn describe(&self) -> String {
        let s = scheme_name(self.scheme);
        match self.variant {
            Variant::AsIs => format!("{s} (scenario as given)"),
            Variant::NoTargets => format!("{s} without sensing targets"),
            Variant::Snr(db) => format!("{s} at SNR threshold {} dB", num(db)),
        }
    }
}

/// The short reason for a figure's legend; the full error goes to stderr.
fn short_reason(e: &Error) -> String {
    match e {
        Error::Infeasible(_) => "infeasible".into(),
        Error::BadInput(m) if m.contains("not available") => "not available in this build".into(),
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

fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.to_path_buf(),
        source: e,
    })
}

fn write_scenario(path: &Path, sc: &Scenario) -> Result<()> {
    let text = toml::to_string(sc)
        .map_err(|e| Error::Internal(format!("writing {}: {e}", path.display())))?;
    write_atomic(path, text.as_bytes())
}

/// Removes a plan file left by an earlier run for a point that now has none.
fn remove_stale(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Io {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// `isac-planner figures SCENARIO --out DIR [--snr-db FROM:TO:STEP]
/// [--schemes S,...]`: the paper's Fig. 3 (a)–(c) for `schemes` (default
/// [`PAPER_SCHEMES`]). The "without sensing targets" trajectory of (a) is
/// planned with `proposed` when it is among `schemes`, else with the first.
pub fn figures(
    scenario: &Path,
    out: &Path,
    snr: &SnrSweep,
    schemes: &[Scheme],
    quiet: bool,
) -> Result<()> {
    let sc = Scenario::from_path(scenario)?;
    let mut list: Vec<Scheme> = Vec::new();
    for &s in schemes {
        if s == Scheme::All {
            return Err(Error::BadInput(
                "--schemes takes proposed, baseline1, baseline2 or heuristic, not all".into(),
            ));
        }
        if !list.contains(&s) {
            list.push(s);
        }
    }
    if list.is_empty() {
        list = PAPER_SCHEMES.to_vec();
    }
    let reference = if list.contains(&Scheme::Proposed) {
        Scheme::Proposed
    } else {
        list[0]
    };
    let points = snr.points();
    // The scenario as given is one of the sweep's points when all its
    // targets already have that threshold: (a) and (b) reuse that plan.
    let as_is_point = points
        .iter()
        .position(|&db| sc.with_snr_threshold_db(db) == sc);

    let mut jobs = Vec::new();
    if as_is_point.is_none() {
        jobs.extend(list.iter().map(|&scheme| Job {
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
    for &db in &points {
        let point = sc.with_snr_threshold_db(db);
        jobs.extend(list.iter().map(|&scheme| Job {
            scheme,
            variant: Variant::Snr(db),
            scenario: point.clone(),
        }));
    }

    create_dir(&out.join("sweep"))?;
    write_scenario(&out.join("scenario-no-targets.toml"), &sc.without_targets())?;
    for &db in &points {
        write_scenario(
            &out.join("sweep")
                .join(format!("scenario-snr{}.toml", num(db))),
            &sc.with_snr_threshold_db(db),
        )?;
    }

    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(jobs.len() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("planning {bar:30} {pos}/{len} plans [{elapsed}] {msg}")
        {
            bar.set_style(style);
        }
        bar
    };
    let results: Vec<Result<Plan>> = jobs
        .par_iter()
        .map(|job| {
            let r = plan_scheme(&job.scenario, job.scheme);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();

    let mut made = 0;
    for (job, r) in jobs.iter().zip(&results) {
        let path = out.join(job.plan_file());
        match r {
            Ok(plan) => {
                plan.write(&path)?;
                made += 1;
            }
            Err(e) => {
                remove_stale(&path)?;
                eprintln!("note: {}: no plan, drawn as missing: {e}", job.describe());
            }
        }
    }
    if made == 0 {
        // Nothing to draw: the first job's error, with its own exit code.
        return Err(results
            .into_iter()
            .find_map(Result::err)
            .unwrap_or_else(|| Error::Internal("no plan to draw".into())));
    }

    let find = |scheme: Scheme, variant: Variant| -> Result<&Plan, String> {
        let i = jobs
            .iter()
            .position(|j| j.scheme == scheme && j.variant == variant)
            .ok_or_else(|| "not planned".to_string())?;
        results[i].as_ref().map_err(short_reason)
    };
    let as_is = match as_is_point {
        Some(i) => Variant::Snr(points[i]),
        None => Variant::AsIs,
    };
    let runs: Vec<Run> = list
        .iter()
        .map(|&s| Run {
            label: scheme_name(s).into(),
            plan: find(s, as_is),
        })
        .collect();
    if as_is_point.is_some() {
        // (a) and (b)'s plans under their own names too.
        for (s, run) in list.iter().zip(&runs) {
            let path = out.join(format!("plan-{}.json", scheme_name(*s)));
            match run.plan {
                Ok(p) => p.write(&path)?,
                Err(_) => remove_stale(&path)?,
            }
        }
    }
    let sweep = PowerSweep {
        snr_db: points.clone(),
        schemes: list.iter().map(|&s| scheme_name(s).to_string()).collect(),
        average_power_w: list
            .iter()
            .map(|&s| {
                points
                    .iter()
                    .map(|&db| find(s, Variant::Snr(db)).map(|p| p.average_power_w))
                    .collect()
            })
            .collect(),
    };
    let fig = Fig3 {
        scenario: &sc,
        runs,
        no_targets: Run {
            label: format!("{} without sensing targets", scheme_name(reference)),
            plan: find(reference, Variant::NoTargets),
        },
        sweep: &sweep,
    };
    let files = write_fig3(out, &fig)?;
    if !quiet {
        for f in files {
            println!("wrote {}", f.display());
        }
        println!(
            "{made} of {} plans made (plans in {} and {})",
            jobs.len(),
            out.display(),
            out.join("sweep").display()
        );
    }
    Ok(())
}

/// `plan ... --plots`: the plan's trajectory map, speed and propulsion power
/// per slot and transmit power per slot as `DIR/STEM-*.svg` and `.png`.
pub fn plan_plots(sc: &Scenario, plan: &Plan, dir: &Path, stem: &str, quiet: bool) -> Result<()> {
    let files = write_plan_plots(sc, plan, dir, stem)?;
    if !quiet {
        for f in files {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}
