//! QGroundControl `.plan` ([`write_qgc_plan`], [`read_qgc_plan`]): JSON,
//! `fileType "Plan"`, mission version 2, every item a `SimpleItem` with its 7
//! params (param1–4, latitude, longitude, altitude; NaN → null), read and
//! written through the serde structs [`PlanFile`], [`QgcMission`] and
//! [`SimpleItem`]. QGC keeps home in `plannedHomePosition`, never as an item,
//! and adds it as seq 0 when it uploads to ArduPilot; so the file's items
//! start at the TAKEOFF for both flavours and `doJumpId` is 1-based, as QGC
//! writes it (= ArduPilot's seq).
//!
//! The structs' fields are declared in the byte order of their JSON keys, so
//! the file lists them sorted, as QGC's own files and earlier versions of
//! this tool do.

use std::path::Path;

use mavlink::dialects::ardupilotmega::{MavFrame, MavType};
use serde::{Deserialize, Serialize};

use super::common::{bad, home_item, read_text, write};
use crate::mission::built::Mission;
use crate::mission::error::MissionError;
use crate::mission::geodesy::{deg_to_e7, e7_to_deg};
use crate::mission::item::{MissionItem, MAV_MISSION_TYPE_MISSION};
use crate::mission::options::Autopilot;
use crate::mission::wire::fits_f32;
use crate::scenario::Origin;

/// QGC `vehicleType` (MAV_TYPE_QUADROTOR).
pub const QGC_VEHICLE_TYPE_QUADROTOR: u8 = MavType::MAV_TYPE_QUADROTOR as u8;

/// QGC's `AltitudeMode` for MAV_FRAME_GLOBAL_RELATIVE_ALT (AltitudeModeRelative).
pub const QGC_ALTITUDE_MODE_RELATIVE: u8 = 1;
/// QGC's `AltitudeMode` for MAV_FRAME_GLOBAL (AltitudeModeAbsolute).
pub const QGC_ALTITUDE_MODE_ABSOLUTE: u8 = 2;

/// A `.plan` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// `"Plan"`.
    #[serde(rename = "fileType", default)]
    pub file_type: String,
    /// The geofence (always empty here).
    #[serde(rename = "geoFence", default)]
    pub geo_fence: GeoFence,
    /// Who wrote the file.
    #[serde(rename = "groundStation", default)]
    pub ground_station: String,
    /// The mission (None when the file has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission: Option<QgcMission>,
    /// The rally points (always empty here).
    #[serde(rename = "rallyPoints", default)]
    pub rally_points: RallyPoints,
    /// File format version (1).
    #[serde(default)]
    pub version: u32,
}

/// `geoFence`: not used by this tool, kept as QGC's JSON.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GeoFence {
    /// Circular fences.
    #[serde(default)]
    pub circles: Vec<serde_json::Value>,
    /// Polygon fences.
    #[serde(default)]
    pub polygons: Vec<serde_json::Value>,
    /// Section version (2).
    #[serde(default)]
    pub version: u32,
}

/// `rallyPoints`: not used by this tool, kept as QGC's JSON.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RallyPoints {
    /// The points.
    #[serde(default)]
    pub points: Vec<serde_json::Value>,
    /// Section version (2).
    #[serde(default)]
    pub version: u32,
}

fn unknown_speed() -> f64 {
    f64::NAN
}

/// The `mission` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QgcMission {
    /// Cruise speed, m/s (NaN when the file has none).
    #[serde(rename = "cruiseSpeed", default = "unknown_speed")]
    pub cruise_speed: f64,
    /// `MAV_AUTOPILOT` (3 ArduPilot, 12 PX4).
    #[serde(rename = "firmwareType")]
    pub firmware_type: u64,
    /// QGC's altitude mode of the whole plan.
    #[serde(rename = "globalPlanAltitudeMode", default)]
    pub global_plan_altitude_mode: u8,
    /// Hover speed, m/s (NaN when the file has none).
    #[serde(rename = "hoverSpeed", default = "unknown_speed")]
    pub hover_speed: f64,
    /// The items.
    pub items: Vec<QgcItem>,
    /// Home: latitude, longitude (deg), altitude AMSL (m).
    #[serde(rename = "plannedHomePosition")]
    pub planned_home_position: [f64; 3],
    /// `MAV_TYPE` (0 when the file has none).
    #[serde(rename = "vehicleType", default)]
    pub vehicle_type: u64,
    /// Section version (2).
    #[serde(default)]
    pub version: u32,
}

/// One item of `mission.items`: a `SimpleItem`, or another kind (a survey, a
/// structure scan, ...) this tool does not read.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type")]
pub enum QgcItem {
    /// A plain MAVLink mission item.
    SimpleItem(SimpleItem),
    /// Any other item type.
    #[serde(other)]
    Unsupported,
}

impl Serialize for QgcItem {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            QgcItem::SimpleItem(item) => item.serialize(s),
            QgcItem::Unsupported => Err(serde::ser::Error::custom("only SimpleItems are written")),
        }
    }
}

/// The `type` of a [`SimpleItem`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub enum SimpleItemType {
    /// `"SimpleItem"`.
    #[default]
    SimpleItem,
}

/// A `SimpleItem`: one MAVLink mission item with its 7 params.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimpleItem {
    /// Terrain altitude (null: none), written for items with a position.
    #[serde(
        rename = "AMSLAltAboveTerrain",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub amsl_alt_above_terrain: Option<Option<f64>>,
    /// The altitude (param 7), written for items with a position.
    #[serde(rename = "Altitude", default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<Option<f64>>,
    /// QGC's altitude mode, written for items with a position.
    #[serde(
        rename = "AltitudeMode",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub altitude_mode: Option<u8>,
    /// MAVLink `autocontinue`.
    #[serde(rename = "autoContinue")]
    pub auto_continue: bool,
    /// `MAV_CMD`.
    pub command: u16,
    /// 1-based item number.
    #[serde(rename = "doJumpId", default)]
    pub do_jump_id: usize,
    /// `MAV_FRAME`.
    pub frame: u8,
    /// param1–4, latitude, longitude (deg), altitude; null for NaN.
    pub params: Vec<Option<f64>>,
    /// Always `"SimpleItem"`.
    #[serde(rename = "type", skip_deserializing)]
    pub kind: SimpleItemType,
}

/// An f32 as the shortest decimal that reads back to the same f32 (NaN → null).
pub(crate) fn f32_json(v: f32) -> Option<f64> {
    v.is_finite()
        .then(|| v.to_string().parse().expect("f32 Display parses"))
}

impl SimpleItem {
    /// The file's item `k` (0-based) for a mission item.
    fn of(k: usize, it: &MissionItem) -> SimpleItem {
        let positioned = it.has_position();
        let mode = if it.in_frame(MavFrame::MAV_FRAME_GLOBAL) {
            QGC_ALTITUDE_MODE_ABSOLUTE
        } else {
            QGC_ALTITUDE_MODE_RELATIVE
        };
        SimpleItem {
            amsl_alt_above_terrain: positioned.then_some(None),
            altitude: positioned.then(|| f32_json(it.z)),
            altitude_mode: positioned.then_some(mode),
            auto_continue: it.autocontinue != 0,
            command: it.command,
            do_jump_id: k + 1,
            frame: it.frame,
            params: vec![
                f32_json(it.param1),
                f32_json(it.param2),
                f32_json(it.param3),
                f32_json(it.param4),
                Some(e7_to_deg(it.x)),
                Some(e7_to_deg(it.y)),
                f32_json(it.z),
            ],
            kind: SimpleItemType::SimpleItem,
        }
    }

    /// The mission item of file item `k` (seq k, current 0), or what is wrong.
    pub(crate) fn to_item(&self, k: usize) -> Result<MissionItem, String> {
        if self.params.len() != 7 {
            return Err("params is not an array of 7".into());
        }
        for (i, v) in self.params.iter().enumerate() {
            if v.is_some_and(|x| i != 4 && i != 5 && !fits_f32(x)) {
                return Err(format!(
                    "params[{i}] = {:e} does not fit MAVLink's float32",
                    v.unwrap_or_default()
                ));
            }
        }
        let p = |i: usize| self.params[i].map_or(f32::NAN, |x| x as f32);
        let deg = |v: Option<f64>| match v {
            None => Some(0),
            Some(d) => deg_to_e7(d),
        };
        Ok(MissionItem {
            seq: u16::try_from(k).map_err(|_| "too many items".to_string())?,
            frame: self.frame,
            command: self.command,
            current: 0,
            autocontinue: u8::from(self.auto_continue),
            param1: p(0),
            param2: p(1),
            param3: p(2),
            param4: p(3),
            x: deg(self.params[4]).ok_or("bad latitude")?,
            y: deg(self.params[5]).ok_or("bad longitude")?,
            z: p(6),
            mission_type: MAV_MISSION_TYPE_MISSION,
        })
    }
}

/// The items a `.plan` file lists: the mission's items without ArduPilot's
/// home item 0.
fn file_items(mission: &Mission) -> &[MissionItem] {
    if mission.autopilot.has_home_item() {
        &mission.items[1..]
    } else {
        &mission.items[..]
    }
}

impl PlanFile {
    /// The `.plan` of a mission.
    pub fn of(mission: &Mission) -> PlanFile {
        let home = &mission.home;
        PlanFile {
            file_type: "Plan".into(),
            geo_fence: GeoFence {
                version: 2,
                ..GeoFence::default()
            },
            ground_station: "isac-planner".into(),
            mission: Some(QgcMission {
                cruise_speed: mission.cruise_speed_mps,
                firmware_type: mission.autopilot.mav_autopilot().into(),
                global_plan_altitude_mode: QGC_ALTITUDE_MODE_RELATIVE,
                hover_speed: mission.cruise_speed_mps,
                items: file_items(mission)
                    .iter()
                    .enumerate()
                    .map(|(k, it)| QgcItem::SimpleItem(SimpleItem::of(k, it)))
                    .collect(),
                planned_home_position: [home.lat_deg, home.lon_deg, home.alt_amsl_m],
                vehicle_type: QGC_VEHICLE_TYPE_QUADROTOR.into(),
                version: 2,
            }),
            rally_points: RallyPoints {
                version: 2,
                ..RallyPoints::default()
            },
            version: 1,
        }
    }
}

/// The QGroundControl `.plan` text of a mission (4-space indent, final newline).
pub fn qgc_plan_string(mission: &Mission) -> String {
    let mut out = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(b"    ");
    let mut ser = serde_json::Serializer::with_formatter(&mut out, fmt);
    PlanFile::of(mission)
        .serialize(&mut ser)
        .expect("a plan file serialises");
    let mut s = String::from_utf8(out).expect("serde_json writes UTF-8");
    s.push('\n');
    s
}

/// Writes the QGroundControl `.plan` of a mission.
pub fn write_qgc_plan(mission: &Mission, path: &Path) -> Result<(), MissionError> {
    write(path, &qgc_plan_string(mission))
}

/// A `.plan` file as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct QgcPlan {
    /// From `firmwareType` (3 ArduPilot, 12 PX4).
    pub autopilot: Autopilot,
    /// `vehicleType` (`MAV_TYPE`).
    pub vehicle_type: u64,
    /// `cruiseSpeed`, m/s.
    pub cruise_speed_mps: f64,
    /// `hoverSpeed`, m/s.
    pub hover_speed_mps: f64,
    /// `plannedHomePosition`.
    pub home: Origin,
    /// The file's items in order, seq 0.. in file order, current 0.
    pub items: Vec<MissionItem>,
}

impl QgcPlan {
    /// The items as the vehicle gets them: for ArduPilot the home item first
    /// (as QGC uploads it), then the file's items; seq from 0, seq 0 current.
    pub fn mission_items(&self) -> Vec<MissionItem> {
        let mut v = Vec::new();
        if self.autopilot.has_home_item() {
            v.push(home_item(&self.home));
        }
        v.extend(self.items.iter().cloned());
        for (i, it) in v.iter_mut().enumerate() {
            it.seq = i as u16;
            it.current = u8::from(i == 0);
        }
        v
    }
}

/// Reads a QGroundControl `.plan` file (SimpleItems only).
pub fn read_qgc_plan(path: &Path) -> Result<QgcPlan, MissionError> {
    parse_qgc_plan(&read_text(path)?, path)
}

/// Parses QGroundControl `.plan` text ([`read_qgc_plan`]); `path` names it
/// in errors.
pub fn parse_qgc_plan(text: &str, path: &Path) -> Result<QgcPlan, MissionError> {
    let file: PlanFile = serde_json::from_str(text).map_err(|e| {
        if e.is_syntax() || e.is_eof() {
            bad(
                path,
                format!("not JSON: line {} column {}: {e}", e.line(), e.column()),
            )
        } else {
            // A field missing or of the wrong type; serde names it and where.
            bad(path, format!("not a QGroundControl plan: {e}"))
        }
    })?;
    if file.file_type != "Plan" {
        return Err(bad(
            path,
            "not a QGroundControl plan (fileType is not \"Plan\")",
        ));
    }
    let m = file
        .mission
        .ok_or_else(|| bad(path, "no \"mission\" object"))?;
    let fw = m.firmware_type;
    let autopilot = Autopilot::from_mav_autopilot(fw).ok_or_else(|| {
        bad(
            path,
            format!("mission.firmwareType {fw} is neither ArduPilot (3) nor PX4 (12)"),
        )
    })?;
    let [lat_deg, lon_deg, alt_amsl_m] = m.planned_home_position;
    let items = m
        .items
        .iter()
        .enumerate()
        .map(|(k, it)| {
            let e = |msg: &str| bad(path, format!("mission.items[{k}]: {msg}"));
            match it {
                QgcItem::SimpleItem(s) => s.to_item(k).map_err(|msg| e(&msg)),
                QgcItem::Unsupported => Err(e("only SimpleItems are supported")),
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(QgcPlan {
        autopilot,
        vehicle_type: m.vehicle_type,
        cruise_speed_mps: m.cruise_speed,
        hover_speed_mps: m.hover_speed,
        home: Origin {
            lat_deg,
            lon_deg,
            alt_amsl_m,
        },
        items,
    })
}
