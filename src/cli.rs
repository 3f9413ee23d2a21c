//! The command line (`shared/spec/cli.md`): argument types and the commands,
//! each a thin call into the library.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use crate::error::{Error, Result};
use crate::evaluate::{evaluate, Evaluation};
use crate::link::LinkAddress;
use crate::mission::{
    build_mission, export, export_all, load_mission, Autopilot, ExportFormat, Finish,
    MissionOptions,
};
use crate::observe::{Event, FnObserver, InitialKind, Phase, Recovery};
use crate::plan::Plan;
use crate::planner;
use crate::scenario::Scenario;

/// Energy-aware trajectory and beamforming planner for UAV-enabled ISAC.
#[derive(Debug, Parser)]
#[command(name = "isac-planner", version, about)]
pub struct Cli {
    /// Silence progress output (errors are still printed).
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// More detail on stderr (-v debug, -vv trace). RUST_LOG overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

/// Which planner to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Scheme {
    /// The paper's Algorithm 1: P2 and P4 alternated from the better initial point.
    Proposed,
    /// Baseline 1 of Section IV: fixed shortest path via users and targets, P2 beams.
    Baseline1,
    /// Baseline 2 of Section IV: v_max arcs, zero-forcing beams, dedicated sensing beam.
    Baseline2,
    /// The feasible heuristic plan: shortest path via the targets, hover, cruise.
    Heuristic,
    /// proposed, baseline1 and baseline2 with a comparison table.
    All,
    /// Algorithm 1 after an outer search over target order, hover slot counts
    /// and hover timing; never worse than proposed.
    Best,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a scenario and print a one-paragraph summary.
    Check {
        /// The scenario file (TOML, shared/spec/scenario-format.md).
        scenario: PathBuf,
    },
    /// Solve a scenario and write DIR/plan.json.
    Plan {
        /// The scenario file.
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Which planner to run.
        #[arg(long, value_enum, default_value = "proposed")]
        scheme: Scheme,
        /// Also write the mission files (plan.plan, plan.waypoints,
        /// plan.mission.json) into this directory.
        #[arg(long)]
        export: Option<PathBuf>,
        /// Autopilot flavour of the --export files (and of --upload).
        #[arg(long, value_enum, default_value = "ardupilot")]
        autopilot: Autopilot,
        /// Also draw the plan into --out: plan-trajectory, plan-speed-power
        /// and plan-transmit-power, each .svg and .png.
        #[arg(long)]
        plots: bool,
        /// Upload and verify the plan's mission to the vehicle at this MAVLink URL
        /// (default link settings; use `upload` for signing and timings).
        #[arg(long, value_name = "URL", value_parser = clap::value_parser!(LinkAddress))]
        upload: Option<LinkAddress>,
    },
    /// Write a plan's mission as a QGroundControl .plan, a QGC WPL 110 file,
    /// or the MISSION_ITEM_INT items as JSON.
    Export {
        /// The plan (plan.json).
        plan: PathBuf,
        /// Output format.
        #[arg(long, value_enum)]
        format: ExportFormat,
        /// Autopilot flavour: ArduPilot puts home at item 0, PX4 has none.
        #[arg(long, value_enum)]
        autopilot: Autopilot,
        /// Output file (written atomically).
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// What the vehicle does after the last waypoint.
        #[arg(long, value_enum, default_value = "hold")]
        finish: Finish,
        /// Merge consecutive slots whose velocities differ by less than this (m/s).
        #[arg(long, value_name = "M/S")]
        merge_tolerance: Option<f64>,
    },
    /// Recompute every figure and constraint of a plan; exit 0 only when it is
    /// feasible and its stated figures match.
    Evaluate {
        /// The plan (plan.json).
        plan: PathBuf,
        /// The scenario it was made for.
        scenario: PathBuf,
    },
    /// The paper's Figure 3 (a)–(c) as SVG + PNG + CSV: trajectories, speed
    /// versus time, average power versus the sensing SNR threshold.
    Figures {
        /// The scenario file.
        scenario: PathBuf,
        /// Output directory (created if missing); the sweep's plans go to DIR/sweep/.
        #[arg(long)]
        out: PathBuf,
        /// Sweep of (c) in dB, both ends included: every target's snr_min_db
        /// is set to each value in turn.
        #[arg(
            long,
            value_name = "FROM:TO:STEP",
            default_value = "0:12:2",
            allow_hyphen_values = true
        )]
        snr_db: crate::figures::sweep::SnrSweep,
        /// Schemes to draw, comma-separated (proposed, baseline1, baseline2,
        /// heuristic); default the paper's three.
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "proposed,baseline1,baseline2"
        )]
        schemes: Vec<Scheme>,
    },
    /// Upload a plan's (or an isac-mission/1 file's) mission over MAVLink and
    /// verify it by reading it back.
    Upload {
        /// plan.json or an isac-mission/1 JSON file (`export --format json`).
        plan: PathBuf,
        /// Mission flavour (default: the mission file's, else the vehicle's).
        #[arg(long, value_enum)]
        autopilot: Option<Autopilot>,
        /// What the vehicle does after the last waypoint (plans only).
        #[arg(long, value_enum, default_value = "hold")]
        finish: Finish,
        /// Do not read the mission back to compare it.
        #[arg(long)]
        no_verify: bool,
        #[command(flatten)]
        link: crate::cmd_link::LinkOpts,
    },
    /// Read the vehicle's mission and write it as isac-mission/1 JSON.
    Download {
        /// Output file (written atomically).
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// Mission flavour (default: the vehicle's heartbeat).
        #[arg(long, value_enum)]
        autopilot: Option<Autopilot>,
        #[command(flatten)]
        link: crate::cmd_link::LinkOpts,
    },
    /// Clear the vehicle's mission.
    Clear {
        #[command(flatten)]
        link: crate::cmd_link::LinkOpts,
    },
    /// Upload and verify a plan, arm, start the mission, record the flight to a
    /// CSV track and report it against the plan (exit 6 if a target got less
    /// sensing time than planned).
    Fly(crate::cmd_fly::FlyArgs),
}

/// Runs one command.
pub fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Check { scenario } => check(scenario),
        Command::Plan {
            scenario,
            out,
            scheme,
            export,
            autopilot,
            plots,
            upload,
        } => plan(
            scenario,
            out,
            *scheme,
            export.as_deref(),
            *autopilot,
            *plots,
            upload.as_ref(),
            cli.quiet,
        ),
        Command::Export {
            plan,
            format,
            autopilot,
            out,
            finish,
            merge_tolerance,
        } => export_cmd(
            plan,
            *format,
            *autopilot,
            out,
            *finish,
            *merge_tolerance,
            cli.quiet,
        ),
        Command::Evaluate { plan, scenario } => evaluate_cmd(plan, scenario),
        Command::Figures {
            scenario,
            out,
            snr_db,
            schemes,
        } => crate::cmd_figures::figures(scenario, out, snr_db, schemes, cli.quiet),
        Command::Upload {
            plan,
            autopilot,
            finish,
            no_verify,
            link,
        } => crate::cmd_link::upload_cmd(plan, *autopilot, *finish, *no_verify, link, cli.quiet),
        Command::Download {
            out,
            autopilot,
            link,
        } => crate::cmd_link::download_cmd(out, *autopilot, link, cli.quiet),
        Command::Clear { link } => crate::cmd_link::clear_cmd(link, cli.quiet),
        Command::Fly(args) => crate::cmd_fly::fly_cmd(args, cli.quiet),
    }
}

fn check(path: &Path) -> Result<()> {
    let sc = Scenario::from_path(path)?;
    let m = &sc.mission;
    println!(
        "{}: mission \"{}\", T = {} s in N = {} slots of {} s at H = {} m, from {:?} to {:?}; \
         UAV with M = {} antennas, P_max = {} dBm, v_max = {} m/s, a_max = {} m/s²; \
         K = {} user(s) ({}); E = {} target(s) ({}); origin {:.6} N {:.6} E, {} m AMSL.",
        path.display(),
        m.name,
        m.duration_s,
        sc.n_slots(),
        m.slot_s,
        m.altitude_m,
        m.start,
        m.end,
        sc.m(),
        sc.uav.p_max_dbm,
        sc.uav.v_max_mps,
        sc.uav.a_max_mps2,
        sc.k(),
        sc.users
            .iter()
            .map(|u| format!("{} ≥ {} bps/Hz", u.name, u.min_rate_bps_hz))
            .collect::<Vec<_>>()
            .join(", "),
        sc.e(),
        sc.targets
            .iter()
            .map(|t| format!(
                "{} ≥ {} dB in ≤ {} slots",
                t.name, t.snr_min_db, t.max_sensing_slots
            ))
            .collect::<Vec<_>>()
            .join(", "),
        sc.origin.lat_deg,
        sc.origin.lon_deg,
        sc.origin.alt_amsl_m,
    );
    Ok(())
}

/// Plans one scheme and returns the plan (checked by the evaluator).
pub fn plan_scheme(sc: &Scenario, scheme: Scheme) -> Result<Plan> {
    plan_scheme_with(sc, scheme, &|_: &str| {})
}

/// Progress callback: one line per solver step (the CLI prints them on stderr).
pub type Progress<'a> = &'a (dyn Fn(&str) + Sync);

/// [`plan_scheme`] with a progress callback (one line per solver step).
pub fn plan_scheme_with(sc: &Scenario, scheme: Scheme, progress: Progress) -> Result<Plan> {
    use crate::scheme::Scheme as S;
    let scheme = match scheme {
        Scheme::Heuristic => S::Heuristic,
        Scheme::Proposed => S::Proposed,
        Scheme::Baseline1 => S::Baseline1,
        Scheme::Baseline2 => S::Baseline2,
        Scheme::Best => S::Best,
        Scheme::All => {
            return Err(Error::BadInput(
                "--scheme all is a set of plans; plan each scheme on its own".into(),
            ))
        }
    };
    let observer = FnObserver::new(|e: &Event| {
        for line in progress_lines(e) {
            progress(&line);
        }
    });
    planner::plan(sc, scheme, &observer)
}

/// The progress lines of a planner event, as the CLI printed them before
/// the observer (none for the events it did not print).
// For the app helper: the CLI observer's text, to be moved there.
fn progress_lines(e: &Event) -> Vec<String> {
    use crate::scheme::Scheme as S;
    let verdict = |ok: bool| if ok { "accepted" } else { "rejected" };
    let line = match e {
        Event::InitialPoint {
            scheme: S::Heuristic,
            objective_w,
        } => format!("heuristic trajectory, maximum-ratio beams: {objective_w:.4} W"),
        Event::InitialPoint {
            scheme,
            objective_w,
        } => format!("{scheme}: initial point {objective_w:.4} W"),
        Event::ScaRound {
            round,
            objective_w,
            solver_iterations,
            seconds,
            ..
        } => format!(
            "P2 round {round}: {objective_w:.6} W ({solver_iterations} solver iterations, {seconds:.2} s)"
        ),
        Event::AlternationRound {
            scheme,
            round,
            phase: Phase::P2,
            accepted,
            candidate_w,
            inner_steps,
            seconds,
            ..
        } => format!(
            "{scheme} round {round}: P2 {candidate_w:.4} W ({inner_steps} SCA rounds, {seconds:.1} s) {}",
            verdict(*accepted)
        ),
        Event::AlternationRound {
            scheme,
            round,
            phase: Phase::P4,
            accepted,
            candidate_w,
            inner_steps,
            inner_accepted,
            ..
        } => format!(
            "{scheme} round {round}: P4 {candidate_w:.4} W ({inner_accepted} of {inner_steps} steps accepted) {}",
            verdict(*accepted)
        ),
        Event::InitialCandidates {
            scheme: S::Best,
            candidates,
        } => match candidates.as_slice() {
            [a, b, ..] if matches!(a.kind, InitialKind::Arcs { .. }) => format!(
                "initial point: arcs ({:.4} W) beat straight legs ({:.4} W)",
                a.objective_w, b.objective_w
            ),
            _ => return Vec::new(),
        },
        Event::InitialCandidates { candidates, .. } => {
            let Some(c0) = candidates.first() else {
                return Vec::new();
            };
            let tried: Vec<String> = candidates
                .iter()
                .map(|c| format!("{} {:.4} W", c.kind, c.objective_w))
                .collect();
            format!(
                "initial point: {} ({:.4} W; candidates: {})",
                c0.kind,
                c0.objective_w,
                tried.join(", ")
            )
        }
        Event::Recovered {
            scheme,
            recovery,
            cause,
        } => {
            let cause = cause.as_deref().unwrap_or_default();
            match recovery {
                Recovery::KeptP4Plan { round } => {
                    format!("{scheme} round {round}: P2 failed ({cause}); keeping the P4 plan")
                }
                Recovery::NextInitialPoint => {
                    format!("{scheme}: Algorithm 1 failed from this initial point: {cause}")
                }
                Recovery::MaximumRatioBeams => {
                    format!("{scheme}: {cause}; keeping maximum-ratio beams, P4 on the path")
                }
                Recovery::ProposedPlan if cause.is_empty() => format!(
                    "{scheme}: the searched start ended above the proposed plan; kept the proposed plan"
                ),
                Recovery::ProposedPlan => {
                    format!("{scheme}: the searched start failed ({cause}); kept the proposed plan")
                }
            }
        }
        Event::PathFixed { scheme, vertices } => {
            format!("{scheme}: fixed path via users and targets ({vertices} vertices)")
        }
        Event::SearchChose {
            order,
            extra_hover,
            moves,
            propulsion_w,
            seconds,
            same_as_heuristic,
        } => {
            let mut lines = vec![format!(
                "best: outer search chose order {order:?}, extra hover {extra_hover:?}, {moves} slot move(s): propulsion {propulsion_w:.4} W ({seconds:.1} s)"
            )];
            if *same_as_heuristic {
                lines.push("best: the search kept the heuristic's choices; Algorithm 1 from them is the proposed plan".into());
            }
            return lines;
        }
        Event::Finished {
            scheme: S::Baseline1,
            objective_w,
        } => format!("baseline1: {objective_w:.4} W"),
        Event::Finished {
            scheme: S::Baseline2,
            objective_w,
        } => format!("baseline2: arcs at v_max, zero-forcing beams {objective_w:.4} W"),
        _ => return Vec::new(),
    };
    vec![line]
}

#[allow(clippy::too_many_arguments)]
fn plan(
    scenario: &Path,
    out: &Path,
    scheme: Scheme,
    export: Option<&Path>,
    autopilot: Autopilot,
    plots: bool,
    upload: Option<&LinkAddress>,
    quiet: bool,
) -> Result<()> {
    let sc = Scenario::from_path(scenario)?;
    std::fs::create_dir_all(out).map_err(|e| Error::Io {
        path: out.to_path_buf(),
        source: e,
    })?;
    let t0 = Instant::now();
    let progress = |line: &str| {
        if !quiet {
            eprintln!("[{:6.1} s] {line}", t0.elapsed().as_secs_f64());
        }
    };
    // `all`: the three schemes of the paper, each in DIR/plan-<scheme>.json,
    // and a comparison table; the mission (--export, --upload) is the
    // proposed plan's.
    let runs: Vec<(Scheme, &str)> = match scheme {
        Scheme::All => vec![
            (Scheme::Proposed, "plan-proposed"),
            (Scheme::Baseline1, "plan-baseline1"),
            (Scheme::Baseline2, "plan-baseline2"),
        ],
        s => vec![(s, "plan")],
    };
    let mut plans = Vec::with_capacity(runs.len());
    let mut failed: Option<Error> = None;
    for (s, stem) in &runs {
        let plan = match plan_scheme_with(&sc, *s, &progress) {
            Ok(p) => p,
            // `all`: a scheme that cannot plan does not cost the others; its
            // error is reported and decides the exit code at the end.
            Err(e) if runs.len() > 1 => {
                eprintln!("error: {}: {e}", crate::cmd_figures::scheme_name(*s));
                failed.get_or_insert(e);
                continue;
            }
            Err(e) => return Err(e),
        };
        let path = out.join(format!("{stem}.json"));
        plan.write(&path)?;
        if !quiet {
            print_summary(&plan);
            println!("wrote {}", path.display());
        }
        if plots {
            crate::cmd_figures::plan_plots(&sc, &plan, out, stem, quiet)?;
        }
        plans.push(plan);
    }
    if plans.len() > 1 && !quiet {
        print_comparison(&plans);
    }
    if let Some(e) = failed {
        return Err(e);
    }
    let plan = plans.swap_remove(0);
    if let Some(dir) = export {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        let m = build_mission(&plan, &MissionOptions::for_autopilot(autopilot))?;
        let files = export_all(&m, dir, "plan")?;
        if !quiet {
            for f in files {
                println!("wrote {}", f.display());
            }
        }
    }
    if let Some(address) = upload {
        crate::cmd_link::upload_plan(&plan, autopilot, address, quiet)?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn export_cmd(
    plan: &Path,
    format: ExportFormat,
    autopilot: Autopilot,
    out: &Path,
    finish: Finish,
    merge_tolerance: Option<f64>,
    quiet: bool,
) -> Result<()> {
    let opts = MissionOptions {
        autopilot,
        finish,
        merge_tolerance,
        ..MissionOptions::for_autopilot(autopilot)
    };
    let m = load_mission(plan, &opts)?;
    export(&m, format, out)?;
    if !quiet {
        println!(
            "wrote {} ({} items, {} flavour, largest deviation of merged legs {:.3} m)",
            out.display(),
            m.item_count(),
            autopilot,
            m.max_merge_deviation_m
        );
        for n in &m.notes {
            println!("note: {n}");
        }
    }
    Ok(())
}

/// The short human summary of a plan.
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

fn evaluate_cmd(plan_path: &Path, scenario: &Path) -> Result<()> {
    let sc = Scenario::from_path(scenario)?;
    let plan = Plan::from_path(plan_path)?;
    let ev = evaluate(&plan, &sc)?;
    print_evaluation(&plan, &ev);
    if ev.accepted() {
        Ok(())
    } else {
        Err(Error::PlanRejected(format!(
            "{}: {} violated constraint(s), {} mismatched figure(s)",
            plan_path.display(),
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
