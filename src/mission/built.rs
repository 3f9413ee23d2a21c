//! [`Mission`]: the items to upload, the plan slots each came from, and the
//! conversion's figures; [`SlotRange`]: the slots of one item.

use mavlink::dialects::ardupilotmega::MavCmd;
use serde::{Deserialize, Serialize};

use super::error::{MissionError, MAX_MISSION_ITEMS};
use super::geodesy;
use super::item::{MissionItem, MAV_MISSION_TYPE_MISSION};
use super::options::{Autopilot, Finish};
use crate::scenario::Origin;

/// 1-based plan slot numbers `first..=last` an item came from. Serialised as
/// `[first, last]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "[usize; 2]", into = "[usize; 2]")]
pub struct SlotRange {
    /// First slot (1-based).
    pub first: usize,
    /// Last slot (1-based, ≥ first).
    pub last: usize,
}

impl SlotRange {
    /// Slots `first..=last`.
    pub fn new(first: usize, last: usize) -> SlotRange {
        SlotRange { first, last }
    }
    /// Whether slot `n` is in the range.
    pub fn contains(&self, n: usize) -> bool {
        self.first <= n && n <= self.last
    }
    /// Number of slots.
    pub fn len(&self) -> usize {
        self.last + 1 - self.first
    }
    /// A range holds at least one slot.
    pub fn is_empty(&self) -> bool {
        false
    }
}

impl TryFrom<[usize; 2]> for SlotRange {
    type Error = String;
    fn try_from(v: [usize; 2]) -> Result<Self, Self::Error> {
        if v[0] == 0 || v[1] < v[0] {
            return Err(format!(
                "slot range [{}, {}]: slots are 1-based and first <= last",
                v[0], v[1]
            ));
        }
        Ok(SlotRange::new(v[0], v[1]))
    }
}

impl From<SlotRange> for [usize; 2] {
    fn from(r: SlotRange) -> Self {
        [r.first, r.last]
    }
}

/// A mission: the items to upload and what they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// The autopilot the items are for.
    pub autopilot: Autopilot,
    /// What follows the end point.
    pub finish: Finish,
    /// `[mission].name` of the plan's scenario.
    pub scenario: String,
    /// The plan's scheme.
    pub scheme: String,
    /// The plan's origin: home, and the anchor of the local frame.
    pub home: Origin,
    /// Flight altitude above home (frame 3 z).
    pub altitude_m: f64,
    /// The plan's slot length δt, s.
    pub slot_s: f64,
    /// Mean ground speed over the flying slots (distance / time), m/s; 5 m/s
    /// (QGC's default) when nothing flies. QGC's cruiseSpeed/hoverSpeed.
    pub cruise_speed_mps: f64,
    /// The option the legs were merged with ([`super::MissionOptions::merge_tolerance`]).
    pub merge_tolerance_mps: Option<f64>,
    /// The speed command tolerance used ([`super::MissionOptions::speed_tolerance`]).
    pub speed_tolerance_mps: f64,
    /// WAYPOINT param2, metres.
    pub acceptance_radius_m: f64,
    /// Largest distance (m) of a planned slot-end point `q[n]` from the mission's
    /// path: from the segment of the leg that flies slot n (or the hover point
    /// of a hover). 0 without merging (up to rounding).
    pub max_merge_deviation_m: f64,
    /// The items, seq 0..
    pub items: Vec<MissionItem>,
    /// Per item: the plan slots it came from (None for home, takeoff, the end
    /// waypoint after a final hover, land and RTL). A DO_CHANGE_SPEED carries
    /// the slots of the leg it governs.
    pub item_slots: Vec<Option<SlotRange>>,
    /// Things worth knowing about the conversion (ArduPilot rounding, ...).
    pub notes: Vec<String>,
}

impl Mission {
    /// Number of items.
    pub fn item_count(&self) -> usize {
        self.items.len()
    }

    /// The item's position in the plan's local frame (east, north metres), or
    /// None for an item without one (DO_ commands, RTL).
    pub fn local_of(&self, item: &MissionItem) -> Option<(f64, f64)> {
        if !item.has_position() {
            return None;
        }
        Some(geodesy::wgs84_to_enu(
            &self.home,
            geodesy::e7_to_deg(item.x),
            geodesy::e7_to_deg(item.y),
        ))
    }

    /// Local (east, north) of a WGS84 fix, in this mission's frame.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        geodesy::wgs84_to_enu(&self.home, lat_deg, lon_deg)
    }

    /// seq of the TAKEOFF item (1 on ArduPilot, 0 on PX4).
    pub fn takeoff_seq(&self) -> Option<usize> {
        self.items
            .iter()
            .position(|i| i.is(MavCmd::MAV_CMD_NAV_TAKEOFF))
    }

    /// seq of the navigation item (waypoint or loiter) that flies plan slot n
    /// (1-based).
    pub fn item_for_slot(&self, n: usize) -> Option<usize> {
        self.items.iter().zip(&self.item_slots).position(|(it, s)| {
            (it.is(MavCmd::MAV_CMD_NAV_WAYPOINT) || it.is(MavCmd::MAV_CMD_NAV_LOITER_TIME))
                && s.is_some_and(|r| r.contains(n))
        })
    }

    /// Checks the invariants every mission holds: seq contiguous from 0, exactly
    /// one current = 1 (seq 0), autocontinue 1, mission_type 0, one slot entry
    /// per item, a count MISSION_COUNT can carry, a valid home, and every
    /// float32 field a finite number ([`super::wire`]).
    pub fn check(&self) -> Result<(), String> {
        geodesy::validate_origin(&self.home).map_err(|e| e.to_string())?;
        super::wire::check_item_floats(&self.items, false)?;
        if self.items.len() != self.item_slots.len() {
            return Err(format!(
                "{} items but {} slot entries",
                self.items.len(),
                self.item_slots.len()
            ));
        }
        if self.items.len() > MAX_MISSION_ITEMS {
            return Err(MissionError::TooManyItems {
                count: self.items.len(),
                max: MAX_MISSION_ITEMS,
            }
            .to_string());
        }
        for (i, it) in self.items.iter().enumerate() {
            if it.seq as usize != i {
                return Err(format!("item {i} has seq {}", it.seq));
            }
            let want_current = u8::from(i == 0);
            if it.current != want_current {
                return Err(format!(
                    "item {i} has current {} (only seq 0 is current)",
                    it.current
                ));
            }
            if it.autocontinue != 1 {
                return Err(format!("item {i} has autocontinue {}", it.autocontinue));
            }
            if it.mission_type != MAV_MISSION_TYPE_MISSION {
                return Err(format!("item {i} has mission_type {}", it.mission_type));
            }
            if it.is_home() && !(i == 0 && self.autopilot.has_home_item()) {
                return Err(format!(
                    "item {i} is a home position (NAV_WAYPOINT in MAV_FRAME_GLOBAL), which a {} \
                     mission has {}",
                    self.autopilot,
                    if self.autopilot.has_home_item() {
                        "only as item 0"
                    } else {
                        "not"
                    }
                ));
            }
        }
        if self.autopilot.has_home_item() && !self.items.first().is_some_and(MissionItem::is_home) {
            return Err("an ArduPilot mission starts with the home position (item 0)".to_string());
        }
        Ok(())
    }
}
