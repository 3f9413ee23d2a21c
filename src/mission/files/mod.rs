//! The mission as files ground stations load, and the project's readers for them.
//!
//! - [`qgc`]: QGroundControl `.plan` ([`write_qgc_plan`], [`read_qgc_plan`]);
//! - [`wpl`]: `QGC WPL 110` text for Mission Planner and MAVProxy/pymavlink
//!   ([`write_wpl`], [`read_wpl`]);
//! - [`json`]: `isac-mission/1` JSON ([`write_mission_json`],
//!   [`read_mission_json`]), which the upload command accepts as well as a
//!   plan.json ([`load_mission`]).
//!
//! Every file is written with [`crate::util::write_atomic`] (temporary file +
//! rename): a failure leaves no partial file, and a conversion error is raised
//! before anything is written.

mod common;
pub mod json;
pub mod qgc;
pub mod wpl;

use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use common::MAX_MISSION_FILE_BYTES;
use common::{bad, core_error, read_text_capped, write};
pub use json::{
    mission_json_string, parse_mission_json, read_mission_json, write_mission_json, JsonItem,
    MissionFile, MISSION_FORMAT,
};
pub use qgc::{parse_qgc_plan, qgc_plan_string, read_qgc_plan, write_qgc_plan, QgcPlan};
pub use wpl::{parse_wpl, read_wpl, wpl_string, write_wpl, WplFile};

use crate::mission::built::Mission;
use crate::mission::convert::build_mission;
use crate::mission::error::MissionError;
use crate::mission::options::MissionOptions;
use crate::plan::{Plan, MAX_PLAN_BYTES, PLAN_FORMAT};

/// Which file `export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ExportFormat {
    /// QGroundControl `.plan`.
    Plan,
    /// `QGC WPL 110` (Mission Planner, MAVProxy).
    Wpl,
    /// The items as `isac-mission/1` JSON.
    Json,
}

impl ExportFormat {
    /// The file-name ending [`export_all`] uses.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::Plan => "plan",
            ExportFormat::Wpl => "waypoints",
            ExportFormat::Json => "mission.json",
        }
    }
}

impl std::fmt::Display for ExportFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ExportFormat::Plan => "plan",
            ExportFormat::Wpl => "wpl",
            ExportFormat::Json => "json",
        })
    }
}

impl FromStr for ExportFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "plan" => Ok(ExportFormat::Plan),
            "wpl" | "waypoints" => Ok(ExportFormat::Wpl),
            "json" => Ok(ExportFormat::Json),
            other => Err(format!(
                "unknown export format \"{other}\" (plan, wpl or json)"
            )),
        }
    }
}

/// Writes `mission` in `format` to `path`.
pub fn export(mission: &Mission, format: ExportFormat, path: &Path) -> Result<(), MissionError> {
    write(path, &render(mission, format)?)
}

/// The file contents of `mission` in `format`.
pub fn render(mission: &Mission, format: ExportFormat) -> Result<String, MissionError> {
    Ok(match format {
        ExportFormat::Plan => qgc_plan_string(mission),
        ExportFormat::Wpl => wpl_string(mission),
        ExportFormat::Json => mission_json_string(mission)?,
    })
}

/// Writes `<stem>.plan`, `<stem>.waypoints` and `<stem>.mission.json` in
/// `dir` (for `plan ... --export DIR`) and returns their paths. All three are
/// rendered before the first is written.
pub fn export_all(mission: &Mission, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, MissionError> {
    let formats = [ExportFormat::Plan, ExportFormat::Wpl, ExportFormat::Json];
    let texts = formats
        .iter()
        .map(|f| render(mission, *f))
        .collect::<Result<Vec<_>, _>>()?;
    let mut paths = Vec::new();
    for (f, text) in formats.iter().zip(&texts) {
        let path = dir.join(format!("{stem}.{}", f.extension()));
        write(&path, text)?;
        paths.push(path);
    }
    Ok(paths)
}

/// Loads what an upload or export starts from: an `isac-mission/1` file (its
/// autopilot must be `opts.autopilot`; the other options are the file's) or an
/// `isac-plan/1` plan, converted with `opts`. The file is read once, at
/// most [`MAX_PLAN_BYTES`] (a mission file at most [`MAX_MISSION_FILE_BYTES`]).
pub fn load_mission(path: &Path, opts: &MissionOptions) -> Result<Mission, MissionError> {
    let text = read_text_capped(path, MAX_PLAN_BYTES)?;
    let doc: Value = serde_json::from_str(&text).map_err(|e| {
        bad(
            path,
            format!("line {} column {}: {e}", e.line(), e.column()),
        )
    })?;
    match doc["format"].as_str() {
        Some(MISSION_FORMAT) => {
            if text.len() as u64 > MAX_MISSION_FILE_BYTES {
                return Err(bad(
                    path,
                    format!(
                        "larger than {}, the limit for a mission file",
                        crate::util::size_text(MAX_MISSION_FILE_BYTES)
                    ),
                ));
            }
            let m = parse_mission_json(&text, path)?;
            if m.autopilot != opts.autopilot {
                return Err(bad(
                    path,
                    format!(
                        "this mission was made for {}, not {}; export it again with --autopilot {}",
                        m.autopilot, opts.autopilot, opts.autopilot
                    ),
                ));
            }
            Ok(m)
        }
        Some(PLAN_FORMAT) => {
            let plan = Plan::from_json(&text, path).map_err(|e| core_error(path, e))?;
            build_mission(&plan, opts)
        }
        Some(other) => Err(bad(
            path,
            format!("format \"{other}\" is neither \"{PLAN_FORMAT}\" nor \"{MISSION_FORMAT}\""),
        )),
        None => Err(bad(
            path,
            format!("no \"format\" field: neither a plan ({PLAN_FORMAT}) nor a mission ({MISSION_FORMAT})"),
        )),
    }
}

#[cfg(test)]
mod tests;
