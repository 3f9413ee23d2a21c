//! `QGC WPL 110` text ([`write_wpl`], [`read_wpl`]), for Mission Planner and
//! MAVProxy/pymavlink: one line of 12 TAB-separated columns per item,
//! `seq current frame command p1 p2 p3 p4 lat lon alt autocontinue`. Line 0
//! is always the home position (seq 0, current 1 as Mission Planner writes
//! it, frame 0 GLOBAL, NAV_WAYPOINT, AMSL altitude), for both flavours: for
//! ArduPilot the lines are exactly the mission's items; for PX4 the mission's
//! items follow as seq 1.. (current 0), so drop line 0 and renumber to get
//! PX4's mission ([`WplFile::mission_items`]). Latitude/longitude carry 8
//! decimals (pymavlink's own writer keeps only 6, ~10 cm); params and
//! altitudes are written so that they read back to the same f32.

use std::fmt::Write as _;
use std::path::Path;

use super::common::{bad, home_item, read_text, write};
use crate::mission::built::Mission;
use crate::mission::error::MissionError;
use crate::mission::geodesy::{deg_to_e7, e7_to_deg};
use crate::mission::item::{MissionItem, MAV_MISSION_TYPE_MISSION};
use crate::mission::options::Autopilot;
use crate::mission::wire::fits_f32;
use crate::scenario::Origin;

/// An f32 for a WPL column: 6 decimals when that reads back exactly (Mission
/// Planner's look), else the shortest exact decimal.
pub(crate) fn f32_wpl(v: f32) -> String {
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

/// A degE7 coordinate with 8 decimals.
pub(crate) fn e7_wpl(v: i32) -> String {
    format!("{:.8}", e7_to_deg(v))
}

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
    /// Every line, in order.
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
    parse_wpl(&read_text(path)?, path)
}

/// Parses `QGC WPL 110` text ([`read_wpl`]); `path` names it in errors.
pub fn parse_wpl(text: &str, path: &Path) -> Result<WplFile, MissionError> {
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
        // A float32 field: NaN ("unused") or a number float32 carries.
        let f32c = |i: usize, what: &str| -> Result<f32, MissionError> {
            let v = flt(i, what)?;
            if v.is_nan() || fits_f32(v) {
                Ok(v as f32)
            } else {
                Err(bad(
                    path,
                    format!("line {lineno}: {what} {v:e} does not fit MAVLink's float32"),
                ))
            }
        };
        let to = |v: i64, what: &str| -> Result<u16, MissionError> {
            u16::try_from(v).map_err(|_| e(what))
        };
        let to8 = |v: i64, what: &str| -> Result<u8, MissionError> {
            u8::try_from(v).map_err(|_| e(what))
        };
        out.push(MissionItem {
            seq: to(int(0, "seq")?, "seq")?,
            current: to8(int(1, "current")?, "current")?,
            frame: to8(int(2, "frame")?, "frame")?,
            command: to(int(3, "command")?, "command")?,
            param1: f32c(4, "param1")?,
            param2: f32c(5, "param2")?,
            param3: f32c(6, "param3")?,
            param4: f32c(7, "param4")?,
            x: deg_to_e7(flt(8, "latitude")?).ok_or_else(|| e("latitude"))?,
            y: deg_to_e7(flt(9, "longitude")?).ok_or_else(|| e("longitude"))?,
            z: f32c(10, "altitude")?,
            autocontinue: to8(int(11, "autocontinue")?, "autocontinue")?,
            mission_type: MAV_MISSION_TYPE_MISSION,
        });
    }
    Ok(WplFile { lines: out })
}
