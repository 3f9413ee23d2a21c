//! `isac-planner fly PLAN.json --connect URL --track TRACK.csv`: upload and
//! verify the plan's mission, arm, switch to the mission mode, start the
//! mission, record the telemetry track, and hold it against the plan
//! ([`crate::flight::report`]).
//!
//! Decisions:
//! - Order of commands: `MAV_CMD_COMPONENT_ARM_DISARM` (arm), then
//!   `MAV_CMD_DO_SET_MODE` (ArduPilot Copter AUTO, custom mode 3; PX4
//!   AUTO.MISSION, main 4 / sub 4), then `MAV_CMD_MISSION_START`. ArduPilot
//!   Copter does not arm in AUTO by default, so the mode comes after arming.
//! - Telemetry: `GLOBAL_POSITION_INT` (position, relative altitude, velocity)
//!   is requested at 10 Hz with `MAV_CMD_SET_MESSAGE_INTERVAL` (a refusal is only
//!   a warning); the track's `item` is the last `MISSION_CURRENT.seq`. Time is
//!   the vehicle's `time_boot_ms` since the first sample after the mission
//!   start, so a simulator running faster than real time (`--speedup`) is
//!   measured in simulated seconds and no speed-up hint is needed.
//! - The track CSV ([`TrackFile`]) is created, with its header, only when the
//!   first position sample arrives, so a failed upload or a refused arming
//!   leaves no empty or header-only file (and an old track of that name
//!   untouched); from then on it is written as the samples arrive (flushed
//!   every second), so an interrupted flight leaves its track behind.
//! - The flight ends when the vehicle reports the last item reached
//!   (`MISSION_ITEM_REACHED`, or `MISSION_CURRENT` with state COMPLETE). Ctrl-C
//!   stops the recording only — the vehicle keeps flying its mission in AUTO;
//!   take over with the RC or the autopilot's own GCS — then the report of what
//!   was flown is printed and the exit code is 6 (the plan was not flown to its
//!   end). No position telemetry for 5 s ends the recording with exit 4.
//! - The report needs the scenario for target positions, radii, SNR and
//!   energy: plan.json does not carry them. `--scenario FILE` is optional (the
//!   cli.md command line must keep working without it); without it the report
//!   covers sensing time around the planned hover points, flight time and path
//!   deviation.
//! - Exit 6 when a target got less sensing time than planned, or the flight
//!   was interrupted.

use std::path::Path;
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MissionState};
use mavlink::MavHeader;

use super::fly_track::TrackFile;
use super::upload::send_mission;
use super::vehicle::{block_on, link_config, transfer_config, vehicle_autopilot, Deadline};
use crate::app::args::FlyArgs;
use crate::app::error::AppError;
use crate::app::progress::flight_bar;
use crate::flight::{report, FlightEnd, FlightReport, ReportConfig, TrackSample};
use crate::link::command::{auto_mission_mode_params, command_long, CommandConfig};
use crate::link::{Link, LinkError, Messages, TransferConfig};
use crate::mission::geodesy::e7_to_deg;
use crate::mission::{build_mission, wgs84_to_enu, Autopilot, Mission, MissionOptions};
use crate::plan::Plan;
use crate::scenario::{Origin, Scenario};
use crate::util::write_atomic;

/// `GLOBAL_POSITION_INT`'s message id.
const MSG_GLOBAL_POSITION_INT: f32 = 33.0;
pub use super::fly_track::TRACK_HEADER;
/// Position telemetry silent this long (wall time) ends the flight recording.
const TELEMETRY_LOST: Duration = Duration::from_secs(5);

/// Why the recording stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    Completed,
    Interrupted,
    TelemetryLost,
}

/// Collects the track and writes the CSV.
struct Recorder {
    origin: Origin,
    vehicle: u8,
    boot0: Option<u32>,
    current: u16,
    last_seq: u16,
    samples: Vec<TrackSample>,
    csv: TrackFile,
    last_flush: Instant,
    last_position: Instant,
    done: bool,
    bar: ProgressBar,
    items: usize,
    /// Without a terminal (the bar is hidden): a progress line on the log every
    /// 10 s of vehicle time; None when quiet.
    log_every: Option<f64>,
    next_log: f64,
}

impl Recorder {
    fn on_message(&mut self, h: &MavHeader, m: &MavMessage) -> Result<(), AppError> {
        if u8::try_from(h.system_id).ok() != Some(self.vehicle) {
            return Ok(());
        }
        match m {
            MavMessage::GLOBAL_POSITION_INT(p) => {
                let boot0 = *self.boot0.get_or_insert(p.time_boot_ms);
                let (lat, lon) = (e7_to_deg(p.lat), e7_to_deg(p.lon));
                let (x, y) = wgs84_to_enu(&self.origin, lat, lon);
                let s = TrackSample {
                    time_s: f64::from(p.time_boot_ms.wrapping_sub(boot0)) / 1000.0,
                    lat,
                    lon,
                    alt_m: f64::from(p.relative_alt) / 1000.0,
                    x_m: x,
                    y_m: y,
                    speed_mps: (f64::from(p.vx) / 100.0).hypot(f64::from(p.vy) / 100.0),
                    item: self.current,
                };
                self.csv.write(&s)?;
                self.samples.push(s);
                self.last_position = Instant::now();
                if self.last_flush.elapsed() > Duration::from_secs(1) {
                    self.csv.flush()?;
                    self.last_flush = Instant::now();
                }
                self.bar.set_message(format!(
                    "flying: item {}/{}, {:.1} s",
                    self.current, self.items, s.time_s
                ));
                if let Some(every) = self.log_every {
                    if s.time_s >= self.next_log {
                        tracing::info!(
                            "flying: item {}/{}, {:.0} s elapsed",
                            self.current,
                            self.items,
                            s.time_s
                        );
                        self.next_log = s.time_s + every;
                    }
                }
            }
            MavMessage::MISSION_CURRENT(c) => {
                self.current = c.seq;
                self.bar.set_position(u64::from(c.seq));
                if c.mission_state == MissionState::MISSION_STATE_COMPLETE && self.boot0.is_some() {
                    self.done = true;
                }
            }
            MavMessage::MISSION_ITEM_REACHED(r) => {
                tracing::debug!("item {} reached", r.seq);
                if r.seq == self.last_seq {
                    self.done = true;
                }
            }
            MavMessage::STATUSTEXT(t) => {
                let text = String::from_utf8_lossy(t.text.as_ref());
                tracing::info!("vehicle: {}", text.trim_end_matches('\0'));
            }
            _ => {}
        }
        Ok(())
    }
}

/// Runs `fly`: every check of the input before any link traffic, then the
/// flight, then the report and its verdict.
pub fn run(a: &FlyArgs, quiet: bool) -> Result<(), AppError> {
    let plan = Plan::from_path(&a.plan)?;
    let scenario = match &a.scenario {
        Some(p) => Some(Scenario::from_path(p)?),
        None => None,
    };
    if let Some(sc) = &scenario {
        check_scenario(&plan, sc)?;
    }
    if !a.rest_speed.is_finite() || a.rest_speed <= 0.0 {
        return Err(AppError::bad_input(format!(
            "--rest-speed {}: must be > 0",
            a.rest_speed
        )));
    }
    // Check the plan converts before any link traffic.
    let pre = build_mission(
        &plan,
        &mission_options(a, a.autopilot.unwrap_or(Autopilot::Px4)),
    )?;
    let cfg = transfer_config(&a.link)?;
    let csv = TrackFile::prepare(&a.track)?;
    let (stop, rec, mission) = block_on(fly(a, &plan, pre, &cfg, csv, quiet))??;
    let end = FlightEnd {
        completed: stop == Stop::Completed,
        time_s: rec.samples.last().map(|s| s.time_s),
    };
    let cfg = ReportConfig {
        rest_speed_mps: a.rest_speed,
        ..ReportConfig::default()
    };
    let r = report(&plan, &mission, scenario.as_ref(), &rec.samples, end, &cfg)?;
    print_report(&r, &a.track, rec.samples.len());
    if let Some(p) = &a.report_json {
        let text = serde_json::to_string_pretty(&r)
            .map_err(|e| AppError::internal(format!("report JSON: {e}")))?;
        write_atomic(p, text.as_bytes())?;
    }
    verdict(&r, stop)
}

fn mission_options(a: &FlyArgs, autopilot: Autopilot) -> MissionOptions {
    MissionOptions {
        finish: a.finish,
        ..MissionOptions::for_autopilot(autopilot)
    }
}

/// Connects, uploads and verifies the mission (`pre`, or the plan's in the
/// vehicle's flavour), starts it and records the flight to `csv`.
async fn fly(
    a: &FlyArgs,
    plan: &Plan,
    pre: Mission,
    cfg: &TransferConfig,
    csv: TrackFile,
    quiet: bool,
) -> Result<(Stop, Recorder, Mission), AppError> {
    // --deadline bounds the link part: up to the mission start, not the flight.
    let deadline = Deadline::start(&a.link, "fly")?;
    let l = deadline
        .run(async { Ok(Link::connect(link_config(&a.link, a.autopilot)?).await?) })
        .await?;
    let autopilot = match a.autopilot {
        Some(ap) => ap,
        None => vehicle_autopilot(l.vehicle())?,
    };
    let mission = if autopilot == pre.autopilot {
        pre
    } else {
        build_mission(plan, &mission_options(a, autopilot))?
    };
    let mut rx = l.subscribe();
    deadline
        .run(send_mission(&l, &mission, cfg, true, quiet))
        .await?;
    let items = mission.items.len();
    let mut rec = Recorder {
        origin: plan.origin.clone(),
        vehicle: l.vehicle().system_id,
        boot0: None,
        current: 0,
        last_seq: u16::try_from(items.saturating_sub(1)).unwrap_or(u16::MAX),
        samples: Vec::new(),
        csv,
        last_flush: Instant::now(),
        last_position: Instant::now(),
        done: false,
        log_every: (!quiet && !std::io::IsTerminal::is_terminal(&std::io::stderr()))
            .then_some(10.0),
        next_log: 0.0,
        bar: flight_bar(items, quiet),
        items,
    };
    deadline
        .run(start_mission(&l, &mut rx, l.vehicle().flavor))
        .await?;
    if !quiet {
        println!(
            "mission started: recording the track to {}",
            a.track.display()
        );
    }
    let stop = record(&mut rx, &mut rec).await?;
    rec.bar.finish_and_clear();
    rec.csv.flush()?;
    Ok((stop, rec, mission))
}

/// The scenario must be the plan's: same name, every planned target in it.
fn check_scenario(plan: &Plan, sc: &Scenario) -> Result<(), AppError> {
    if sc.mission.name != plan.scenario {
        return Err(AppError::bad_input(format!(
            "--scenario is \"{}\", the plan was made for \"{}\"",
            sc.mission.name, plan.scenario
        )));
    }
    if let Some(t) = plan
        .targets
        .iter()
        .find(|t| sc.target_index(&t.name).is_none())
    {
        return Err(AppError::bad_input(format!(
            "the plan senses target {} which the scenario does not have",
            t.name
        )));
    }
    Ok(())
}

fn print_report(r: &FlightReport, track: &Path, n: usize) {
    if n == 0 {
        println!(
            "no position sample arrived: no track written to {}",
            track.display()
        );
    } else {
        println!("wrote {} ({n} samples)", track.display());
    }
    print!("{r}");
}

/// The exit status of a flight.
fn verdict(r: &FlightReport, stop: Stop) -> Result<(), AppError> {
    let short: Vec<String> = r
        .short_targets()
        .iter()
        .map(|t| format!("{} {:.2} s of {:.2} s", t.name, t.sensed_s, t.planned_s))
        .collect();
    match stop {
        Stop::TelemetryLost => Err(AppError::Link(LinkError::TelemetryLost {
            secs: TELEMETRY_LOST.as_secs_f64(),
        })),
        Stop::Interrupted => Err(AppError::FlightShort(format!(
            "interrupted (Ctrl-C) after {:.1} s of the planned {:.1} s{}",
            r.flight_time_s,
            r.planned_time_s,
            if short.is_empty() {
                String::new()
            } else {
                format!("; less sensing time than planned: {}", short.join(", "))
            }
        ))),
        Stop::Completed if !short.is_empty() => Err(AppError::FlightShort(format!(
            "less sensing time than planned: {}",
            short.join(", ")
        ))),
        Stop::Completed => Ok(()),
    }
}

/// Requests position telemetry, arms, selects the mission mode, starts.
async fn start_mission(
    l: &Link,
    rx: &mut Messages,
    flavor: Option<Autopilot>,
) -> Result<(), AppError> {
    let cc = CommandConfig::default();
    let mut ignore = |_: &MavHeader, _: &MavMessage| {};
    if let Err(e) = command_long(
        l,
        rx,
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [MSG_GLOBAL_POSITION_INT, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        cc,
        &mut ignore,
    )
    .await
    {
        tracing::warn!("10 Hz GLOBAL_POSITION_INT not set ({e}); recording what the vehicle sends");
    }
    command_long(
        l,
        rx,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        cc,
        &mut ignore,
    )
    .await?;
    command_long(
        l,
        rx,
        MavCmd::MAV_CMD_DO_SET_MODE,
        auto_mission_mode_params(flavor),
        cc,
        &mut ignore,
    )
    .await?;
    command_long(
        l,
        rx,
        MavCmd::MAV_CMD_MISSION_START,
        [0.0; 7],
        cc,
        &mut ignore,
    )
    .await?;
    Ok(())
}

/// Records until the last item is reached, Ctrl-C, or the telemetry stops.
async fn record(rx: &mut Messages, rec: &mut Recorder) -> Result<Stop, AppError> {
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    rec.last_position = Instant::now();
    loop {
        tokio::select! {
            m = rx.recv() => match m {
                Some((h, m)) => {
                    rec.on_message(&h, &m)?;
                    if rec.done {
                        return Ok(Stop::Completed);
                    }
                }
                None => return Ok(Stop::TelemetryLost),
            },
            _ = &mut ctrl_c => {
                tracing::warn!("Ctrl-C: recording stopped; the vehicle continues its mission");
                return Ok(Stop::Interrupted);
            }
            _ = tick.tick() => {
                if rec.last_position.elapsed() > TELEMETRY_LOST {
                    return Ok(Stop::TelemetryLost);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::TargetReport;

    fn rep(sensed: f64) -> FlightReport {
        FlightReport {
            completed: true,
            samples: 10,
            takeoff_s: 16.0,
            flight_time_s: 58.0,
            planned_time_s: 55.0,
            targets: vec![TargetReport {
                name: "t1".into(),
                planned_s: 1.0,
                sensed_s: sensed,
                centre: [150.0, 150.0],
                radius_m: 5.0,
                planned_snr_db: 6.686,
                flown_snr_db: None,
            }],
            energy: None,
            max_deviation_m: 0.1,
            max_deviation_at_s: 3.0,
            max_lag_s: 3.0,
            max_lag_slot: Some(55),
            gaps: vec![],
            notes: vec![],
        }
    }

    #[test]
    fn verdicts_and_exit_codes() {
        assert!(verdict(&rep(1.1), Stop::Completed).is_ok());
        let e = verdict(&rep(0.4), Stop::Completed).unwrap_err();
        assert_eq!(e.exit_code(), 6);
        assert!(e.to_string().contains("t1 0.40 s of 1.00 s"), "{e}");
        let e = verdict(&rep(1.1), Stop::Interrupted).unwrap_err();
        assert_eq!(e.exit_code(), 6);
        assert!(e
            .to_string()
            .contains("interrupted (Ctrl-C) after 58.0 s of the planned 55.0 s"));
        assert_eq!(
            verdict(&rep(1.1), Stop::TelemetryLost)
                .unwrap_err()
                .exit_code(),
            4
        );
    }
}
