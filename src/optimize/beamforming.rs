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
use crate::decision::Decision;
use crate::model::channel::{sinr, steering_vector, user_channel};
use crate::model::sensing::{desired_covariance, snr_scale};
use crate::model::{horizontal_distance, CMat, CVec};
use crate::optimize::conic::{
    log_block, nonneg_block, psd_block, soc_block, square_le_block, zero_block, Affine, Block,
    ConicProblem, HermVar, SolveSettings,
};
use crate::optimize::p2_slots::{solve_round_by_slots, SlotOptions, SlotWarmStart};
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
    /// How each SCA round is solved (see [`P2Method`]).
    pub method: P2Method,
    pub settings: SolveSettings,
}

/// How one SCA round of P2 is solved.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum P2Method {
    /// [`P2Method::Slots`] when N·K exceeds [`SLOTS_ABOVE`], else joint.
    #[default]
    Auto,
    /// One SDP over all slots.
    Joint,
    /// Decomposition over the slots ([`crate::optimize::p2_slots`]).
    Slots,
}

/// N·K above which [`P2Method::Auto`] decomposes (measured: the joint SDP
/// takes ~2 s a round at N·K = 110 (paper-fig3) and does not finish a round
/// in 25 min at N·K = 1200 (scale-n300)).
pub const SLOTS_ABOVE: usize = 400;

impl P2Method {
    /// Whether a P2 with `n` slots and `k` users is decomposed.
    pub fn decomposes(self, n: usize, k: usize) -> bool {
        match self {
            P2Method::Auto => n * k > SLOTS_ABOVE,
            P2Method::Joint => false,
            P2Method::Slots => true,
        }
    }
}

impl Default for P2Options {
    fn default() -> Self {
        P2Options {
            tau: None,
            max_rounds: 30,
            rel_tol: 1e-6,
            min_gain_w: 0.0,
            rate_scale: 1.0,
            method: P2Method::Auto,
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
    /// Clarabel's own solve time of this round (all attempts), s.
    pub solver_seconds: f64,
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
    /// Each slot's variables, `start..end` (see [`push_slot`]).
    pub slots: Vec<(usize, usize)>,
    /// Q if the variables are W' = Qᴴ W Q (see [`real_basis`]).
    pub basis: Option<CMat>,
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
    build_p2_scaled(sc, geo, point, tau, 1.0, P2Variant::default())
}

/// What every slot of one P2 build shares: the power units ω_n, the
/// objective unit, τ in objective units, the presolve's α = 1 and the form.
#[derive(Debug, Clone)]
pub struct P2Frame {
    pub n: usize,
    pub p_max: f64,
    pub r_d: CMat,
    /// C3's bound tol·P_d (W), shrunk by a safety margin.
    pub c3: f64,
    pub units: Vec<f64>,
    pub obj_unit: f64,
    /// τ of C11b in objective units.
    pub tau: f64,
    pub forced: Vec<bool>,
    pub sensing_rates: bool,
    /// Q of [`real_basis`] if P2 is built in that basis (W' = Qᴴ W Q real
    /// symmetric, M×M PSD cones instead of 2M×2M), else None.
    pub basis: Option<CMat>,
    /// H̄_k[n], G_e[n] and R_d in the basis the problem is built in.
    pub hbar: Vec<Vec<CMat>>,
    pub g: Vec<Vec<CMat>>,
}

/// Q = (1/√2)[[I, jI], [J, −jJ]] (M = 2p; for M = 2p + 1 a middle row and
/// column √2·e_p), unitary, with Qᴴ A Q real for every centro-Hermitian A
/// (J A* J = A, J the exchange matrix; Lee 1980). Every matrix P2 uses is
/// one: a aᴴ for a ULA steering vector a = [1, e^{jx}, …, e^{j(M−1)x}]
/// satisfies J a* = e^{−j(M−1)x} a, so J (a aᴴ)* J = a aᴴ.
pub fn centro_hermitian_basis(m: usize) -> CMat {
    let p = m / 2;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let mut q = CMat::zeros(m, m);
    for i in 0..p {
        q[(i, i)] = Complex64::new(s, 0.0);
        q[(i, m - p + i)] = Complex64::new(0.0, s);
        q[(m - 1 - i, i)] = Complex64::new(s, 0.0);
        q[(m - 1 - i, m - p + i)] = Complex64::new(0.0, -s);
    }
    if m % 2 == 1 {
        q[(p, p)] = Complex64::new(1.0, 0.0);
    }
    q
}

/// Qᴴ A Q, and whether it is real (imaginary parts ≤ 1e-12 of the largest entry).
fn to_real_basis(q: &CMat, a: &CMat) -> (CMat, bool) {
    let t = q.adjoint() * a * q;
    let big = t.iter().fold(0.0f64, |m, v| m.max(v.norm()));
    let real = t.iter().all(|v| v.im.abs() <= 1e-12 * big.max(1e-300));
    (t.map(|v| Complex64::new(v.re, 0.0)), real)
}

/// The data of P2 (H̄, G, R_d) in the basis of [`centro_hermitian_basis`]
/// if all of them are real there — then the real symmetric W' = Qᴴ W Q
/// lose nothing: for any feasible Hermitian W', Re W' is feasible with the
/// same objective (every row is Tr(W' A) with A real symmetric, Re keeps
/// W' ⪰ 0 and the big-M PSD rows, and ‖Re(ΣW̃') − R_d'‖_F ≤ ‖ΣW̃' − R_d'‖_F) —
/// else None and the data as they are.
pub fn real_basis(m: usize, geo: &Geometry, r_d: &CMat) -> BasisData {
    let q = centro_hermitian_basis(m);
    let mut all_real = true;
    let mut conv = |a: &CMat| {
        let (t, real) = to_real_basis(&q, a);
        all_real &= real;
        t
    };
    let hbar: Vec<Vec<CMat>> = geo
        .hbar
        .iter()
        .map(|hs| hs.iter().map(&mut conv).collect())
        .collect();
    let g: Vec<Vec<CMat>> = geo
        .candidates
        .iter()
        .map(|cs| cs.iter().map(|(_, g)| conv(g)).collect())
        .collect();
    let rd = conv(r_d);
    if all_real {
        BasisData {
            basis: Some(q),
            hbar,
            g,
            r_d: rd,
        }
    } else {
        BasisData {
            basis: None,
            hbar: geo.hbar.clone(),
            g: geo
                .candidates
                .iter()
                .map(|cs| cs.iter().map(|(_, g)| g.clone()).collect())
                .collect(),
            r_d: r_d.clone(),
        }
    }
}

/// P2's data in the basis it is built in (see [`real_basis`]).
#[derive(Debug, Clone)]
pub struct BasisData {
    pub basis: Option<CMat>,
    pub hbar: Vec<Vec<CMat>>,
    pub g: Vec<Vec<CMat>>,
    pub r_d: CMat,
}

/// The frame of a P2 build (see [`P2Frame`]).
pub fn p2_frame(sc: &Scenario, geo: &Geometry, tau: Option<f64>, variant: P2Variant) -> P2Frame {
    let n = geo.hbar.len();
    // The objective in units of the mean slot power unit, so Clarabel's
    // absolute gap tolerance is small against it. (Measured on paper-fig3:
    // measuring it in the communication slots' unit, or moving the sensing
    // slots' bulk power into an offset row, makes Clarabel stall.)
    let units: Vec<f64> = (0..n).map(|slot| power_unit(sc, geo, slot)).collect();
    let obj_unit = units.iter().sum::<f64>() / n as f64;
    let r_d = desired_covariance(sc.m(), sc.uav.antenna_spacing_wavelengths, sc.p_d_w());
    let BasisData {
        basis,
        hbar,
        g,
        r_d,
    } = real_basis(sc.m(), geo, &r_d);
    P2Frame {
        n,
        p_max: sc.p_max_w() * (1.0 - 1e-7),
        r_d,
        basis,
        hbar,
        g,
        c3: sc.sensing.beampattern_tolerance * sc.p_d_w() * (1.0 - 1e-5),
        tau: tau.unwrap_or(2.0 * sc.p_max_w() / n as f64) / obj_unit,
        units,
        obj_unit,
        forced: if variant.force_alpha {
            forced_candidates(sc, geo)
        } else {
            vec![false; n]
        },
        sensing_rates: variant.sensing_rates,
    }
}

/// The variables of one slot of P2, which [`push_slot`] allocates as one
/// contiguous range `start..end` of the problem's variables.
#[derive(Debug, Clone)]
pub struct SlotVars {
    pub start: usize,
    pub end: usize,
    pub w: Vec<HermVar>,
    /// Per candidate: (target, α index, W̃_{k,e} per user).
    pub cand: Vec<(usize, usize, Vec<HermVar>)>,
    /// ω_n G_e[n] per candidate (the C4 coefficients in the slot's unit).
    pub g: Vec<CMat>,
    pub mu: Vec<usize>,
    pub phi: Vec<usize>,
    pub r: Vec<usize>,
}

/// Slot n's part of P2: its variables, its share of the objective (mean
/// transmit power, the C11b penalty) and every constraint that involves only
/// this slot: W ⪰ 0, C1, the big-M C12–C15, C3, C5, and C2a/C2b with the
/// per-slot log of C2c where the slot carries rate rows. The constraints
/// that couple slots (C2c's averages, C4, C6) are left to the caller.
pub fn push_slot(
    p: &mut ConicProblem,
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    fr: &P2Frame,
    slot: usize,
) -> SlotVars {
    let (k, m, n) = (sc.k(), sc.m(), fr.n);
    let start = p.n_vars;
    // W[n] = ω_n W'[n]: the solver's variables are in units of ω_n.
    let omega = fr.units[slot];
    let c = |x: &CMat| x * Complex64::new(omega, 0.0);
    let real = fr.basis.is_some();
    let w: Vec<HermVar> = (0..k).map(|_| p.add_matrix(m, real)).collect();
    for wk in &w {
        p.add_cost(&wk.trace(), omega / (n as f64 * fr.obj_unit));
        p.push(psd_w_block(*wk));
    }
    p.push(c1_block(&w, fr.p_max, omega));
    let mut cands = Vec::new();
    let mut gs = Vec::new();
    for (ci, ((e, _), g)) in geo.candidates[slot].iter().zip(&fr.g[slot]).enumerate() {
        let rd = &fr.r_d / Complex64::new(omega, 0.0);
        let alpha = p.add_vars(1);
        if fr.forced[slot] {
            // Presolve: α = 1 (see forced_candidates), so W̃ = W and
            // C12–C15 and the binary penalty drop out.
            p.push(alpha_fixed_block(alpha));
            p.push(c3_block(&w, alpha, &rd, fr.c3 / omega));
            cands.push((*e, alpha, w.clone()));
        } else {
            let at = point.alpha[slot][ci];
            p.add_cost(&Affine::var(alpha, 1.0), fr.tau * (1.0 - 2.0 * at));
            p.push(alpha_box_block(alpha));
            let wt: Vec<HermVar> = (0..k).map(|_| p.add_matrix(m, real)).collect();
            for (wk, wtk) in w.iter().zip(&wt) {
                for b in big_m_blocks(*wk, *wtk, alpha, fr.p_max / omega) {
                    p.push(b);
                }
            }
            p.push(c3_block(&wt, alpha, &rd, fr.c3 / omega));
            cands.push((*e, alpha, wt));
        }
        gs.push(c(g));
    }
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
    // `sensing_rates` keeps them (solve_p2 does so when the rates cannot
    // be met without the sensing slots').
    let rate_rows = fr.sensing_rates || geo.candidates[slot].is_empty();
    for kk in (0..k).filter(|_| rate_rows) {
        let mu = p.add_vars(1);
        let phi = p.add_vars(1);
        let r = p.add_vars(1);
        let hb = c(&fr.hbar[slot][kk]);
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
    SlotVars {
        start,
        end: p.n_vars,
        w,
        cand: cands,
        g: gs,
        mu: mus,
        phi: phis,
        r: rs,
    }
}

/// User k's C2c right-hand side in nats per slot: R_min·scale with the
/// safety margin (see [`c2c_sum_block`]).
pub fn c2c_target(sc: &Scenario, k: usize, rate_scale: f64) -> f64 {
    sc.users[k].min_rate_bps_hz * rate_scale * (1.0 + RATE_MARGIN) + 1e-7
}

/// The sensing rows that couple slots: C4 per target over its candidates,
/// and C6 where a target has more candidates than N_s^max.
pub fn push_sensing_rows(p: &mut ConicProblem, sc: &Scenario, slots: &[&SlotVars]) {
    for (e, t) in sc.targets.iter().enumerate() {
        let mut terms: Vec<(HermVar, &CMat)> = Vec::new();
        let mut alphas = Vec::new();
        for sv in slots {
            for ((ce, alpha, wt), g) in sv.cand.iter().zip(&sv.g) {
                if *ce == e {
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
}

impl Layout {
    /// The layout of slots allocated by [`push_slot`], in slot order.
    pub fn of_slots(slots: Vec<SlotVars>, units: &[f64], basis: Option<CMat>) -> Layout {
        let mut lay = Layout {
            basis,
            w: vec![],
            unit: units.to_vec(),
            cand: vec![],
            mu: vec![],
            phi: vec![],
            r: vec![],
            slots: vec![],
        };
        for sv in slots {
            lay.w.push(sv.w);
            lay.cand.push(sv.cand);
            lay.mu.push(sv.mu);
            lay.phi.push(sv.phi);
            lay.r.push(sv.r);
            lay.slots.push((sv.start, sv.end));
        }
        lay
    }
}

/// [`build_p2`] with every user's rate target multiplied by `rate_scale`.
pub fn build_p2_scaled(
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    tau: Option<f64>,
    rate_scale: f64,
    variant: P2Variant,
) -> (ConicProblem, Layout) {
    let fr = p2_frame(sc, geo, tau, variant);
    let mut p = ConicProblem::new();
    let slots: Vec<SlotVars> = (0..fr.n)
        .map(|slot| push_slot(&mut p, sc, geo, point, &fr, slot))
        .collect();
    for kk in 0..sc.k() {
        let r: Vec<usize> = slots
            .iter()
            .filter_map(|sv| sv.r.get(kk).copied())
            .collect();
        p.push(c2c_sum_block(&r, fr.n, c2c_target(sc, kk, rate_scale)));
    }
    push_sensing_rows(&mut p, sc, &slots.iter().collect::<Vec<_>>());
    (p, Layout::of_slots(slots, &fr.units, fr.basis.clone()))
}

/// α = 1 (a candidate the presolve fixed).
pub fn alpha_fixed_block(alpha: usize) -> Block {
    zero_block(vec![Affine::var(alpha, 1.0).plus_const(-1.0)])
}

/// The presolve's α = 1: when target e's candidate slots are exactly as
/// many as the fewest hover slots that can reach its threshold (the
/// heuristic's count at the best per-slot SNR C3 allows, hovering above it),
/// and none of them can sense another target, C4 needs every one of them:
/// α = 1 there. (Measured on scale-n300: with α free, the penalty −τΣα
/// dominates the objective and Clarabel's relative gap stalls at ~2e-6.)
pub fn forced_candidates(sc: &Scenario, geo: &Geometry) -> Vec<bool> {
    let need: Vec<Option<usize>> = (0..sc.e())
        .map(|e| {
            crate::optimize::heuristic::hover_slots(sc, e)
                .ok()
                .map(|h| h.0)
        })
        .collect();
    let count: Vec<usize> = (0..sc.e())
        .map(|e| {
            geo.candidates
                .iter()
                .filter(|c| c.iter().any(|(ce, _)| *ce == e))
                .count()
        })
        .collect();
    geo.candidates
        .iter()
        .map(|c| c.len() == 1 && need[c[0].0] == Some(count[c[0].0]))
        .collect()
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

/// One SCA round's solution in the joint layout, however it was solved.
struct RoundSolution {
    x: Vec<f64>,
    lay: Layout,
    n_psd: usize,
    iterations: u32,
    solver_seconds: f64,
}

/// Which form of P2 is built (see [`solve_p2`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct P2Variant {
    /// Keep the rate rows of the sensing-candidate slots.
    pub sensing_rates: bool,
    /// Fix α = 1 where [`forced_candidates`] says C4 needs every candidate.
    pub force_alpha: bool,
}

/// Solves P2 for the trajectory of `init`, starting the SCA from its beams
/// and schedule. Measured fallbacks, each reported in the result's notes:
/// if Clarabel cannot bring the default form to Solved, the form with the
/// presolve's α = 1 (it solves scale-n300-like instances where the binary
/// penalty dominates the objective, and fails on others); if either is
/// infeasible without the sensing slots' rate rows, the form with them.
pub fn solve_p2(sc: &Scenario, init: &Decision, opts: &P2Options) -> Result<P2Result> {
    let variants = [(false, false), (false, true), (true, false), (true, true)].map(
        |(sensing_rates, force_alpha)| P2Variant {
            sensing_rates,
            force_alpha,
        },
    );
    let mut failures: Vec<String> = Vec::new();
    let mut infeasible_exact: Option<Error> = None;
    let mut last_err: Option<Error> = None;
    for v in variants {
        // The exact rate rows only matter when the conservative form was
        // infeasible; skip them after a mere solver failure of both
        // conservative forms only if nothing was infeasible.
        if v.sensing_rates
            && !failures.iter().any(|f| f.contains("infeasible"))
            && last_err.is_some()
            && !matches!(last_err, Some(Error::Infeasible(_)))
        {
            continue;
        }
        match solve_p2_with(sc, init, opts, v) {
            Ok(mut r) => {
                r.notes.extend(failures);
                return Ok(r);
            }
            Err(e) => {
                let label = match (v.sensing_rates, v.force_alpha) {
                    (false, false) => "P2",
                    (false, true) => "P2 with the presolve's α = 1",
                    (true, false) => "P2 with the sensing slots' rate rows",
                    (true, true) => "P2 with the sensing slots' rate rows and α = 1",
                };
                let kind = if matches!(e, Error::Infeasible(_)) {
                    "infeasible"
                } else {
                    "failed"
                };
                failures.push(format!("{label} {kind}: {e}"));
                if v.sensing_rates && matches!(e, Error::Infeasible(_)) {
                    infeasible_exact.get_or_insert(e);
                } else {
                    last_err = Some(e);
                }
            }
        }
    }
    match (infeasible_exact, last_err) {
        (Some(e @ Error::Infeasible(_)), _) => Err(e),
        (_, Some(Error::Solver(_))) | (_, None) => Err(Error::Solver(failures.join("; then "))),
        (_, Some(e)) => Err(e),
    }
}

/// [`solve_p2`] with or without the rate rows of the sensing-candidate slots.
pub fn solve_p2_with(
    sc: &Scenario,
    init: &Decision,
    opts: &P2Options,
    variant: P2Variant,
) -> Result<P2Result> {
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
    let decompose = opts.method.decomposes(n, sc.k());
    // Where the decomposition starts each round: the last covariances (the
    // initial beams w wᴴ in round 1) and the last round's prices.
    let mut slot_start = SlotWarmStart {
        covariances: init
            .beams
            .iter()
            .map(|bs| bs.iter().map(|w| w * w.adjoint()).collect())
            .collect(),
        lambda: None,
    };
    for round in 0..opts.max_rounds {
        let tr = Instant::now();
        let what = format!("P2 round {}", round + 1);
        let solved = if decompose {
            solve_round_by_slots(
                sc,
                &geo,
                &point,
                opts.tau,
                opts.rate_scale,
                variant,
                &opts.settings,
                &SlotOptions::default(),
                &slot_start,
            )
            .map(|r| {
                // Progress (info: shown by default): a decomposed round of a
                // long mission takes tens of seconds.
                tracing::info!(
                    "P2 SCA round {} by slot decomposition: {} master/pricing iterations, gap {}, {:.1} s",
                    round + 1,
                    r.iterations,
                    r.rel_gap.map_or("unknown".into(), |g| format!("{g:.1e}")),
                    tr.elapsed().as_secs_f64()
                );
                notes.extend(r.notes.iter().map(|m| format!("{what}: {m}")));
                slot_start.lambda = Some(r.lambda.clone());
                RoundSolution {
                    x: r.x,
                    lay: r.lay,
                    n_psd: r.n_psd_cones,
                    iterations: r.solver_iterations,
                    solver_seconds: r.solver_seconds,
                }
            })
        } else {
            let (prob, lay) = build_p2_scaled(sc, &geo, &point, opts.tau, opts.rate_scale, variant);
            prob.solve(&what, &opts.settings).map(|sol| {
                notes.extend(
                    sol.attempts
                        .iter()
                        .map(|a| format!("{a}; solved with the next settings")),
                );
                RoundSolution {
                    x: sol.x,
                    lay,
                    n_psd: prob.n_psd_cones(),
                    iterations: sol.iterations,
                    solver_seconds: sol.seconds + sol.failed_seconds,
                }
            })
        };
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
        let lay = sol.lay;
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
            solver_seconds: sol.solver_seconds,
        });
        // Next SCA point: (μ, φ̄) recomputed from this solution's W (so that
        // μφ̄ = Tr(W_k H̄_k) holds exactly and the bound of C2a is tight there),
        // α of this solution.
        let covs = covariances_of(&lay, x);
        point = sca_point_from_covariances(&geo, &covs, &lay, x);
        slot_start.covariances = covs;
        let binary = point
            .alpha
            .iter()
            .flatten()
            .all(|a| *a < 1e-4 || *a > 1.0 - 1e-4);
        let n_psd = sol.n_psd;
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
    // C11: a fractional α left after the last round would silently drop (or
    // keep) a sensing slot whose W̃ the SDP only partly paid for.
    let fractional: Vec<String> = lay
        .cand
        .iter()
        .enumerate()
        .flat_map(|(slot, cs)| {
            cs.iter()
                .map(|c| (c.0, alpha_value(c.1, &x)))
                .filter(|(_, a)| *a >= 1e-4 && *a <= 1.0 - 1e-4)
                .map(move |(e, a)| {
                    format!("slot {} target {} α = {a:.4}", slot + 1, sc.targets[e].name)
                })
        })
        .collect();
    if !fractional.is_empty() {
        return Err(Error::Solver(format!(
            "P2: sensing indicators not binary after {} SCA round(s) ({}); the SCA start point's schedule αᵗ decides which slots the penalty drives to 1",
            rounds.len(),
            fractional.join(", ")
        )));
    }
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

    #[test]
    fn centro_hermitian_basis_is_unitary_and_makes_steering_products_real() {
        // For M = 2 … 7 and a ULA phase step x = 2π·0.5·cos θ with cos θ = 0.3:
        // QᴴQ = I, and Qᴴ a aᴴ Q is real while a aᴴ itself is not.
        for m in 2..8 {
            let q = centro_hermitian_basis(m);
            assert!(
                (q.adjoint() * &q - CMat::identity(m, m)).norm() < 1e-12,
                "M = {m}"
            );
            let a = crate::model::channel::steering_vector_cos(0.3, m, 0.5);
            let aa = &a * a.adjoint();
            assert!(aa.iter().any(|v| v.im.abs() > 0.1));
            let (t, real) = to_real_basis(&q, &aa);
            assert!(real, "M = {m}");
            assert!((&q * t * q.adjoint() - aa).norm() < 1e-12, "M = {m}");
        }
        // A matrix that is not centro-Hermitian stays complex: no basis then.
        let mut g = CMat::zeros(2, 2);
        g[(0, 1)] = Complex64::new(0.0, 1.0);
        g[(1, 0)] = Complex64::new(0.0, -1.0);
        g[(0, 0)] = Complex64::new(1.0, 0.0);
        assert!(!to_real_basis(&centro_hermitian_basis(2), &g).1);
    }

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

    /// Trace of a complex matrix (real part).
    fn tr(w: &CMat) -> f64 {
        (0..w.nrows()).map(|i| w[(i, i)].re).sum()
    }

    #[test]
    fn two_orthogonal_users_decouple_into_single_user_answers() {
        // Half-wavelength ULA: a_m = exp(jπ m cosθ), m = 0..M−1, so
        // a₁ᴴa₂ = Σ_m exp(jπ m (c₂ − c₁)) = 0 iff M(c₂ − c₁)/2 is a non-zero
        // integer (mod M): with M = 6, c₂ − c₁ = −1/3 works. Hover at (0, 0),
        // H = 40: user 1 straight below (c₁ = 1, d₁ = 40 m), user 2 at
        // r = H·√(1/c₂² − 1) = 40·√(9/4 − 1) = 20√5 = 44.72 m (c₂ = 2/3, d₂ = 60 m).
        // With h₁ ⟂ h₂, W_k = P_k h_k h_kᴴ/‖h_k‖² causes no interference, and
        // interference only lowers an SINR, so each user needs exactly its
        // single-user power (2^R − 1)σ²/‖h_k‖² per slot (R = 1, σ² = 1e-14 W):
        // ‖h₁‖² = M β₀²/d₁² = 6e-6/1600 = 3.75e-9  → P₁ = 2.6667e-6 W,
        // ‖h₂‖² = 6e-6/3600 = 1.6667e-9            → P₂ = 6.0e-6 W.
        let r2 = 20.0 * 5f64.sqrt();
        let sc = scenario(&[([0.0, 0.0], 1.0), ([r2, 0.0], 1.0)], false, 4);
        let q = [0.0, 0.0];
        let h1 = user_channel(q, [0.0, 0.0], 40.0, 6, 0.5, sc.beta0());
        let h2 = user_channel(q, [r2, 0.0], 40.0, 6, 0.5, sc.beta0());
        let overlap = h1.dotc(&h2).norm() / (h1.norm() * h2.norm());
        assert!(overlap <= 1e-9, "channels not orthogonal: {overlap}");
        assert!((h1.norm_squared() - 3.75e-9).abs() <= 1e-9 * 3.75e-9);
        let d = hover_decision(&sc, q, 4);
        let r = solve_p2(&sc, &d, &P2Options::default()).unwrap();
        let want = [1e-14 * 1600.0 / 6e-6, 1e-14 * 3600.0 / 6e-6];
        for (n, ws) in r.covariances.iter().enumerate() {
            for (k, w) in ws.iter().enumerate() {
                let p = tr(w);
                assert!(
                    (p - want[k]).abs() <= 1e-4 * want[k],
                    "slot {n}, user {k}: {p} vs {want:?}"
                );
            }
        }
        // The extracted beams keep the users apart as well: each user's rate
        // in every slot is R = 1 (SINR 1) with its own power.
        for (n, bs) in r.decision.beams.iter().enumerate() {
            for (k, h) in [&h1, &h2].into_iter().enumerate() {
                let g = sinr(h, bs, k, None, 1e-14);
                assert!(g >= 1.0 - 1e-4, "slot {n}, user {k}: SINR {g}");
                let p = bs[k].norm_squared();
                assert!(
                    (p - want[k]).abs() <= 1e-4 * want[k],
                    "slot {n}, user {k}: {p}"
                );
            }
        }
    }

    #[test]
    fn sensing_slot_meets_c3_and_c4() {
        // One slot hovering straight above target t1 (150, 150), sensing it
        // (α starts at 1, as the heuristic's hover slot), one user 30 m away
        // (R = 1). R_d = (P_d/M) a₀a₀ᴴ, P_d = 1 W, M = 6.
        // C3: min Tr(W) over ‖W − R_d‖_F ≤ 0.1·P_d, W ⪰ 0 is W = 0.9·R_d (R_d is
        // rank one, so any component off a₀ must be ⪰ 0 and only adds trace):
        // Tr = 0.9 W, ‖W − R_d‖_F = 0.1 W (C3 binds).
        // The user comes for free: |a₀ᴴa_u|² = (sin(0.6π)/sin(0.1π))² = 9.47 at
        // cos θ = 0.8, so its SNR from 0.9·R_d is 4e-10·0.15·9.47/1e-14 = 5.7e4 ≫ 1.
        // C4: SNR = 0.9·ϑβ₀² P_d M/(16π H⁴ σ_e²) = 0.9·4.66274 = 4.196 ≥ 1 (0 dB).
        // Expected: α = 1, Σ_k Tr W_k = 0.9 W (1e-4 relative),
        // ‖Σ_k W_k − R_d‖_F ≤ 0.1·P_d (1e-6 relative) and SNR ≥ 1, for the SDP's W
        // and for the extracted beams plus the sensing beam alike.
        let mut sc = scenario(&[([180.0, 150.0], 1.0)], true, 1);
        sc.targets.truncate(1);
        let q = sc.targets[0].position;
        let mut d = hover_decision(&sc, q, 1);
        d.sensing = vec![Some(0)];
        let r = solve_p2(&sc, &d, &P2Options::default()).unwrap();
        assert_eq!(r.decision.sensing, vec![Some(0)]);
        let m = sc.m();
        let r_d = desired_covariance(m, 0.5, sc.p_d_w());
        let bound = 0.1 * sc.p_d_w() * (1.0 + 1e-6);
        let th = 1.0;
        let snr = |cov: &CMat| {
            crate::model::sensing::sensing_snr(
                q,
                q,
                40.0,
                m,
                0.5,
                1.0,
                sc.beta0(),
                sc.sensing_noise_w(),
                cov,
            )
        };
        let sdp: CMat = r.covariances[0]
            .iter()
            .fold(CMat::zeros(m, m), |acc, w| acc + w);
        let mut beams: CMat = r.decision.beams[0]
            .iter()
            .fold(CMat::zeros(m, m), |acc, w| acc + w * w.adjoint());
        if let Some(s) = &r.decision.sensing_beams[0] {
            beams += s * s.adjoint();
        }
        assert!((tr(&sdp) - 0.9).abs() <= 1e-4 * 0.9, "Tr ΣW = {}", tr(&sdp));
        for (what, cov) in [("SDP", &sdp), ("extracted", &beams)] {
            let dev = crate::model::sensing::frobenius(&(cov - &r_d));
            assert!(dev <= bound, "{what}: ‖ΣW − R_d‖_F = {dev} > {bound}");
            let g = snr(cov);
            assert!(g >= th * (1.0 - 1e-6), "{what}: SNR {g} < {th}");
        }
        assert!(r.randomised_slots.is_empty(), "{:?}", r.randomised_slots);
    }

    #[test]
    fn fractional_alpha_is_an_error_not_a_dropped_target() {
        // Two hover slots above t1 (one is enough: no presolve α = 1), and
        // the SCA starts from αᵗ = 0 (no sensing in the start point). C4
        // (SNR ≥ 1) then only needs Σα ≥ 1/(4.66274·1.1) = 0.195 (W̃ ⪯ W near
        // 1.1·α R_d), and the penalty τ(1 − 2αᵗ)α is positive for αᵗ < ½, so
        // every round keeps α at a fractional floor: P2 must say so, not
        // return a schedule without the target (α < ½ rounds to "not
        // sensed", breaking C4).
        let mut sc = scenario(&[([180.0, 150.0], 1.0)], true, 2);
        sc.targets.truncate(1);
        let d = hover_decision(&sc, sc.targets[0].position, 2);
        match solve_p2(&sc, &d, &P2Options::default()) {
            Err(Error::Solver(msg)) => {
                assert!(msg.contains("not binary"), "{msg}");
                assert!(msg.contains("target t1"), "{msg}");
            }
            other => panic!("expected a non-binary α error, got {other:?}"),
        }
    }

    #[test]
    fn single_needed_candidate_is_forced_to_sense() {
        // One hover slot above t1, which needs one (hover_slots = 1): the
        // presolve fixes α = 1 even though the SCA starts from αᵗ = 0, so
        // the slot senses t1 and C4 holds (SNR ≥ 1 = 0 dB).
        let mut sc = scenario(&[([180.0, 150.0], 1.0)], true, 1);
        sc.targets.truncate(1);
        let d = hover_decision(&sc, sc.targets[0].position, 1);
        let geo = geometry(&sc, &d.positions, &d.velocities);
        assert_eq!(forced_candidates(&sc, &geo), vec![true]);
        let r = solve_p2(&sc, &d, &P2Options::default()).unwrap();
        assert_eq!(r.decision.sensing, vec![Some(0)]);
        let (_, ev) = crate::decision::finish_plan(&sc, "test", &r.decision).unwrap();
        // A hover "trajectory" is no mission (start and end are elsewhere);
        // every other constraint holds.
        let other: Vec<_> = ev
            .violations
            .iter()
            .filter(|v| {
                !matches!(
                    v.constraint,
                    crate::evaluate::Constraint::Start | crate::evaluate::Constraint::End
                )
            })
            .collect();
        assert!(other.is_empty(), "{other:?}");
    }

    #[test]
    fn unreachable_rate_is_infeasible_naming_the_user() {
        // u2 asks for 40 bps/Hz. Even all of P_max = 10 W on u2 alone, 30 m
        // from the hover point (d = 50 m, ‖h‖² = 6e-6/2500 = 2.4e-9), gives
        // log2(1 + 10·2.4e-9/1e-14) = log2(2.4e6 + 1) = 21.19 bps/Hz < 40:
        // Error::Infeasible naming u2 (and not u1, whose 1 bps/Hz is reachable).
        let sc = scenario(&[([-30.0, 0.0], 1.0), ([30.0, 0.0], 40.0)], false, 3);
        let d = hover_decision(&sc, [0.0, 0.0], 3);
        match solve_p2(&sc, &d, &P2Options::default()) {
            Err(Error::Infeasible(msg)) => {
                assert!(msg.contains("user u2"), "{msg}");
                assert!(!msg.contains("u1"), "{msg}");
                assert!(msg.contains("21.19"), "{msg}");
            }
            other => panic!("expected Error::Infeasible, got {other:?}"),
        }
    }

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

    use clarabel::solver::SupportedConeT;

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
}
