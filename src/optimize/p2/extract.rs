//! Rank-one beams from P2's covariances (C16 after the semidefinite
//! relaxation): the signal-preserving rank reduction per user, the sensing
//! beam of the covariance the beams drop, and seeded Gaussian randomisation
//! where a slot is far from rank one.

use nalgebra::SymmetricEigen;
use num_complex::Complex64;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

use crate::model::channel::sinr;
use crate::model::{CMat, CVec};
use crate::optimize::p2::geometry::Geometry;
use crate::scenario::Scenario;

/// w = √λ₁ u₁ of a Hermitian PSD matrix, and λ₁/Tr(W) (1 for W = 0).
pub fn principal_beam(w: &CMat) -> (CVec, f64) {
    let m = w.nrows();
    let eig = SymmetricEigen::new(w.clone());
    let (imax, lmax) =
        eig.eigenvalues
            .iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, (i, &l)| if l > acc.1 { (i, l) } else { acc },
            );
    let tr: f64 = (0..m).map(|i| w[(i, i)].re).sum();
    if tr <= 1e-15 || lmax <= 0.0 {
        return (CVec::zeros(m), 1.0);
    }
    let u = eig.eigenvectors.column(imax).into_owned();
    (u * Complex64::new(lmax.sqrt(), 0.0), (lmax / tr).min(1.0))
}

/// A W_k\[n\] with less than this share of the slot's largest trace is left
/// out of the raw rank-one ratio: it is the interior-point method's residue
/// of a zero matrix (measured on paper-fig3: ~1e-3 of the slot's power, the
/// far user's W in a slot where water-filling gives it nothing). Its beam is
/// still the signal-preserving one, so C2 holds exactly as in the SDP.
pub const BEAM_SHARE: f64 = 1e-2;

/// What [`extract_beams`] returns.
#[derive(Debug, Clone)]
pub struct Extraction {
    /// Per slot, one beam per user.
    pub beams: Vec<Vec<CVec>>,
    /// Per slot, the dedicated sensing beam (sensing slots only).
    pub sensing_beams: Vec<Option<CVec>>,
    /// Worst rank-one ratio after rank reduction.
    pub worst_ratio: f64,
    /// Worst rank-one ratio of the SDP's raw W.
    pub raw_worst_ratio: f64,
    /// Slots (from 1) whose beams came from Gaussian randomisation.
    pub randomised_slots: Vec<usize>,
}

/// The seed of the randomisation (reproducible plans).
const SEED: u64 = 0x5eed_1234_abcd_ef01;

/// Rank-one extraction per slot and user (see [`Extraction`]).
///
/// Each user's beam is w̄_k = W_k h_k / √(h_kᴴ W_k h_k) (the rank reduction
/// of Liu et al., IEEE TSP 2020, Thm. 1): |h_kᴴ w̄_k|² = h_kᴴ W_k h_k and
/// w̄_k w̄_kᴴ ⪯ W_k, so every user keeps its SDP signal power, interference at
/// every other user can only fall, and Tr(w̄w̄ᴴ) ≤ Tr(W): in a slot without
/// sensing, {w̄_k w̄_kᴴ} is itself an optimal solution of the relaxation with
/// rank one (C1, C2 hold as in the SDP). For a rank-one W it is √λ₁ u₁.
/// The interior-point method returns the analytic centre of the optimal
/// face, so its raw W can have higher rank where a rank-one optimum exists;
/// the raw ratio is reported too.
///
/// In a sensing slot the covariance the beams drop, R = Σ_k (W_k − w̄_k w̄_kᴴ)
/// ⪰ 0, is needed for C3/C4; its principal component becomes the slot's
/// dedicated sensing beam, and that slot's ratio is λ₁(R)/Tr(R) (1 when R
/// carries less than [`BEAM_SHARE`] of the slot's power). A slot whose ratio
/// is below 0.999 gets Gaussian randomisation (candidates w ~ CN(0, W)
/// rescaled to the SDP's per-user power; the one with the best worst-user
/// SINR relative to the SDP's is kept).
pub fn extract_beams(
    sc: &Scenario,
    geo: &Geometry,
    cov: &[Vec<CMat>],
    sensing: &[Option<usize>],
) -> Extraction {
    let mut out = Extraction {
        beams: Vec::with_capacity(cov.len()),
        sensing_beams: Vec::with_capacity(cov.len()),
        worst_ratio: 1.0,
        raw_worst_ratio: 1.0,
        randomised_slots: Vec::new(),
    };
    let mut rng = StdRng::seed_from_u64(SEED);
    for (n, ws) in cov.iter().enumerate() {
        let traces: Vec<f64> = ws.iter().map(|w| w.trace().re).collect();
        let total: f64 = traces.iter().sum();
        let tmax = traces.iter().cloned().fold(0.0f64, f64::max);
        for (k, w) in ws.iter().enumerate() {
            if traces[k] >= BEAM_SHARE * tmax && traces[k] > 0.0 {
                out.raw_worst_ratio = out.raw_worst_ratio.min(principal_beam(w).1);
            }
        }
        let mut b: Vec<CVec> = ws
            .iter()
            .zip(&geo.h[n])
            .map(|(w, h)| signal_preserving_beam(w, h))
            .collect();
        let (slot_ratio, mut sb) = if sensing[n].is_some() {
            sensing_beam(sc.m(), ws, &b, total)
        } else {
            (1.0, None)
        };
        out.worst_ratio = out.worst_ratio.min(slot_ratio);
        if slot_ratio < 0.999 {
            out.randomised_slots.push(n + 1);
            b = randomise_slot(sc, &geo.h[n], ws, &mut rng).unwrap_or(b);
            sb = None;
        }
        out.beams.push(b);
        out.sensing_beams.push(sb);
    }
    out
}

/// A sensing slot's dedicated beam: the principal component of the
/// covariance R = Σ_k W_k − Σ_k w̄_k w̄_kᴴ the beams drop, and the slot's
/// rank-one ratio λ₁(R)/Tr(R) (1 when R carries less than [`BEAM_SHARE`] of
/// the slot's power `total`).
fn sensing_beam(m: usize, ws: &[CMat], beams: &[CVec], total: f64) -> (f64, Option<CVec>) {
    let mut res: CMat = ws.iter().fold(CMat::zeros(m, m), |acc, w| acc + w);
    for v in beams {
        res -= v * v.adjoint();
    }
    let (v, ratio) = principal_beam(&res);
    let slot_ratio = if res.trace().re >= BEAM_SHARE * total {
        ratio
    } else {
        1.0
    };
    (slot_ratio, (v.norm_squared() > 0.0).then_some(v))
}

/// w̄ = W h / √(hᴴ W h) (0 when hᴴ W h = 0): the rank-one beam with the same
/// signal power at h and w̄ w̄ᴴ ⪯ W.
pub fn signal_preserving_beam(w: &CMat, h: &CVec) -> CVec {
    let wh = w * h;
    let g = h.dotc(&wh).re;
    if g <= 0.0 || !g.is_finite() {
        return CVec::zeros(h.len());
    }
    wh * Complex64::new(1.0 / g.sqrt(), 0.0)
}

/// Gaussian randomisation of one slot: 200 candidates w_k ~ CN(0, W_k),
/// each rescaled to Tr(W_k); the one with the best worst-user SINR relative
/// to the SDP's is kept (None if there are no users).
fn randomise_slot(sc: &Scenario, h: &[CVec], ws: &[CMat], rng: &mut StdRng) -> Option<Vec<CVec>> {
    let noise = sc.user_noise_w();
    let m = sc.m();
    let sdp_sinr: Vec<f64> = (0..ws.len())
        .map(|k| {
            let s = h[k].dotc(&(&ws[k] * &h[k])).re;
            let i: f64 = (0..ws.len())
                .filter(|&j| j != k)
                .map(|j| h[k].dotc(&(&ws[j] * &h[k])).re)
                .sum();
            s / (i + noise)
        })
        .collect();
    let roots: Vec<(CMat, f64)> = ws
        .iter()
        .map(|w| {
            let eig = SymmetricEigen::new(w.clone());
            let mut d = eig.eigenvectors.clone();
            for (j, l) in eig.eigenvalues.iter().enumerate() {
                let s = l.max(0.0).sqrt();
                for i in 0..m {
                    d[(i, j)] *= Complex64::new(s, 0.0);
                }
            }
            let tr: f64 = (0..m).map(|i| w[(i, i)].re).sum();
            (d, tr)
        })
        .collect();
    let mut best: Option<(f64, Vec<CVec>)> = None;
    for _ in 0..200 {
        let cand: Vec<CVec> = roots
            .iter()
            .map(|(d, tr)| {
                let z = CVec::from_iterator(m, (0..m).map(|_| complex_normal(rng)));
                let v = d * z;
                let nv = v.norm();
                if nv <= 0.0 {
                    v
                } else {
                    v * Complex64::new(tr.sqrt() / nv, 0.0)
                }
            })
            .collect();
        let score = (0..cand.len())
            .map(|k| sinr(&h[k], &cand, k, None, noise) / sdp_sinr[k].max(1e-30))
            .fold(f64::INFINITY, f64::min);
        if best.as_ref().is_none_or(|(s, _)| score > *s) {
            best = Some((score, cand));
        }
    }
    best.map(|b| b.1)
}

/// A CN(0, 1) sample: real and imaginary parts N(0, ½).
fn complex_normal(rng: &mut StdRng) -> Complex64 {
    let re: f64 = rng.sample(StandardNormal);
    let im: f64 = rng.sample(StandardNormal);
    Complex64::new(re, im) * std::f64::consts::FRAC_1_SQRT_2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_beam_of_a_rank_one_matrix() {
        // W = v vᴴ with v = (3, 4j): λ₁ = ‖v‖² = 25 = Tr(W), ratio 1, and
        // w w ᴴ = W (the eigenvector's phase aside).
        let v = CVec::from_vec(vec![Complex64::new(3.0, 0.0), Complex64::new(0.0, 4.0)]);
        let w = &v * v.adjoint();
        let (b, ratio) = principal_beam(&w);
        assert!((ratio - 1.0).abs() < 1e-12, "{ratio}");
        assert!((&b * b.adjoint() - &w).norm() < 1e-9);
        // W = 0: the zero beam, ratio 1.
        let (b, ratio) = principal_beam(&CMat::zeros(2, 2));
        assert_eq!((b.norm(), ratio), (0.0, 1.0));
    }

    #[test]
    fn signal_preserving_beam_keeps_the_signal_power() {
        // W = diag(2, 1), h = (1, 1): hᴴWh = 3, w̄ = W h/√3 = (2, 1)/√3,
        // |hᴴw̄|² = (3/√3)² = 3 = hᴴWh, and Tr(w̄w̄ᴴ) = 5/3 ≤ Tr(W) = 3.
        let w = CMat::from_diagonal(&CVec::from_vec(vec![
            Complex64::new(2.0, 0.0),
            Complex64::new(1.0, 0.0),
        ]));
        let h = CVec::from_element(2, Complex64::new(1.0, 0.0));
        let b = signal_preserving_beam(&w, &h);
        assert!((h.dotc(&b).norm_sqr() - 3.0).abs() < 1e-12);
        assert!((b.norm_squared() - 5.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn complex_normal_has_unit_power_and_is_seeded() {
        // E|z|² = ½ + ½ = 1: the mean of 20 000 samples is within 3% of it
        // (standard error 1/√20000 = 0.7 %); the same seed, the same samples.
        let mut rng = StdRng::seed_from_u64(SEED);
        let mean: f64 = (0..20_000)
            .map(|_| complex_normal(&mut rng).norm_sqr())
            .sum::<f64>()
            / 20_000.0;
        assert!((mean - 1.0).abs() < 0.03, "{mean}");
        let a = complex_normal(&mut StdRng::seed_from_u64(SEED));
        let b = complex_normal(&mut StdRng::seed_from_u64(SEED));
        assert_eq!(a, b);
    }
}
