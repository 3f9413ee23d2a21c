//! Plan → MAVLink mission items, and the dry-run files ground stations load.
//!
//! - [`convert`]: [`build_mission`] turns a feasible, kinematically consistent
//!   plan into MISSION_ITEM_INT items for ArduPilot or PX4 (its module
//!   documentation lists the items and the choices made);
//! - [`geodesy`]: local East/North metres ↔ WGS84 around the plan's origin;
//! - [`export`](mod@export): QGroundControl `.plan`, `QGC WPL 110` and `isac-mission/1`
//!   JSON writers and readers;
//! - [`error`]: [`MissionError`], all bad input (exit code 2).
//!
//! This module uses the plan, the scenario's `Origin`, `util` and `error`;
//! never the link layer or the CLI.

pub mod convert;
pub mod error;
pub mod export;
pub mod geodesy;
pub mod item;

pub use convert::{
    build_mission, item_has_position, Autopilot, Finish, Mission, MissionOptions, SlotRange,
};
pub use error::{MissionError, MAX_MISSION_ITEMS};
pub use export::{
    export, export_all, load_mission, read_mission_json, read_qgc_plan, read_wpl, render,
    write_mission_json, write_qgc_plan, write_wpl, ExportFormat, MissionFile, QgcPlan, WplFile,
    MISSION_FORMAT,
};
pub use geodesy::{enu_to_wgs84, wgs84_to_enu};
pub use item::MissionItem;
