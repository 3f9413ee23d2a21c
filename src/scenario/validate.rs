//! Validation of a parsed scenario, value by value, against the documented
//! limits ([`super::limits`]); the first offending key and why.

use std::collections::HashSet;

use super::limits::{self as lim, Limit};
use super::{Scenario, Target, User};

/// The offending dotted key and the message.
pub(super) type Invalid = (String, String);

fn check(key: &str, v: f64, limit: Limit) -> Result<(), Invalid> {
    limit.check(v).map_err(|m| (key.to_string(), m))
}

fn point(key: &str, p: [f64; 2]) -> Result<(), Invalid> {
    if p.iter()
        .all(|x| x.is_finite() && x.abs() <= lim::MAX_POSITION_M)
    {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("{p:?} is not a finite position within 1000 km of the origin"),
        ))
    }
}

fn int_in(key: &str, v: i64, (lo, hi): (i64, i64)) -> Result<(), Invalid> {
    if v < lo {
        Err((key.into(), format!("{v} must be >= {lo}")))
    } else if v > hi {
        Err((
            key.into(),
            format!("{v} is above {hi}, the largest value this tool accepts (README, \"Scenario limits\")"),
        ))
    } else {
        Ok(())
    }
}

/// Characters a name must not hold: control characters (C0, DEL, C1: ESC,
/// NUL, CR, LF, TAB, …), the Unicode line and paragraph separators and the
/// bidirectional formatting characters (which reorder what a terminal
/// shows).
pub fn is_unprintable(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{061C}' | '\u{200E}' | '\u{200F}' | '\u{2028}' | '\u{2029}'
        )
        || ('\u{202A}'..='\u{202E}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
}

/// A name: not empty, at most [`lim::MAX_NAME_BYTES`], printable (the bad
/// character and the name are shown escaped).
pub(super) fn name(key: &str, s: &str) -> Result<(), Invalid> {
    if s.trim().is_empty() {
        return Err((key.into(), "must not be empty".into()));
    }
    if let Some(c) = s.chars().find(|&c| is_unprintable(c)) {
        return Err((
            key.into(),
            format!(
                "\"{}\" contains the control character U+{:04X} ({}); names must be printable text",
                s.escape_debug(),
                c as u32,
                c.escape_debug()
            ),
        ));
    }
    if s.len() > lim::MAX_NAME_BYTES {
        return Err((
            key.into(),
            format!("{} bytes long, more than {}", s.len(), lim::MAX_NAME_BYTES),
        ));
    }
    Ok(())
}

impl Scenario {
    /// Checks every value; returns the offending key and why.
    pub(super) fn validate(&self) -> Result<(), Invalid> {
        self.validate_mission()?;
        self.validate_origin()?;
        self.validate_uav()?;
        self.validate_radio()?;
        self.validate_users()?;
        self.validate_targets()?;
        let s = &self.solver;
        int_in(
            "solver.max_iterations",
            s.max_iterations,
            lim::MAX_ITERATIONS,
        )?;
        check("solver.tolerance", s.tolerance, lim::SOLVER_TOLERANCE)
    }

    fn validate_mission(&self) -> Result<(), Invalid> {
        let m = &self.mission;
        check("mission.duration_s", m.duration_s, lim::DURATION_S)?;
        check("mission.slot_s", m.slot_s, lim::SLOT_S)?;
        check("mission.altitude_m", m.altitude_m, lim::ALTITUDE_M)?;
        point("mission.start", m.start)?;
        point("mission.end", m.end)?;
        name("mission.name", &m.name)?;
        let n = m.duration_s / m.slot_s;
        if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
            return Err((
                "mission.slot_s".into(),
                format!(
                    "duration_s / slot_s = {} / {} = {n} must be a whole number of slots (N >= 1)",
                    m.duration_s, m.slot_s
                ),
            ));
        }
        if n.round() > lim::MAX_SLOTS as f64 {
            return Err((
                "mission.slot_s".into(),
                format!("N = {n} slots is more than {}", lim::MAX_SLOTS),
            ));
        }
        Ok(())
    }

    fn validate_origin(&self) -> Result<(), Invalid> {
        let o = &self.origin;
        if !(o.lat_deg.is_finite() && (-90.0..=90.0).contains(&o.lat_deg)) {
            return Err((
                "origin.lat_deg".into(),
                format!("{} is not a latitude in [-90, 90]", o.lat_deg),
            ));
        }
        if !(o.lon_deg.is_finite() && (-180.0..=180.0).contains(&o.lon_deg)) {
            return Err((
                "origin.lon_deg".into(),
                format!("{} is not a longitude in [-180, 180]", o.lon_deg),
            ));
        }
        check("origin.alt_amsl_m", o.alt_amsl_m, lim::ALT_AMSL_M)
    }

    fn validate_uav(&self) -> Result<(), Invalid> {
        let u = &self.uav;
        check("uav.v_max_mps", u.v_max_mps, lim::V_MAX_MPS)?;
        check("uav.a_max_mps2", u.a_max_mps2, lim::A_MAX_MPS2)?;
        if u.antennas < 1 || u.antennas > 64 {
            return Err((
                "uav.antennas".into(),
                format!("{} must be between 1 and 64", u.antennas),
            ));
        }
        check(
            "uav.antenna_spacing_wavelengths",
            u.antenna_spacing_wavelengths,
            lim::ANTENNA_SPACING,
        )?;
        check("uav.p_max_dbm", u.p_max_dbm, lim::P_MAX_DBM)?;
        let r = &u.rotor;
        let p = "uav.rotor.";
        for (key, v, limit) in [
            (
                "blade_profile_power_w",
                r.blade_profile_power_w,
                lim::BLADE_PROFILE_POWER_W,
            ),
            ("induced_power_w", r.induced_power_w, lim::INDUCED_POWER_W),
            (
                "blade_angular_velocity_rps",
                r.blade_angular_velocity_rps,
                lim::BLADE_ANGULAR_VELOCITY,
            ),
            ("rotor_radius_m", r.rotor_radius_m, lim::ROTOR_RADIUS_M),
            (
                "mean_induced_velocity_mps",
                r.mean_induced_velocity_mps,
                lim::MEAN_INDUCED_VELOCITY,
            ),
            (
                "fuselage_drag_ratio",
                r.fuselage_drag_ratio,
                lim::FUSELAGE_DRAG_RATIO,
            ),
            ("air_density_kgpm3", r.air_density_kgpm3, lim::AIR_DENSITY),
            ("rotor_solidity", r.rotor_solidity, lim::ROTOR_SOLIDITY),
            (
                "rotor_disc_area_m2",
                r.rotor_disc_area_m2,
                lim::ROTOR_DISC_AREA_M2,
            ),
        ] {
            check(&format!("{p}{key}"), v, limit)?;
        }
        Ok(())
    }

    fn validate_radio(&self) -> Result<(), Invalid> {
        check("channel.beta0_db", self.channel.beta0_db, lim::BETA0_DB)?;
        check("channel.noise_dbm", self.channel.noise_dbm, lim::NOISE_DBM)?;
        let s = &self.sensing;
        check("sensing.noise_dbm", s.noise_dbm, lim::NOISE_DBM)?;
        check(
            "sensing.desired_power_dbm",
            s.desired_power_dbm,
            lim::DESIRED_POWER_DBM,
        )?;
        check(
            "sensing.beampattern_tolerance",
            s.beampattern_tolerance,
            lim::BEAMPATTERN_TOLERANCE,
        )?;
        if s.desired_power_dbm > self.uav.p_max_dbm {
            return Err((
                "sensing.desired_power_dbm".into(),
                format!(
                    "{} dBm exceeds uav.p_max_dbm = {} dBm: the desired beam R_d cannot be transmitted (C1)",
                    s.desired_power_dbm, self.uav.p_max_dbm
                ),
            ));
        }
        Ok(())
    }

    fn validate_users(&self) -> Result<(), Invalid> {
        if self.users.is_empty() {
            return Err((
                "users".into(),
                "at least one [[users]] entry is required (K >= 1)".into(),
            ));
        }
        count("users", self.users.len())?;
        let mut names = HashSet::new();
        for (i, us) in self.users.iter().enumerate() {
            let p = format!("users[{i}]");
            unique_name(&p, &us.name, &mut names)?;
            let User {
                position,
                min_rate_bps_hz,
                ..
            } = us;
            point(&format!("{p}.position"), *position)?;
            check(
                &format!("{p}.min_rate_bps_hz"),
                *min_rate_bps_hz,
                lim::MIN_RATE_BPS_HZ,
            )?;
        }
        Ok(())
    }

    fn validate_targets(&self) -> Result<(), Invalid> {
        count("targets", self.targets.len())?;
        let mut names = HashSet::new();
        for (i, t) in self.targets.iter().enumerate() {
            let p = format!("targets[{i}]");
            unique_name(&p, &t.name, &mut names)?;
            let Target {
                position,
                rcs_m2,
                snr_min_db,
                max_sensing_slots,
                hover_radius_m,
                ..
            } = t;
            point(&format!("{p}.position"), *position)?;
            check(&format!("{p}.rcs_m2"), *rcs_m2, lim::RCS_M2)?;
            check(&format!("{p}.snr_min_db"), *snr_min_db, lim::SNR_MIN_DB)?;
            int_in(
                &format!("{p}.max_sensing_slots"),
                *max_sensing_slots,
                lim::MAX_SENSING_SLOTS,
            )?;
            check(
                &format!("{p}.hover_radius_m"),
                *hover_radius_m,
                lim::HOVER_RADIUS_M,
            )?;
        }
        Ok(())
    }
}

fn count(key: &str, n: usize) -> Result<(), Invalid> {
    if n > lim::MAX_USERS_OR_TARGETS {
        return Err((
            key.into(),
            format!("{n} entries, more than {}", lim::MAX_USERS_OR_TARGETS),
        ));
    }
    Ok(())
}

/// `{prefix}.name`: a valid name not seen before in `seen`.
fn unique_name(prefix: &str, s: &str, seen: &mut HashSet<String>) -> Result<(), Invalid> {
    let key = format!("{prefix}.name");
    name(&key, s)?;
    if !seen.insert(s.to_string()) {
        return Err((key, format!("duplicate name \"{s}\"")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_with_control_characters_are_refused_escaped() {
        // ESC starts a terminal colour sequence; it is shown as \u{1b}.
        let (key, msg) = name("mission.name", "fig\u{1b}[31m3").unwrap_err();
        assert_eq!(key, "mission.name");
        assert_eq!(
            msg,
            "\"fig\\u{1b}[31m3\" contains the control character U+001B (\\u{1b}); names must be printable text"
        );
        for bad in [
            "a\0b",
            "a\rb",
            "a\nb",
            "a\tb",
            "a\u{7f}",
            "a\u{9b}",
            "a\u{202e}b",
        ] {
            let (_, msg) = name("users[0].name", bad).unwrap_err();
            assert!(!msg.chars().any(is_unprintable), "{msg:?}");
        }
        // Printable Unicode is fine.
        assert!(name("targets[0].name", "Zielpunkt Ä-1 (北)").is_ok());
        assert!(name("targets[0].name", &"x".repeat(257)).is_err());
    }
}
