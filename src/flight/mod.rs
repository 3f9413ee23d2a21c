//! A flown track held against its plan: the report of `isac-planner fly`.
//! No I/O: [`report`] takes the track (telemetry samples), the plan, the
//! mission that was flown and, optionally, the scenario.
//!
//! # What is compared, and the choices made
//!
//! - **The mission window.** The slot model starts at q_I already at the
//!   altitude H (q\[0\] = start, slot 1 flies from there). A real vehicle first
//!   takes off and climbs: that part is reported on its own (time, and energy
//!   at hover power as a lower bound) and left out of every comparison. The
//!   window starts at the first sample whose current item is past the TAKEOFF
//!   item and ends when the last item is reached (or at the last sample of an
//!   interrupted flight).
//! - **Sensing time** of target e: the time the vehicle spends *at rest*
//!   (horizontal speed ≤ [`ReportConfig::rest_speed_mps`], 0.5 m/s) within the
//!   hover radius D of the target (C7: |q − d_e| ≤ D in a sensing slot, whose
//!   v\[n\] = 0), within the window. Each sample counts for half the time to its
//!   neighbours (midpoint rule; a gap longer than 1 s counts 1 s at most).
//!   Planned: the target's sensing slots × δt. Without the scenario the target
//!   positions and radii are unknown: the centre is then the planned hover point
//!   (the sensing slots' q\[n−1\]) and the radius the mission's acceptance radius.
//! - **Sensing SNR** with the flown positions (C4, Γ_e = Σ_n c_e(q) aᴴ R\[n\] a
//!   with R\[n\] = Σ_k w_k w_kᴴ of the planned beams, [`sensing_snr`](crate::model::sensing::sensing_snr)): the
//!   at-rest-in-radius samples, in time order, are cut into pieces of δt; the
//!   i-th piece gets the beams of the target's i-th planned sensing slot, and
//!   each sample adds its SNR at the flown position and altitude times the
//!   fraction of δt it stands for (the echo accumulates over the dwell, so a
//!   slot's full contribution needs the full δt at rest). A planned slot
//!   without samples contributes nothing (the vehicle was not there to sense);
//!   time beyond the planned slots adds nothing (no beams were planned for
//!   it). Needs the scenario (RCS, β₀, σ_e², M, antenna spacing).
//! - **Flight time** of the window versus T = N·δt.
//! - **Energy**: Σ P(|v|)·Δt over the window with Zeng's P(V)
//!   ([`propulsion_power`](crate::model::power::propulsion_power), horizontal speed of the telemetry) versus the plan's
//!   propulsion energy Σ_n P(|v\[n\]|)·δt. Needs the scenario's rotor.
//! - **Path deviation**: the largest horizontal distance between a sample of
//!   the window and the planned path, the polyline q\[0\], q\[1\], …, q\[N\].
//! - **Gaps**: the report explains where the flight departs from the plan —
//!   time spent in takeoff, a start away from q_I, and where the vehicle fell
//!   behind the planned schedule (per slot: the time the slot's mission item
//!   completed versus n·δt), with the reason the slot model does not see
//!   (acceleration from rest, braking for a hover, the hover's arrival
//!   condition, slower cruise).

mod cause;
mod report;
mod track;

use serde::{Deserialize, Serialize};

pub use report::report;

/// One row of the track CSV (`shared/spec/cli.md`): header
/// `time_s,lat,lon,alt_m,x_m,y_m,speed_mps,item`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackSample {
    /// Seconds since the mission start command, in the vehicle's clock
    /// (`time_boot_ms`), so a simulator running faster than real time is
    /// measured in its own time.
    pub time_s: f64,
    /// Latitude, degrees (WGS84).
    pub lat: f64,
    /// Longitude, degrees (WGS84).
    pub lon: f64,
    /// Altitude above home (GLOBAL_POSITION_INT.relative_alt), the frame of H.
    pub alt_m: f64,
    /// East of the plan's origin, m.
    pub x_m: f64,
    /// North of the plan's origin, m.
    pub y_m: f64,
    /// Horizontal ground speed, m/s.
    pub speed_mps: f64,
    /// The mission's current sequence number (MISSION_CURRENT).
    pub item: u16,
}

/// Thresholds of the comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportConfig {
    /// At rest: horizontal speed at most this (m/s).
    pub rest_speed_mps: f64,
    /// Longest time one sample may stand for (s): telemetry gaps count no more.
    pub max_sample_s: f64,
}

impl Default for ReportConfig {
    fn default() -> Self {
        Self {
            rest_speed_mps: 0.5,
            max_sample_s: 1.0,
        }
    }
}

/// What happened at the end of the recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightEnd {
    /// The last item was reached.
    pub completed: bool,
    /// When (track time); None: use the last sample.
    pub time_s: Option<f64>,
}

/// One target's part of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetReport {
    /// The target's name.
    pub name: String,
    /// Planned sensing slots × δt.
    pub planned_s: f64,
    /// Time at rest within the radius.
    pub sensed_s: f64,
    /// The centre used (target position, or planned hover point).
    pub centre: [f64; 2],
    /// The radius used (D, or the acceptance radius), m.
    pub radius_m: f64,
    /// Planned Γ_e in dB (plan.json).
    pub planned_snr_db: f64,
    /// Γ_e with the flown positions and the planned beams, dB (needs the scenario).
    pub flown_snr_db: Option<f64>,
}

impl TargetReport {
    /// Less sensing time than planned.
    pub fn short(&self) -> bool {
        self.sensed_s + 1e-9 < self.planned_s
    }
}

/// Energy of the window versus the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyReport {
    /// Σ P(|v|)·Δt over the window, J.
    pub flown_j: f64,
    /// The plan's Σ_n P(|v\[n\]|)·δt, J.
    pub planned_j: f64,
    /// Takeoff and climb at hover power (a lower bound: climbing costs more).
    pub takeoff_j: f64,
    /// Time at rest in the window and its energy at P(0).
    pub at_rest_s: f64,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightReport {
    /// The last item was reached.
    pub completed: bool,
    /// Samples in the track.
    pub samples: usize,
    /// From the first sample to the start of the window (takeoff and climb).
    pub takeoff_s: f64,
    /// Length of the window.
    pub flight_time_s: f64,
    /// T = N·δt.
    pub planned_time_s: f64,
    /// Per target of the plan.
    pub targets: Vec<TargetReport>,
    /// Energy (needs the scenario).
    pub energy: Option<EnergyReport>,
    /// Largest distance from the planned path, m, and when.
    pub max_deviation_m: f64,
    /// When the largest distance was seen (track time), s.
    pub max_deviation_at_s: f64,
    /// Largest lag behind the planned schedule, s, and after which slot.
    pub max_lag_s: f64,
    /// The slot after which the largest lag was seen.
    pub max_lag_slot: Option<usize>,
    /// Explanations of the differences.
    pub gaps: Vec<String>,
    /// What could not be compared and why.
    pub notes: Vec<String>,
}

impl FlightReport {
    /// The targets that got less sensing time than planned.
    pub fn short_targets(&self) -> Vec<&TargetReport> {
        self.targets.iter().filter(|t| t.short()).collect()
    }

    /// Relative difference of the flight time from T.
    pub fn time_error(&self) -> f64 {
        (self.flight_time_s - self.planned_time_s) / self.planned_time_s
    }
}

impl std::fmt::Display for FlightReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "flight {} ({} samples); takeoff and climb {:.1} s (not in the plan)",
            if self.completed {
                "completed"
            } else {
                "INTERRUPTED"
            },
            self.samples,
            self.takeoff_s
        )?;
        writeln!(
            f,
            "  flight time {:.1} s vs T = {:.1} s ({:+.1} %)",
            self.flight_time_s,
            self.planned_time_s,
            100.0 * self.time_error()
        )?;
        for t in &self.targets {
            write!(
                f,
                "  target {}: at rest within {:.1} m for {:.2} s vs {:.2} s planned{}",
                t.name,
                t.radius_m,
                t.sensed_s,
                t.planned_s,
                if t.short() { " — SHORT" } else { "" }
            )?;
            match t.flown_snr_db {
                Some(db) => writeln!(
                    f,
                    "; SNR {:.3} dB flown vs {:.3} dB planned",
                    db, t.planned_snr_db
                )?,
                None => writeln!(f)?,
            }
        }
        if let Some(e) = &self.energy {
            writeln!(
                f,
                "  propulsion energy {:.1} J flown vs {:.1} J planned ({:+.1} %); takeoff ≥ {:.1} J not in the plan; {:.1} s at rest",
                e.flown_j,
                e.planned_j,
                100.0 * (e.flown_j - e.planned_j) / e.planned_j,
                e.takeoff_j,
                e.at_rest_s
            )?;
        }
        writeln!(
            f,
            "  largest distance from the planned path {:.2} m (at {:.1} s); largest lag behind the schedule {:.2} s{}",
            self.max_deviation_m,
            self.max_deviation_at_s,
            self.max_lag_s,
            self.max_lag_slot
                .map_or(String::new(), |n| format!(" (after slot {n})"))
        )?;
        for g in &self.gaps {
            writeln!(f, "  gap: {g}")?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
