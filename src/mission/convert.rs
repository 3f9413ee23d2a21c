//! plan.json → MAVLink mission items (MISSION_ITEM_INT semantics).
//!
//! # The items, in order
//!
//! 1. ArduPilot only: the home position as seq 0, a `NAV_WAYPOINT` in
//!    `MAV_FRAME_GLOBAL` at the origin with z = `alt_amsl_m`. ArduPilot keeps
//!    home in slot 0 and overwrites it when it arms, so a TAKEOFF there would
//!    be lost. PX4's mission has no home item.
//! 2. `NAV_TAKEOFF` at the plan's start position to the mission altitude.
//! 3. The slots, in order, grouped into segments:
//!    - a run of flying slots (one slot, or with `merge_tolerance` the
//!      consecutive slots whose velocity differs from the run's first by less
//!      than the tolerance): `DO_CHANGE_SPEED` (param1 1 = ground speed,
//!      param2 the speed, param3 −1 = throttle unchanged, param4 0 = absolute)
//!      when the leg's speed differs from the last commanded one by more than
//!      `speed_tolerance` (always before the first leg), then `NAV_WAYPOINT`
//!      at the leg's end `q[n] = position + velocity·slot_s`. A DO_ item governs
//!      the leg to the next waypoint, so the speed command for a leg sits
//!      right before its waypoint. The leg's speed is its chord divided by its
//!      duration: `|v[n]|` for an unmerged slot, and for a merged leg the speed
//!      that reaches the leg's end at the planned time;
//!    - a run of consecutive sensing slots of one target: one `NAV_LOITER_TIME`
//!      at the hover position for slots × slot_s seconds;
//!    - a run of consecutive non-sensing slots that do not move (|v|·slot_s ≤
//!      [`STATIONARY_M`]): also one `NAV_LOITER_TIME` of its duration at that
//!      point, so the timing of the plan is kept.
//! 4. If the last segment is a hover, a `NAV_WAYPOINT` at the plan's end (a
//!    zero-length leg): the last waypoint is always the plan's end, exactly
//!    (`plan.end`, not the accumulated `q[N]`).
//! 5. `finish`: hold (no item: both autopilots hover after the last item),
//!    land (`NAV_LAND` at the end point, z = 0), rtl (`NAV_RETURN_TO_LAUNCH`,
//!    frame 2, zero position).
//!
//! Positions are `MAV_FRAME_GLOBAL_RELATIVE_ALT` (3) with degE7 x/y and z =
//! the plan's altitude above home; DO_ and RTL items are `MAV_FRAME_MISSION`
//! (2), which older PX4 requires and ArduPilot accepts. seq is contiguous from
//! 0, the first item (seq 0) is the only one with current = 1, autocontinue is
//! 1 everywhere, mission_type 0.
//!
//! # NaN policy
//! No NaN is ever written: ArduPilot rejects NaN in params 1–3 of
//! WAYPOINT/TAKEOFF/LAND and in every param of the other commands, so unused
//! params are 0, yaw (param4) included. (On PX4 a yaw of 0 asks for a north
//! heading at each waypoint; ArduPilot Copter ignores WAYPOINT's yaw.)
//!
//! # Acceptance radius
//! 1 m by default (WAYPOINT param2): well under a leg's length at cruise speed
//! (several metres per 1 s slot) so legs are not cut short, and above GNSS
//! jitter. ArduPilot stores it in whole metres (0–255); other values are
//! refused for ArduPilot, fractions are noted.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::error::{MissionError, MAX_MISSION_ITEMS};
use super::geodesy;
use super::item::*;
use crate::plan::Plan;
use crate::scenario::Origin;

/// A slot that moves no more than this (|v|·slot_s, in metres) does not move:
/// it becomes part of a hover (LOITER_TIME) instead of a waypoint.
pub const STATIONARY_M: f64 = 1e-3;

/// Relative tolerance of the kinematic chain check (`q[n] = q[n−1] + v[n]·δt`).
pub const CHAIN_RELATIVE_TOLERANCE: f64 = 1e-6;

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
        match self {
            Autopilot::Ardupilot => 3,
            Autopilot::Px4 => 12,
        }
    }

    /// The flavour with this `MAV_AUTOPILOT` id.
    pub fn from_mav_autopilot(id: u64) -> Option<Autopilot> {
        match id {
            3 => Some(Autopilot::Ardupilot),
            12 => Some(Autopilot::Px4),
            _ => None,
        }
    }

    /// Whether the uploaded mission carries the home position as item 0.
    pub fn has_home_item(self) -> bool {
        self == Autopilot::Ardupilot
    }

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
    pub autopilot: Autopilot,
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

    fn validate(&self) -> Result<(), MissionError> {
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
        if !r.is_finite() || r < 0.0 {
            return Err(MissionError::BadOptions(format!(
                "acceptance radius {r} m must be a finite number >= 0"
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

/// 1-based plan slot numbers `first..=last` an item came from. Serialised as
/// `[first, last]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "[usize; 2]", into = "[usize; 2]")]
pub struct SlotRange {
    pub first: usize,
    pub last: usize,
}

impl SlotRange {
    pub fn new(first: usize, last: usize) -> SlotRange {
        SlotRange { first, last }
    }
    pub fn contains(&self, n: usize) -> bool {
        self.first <= n && n <= self.last
    }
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
    pub autopilot: Autopilot,
    pub finish: Finish,
    /// `[mission].name` of the plan's scenario.
    pub scenario: String,
    /// The plan's scheme.
    pub scheme: String,
    /// The plan's origin: home, and the anchor of the local frame.
    pub home: Origin,
    /// Flight altitude above home (frame 3 z).
    pub altitude_m: f64,
    pub slot_s: f64,
    /// Mean ground speed over the flying slots (distance / time), m/s; 5 m/s
    /// (QGC's default) when nothing flies. QGC's cruiseSpeed/hoverSpeed.
    pub cruise_speed_mps: f64,
    pub merge_tolerance_mps: Option<f64>,
    pub speed_tolerance_mps: f64,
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

/// Whether an item's x/y are a position (degE7) in a global frame.
pub fn item_has_position(item: &MissionItem) -> bool {
    matches!(item.frame, MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_RELATIVE_ALT)
        && matches!(
            item.command,
            MAV_CMD_NAV_WAYPOINT | MAV_CMD_NAV_LOITER_TIME | MAV_CMD_NAV_LAND | MAV_CMD_NAV_TAKEOFF
        )
}

impl Mission {
    pub fn item_count(&self) -> usize {
        self.items.len()
    }

    /// The item's position in the plan's local frame (east, north metres), or
    /// None for an item without one (DO_ commands, RTL).
    pub fn local_of(&self, item: &MissionItem) -> Option<(f64, f64)> {
        if !item_has_position(item) {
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
            .position(|i| i.command == MAV_CMD_NAV_TAKEOFF)
    }

    /// seq of the navigation item (waypoint or loiter) that flies plan slot n
    /// (1-based).
    pub fn item_for_slot(&self, n: usize) -> Option<usize> {
        self.items.iter().zip(&self.item_slots).position(|(it, s)| {
            matches!(it.command, MAV_CMD_NAV_WAYPOINT | MAV_CMD_NAV_LOITER_TIME)
                && s.is_some_and(|r| r.contains(n))
        })
    }

    /// Checks the invariants every mission holds: seq contiguous from 0, exactly
    /// one current = 1 (seq 0), autocontinue 1, mission_type 0, one slot entry
    /// per item, a count MISSION_COUNT can carry, a valid home.
    pub fn check(&self) -> Result<(), String> {
        geodesy::validate_origin(&self.home).map_err(|e| e.to_string())?;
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
            let is_home = it.frame == MAV_FRAME_GLOBAL && it.command == MAV_CMD_NAV_WAYPOINT;
            if is_home && !(i == 0 && self.autopilot.has_home_item()) {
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
        if self.autopilot.has_home_item()
            && !self.items.first().is_some_and(|it| {
                it.frame == MAV_FRAME_GLOBAL && it.command == MAV_CMD_NAV_WAYPOINT
            })
        {
            return Err("an ArduPilot mission starts with the home position (item 0)".to_string());
        }
        Ok(())
    }
}

/// A new item; seq and current are set once the list is complete.
fn mk(frame: u8, command: u16, p: [f32; 4], x: i32, y: i32, z: f32) -> MissionItem {
    MissionItem {
        seq: 0,
        frame,
        command,
        current: 0,
        autocontinue: 1,
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x,
        y,
        z,
        mission_type: MAV_MISSION_TYPE_MISSION,
    }
}

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    let scale = 1.0f64
        .max(a[0].abs())
        .max(a[1].abs())
        .max(b[0].abs())
        .max(b[1].abs());
    (a[0] - b[0]).hypot(a[1] - b[1]) <= CHAIN_RELATIVE_TOLERANCE * scale
}

fn finite2(v: [f64; 2]) -> bool {
    v[0].is_finite() && v[1].is_finite()
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// Distance of p from the segment a–b.
fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = sub(b, a);
    let ap = sub(p, a);
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    if l2 == 0.0 {
        return norm(ap);
    }
    let t = ((ap[0] * ab[0] + ap[1] * ab[1]) / l2).clamp(0.0, 1.0);
    norm([ap[0] - t * ab[0], ap[1] - t * ab[1]])
}

/// Checks everything about the plan the conversion relies on.
fn validate_plan(plan: &Plan) -> Result<(), MissionError> {
    if !plan.feasible || !plan.violations.is_empty() {
        return Err(MissionError::Infeasible {
            violations: plan.violations.clone(),
        });
    }
    geodesy::validate_origin(&plan.origin)?;
    if !plan.slot_s.is_finite() || plan.slot_s <= 0.0 {
        return Err(MissionError::InvalidPlan(format!(
            "slot_s {} must be a positive number",
            plan.slot_s
        )));
    }
    if !plan.altitude_m.is_finite() || plan.altitude_m <= 0.0 {
        return Err(MissionError::InvalidPlan(format!(
            "altitude_m {} must be a positive number",
            plan.altitude_m
        )));
    }
    if !finite2(plan.start) || !finite2(plan.end) {
        return Err(MissionError::InvalidPlan(
            "start and end must be finite".to_string(),
        ));
    }
    if plan.slots.is_empty() {
        return Err(MissionError::InvalidPlan(
            "the plan has no slots".to_string(),
        ));
    }
    let dt = plan.slot_s;
    let mut prev_end = plan.start;
    for (i, s) in plan.slots.iter().enumerate() {
        let n = i + 1;
        if s.n != n {
            return Err(MissionError::InvalidPlan(format!(
                "slot {} is listed as n = {} (slots are n = 1..N in order)",
                n, s.n
            )));
        }
        if !finite2(s.position) || !finite2(s.velocity) {
            return Err(MissionError::BrokenChain {
                slot: n,
                message: format!(
                    "position {:?} / velocity {:?} is not finite",
                    s.position, s.velocity
                ),
            });
        }
        if !close(s.position, prev_end) {
            let message = if n == 1 {
                format!(
                    "position {:?} is not the plan's start {:?}",
                    s.position, plan.start
                )
            } else {
                format!(
                    "position {:?} is not q[{}] = q[{}] + v[{}]·slot_s = {:?} (off by {:.6} m)",
                    s.position,
                    n - 1,
                    n - 2,
                    n - 1,
                    prev_end,
                    norm(sub(s.position, prev_end))
                )
            };
            return Err(MissionError::BrokenChain { slot: n, message });
        }
        if let Some(t) = &s.sensing_target {
            let moved = norm(s.velocity) * dt;
            if moved > STATIONARY_M {
                return Err(MissionError::InvalidPlan(format!(
                    "slot {n} senses target {t} but moves {moved:.3} m (velocity {:?}); \
                     a sensing slot hovers",
                    s.velocity
                )));
            }
        }
        prev_end = [
            s.position[0] + s.velocity[0] * dt,
            s.position[1] + s.velocity[1] * dt,
        ];
    }
    if !close(prev_end, plan.end) {
        return Err(MissionError::BrokenChain {
            slot: plan.slots.len(),
            message: format!(
                "ends at q[N] = {:?}, not at the plan's end {:?} (off by {:.6} m)",
                prev_end,
                plan.end,
                norm(sub(prev_end, plan.end))
            ),
        });
    }
    Ok(())
}

/// A run of slots that becomes one navigation item.
#[derive(Debug, Clone)]
enum Segment {
    /// Slots first..=last (0-based) flown as one straight leg to `to`.
    Fly {
        first: usize,
        last: usize,
        anchor_v: [f64; 2],
        to: [f64; 2],
    },
    /// Slots first..=last hovering at `at` (sensing `target`, or idle).
    Hover {
        first: usize,
        last: usize,
        at: [f64; 2],
        target: Option<String>,
    },
}

fn segments(plan: &Plan, merge_tolerance: Option<f64>) -> Vec<Segment> {
    let dt = plan.slot_s;
    let n_slots = plan.slots.len();
    let mut segs: Vec<Segment> = Vec::new();
    for (i, s) in plan.slots.iter().enumerate() {
        let end = if i + 1 == n_slots {
            plan.end
        } else {
            [
                s.position[0] + s.velocity[0] * dt,
                s.position[1] + s.velocity[1] * dt,
            ]
        };
        let stationary = norm(s.velocity) * dt <= STATIONARY_M;
        if s.sensing_target.is_some() || stationary {
            if let Some(Segment::Hover { last, target, .. }) = segs.last_mut() {
                if *target == s.sensing_target {
                    *last = i;
                    continue;
                }
            }
            segs.push(Segment::Hover {
                first: i,
                last: i,
                at: s.position,
                target: s.sensing_target.clone(),
            });
        } else {
            if let (
                Some(tol),
                Some(Segment::Fly {
                    last, anchor_v, to, ..
                }),
            ) = (merge_tolerance, segs.last_mut())
            {
                if norm(sub(s.velocity, *anchor_v)) < tol {
                    *last = i;
                    *to = end;
                    continue;
                }
            }
            segs.push(Segment::Fly {
                first: i,
                last: i,
                anchor_v: s.velocity,
                to: end,
            });
        }
    }
    segs
}

/// Converts a plan into a mission (see the module documentation for the
/// items). Fails, without side effects, on an infeasible or malformed plan, a
/// bad origin or position, bad options, or more items than MAVLink can carry.
pub fn build_mission(plan: &Plan, opts: &MissionOptions) -> Result<Mission, MissionError> {
    opts.validate()?;
    validate_plan(plan)?;
    let origin = &plan.origin;
    let dt = plan.slot_s;
    let alt = plan.altitude_m as f32;
    let pos = |slot: usize, p: [f64; 2]| -> Result<(i32, i32), MissionError> {
        geodesy::local_to_e7(origin, p[0], p[1]).map_err(|message| MissionError::OutOfRange {
            slot,
            east: p[0],
            north: p[1],
            message,
        })
    };

    let mut items: Vec<MissionItem> = Vec::new();
    let mut slots: Vec<Option<SlotRange>> = Vec::new();
    let mut notes: Vec<String> = Vec::new();

    if opts.autopilot.has_home_item() {
        let (x, y) = (
            geodesy::deg_to_e7(origin.lat_deg).expect("validated origin"),
            geodesy::deg_to_e7(origin.lon_deg).expect("validated origin"),
        );
        items.push(mk(
            MAV_FRAME_GLOBAL,
            MAV_CMD_NAV_WAYPOINT,
            [0.0; 4],
            x,
            y,
            origin.alt_amsl_m as f32,
        ));
        slots.push(None);
    }

    let (sx, sy) = pos(1, plan.start)?;
    items.push(mk(
        MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MAV_CMD_NAV_TAKEOFF,
        [0.0; 4],
        sx,
        sy,
        alt,
    ));
    slots.push(None);

    let accept = opts.acceptance_radius_m as f32;
    let mut last_speed: Option<f64> = None;
    let mut prev_point = plan.start;
    let mut max_dev = 0.0f64;
    let mut fly_dist = 0.0f64;
    let mut fly_time = 0.0f64;
    let mut fractional_loiters = 0usize;
    let segs = segments(plan, opts.merge_tolerance);
    for seg in &segs {
        match seg {
            Segment::Fly {
                first, last, to, ..
            } => {
                let range = SlotRange::new(first + 1, last + 1);
                let duration = (last - first + 1) as f64 * dt;
                let chord = norm(sub(*to, plan.slots[*first].position));
                let speed = chord / duration;
                fly_dist += chord;
                fly_time += duration;
                if last_speed.is_none_or(|s| (speed - s).abs() > opts.speed_tolerance) {
                    items.push(mk(
                        MAV_FRAME_MISSION,
                        MAV_CMD_DO_CHANGE_SPEED,
                        [1.0, speed as f32, -1.0, 0.0],
                        0,
                        0,
                        0.0,
                    ));
                    slots.push(Some(range));
                    last_speed = Some(speed);
                }
                let (x, y) = pos(last + 1, *to)?;
                items.push(mk(
                    MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    MAV_CMD_NAV_WAYPOINT,
                    [0.0, accept, 0.0, 0.0],
                    x,
                    y,
                    alt,
                ));
                slots.push(Some(range));
                for s in &plan.slots[*first..=*last] {
                    let q = [
                        s.position[0] + s.velocity[0] * dt,
                        s.position[1] + s.velocity[1] * dt,
                    ];
                    max_dev = max_dev.max(dist_to_segment(q, prev_point, *to));
                }
                prev_point = *to;
            }
            Segment::Hover {
                first, last, at, ..
            } => {
                let range = SlotRange::new(first + 1, last + 1);
                let seconds = (last - first + 1) as f64 * dt;
                if (seconds - seconds.round()).abs() > 1e-6 {
                    fractional_loiters += 1;
                }
                let (x, y) = pos(first + 1, *at)?;
                items.push(mk(
                    MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    MAV_CMD_NAV_LOITER_TIME,
                    [seconds as f32, 0.0, 0.0, 0.0],
                    x,
                    y,
                    alt,
                ));
                slots.push(Some(range));
                max_dev = max_dev.max(norm(sub(*at, prev_point)));
                for s in &plan.slots[*first..=*last] {
                    let q = [
                        s.position[0] + s.velocity[0] * dt,
                        s.position[1] + s.velocity[1] * dt,
                    ];
                    max_dev = max_dev.max(norm(sub(q, *at)));
                }
                prev_point = *at;
            }
        }
    }

    let (ex, ey) = pos(plan.slots.len(), plan.end)?;
    if matches!(segs.last(), Some(Segment::Hover { .. })) {
        items.push(mk(
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            MAV_CMD_NAV_WAYPOINT,
            [0.0, accept, 0.0, 0.0],
            ex,
            ey,
            alt,
        ));
        slots.push(None);
    }

    match opts.finish {
        Finish::Hold => {}
        Finish::Land => {
            items.push(mk(
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                MAV_CMD_NAV_LAND,
                [0.0; 4],
                ex,
                ey,
                0.0,
            ));
            slots.push(None);
        }
        Finish::Rtl => {
            items.push(mk(
                MAV_FRAME_MISSION,
                MAV_CMD_NAV_RETURN_TO_LAUNCH,
                [0.0; 4],
                0,
                0,
                0.0,
            ));
            slots.push(None);
        }
    }

    if items.len() > MAX_MISSION_ITEMS {
        return Err(MissionError::TooManyItems {
            count: items.len(),
            max: MAX_MISSION_ITEMS,
        });
    }
    for (i, it) in items.iter_mut().enumerate() {
        it.seq = i as u16;
        it.current = u8::from(i == 0);
    }

    if opts.autopilot == Autopilot::Ardupilot {
        if fractional_loiters > 0 {
            notes.push(format!(
                "ArduPilot stores LOITER_TIME in whole seconds: {fractional_loiters} hover(s) of \
                 a fractional duration will be truncated"
            ));
        }
        if opts.acceptance_radius_m.fract() != 0.0 {
            notes.push(format!(
                "ArduPilot stores the acceptance radius in whole metres: {} m becomes {} m",
                opts.acceptance_radius_m,
                opts.acceptance_radius_m.trunc()
            ));
        }
    }

    let cruise = if fly_time > 0.0 && fly_dist > 0.0 {
        fly_dist / fly_time
    } else {
        5.0
    };

    Ok(Mission {
        autopilot: opts.autopilot,
        finish: opts.finish,
        scenario: plan.scenario.clone(),
        scheme: plan.scheme.clone(),
        home: plan.origin.clone(),
        altitude_m: plan.altitude_m,
        slot_s: plan.slot_s,
        cruise_speed_mps: cruise,
        merge_tolerance_mps: opts.merge_tolerance,
        speed_tolerance_mps: opts.speed_tolerance,
        acceptance_radius_m: opts.acceptance_radius_m,
        max_merge_deviation_m: max_dev,
        items,
        item_slots: slots,
        notes,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::plan::{Plan, Slot, PLAN_FORMAT};

    /// A plan built from velocities: start, then one slot per entry
    /// (velocity, sensing target).
    pub(crate) fn plan_from(
        start: [f64; 2],
        slot_s: f64,
        steps: &[([f64; 2], Option<&str>)],
    ) -> Plan {
        let mut q = start;
        let mut slots = Vec::new();
        for (i, (v, t)) in steps.iter().enumerate() {
            slots.push(Slot {
                n: i + 1,
                position: q,
                velocity: *v,
                sensing_target: t.map(|s| s.to_string()),
                transmit_power_w: 0.0,
                propulsion_power_w: 0.0,
                beamformers: vec![],
                sensing_beamformer: None,
            });
            q = [q[0] + v[0] * slot_s, q[1] + v[1] * slot_s];
        }
        Plan {
            format: PLAN_FORMAT.to_string(),
            scenario: "unit".to_string(),
            scheme: "heuristic".to_string(),
            slot_s,
            altitude_m: 40.0,
            origin: Origin {
                lat_deg: 49.573,
                lon_deg: 11.027,
                alt_amsl_m: 280.0,
            },
            start,
            end: q,
            average_power_w: 0.0,
            propulsion_power_w: 0.0,
            transmit_power_w: 0.0,
            energy_j: 0.0,
            lower_bound_w: None,
            gap_to_bound: None,
            feasible: true,
            violations: vec![],
            solve_seconds: 0.0,
            iterations: vec![],
            users: vec![],
            targets: vec![],
            slots,
            report: None,
        }
    }

    /// Straight flight east at 5 m/s (3 slots), a 4-slot sensing hover of t1,
    /// then 2 slots at 5 m/s and 2 at 8 m/s.
    pub(crate) fn small_plan() -> Plan {
        let mut steps: Vec<([f64; 2], Option<&str>)> = vec![([5.0, 0.0], None); 3];
        steps.extend(vec![([0.0, 0.0], Some("t1")); 4]);
        steps.extend(vec![([5.0, 0.0], None); 2]);
        steps.extend(vec![([8.0, 0.0], None); 2]);
        plan_from([50.0, 250.0], 1.0, &steps)
    }

    fn cmds(m: &Mission) -> Vec<u16> {
        m.items.iter().map(|i| i.command).collect()
    }

    fn opts(ap: Autopilot) -> MissionOptions {
        MissionOptions::for_autopilot(ap)
    }

    #[test]
    fn item_order_ardupilot() {
        let m = build_mission(&small_plan(), &opts(Autopilot::Ardupilot)).unwrap();
        use super::super::item::{
            MAV_CMD_DO_CHANGE_SPEED as S, MAV_CMD_NAV_LOITER_TIME as L, MAV_CMD_NAV_TAKEOFF as T,
            MAV_CMD_NAV_WAYPOINT as W,
        };
        // home, takeoff, speed 5, 3 wp, loiter, 2 wp (speed unchanged), speed 8, 2 wp
        assert_eq!(cmds(&m), vec![W, T, S, W, W, W, L, W, W, S, W, W]);
        assert_eq!(m.items.len(), 12);
        assert_eq!(m.item_slots.len(), 12);
        assert_eq!(m.items[0].frame, MAV_FRAME_GLOBAL);
        assert_eq!(m.items[0].x, 495_730_000);
        assert_eq!(m.items[0].y, 110_270_000);
        assert_eq!(m.items[0].z, 280.0);
        assert_eq!(m.items[1].command, MAV_CMD_NAV_TAKEOFF);
        assert_eq!(m.takeoff_seq(), Some(1));
        m.check().unwrap();
        assert_eq!(m.max_merge_deviation_m, 0.0);
        // slot mapping
        assert_eq!(m.item_slots[0], None);
        assert_eq!(m.item_slots[1], None);
        assert_eq!(m.item_slots[2], Some(SlotRange::new(1, 1)));
        assert_eq!(m.item_slots[3], Some(SlotRange::new(1, 1)));
        assert_eq!(m.item_slots[6], Some(SlotRange::new(4, 7)));
        assert_eq!(m.item_for_slot(5), Some(6));
        assert_eq!(m.item_for_slot(10), Some(10));
    }

    #[test]
    fn item_order_px4() {
        let m = build_mission(&small_plan(), &opts(Autopilot::Px4)).unwrap();
        assert_eq!(m.items[0].command, MAV_CMD_NAV_TAKEOFF);
        assert_eq!(m.items.len(), 11);
        assert_eq!(m.takeoff_seq(), Some(0));
        assert!(m.items.iter().all(|i| i.frame != MAV_FRAME_GLOBAL));
        m.check().unwrap();
        let a = build_mission(&small_plan(), &opts(Autopilot::Ardupilot)).unwrap();
        // Same items after the home item, renumbered.
        for (p, q) in m.items.iter().zip(&a.items[1..]) {
            assert_eq!(
                (p.command, p.frame, p.x, p.y, p.z),
                (q.command, q.frame, q.x, q.y, q.z)
            );
            assert_eq!(p.seq + 1, q.seq);
        }
        assert_eq!(&a.item_slots[1..], &m.item_slots[..]);
    }

    #[test]
    fn frames_current_autocontinue() {
        for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
            for finish in [Finish::Hold, Finish::Land, Finish::Rtl] {
                let o = MissionOptions { finish, ..opts(ap) };
                let m = build_mission(&small_plan(), &o).unwrap();
                assert_eq!(m.items.iter().filter(|i| i.current == 1).count(), 1);
                assert_eq!(m.items[0].current, 1);
                for (k, it) in m.items.iter().enumerate() {
                    assert_eq!(it.seq as usize, k);
                    assert_eq!(it.autocontinue, 1);
                    assert_eq!(it.mission_type, 0);
                    for p in [it.param1, it.param2, it.param3, it.param4, it.z] {
                        assert!(p.is_finite(), "NaN in {it:?}");
                    }
                    match it.command {
                        MAV_CMD_DO_CHANGE_SPEED | MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                            assert_eq!(it.frame, MAV_FRAME_MISSION);
                            assert_eq!((it.x, it.y, it.z), (0, 0, 0.0));
                        }
                        _ if k == 0 && ap == Autopilot::Ardupilot => {
                            assert_eq!(it.frame, MAV_FRAME_GLOBAL)
                        }
                        _ => assert_eq!(it.frame, MAV_FRAME_GLOBAL_RELATIVE_ALT),
                    }
                }
                let last = m.items.last().unwrap();
                match finish {
                    Finish::Hold => assert_eq!(last.command, MAV_CMD_NAV_WAYPOINT),
                    Finish::Land => assert_eq!(last.command, MAV_CMD_NAV_LAND),
                    Finish::Rtl => assert_eq!(last.command, MAV_CMD_NAV_RETURN_TO_LAUNCH),
                }
            }
        }
    }

    #[test]
    fn positions_and_altitude() {
        let plan = small_plan();
        let m = build_mission(&plan, &opts(Autopilot::Px4)).unwrap();
        // takeoff at start, to the mission altitude
        let (e, n) = m.local_of(&m.items[0]).unwrap();
        assert!((e - 50.0).abs() < 0.012 && (n - 250.0).abs() < 0.012);
        assert_eq!(m.items[0].z, 40.0);
        // every waypoint at q[n] of its last slot
        for (it, s) in m.items.iter().zip(&m.item_slots) {
            if it.command == MAV_CMD_NAV_WAYPOINT {
                let r = s.unwrap();
                let slot = &plan.slots[r.last - 1];
                let q = [
                    slot.position[0] + slot.velocity[0],
                    slot.position[1] + slot.velocity[1],
                ];
                let (e, n) = m.local_of(it).unwrap();
                assert!((e - q[0]).hypot(n - q[1]) < 0.012, "{e},{n} vs {q:?}");
                assert_eq!(it.param1, 0.0);
                assert_eq!(it.param2, 1.0);
                assert_eq!(it.z, 40.0);
            }
        }
        // the last waypoint is the end
        let w = m
            .items
            .iter()
            .rev()
            .find(|i| i.command == MAV_CMD_NAV_WAYPOINT)
            .unwrap();
        let (e, n) = m.local_of(w).unwrap();
        assert!((e - plan.end[0]).hypot(n - plan.end[1]) < 0.012);
    }

    #[test]
    fn one_loiter_per_sensing_run() {
        // two runs of t1 and one of t2 right after it, idle hover at the end
        let mut steps: Vec<([f64; 2], Option<&str>)> = vec![([4.0, 3.0], None); 2];
        steps.extend(vec![([0.0, 0.0], Some("t1")); 3]);
        steps.extend(vec![([0.0, 0.0], Some("t2")); 2]);
        steps.extend(vec![([-3.0, 4.0], None); 2]);
        steps.extend(vec![([0.0, 0.0], Some("t1")); 5]);
        steps.extend(vec![([0.0, 0.0], None); 2]);
        let plan = plan_from([0.0, 0.0], 2.0, &steps);
        let m = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
        let loiters: Vec<(usize, &MissionItem)> = m
            .items
            .iter()
            .enumerate()
            .filter(|(_, i)| i.command == MAV_CMD_NAV_LOITER_TIME)
            .collect();
        assert_eq!(loiters.len(), 4);
        let expect = [
            (3, 5, [16.0, 12.0]),
            (6, 7, [16.0, 12.0]),
            (10, 14, [4.0, 28.0]),
            (15, 16, [4.0, 28.0]),
        ];
        for ((k, it), (first, last, at)) in loiters.iter().zip(expect) {
            assert_eq!(m.item_slots[*k], Some(SlotRange::new(first, last)));
            assert_eq!(it.param1, ((last - first + 1) as f64 * 2.0) as f32);
            assert_eq!((it.param2, it.param3, it.param4), (0.0, 0.0, 0.0));
            let (e, n) = m.local_of(it).unwrap();
            assert!((e - at[0]).hypot(n - at[1]) < 0.012, "{e},{n} vs {at:?}");
        }
        // ends in a hover: a waypoint at the end is appended
        let last = m.items.last().unwrap();
        assert_eq!(last.command, MAV_CMD_NAV_WAYPOINT);
        assert_eq!(*m.item_slots.last().unwrap(), None);
        let (e, n) = m.local_of(last).unwrap();
        assert!((e - 4.0).hypot(n - 28.0) < 0.012);
        // one speed command per distinct speed (5 m/s both legs): only the first
        let speeds: Vec<f32> = m
            .items
            .iter()
            .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
            .map(|i| i.param2)
            .collect();
        assert_eq!(speeds, vec![5.0]);
    }

    #[test]
    fn speed_commands_follow_tolerance() {
        let speeds = [5.0, 5.004, 5.009, 5.02, 5.02, 7.5, 7.5, 3.333333];
        let steps: Vec<([f64; 2], Option<&str>)> =
            speeds.iter().map(|s| ([0.6 * s, 0.8 * s], None)).collect();
        let plan = plan_from([10.0, -20.0], 1.0, &steps);
        let m = build_mission(&plan, &opts(Autopilot::Px4)).unwrap();
        let mut commanded: Option<f32> = None;
        let mut issued = vec![];
        for (it, s) in m.items.iter().zip(&m.item_slots) {
            match it.command {
                MAV_CMD_DO_CHANGE_SPEED => {
                    assert_eq!((it.param1, it.param3, it.param4), (1.0, -1.0, 0.0));
                    commanded = Some(it.param2);
                    issued.push(s.unwrap().first);
                }
                MAV_CMD_NAV_WAYPOINT => {
                    let n = s.unwrap().first;
                    let v = speeds[n - 1];
                    assert!(
                        (commanded.unwrap() as f64 - v).abs() <= 0.01 + 1e-6,
                        "slot {n}"
                    );
                }
                _ => {}
            }
        }
        // 5.0 (slot 1); 5.004 and 5.009 within 0.01 of 5.0; 5.02 new; 7.5; 3.33
        assert_eq!(issued, vec![1, 4, 6, 8]);
        // a speed command sits right before the waypoint of its slot
        for (k, it) in m.items.iter().enumerate() {
            if it.command == MAV_CMD_DO_CHANGE_SPEED {
                assert_eq!(m.items[k + 1].command, MAV_CMD_NAV_WAYPOINT);
                assert_eq!(m.item_slots[k], m.item_slots[k + 1]);
            }
        }
        // a tiny speed tolerance: every change is commanded
        let o = MissionOptions {
            speed_tolerance: 1e-9,
            ..opts(Autopilot::Px4)
        };
        let m0 = build_mission(&plan, &o).unwrap();
        let n0 = m0
            .items
            .iter()
            .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
            .count();
        assert_eq!(n0, 6);
    }

    #[test]
    fn merging_reduces_items_and_reports_deviation() {
        // a gentle arc: heading turns 1° per slot at 10 m/s over 60 slots
        let steps: Vec<([f64; 2], Option<&str>)> = (0..60)
            .map(|k| {
                let a = (k as f64).to_radians();
                ([10.0 * a.cos(), 10.0 * a.sin()], None)
            })
            .collect();
        let plan = plan_from([0.0, 0.0], 1.0, &steps);
        let full = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
        assert_eq!(full.max_merge_deviation_m, 0.0);
        let wp = |m: &Mission| {
            m.items
                .iter()
                .filter(|i| i.command == MAV_CMD_NAV_WAYPOINT)
                .count()
        };
        assert_eq!(wp(&full), 1 + 60);
        let o = MissionOptions {
            merge_tolerance: Some(1.0),
            ..opts(Autopilot::Ardupilot)
        };
        let merged = build_mission(&plan, &o).unwrap();
        assert!(
            merged.items.len() < full.items.len() / 3,
            "{}",
            merged.items.len()
        );
        assert!(merged.max_merge_deviation_m > 0.01);
        assert!(
            merged.max_merge_deviation_m < 5.0,
            "{}",
            merged.max_merge_deviation_m
        );
        merged.check().unwrap();
        // slot ranges cover 1..=60 without gaps, and the last waypoint is the end
        let mut next = 1;
        for (it, s) in merged.items.iter().zip(&merged.item_slots) {
            if it.command == MAV_CMD_NAV_WAYPOINT {
                if let Some(r) = s {
                    assert_eq!(r.first, next);
                    next = r.last + 1;
                }
            }
        }
        assert_eq!(next, 61);
        let last = merged.items.last().unwrap();
        let (e, n) = merged.local_of(last).unwrap();
        assert!((e - plan.end[0]).hypot(n - plan.end[1]) < 0.012);
        // merged legs keep the timing: speed = chord / duration
        for (k, it) in merged.items.iter().enumerate() {
            if it.command == MAV_CMD_DO_CHANGE_SPEED {
                let r = merged.item_slots[k].unwrap();
                let a = plan.slots[r.first - 1].position;
                let b = if r.last == 60 {
                    plan.end
                } else {
                    plan.slots[r.last].position
                };
                let v = norm(sub(b, a)) / r.len() as f64;
                assert!((it.param2 as f64 - v).abs() < 1e-4);
            }
        }
        // a tolerance of zero merges nothing
        let o0 = MissionOptions {
            merge_tolerance: Some(0.0),
            ..opts(Autopilot::Ardupilot)
        };
        assert_eq!(build_mission(&plan, &o0).unwrap().items, full.items);
    }

    #[test]
    fn error_infeasible() {
        let mut p = small_plan();
        p.feasible = false;
        p.violations = vec!["C4 target t2: SNR -1.3 dB < 0 dB".into()];
        let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
        assert!(matches!(e, MissionError::Infeasible { .. }));
        assert!(e.to_string().contains("C4 target t2"), "{e}");
        assert_eq!(e.exit_code(), 2);
        let mut p = small_plan();
        p.violations = vec!["C2 user u1".into()];
        assert!(matches!(
            build_mission(&p, &MissionOptions::default()),
            Err(MissionError::Infeasible { .. })
        ));
    }

    #[test]
    fn error_broken_chain_names_the_slot() {
        let mut p = small_plan();
        p.slots[5].position[1] += 0.5;
        let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
        match &e {
            MissionError::BrokenChain { slot, .. } => assert_eq!(*slot, 6),
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("slot 6"), "{e}");
        // start
        let mut p = small_plan();
        p.start = [0.0, 0.0];
        assert!(matches!(
            build_mission(&p, &MissionOptions::default()),
            Err(MissionError::BrokenChain { slot: 1, .. })
        ));
        // end
        let mut p = small_plan();
        p.end[0] += 1.0;
        let n = p.slots.len();
        assert!(matches!(
            build_mission(&p, &MissionOptions::default()),
            Err(MissionError::BrokenChain { slot, .. }) if slot == n
        ));
        // a velocity that does not lead to the next position
        let mut p = small_plan();
        p.slots[1].velocity[0] = 6.0;
        assert!(matches!(
            build_mission(&p, &MissionOptions::default()),
            Err(MissionError::BrokenChain { slot: 3, .. })
        ));
        // rounding-level noise is accepted
        let mut p = small_plan();
        p.slots[5].position[0] *= 1.0 + 1e-9;
        assert!(build_mission(&p, &MissionOptions::default()).is_ok());
    }

    #[test]
    fn error_bad_origin() {
        for (lat, lon) in [(91.0, 0.0), (-90.5, 0.0), (f64::NAN, 0.0), (0.0, 181.0)] {
            let mut p = small_plan();
            p.origin.lat_deg = lat;
            p.origin.lon_deg = lon;
            let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
            assert!(matches!(e, MissionError::BadOrigin(_)), "{e:?}");
        }
    }

    #[test]
    fn error_position_out_of_range() {
        let steps = vec![([1000.0, 0.0], None); 60];
        let p = plan_from([0.0, 0.0], 1.0, &steps);
        let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
        assert!(
            matches!(e, MissionError::OutOfRange { slot: 51, .. }),
            "{e:?}"
        );
    }

    #[test]
    fn error_sensing_slot_that_moves() {
        let mut p = small_plan();
        // slot 5 senses but moves: also breaks nothing else if the rest follows
        p.slots[4].velocity = [1.0, 0.0];
        for s in &mut p.slots[5..] {
            s.position[0] += 1.0;
        }
        p.end[0] += 1.0;
        let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
        assert!(matches!(e, MissionError::InvalidPlan(_)), "{e:?}");
        assert!(e.to_string().contains("slot 5"));
    }

    /// 2 items per slot with alternating speeds: 33 000 slots → 66 000 items.
    pub(crate) fn huge_plan() -> Plan {
        let steps: Vec<([f64; 2], Option<&str>)> = (0..33_000)
            .map(|k| {
                let s = if k % 2 == 0 { 0.5 } else { 0.6 };
                (
                    [s * ((k / 2000) as f64).cos(), s * ((k / 2000) as f64).sin()],
                    None,
                )
            })
            .collect();
        plan_from([0.0, 0.0], 1.0, &steps)
    }

    #[test]
    fn error_too_many_items() {
        let p = huge_plan();
        let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
        match &e {
            MissionError::TooManyItems { count, max } => {
                assert!(*count > 65_535);
                assert_eq!(*max, 65_535);
            }
            other => panic!("{other:?}"),
        }
        let msg = e.to_string();
        assert!(msg.contains("--merge-tolerance"), "{msg}");
        assert!(msg.contains(&format!("{}", 66_002)), "{msg}");
        // merging fixes it
        let o = MissionOptions {
            merge_tolerance: Some(0.2),
            ..Default::default()
        };
        let m = build_mission(&p, &o).unwrap();
        assert!(m.items.len() < 100, "{}", m.items.len());
    }

    #[test]
    fn error_bad_options() {
        for o in [
            MissionOptions {
                merge_tolerance: Some(-1.0),
                ..Default::default()
            },
            MissionOptions {
                speed_tolerance: f64::NAN,
                ..Default::default()
            },
            MissionOptions {
                acceptance_radius_m: 300.0,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                build_mission(&small_plan(), &o),
                Err(MissionError::BadOptions(_))
            ));
        }
    }

    #[test]
    fn idle_zero_velocity_slot_becomes_loiter() {
        let mut steps: Vec<([f64; 2], Option<&str>)> = vec![([3.0, 0.0], None); 2];
        steps.push(([0.0, 0.0], None));
        steps.extend(vec![([3.0, 0.0], None); 2]);
        let plan = plan_from([0.0, 0.0], 0.5, &steps);
        let m = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
        let k = m
            .items
            .iter()
            .position(|i| i.command == MAV_CMD_NAV_LOITER_TIME)
            .unwrap();
        assert_eq!(m.items[k].param1, 0.5);
        assert_eq!(m.item_slots[k], Some(SlotRange::new(3, 3)));
        assert!(m.notes.iter().any(|n| n.contains("whole seconds")));
        // the speed is not re-commanded after the hover
        let n_speed = m
            .items
            .iter()
            .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
            .count();
        assert_eq!(n_speed, 1);
    }

    #[test]
    fn parse_and_display() {
        assert_eq!(
            "ardupilot".parse::<Autopilot>().unwrap(),
            Autopilot::Ardupilot
        );
        assert_eq!("PX4".parse::<Autopilot>().unwrap(), Autopilot::Px4);
        assert!("inav".parse::<Autopilot>().is_err());
        assert_eq!(Autopilot::Px4.to_string(), "px4");
        assert_eq!(
            serde_json::to_string(&Autopilot::Ardupilot).unwrap(),
            "\"ardupilot\""
        );
        assert_eq!("rtl".parse::<Finish>().unwrap(), Finish::Rtl);
        assert_eq!(Finish::default(), Finish::Hold);
        assert_eq!(Finish::Land.to_string(), "land");
    }
}
