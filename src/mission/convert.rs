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
//!      [`STATIONARY_M`](super::STATIONARY_M)): also one `NAV_LOITER_TIME` of its duration at that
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

use super::built::{Mission, SlotRange};
use super::commands;
use super::error::{MissionError, MAX_MISSION_ITEMS};
use super::geodesy;
use super::geometry::{advance, dist, dist_to_segment};
use super::item::MissionItem;
use super::options::{Autopilot, Finish, MissionOptions};
use super::segments::{segments, Segment};
use super::validate::validate_plan;
use crate::plan::Plan;

/// The items as they are made, with the figures gathered on the way.
struct Builder<'a> {
    plan: &'a Plan,
    opts: &'a MissionOptions,
    /// Flight altitude above home (frame 3 z).
    alt: f32,
    items: Vec<MissionItem>,
    slots: Vec<Option<SlotRange>>,
    /// The speed of the last DO_CHANGE_SPEED.
    last_speed: Option<f64>,
    /// Where the previous navigation item left the vehicle.
    prev_point: [f64; 2],
    max_dev: f64,
    fly_dist: f64,
    fly_time: f64,
    fractional_loiters: usize,
}

impl<'a> Builder<'a> {
    fn new(plan: &'a Plan, opts: &'a MissionOptions) -> Self {
        Builder {
            plan,
            opts,
            alt: plan.altitude_m as f32,
            items: Vec::new(),
            slots: Vec::new(),
            last_speed: None,
            prev_point: plan.start,
            max_dev: 0.0,
            fly_dist: 0.0,
            fly_time: 0.0,
            fractional_loiters: 0,
        }
    }

    fn push(&mut self, item: MissionItem, slots: Option<SlotRange>) {
        self.items.push(item);
        self.slots.push(slots);
    }

    /// degE7 of local point p, or [`MissionError::OutOfRange`] naming `slot`.
    fn pos(&self, slot: usize, p: [f64; 2]) -> Result<(i32, i32), MissionError> {
        geodesy::local_to_e7(&self.plan.origin, p[0], p[1]).map_err(|message| {
            MissionError::OutOfRange {
                slot,
                east: p[0],
                north: p[1],
                message,
            }
        })
    }

    /// ArduPilot's home item 0, then the TAKEOFF at the plan's start.
    fn home_and_takeoff(&mut self) -> Result<(), MissionError> {
        if self.opts.autopilot.has_home_item() {
            let origin = &self.plan.origin;
            let e7 = |deg: f64| {
                geodesy::deg_to_e7(deg)
                    .ok_or_else(|| MissionError::BadOrigin(format!("{deg} is not a coordinate")))
            };
            let (x, y) = (e7(origin.lat_deg)?, e7(origin.lon_deg)?);
            self.push(commands::home(x, y, origin.alt_amsl_m as f32), None);
        }
        let (sx, sy) = self.pos(1, self.plan.start)?;
        self.push(commands::takeoff(sx, sy, self.alt), None);
        Ok(())
    }

    /// Slots first..=last (0-based) flown to `to`: a DO_CHANGE_SPEED when the
    /// chord speed differs from the last commanded one, then the WAYPOINT.
    fn leg(&mut self, first: usize, last: usize, to: [f64; 2]) -> Result<(), MissionError> {
        let dt = self.plan.slot_s;
        let range = SlotRange::new(first + 1, last + 1);
        let duration = (last - first + 1) as f64 * dt;
        let chord = dist(to, self.plan.slots[first].position);
        let speed = chord / duration;
        self.fly_dist += chord;
        self.fly_time += duration;
        if self
            .last_speed
            .is_none_or(|s| (speed - s).abs() > self.opts.speed_tolerance)
        {
            self.push(commands::change_speed(speed as f32), Some(range));
            self.last_speed = Some(speed);
        }
        let (x, y) = self.pos(last + 1, to)?;
        let accept = self.opts.acceptance_radius_m as f32;
        self.push(commands::waypoint(x, y, self.alt, accept), Some(range));
        for s in &self.plan.slots[first..=last] {
            let q = advance(s.position, s.velocity, dt);
            self.max_dev = self.max_dev.max(dist_to_segment(q, self.prev_point, to));
        }
        self.prev_point = to;
        Ok(())
    }

    /// Slots first..=last (0-based) hovering at `at`: one LOITER_TIME of their duration.
    fn hover(&mut self, first: usize, last: usize, at: [f64; 2]) -> Result<(), MissionError> {
        let dt = self.plan.slot_s;
        let range = SlotRange::new(first + 1, last + 1);
        let seconds = (last - first + 1) as f64 * dt;
        if (seconds - seconds.round()).abs() > 1e-6 {
            self.fractional_loiters += 1;
        }
        let (x, y) = self.pos(first + 1, at)?;
        self.push(
            commands::loiter_time(seconds as f32, x, y, self.alt),
            Some(range),
        );
        self.max_dev = self.max_dev.max(dist(at, self.prev_point));
        for s in &self.plan.slots[first..=last] {
            let q = advance(s.position, s.velocity, dt);
            self.max_dev = self.max_dev.max(dist(q, at));
        }
        self.prev_point = at;
        Ok(())
    }

    /// After the last segment: a WAYPOINT at the plan's end if it was a hover,
    /// then the `finish` item.
    fn end(&mut self, ends_in_hover: bool) -> Result<(), MissionError> {
        let (ex, ey) = self.pos(self.plan.slots.len(), self.plan.end)?;
        if ends_in_hover {
            let accept = self.opts.acceptance_radius_m as f32;
            self.push(commands::waypoint(ex, ey, self.alt, accept), None);
        }
        match self.opts.finish {
            Finish::Hold => {}
            Finish::Land => self.push(commands::land(ex, ey), None),
            Finish::Rtl => self.push(commands::return_to_launch(), None),
        }
        Ok(())
    }

    /// seq 0.. and current on seq 0, within what MISSION_COUNT can carry.
    fn number(&mut self) -> Result<(), MissionError> {
        if self.items.len() > MAX_MISSION_ITEMS {
            return Err(MissionError::TooManyItems {
                count: self.items.len(),
                max: MAX_MISSION_ITEMS,
            });
        }
        for (i, it) in self.items.iter_mut().enumerate() {
            it.seq = i as u16;
            it.current = u8::from(i == 0);
        }
        Ok(())
    }

    /// What ArduPilot will round: fractional loiter seconds, a fractional
    /// acceptance radius.
    fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if self.opts.autopilot != Autopilot::Ardupilot {
            return notes;
        }
        if self.fractional_loiters > 0 {
            notes.push(format!(
                "ArduPilot stores LOITER_TIME in whole seconds: {} hover(s) of \
                 a fractional duration will be truncated",
                self.fractional_loiters
            ));
        }
        let r = self.opts.acceptance_radius_m;
        if r.fract() != 0.0 {
            notes.push(format!(
                "ArduPilot stores the acceptance radius in whole metres: {r} m becomes {} m",
                r.trunc()
            ));
        }
        notes
    }

    fn into_mission(self) -> Mission {
        let notes = self.notes();
        let (plan, opts) = (self.plan, self.opts);
        let cruise = if self.fly_time > 0.0 && self.fly_dist > 0.0 {
            self.fly_dist / self.fly_time
        } else {
            5.0
        };
        Mission {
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
            max_merge_deviation_m: self.max_dev,
            items: self.items,
            item_slots: self.slots,
            notes,
        }
    }
}

/// Converts a plan into a mission (see the module documentation for the
/// items). Fails, without side effects, on an infeasible or malformed plan, a
/// bad origin or position, bad options, or more items than MAVLink can carry.
pub fn build_mission(plan: &Plan, opts: &MissionOptions) -> Result<Mission, MissionError> {
    opts.validate()?;
    validate_plan(plan)?;
    let mut b = Builder::new(plan, opts);
    b.home_and_takeoff()?;
    let segs = segments(plan, opts.merge_tolerance);
    for seg in &segs {
        match seg {
            Segment::Fly {
                first, last, to, ..
            } => b.leg(*first, *last, *to)?,
            Segment::Hover {
                first, last, at, ..
            } => b.hover(*first, *last, *at)?,
        }
    }
    b.end(matches!(segs.last(), Some(Segment::Hover { .. })))?;
    b.number()?;
    // Every float32 field finite (the checks above name the plan key; this
    // one holds for whatever they missed).
    super::wire::check_item_floats(&b.items, false).map_err(MissionError::InvalidPlan)?;
    Ok(b.into_mission())
}

#[cfg(test)]
mod tests;
