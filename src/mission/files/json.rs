//! `isac-mission/1` JSON ([`write_mission_json`], [`read_mission_json`]): the
//! items as MISSION_ITEM_INT fields with the plan slots each came from, and a
//! header ([`MissionFile`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::common::{bad, read_text, write};
use crate::mission::built::{Mission, SlotRange};
use crate::mission::error::MissionError;
use crate::mission::item::MissionItem;
use crate::mission::options::{Autopilot, Finish};
use crate::scenario::Origin;

/// Format tag of the mission JSON file.
pub const MISSION_FORMAT: &str = "isac-mission/1";

/// One item of the mission JSON: the MISSION_ITEM_INT fields and the plan
/// slots `[first, last]` (1-based, or null) it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JsonItem {
    /// The item's MISSION_ITEM_INT fields.
    #[serde(flatten)]
    pub item: MissionItem,
    /// The plan slots it came from.
    pub slots: Option<SlotRange>,
}

/// The mission JSON file (`isac-mission/1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionFile {
    /// [`MISSION_FORMAT`].
    pub format: String,
    /// [`Mission::autopilot`].
    pub autopilot: Autopilot,
    /// [`Mission::scenario`].
    pub scenario: String,
    /// [`Mission::scheme`].
    pub scheme: String,
    /// [`Mission::home`].
    pub home: Origin,
    /// [`Mission::altitude_m`].
    pub altitude_m: f64,
    /// [`Mission::slot_s`].
    pub slot_s: f64,
    /// [`Mission::finish`].
    pub finish: Finish,
    /// [`Mission::cruise_speed_mps`].
    pub cruise_speed_mps: f64,
    /// [`Mission::merge_tolerance_mps`].
    pub merge_tolerance_mps: Option<f64>,
    /// [`Mission::speed_tolerance_mps`].
    pub speed_tolerance_mps: f64,
    /// [`Mission::acceptance_radius_m`].
    pub acceptance_radius_m: f64,
    /// Number of items (checked on reading).
    pub item_count: usize,
    /// [`Mission::max_merge_deviation_m`].
    pub max_merge_deviation_m: f64,
    /// [`Mission::notes`].
    #[serde(default)]
    pub notes: Vec<String>,
    /// The items with their slots.
    pub items: Vec<JsonItem>,
}

impl MissionFile {
    /// The file of a mission.
    pub fn from_mission(m: &Mission) -> MissionFile {
        MissionFile {
            format: MISSION_FORMAT.to_string(),
            autopilot: m.autopilot,
            scenario: m.scenario.clone(),
            scheme: m.scheme.clone(),
            home: m.home.clone(),
            altitude_m: m.altitude_m,
            slot_s: m.slot_s,
            finish: m.finish,
            cruise_speed_mps: m.cruise_speed_mps,
            merge_tolerance_mps: m.merge_tolerance_mps,
            speed_tolerance_mps: m.speed_tolerance_mps,
            acceptance_radius_m: m.acceptance_radius_m,
            item_count: m.items.len(),
            max_merge_deviation_m: m.max_merge_deviation_m,
            notes: m.notes.clone(),
            items: m
                .items
                .iter()
                .zip(&m.item_slots)
                .map(|(item, slots)| JsonItem {
                    item: item.clone(),
                    slots: *slots,
                })
                .collect(),
        }
    }

    /// The mission the file holds (unchecked; [`read_mission_json`] checks it).
    pub fn into_mission(self) -> Mission {
        let (items, item_slots) = self.items.into_iter().map(|j| (j.item, j.slots)).unzip();
        Mission {
            autopilot: self.autopilot,
            finish: self.finish,
            scenario: self.scenario,
            scheme: self.scheme,
            home: self.home,
            altitude_m: self.altitude_m,
            slot_s: self.slot_s,
            cruise_speed_mps: self.cruise_speed_mps,
            merge_tolerance_mps: self.merge_tolerance_mps,
            speed_tolerance_mps: self.speed_tolerance_mps,
            acceptance_radius_m: self.acceptance_radius_m,
            max_merge_deviation_m: self.max_merge_deviation_m,
            items,
            item_slots,
            notes: self.notes,
        }
    }
}

/// The `isac-mission/1` JSON text of a mission. Fails only if an f32 is not
/// finite (never for a mission of [`crate::mission::build_mission`]).
pub fn mission_json_string(mission: &Mission) -> Result<String, MissionError> {
    if let Some(it) = mission.items.iter().find(|it| {
        ![it.param1, it.param2, it.param3, it.param4, it.z]
            .iter()
            .all(|v| v.is_finite())
    }) {
        return Err(MissionError::InvalidPlan(format!(
            "item {} has a non-finite param, which JSON cannot carry",
            it.seq
        )));
    }
    let mut s = serde_json::to_string_pretty(&MissionFile::from_mission(mission))
        .map_err(|e| MissionError::InvalidPlan(e.to_string()))?;
    s.push('\n');
    Ok(s)
}

/// Writes the `isac-mission/1` JSON of a mission.
pub fn write_mission_json(mission: &Mission, path: &Path) -> Result<(), MissionError> {
    write(path, &mission_json_string(mission)?)
}

/// Reads an `isac-mission/1` file back and checks it ([`Mission::check`],
/// `item_count`).
pub fn read_mission_json(path: &Path) -> Result<Mission, MissionError> {
    parse_mission_json(&read_text(path)?, path)
}

/// Parses and checks `isac-mission/1` text ([`read_mission_json`]); `path`
/// names it in errors.
pub fn parse_mission_json(text: &str, path: &Path) -> Result<Mission, MissionError> {
    let file: MissionFile = serde_json::from_str(text).map_err(|e| {
        bad(
            path,
            format!("line {} column {}: {e}", e.line(), e.column()),
        )
    })?;
    if file.format != MISSION_FORMAT {
        return Err(bad(
            path,
            format!(
                "format is \"{}\", this tool reads \"{MISSION_FORMAT}\"",
                file.format
            ),
        ));
    }
    if file.item_count != file.items.len() {
        return Err(bad(
            path,
            format!(
                "item_count {} but {} items",
                file.item_count,
                file.items.len()
            ),
        ));
    }
    let mission = file.into_mission();
    mission.check().map_err(|m| bad(path, m))?;
    Ok(mission)
}
