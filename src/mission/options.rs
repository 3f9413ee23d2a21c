//! How to turn a plan into a mission: which autopilot ([`Autopilot`]), what
//! happens after the end point ([`Finish`]), and the tolerances and radius
//! of [`MissionOptions`].

use std::fmt;
use std::str::FromStr;

use mavlink::dialects::ardupilotmega::MavAutopilot;
use serde::{Deserialize, Serialize};

use super::error::MissionError;

/// Which autopilot the mission is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Autopilot {
    /// ArduPilot (Copter): home is item 0.
    Ardupilot,
    /// PX4: no home item.
    Px4,
}

impl Autopilot {
    /// `MAV_AUTOPILOT` id (QGC's `firmwareType`).
    pub fn mav_autopilot(self) -> u8 {
        let id = match self {
            Autopilot::Ardupilot => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            Autopilot::Px4 => MavAutopilot::MAV_AUTOPILOT_PX4,
        };
        id as u8
    }

    /// The flavour with this `MAV_AUTOPILOT` id.
    pub fn from_mav_autopilot(id: u64) -> Option<Autopilot> {
        [Autopilot::Ardupilot, Autopilot::Px4]
            .into_iter()
            .find(|a| u64::from(a.mav_autopilot()) == id)
    }

    /// Whether the uploaded mission carries the home position as item 0.
    pub fn has_home_item(self) -> bool {
        self == Autopilot::Ardupilot
    }

    /// The name on the command line and in files (`ardupilot`, `px4`).
    pub fn as_str(self) -> &'static str {
        match self {
            Autopilot::Ardupilot => "ardupilot",
            Autopilot::Px4 => "px4",
        }
    }
}

impl fmt::Display for Autopilot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Autopilot {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "ardupilot" => Ok(Autopilot::Ardupilot),
            "px4" => Ok(Autopilot::Px4),
            other => Err(format!("unknown autopilot \"{other}\" (ardupilot or px4)")),
        }
    }
}

/// What the vehicle does after the plan's end point.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Finish {
    /// No item: the vehicle hovers at the end point.
    #[default]
    Hold,
    /// NAV_LAND at the end point.
    Land,
    /// NAV_RETURN_TO_LAUNCH.
    Rtl,
}

impl Finish {
    /// The name on the command line and in files (`hold`, `land`, `rtl`).
    pub fn as_str(self) -> &'static str {
        match self {
            Finish::Hold => "hold",
            Finish::Land => "land",
            Finish::Rtl => "rtl",
        }
    }
}

impl fmt::Display for Finish {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Finish {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "hold" => Ok(Finish::Hold),
            "land" => Ok(Finish::Land),
            "rtl" => Ok(Finish::Rtl),
            other => Err(format!("unknown finish \"{other}\" (hold, land or rtl)")),
        }
    }
}

/// How to turn a plan into a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionOptions {
    /// The autopilot the items are for.
    pub autopilot: Autopilot,
    /// What follows the end point.
    pub finish: Finish,
    /// m/s: merge consecutive flying slots whose velocity vectors differ from
    /// the leg's first by less than this into one leg. None: a waypoint per slot.
    pub merge_tolerance: Option<f64>,
    /// m/s: a DO_CHANGE_SPEED is issued when the speed differs from the last
    /// commanded one by more than this (default 0.01).
    pub speed_tolerance: f64,
    /// WAYPOINT param2, metres (default 1).
    pub acceptance_radius_m: f64,
}

impl Default for MissionOptions {
    fn default() -> Self {
        MissionOptions {
            autopilot: Autopilot::Ardupilot,
            finish: Finish::Hold,
            merge_tolerance: None,
            speed_tolerance: 0.01,
            acceptance_radius_m: 1.0,
        }
    }
}

impl MissionOptions {
    /// Defaults for one autopilot.
    pub fn for_autopilot(autopilot: Autopilot) -> Self {
        MissionOptions {
            autopilot,
            ..Default::default()
        }
    }

    /// Every option finite and in range ([`MissionError::BadOptions`]).
    pub(crate) fn validate(&self) -> Result<(), MissionError> {
        if let Some(t) = self.merge_tolerance {
            if !t.is_finite() || t < 0.0 {
                return Err(MissionError::BadOptions(format!(
                    "merge tolerance {t} m/s must be a finite number >= 0"
                )));
            }
        }
        if !self.speed_tolerance.is_finite() || self.speed_tolerance < 0.0 {
            return Err(MissionError::BadOptions(format!(
                "speed tolerance {} m/s must be a finite number >= 0",
                self.speed_tolerance
            )));
        }
        let r = self.acceptance_radius_m;
        if !super::wire::fits_f32(r) || r < 0.0 {
            return Err(MissionError::BadOptions(format!(
                "acceptance radius {r} m must be a number >= 0 that fits MAVLink's float32"
            )));
        }
        if self.autopilot == Autopilot::Ardupilot && r > 255.0 {
            return Err(MissionError::BadOptions(format!(
                "acceptance radius {r} m: ArduPilot stores it in one byte (0-255 m)"
            )));
        }
        Ok(())
    }
}
