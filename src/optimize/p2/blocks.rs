//! The constraint blocks of P2 (Section III-A), one small function per
//! constraint: each returns a [`Block`] (a cone and its rows' slacks as
//! affine expressions of the variables), so each can be checked by hand.
//!
//! Scaling: the SINR rows (C2a, C2b) are divided by the user noise power σ²
//! (H̄_k = h_k h_kᴴ/σ², φ̄ = φ/σ²), so the solver sees O(1) numbers instead of
//! channel gains of 1e-10 against 1e-14 W of noise; powers stay in watts.

use crate::model::CMat;
use crate::optimize::conic::{
    log_block, nonneg_block, psd_block, soc_block, square_le_block, zero_block, Affine, Block,
    HermVar,
};

/// C1: Σ_k Tr(W_k\[n\]) ≤ P_max, with W = ω W' (ω the slot's power unit).
pub fn c1_block(w: &[HermVar], p_max: f64, omega: f64) -> Block {
    let mut e = Affine::constant(p_max);
    for wk in w {
        e = e.add_scaled(&wk.trace(), -omega);
    }
    nonneg_block(vec![e])
}

/// C2a linearised (erratum 3), in scaled auxiliaries μ = t·μ', φ̄ = s·φ'
/// with (t, s) = (μᵗ, φ̄ᵗ) of the SCA point, so both are O(1) there:
/// ½(μ' + φ')² ≤ Tr(W_k H̄_k)/(s t) + μ'ᵗμ' + φ'ᵗφ' − ½(μ'ᵗ² + φ'ᵗ²).
/// The right side minus the left is Tr(W H̄)/(st) − μ'φ' − ½(μ'−μ'ᵗ)² − ½(φ'−φ'ᵗ)²,
/// so it bounds the product from above (conservative) and is tight at the point.
#[allow(clippy::too_many_arguments)]
pub fn c2a_block(
    wk: HermVar,
    hbar: &CMat,
    mu: usize,
    phi: usize,
    mu_t: f64,
    phi_t: f64,
    t: f64,
    s: f64,
) -> Block {
    let rhs = wk
        .inner(hbar)
        .scale(1.0 / (s * t))
        .plus_var(mu, mu_t)
        .plus_var(phi, phi_t)
        .plus_const(-0.5 * (mu_t * mu_t + phi_t * phi_t));
    square_le_block(Affine::var(mu, 1.0).plus_var(phi, 1.0), &rhs)
}

/// C2b (scaled by σ² and by s): Σ_{i≠k} Tr(W_i H̄_k)/s + 1/s ≤ φ'_k.
pub fn c2b_block(w: &[HermVar], k: usize, hbar_k: &CMat, phi: usize, s: f64) -> Block {
    let mut e = Affine::var(phi, 1.0).plus_const(-1.0 / s);
    for (i, wi) in w.iter().enumerate() {
        if i != k {
            e = e.add_scaled(&wi.inner(hbar_k), -1.0 / s);
        }
    }
    nonneg_block(vec![e])
}

/// C2c, per slot: r ≤ ln(1 + t·μ') through the exponential cone.
pub fn c2c_log_block(r: usize, mu: usize, t: f64) -> Block {
    log_block(Affine::var(r, 1.0), Affine::var(mu, t).plus_const(1.0))
}

/// C2c, the average over N slots: Σ_n r_k\[n\] ≥ N·R_min·ln 2 (r in nats;
/// `r` may leave out slots whose rate is counted as zero).
pub fn c2c_sum_block(r: &[usize], n_slots: usize, r_min: f64) -> Block {
    let mut e = Affine::constant(-(n_slots as f64) * r_min * std::f64::consts::LN_2);
    for &ri in r {
        e = e.plus_var(ri, 1.0);
    }
    nonneg_block(vec![e])
}

/// μ' ≥ 0 and s·φ' ≥ 1.
pub fn aux_bounds_block(mu: usize, phi: usize, s: f64) -> Block {
    nonneg_block(vec![
        Affine::var(mu, 1.0),
        Affine::var(phi, 1.0).plus_const(-1.0 / s),
    ])
}

/// The scales (t, s) of the auxiliaries at an SCA point.
pub fn aux_scales(mu_t: f64, phi_t: f64) -> (f64, f64) {
    (mu_t.max(1.0), phi_t.max(1.0))
}

/// W ⪰ 0 (C16 dropped: the semidefinite relaxation).
pub fn psd_w_block(w: HermVar) -> Block {
    psd_block(&w.embed())
}

/// C12–C15, the big-M linearisation of W̃ = α W with M = P_max:
/// W̃ ⪯ α P_max I, W̃ ⪯ W, W̃ ⪰ 0, W̃ ⪰ W − (1 − α) P_max I.
pub fn big_m_blocks(w: HermVar, wt: HermVar, alpha: usize, p_max: f64) -> [Block; 4] {
    let ew = w.embed();
    let et = wt.embed();
    let a_pm = Affine::var(alpha, p_max);
    let c12 = et.clone().scale_all(-1.0).add_identity(&a_pm);
    let c13 = ew.clone().add_scaled(&et, -1.0);
    let c14 = et.clone();
    let one_minus = Affine::constant(p_max).plus_var(alpha, -p_max);
    let c15 = et.add_scaled(&ew, -1.0).add_identity(&one_minus);
    [
        psd_block(&c12),
        psd_block(&c13),
        psd_block(&c14),
        psd_block(&c15),
    ]
}

/// C3 in big-M form: ‖Σ_k W̃_{k,e} − α R_d‖_F ≤ α·tol·P_d.
pub fn c3_block(wt: &[HermVar], alpha: usize, r_d: &CMat, bound: f64) -> Block {
    let zero = CMat::zeros(r_d.nrows(), r_d.ncols());
    let rd_coords: Vec<f64> = wt[0]
        .frobenius_coords(r_d)
        .iter()
        .map(|e| -e.constant)
        .collect();
    let mut coords: Vec<Affine> = wt[0].frobenius_coords(&zero);
    for w in &wt[1..] {
        for (c, e) in coords.iter_mut().zip(w.frobenius_coords(&zero)) {
            *c = std::mem::take(c).add_scaled(&e, 1.0);
        }
    }
    for (c, g) in coords.iter_mut().zip(&rd_coords) {
        *c = std::mem::take(c).plus_var(alpha, -g);
    }
    soc_block(Affine::var(alpha, bound), coords)
}

/// C4: Σ_n Σ_k Tr(W̃_{k,e}\[n\] G_e\[n\]) ≥ SNR_e^th.
pub fn c4_block(terms: &[(HermVar, &CMat)], threshold: f64) -> Block {
    let mut e = Affine::constant(-threshold);
    for (w, g) in terms {
        e = e.add_scaled(&w.inner(g), 1.0);
    }
    nonneg_block(vec![e])
}

/// C11a with C5 and C6 where they bind: 0 ≤ α ≤ 1, Σ_e α_{e,n} ≤ 1, Σ_n α_{e,n} ≤ N_s^max.
pub fn alpha_box_block(alpha: usize) -> Block {
    nonneg_block(vec![
        Affine::var(alpha, 1.0),
        Affine::constant(1.0).plus_var(alpha, -1.0),
    ])
}

/// Σ α ≤ limit (C5 with limit 1 over a slot's candidates, C6 with N_s^max over a target's).
pub fn alpha_sum_block(alphas: &[usize], limit: f64) -> Block {
    let mut e = Affine::constant(limit);
    for &a in alphas {
        e = e.plus_var(a, -1.0);
    }
    nonneg_block(vec![e])
}

/// α = 1 (a candidate the presolve fixed).
pub fn alpha_fixed_block(alpha: usize) -> Block {
    zero_block(vec![Affine::var(alpha, 1.0).plus_const(-1.0)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use clarabel::solver::SupportedConeT;
    use num_complex::Complex64;

    /// The slack values of a block's rows at `x`.
    fn slacks(b: &Block, x: &[f64]) -> Vec<f64> {
        b.slacks.iter().map(|e| e.eval(x)).collect()
    }

    fn assert_close(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-12, "{got:?} vs {want:?}");
        }
    }

    /// A 1×1 "Hermitian" variable: one real entry at index `i`.
    fn scalar(i: usize) -> HermVar {
        HermVar::complex(i, 1)
    }

    /// Sets a 2×2 Hermitian variable to [[a, b + jc], [b − jc, d]] in x.
    fn set2(x: &mut [f64], w: HermVar, a: f64, b: f64, c: f64, d: f64) {
        x[w.re(0, 0)] = a;
        x[w.re(0, 1)] = b;
        x[w.im(0, 1)] = c;
        x[w.re(1, 1)] = d;
    }

    /// [[a, b + jc], [b − jc, d]]
    fn herm2(a: f64, b: f64, c: f64, d: f64) -> CMat {
        CMat::from_row_slice(
            2,
            2,
            &[
                Complex64::new(a, 0.0),
                Complex64::new(b, c),
                Complex64::new(b, -c),
                Complex64::new(d, 0.0),
            ],
        )
    }

    #[test]
    fn c1_block_hand_value() {
        // W'_1 = diag(1, 2), W'_2 = diag(0.5, 0.5), ω = 2, P_max = 10:
        // slack = P_max − ω Σ Tr(W'_k) = 10 − 2·(3 + 1) = 2, one ≥ 0 row.
        let (w1, w2) = (HermVar::complex(0, 2), HermVar::complex(4, 2));
        let mut x = vec![0.0; 8];
        set2(&mut x, w1, 1.0, 0.3, -0.2, 2.0);
        set2(&mut x, w2, 0.5, 0.0, 0.7, 0.5);
        let b = c1_block(&[w1, w2], 10.0, 2.0);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(1)));
        assert_close(&slacks(&b, &x), &[2.0]);
    }

    #[test]
    fn c2a_block_tight_at_point_conservative_elsewhere() {
        // x² ≤ 2y as the cone (y/2 + 1, x, y/2 − 1) with x = μ' + φ',
        // y = Tr(W H̄)/(st) + μ'ᵗμ' + φ'ᵗφ' − ½(μ'ᵗ² + φ'ᵗ²).
        // H̄ = [4], s = 2, t = 1, point (μ'ᵗ, φ'ᵗ) = (1, 1).
        // (a) W = 0.5: Tr/(st) = 1, μ' = φ' = 1: y = 1 + 1 + 1 − 1 = 2, x = 2,
        //     slacks (2, 2, 0): on the cone's boundary (μ'φ' = Tr/(st) is tight).
        // (b) W = 1: Tr/(st) = 2, μ' = 2, φ' = 1 (μ'φ' = 2 holds exactly), but the
        //     bound subtracts ½(μ' − 1)² = ½: y = 2 + 2 + 1 − 1 = 4, x = 3,
        //     slacks (3, 3, 1), 3² − 3² − 1² = −1 < 0: rejected (conservative).
        let (w, mu, phi) = (scalar(0), 1, 2);
        let hbar = CMat::from_element(1, 1, Complex64::new(4.0, 0.0));
        let b = c2a_block(w, &hbar, mu, phi, 1.0, 1.0, 1.0, 2.0);
        assert!(matches!(b.cone, SupportedConeT::SecondOrderConeT(3)));
        assert_close(&slacks(&b, &[0.5, 1.0, 1.0]), &[2.0, 2.0, 0.0]);
        let s = slacks(&b, &[1.0, 2.0, 1.0]);
        assert_close(&s, &[3.0, 3.0, 1.0]);
        assert!(s[0] * s[0] - s[1] * s[1] - s[2] * s[2] < 0.0);
    }

    #[test]
    fn c2b_block_hand_value() {
        // Users 0 and 1 with scalar W (x0, x1), φ' = x2, H̄_0 = [3], s = 2:
        // slack = φ' − 1/s − Tr(W_1 H̄_0)/s = 3 − 0.5 − 3·1/2 = 1 at x = (5, 1, 3);
        // user 0's own W does not enter (x0 = 5 or 50 gives the same).
        let hbar = CMat::from_element(1, 1, Complex64::new(3.0, 0.0));
        let b = c2b_block(&[scalar(0), scalar(1)], 0, &hbar, 2, 2.0);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(1)));
        assert_close(&slacks(&b, &[5.0, 1.0, 3.0]), &[1.0]);
        assert_close(&slacks(&b, &[50.0, 1.0, 3.0]), &[1.0]);
    }

    #[test]
    fn c2c_log_block_is_boundary_at_the_log() {
        // r ≤ ln(1 + t·μ') as (r, 1, 1 + t·μ') in {(x, y, z): y·exp(x/y) ≤ z}.
        // t = 3, μ' = 1, r = ln 4: rows (ln 4, 1, 4), exp(ln 4) = 4 = z (boundary);
        // r = 1 < ln 4 is inside (e < 4).
        let b = c2c_log_block(0, 1, 3.0);
        assert!(matches!(b.cone, SupportedConeT::ExponentialConeT()));
        let s = slacks(&b, &[4f64.ln(), 1.0]);
        assert_close(&s, &[4f64.ln(), 1.0, 4.0]);
        assert!((s[1] * (s[0] / s[1]).exp() - s[2]).abs() < 1e-12);
        let s = slacks(&b, &[1.0, 1.0]);
        assert!(s[1] * (s[0] / s[1]).exp() < s[2]);
    }

    #[test]
    fn c2c_sum_block_hand_value() {
        // r = (0.5, 0.7, 0.9) nats over N = 3 slots, R_min = 0.5 bps/Hz:
        // slack = Σ r − N R_min ln 2 = 2.1 − 1.5·0.693147 = 1.060279.
        let b = c2c_sum_block(&[0, 1, 2], 3, 0.5);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(1)));
        let want = 2.1 - 1.5 * std::f64::consts::LN_2;
        assert_close(&slacks(&b, &[0.5, 0.7, 0.9]), &[want]);
        assert!((want - 1.060279).abs() < 1e-6);
    }

    #[test]
    fn alpha_sum_block_hand_value() {
        // C5: α = (0.25, 0.5) with limit 1: slack = 1 − 0.75 = 0.25.
        // C6 with N_s^max = 5 over α = (1, 1, 0): slack = 3.
        let b = alpha_sum_block(&[0, 1], 1.0);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(1)));
        assert_close(&slacks(&b, &[0.25, 0.5]), &[0.25]);
        let b = alpha_sum_block(&[0, 1, 2], 5.0);
        assert_close(&slacks(&b, &[1.0, 1.0, 0.0]), &[3.0]);
    }

    #[test]
    fn big_m_blocks_hand_value() {
        // Scalar W = 3, W̃ = 2, α = 0.5, M = P_max = 10; each block is the
        // 2×2 real embedding v·I packed as (v, √2·0, v):
        // C12 αM − W̃ = 3, C13 W − W̃ = 1, C14 W̃ = 2, C15 W̃ − W + (1 − α)M = 4.
        let blocks = big_m_blocks(scalar(0), scalar(1), 2, 10.0);
        let x = [3.0, 2.0, 0.5];
        for (b, v) in blocks.iter().zip([3.0, 1.0, 2.0, 4.0]) {
            assert!(matches!(b.cone, SupportedConeT::PSDTriangleConeT(2)));
            assert_close(&slacks(b, &x), &[v, 0.0, v]);
        }
        // α = 1 (sense): C13 and C15 read W − W̃ ⪰ 0 and W̃ − W ⪰ 0, so W̃ = W.
        let x = [3.0, 3.0, 1.0];
        for (b, v) in blocks.iter().zip([7.0, 0.0, 3.0, 0.0]) {
            assert_close(&slacks(b, &x), &[v, 0.0, v]);
        }
    }

    #[test]
    fn c3_block_hand_value() {
        // M = 2, P_d = 1: R_d = ½ a₀a₀ᴴ, a₀ = (1, −1) → [[½, −½], [−½, ½]].
        // W̃_1 = diag(½, ½), W̃_2 = [[0, −0.4 + 0.1j], [−0.4 − 0.1j, 0.1]], α = 1:
        // Σ W̃ − R_d = [[0, 0.1 + 0.1j], [0.1 − 0.1j, 0.1]],
        // ‖·‖_F² = 0 + 2·(0.01 + 0.01) + 0.01 = 0.05; bound α·0.1 = 0.1.
        // The cone is (α·bound, coords) with ‖coords‖ = ‖Σ W̃ − αR_d‖_F.
        let (w1, w2, alpha) = (HermVar::complex(0, 2), HermVar::complex(4, 2), 8);
        let mut x = vec![0.0; 9];
        set2(&mut x, w1, 0.5, 0.0, 0.0, 0.5);
        set2(&mut x, w2, 0.0, -0.4, 0.1, 0.1);
        x[alpha] = 1.0;
        let r_d = herm2(0.5, -0.5, 0.0, 0.5);
        let b = c3_block(&[w1, w2], alpha, &r_d, 0.1);
        assert!(matches!(b.cone, SupportedConeT::SecondOrderConeT(5)));
        let s = slacks(&b, &x);
        assert!((s[0] - 0.1).abs() < 1e-12);
        let norm2: f64 = s[1..].iter().map(|v| v * v).sum();
        assert!((norm2 - 0.05).abs() < 1e-12, "{norm2}");
        // α = 0 (no sensing): the cone is ‖Σ W̃‖_F ≤ 0, with
        // ‖Σ W̃‖_F² = 0.25 + 0.36 + 2·(0.16 + 0.01) = 0.95.
        x[alpha] = 0.0;
        let s = slacks(&b, &x);
        assert!(s[0].abs() < 1e-12);
        let norm2: f64 = s[1..].iter().map(|v| v * v).sum();
        assert!((norm2 - 0.95).abs() < 1e-12, "{norm2}");
    }

    #[test]
    fn c4_block_hand_value() {
        // a = (1, −1), G₁ = aaᴴ, G₂ = 2aaᴴ; aᴴWa = W₀₀ + W₁₁ − 2 Re W₀₁.
        // W̃_1 = diag(½, ½): aᴴW̃_1a = 1; W̃_2 = [[0, −0.4 + 0.1j], ·, 0.1]]:
        // aᴴW̃_2a = 0.1 + 0.8 = 0.9. Σ Tr(W̃ G) = 1 + 2·0.9 = 2.8; SNR^th = 1.5:
        // slack = 1.3.
        let (w1, w2) = (HermVar::complex(0, 2), HermVar::complex(4, 2));
        let mut x = vec![0.0; 8];
        set2(&mut x, w1, 0.5, 0.0, 0.0, 0.5);
        set2(&mut x, w2, 0.0, -0.4, 0.1, 0.1);
        let g1 = herm2(1.0, -1.0, 0.0, 1.0);
        let g2 = herm2(2.0, -2.0, 0.0, 2.0);
        let b = c4_block(&[(w1, &g1), (w2, &g2)], 1.5);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(1)));
        assert_close(&slacks(&b, &x), &[1.3]);
    }

    #[test]
    fn aux_and_alpha_box_blocks_hand_value() {
        // μ' = 0.5, φ' = 0.75, s = 2: slacks (μ', φ' − 1/s) = (0.5, 0.25).
        let b = aux_bounds_block(0, 1, 2.0);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(2)));
        assert_close(&slacks(&b, &[0.5, 0.75]), &[0.5, 0.25]);
        // (t, s) = (max(μᵗ, 1), max(φ̄ᵗ, 1)): (0.2, 3) → (1, 3).
        assert_eq!(aux_scales(0.2, 3.0), (1.0, 3.0));
        // C11a: α = 0.3 gives (α, 1 − α) = (0.3, 0.7).
        let b = alpha_box_block(0);
        assert!(matches!(b.cone, SupportedConeT::NonnegativeConeT(2)));
        assert_close(&slacks(&b, &[0.3]), &[0.3, 0.7]);
        // The presolve's α = 1: one zero row α − 1, 0 at α = 1, −0.25 at 0.75.
        let b = alpha_fixed_block(0);
        assert!(matches!(b.cone, SupportedConeT::ZeroConeT(1)));
        assert_close(&slacks(&b, &[1.0]), &[0.0]);
        assert_close(&slacks(&b, &[0.75]), &[-0.25]);
    }
}
