//! The scenario's limits relaxed by the evaluator's tolerance: the bound
//! holds for every plan the evaluator accepts, i.e. with every constraint
//! met to within [`SLACK`] relative.

use crate::scenario::Scenario;

/// Relative slack of every constraint in the bound: the bound holds for every
/// plan whose constraints hold to within `SLACK` relative (the evaluator's
/// tolerance, `evaluate::REL_TOL`, must not exceed it).
pub const SLACK: f64 = 1e-6;

/// Absolute speed a sensing slot may have and still count as hovering (the
/// evaluator's C10 check on sensing slots).
pub const HOVER_SPEED_SLACK: f64 = 1e-6;

/// An upper limit as the evaluator's `within` reads it: x + SLACK·max(|x|, 1e-9).
pub(crate) fn up(x: f64) -> f64 {
    x + SLACK * x.abs().max(1e-9)
}

/// A lower limit as the evaluator's `within` reads it: a requirement `th ≤ got`
/// passes for every got ≥ min(th/(1+SLACK), th − SLACK·1e-9).
pub(crate) fn down(x: f64) -> f64 {
    (x / (1.0 + SLACK)).min(x - SLACK * 1e-9)
}

/// The scenario's limits, relaxed by the evaluator's tolerance.
pub(crate) struct Relaxed {
    /// v_max (C10).
    pub v_max: f64,
    /// Speed change per slot between two slots, including the hover slack.
    pub dv: f64,
    /// Speed of a "hovering" slot.
    pub eps_v: f64,
    /// Total distance the tolerances can fake (position links and hover drift), m.
    pub eps_dist: f64,
    /// P_max (C1).
    pub p_max: f64,
    /// Largest ‖ΣW − R_d‖_F in a sensing slot (C3).
    pub c3_dev: f64,
}

/// The relaxed limits of `sc`.
pub(crate) fn relaxed(sc: &Scenario) -> Relaxed {
    let n = sc.n_slots() as f64;
    let scale = sc
        .mission
        .start
        .iter()
        .chain(sc.mission.end.iter())
        .fold(1.0f64, |a, x| a.max(x.abs()));
    let eps_v = HOVER_SPEED_SLACK;
    Relaxed {
        v_max: up(sc.uav.v_max_mps),
        dv: up(sc.uav.a_max_mps2 * sc.dt()) + eps_v,
        eps_v,
        // N + 1 position links (start, N − 1 slot links, end), each off by ≤ SLACK·scale,
        // and ≤ N hover slots drifting at ≤ eps_v.
        eps_dist: (n + 1.0) * SLACK * scale * (1.0 + 1e-9) + n * eps_v * sc.dt(),
        p_max: up(sc.p_max_w()),
        c3_dev: up(sc.sensing.beampattern_tolerance * sc.p_d_w()),
    }
}
