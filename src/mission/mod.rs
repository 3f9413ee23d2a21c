//! Plan → MAVLink mission items, and the dry-run files ground stations load.
//!
//! - [`convert`]: [`build_mission`] turns a feasible, kinematically consistent
//!   plan into MISSION_ITEM_INT items for ArduPilot or PX4 (its module
//!   documentation lists the items and the choices made), from
//!   [`validate`] (what the conversion relies on), [`segments`] (slots
//!   grouped into legs and hovers) and [`commands`] (one builder per `MAV_CMD`);
//! - [`options`]: [`Autopilot`], [`Finish`], [`MissionOptions`];
//! - [`built`]: the [`Mission`] and the [`SlotRange`] of each item;
//! - [`item`]: [`MissionItem`], with the `mavlink` crate's `MavCmd`/`MavFrame` numbers;
//! - [`geodesy`]: local East/North metres ↔ WGS84 around the plan's origin;
//! - [`files`]: QGroundControl `.plan`, `QGC WPL 110` and `isac-mission/1`
//!   JSON writers and readers;
//! - [`error`]: [`MissionError`], all bad input (exit code 2).
//!
//! This module uses the plan, the scenario's `Origin`, `util` and `error`;
//! never the link layer or the CLI.

pub mod built;
pub mod commands;
pub mod convert;
pub mod error;
pub mod files;
pub mod geodesy;
mod geometry;
pub mod item;
pub mod options;
pub mod segments;
#[cfg(test)]
pub(crate) mod test_plans;
pub mod validate;
pub mod wire;

pub use built::{Mission, SlotRange};
pub use convert::build_mission;
pub use error::{MissionError, MAX_MISSION_ITEMS};
pub use files::{
    export, export_all, load_mission, parse_mission_json, parse_qgc_plan, parse_wpl,
    read_mission_json, read_qgc_plan, read_wpl, render, write_mission_json, write_qgc_plan,
    write_wpl, ExportFormat, MissionFile, QgcPlan, WplFile, MAX_MISSION_FILE_BYTES, MISSION_FORMAT,
};
pub use geodesy::{enu_to_wgs84, wgs84_to_enu};
pub use item::{item_has_position, MissionItem};
pub use options::{Autopilot, Finish, MissionOptions};
pub use segments::STATIONARY_M;
pub use validate::CHAIN_RELATIVE_TOLERANCE;
