//! P4's rate rows (Section III-B): C18, the gains J̃_k expanded in s_k
//! (eq. (J_tilde)), C2a-hat with the DC bound of erratum 3, C2b-hat and the
//! per-slot C2c through the exponential cone; and the exact rate of a slot
//! whose waypoint P4 does not move.

use crate::model::channel::{rate, sinr, steering_vector_cos, user_channel};
use crate::model::horizontal_distance;
use crate::model::CVec;
use crate::optimize::conic::{log_block, nonneg_block, soc_block, square_le_block, Affine, Block};
use crate::scenario::Scenario;

/// G(s) = β₀²·|a(s)ᴴ w|², the beam's gain at a user at squared distance s
/// (a(s) the steering vector at cos θ = H/√s), so |h_kᴴ w|² = G(s_k)/s_k;
/// the paper's J_k\[n\] (eq. (J)) is G for the user's own beam.
pub fn beam_gain(sc: &Scenario, s: f64, w: &CVec) -> f64 {
    let a = steering_vector_cos(
        sc.altitude() / s.sqrt(),
        sc.m(),
        sc.uav.antenna_spacing_wavelengths,
    );
    sc.beta0().powi(2) * a.dotc(w).norm_sqr()
}

/// log2(1 + SINR_k) of one slot at position q with fixed beams (eq. (sinr)).
pub fn slot_rate(sc: &Scenario, q: [f64; 2], beams: &[CVec], sb: Option<&CVec>, k: usize) -> f64 {
    let h = user_channel(
        q,
        sc.users[k].position,
        sc.altitude(),
        sc.m(),
        sc.uav.antenna_spacing_wavelengths,
        sc.beta0(),
    );
    rate(sinr(&h, beams, k, sb, sc.user_noise_w()))
}

/// One user's rate rows in one moving slot of P4, in s' = s_k/sᵗ_k (so the
/// solver sees O(1) numbers) and the scaled auxiliaries μ = t·μ', β = u·β'
/// of the SCA point (t, u = μᵗ, βᵗ at least 1):
/// - C18: s_k ≥ ‖q − d_k‖² + H², i.e. ‖(q − d_k)/√sᵗ‖² ≤ s' − H²/sᵗ;
/// - C2b-hat: Σ_{i≠k} J̃_i(s') + s' ≤ u·β', interference of the other beams
///   (and of a sensing beam) at the user in units of σ²sᵗ;
/// - C2a-hat with the product's DC bound (erratum 3, as in P2):
///   ½(μ' + β')² ≤ J̃_k(s')/(t·u) + μ'ᵗμ' + β'ᵗβ' − ½(μ'ᵗ² + β'ᵗ²);
/// - C2c per slot: r ≤ ln(1 + t·μ') (exponential cone).
///
/// J̃(s') = J(1) + J'(1)(s' − 1) is the first-order expansion of each
/// gain in s (eq. (J_tilde)), not a bound; hence P4's trust region and its
/// acceptance of a step only after the exact evaluator.
#[derive(Debug, Clone)]
pub struct RateRows {
    /// (J(1), J'(1)) of the user's own beam, in units of σ²sᵗ.
    pub own: (f64, f64),
    /// Σ over the other beams of (J(1), J'(1)), same units.
    pub others: (f64, f64),
    /// sᵗ = ‖qᵗ − d_k‖² + H² (m²).
    pub s_t: f64,
    /// The user's position d_k.
    pub user: [f64; 2],
    /// The flight altitude H, m.
    pub altitude: f64,
}

impl RateRows {
    /// The expansions at the slot's current position `q_t` for user k.
    pub fn at(
        sc: &Scenario,
        q_t: [f64; 2],
        beams: &[CVec],
        sb: Option<&CVec>,
        k: usize,
    ) -> RateRows {
        let user = sc.users[k].position;
        let r = horizontal_distance(q_t, user);
        let s_t = r * r + sc.altitude() * sc.altitude();
        let unit = sc.user_noise_w() * s_t;
        // Value and derivative in s' at 1 (central difference, step 1e-6).
        let expand = |w: &CVec| {
            let g = |sp: f64| beam_gain(sc, s_t * sp, w) / unit;
            let h = 1e-6;
            (g(1.0), (g(1.0 + h) - g(1.0 - h)) / (2.0 * h))
        };
        let own = expand(&beams[k]);
        let others = beams
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, w)| w)
            .chain(sb)
            .map(expand)
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        RateRows {
            own,
            others,
            s_t,
            user,
            altitude: sc.altitude(),
        }
    }

    /// SINR and β = interference/(σ²sᵗ) + 1 at the point (s' = 1).
    pub fn point(&self) -> (f64, f64) {
        let beta = self.others.0 + 1.0;
        (self.own.0 / beta, beta)
    }

    /// C18 as a second-order cone: ‖z‖² ≤ w with z = (q − d_k)/√sᵗ and
    /// w = s' − H²/sᵗ, written ‖(z, w/2 − 1/2)‖ ≤ w/2 + 1/2.
    fn c18(&self, q: [usize; 2], sp: usize) -> Block {
        let inv = 1.0 / self.s_t.sqrt();
        let w = Affine::var(sp, 1.0).plus_const(-self.altitude * self.altitude / self.s_t);
        let z: Vec<Affine> = (0..2)
            .map(|d| Affine::var(q[d], inv).plus_const(-self.user[d] * inv))
            .collect();
        let half = w.scale(0.5);
        let mut rest = z;
        rest.push(half.clone().plus_const(-0.5));
        soc_block(half.plus_const(0.5), rest)
    }

    /// The blocks, for variables q (2), s', μ', β', r: C18, C2b-hat,
    /// C2a-hat, μ', β' ≥ 0 and C2c, in that order.
    pub fn blocks(&self, q: [usize; 2], sp: usize, mu: usize, beta: usize, r: usize) -> Vec<Block> {
        let (mu_t, beta_t) = self.point();
        let (t, u) = (mu_t.max(1.0), beta_t.max(1.0));
        let c18 = self.c18(q, sp);
        let lin = |(g, dg): (f64, f64)| Affine::var(sp, dg).plus_const(g - dg);
        let c2b = nonneg_block(vec![Affine::var(beta, u)
            .add_scaled(&lin(self.others), -1.0)
            .plus_var(sp, -1.0)]);
        let (mt, bt) = (mu_t / t, beta_t / u);
        let rhs = lin(self.own)
            .scale(1.0 / (t * u))
            .plus_var(mu, mt)
            .plus_var(beta, bt)
            .plus_const(-0.5 * (mt * mt + bt * bt));
        let c2a = square_le_block(Affine::var(mu, 1.0).plus_var(beta, 1.0), &rhs);
        let bounds = nonneg_block(vec![Affine::var(mu, 1.0), Affine::var(beta, 1.0)]);
        let c2c = log_block(Affine::var(r, 1.0), Affine::var(mu, t).plus_const(1.0));
        vec![c18, c2b, c2a, bounds, c2c]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::p4::blocks::holds;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn beam_gain_follows_the_steering_phase_with_distance() {
        // paper-fig3: M = 6, half-wavelength spacing, H = 40 m, β₀ = 1e-3.
        // w = e₁: |a(s)ᴴ w|² = 1 at any s, so G = β₀² = 1e-6.
        // w = e₁ + e₂: |1 + e^{−jx}|² = 2 + 2 cos x with x = π·H/√s:
        // straight above (s = H²) x = π → 0; at s = 4H² x = π/2 → 2β₀².
        let sc = fig3();
        let h2 = 1600.0;
        let mut e1 = CVec::zeros(6);
        e1[0] = num_complex::Complex64::new(1.0, 0.0);
        let mut e12 = e1.clone();
        e12[1] = num_complex::Complex64::new(1.0, 0.0);
        for s in [h2, 4.0 * h2, 100.0 * h2] {
            assert!((beam_gain(&sc, s, &e1) - 1e-6).abs() < 1e-18);
        }
        assert!(beam_gain(&sc, h2, &e12).abs() < 1e-18);
        assert!((beam_gain(&sc, 4.0 * h2, &e12) - 2e-6).abs() < 1e-15);
    }

    #[test]
    fn rate_rows_hold_tightly_at_the_sca_point_and_match_the_exact_rate() {
        // At q = qᵗ, s' = 1, μ = SINR, β = interference/(σ²sᵗ) + 1 and
        // r = ln(1 + SINR) every row holds, C18 and C2a with equality: a
        // slightly larger μ' breaks C2a. And SINR there is the exact
        // evaluator's SINR of the slot (J(1)/(Σ J_i(1) + 1) in σ²sᵗ units).
        let sc = fig3();
        let d = crate::optimize::heuristic::heuristic_decision(
            &sc,
            crate::optimize::heuristic::Via::Targets,
        )
        .expect("heuristic");
        let i = 5;
        let q = d.positions[i];
        for k in 0..sc.k() {
            let rows = RateRows::at(&sc, q, &d.beams[i], None, k);
            let (mu_t, beta_t) = rows.point();
            let exact = slot_rate(&sc, q, &d.beams[i], None, k);
            assert!(
                ((1.0 + mu_t).log2() - exact).abs() < 1e-12,
                "{mu_t} vs rate {exact}"
            );
            let (t, u) = (mu_t.max(1.0), beta_t.max(1.0));
            // Variables: q 0..2, s' 2, μ' 3, β' 4, r 5.
            let mut x = vec![q[0], q[1], 1.0, mu_t / t, beta_t / u, mu_t.ln_1p()];
            let blocks = rows.blocks([0, 1], 2, 3, 4, 5);
            assert!(blocks.iter().all(|b| holds(b, &x)), "user {k}");
            // C18 tight: s' − H²/sᵗ = ‖q − d‖²/sᵗ.
            x[2] -= 1e-6;
            assert!(!holds(&blocks[0], &x));
            x[2] += 1e-6;
            x[3] *= 1.0 + 1e-4;
            assert!(!holds(&blocks[2], &x), "C2a not tight for user {k}");
        }
    }
}
