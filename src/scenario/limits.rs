//! The scenario's documented limits (README, "Scenario limits"): every
//! number must be finite and inside a physical range, so that absurd
//! values (v_max = 1e100 m/s, noise −1e308 dBm, RCS 1e308 m²) are refused
//! as bad input (exit 2) with the key and the limit, never carried into the
//! models, the bound or the solvers.
//!
//! The ranges are generous for a rotary-wing UAV over a few kilometres and
//! keep every derived quantity (powers in W, N, distances) well inside f64
//! and MAVLink's float32 fields.

/// A closed or half-open range `[lo, hi]` / `(lo, hi]` for one key, with
/// the unit its message names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The lower end.
    pub lo: f64,
    /// Whether `lo` itself is excluded (`(lo, hi]`).
    pub lo_open: bool,
    /// The upper end (included).
    pub hi: f64,
    /// The unit of the key, as the message prints it (" m/s", " dBm", "").
    pub unit: &'static str,
}

const fn above(lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        lo,
        lo_open: true,
        hi,
        unit,
    }
}

const fn from(lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        lo,
        lo_open: false,
        hi,
        unit,
    }
}

/// The largest scenario file this tool reads: 16 MiB (paper-fig3 is 2 KB; a
/// scenario with 100 000 targets is about 15 MB).
pub const MAX_SCENARIO_BYTES: u64 = 16 * crate::util::MIB;

/// The most slots a scenario may have (N = T/δt).
pub const MAX_SLOTS: usize = 100_000;

/// The most users (K) and the most targets (E) a scenario may list.
pub const MAX_USERS_OR_TARGETS: usize = 100_000;

/// Every position (start, end, users, targets): within 1000 km of the origin
/// on each axis.
pub const MAX_POSITION_M: f64 = 1e6;

/// The longest name (`[mission].name`, user and target names), in bytes.
pub const MAX_NAME_BYTES: usize = 256;

/// `mission.duration_s`, T: up to 10⁶ s.
pub const DURATION_S: Limit = above(0.0, 1e6, " s");
/// `mission.slot_s`, δt: up to an hour.
pub const SLOT_S: Limit = above(0.0, 3600.0, " s");
/// `mission.altitude_m`, H: up to 10 km.
pub const ALTITUDE_M: Limit = above(0.0, 1e4, " m");
/// `origin.alt_amsl_m`: from the Dead Sea shore (−430 m) to above Everest.
pub const ALT_AMSL_M: Limit = from(-1000.0, 1e4, " m");
/// `uav.v_max_mps`: up to 100 m/s (360 km/h).
pub const V_MAX_MPS: Limit = above(0.0, 100.0, " m/s");
/// `uav.a_max_mps2`: up to 100 m/s² (about 10 g).
pub const A_MAX_MPS2: Limit = above(0.0, 100.0, " m/s²");
/// `uav.antenna_spacing_wavelengths`: up to 10 wavelengths.
pub const ANTENNA_SPACING: Limit = above(0.0, 10.0, " wavelengths");
/// `uav.p_max_dbm`: −100 dBm (0.1 pW) to 60 dBm (1 kW).
pub const P_MAX_DBM: Limit = from(-100.0, 60.0, " dBm");
/// `sensing.desired_power_dbm`: from −100 dBm; at most `uav.p_max_dbm` (C1).
pub const DESIRED_POWER_DBM: Limit = from(-100.0, 60.0, " dBm");
/// `channel.beta0_db`, β₀ at 1 m: −200 dB to 0 dB (a passive channel).
pub const BETA0_DB: Limit = from(-200.0, 0.0, " dB");
/// `channel.noise_dbm` and `sensing.noise_dbm`: −250 dBm to 0 dBm.
pub const NOISE_DBM: Limit = from(-250.0, 0.0, " dBm");
/// `sensing.beampattern_tolerance` (C3): up to 1 (at 1 the ball
/// ‖ΣW − R_d‖_F ≤ ‖R_d‖_F already reaches ΣW = 0).
pub const BEAMPATTERN_TOLERANCE: Limit = above(0.0, 1.0, "");
/// `users[k].min_rate_bps_hz`, R_min: 0 to 100 bps/Hz.
pub const MIN_RATE_BPS_HZ: Limit = from(0.0, 100.0, " bps/Hz");
/// `targets[e].rcs_m2`, ϑ: up to 10⁶ m² (a large ship is 10⁴–10⁵ m²).
pub const RCS_M2: Limit = above(0.0, 1e6, " m²");
/// `targets[e].snr_min_db`: −200 dB to 200 dB.
pub const SNR_MIN_DB: Limit = from(-200.0, 200.0, " dB");
/// `targets[e].hover_radius_m`, D: up to 10 km.
pub const HOVER_RADIUS_M: Limit = above(0.0, 1e4, " m");
/// `targets[e].max_sensing_slots`: 1 to [`MAX_SLOTS`].
pub const MAX_SENSING_SLOTS: (i64, i64) = (1, MAX_SLOTS as i64);
/// `solver.max_iterations`: 1 to 10 000.
pub const MAX_ITERATIONS: (i64, i64) = (1, 10_000);
/// `solver.tolerance`: up to 1 (relative objective change).
pub const SOLVER_TOLERANCE: Limit = above(0.0, 1.0, "");

/// `uav.rotor.blade_profile_power_w`, P_o: up to 100 kW.
pub const BLADE_PROFILE_POWER_W: Limit = above(0.0, 1e5, " W");
/// `uav.rotor.induced_power_w`, P_i: up to 100 kW.
pub const INDUCED_POWER_W: Limit = above(0.0, 1e5, " W");
/// `uav.rotor.blade_angular_velocity_rps`, Ω: up to 10⁴ rad/s.
pub const BLADE_ANGULAR_VELOCITY: Limit = above(0.0, 1e4, " rad/s");
/// `uav.rotor.rotor_radius_m`, r: up to 100 m.
pub const ROTOR_RADIUS_M: Limit = above(0.0, 100.0, " m");
/// `uav.rotor.mean_induced_velocity_mps`, v₀: up to 100 m/s.
pub const MEAN_INDUCED_VELOCITY: Limit = above(0.0, 100.0, " m/s");
/// `uav.rotor.fuselage_drag_ratio`, r₀: 0 to 100.
pub const FUSELAGE_DRAG_RATIO: Limit = from(0.0, 100.0, "");
/// `uav.rotor.air_density_kgpm3`, ρ: up to 100 kg/m³ (sea level: 1.225).
pub const AIR_DENSITY: Limit = above(0.0, 100.0, " kg/m³");
/// `uav.rotor.rotor_solidity`, s: up to 1.
pub const ROTOR_SOLIDITY: Limit = above(0.0, 1.0, "");
/// `uav.rotor.rotor_disc_area_m2`, A_r: up to 10⁴ m².
pub const ROTOR_DISC_AREA_M2: Limit = above(0.0, 1e4, " m²");

/// `v` as a message prints it: plainly (`-15`, `0.001`), in exponent form
/// when huge or tiny (`1e308`, `5e-324`).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a != 0.0 && !(1e-6..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Limit {
    /// Whether `x` is finite and inside the range; else why not (the
    /// message completes "key `K`: ").
    pub fn check(&self, x: f64) -> Result<(), String> {
        let v = num(x);
        if !x.is_finite() {
            return Err(format!("{v} is not a finite number"));
        }
        if self.lo_open && x <= self.lo {
            return Err(format!("{v} must be > {}", num(self.lo)));
        }
        if !self.lo_open && x < self.lo {
            return Err(format!("{v} must be >= {}", num(self.lo)));
        }
        if x > self.hi {
            return Err(format!(
                "{v} is above {}{}, the largest value this tool accepts (README, \"Scenario limits\")",
                num(self.hi),
                self.unit
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_read_as_their_messages_say() {
        // (0, 100] m/s: 0 and −15 below, 100 in, 100.5 and 1e100 above.
        assert_eq!(V_MAX_MPS.check(-15.0).unwrap_err(), "-15 must be > 0");
        assert_eq!(V_MAX_MPS.check(0.0).unwrap_err(), "0 must be > 0");
        assert!(V_MAX_MPS.check(100.0).is_ok());
        assert_eq!(
            V_MAX_MPS.check(1e100).unwrap_err(),
            "1e100 is above 100 m/s, the largest value this tool accepts (README, \"Scenario limits\")"
        );
        assert_eq!(
            NOISE_DBM.check(-1e308).unwrap_err(),
            "-1e308 must be >= -250"
        );
        assert_eq!(num(5e-324), "5e-324");
        assert_eq!(num(0.001), "0.001");
        assert_eq!(num(1e6), "1000000");
        assert!(NOISE_DBM.check(-250.0).is_ok() && NOISE_DBM.check(0.0).is_ok());
        assert_eq!(
            RCS_M2.check(f64::NAN).unwrap_err(),
            "NaN is not a finite number"
        );
        assert!(BEAMPATTERN_TOLERANCE.check(1e-9).is_ok());
        assert!(BEAMPATTERN_TOLERANCE.check(1.0).is_ok());
        assert!(BEAMPATTERN_TOLERANCE.check(1e308).is_err());
    }
}
