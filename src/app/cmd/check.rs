//! `isac-planner check SCENARIO`: validate a scenario and print a
//! one-paragraph summary. A scenario that a cheap proof shows infeasible
//! ([`crate::bound::quick_infeasibility`]: E > N, Σ n_e > N, a path out of
//! reach) exits 3 with the proof, as `plan` would.

use crate::app::args::CheckArgs;
use crate::app::error::AppError;
use crate::error::Error;
use crate::scenario::Scenario;

/// Reads and validates the scenario, tries the cheap infeasibility proofs;
/// prints its summary on stdout.
pub fn run(a: &CheckArgs) -> Result<(), AppError> {
    let path = &a.scenario;
    let sc = Scenario::from_path(path)?;
    if let Some(proof) = crate::bound::quick_infeasibility(&sc) {
        return Err(Error::Infeasible(format!("{}: {proof}", path.display())).into());
    }
    let m = &sc.mission;
    println!(
        "{}: mission \"{}\", T = {} s in N = {} slots of {} s at H = {} m, from {:?} to {:?}; \
         UAV with M = {} antennas, P_max = {} dBm, v_max = {} m/s, a_max = {} m/s²; \
         K = {} user(s) ({}); E = {} target(s) ({}); origin {:.6} N {:.6} E, {} m AMSL.",
        path.display(),
        m.name,
        m.duration_s,
        sc.n_slots(),
        m.slot_s,
        m.altitude_m,
        m.start,
        m.end,
        sc.m(),
        sc.uav.p_max_dbm,
        sc.uav.v_max_mps,
        sc.uav.a_max_mps2,
        sc.k(),
        sc.users
            .iter()
            .map(|u| format!("{} ≥ {} bps/Hz", u.name, u.min_rate_bps_hz))
            .collect::<Vec<_>>()
            .join(", "),
        sc.e(),
        sc.targets
            .iter()
            .map(|t| format!(
                "{} ≥ {} dB in ≤ {} slots",
                t.name, t.snr_min_db, t.max_sensing_slots
            ))
            .collect::<Vec<_>>()
            .join(", "),
        sc.origin.lat_deg,
        sc.origin.lon_deg,
        sc.origin.alt_amsl_m,
    );
    Ok(())
}
