//! What the plan reader checks beyond the JSON types (issue 18): every
//! number inside the range the scenario format allows (a plan is made from
//! a scenario; JSON numbers are always finite), a slot count within
//! [`MAX_SLOTS`], and every text printable. The first offending key and
//! why.

use crate::scenario::is_unprintable;
use crate::scenario::limits::{self as lim, MAX_POSITION_M, MAX_SLOTS};

use super::Plan;

/// Speeds and beam amplitudes above this are not numbers a plan can mean
/// (10⁶ m/s; 10⁶ √W, i.e. 10¹² W).
const ABSURD: f64 = 1e6;

type Invalid = (String, String);

fn range(key: &str, v: f64, limit: lim::Limit) -> Result<(), Invalid> {
    limit.check(v).map_err(|m| (key.to_string(), m))
}

fn pair(key: &str, p: [f64; 2], max: f64) -> Result<(), Invalid> {
    if p.iter().all(|x| x.is_finite() && x.abs() <= max) {
        Ok(())
    } else {
        Err((key.into(), format!("{p:?} is outside ±{max:e}")))
    }
}

fn text(key: &str, s: &str) -> Result<(), Invalid> {
    match s.chars().find(|&c| is_unprintable(c)) {
        Some(c) => Err((
            key.into(),
            format!(
                "\"{}\" contains the control character U+{:04X}",
                s.escape_debug(),
                c as u32
            ),
        )),
        None => Ok(()),
    }
}

/// The header: δt, H, the origin, start and end, the texts.
fn check_header(p: &Plan) -> Result<(), Invalid> {
    range("slot_s", p.slot_s, lim::SLOT_S)?;
    range("altitude_m", p.altitude_m, lim::ALTITUDE_M)?;
    let o = &p.origin;
    if !(-90.0..=90.0).contains(&o.lat_deg) {
        return Err((
            "origin.lat_deg".into(),
            format!("{} is not a latitude in [-90, 90]", o.lat_deg),
        ));
    }
    if !(-180.0..=180.0).contains(&o.lon_deg) {
        return Err((
            "origin.lon_deg".into(),
            format!("{} is not a longitude in [-180, 180]", o.lon_deg),
        ));
    }
    range("origin.alt_amsl_m", o.alt_amsl_m, lim::ALT_AMSL_M)?;
    pair("start", p.start, MAX_POSITION_M)?;
    pair("end", p.end, MAX_POSITION_M)?;
    text("scenario", &p.scenario)?;
    text("scheme", &p.scheme)?;
    for (i, v) in p.violations.iter().enumerate() {
        text(&format!("violations[{i}]"), v)?;
    }
    for (i, u) in p.users.iter().enumerate() {
        text(&format!("users[{i}].name"), &u.name)?;
    }
    for (i, t) in p.targets.iter().enumerate() {
        text(&format!("targets[{i}].name"), &t.name)?;
    }
    for (i, it) in p.iterations.iter().enumerate() {
        text(
            &format!("iterations[{i}].step"),
            it.step.as_deref().unwrap_or(""),
        )?;
    }
    if let Some(r) = &p.report {
        for (i, n) in r.notes.iter().chain(&r.solver_statuses).enumerate() {
            text(&format!("report (line {i})"), n)?;
        }
    }
    Ok(())
}

/// The slots: at most [`MAX_SLOTS`], positions within the scenario's
/// range, speeds and beam entries not absurd, printable target names.
fn check_slots(p: &Plan) -> Result<(), Invalid> {
    if p.slots.len() > MAX_SLOTS {
        return Err((
            "slots".into(),
            format!("{} slots, more than {MAX_SLOTS}", p.slots.len()),
        ));
    }
    for (i, s) in p.slots.iter().enumerate() {
        let k = |f: &str| format!("slots[{i}].{f}");
        pair(&k("position"), s.position, MAX_POSITION_M)?;
        pair(&k("velocity"), s.velocity, ABSURD)?;
        if let Some(t) = &s.sensing_target {
            text(&k("sensing_target"), t)?;
        }
        let beams = s.beamformers.iter().chain(s.sensing_beamformer.iter());
        for w in beams.flatten() {
            pair(&k("beamformers"), *w, ABSURD)?;
        }
    }
    Ok(())
}

/// Every check of the reader; the offending key and why.
pub(super) fn check_plan(p: &Plan) -> Result<(), Invalid> {
    check_header(p)?;
    check_slots(p)
}
