//! (e) Rates: C2 with interference dropped and water-filling over the best
//! channel gain each slot's reachable positions can give.

use nalgebra::Vector2;

use super::relax::{down, Relaxed};
use crate::scenario::Scenario;

/// (e) min Σ_n p_n subject to Σ_n log2(1 + g_n p_n) ≥ bits, p ≥ 0: water-filling,
/// p_n = (μ − 1/g_n)⁺. With all g_n = g over N slots and bits = N·R this is
/// N(2^R − 1)/g, the single-user closed form. Infinite when no gain is positive.
pub fn water_filling_power(gains: &[f64], bits: f64) -> f64 {
    if bits <= 0.0 {
        return 0.0;
    }
    let mut g: Vec<f64> = gains.iter().copied().filter(|x| *x > 0.0).collect();
    if g.is_empty() {
        return f64::INFINITY;
    }
    g.sort_by(|a, b| b.total_cmp(a));
    let mut sum_log = 0.0;
    for a in 1..=g.len() {
        sum_log += g[a - 1].log2();
        // a·log2 μ + Σ_{i≤a} log2 g_i = bits
        let log_mu = (bits - sum_log) / a as f64;
        let next_inactive = a == g.len() || log_mu + g[a].log2() <= 0.0;
        if next_inactive {
            let mu = log_mu.exp2();
            return g[..a].iter().map(|gi| (mu - 1.0 / gi).max(0.0)).sum();
        }
    }
    unreachable!("the last active set always ends the loop")
}

/// Distance from p to the intersection of the discs (c1, r1) and (c2, r2);
/// 0 when the intersection is empty (nothing is reachable: any value is valid).
fn dist_to_lens(p: [f64; 2], c1: [f64; 2], r1: f64, c2: [f64; 2], r2: f64) -> f64 {
    let (p, c1, c2) = (Vector2::from(p), Vector2::from(c1), Vector2::from(c2));
    let inside =
        |x: &Vector2<f64>, c: &Vector2<f64>, r: f64| (x - c).norm() <= r * (1.0 + 1e-9) + 1e-9;
    if inside(&p, &c1, r1) && inside(&p, &c2, r2) {
        return 0.0;
    }
    // The point of the disc (c, r) nearest to p.
    let proj = |c: &Vector2<f64>, r: f64| -> Vector2<f64> {
        let d = (p - c).norm();
        if d <= r {
            p
        } else {
            c + (p - c) * r / d
        }
    };
    let mut cands = Vec::new();
    let a = proj(&c1, r1);
    if inside(&a, &c2, r2) {
        cands.push(a);
    }
    let b = proj(&c2, r2);
    if inside(&b, &c1, r1) {
        cands.push(b);
    }
    // Circle intersection points.
    let d = (c1 - c2).norm();
    if d > 0.0 && d <= r1 + r2 && d >= (r1 - r2).abs() {
        let x = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
        let h = (r1 * r1 - x * x).max(0.0).sqrt();
        let u = (c2 - c1) / d;
        let m = c1 + u * x;
        let normal = Vector2::new(u.y, -u.x) * h;
        cands.push(m - normal);
        cands.push(m + normal);
    }
    cands
        .iter()
        .map(|c| (p - c).norm())
        .fold(f64::INFINITY, f64::min)
        .min(if cands.is_empty() { 0.0 } else { f64::INFINITY })
}

/// The best SNR per unit transmit power user `u` can have in each slot,
/// ‖h_k(q)‖²/σ_k² = β₀²M/((‖q − d_k‖² + H²)σ_k²), with q the reachable position
/// of slot n nearest to d_k (C8, C10).
fn user_gains(sc: &Scenario, rel: &Relaxed, u: &crate::scenario::User) -> Vec<f64> {
    let n = sc.n_slots();
    let dt = sc.dt();
    let h2 = sc.altitude() * sc.altitude();
    let gain0 = sc.beta0() * sc.beta0() * sc.m() as f64 / sc.user_noise_w();
    let slack = rel.eps_dist;
    (1..=n)
        .map(|slot| {
            // q[slot − 1] is within (slot − 1)·v_max·δt of the start and
            // (N − slot + 1)·v_max·δt of the end (C8, C10).
            let r1 = (slot - 1) as f64 * rel.v_max * dt + slack;
            let r2 = (n - slot + 1) as f64 * rel.v_max * dt + slack;
            let d = dist_to_lens(u.position, sc.mission.start, r1, sc.mission.end, r2);
            gain0 / (d * d + h2)
        })
        .collect()
}

/// (e) Σ_k of the least transmit power over the mission that user k's rate
/// needs (C2): SINR_k ≤ ‖h_k‖²‖w_k‖²/σ_k² (interference only lowers it,
/// Cauchy–Schwarz), the gains of [`user_gains`], then water-filling over the
/// slots.
pub(crate) fn rate_transmit_total(sc: &Scenario, rel: &Relaxed) -> f64 {
    let n = sc.n_slots();
    sc.users
        .iter()
        .map(|u| water_filling_power(&user_gains(sc, rel, u), n as f64 * down(u.min_rate_bps_hz)))
        .sum()
}

/// The most average rate user `u` can have in any plan (C1, C2): all of
/// P_max on it alone in every slot, no interference, the UAV as near as the
/// speed limit allows: (1/N) Σ_n log2(1 + g_n·P_max).
pub fn max_average_rate(sc: &Scenario, u: &crate::scenario::User) -> f64 {
    let rel = super::relax::relaxed(sc);
    max_average_rate_with(sc, &rel, u)
}

fn max_average_rate_with(sc: &Scenario, rel: &Relaxed, u: &crate::scenario::User) -> f64 {
    let gains = user_gains(sc, rel, u);
    gains.iter().map(|g| (g * rel.p_max).ln_1p()).sum::<f64>()
        / std::f64::consts::LN_2
        / gains.len().max(1) as f64
}

/// One sentence per user whose rate no plan reaches ([`max_average_rate`]
/// below R_min^k, C2).
pub(crate) fn unreachable_rates(sc: &Scenario, rel: &Relaxed) -> Vec<String> {
    sc.users
        .iter()
        .filter_map(|u| {
            let best = max_average_rate_with(sc, rel, u);
            (best < down(u.min_rate_bps_hz)).then(|| {
                format!(
                    "user {} asks {} bps/Hz on average, but even all of P_max = {} W on it alone in every slot,                      without interference and with the UAV as near to it as v_max allows, gives at most {best:.3} bps/Hz (C1, C2)",
                    u.name,
                    u.min_rate_bps_hz,
                    sc.p_max_w()
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dist_to_lens_cases() {
        // Discs (0,0) r 10 and (15,0) r 10 meet in the lens around x = 7.5.
        // (7.5, 0) is inside: 0. (-20, 0): nearest lens point is the lens tip (5, 0): 25.
        assert_eq!(
            dist_to_lens([7.5, 0.0], [0.0, 0.0], 10.0, [15.0, 0.0], 10.0),
            0.0
        );
        let d = dist_to_lens([-20.0, 0.0], [0.0, 0.0], 10.0, [15.0, 0.0], 10.0);
        assert!((d - 25.0).abs() < 1e-9, "{d}");
        // (7.5, 30): nearest are the circle crossings (7.5, ±√(100 − 56.25)) = (7.5, 6.614): 23.386.
        let d = dist_to_lens([7.5, 30.0], [0.0, 0.0], 10.0, [15.0, 0.0], 10.0);
        assert!((d - (30.0 - 43.75f64.sqrt())).abs() < 1e-9, "{d}");
    }

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn max_average_rate_is_the_overhead_rate_when_the_user_is_always_reachable() {
        // Above u1: ‖h‖²/σ² = β₀²M/(H²σ²) = 1e-6·6/(1600·1e-14) = 3.75e5 per W,
        // at P_max = 10 W: log2(1 + 3.75e6) = 21.84 bps/Hz, the most of any slot.
        // u1 (150, 220) is 104.4 m from the start and 301.5 m from the end, so
        // at 15 m/s the UAV can be above it only in slots 9..=34; slot 1 (at the
        // start, d² = 104.4² + 40²) gives log2(1 + 3.75e6·1600/12500) = 18.87.
        // The average lies between: 20.40 (computed).
        let sc = fig3();
        let r = max_average_rate(&sc, &sc.users[0]);
        assert!(r < 21.84 && r > 18.87, "{r}");
        assert!((r - 20.3996).abs() < 1e-3, "{r}");
        let rel = crate::bound::relax::relaxed(&sc);
        assert!(unreachable_rates(&sc, &rel).is_empty());
        // 40 bps/Hz is beyond it for both users.
        let mut sc = fig3();
        for u in &mut sc.users {
            u.min_rate_bps_hz = 40.0;
        }
        let why = unreachable_rates(&sc, &rel);
        assert_eq!(why.len(), 2, "{why:?}");
        assert!(why[0].starts_with("user u1 asks 40 bps/Hz"), "{}", why[0]);
    }
}
