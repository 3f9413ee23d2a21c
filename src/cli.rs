//! The command line (`shared/spec/cli.md`): argument types and the commands,
//! each a thin call into the library.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use crate::error::{Error, Result};
use crate::evaluate::{evaluate, finish_plan, Evaluation};
use crate::mission::{
    build_mission, export, export_all, load_mission, Autopilot, ExportFormat, Finish,
    MissionOptions,
};
use crate::optimize::heuristic::{heuristic_decision, Via};
use crate::plan::{Iteration, Plan, SolveReport};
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
    /// The paper's Algorithm 1 (not available yet in this build).
    Proposed,
    /// Baseline 1 of Section IV (not available yet in this build).
    Baseline1,
    /// Baseline 2 of Section IV (not available yet in this build).
    Baseline2,
    /// The feasible heuristic plan: shortest path via the targets, hover, cruise.
    Heuristic,
    /// proposed, baseline1 and baseline2 with a comparison table.
    All,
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
        /// Upload and verify the plan's mission to the vehicle at this MAVLink URL
        /// (default link settings; use `upload` for signing and timings).
        #[arg(long, value_name = "URL")]
        upload: Option<String>,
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
            upload,
        } => plan(
            scenario,
            out,
            *scheme,
            export.as_deref(),
            *autopilot,
            upload.as_deref(),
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
    let t0 = Instant::now();
    let (mut plan, ev) = match scheme {
        Scheme::Heuristic => {
            let d = heuristic_decision(sc, Via::Targets)?;
            let (mut plan, ev) = finish_plan(sc, "heuristic", &d)?;
            plan.iterations = vec![Iteration {
                objective_w: plan.average_power_w,
                seconds: t0.elapsed().as_secs_f64(),
                step: Some("heuristic (maximum-ratio beams)".into()),
                accepted: Some(true),
            }];
            plan.report = Some(SolveReport {
                notes: vec![
                    "heuristic trajectory via the targets (shortest order), maximum-ratio beams scaled to meet every rate with a 1 % margin, c·R_d in sensing slots".into(),
                ],
                ..SolveReport::default()
            });
            (plan, ev)
        }
        other => {
            return Err(Error::BadInput(format!(
                "scheme {other:?} is not available in this build yet; use --scheme heuristic"
            )))
        }
    };
    if !ev.feasible() {
        return Err(Error::Internal(format!(
            "the {} plan is not feasible: {}",
            plan.scheme,
            plan.violations.join("; ")
        )));
    }
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

fn plan(
    scenario: &Path,
    out: &Path,
    scheme: Scheme,
    export: Option<&Path>,
    autopilot: Autopilot,
    upload: Option<&str>,
    quiet: bool,
) -> Result<()> {
    let sc = Scenario::from_path(scenario)?;
    std::fs::create_dir_all(out).map_err(|e| Error::Io {
        path: out.to_path_buf(),
        source: e,
    })?;
    let plan = plan_scheme(&sc, scheme)?;
    let path = out.join("plan.json");
    plan.write(&path)?;
    if !quiet {
        print_summary(&plan);
        println!("wrote {}", path.display());
    }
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
    if let Some(url) = upload {
        crate::cmd_link::upload_plan(&plan, autopilot, url, quiet)?;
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
pub fn print_summary(plan: &Plan) {
    println!(
        "{} plan for {}: average power {:.3} W (propulsion {:.3} W, transmit {:.4} W), energy {:.1} J, solved in {:.2} s",
        plan.scheme, plan.scenario, plan.average_power_w, plan.propulsion_power_w, plan.transmit_power_w, plan.energy_j, plan.solve_seconds
    );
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
