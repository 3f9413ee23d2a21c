//! The variable layout of P2 and its assembly: the frame every slot shares
//! (power units ω_n, the objective unit, τ, the basis), one slot's
//! variables and slot-local constraints ([`push_slot`]), the rows that
//! couple slots (C2c's averages, C4, C6), and the joint problem of one SCA
//! round ([`build_round`]).
//!
//! Presolve: α_{e,n} and the W̃_{k,e}\[n\] exist only where the fixed trajectory
//! hovers at rest within the hover radius of target e (C7, C10); everywhere
//! else α_{e,n} = 0 is fixed before the problem is built.

use num_complex::Complex64;

use crate::model::sensing::desired_covariance;
use crate::model::CMat;
use crate::optimize::conic::{Affine, ConicProblem, HermVar, SolveSettings};
use crate::optimize::p2::basis::{real_basis, BasisData};
use crate::optimize::p2::blocks::{
    alpha_box_block, alpha_fixed_block, alpha_sum_block, aux_bounds_block, aux_scales,
    big_m_blocks, c1_block, c2a_block, c2b_block, c2c_log_block, c2c_sum_block, c3_block, c4_block,
    psd_w_block,
};
use crate::optimize::p2::geometry::{forced_candidates, Geometry};
use crate::optimize::p2::point::ScaPoint;
use crate::scenario::Scenario;

/// Variable layout of one P2 instance.
#[derive(Debug, Clone)]
pub struct Layout {
    /// W'_k\[n\]; W_k\[n\] = ω_n W'_k\[n\].
    pub w: Vec<Vec<HermVar>>,
    /// ω_n, the power unit of slot n (W).
    pub unit: Vec<f64>,
    /// Per slot, per candidate: (target, α index, W̃_{k,e} per user).
    pub cand: Vec<Vec<(usize, usize, Vec<HermVar>)>>,
    /// μ'_k\[n\] (scaled SINR auxiliary of C2a), per slot and user with rate rows.
    pub mu: Vec<Vec<usize>>,
    /// φ'_k\[n\] (scaled interference-plus-noise auxiliary of C2a/C2b).
    pub phi: Vec<Vec<usize>>,
    /// r_k\[n\], the rate of C2c in nats.
    pub r: Vec<Vec<usize>>,
    /// Each slot's variables, `start..end` (see [`push_slot`]).
    pub slots: Vec<(usize, usize)>,
    /// Q if the variables are W' = Qᴴ W Q (see [`real_basis`]).
    pub basis: Option<CMat>,
}

/// Safety margins so that the extracted beams meet the exact constraints
/// although the solver meets them only to its tolerance.
const RATE_MARGIN: f64 = 1e-5;

/// Which form of P2 is built (see [`crate::optimize::p2::solve_p2`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct P2Variant {
    /// Keep the rate rows of the sensing-candidate slots.
    pub sensing_rates: bool,
    /// Fix α = 1 where [`forced_candidates`] says C4 needs every candidate.
    pub force_alpha: bool,
}

/// What every slot of one P2 build shares: the power units ω_n, the
/// objective unit, τ in objective units, the presolve's α = 1 and the form.
#[derive(Debug, Clone)]
pub struct P2Frame {
    /// Number of slots N.
    pub n: usize,
    /// P_max of C1 (W), shrunk by a safety margin.
    pub p_max: f64,
    /// R_d of C3 in the basis the problem is built in.
    pub r_d: CMat,
    /// C3's bound tol·P_d (W), shrunk by a safety margin.
    pub c3: f64,
    /// ω_n per slot (see [`power_unit`]), W.
    pub units: Vec<f64>,
    /// The objective's unit, the mean of the ω_n, W.
    pub obj_unit: f64,
    /// τ of C11b in objective units.
    pub tau: f64,
    /// Per slot: its one candidate is fixed to α = 1 (the presolve).
    pub forced: Vec<bool>,
    /// The sensing-candidate slots carry rate rows.
    pub sensing_rates: bool,
    /// Q of [`real_basis`] if P2 is built in that basis (W' = Qᴴ W Q real
    /// symmetric, M×M PSD cones instead of 2M×2M), else None.
    pub basis: Option<CMat>,
    /// H̄_k\[n\], G_e\[n\] and R_d in the basis the problem is built in.
    pub hbar: Vec<Vec<CMat>>,
    /// G_e\[n\] per slot and candidate.
    pub g: Vec<Vec<CMat>>,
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

/// The variables of one slot of P2, which [`push_slot`] allocates as one
/// contiguous range `start..end` of the problem's variables.
#[derive(Debug, Clone)]
pub struct SlotVars {
    /// First variable of the slot.
    pub start: usize,
    /// One past its last variable.
    pub end: usize,
    /// W'_k\[n\] per user.
    pub w: Vec<HermVar>,
    /// Per candidate: (target, α index, W̃_{k,e} per user).
    pub cand: Vec<(usize, usize, Vec<HermVar>)>,
    /// ω_n G_e\[n\] per candidate (the C4 coefficients in the slot's unit).
    pub g: Vec<CMat>,
    /// μ'_k per user with rate rows.
    pub mu: Vec<usize>,
    /// φ'_k per user with rate rows.
    pub phi: Vec<usize>,
    /// r_k per user with rate rows (nats).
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
    push_slot_for(p, sc, geo, point, fr, slot, SlotUsers::Each)
}

/// Whose covariances a slot of P2 carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlotUsers {
    /// One W_k per user, as P2 states it.
    Each,
    /// One W standing for Σ_k W_k: exact where the slot carries no rate
    /// rows, since then W_k enters only through Σ_k W_k (the objective, C1,
    /// C3, C4) and through C12–C15, which hold for the sums at binary α
    /// (W̃ = αW; W ⪯ P_max I follows from C1). Only for such slots.
    Aggregate,
}

/// [`push_slot`] with the slot's covariances per user or aggregated
/// ([`SlotUsers`]; an aggregated slot gets no rate rows).
pub fn push_slot_for(
    p: &mut ConicProblem,
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    fr: &P2Frame,
    slot: usize,
    users: SlotUsers,
) -> SlotVars {
    let (m, n) = (sc.m(), fr.n);
    let k = match users {
        SlotUsers::Each => sc.k(),
        SlotUsers::Aggregate => 1,
    };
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
    let rate_rows =
        users == SlotUsers::Each && (fr.sensing_rates || geo.candidates[slot].is_empty());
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

/// The data of one SCA round of P2: the instance, the SCA point, the frame
/// (the same in every round of a solve) and the rate scale.
#[derive(Debug, Clone, Copy)]
pub struct RoundData<'a> {
    /// The scenario.
    pub sc: &'a Scenario,
    /// The fixed trajectory's geometry.
    pub geo: &'a Geometry,
    /// The point C2a and C11b are linearised at.
    pub point: &'a ScaPoint,
    /// What every slot shares.
    pub frame: &'a P2Frame,
    /// Every user's rate target is multiplied by this.
    pub rate_scale: f64,
    /// Clarabel's settings.
    pub settings: &'a SolveSettings,
}

/// The joint problem of one SCA round: every slot's blocks, C2c's K average
/// rates, and the sensing rows C4/C6.
pub fn build_round(rd: &RoundData) -> (ConicProblem, Layout) {
    let (sc, fr) = (rd.sc, rd.frame);
    let mut p = ConicProblem::new();
    let slots: Vec<SlotVars> = (0..fr.n)
        .map(|slot| push_slot(&mut p, sc, rd.geo, rd.point, fr, slot))
        .collect();
    for kk in 0..sc.k() {
        let r: Vec<usize> = slots
            .iter()
            .filter_map(|sv| sv.r.get(kk).copied())
            .collect();
        p.push(c2c_sum_block(&r, fr.n, c2c_target(sc, kk, rd.rate_scale)));
    }
    push_sensing_rows(&mut p, sc, &slots.iter().collect::<Vec<_>>());
    (p, Layout::of_slots(slots, &fr.units, fr.basis.clone()))
}

/// P2 around the SCA point, with every user's rate target multiplied by
/// `rate_scale` (the frame built from `tau` and `variant`).
pub fn build_p2_scaled(
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    tau: Option<f64>,
    rate_scale: f64,
    variant: P2Variant,
) -> (ConicProblem, Layout) {
    let frame = p2_frame(sc, geo, tau, variant);
    build_round(&RoundData {
        sc,
        geo,
        point,
        frame: &frame,
        rate_scale,
        settings: &SolveSettings::default(),
    })
}

/// P2 around the SCA point, at the scenario's rates, in the default form.
pub fn build_p2(
    sc: &Scenario,
    geo: &Geometry,
    point: &ScaPoint,
    tau: Option<f64>,
) -> (ConicProblem, Layout) {
    build_p2_scaled(sc, geo, point, tau, 1.0, P2Variant::default())
}
