//! The command line of `shared/spec/cli.md`: the clap types only. Each
//! command's arguments are one struct, handed to its body in [`super::cmd`].

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::figures::sweep::SnrSweep;
use crate::link::LinkAddress;
use crate::mission::{Autopilot, ExportFormat, Finish};
use crate::scheme::Scheme;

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
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The scheme choice of the command line: one [`Scheme`], or `all` (the
/// paper's three, each planned on its own, with a comparison table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SchemeArg {
    /// One scheme.
    One(Scheme),
    /// [`Scheme::PAPER`], each in its own file.
    All,
}

impl ValueEnum for SchemeArg {
    fn value_variants<'a>() -> &'a [Self] {
        // The order of `--help` (all before best, as the README lists them).
        &[
            SchemeArg::One(Scheme::Proposed),
            SchemeArg::One(Scheme::Baseline1),
            SchemeArg::One(Scheme::Baseline2),
            SchemeArg::One(Scheme::Heuristic),
            SchemeArg::All,
            SchemeArg::One(Scheme::Best),
        ]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        match self {
            SchemeArg::One(s) => s.to_possible_value(),
            SchemeArg::All => Some(
                PossibleValue::new("all")
                    .help("proposed, baseline1 and baseline2 with a comparison table"),
            ),
        }
    }
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a scenario and print a one-paragraph summary.
    Check(CheckArgs),
    /// Solve a scenario and write DIR/plan.json.
    Plan(PlanArgs),
    /// Write a plan's mission as a QGroundControl .plan, a QGC WPL 110 file,
    /// or the MISSION_ITEM_INT items as JSON.
    Export(ExportArgs),
    /// Recompute every figure and constraint of a plan; exit 0 only when it is
    /// feasible and its stated figures match.
    Evaluate(EvaluateArgs),
    /// The paper's Figure 3 (a)–(c) as SVG + PNG + CSV: trajectories, speed
    /// versus time, average power versus the sensing SNR threshold.
    Figures(FiguresArgs),
    /// Upload a plan's (or an isac-mission/1 file's) mission over MAVLink and
    /// verify it by reading it back.
    Upload(UploadArgs),
    /// Read the vehicle's mission and write it as isac-mission/1 JSON.
    Download(DownloadArgs),
    /// Clear the vehicle's mission.
    Clear(ClearArgs),
    /// Upload and verify a plan, arm, start the mission, record the flight to a
    /// CSV track and report it against the plan (exit 6 if a target got less
    /// sensing time than planned).
    Fly(FlyArgs),
    /// Run the planner as a service (shared/spec/service.md): plan jobs with
    /// progress, persistence in DIR, live vehicle links, an HTTP API on
    /// 127.0.0.1; prints `LISTENING http://HOST:PORT` once it accepts
    /// connections.
    Serve(ServeArgs),
}

/// `serve [--listen ADDR] [--data DIR] [--vehicle NAME=URL]... [--workers N]`.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0: a free one). A non-loopback address
    /// needs --allow-remote.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub listen: std::net::SocketAddr,
    /// Allow a non-loopback --listen (every /v1 request still needs the token).
    #[arg(long)]
    pub allow_remote: bool,
    /// A host name (besides localhost and loopback addresses) that requests
    /// may carry in their Host header; repeatable.
    #[arg(long = "allow-host", value_name = "NAME")]
    pub allow_hosts: Vec<String>,
    /// Data directory: the access token (DIR/token, 0600) and the job store.
    #[arg(long, value_name = "DIR", default_value = "isac-service")]
    pub data: PathBuf,
    /// A vehicle to hold a MAVLink link to; repeatable.
    #[arg(long = "vehicle", value_name = "NAME=URL")]
    pub vehicles: Vec<String>,
    /// A vehicle's MAVLink 2 signing key: a 32-byte file of mode 0600; repeatable.
    #[arg(long = "vehicle-key", value_name = "NAME=FILE")]
    pub vehicle_keys: Vec<String>,
    /// Solver threads (default: the available cores).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Plan jobs that may wait for a worker; more get 503 with Retry-After.
    #[arg(long, default_value_t = 64)]
    pub queue: usize,
    /// The longest one plan job may solve, s.
    #[arg(long, value_name = "S", default_value_t = 1800.0)]
    pub job_time_limit: f64,
    /// A tile server for the page's map (`https://{s}.host/{z}/{x}/{y}.png`;
    /// the page's CSP then allows images from its origin). Default: none,
    /// the page draws a local East/North grid in metres and no request
    /// leaves the machine.
    #[arg(long, value_name = "URL-TEMPLATE")]
    pub tiles: Option<String>,
}

/// `check SCENARIO`.
#[derive(Debug, Clone, Args)]
pub struct CheckArgs {
    /// The scenario file (TOML, shared/spec/scenario-format.md).
    pub scenario: PathBuf,
}

/// `plan SCENARIO --out DIR ...`.
#[derive(Debug, Clone, Args)]
pub struct PlanArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Which planner to run.
    #[arg(long, value_enum, default_value = "proposed")]
    pub scheme: SchemeArg,
    /// Also write the mission files (plan.plan, plan.waypoints,
    /// plan.mission.json) into this directory.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Autopilot flavour of the --export files (and of --upload).
    #[arg(long, value_enum, default_value = "ardupilot")]
    pub autopilot: Autopilot,
    /// Also draw the plan into --out: plan-trajectory, plan-speed-power
    /// and plan-transmit-power, each .svg and .png.
    #[arg(long)]
    pub plots: bool,
    /// Upload and verify the plan's mission to the vehicle at this MAVLink URL
    /// (default link settings; use `upload` for signing and timings).
    #[arg(long, value_name = "URL", value_parser = clap::value_parser!(LinkAddress))]
    pub upload: Option<LinkAddress>,
}

/// `export PLAN --format F --autopilot A -o FILE ...`.
#[derive(Debug, Clone, Args)]
pub struct ExportArgs {
    /// The plan (plan.json).
    pub plan: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// Autopilot flavour: ArduPilot puts home at item 0, PX4 has none.
    #[arg(long, value_enum)]
    pub autopilot: Autopilot,
    /// Output file: `-` is standard output; a device or FIFO is written in
    /// place; a symbolic link's target is replaced; else written atomically
    /// (temporary file + rename).
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// What the vehicle does after the last waypoint.
    #[arg(long, value_enum, default_value = "hold")]
    pub finish: Finish,
    /// Merge consecutive slots whose velocities differ by less than this (m/s).
    #[arg(long, value_name = "M/S")]
    pub merge_tolerance: Option<f64>,
}

/// `evaluate PLAN SCENARIO`.
#[derive(Debug, Clone, Args)]
pub struct EvaluateArgs {
    /// The plan (plan.json).
    pub plan: PathBuf,
    /// The scenario it was made for.
    pub scenario: PathBuf,
}

/// `figures SCENARIO --out DIR [--snr-db FROM:TO:STEP] [--schemes S,...]`.
#[derive(Debug, Clone, Args)]
pub struct FiguresArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Output directory (created if missing); the sweep's plans go to DIR/sweep/.
    #[arg(long)]
    pub out: PathBuf,
    /// Sweep of (c) in dB, both ends included: every target's snr_min_db
    /// is set to each value in turn.
    #[arg(
        long,
        value_name = "FROM:TO:STEP",
        default_value = "0:12:2",
        allow_hyphen_values = true
    )]
    pub snr_db: SnrSweep,
    /// Schemes to draw, comma-separated (proposed, baseline1, baseline2,
    /// heuristic); default the paper's three.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "proposed,baseline1,baseline2"
    )]
    pub schemes: Vec<SchemeArg>,
}

/// `upload PLAN|MISSION --connect URL ...`.
#[derive(Debug, Clone, Args)]
pub struct UploadArgs {
    /// plan.json or an isac-mission/1 JSON file (`export --format json`).
    pub plan: PathBuf,
    /// Mission flavour (default: the mission file's, else the vehicle's).
    #[arg(long, value_enum)]
    pub autopilot: Option<Autopilot>,
    /// What the vehicle does after the last waypoint (plans only).
    #[arg(long, value_enum, default_value = "hold")]
    pub finish: Finish,
    /// Do not read the mission back to compare it.
    #[arg(long)]
    pub no_verify: bool,
    /// How to reach the vehicle.
    #[command(flatten)]
    pub link: LinkOpts,
}

/// `download --connect URL -o FILE`.
#[derive(Debug, Clone, Args)]
pub struct DownloadArgs {
    /// Output file: `-` is standard output; a device or FIFO is written in
    /// place; a symbolic link's target is replaced; else written atomically
    /// (temporary file + rename).
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Mission flavour (default: the vehicle's heartbeat).
    #[arg(long, value_enum)]
    pub autopilot: Option<Autopilot>,
    /// How to reach the vehicle.
    #[command(flatten)]
    pub link: LinkOpts,
}

/// `clear --connect URL`.
#[derive(Debug, Clone, Args)]
pub struct ClearArgs {
    /// How to reach the vehicle.
    #[command(flatten)]
    pub link: LinkOpts,
}

/// `fly PLAN --connect URL --track TRACK.csv ...`.
#[derive(Debug, Clone, Args)]
pub struct FlyArgs {
    /// The plan (plan.json).
    pub plan: PathBuf,
    /// Mission flavour (default: the vehicle's heartbeat).
    #[arg(long, value_enum)]
    pub autopilot: Option<Autopilot>,
    /// Where to write the telemetry track (CSV:
    /// time_s,lat,lon,alt_m,x_m,y_m,speed_mps,item).
    #[arg(long, value_name = "TRACK.csv")]
    pub track: PathBuf,
    /// The plan's scenario: target positions and hover radii, SNR and energy
    /// in the report (plan.json does not carry them).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// What the vehicle does after the last waypoint.
    #[arg(long, value_enum, default_value = "hold")]
    pub finish: Finish,
    /// Also write the report as JSON (written atomically).
    #[arg(long, value_name = "FILE")]
    pub report_json: Option<PathBuf>,
    /// At rest, for the sensing time: horizontal speed at most this (m/s).
    #[arg(long, value_name = "M/S", default_value_t = 0.5)]
    pub rest_speed: f64,
    /// How to reach the vehicle.
    #[command(flatten)]
    pub link: LinkOpts,
}

/// How to reach the vehicle, shared by `upload`, `download`, `clear` and `fly`.
#[derive(Debug, Clone, Args)]
pub struct LinkOpts {
    /// The vehicle's MAVLink URL: udpout:HOST:PORT (we send to it),
    /// udpin:HOST:PORT (we bind, it sends to us) or tcpout:HOST:PORT.
    #[arg(long, value_name = "URL", value_parser = clap::value_parser!(LinkAddress))]
    pub connect: LinkAddress,
    /// MAVLink 2 signing: a file holding the 32-byte secret key. Every outgoing
    /// message is signed; unsigned or wrongly signed incoming ones are dropped.
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// Only the vehicle with this MAVLink system id (default: the first one heard).
    #[arg(long, value_name = "N")]
    pub target_system: Option<u8>,
    /// Seconds to wait for the vehicle's first heartbeat.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub heartbeat_timeout: f64,
    /// Mission protocol: ms without an answer before the last message is resent
    /// (the mission spec's 1500 ms).
    #[arg(long, value_name = "MS", default_value_t = 1500)]
    pub timeout_ms: u64,
    /// Download: ms before a missing item is requested again (the spec's 250 ms).
    #[arg(long, value_name = "MS", default_value_t = 250)]
    pub item_timeout_ms: u64,
    /// Resends while opening a transfer (MISSION_COUNT, REQUEST_LIST, CLEAR_ALL).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub count_retries: u32,
    /// Resends without progress once items flow.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub item_retries: u32,
    /// Seconds the whole link command may take (connection, transfers,
    /// verification, commands; for `fly` until the mission started, not the
    /// flight): past it the command ends with exit 4.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_DEADLINE_S)]
    pub deadline: f64,
    /// Fixed resend timeouts (--timeout-ms, --item-timeout-ms) instead of the
    /// round-trip-adaptive ones.
    #[arg(long)]
    pub fixed_timeouts: bool,
}

/// The default `--deadline`: two minutes, far above what a 65-item upload with
/// verification takes through 30 % loss each way (seconds), far below a
/// vehicle that keeps a transfer alive by re-requesting just under the timeouts.
pub const DEFAULT_DEADLINE_S: f64 = 120.0;

impl LinkOpts {
    /// The defaults, for `url` (what `plan --upload URL` uses).
    pub fn with_address(address: LinkAddress) -> LinkOpts {
        LinkOpts {
            connect: address,
            signing_key: None,
            target_system: None,
            heartbeat_timeout: 5.0,
            timeout_ms: 1500,
            item_timeout_ms: 250,
            count_retries: 5,
            item_retries: 10,
            deadline: DEFAULT_DEADLINE_S,
            fixed_timeouts: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn scheme_arg_names_are_the_schemes_and_all() {
        // Every Scheme is a choice under its own name, and `all` is one more.
        for s in Scheme::ALL {
            assert_eq!(SchemeArg::from_str(s.name(), false), Ok(SchemeArg::One(s)));
        }
        assert_eq!(SchemeArg::from_str("all", false), Ok(SchemeArg::All));
        assert!(SchemeArg::from_str("fastest", false).is_err());
        assert_eq!(SchemeArg::value_variants().len(), Scheme::ALL.len() + 1);
    }

    #[test]
    fn plan_defaults() {
        let cli = Cli::try_parse_from(["isac-planner", "plan", "s.toml", "--out", "o"]).unwrap();
        let Command::Plan(a) = cli.command else {
            panic!("not plan")
        };
        assert_eq!(a.scheme, SchemeArg::One(Scheme::Proposed));
        assert_eq!(a.autopilot, Autopilot::Ardupilot);
        assert!(!cli.quiet);
    }
}
