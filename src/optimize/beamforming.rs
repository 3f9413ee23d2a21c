//! P2 (Section III-A): beamforming covariances W_k[n] and the sensing
//! schedule α_{e,n} for a fixed trajectory, by semidefinite relaxation, the
//! big-M method (C12–C15) and SCA, solved with Clarabel.
//!
//! Scaling: the SINR rows (C2a, C2b) are divided by the user noise power σ²
//! (H̄_k = h_k h_kᴴ/σ², φ̄ = φ/σ²), so the solver sees O(1) numbers instead of
//! channel gains of 1e-10 against 1e-14 W of noise; powers stay in watts.
//! Presolve: α_{e,n} and the W̃_{k,e}[n] exist only where the fixed trajectory
//! hovers at rest within the hover radius of target e (C7, C10); everywhere
//! else α_{e,n} = 0 is fixed before the problem is built.

use std::time::Instant;

use nalgebra::SymmetricEigen;
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::evaluate::Decision;
use crate::model::channel::{sinr, steering_vector, user_channel};
use crate::model::sensing::{desired_covariance, snr_scale};
use crate::model::{horizontal_distance, CMat, CVec};
use crate::optimize::conic::{
    log_block, nonneg_block, psd_block, soc_block, square_le_block, Affine, Block, ConicProblem,
    HermVar, SolveSettings,
};
use crate::scenario::Scenario;

/// Options of the inner SCA loop of P2.
#[derive(Debug, Clone)]
pub struct P2Options {
    /// Penalty factor τ of the linearised binary constraint C11b (W per unit
    /// of α); default 2·P_max/N, more than any one slot's share of the
    /// objective, so a fractional α never pays.
    pub tau: Option<f64>,
    /// Largest number of SCA rounds.
    pub max_rounds: usize,
    /// Stop when the transmit part of the objective changes by less than
    /// this, relative (the propulsion part is constant in P2).
    pub rel_tol: f64,
    /// Every user's rate target is multiplied by this (1 = the scenario's);
    /// the alternating optimisation asks for more so that P4 has room.
    pub rate_scale: f64,
    /// Also stop when a round changes the objective by less than this (W);
    /// the alternating optimisation sets it from its own tolerance.
    pub min_gain_w: f64,
    pub settings: SolveSettings,
}

impl Default for P2Options {
    fn default() -> Self {
        P2Options {
            tau: None,
            max_rounds: 30,
            rel_tol: 1e-6,
            min_gain_w: 0.0,
            rate_scale: 1.0,
            settings: SolveSettings::default(),
        }
    }
}

/// One SCA round of P2.
#[derive(Debug, Clone)]
pub struct P2Round {
    /// Average transmit power + average propulsion (the P1 objective), W.
    pub objective_w: f64,
    pub seconds: f64,
    pub solver_iterations: u32,
}

/// What P2 returns.
#[derive(Debug, Clone)]
pub struct P2Result {
    /// The trajectory as given, with the new schedule and extracted beams.
    pub decision: Decision,
    /// The SDP's W_k[n].
    pub covariances: Vec<Vec<CMat>>,
    pub rounds: Vec<P2Round>,
    /// Worst rank-one ratio of the solution after rank reduction (see
    /// `extract_beams`): 1 in slots without sensing, λ₁/Tr of the dropped
    /// covariance in sensing slots.
    pub rank_one_worst_ratio: f64,
    /// min over slots and users of λ₁/Tr(W_k[n]) of the solver's raw W
    /// (W carrying at least [`BEAM_SHARE`] of their slot's largest trace).
    pub raw_rank_one_worst_ratio: f64,
    /// Slots whose beams came from Gaussian randomisation.
    pub randomised_slots: Vec<usize>,
    pub n_psd_cones: usize,
    pub seconds: f64,
    /// Solver statuses other than Solved and what was done about them.
    pub notes: Vec<String>,
}

/// The SCA point (μᵗ, φ̄ᵗ, αᵗ) around which C2a and C11b are linearised.
#[derive(Debug, Clone)]
pub struct ScaPoint {
    pub mu: Vec<Vec<f64>>,
    pub phi: Vec<Vec<f64>>,
    /// αᵗ per slot and candidate (same order as the candidates).
    pub alpha: Vec<Vec<f64>>,
}

/// The fixed geometry of one P2 instance.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// H̄_k[n] = h_k h_kᴴ / σ².
    pub hbar: Vec<Vec<CMat>>,
    /// h_k[n] (for rates of extracted beams).
    pub h: Vec<Vec<CVec>>,
    /// Candidate targets per slot with G_e[n] = c_e(q) a aᴴ, so the slot's SNR is Tr(W G).
    pub candidates: Vec<Vec<(usize, CMat)>>,
}

/// Channels and sensing candidates along a fixed trajectory (the presolve of C7/C10).
pub fn geometry(sc: &Scenario, positions: &[[f64; 2]], velocities: &[[f64; 2]]) -> Geometry {
    let m = sc.m();
    let sp = sc.uav.antenna_spacing_wavelengths;
    let noise = sc.user_noise_w();
    let mut hbar = Vec::with_capacity(positions.len());
    let mut hs = Vec::with_capacity(positions.len());
    let mut candidates = Vec::with_capacity(positions.len());
    for (q, v) in positions.iter().zip(velocities) {
        let h: Vec<CVec> = sc
            .users
            .iter()
            .map(|u| user_channel(*q, u.position, sc.altitude(), m, sp, sc.beta0()))
            .collect();
        hbar.push(
            h.iter()
                .map(|hk| (hk * hk.adjoint()) / Complex64::new(noise, 0.0))
                .collect(),
        );
        hs.push(h);
        let at_rest = (v[0] * v[0] + v[1] * v[1]).sqrt() <= 1e-9;
        let mut c = Vec::new();
        if at_rest {
            for (e, t) in sc.targets.iter().enumerate() {
                if horizontal_distance(*q, t.position) <= t.hover_radius_m * (1.0 - 1e-9) {
                    let a = steering_vector(*q, t.position, sc.altitude(), m, sp);
                    let scale = snr_scale(
                        *q,
                        t.position,
                        sc.altitude(),
                        t.rcs_m2,
                        sc.beta0(),
                        sc.sensing_noise_w(),
                    );
                    c.push((e, (&a * a.adjoint()) * Complex64::new(scale, 0.0)));
                }
            }
        }
        candidates.push(c);
    }
    Geometry {
        hbar,
        h: hs,
        candidates,
    }
}

/// Variable layout of one P2 instance.
#[derive(Debug, Clone)]
pub struct Layout {
    /// W'_k[n]; W_k[n] = ω_n W'_k[n].
    pub w: Vec<Vec<HermVar>>,
    /// ω_n, the power unit of slot n (W).
    pub unit: Vec<f64>,
    /// Per slot, per candidate: (target, α index, W̃_{k,e} per user).
    pub cand: Vec<Vec<(usize, usize, Vec<HermVar>)>>,
    pub mu: Vec<Vec<usize>>,
    pub phi: Vec<Vec<usize>>,
    pub r: Vec<Vec<usize>>,
}

/// Safety margins so that the extracted beams meet the exact constraints
/// although the solver meets them only to its tolerance.
const RATE_MARGIN: f64 = 1e-5;

/// C1: Σ_k Tr(W_k[n]) ≤ P_max, with W = ω W' (ω the slot's power unit).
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

/// C2c, the average over N slots: Σ_n r_k[n] ≥ N·R_min·ln 2 (r in nats;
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

/// C4: Σ_n Σ_k Tr(W̃_{k,e}[n] G_e[n]) ≥ SNR_e^th.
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

impl crate::optimize::conic::SymAffine {
    /// c·self
    pub fn scale_all(self, c: f64) -> Self {
        let z = Self::zeros(self.n);
        z.add_scaled(&self, c)
    }
}

/// Builds P2 around the SCA point.
pub fn build_p2(
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    tau: Option<f64>,
) -> (ConicProblem, Layout) {
    build_p2_scaled(sc, geo, point, tau, 1.0)
}

/// [`build_p2`] with every user's rate target multiplied by `rate_scale`.
#[allow(clippy::needless_range_loop)]
pub fn build_p2_scaled(
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    tau: Option<f64>,
    rate_scale: f64,
) -> (ConicProblem, Layout) {
    let n = geo.hbar.len();
    let (k, m) = (sc.k(), sc.m());
    let p_max = sc.p_max_w() * (1.0 - 1e-7);
    let r_d = desired_covariance(m, sc.uav.antenna_spacing_wavelengths, sc.p_d_w());
    let c3 = sc.sensing.beampattern_tolerance * sc.p_d_w() * (1.0 - 1e-5);
    let mut p = ConicProblem::new();
    let mut lay = Layout {
        w: vec![],
        unit: vec![],
        cand: vec![],
        mu: vec![],
        phi: vec![],
        r: vec![],
    };
    let mut g_scaled: Vec<Vec<CMat>> = Vec::with_capacity(n);
    // The objective in units of the mean slot power unit, so Clarabel's
    // absolute gap tolerance is small against it. (Measured on paper-fig3:
    // measuring it in the communication slots' unit, or moving the sensing
    // slots' bulk power into an offset row, makes Clarabel stall.)
    let units: Vec<f64> = (0..n).map(|slot| power_unit(sc, geo, slot)).collect();
    let obj_unit = units.iter().sum::<f64>() / n as f64;
    let tau = tau.unwrap_or(2.0 * sc.p_max_w() / n as f64) / obj_unit;
    for slot in 0..n {
        // W[n] = ω_n W'[n]: the solver's variables are in units of ω_n.
        let omega = units[slot];
        let c = |x: &CMat| x * Complex64::new(omega, 0.0);
        let w: Vec<HermVar> = (0..k).map(|_| p.add_herm(m)).collect();
        for wk in &w {
            p.add_cost(&wk.trace(), omega / (n as f64 * obj_unit));
            p.push(psd_w_block(*wk));
        }
        p.push(c1_block(&w, p_max, omega));
        let mut cands = Vec::new();
        let mut gs = Vec::new();
        for (ci, (e, g)) in geo.candidates[slot].iter().enumerate() {
            let rd = &r_d / Complex64::new(omega, 0.0);
            let alpha = p.add_vars(1);
            let at = point.alpha[slot][ci];
            p.add_cost(&Affine::var(alpha, 1.0), tau * (1.0 - 2.0 * at));
            p.push(alpha_box_block(alpha));
            let wt: Vec<HermVar> = (0..k).map(|_| p.add_herm(m)).collect();
            for (wk, wtk) in w.iter().zip(&wt) {
                for b in big_m_blocks(*wk, *wtk, alpha, p_max / omega) {
                    p.push(b);
                }
            }
            p.push(c3_block(&wt, alpha, &rd, c3 / omega));
            cands.push((*e, alpha, wt));
            gs.push(c(g));
        }
        g_scaled.push(gs);
        if cands.len() > 1 {
            let a: Vec<usize> = cands.iter().map(|c| c.1).collect();
            p.push(alpha_sum_block(&a, 1.0));
        }
        let mut mus = Vec::with_capacity(k);
        let mut phis = Vec::with_capacity(k);
        let mut rs = Vec::with_capacity(k);
        // Slots that may sense carry no rate rows: their covariance is held
        // near R_d (≈ P_d, 1e4–1e5 times a communication slot's power), which
        // makes the SINR rows there badly scaled (measured: Clarabel stalls on
        // long-T and baseline-1 trajectories). Counting their rate as zero is
        // conservative — the evaluator counts it, so rates only come out higher.
        let rate_rows = geo.candidates[slot].is_empty();
        for kk in (0..k).filter(|_| rate_rows) {
            let mu = p.add_vars(1);
            let phi = p.add_vars(1);
            let r = p.add_vars(1);
            let hb = c(&geo.hbar[slot][kk]);
            let (t, s) = aux_scales(point.mu[slot][kk], point.phi[slot][kk]);
            p.push(aux_bounds_block(mu, phi, s));
            p.push(c2a_block(
                w[kk],
                &hb,
                mu,
                phi,
                point.mu[slot][kk] / t,
                point.phi[slot][kk] / s,
                t,
                s,
            ));
            p.push(c2b_block(&w, kk, &hb, phi, s));
            p.push(c2c_log_block(r, mu, t));
            mus.push(mu);
            phis.push(phi);
            rs.push(r);
        }
        lay.w.push(w);
        lay.unit.push(omega);
        lay.cand.push(cands);
        lay.mu.push(mus);
        lay.phi.push(phis);
        lay.r.push(rs);
    }
    for (kk, u) in sc.users.iter().enumerate() {
        let r: Vec<usize> = lay.r.iter().filter_map(|rs| rs.get(kk).copied()).collect();
        p.push(c2c_sum_block(
            &r,
            n,
            u.min_rate_bps_hz * rate_scale * (1.0 + RATE_MARGIN) + 1e-7,
        ));
    }
    for (e, t) in sc.targets.iter().enumerate() {
        let mut terms: Vec<(HermVar, &CMat)> = Vec::new();
        let mut alphas = Vec::new();
        for slot in 0..n {
            for (ci, (ce, alpha, wt)) in lay.cand[slot].iter().enumerate() {
                if *ce == e {
                    let g = &g_scaled[slot][ci];
                    terms.extend(wt.iter().map(|w| (*w, g)));
                    alphas.push(*alpha);
                }
            }
        }
        p.push(c4_block(&terms, sc.snr_threshold(e) * (1.0 + 1e-5)));
        if alphas.len() as i64 > t.max_sensing_slots {
            p.push(alpha_sum_block(&alphas, t.max_sensing_slots as f64));
        }
    }
    (p, lay)
}

/// α of a candidate in a solution, clamped to [0, 1].
pub fn alpha_value(alpha: usize, x: &[f64]) -> f64 {
    x[alpha].clamp(0.0, 1.0)
}

/// ω_n, the power unit of slot n's variables: P_d where the slot may sense
/// (its covariance is near R_d), else σ²·d_min²/β₀², the power that gives the
/// nearest user an SNR of about one, so the scaled channel entries are ≤ 1.
pub fn power_unit(sc: &Scenario, geo: &Geometry, slot: usize) -> f64 {
    if !geo.candidates[slot].is_empty() {
        return sc.p_d_w();
    }
    let gmax = geo.hbar[slot]
        .iter()
        .map(|h| h[(0, 0)].re)
        .fold(0.0f64, f64::max);
    if gmax > 0.0 {
        (1.0 / gmax).min(sc.p_max_w())
    } else {
        sc.p_d_w()
    }
}

/// The SCA point of a set of beams: μ = SINR (capped), φ̄ = 1 + interference/σ².
pub fn sca_point_from_beams(
    sc: &Scenario,
    geo: &Geometry,
    beams: &[Vec<CVec>],
    sensing: &[Option<usize>],
) -> ScaPoint {
    let noise = sc.user_noise_w();
    let n = beams.len();
    let mut mu = vec![vec![0.0; sc.k()]; n];
    let mut phi = vec![vec![1.0; sc.k()]; n];
    for i in 0..n {
        for kk in 0..sc.k() {
            let h = &geo.h[i][kk];
            let interf: f64 = beams[i]
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != kk)
                .map(|(_, w)| h.dotc(w).norm_sqr())
                .sum();
            mu[i][kk] = sinr(h, &beams[i], kk, None, noise);
            phi[i][kk] = 1.0 + interf / noise;
        }
    }
    let alpha = (0..n)
        .map(|i| {
            geo.candidates[i]
                .iter()
                .map(|(e, _)| if sensing[i] == Some(*e) { 1.0 } else { 0.0 })
                .collect()
        })
        .collect();
    ScaPoint { mu, phi, alpha }
}

/// W_k[n] = ω_n W'_k[n] of a solution.
pub fn covariances_of(lay: &Layout, x: &[f64]) -> Vec<Vec<CMat>> {
    lay.w
        .iter()
        .zip(&lay.unit)
        .map(|(ws, u)| {
            ws.iter()
                .map(|w| w.value(x) * Complex64::new(*u, 0.0))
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

/// Checks that no user's rate target is out of reach even with all of
/// P_max on that user alone in every slot (no interference): if so, names it.
pub fn check_rates_reachable(sc: &Scenario, geo: &Geometry) -> Result<()> {
    let n = geo.h.len() as f64;
    for (kk, u) in sc.users.iter().enumerate() {
        let best: f64 = geo
            .h
            .iter()
            .map(|hs| (1.0 + sc.p_max_w() * hs[kk].norm_squared() / sc.user_noise_w()).log2())
            .sum::<f64>()
            / n;
        if best < u.min_rate_bps_hz {
            return Err(Error::Infeasible(format!(
                "user {}: needs an average {} bps/Hz, but even all of P_max = {} W on it alone in every slot gives only {:.4} bps/Hz on this trajectory",
                u.name,
                u.min_rate_bps_hz,
                sc.p_max_w(),
                best
            )));
        }
    }
    Ok(())
}

/// Solves P2 for the trajectory of `init`, starting the SCA from its beams and schedule.
pub fn solve_p2(sc: &Scenario, init: &Decision, opts: &P2Options) -> Result<P2Result> {
    let t0 = Instant::now();
    let geo = geometry(sc, &init.positions, &init.velocities);
    check_rates_reachable(sc, &geo)?;
    let n = init.positions.len();
    let prop: f64 = init
        .velocities
        .iter()
        .map(|v| {
            crate::model::power::propulsion_power(&sc.uav.rotor, (v[0] * v[0] + v[1] * v[1]).sqrt())
        })
        .sum::<f64>()
        / n as f64;
    let mut point = sca_point_from_beams(sc, &geo, &init.beams, &init.sensing);
    let mut rounds = Vec::new();
    let mut last: Option<(Vec<f64>, Layout, usize)> = None;
    let mut prev_obj = f64::INFINITY;
    let mut notes = Vec::new();
    for round in 0..opts.max_rounds {
        let tr = Instant::now();
        let (prob, lay) = build_p2_scaled(sc, &geo, &point, opts.tau, opts.rate_scale);
        let what = format!("P2 round {}", round + 1);
        let solved = prob.solve(&what, &opts.settings);
        if let Ok(sol) = &solved {
            notes.extend(
                sol.attempts
                    .iter()
                    .map(|a| format!("{a}; solved with the next settings")),
            );
        }
        let sol = match solved {
            Ok(sol) => sol,
            Err(Error::Solver(msg)) if msg.contains("PrimalInfeasible") => {
                return Err(Error::Infeasible(format!(
                    "P2 has no feasible beamformers on this trajectory ({msg}): the rate and sensing requirements cannot be met together within P_max"
                )))
            }
            Err(e) if last.is_some() => {
                // A later SCA round failed: the previous round's solution
                // is feasible for the original problem (SCA keeps
                // feasibility); keep it and say so.
                notes.push(format!("{e}; kept round {round}'s solution"));
                break;
            }
            Err(e) => return Err(e),
        };
        let x = &sol.x;
        let tx: f64 = lay
            .w
            .iter()
            .zip(&lay.unit)
            .map(|(ws, u)| u * ws.iter().map(|w| w.trace().eval(x)).sum::<f64>())
            .sum::<f64>()
            / n as f64;
        let obj = tx + prop;
        tracing::debug!(
            round = round + 1,
            objective_w = obj,
            solver_iterations = sol.iterations,
            "P2 SCA round"
        );
        rounds.push(P2Round {
            objective_w: obj,
            seconds: tr.elapsed().as_secs_f64(),
            solver_iterations: sol.iterations,
        });
        // Next SCA point: (μ, φ̄) recomputed from this solution's W (so that
        // μφ̄ = Tr(W_k H̄_k) holds exactly and the bound of C2a is tight there),
        // α of this solution.
        let covs = covariances_of(&lay, x);
        point = sca_point_from_covariances(&geo, &covs, &lay, x);
        let binary = point
            .alpha
            .iter()
            .flatten()
            .all(|a| *a < 1e-4 || *a > 1.0 - 1e-4);
        let n_psd = prob.n_psd_cones();
        // The propulsion part is constant in P2: converge on the transmit part
        // (relative), or stop once a round gains less than `min_gain_w`.
        let change = (prev_obj - tx).abs();
        let converged = change <= opts.rel_tol * tx.abs().max(1e-300) || change <= opts.min_gain_w;
        prev_obj = tx;
        last = Some((sol.x, lay, n_psd));
        if converged && binary {
            break;
        }
    }
    let (x, lay, n_psd) = last.ok_or_else(|| Error::Internal("P2 ran no round".into()))?;
    let covariances = covariances_of(&lay, &x);
    let sensing: Vec<Option<usize>> = lay
        .cand
        .iter()
        .map(|cs| {
            cs.iter()
                .filter(|c| alpha_value(c.1, &x) > 0.5)
                .map(|c| c.0)
                .next()
        })
        .collect();
    let (beams, sensing_beams, worst, raw_worst, randomised) =
        extract_beams(sc, &geo, &covariances, &sensing);
    let decision = Decision {
        positions: init.positions.clone(),
        velocities: init.velocities.clone(),
        sensing,
        beams,
        sensing_beams,
    };
    Ok(P2Result {
        decision,
        covariances,
        rounds,
        rank_one_worst_ratio: worst,
        raw_rank_one_worst_ratio: raw_worst,
        randomised_slots: randomised,
        n_psd_cones: n_psd,
        seconds: t0.elapsed().as_secs_f64(),
        notes,
    })
}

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

/// A W_k[n] with less than this share of the slot's largest trace is left
/// out of the raw rank-one ratio: it is the interior-point method's residue
/// of a zero matrix (measured on paper-fig3: ~1e-3 of the slot's power, the
/// far user's W in a slot where water-filling gives it nothing). Its beam is
/// still the signal-preserving one, so C2 holds exactly as in the SDP.
pub const BEAM_SHARE: f64 = 1e-2;

/// Rank-one extraction per slot and user, returning (beams, sensing beams,
/// worst ratio after rank reduction, worst raw ratio of the SDP's W,
/// randomised slots).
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
#[allow(clippy::type_complexity)]
fn extract_beams(
    sc: &Scenario,
    geo: &Geometry,
    cov: &[Vec<CMat>],
    sensing: &[Option<usize>],
) -> (Vec<Vec<CVec>>, Vec<Option<CVec>>, f64, f64, Vec<usize>) {
    let mut worst = 1.0f64;
    let mut raw_worst = 1.0f64;
    let mut randomised = Vec::new();
    let mut beams = Vec::with_capacity(cov.len());
    let mut sensing_beams = Vec::with_capacity(cov.len());
    let mut rng = Lcg(0x5eed_1234_abcd_ef01);
    for (n, ws) in cov.iter().enumerate() {
        let traces: Vec<f64> = ws.iter().map(|w| w.trace().re).collect();
        let total: f64 = traces.iter().sum();
        let tmax = traces.iter().cloned().fold(0.0f64, f64::max);
        for (k, w) in ws.iter().enumerate() {
            if traces[k] >= BEAM_SHARE * tmax && traces[k] > 0.0 {
                raw_worst = raw_worst.min(principal_beam(w).1);
            }
        }
        let mut b: Vec<CVec> = ws
            .iter()
            .zip(&geo.h[n])
            .map(|(w, h)| signal_preserving_beam(w, h))
            .collect();
        let mut slot_ratio = 1.0f64;
        let mut sb = None;
        if sensing[n].is_some() {
            let mut res: CMat = ws
                .iter()
                .fold(CMat::zeros(sc.m(), sc.m()), |acc, w| acc + w);
            for v in &b {
                res -= v * v.adjoint();
            }
            let (v, ratio) = principal_beam(&res);
            if res.trace().re >= BEAM_SHARE * total {
                slot_ratio = ratio;
            }
            if v.norm_squared() > 0.0 {
                sb = Some(v);
            }
        }
        worst = worst.min(slot_ratio);
        if slot_ratio < 0.999 {
            randomised.push(n + 1);
            b = randomise_slot(sc, &geo.h[n], ws, &mut rng).unwrap_or(b);
            sb = None;
        }
        beams.push(b);
        sensing_beams.push(sb);
    }
    (beams, sensing_beams, worst, raw_worst, randomised)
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

fn randomise_slot(sc: &Scenario, h: &[CVec], ws: &[CMat], rng: &mut Lcg) -> Option<Vec<CVec>> {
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
                let z = CVec::from_iterator(m, (0..m).map(|_| rng.cn()));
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

/// A small deterministic generator for the randomisation (reproducible plans).
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// A CN(0, 1) sample (Box–Muller).
    fn cn(&mut self) -> Complex64 {
        let r = (-self.uniform().ln()).sqrt();
        let t = 2.0 * std::f64::consts::PI * self.uniform();
        Complex64::new(r * t.cos(), r * t.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(users: &[([f64; 2], f64)], targets: bool, n: usize) -> Scenario {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/missions/paper-fig3.toml"
        ))
        .unwrap();
        let mut sc =
            Scenario::from_toml_str(&text, std::path::Path::new("paper-fig3.toml")).unwrap();
        sc.mission.duration_s = n as f64;
        sc.users = users
            .iter()
            .enumerate()
            .map(|(i, (p, r))| crate::scenario::User {
                name: format!("u{}", i + 1),
                position: *p,
                min_rate_bps_hz: *r,
            })
            .collect();
        if !targets {
            sc.targets.clear();
        }
        sc
    }

    /// A hovering "trajectory" at q for n slots with zero beams of M entries.
    fn hover_decision(sc: &Scenario, q: [f64; 2], n: usize) -> Decision {
        let m = sc.m();
        Decision {
            positions: vec![q; n],
            velocities: vec![[0.0, 0.0]; n],
            sensing: vec![None; n],
            beams: vec![vec![CVec::from_element(m, Complex64::new(1e-4, 0.0)); sc.k()]; n],
            sensing_beams: vec![None; n],
        }
    }

    #[test]
    fn one_user_identical_slots_closed_form() {
        // One user, no interference, 4 identical slots at q: by concavity of log the
        // optimum spends equal power per slot with log2(1 + P‖h‖²/σ²) = R, so
        // P = (2^R − 1)·σ²/‖h‖². Here R = 1: P = σ²/‖h‖²; user at horizontal
        // distance 30 m, H = 40 → d = 50 m, ‖h‖² = M β₀²/d² = 6·1e-6/2500 = 2.4e-9,
        // σ² = 1e-14 W → P = 4.1667e-6 W per slot.
        let sc = scenario(&[([30.0, 0.0], 1.0)], false, 4);
        let d = hover_decision(&sc, [0.0, 0.0], 4);
        let r = solve_p2(&sc, &d, &P2Options::default()).unwrap();
        let want = (2f64.powf(1.0) - 1.0) * 1e-14 / 2.4e-9;
        for (n, ws) in r.covariances.iter().enumerate() {
            let p: f64 = (0..6).map(|i| ws[0][(i, i)].re).sum();
            assert!((p - want).abs() <= 1e-4 * want, "slot {n}: {p} vs {want}");
        }
        assert!(r.rank_one_worst_ratio > 0.999);
    }
}
