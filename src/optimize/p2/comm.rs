//! Fast columns and a closed-form bound for the communication slots of the
//! slot decomposition ([`crate::optimize::p2::slots`]): a communication
//! slot's part of one SCA round of P2 carries only the SINR rows C2a
//! (linearised), C2b, the per-slot log of C2c and C1, so
//!
//! - **a column from any covariances** W_k: with C2b tight (φ̄_k = 1 +
//!   interference) the largest μ'_k that the linearised C2a admits is a
//!   root of a quadratic ([`largest_mu`]), and r_k = ln(1 + μ_k); such a
//!   column meets every row of the round, wherever W is;
//! - **cheap pricing**: scaling each user's covariance of the slot's best
//!   column by a factor β_k moves power and rate between slots; a
//!   coordinate search over β ([`scaled_column`]) finds columns of negative
//!   reduced cost in microseconds, without a conic solve;
//! - **a lower bound on the pricing problem** ([`pricing_lower_bound`]):
//!   dropping the interference, C1 and the SCA's conservatism (μ ≤
//!   Tr(W H̄) ≤ Tr(H̄)·Tr(W) for W ⪰ 0 and rank-one H̄), min cost·Tr(W) −
//!   λ ln(1 + μ) is separable per user and solved in closed form. It bounds
//!   the round from below exactly as the SDP pricing does (Lagrangian
//!   duality), only less tightly, so the decomposition stops without any
//!   conic pricing once the round is solved to its tolerance.

use crate::optimize::conic::HermVar;
use crate::optimize::p2::blocks::aux_scales;
use crate::optimize::p2::layout::{P2Frame, SlotVars};
use crate::optimize::p2::point::ScaPoint;
use num_complex::Complex64;

/// A known solution of one communication slot's problem: its variables (the
/// slot's range, from 0), its share of the objective and its rates (nats).
#[derive(Debug, Clone)]
pub struct Column {
    /// The slot's variables (its range, from 0).
    pub x: Vec<f64>,
    /// Its share of the objective (objective units).
    pub cost: f64,
    /// Its rates r_k\[n\], nats.
    pub r: Vec<f64>,
}

impl Column {
    /// cost − λ·r, the column's value in the Lagrangian at prices λ.
    pub fn value(&self, lambda: &[f64]) -> f64 {
        self.cost - self.r.iter().zip(lambda).map(|(r, l)| r * l).sum::<f64>()
    }
}

/// The largest μ' ≥ 0 of the linearised C2a (see
/// [`crate::optimize::p2::blocks::c2a_block`]) at φ' = `phi`:
/// ½(μ' + φ')² ≤ a + μ'ᵗμ' + φ'ᵗφ' − ½(μ'ᵗ² + φ'ᵗ²) with a = Tr(W H̄)/(st).
/// With u = μ' + φ': ½u² − μ'ᵗu ≤ R₂ := a + (φ'ᵗ − μ'ᵗ)φ' − ½(μ'ᵗ² + φ'ᵗ²),
/// so u ≤ μ'ᵗ + √(μ'ᵗ² + 2R₂). None if no μ' ≥ 0 satisfies it.
pub fn largest_mu(a: f64, phi: f64, mu_t: f64, phi_t: f64) -> Option<f64> {
    let r2 = a + (phi_t - mu_t) * phi - 0.5 * (mu_t * mu_t + phi_t * phi_t);
    let disc = mu_t * mu_t + 2.0 * r2;
    if disc < 0.0 {
        return None;
    }
    let mu = mu_t + disc.sqrt() - phi;
    (mu >= 0.0).then_some(mu)
}

/// A lower bound on min_p≥0 c·p − λ ln(1 + g·p), one user's part of the
/// relaxed pricing problem without the SCA's linearisation: p* = λ/c − 1/g
/// where λg > c (value c·p* − λ ln(λg/c)), else 0 at p = 0.
pub fn user_pricing_bound(c: f64, g: f64, lambda: f64) -> f64 {
    if lambda <= 0.0 || lambda * g <= c {
        return 0.0;
    }
    let p = lambda / c - 1.0 / g;
    c * p - lambda * (lambda * g / c).ln()
}

/// The least signal a = Tr(W H̄)/(st) for which the linearised C2a admits
/// μ' (any φ' ≥ 1/s; interference dropped): min over φ' of ½(μ' + φ')² −
/// μ'ᵗμ' − φ'ᵗφ' + ½(μ'ᵗ² + φ'ᵗ²), at φ' = max(1/s, φ'ᵗ − μ'); where
/// φ'ᵗ − μ' ≥ 1/s it is μ'(φ'ᵗ − μ'ᵗ) + ½μ'ᵗ². Convex in μ'.
pub fn least_signal(mu: f64, inv_s: f64, mu_t: f64, phi_t: f64) -> f64 {
    let phi = inv_s.max(phi_t - mu);
    0.5 * (mu + phi).powi(2) - mu_t * mu - phi_t * phi + 0.5 * (mu_t * mu_t + phi_t * phi_t)
}

/// One user's part of the pricing problem with the linearised C2a kept
/// and the interference and C1 dropped (a relaxation, so a lower bound):
/// min over μ' ≥ 0 of c·(st/g)·max(0, [`least_signal`]) − λ ln(1 + tμ'),
/// a convex function of μ', minimised by golden section on a bracket
/// grown from max(1, 2μ'ᵗ). (t, s, μ'ᵗ, φ'ᵗ) as in [`SlotCoefficients`].
pub fn user_sca_bound(c: f64, g: f64, lambda: f64, aux: (f64, f64, f64, f64)) -> f64 {
    let (t, s, mu_t, phi_t) = aux;
    if lambda <= 0.0 || g <= 0.0 {
        return 0.0;
    }
    let f = |mu: f64| {
        c * (s * t / g) * least_signal(mu, 1.0 / s, mu_t, phi_t).max(0.0)
            - lambda * (t * mu).ln_1p()
    };
    let mut hi = mu_t.max(0.5) * 2.0;
    let mut grown = 0;
    while f(hi) < f(0.5 * hi) && grown < 200 {
        hi *= 2.0;
        grown += 1;
    }
    let (mut a, mut b) = (0.0, hi);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let x1 = b - ratio * (b - a);
        let x2 = a + ratio * (b - a);
        if f(x1) <= f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    // The minimiser is located to ~1e-20 of the bracket; a hair below
    // its value (and never above f(0) = c·(st/g)·max(0, least_signal(0))).
    let v = f(0.5 * (a + b)).min(f(0.0));
    v - 1e-12 * v.abs()
}

/// A lower bound on slot `slot`'s pricing problem min cost − Σ_k λ_k r_k
/// over the round's blocks (objective units): the sum over users of
/// [`user_sca_bound`] (or of [`user_pricing_bound`] where it is larger,
/// both valid), with c the objective's price of one unit of Tr(W'_k) and
/// g_k = ω_n Tr(H̄_k) ≥ λ_max(ω_n H̄_k).
pub fn pricing_lower_bound(fr: &P2Frame, point: &ScaPoint, slot: usize, lambda: &[f64]) -> f64 {
    let omega = fr.units[slot];
    let c = omega / (fr.n as f64 * fr.obj_unit);
    fr.hbar[slot]
        .iter()
        .zip(lambda)
        .enumerate()
        .map(|(k, (hb, &l))| {
            let g = omega * hb.trace().re.max(0.0);
            let (mu, phi) = (point.mu[slot][k], point.phi[slot][k]);
            let (t, s) = aux_scales(mu, phi);
            user_pricing_bound(c, g, l).max(user_sca_bound(c, g, l, (t, s, mu / t, phi / s)))
        })
        .sum()
}

/// What a communication slot's columns are built from: for its best
/// column, Tr(W'_i ω H̄_k) (`q[i][k]`) and Tr(W'_k), and the SCA point's
/// scaled auxiliaries there.
#[derive(Debug, Clone)]
pub struct SlotCoefficients {
    /// q\[i\]\[k\] = Tr(W'_i ω_n H̄_k), user i's signal at user k (÷σ²).
    pub q: Vec<Vec<f64>>,
    /// Tr(W'_k).
    pub tr: Vec<f64>,
    /// (t, s, μ'ᵗ, φ'ᵗ) per user (see [`aux_scales`]).
    pub aux: Vec<(f64, f64, f64, f64)>,
}

/// Slot-local copies of the slot's W' variables (indices from the slot's start).
fn local_w(sv: &SlotVars) -> Vec<HermVar> {
    sv.w.iter()
        .map(|w| HermVar {
            start: w.start - sv.start,
            ..*w
        })
        .collect()
}

/// The coefficients of `col` (a column of slot `slot`, variables `sv`).
pub fn coefficients(
    sv: &SlotVars,
    fr: &P2Frame,
    point: &ScaPoint,
    slot: usize,
    col: &Column,
) -> SlotCoefficients {
    let w = local_w(sv);
    let omega = Complex64::new(fr.units[slot], 0.0);
    let hb: Vec<_> = fr.hbar[slot].iter().map(|h| h * omega).collect();
    let q = w
        .iter()
        .map(|wi| hb.iter().map(|h| wi.inner(h).eval(&col.x)).collect())
        .collect();
    let tr = w.iter().map(|wi| wi.trace().eval(&col.x)).collect();
    let aux = (0..w.len())
        .map(|k| {
            let (mu, phi) = (point.mu[slot][k], point.phi[slot][k]);
            let (t, s) = aux_scales(mu, phi);
            (t, s, mu / t, phi / s)
        })
        .collect();
    SlotCoefficients { q, tr, aux }
}

/// A scaled column's figures (see [`scaled_values`]).
struct ScaledValues {
    /// The column's cost, in the objective's units.
    cost: f64,
    /// Per user: the rate r_k.
    r: Vec<f64>,
    /// Per user: μ'_k.
    mu: Vec<f64>,
    /// Per user: φ'_k.
    phi: Vec<f64>,
}

/// The column's cost and rates when user k's covariance is scaled by
/// β_k: (cost, r, μ', φ'), or None if C1 or the linearised C2a fails.
/// C2b is tight: φ' = (1 + Σ_{i≠k} β_i q_ik)/s.
fn scaled_values(
    co: &SlotCoefficients,
    beta: &[f64],
    fr: &P2Frame,
    slot: usize,
) -> Option<ScaledValues> {
    let omega = fr.units[slot];
    let trace: f64 = co.tr.iter().zip(beta).map(|(t, b)| t * b).sum();
    if trace * omega > fr.p_max {
        return None;
    }
    let k = beta.len();
    let (mut r, mut mus, mut phis) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
    for kk in 0..k {
        let (t, s, mu_t, phi_t) = co.aux[kk];
        let interference: f64 = (0..k)
            .filter(|&i| i != kk)
            .map(|i| beta[i] * co.q[i][kk])
            .sum();
        let phi = (1.0 + interference) / s;
        let a = beta[kk] * co.q[kk][kk] / (s * t);
        // A hair inside the cone, as in column_of_covariances.
        let mu = largest_mu(a, phi, mu_t, phi_t)? * (1.0 - 1e-9);
        mus[kk] = mu;
        phis[kk] = phi;
        r[kk] = (t * mu).ln_1p() * (1.0 - 1e-9);
    }
    Some(ScaledValues {
        cost: trace * omega / (fr.n as f64 * fr.obj_unit),
        r,
        mu: mus,
        phi: phis,
    })
}

/// The factors the coordinate search of [`scaled_column`] tries per user.
const FACTORS: [f64; 8] = [0.25, 0.5, 0.8, 0.95, 1.05, 1.25, 2.0, 4.0];

/// Passes of the coordinate search over the users.
const PASSES: usize = 3;

/// Cheap pricing of one communication slot at prices `lambda`: from `base`
/// (its best column), each user's covariance scaled by the factor that
/// lowers cost − λ·r most, user by user, `PASSES` times. Returns the
/// column (every row of the round holds there, see `scaled_values`) if it
/// is better than `base` at `lambda`.
pub fn scaled_column(
    sv: &SlotVars,
    fr: &P2Frame,
    point: &ScaPoint,
    slot: usize,
    base: &Column,
    lambda: &[f64],
) -> Option<Column> {
    let co = coefficients(sv, fr, point, slot, base);
    let k = co.tr.len();
    let value = |beta: &[f64]| {
        scaled_values(&co, beta, fr, slot)
            .map(|v| v.cost - v.r.iter().zip(lambda).map(|(r, l)| r * l).sum::<f64>())
    };
    let mut beta = vec![1.0; k];
    let mut best = value(&beta)?;
    for _ in 0..PASSES {
        let mut moved = false;
        for kk in 0..k {
            let b0 = beta[kk];
            let mut pick = b0;
            for f in FACTORS {
                beta[kk] = b0 * f;
                if let Some(v) = value(&beta) {
                    if v < best {
                        best = v;
                        pick = beta[kk];
                    }
                }
            }
            beta[kk] = pick;
            moved |= pick != b0;
        }
        if !moved {
            break;
        }
    }
    if best >= base.value(lambda) {
        return None;
    }
    let ScaledValues {
        cost,
        r,
        mu: mus,
        phi: phis,
    } = scaled_values(&co, &beta, fr, slot)?;
    let mut x = base.x.clone();
    for (wi, b) in local_w(sv).iter().zip(&beta) {
        let len = HermVar::len(wi.m, wi.real);
        for v in &mut x[wi.start..wi.start + len] {
            *v *= b;
        }
    }
    for kk in 0..k {
        x[sv.mu[kk] - sv.start] = mus[kk];
        x[sv.phi[kk] - sv.start] = phis[kk];
        x[sv.r[kk] - sv.start] = r[kk];
    }
    Some(Column { x, cost, r })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_mu_hand_values() {
        // At the SCA point (μ'ᵗ, φ'ᵗ) = (1, 1) with a = μ'ᵗφ'ᵗ = 1, φ' = 1:
        // R₂ = 1 + 0 − 1 = 0, u = 1 + √1 = 2, μ' = 1 (the point itself).
        assert!((largest_mu(1.0, 1.0, 1.0, 1.0).unwrap() - 1.0).abs() < 1e-15);
        // a = 2 (twice the signal), φ' = 1: R₂ = 2 − 1 = 1, u = 1 + √3,
        // μ' = √3 = 1.7320508; check ½u² = 2 + √3 = a + μ' + φ' − 1 (tight).
        let mu = largest_mu(2.0, 1.0, 1.0, 1.0).unwrap();
        assert!((mu - 3f64.sqrt()).abs() < 1e-15);
        let u = mu + 1.0;
        assert!((0.5 * u * u - (2.0 + mu + 1.0 - 1.0)).abs() < 1e-12);
        // a = 0.4 < ½μ'ᵗ² + ... : R₂ = 0.4 − 1 = −0.6, disc = 1 − 1.2 < 0: None.
        assert_eq!(largest_mu(0.4, 1.0, 1.0, 1.0), None);
        // a = 0.6, φ' = 1: R₂ = −0.4, disc = 0.2, μ' = 1 + 0.4472136 − 1 = 0.4472136.
        let mu = largest_mu(0.6, 1.0, 1.0, 1.0).unwrap();
        assert!((mu - 0.2f64.sqrt()).abs() < 1e-15);
        // Interference doubled (φ' = 2, point (1, 1), a = 1): R₂ = 1 + 0 − 1 = 0,
        // u = 2, μ' = 0 (just feasible); φ' = 2.5: μ' < 0, None.
        assert!(largest_mu(1.0, 2.0, 1.0, 1.0).unwrap().abs() < 1e-15);
        assert_eq!(largest_mu(1.0, 2.5, 1.0, 1.0), None);
    }

    #[test]
    fn least_signal_hand_values() {
        // Point (μ'ᵗ, φ'ᵗ) = (1, 1), s = 2 (φ' ≥ 0.5):
        // μ' = 1: φ' = max(0.5, 0) = 0.5: ½·1.5² − 1 − 0.5 + 1 = 0.625.
        assert!((least_signal(1.0, 0.5, 1.0, 1.0) - 0.625).abs() < 1e-15);
        // μ' = 0.25: φ' = max(0.5, 0.75) = 0.75, the linear branch
        // μ'(φ'ᵗ − μ'ᵗ) + ½μ'ᵗ² = 0 + 0.5 = 0.5; directly ½·1² − 0.25 − 0.75 + 1 = 0.5.
        assert!((least_signal(0.25, 0.5, 1.0, 1.0) - 0.5).abs() < 1e-15);
        // At the point itself μ' = 1 with φ' free would need a = μ'ᵗφ'ᵗ = 1
        // at φ' = 1; the least over φ' ≥ 1/s = 0.5 is lower (0.625 ≤ 1).
        assert!(least_signal(1.0, 0.5, 1.0, 1.0) <= 1.0);
    }

    #[test]
    fn user_sca_bound_hand_value() {
        // t = s = 1, point (1, 1), c = g = 1, λ = 1: φ' = max(1, 1 − μ') = 1,
        // least_signal = ½(μ' + 1)² − μ' − 1 + 1 = ½μ'² + ½, so
        // f(μ') = ½μ'² + ½ − ln(1 + μ'); f' = μ' − 1/(1 + μ') = 0 at
        // μ'² + μ' − 1 = 0, μ' = (√5 − 1)/2 = 0.618034:
        // f = ½·0.381966 + ½ − ln 1.618034 = 0.690983 − 0.481212 = 0.209771.
        let v = user_sca_bound(1.0, 1.0, 1.0, (1.0, 1.0, 1.0, 1.0));
        let m = 0.5 * (5f64.sqrt() - 1.0);
        let want = 0.5 * m * m + 0.5 - (1.0 + m).ln();
        assert!((v - want).abs() < 1e-9, "{v} vs {want}");
        assert!((want - 0.209771).abs() < 1e-6);
        // It is not below the relaxation without the linearisation
        // (1 − ln 1 = 0 here at λg = c: user_pricing_bound = 0 ≤ 0.2098).
        assert!(user_pricing_bound(1.0, 1.0, 1.0) <= v);
    }

    #[test]
    fn user_pricing_bound_hand_values() {
        // c = 1, g = 1, λ = 2: p* = 2 − 1 = 1, value 1 − 2 ln 2 = −0.3862944.
        let v = user_pricing_bound(1.0, 1.0, 2.0);
        assert!((v - (1.0 - 2.0 * 2f64.ln())).abs() < 1e-15);
        assert!((v + 0.3862944).abs() < 1e-7);
        // λg ≤ c: no power pays, 0.
        assert_eq!(user_pricing_bound(2.0, 1.0, 1.5), 0.0);
        assert_eq!(user_pricing_bound(1.0, 1.0, 0.0), 0.0);
        // It is the minimum: c·p − λ ln(1 + g p) at p* ± 0.1 is larger.
        let f = |p: f64| p - 2.0 * (1.0 + p).ln();
        assert!(f(0.9) > v && f(1.1) > v);
    }
}
