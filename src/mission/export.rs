//! The mission as files ground stations load, and the project's readers for them.
//!
//! - QGroundControl `.plan` ([`write_qgc_plan`], [`read_qgc_plan`]): JSON,
//!   `fileType "Plan"`, mission version 2, every item a `SimpleItem` with its
//!   7 params (param1–4, latitude, longitude, altitude; NaN → null). QGC keeps
//!   home in `plannedHomePosition`, never as an item, and adds it as seq 0 when
//!   it uploads to ArduPilot; so the file's items start at the TAKEOFF for both
//!   flavours (ArduPilot's home item 0 is not written as an item) and
//!   `doJumpId` is 1-based, as QGC writes it (= ArduPilot's seq).
//! - `QGC WPL 110` text ([`write_wpl`], [`read_wpl`]), for Mission Planner and
//!   MAVProxy/pymavlink: one line of 12 TAB-separated columns per item,
//!   `seq current frame command p1 p2 p3 p4 lat lon alt autocontinue`. Line 0
//!   is always the home position (seq 0, current 1 as Mission Planner writes
//!   it, frame 0 GLOBAL, NAV_WAYPOINT, AMSL altitude), for both flavours: for
//!   ArduPilot the lines are exactly the mission's items; for PX4 the mission's
//!   items follow as seq 1.. (current 0), so drop line 0 and renumber to get
//!   PX4's mission ([`WplFile::mission_items`]). Latitude/longitude carry 8
//!   decimals (pymavlink's own writer keeps only 6, ~10 cm); params and
//!   altitudes are written so that they read back to the same f32.
//! - `isac-mission/1` JSON ([`write_mission_json`], [`read_mission_json`]): the
//!   items as MISSION_ITEM_INT fields with the plan slots each came from, and a
//!   header. The upload command accepts this file as well as a plan.json
//!   ([`load_mission`]).
//!
//! Every file is written with [`crate::util::write_atomic`] (temporary file +
//! rename): a failure leaves no partial file, and a conversion error is raised
//! before anything is written.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::convert::{
    build_mission, item_has_position, Autopilot, Finish, Mission, MissionOptions, SlotRange,
};
use super::error::MissionError;
use super::geodesy::{deg_to_e7, e7_to_deg};
use super::item::*;
use crate::plan::{Plan, PLAN_FORMAT};
use crate::scenario::Origin;

/// Format tag of the mission JSON file.
pub const MISSION_FORMAT: &str = "isac-mission/1";

/// QGC `vehicleType` (MAV_TYPE_QUADROTOR).
pub const QGC_VEHICLE_TYPE_QUADROTOR: u8 = 2;

/// QGC's `AltitudeMode` for MAV_FRAME_GLOBAL_RELATIVE_ALT (AltitudeModeRelative).
pub const QGC_ALTITUDE_MODE_RELATIVE: u8 = 1;
/// QGC's `AltitudeMode` for MAV_FRAME_GLOBAL (AltitudeModeAbsolute).
pub const QGC_ALTITUDE_MODE_ABSOLUTE: u8 = 2;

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

fn write(path: &Path, text: &str) -> Result<(), MissionError> {
    crate::util::write_atomic(path, text.as_bytes()).map_err(|e| MissionError::from_crate(path, e))
}

fn read_text(path: &Path) -> Result<String, MissionError> {
    std::fs::read_to_string(path).map_err(|e| MissionError::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

fn bad(path: &Path, message: impl Into<String>) -> MissionError {
    MissionError::BadFile {
        path: path.to_path_buf(),
        message: message.into(),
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

// ---------------------------------------------------------------- numbers

/// An f32 as the shortest decimal that reads back to the same f32 (NaN → null).
fn f32_json(v: f32) -> Value {
    if v.is_finite() {
        let d: f64 = v.to_string().parse().expect("f32 Display parses");
        json!(d)
    } else {
        Value::Null
    }
}

fn json_f32(v: &Value) -> Option<f32> {
    match v {
        Value::Null => Some(f32::NAN),
        Value::Number(n) => n.as_f64().map(|x| x as f32),
        _ => None,
    }
}

fn e7_json(v: i32) -> Value {
    json!(e7_to_deg(v))
}

/// An f32 for a WPL column: 6 decimals when that reads back exactly (Mission
/// Planner's look), else the shortest exact decimal.
fn f32_wpl(v: f32) -> String {
    if v.is_nan() {
        return "nan".to_string();
    }
    let s = format!("{v:.6}");
    if s.parse::<f32>().ok() == Some(v) {
        s
    } else {
        v.to_string()
    }
}

fn e7_wpl(v: i32) -> String {
    format!("{:.8}", e7_to_deg(v))
}

// ------------------------------------------------------------- QGC .plan

fn home_item(home: &Origin) -> MissionItem {
    MissionItem {
        seq: 0,
        frame: MAV_FRAME_GLOBAL,
        command: MAV_CMD_NAV_WAYPOINT,
        current: 1,
        autocontinue: 1,
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: 0.0,
        x: deg_to_e7(home.lat_deg).unwrap_or(0),
        y: deg_to_e7(home.lon_deg).unwrap_or(0),
        z: home.alt_amsl_m as f32,
        mission_type: MAV_MISSION_TYPE_MISSION,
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

/// The QGroundControl `.plan` text of a mission.
pub fn qgc_plan_string(mission: &Mission) -> String {
    let items: Vec<Value> = file_items(mission)
        .iter()
        .enumerate()
        .map(|(k, it)| {
            let mut obj = json!({
                "type": "SimpleItem",
                "autoContinue": it.autocontinue != 0,
                "command": it.command,
                "doJumpId": k + 1,
                "frame": it.frame,
                "params": [
                    f32_json(it.param1),
                    f32_json(it.param2),
                    f32_json(it.param3),
                    f32_json(it.param4),
                    e7_json(it.x),
                    e7_json(it.y),
                    f32_json(it.z),
                ],
            });
            if item_has_position(it) {
                let mode = if it.frame == MAV_FRAME_GLOBAL {
                    QGC_ALTITUDE_MODE_ABSOLUTE
                } else {
                    QGC_ALTITUDE_MODE_RELATIVE
                };
                obj["Altitude"] = f32_json(it.z);
                obj["AltitudeMode"] = json!(mode);
                obj["AMSLAltAboveTerrain"] = Value::Null;
            }
            obj
        })
        .collect();
    let doc = json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "isac-planner",
        "mission": {
            "version": 2,
            "firmwareType": mission.autopilot.mav_autopilot(),
            "vehicleType": QGC_VEHICLE_TYPE_QUADROTOR,
            "cruiseSpeed": mission.cruise_speed_mps,
            "hoverSpeed": mission.cruise_speed_mps,
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE_RELATIVE,
            "plannedHomePosition": [mission.home.lat_deg, mission.home.lon_deg, mission.home.alt_amsl_m],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    });
    let mut out = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(b"    ");
    let mut ser = serde_json::Serializer::with_formatter(&mut out, fmt);
    doc.serialize(&mut ser).expect("a JSON value serialises");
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
    pub vehicle_type: u64,
    pub cruise_speed_mps: f64,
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
    let text = read_text(path)?;
    let doc: Value = serde_json::from_str(&text).map_err(|e| {
        bad(
            path,
            format!("not JSON: line {} column {}: {e}", e.line(), e.column()),
        )
    })?;
    if doc["fileType"] != "Plan" {
        return Err(bad(
            path,
            "not a QGroundControl plan (fileType is not \"Plan\")",
        ));
    }
    let m = &doc["mission"];
    if !m.is_object() {
        return Err(bad(path, "no \"mission\" object"));
    }
    let num = |v: &Value, what: &str| -> Result<f64, MissionError> {
        v.as_f64()
            .ok_or_else(|| bad(path, format!("mission.{what} is missing or not a number")))
    };
    let fw = m["firmwareType"]
        .as_u64()
        .ok_or_else(|| bad(path, "mission.firmwareType is missing"))?;
    let autopilot = Autopilot::from_mav_autopilot(fw).ok_or_else(|| {
        bad(
            path,
            format!("mission.firmwareType {fw} is neither ArduPilot (3) nor PX4 (12)"),
        )
    })?;
    let home = match m["plannedHomePosition"].as_array() {
        Some(a) if a.len() == 3 => Origin {
            lat_deg: num(&a[0], "plannedHomePosition[0]")?,
            lon_deg: num(&a[1], "plannedHomePosition[1]")?,
            alt_amsl_m: num(&a[2], "plannedHomePosition[2]")?,
        },
        _ => {
            return Err(bad(
                path,
                "mission.plannedHomePosition is not [lat, lon, alt]",
            ))
        }
    };
    let raw = m["items"]
        .as_array()
        .ok_or_else(|| bad(path, "mission.items is missing"))?;
    let mut items = Vec::with_capacity(raw.len());
    for (k, it) in raw.iter().enumerate() {
        let e = |msg: &str| bad(path, format!("mission.items[{k}]: {msg}"));
        if it["type"] != "SimpleItem" {
            return Err(e("only SimpleItems are supported"));
        }
        let params = it["params"]
            .as_array()
            .filter(|p| p.len() == 7)
            .ok_or_else(|| e("params is not an array of 7"))?;
        let p: Vec<f32> = params
            .iter()
            .map(json_f32)
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| e("a param is not a number or null"))?;
        let deg = |v: &Value| -> Option<i32> {
            match v {
                Value::Null => Some(0),
                v => v.as_f64().and_then(deg_to_e7),
            }
        };
        let x = deg(&params[4]).ok_or_else(|| e("bad latitude"))?;
        let y = deg(&params[5]).ok_or_else(|| e("bad longitude"))?;
        let command = it["command"]
            .as_u64()
            .and_then(|c| u16::try_from(c).ok())
            .ok_or_else(|| e("command is missing"))?;
        let frame = it["frame"]
            .as_u64()
            .and_then(|c| u8::try_from(c).ok())
            .ok_or_else(|| e("frame is missing"))?;
        let auto = it["autoContinue"]
            .as_bool()
            .ok_or_else(|| e("autoContinue is missing"))?;
        items.push(MissionItem {
            seq: u16::try_from(k).map_err(|_| e("too many items"))?,
            frame,
            command,
            current: 0,
            autocontinue: u8::from(auto),
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            x,
            y,
            z: p[6],
            mission_type: MAV_MISSION_TYPE_MISSION,
        });
    }
    Ok(QgcPlan {
        autopilot,
        vehicle_type: m["vehicleType"].as_u64().unwrap_or(0),
        cruise_speed_mps: m["cruiseSpeed"].as_f64().unwrap_or(f64::NAN),
        hover_speed_mps: m["hoverSpeed"].as_f64().unwrap_or(f64::NAN),
        home,
        items,
    })
}

// ------------------------------------------------------------ QGC WPL 110

/// The lines of a WPL file: home, then the mission's items (see the module
/// documentation).
fn wpl_lines(mission: &Mission) -> Vec<MissionItem> {
    if mission.autopilot.has_home_item() {
        mission.items.clone()
    } else {
        let mut v = vec![home_item(&mission.home)];
        v.extend(mission.items.iter().map(|it| MissionItem {
            seq: it.seq + 1,
            current: 0,
            ..it.clone()
        }));
        v
    }
}

/// The `QGC WPL 110` text of a mission.
pub fn wpl_string(mission: &Mission) -> String {
    let mut s = String::from("QGC WPL 110\n");
    for (i, it) in wpl_lines(mission).iter().enumerate() {
        writeln!(
            s,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
            i,
            it.current,
            it.frame,
            it.command,
            f32_wpl(it.param1),
            f32_wpl(it.param2),
            f32_wpl(it.param3),
            f32_wpl(it.param4),
            e7_wpl(it.x),
            e7_wpl(it.y),
            f32_wpl(it.z),
            it.autocontinue
        )
        .expect("writing to a String");
    }
    s
}

/// Writes the `QGC WPL 110` file of a mission.
pub fn write_wpl(mission: &Mission, path: &Path) -> Result<(), MissionError> {
    write(path, &wpl_string(mission))
}

/// A WPL file as read back: its lines as items (line 0 = home).
#[derive(Debug, Clone, PartialEq)]
pub struct WplFile {
    pub lines: Vec<MissionItem>,
}

impl WplFile {
    /// Line 0's position (the home).
    pub fn home(&self) -> Option<Origin> {
        self.lines.first().map(|h| Origin {
            lat_deg: e7_to_deg(h.x),
            lon_deg: e7_to_deg(h.y),
            alt_amsl_m: h.z as f64,
        })
    }

    /// The mission as `autopilot` gets it: ArduPilot all lines; PX4 the lines
    /// after the home line, renumbered from 0 with seq 0 current.
    pub fn mission_items(&self, autopilot: Autopilot) -> Vec<MissionItem> {
        let mut v: Vec<MissionItem> = if autopilot.has_home_item() {
            self.lines.clone()
        } else {
            self.lines.iter().skip(1).cloned().collect()
        };
        for (i, it) in v.iter_mut().enumerate() {
            it.seq = i as u16;
            it.current = u8::from(i == 0);
        }
        v
    }
}

/// Reads a `QGC WPL 110` file ('#' comment lines and blank lines skipped).
pub fn read_wpl(path: &Path) -> Result<WplFile, MissionError> {
    let text = read_text(path)?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("QGC WPL 110") {
        return Err(bad(path, "first line is not \"QGC WPL 110\""));
    }
    let mut out = Vec::new();
    for (ln, line) in lines.enumerate() {
        let lineno = ln + 2;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split('\t').collect();
        if cols.len() != 12 {
            return Err(bad(
                path,
                format!(
                    "line {lineno}: {} TAB-separated columns, not 12",
                    cols.len()
                ),
            ));
        }
        let e = |what: &str| bad(path, format!("line {lineno}: bad {what}"));
        let int = |i: usize, what: &str| cols[i].trim().parse::<i64>().map_err(|_| e(what));
        let flt = |i: usize, what: &str| cols[i].trim().parse::<f64>().map_err(|_| e(what));
        let to = |v: i64, what: &str| -> Result<u16, MissionError> {
            u16::try_from(v).map_err(|_| e(what))
        };
        out.push(MissionItem {
            seq: to(int(0, "seq")?, "seq")?,
            current: to(int(1, "current")?, "current")? as u8,
            frame: to(int(2, "frame")?, "frame")? as u8,
            command: to(int(3, "command")?, "command")?,
            param1: flt(4, "param1")? as f32,
            param2: flt(5, "param2")? as f32,
            param3: flt(6, "param3")? as f32,
            param4: flt(7, "param4")? as f32,
            x: deg_to_e7(flt(8, "latitude")?).ok_or_else(|| e("latitude"))?,
            y: deg_to_e7(flt(9, "longitude")?).ok_or_else(|| e("longitude"))?,
            z: flt(10, "altitude")? as f32,
            autocontinue: to(int(11, "autocontinue")?, "autocontinue")? as u8,
            mission_type: MAV_MISSION_TYPE_MISSION,
        });
    }
    Ok(WplFile { lines: out })
}

// ------------------------------------------------------- isac-mission/1

/// One item of the mission JSON: the MISSION_ITEM_INT fields and the plan
/// slots `[first, last]` (1-based, or null) it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JsonItem {
    #[serde(flatten)]
    pub item: MissionItem,
    pub slots: Option<SlotRange>,
}

/// The mission JSON file (`isac-mission/1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionFile {
    pub format: String,
    pub autopilot: Autopilot,
    pub scenario: String,
    pub scheme: String,
    pub home: Origin,
    pub altitude_m: f64,
    pub slot_s: f64,
    pub finish: Finish,
    pub cruise_speed_mps: f64,
    pub merge_tolerance_mps: Option<f64>,
    pub speed_tolerance_mps: f64,
    pub acceptance_radius_m: f64,
    pub item_count: usize,
    pub max_merge_deviation_m: f64,
    #[serde(default)]
    pub notes: Vec<String>,
    pub items: Vec<JsonItem>,
}

impl MissionFile {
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
/// finite (never for a mission of [`build_mission`]).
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
    let text = read_text(path)?;
    let file: MissionFile = serde_json::from_str(&text).map_err(|e| {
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

/// Loads what an upload or export starts from: an `isac-mission/1` file (its
/// autopilot must be `opts.autopilot`; the other options are the file's) or an
/// `isac-plan/1` plan, converted with `opts`.
pub fn load_mission(path: &Path, opts: &MissionOptions) -> Result<Mission, MissionError> {
    let text = read_text(path)?;
    let doc: Value = serde_json::from_str(&text).map_err(|e| {
        bad(
            path,
            format!("line {} column {}: {e}", e.line(), e.column()),
        )
    })?;
    match doc["format"].as_str() {
        Some(MISSION_FORMAT) => {
            let m = read_mission_json(path)?;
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
            let plan = Plan::from_path(path).map_err(|e| MissionError::from_crate(path, e))?;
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
mod tests {
    use super::super::convert::tests::{huge_plan, small_plan};
    use super::*;

    fn missions() -> Vec<Mission> {
        let mut v = vec![];
        for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
            for finish in [Finish::Hold, Finish::Land, Finish::Rtl] {
                let o = MissionOptions {
                    autopilot: ap,
                    finish,
                    ..Default::default()
                };
                v.push(build_mission(&small_plan(), &o).unwrap());
            }
        }
        v
    }

    #[test]
    fn json_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        for m in missions() {
            let p = dir.path().join("m.mission.json");
            write_mission_json(&m, &p).unwrap();
            let back = read_mission_json(&p).unwrap();
            assert_eq!(back, m);
            let doc: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            assert_eq!(doc["format"], MISSION_FORMAT);
            assert_eq!(doc["item_count"], m.items.len());
            assert_eq!(doc["items"][2]["slots"], json!([1, 1]));
            assert!(doc["items"][0]["slots"].is_null());
        }
    }

    #[test]
    fn qgc_plan_round_trip_and_shape() {
        let dir = tempfile::tempdir().unwrap();
        for m in missions() {
            let p = dir.path().join("m.plan");
            write_qgc_plan(&m, &p).unwrap();
            let back = read_qgc_plan(&p).unwrap();
            assert_eq!(back.autopilot, m.autopilot);
            assert_eq!(back.home, m.home);
            assert_eq!(back.mission_items(), m.items);
            let doc: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            assert_eq!(doc["fileType"], "Plan");
            assert_eq!(doc["version"], 1);
            assert_eq!(doc["groundStation"], "isac-planner");
            assert_eq!(doc["mission"]["version"], 2);
            assert_eq!(doc["mission"]["vehicleType"], 2);
            assert_eq!(
                doc["mission"]["firmwareType"],
                if m.autopilot == Autopilot::Ardupilot {
                    3
                } else {
                    12
                }
            );
            assert_eq!(
                doc["geoFence"],
                json!({"version": 2, "circles": [], "polygons": []})
            );
            assert_eq!(doc["rallyPoints"], json!({"version": 2, "points": []}));
            let items = doc["mission"]["items"].as_array().unwrap();
            // home is never an item: the file starts at the takeoff
            assert_eq!(items[0]["command"], MAV_CMD_NAV_TAKEOFF);
            for (k, it) in items.iter().enumerate() {
                assert_eq!(it["type"], "SimpleItem");
                assert_eq!(it["doJumpId"], k + 1);
                assert_eq!(it["autoContinue"], true);
                assert_eq!(it["params"].as_array().unwrap().len(), 7);
                if it["frame"] == 3 {
                    assert_eq!(it["AltitudeMode"], 1);
                    assert_eq!(it["Altitude"], it["params"][6]);
                    assert!(it["AMSLAltAboveTerrain"].is_null());
                } else {
                    assert!(it.get("Altitude").is_none());
                }
            }
            // speeds print cleanly
            let speed = items.iter().find(|i| i["command"] == 178).unwrap();
            assert_eq!(speed["params"], json!([1.0, 5.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
        }
    }

    #[test]
    fn wpl_shape_and_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        for m in missions() {
            let p = dir.path().join("m.waypoints");
            write_wpl(&m, &p).unwrap();
            let text = std::fs::read_to_string(&p).unwrap();
            let mut lines = text.lines();
            assert_eq!(lines.next(), Some("QGC WPL 110"));
            let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
            assert_eq!(
                rows.len(),
                m.items.len() + usize::from(m.autopilot == Autopilot::Px4)
            );
            for (i, r) in rows.iter().enumerate() {
                assert_eq!(r.len(), 12);
                assert_eq!(r[0], i.to_string());
                assert_eq!(r[1], if i == 0 { "1" } else { "0" });
                assert_eq!(r[8].split('.').nth(1).unwrap().len(), 8, "{r:?}");
            }
            // line 0: home, frame 0, command 16, AMSL altitude
            assert_eq!(&rows[0][2..4], &["0", "16"]);
            assert_eq!(rows[0][8], "49.57300000");
            assert_eq!(rows[0][9], "11.02700000");
            assert_eq!(rows[0][10], "280.000000");
            let back = read_wpl(&p).unwrap();
            assert_eq!(back.mission_items(m.autopilot), m.items);
            assert_eq!(back.home().unwrap(), m.home);
        }
    }

    #[test]
    fn export_all_writes_three_files() {
        let dir = tempfile::tempdir().unwrap();
        let m = build_mission(&small_plan(), &MissionOptions::default()).unwrap();
        let paths = export_all(&m, dir.path(), "plan").unwrap();
        let names: Vec<String> = paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["plan.plan", "plan.waypoints", "plan.mission.json"]);
        for p in &paths {
            assert!(p.exists());
        }
        // nothing else left behind (no temporary files)
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }

    #[test]
    fn load_mission_from_plan_or_mission() {
        let dir = tempfile::tempdir().unwrap();
        let plan = small_plan();
        let pp = dir.path().join("plan.json");
        plan.write(&pp).unwrap();
        let o = MissionOptions::for_autopilot(Autopilot::Px4);
        let from_plan = load_mission(&pp, &o).unwrap();
        assert_eq!(from_plan, build_mission(&plan, &o).unwrap());
        let mp = dir.path().join("MISSION.json");
        write_mission_json(&from_plan, &mp).unwrap();
        assert_eq!(load_mission(&mp, &o).unwrap(), from_plan);
        // wrong flavour
        let e = load_mission(&mp, &MissionOptions::default()).unwrap_err();
        assert!(e.to_string().contains("made for px4"), "{e}");
        // not ours
        let xp = dir.path().join("x.json");
        std::fs::write(&xp, "{\"format\": \"other/1\"}").unwrap();
        assert!(matches!(
            load_mission(&xp, &o),
            Err(MissionError::BadFile { .. })
        ));
    }

    #[test]
    fn corrupt_mission_json_is_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let m = build_mission(&small_plan(), &MissionOptions::default()).unwrap();
        let p = dir.path().join("m.json");
        let mut f = MissionFile::from_mission(&m);
        f.items[3].item.current = 1;
        std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
        assert!(matches!(
            read_mission_json(&p),
            Err(MissionError::BadFile { .. })
        ));
        let mut f = MissionFile::from_mission(&m);
        f.items[3].item.seq = 9;
        std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
        assert!(matches!(
            read_mission_json(&p),
            Err(MissionError::BadFile { .. })
        ));
        let mut f = MissionFile::from_mission(&m);
        f.item_count += 1;
        std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
        assert!(matches!(
            read_mission_json(&p),
            Err(MissionError::BadFile { .. })
        ));
        let mut f = MissionFile::from_mission(&m);
        f.items.remove(0); // ArduPilot without its home item
        f.item_count -= 1;
        for (i, j) in f.items.iter_mut().enumerate() {
            j.item.seq = i as u16;
            j.item.current = u8::from(i == 0);
        }
        std::fs::write(&p, serde_json::to_string(&f).unwrap()).unwrap();
        assert!(matches!(
            read_mission_json(&p),
            Err(MissionError::BadFile { .. })
        ));
    }

    /// Every error case writes no file: the conversion fails before export.
    #[test]
    fn errors_write_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut infeasible = small_plan();
        infeasible.feasible = false;
        let mut broken = small_plan();
        broken.slots[2].position[0] += 3.0;
        let mut bad_origin = small_plan();
        bad_origin.origin.lat_deg = 123.0;
        for plan in [infeasible, broken, bad_origin, huge_plan()] {
            let pp = dir.path().join("plan.json");
            plan.write(&pp).unwrap();
            let out = dir.path().join("out");
            std::fs::create_dir_all(&out).unwrap();
            let r = load_mission(&pp, &MissionOptions::default())
                .and_then(|m| export_all(&m, &out, "plan"));
            assert!(r.is_err());
            assert_eq!(r.unwrap_err().exit_code(), 2);
            assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
        }
    }

    #[test]
    fn write_failure_is_io_error() {
        let m = build_mission(&small_plan(), &MissionOptions::default()).unwrap();
        let e = export(
            &m,
            ExportFormat::Json,
            Path::new("/nonexistent-dir/x/m.json"),
        )
        .unwrap_err();
        assert!(matches!(e, MissionError::Io { .. }), "{e:?}");
    }

    #[test]
    fn number_formats() {
        assert_eq!(f32_wpl(5.0), "5.000000");
        assert_eq!(f32_wpl(-1.0), "-1.000000");
        let v = 4.831_265_5_f32;
        assert_eq!(f32_wpl(v).parse::<f32>().unwrap(), v);
        assert_eq!(f32_wpl(v), v.to_string());
        assert_eq!(e7_wpl(-1), "-0.00000010");
        assert_eq!(e7_wpl(495_730_123), "49.57301230");
        assert_eq!(f32_json(4.8), json!(4.8));
        assert_eq!(f32_json(f32::NAN), Value::Null);
        assert!(json_f32(&Value::Null).unwrap().is_nan());
        assert_eq!("wpl".parse::<ExportFormat>().unwrap(), ExportFormat::Wpl);
    }
}
