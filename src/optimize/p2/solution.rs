//! Reading one SCA round's solution back: W_k\[n\], the next SCA point, the
//! transmit power, the sensing schedule α and its fractional entries (C11).

use num_complex::Complex64;

use crate::error::FractionalAlpha;
use crate::model::CMat;
use crate::optimize::p2::geometry::Geometry;
use crate::optimize::p2::layout::Layout;
use crate::optimize::p2::point::ScaPoint;
use crate::scenario::Scenario;

/// α of a candidate in a solution, clamped to [0, 1].
pub fn alpha_value(alpha: usize, x: &[f64]) -> f64 {
    x[alpha].clamp(0.0, 1.0)
}

/// W_k\[n\] = ω_n W'_k\[n\] of a solution.
pub fn covariances_of(lay: &Layout, x: &[f64]) -> Vec<Vec<CMat>> {
    lay.w
        .iter()
        .zip(&lay.unit)
        .map(|(ws, u)| {
            ws.iter()
                .map(|w| {
                    let v = w.value(x) * Complex64::new(*u, 0.0);
                    match &lay.basis {
                        Some(q) => q * v * q.adjoint(),
                        None => v,
                    }
                })
                .collect()
        })
        .collect()
}

/// The SCA point of a solution: μ_k = SINR_k = Tr(W_k H̄_k)/φ̄_k and
/// φ̄_k = 1 + Σ_{i≠k} Tr(W_i H̄_k) from the covariances, α from the solution.
pub fn sca_point_from_covariances(
    geo: &Geometry,
    covs: &[Vec<CMat>],
    lay: &Layout,
    x: &[f64],
) -> ScaPoint {
    let mut mu = Vec::with_capacity(covs.len());
    let mut phi = Vec::with_capacity(covs.len());
    for (ws, hb) in covs.iter().zip(&geo.hbar) {
        let gains: Vec<Vec<f64>> = hb
            .iter()
            .map(|h| ws.iter().map(|w| (w * h).trace().re.max(0.0)).collect())
            .collect();
        let mut m_n = Vec::with_capacity(hb.len());
        let mut p_n = Vec::with_capacity(hb.len());
        for (k, g) in gains.iter().enumerate() {
            let f = 1.0
                + g.iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, v)| v)
                    .sum::<f64>();
            m_n.push(g[k] / f);
            p_n.push(f);
        }
        mu.push(m_n);
        phi.push(p_n);
    }
    let alpha = lay
        .cand
        .iter()
        .map(|cs| cs.iter().map(|c| alpha_value(c.1, x)).collect())
        .collect();
    ScaPoint { mu, phi, alpha }
}

/// The mean transmit power Σ_n ω_n Σ_k Tr(W'_k\[n\]) / N of a solution, W.
pub fn transmit_power(lay: &Layout, x: &[f64]) -> f64 {
    let n = lay.w.len();
    lay.w
        .iter()
        .zip(&lay.unit)
        .map(|(ws, u)| u * ws.iter().map(|w| w.trace().eval(x)).sum::<f64>())
        .sum::<f64>()
        / n as f64
}

/// Whether every α of a solution is binary (within 1e-4).
pub fn is_binary(point: &ScaPoint) -> bool {
    point
        .alpha
        .iter()
        .flatten()
        .all(|a| *a < 1e-4 || *a > 1.0 - 1e-4)
}

/// The α of a solution that are not binary (C11): a fractional α would
/// silently drop (or keep) a sensing slot whose W̃ the SDP only partly paid for.
pub fn fractional_alphas(sc: &Scenario, lay: &Layout, x: &[f64]) -> Vec<FractionalAlpha> {
    lay.cand
        .iter()
        .enumerate()
        .flat_map(|(slot, cs)| {
            cs.iter()
                .map(|c| (c.0, alpha_value(c.1, x)))
                .filter(|(_, a)| *a >= 1e-4 && *a <= 1.0 - 1e-4)
                .map(move |(e, alpha)| FractionalAlpha {
                    slot: slot + 1,
                    target: sc.targets[e].name.clone(),
                    alpha,
                })
        })
        .collect()
}

/// The sensing schedule of a solution: per slot the target whose α > ½.
pub fn sensing_of(lay: &Layout, x: &[f64]) -> Vec<Option<usize>> {
    lay.cand
        .iter()
        .map(|cs| {
            cs.iter()
                .filter(|c| alpha_value(c.1, x) > 0.5)
                .map(|c| c.0)
                .next()
        })
        .collect()
}
