//! The evaluator's tolerance: every constraint check and every figure
//! comparison is relative, at [`REL_TOL`].

use crate::bound::SLACK;

/// Relative tolerance of every constraint check and figure comparison.
pub const REL_TOL: f64 = 1e-6;

// The lower bound holds for plans feasible to within its SLACK; the evaluator
// must not accept more than that.
const _: () = assert!(REL_TOL <= SLACK);

/// The dB value written for a target that is never sensed (Γ = 0), which
/// JSON cannot carry as −∞.
pub const SNR_DB_FLOOR: f64 = -300.0;

/// `a` equals `b` to [`REL_TOL`] of `scale` (at least 1).
pub(crate) fn near(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= REL_TOL * scale.abs().max(1.0)
}

/// `value ≤ bound` to [`REL_TOL`] of the bound (at least 1e-9 absolute scale).
pub(crate) fn within(value: f64, bound: f64) -> bool {
    value <= bound + REL_TOL * bound.abs().max(1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_are_relative() {
        // 10 + 1e-5 ≤ 10 + 1e-6·10 = 10.00001: just within; 10.0000101 is not.
        assert!(within(10.0 + 1e-5, 10.0));
        assert!(!within(10.0 + 1.01e-5, 10.0));
        // A zero bound allows 1e-6·1e-9 = 1e-15.
        assert!(within(1e-15, 0.0) && !within(1e-14, 0.0));
        // near: scale below 1 counts as 1, so 0.5e-6 apart is near.
        assert!(near(0.0, 0.5e-6, 1e-3) && !near(0.0, 2e-6, 1e-3));
    }
}
