//! One SCA round of P2 (Section III-A) solved by decomposition over the
//! time slots (Dantzig–Wolfe), for long missions where the joint SDP is too
//! large for Clarabel (scale-n300: ~1280 PSD cones of 16×16, 10–60 s per
//! interior-point iteration).
//!
//! Structure used: in one SCA round P2 is convex, and its slots couple only
//! through C2c's K average-rate rows, C4's E accumulated-SNR rows and C6's
//! E slot counts. C4 and C6 involve only the slots that may sense (the
//! presolve's candidates), so those slots — the *core* — stay together in a
//! small master problem; every other slot is a communication-only slot that
//! touches the rest of the problem through its K per-slot rates r_k\[n\] alone.
//!
//! - **Master** (restricted): the core slots' full P2 blocks, plus for each
//!   communication slot n a convex combination Σ_j θ_{n,j} = 1 of known
//!   solutions ("columns") of its slot problem, and the K rate rows
//!   Σ_core r + Σ_{n,j} θ_{n,j} r^{(n,j)} + σ_k ≥ N R_k (σ_k ≥ 0 an elastic
//!   slack at a large cost, so the master is feasible from the first column).
//!   Its duals λ_k on the rate rows price a nat of user k's rate.
//! - **Pricing**: for each communication slot, independently (in parallel),
//!   min cost_n(x) − Σ_k λ_k r_k\[n\] over that slot's P2 blocks — a small SDP
//!   with K PSD cones. Its optimum minus the best known column's value is the
//!   slot's reduced cost rc_n ≤ 0; a column with rc_n < 0 is added. First
//!   cheaply ([`crate::optimize::p2::comm`]: the best column's covariances
//!   rescaled per user, no conic solve, and a closed-form lower bound on
//!   the pricing optimum); Clarabel prices only when the cheap columns
//!   gain less than the tolerance, and only the slots whose cheap bound
//!   leaves most of the gap ([`slots_to_price`]).
//! - **Bounds**: the master's objective is an upper bound on the round's
//!   optimum (its solution is feasible: a convex combination of feasible
//!   points of a convex set), master + Σ_n (a lower bound on slot n's
//!   pricing optimum − its best column) a lower bound (Lagrangian duality);
//!   stop when they are within `rel_gap` of the whole objective.
//! - **Split core**: in P2's default form the core slots carry no rate
//!   rows, so they share no row with the communication slots: their SDP
//!   is solved once per round and the master is a linear program.
//!
//! The round's solution is written back in the joint problem's layout
//! ([`Layout`]), so the SCA update, the rank-one extraction and every report
//! are the same as for the joint solve.

use std::time::Instant;

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::{Error, Result, SolverFailure};
use crate::model::CMat;
use crate::observe::{checkpoint, Event, Observer};
use crate::optimize::conic::{nonneg_block, zero_block, Affine, ConicProblem, HermVar};
use crate::optimize::p2::blocks::{aux_scales, c2c_sum_block};
use crate::optimize::p2::comm::{pricing_lower_bound, scaled_column};
use crate::optimize::p2::geometry::Geometry;
use crate::optimize::p2::layout::{
    c2c_target, push_sensing_rows, push_slot, push_slot_for, Layout, P2Frame, RoundData, SlotUsers,
    SlotVars,
};
use crate::optimize::p2::options::ExactPricing;
use crate::optimize::p2::point::ScaPoint;

/// Options of the slot decomposition.
#[derive(Debug, Clone)]
pub struct SlotOptions {
    /// Largest number of master/pricing iterations per SCA round.
    pub max_iterations: usize,
    /// Stop when (upper − lower bound) ≤ this × the whole objective: the
    /// transmit part (the C11b penalty, a constant at binary α, left out)
    /// plus `constant_w`.
    pub rel_gap: f64,
    /// The objective's part that P2 does not change (the propulsion power
    /// of the fixed trajectory), W; 0 measures the gap against the transmit
    /// part alone.
    pub constant_w: f64,
    /// When Clarabel prices the slots (see [`ExactPricing`]).
    pub exact_pricing: ExactPricing,
}

impl Default for SlotOptions {
    fn default() -> Self {
        SlotOptions {
            max_iterations: 100,
            rel_gap: 1e-7,
            constant_w: 0.0,
            exact_pricing: ExactPricing::default(),
        }
    }
}

pub use crate::optimize::p2::comm::Column;

/// Where a round starts: every slot's covariances W_k\[n\] (the previous
/// round's solution, or the initial plan's beams), and the previous prices.
#[derive(Debug, Clone)]
pub struct SlotWarmStart {
    /// W_k\[n\] per slot and user, W.
    pub covariances: Vec<Vec<CMat>>,
    /// The previous round's rate prices λ_k (None in round 1).
    pub lambda: Option<Vec<f64>>,
}

/// One SCA round solved by decomposition.
#[derive(Debug, Clone)]
pub struct SlotRound {
    /// The solution in the joint problem's layout.
    pub x: Vec<f64>,
    /// The joint problem's layout.
    pub lay: Layout,
    /// PSD cones of the joint problem (for reports).
    pub n_psd_cones: usize,
    /// The last master's rate prices λ_k.
    pub lambda: Vec<f64>,
    /// Master/pricing iterations.
    pub iterations: usize,
    /// Clarabel iterations over all master and pricing solves.
    pub solver_iterations: u32,
    /// Wall time spent in Clarabel (s): the master solves, plus each
    /// parallel pricing batch's wall time, capped by its summed solve times
    /// (the batch is Clarabel but for ~1 % assembly; summing the threads'
    /// times would count the parallel pricing twice on two cores).
    pub solver_seconds: f64,
    /// (upper − lower bound)/(the whole objective) at the end: with exact
    /// pricing or with the cheap bound ([`ExactPricing::ForRatesOnly`]);
    /// a slot whose exact pricing failed keeps its cheap bound. (Always
    /// Some; the Option is [`Event::SlotIteration`]'s.)
    pub rel_gap: Option<f64>,
    /// Pricing failures and an iteration limit, for the result's notes.
    pub notes: Vec<String>,
}

/// (core, communication): the slots that may sense (they carry C4/C6
/// terms and stay in the master) and every other slot.
pub fn split_slots(geo: &Geometry) -> (Vec<usize>, Vec<usize>) {
    (0..geo.hbar.len()).partition(|&s| !geo.candidates[s].is_empty())
}

/// A slot's share of the objective, Σ_k ω_n Tr(W'_k)/(N·unit), read from
/// `x` (the slot's variables at `sv`'s indices).
pub fn slot_cost(sv: &SlotVars, fr: &P2Frame, slot: usize, x: &[f64]) -> f64 {
    sv.w.iter().map(|w| w.trace().eval(x)).sum::<f64>() * fr.units[slot]
        / (fr.n as f64 * fr.obj_unit)
}

/// Pricing: min cost_n − Σ_k λ_k r_k\[n\] over slot n's P2 blocks (objective
/// multiplied by N for Clarabel, which sees O(1) numbers then).
pub fn price_slot(rd: &RoundData, slot: usize, lambda: &[f64]) -> Result<Priced> {
    let fr = rd.frame;
    let mut p = ConicProblem::new();
    let sv = push_slot(&mut p, rd.sc, rd.geo, rd.point, fr, slot);
    for (&r, l) in sv.r.iter().zip(lambda) {
        p.q[r] -= l;
    }
    for q in p.q.iter_mut() {
        *q *= fr.n as f64;
    }
    let sol = p.solve(&format!("P2 slot {} pricing", slot + 1), rd.settings)?;
    let col = Column {
        cost: slot_cost(&sv, fr, slot, &sol.x),
        r: sv.r.iter().map(|&i| sol.x[i]).collect(),
        x: sol.x,
    };
    Ok((col, sol.iterations, sol.seconds + sol.failed_seconds))
}

/// A column of slot n from given covariances W_k\[n\] (the previous round's
/// solution, or the initial plan's beams w wᴴ): W as given, the auxiliaries
/// at this round's SCA point — computed from that W — where C2a holds with
/// equality and r = ln(1 + μ), so the column satisfies the round's rows.
pub fn column_of_covariances(
    sv: &SlotVars,
    fr: &P2Frame,
    point: &ScaPoint,
    slot: usize,
    covs: &[CMat],
) -> Column {
    let mut x = vec![0.0; sv.end - sv.start];
    let omega = Complex64::new(fr.units[slot], 0.0);
    let local = |i: usize| i - sv.start;
    for (w, c) in sv.w.iter().zip(covs) {
        let shifted = HermVar {
            start: w.start - sv.start,
            ..*w
        };
        let c = match &fr.basis {
            Some(q) => q.adjoint() * c * q,
            None => c.clone(),
        };
        shifted.set(&mut x, &(c / omega));
    }
    let mut r = Vec::with_capacity(sv.r.len());
    for k in 0..sv.r.len() {
        let (mu, phi) = (point.mu[slot][k], point.phi[slot][k]);
        let (t, s) = aux_scales(mu, phi);
        x[local(sv.mu[k])] = mu / t;
        x[local(sv.phi[k])] = phi / s;
        // A hair below ln(1 + μ), so the exponential cone holds strictly.
        let rk = mu.max(0.0).ln_1p() * (1.0 - 1e-9);
        x[local(sv.r[k])] = rk;
        r.push(rk);
    }
    let cost = covs.iter().map(|c| c.trace().re).sum::<f64>() / (fr.n as f64 * fr.obj_unit);
    Column { x, cost, r }
}

/// The scale of the rate prices: the largest, over communication slots and
/// users, of the marginal power of a nat alone on the channel at the SCA
/// point, (1 + μᵗ)/ḡ in objective units (ḡ = ‖h‖²/σ²; from P = (e^r − 1)/ḡ).
pub fn price_scale(geo: &Geometry, point: &ScaPoint, fr: &P2Frame, comm: &[usize]) -> f64 {
    comm.iter()
        .flat_map(|&slot| {
            geo.hbar[slot]
                .iter()
                .zip(&point.mu[slot])
                .map(|(hb, mu)| (1.0 + mu.max(0.0)) / hb.trace().re.max(1e-300))
        })
        .fold(0.0f64, f64::max)
        / (fr.n as f64 * fr.obj_unit)
}

/// How many times the elastic slack's price is raised (×4 each) before a
/// master that still needs it is declared infeasible.
const MAX_ESCALATIONS: usize = 10;

/// A pricing result: the column, Clarabel's iterations and solve time.
type Priced = (Column, u32, f64);

/// The restricted master's solution.
struct Master {
    x: Vec<f64>,
    core: Vec<SlotVars>,
    theta: Vec<Vec<usize>>,
    lambda: Vec<f64>,
    slack: Vec<f64>,
    /// The transmit part of the objective (no C11b penalty, no slack).
    transmit: f64,
    iterations: u32,
    seconds: f64,
}

/// Solves the restricted master over the given columns: the core slots'
/// full blocks (with C4/C6 if `sensing_rows`), each communication slot's
/// convex combination of columns, and C2c's rate rows with the elastic
/// slack at price `penalty`.
fn solve_master(
    rd: &RoundData,
    core: &[usize],
    sensing_rows: bool,
    columns: &[Vec<Column>],
    penalty: f64,
) -> Result<Master> {
    let (sc, fr) = (rd.sc, rd.frame);
    let mut p = ConicProblem::new();
    let core_vars: Vec<SlotVars> = core
        .iter()
        .map(|&slot| push_slot(&mut p, sc, rd.geo, rd.point, fr, slot))
        .collect();
    let theta = push_convex_combinations(&mut p, columns);
    let k = sc.k();
    let slack0 = p.add_vars(k);
    p.add_cost(
        &Affine {
            terms: (0..k).map(|i| (slack0 + i, 1.0)).collect(),
            constant: 0.0,
        },
        penalty,
    );
    p.push(nonneg_block(
        (0..k).map(|i| Affine::var(slack0 + i, 1.0)).collect(),
    ));
    let mut rows = Vec::with_capacity(k);
    for kk in 0..k {
        let r: Vec<usize> = core_vars
            .iter()
            .filter_map(|sv| sv.r.get(kk).copied())
            .collect();
        let mut block = c2c_sum_block(&r, fr.n, c2c_target(sc, kk, rd.rate_scale));
        let mut e = std::mem::take(&mut block.slacks[0]).plus_var(slack0 + kk, 1.0);
        for (cols, ids) in columns.iter().zip(&theta) {
            for (c, &t) in cols.iter().zip(ids) {
                e = e.plus_var(t, c.r[kk]);
            }
        }
        block.slacks[0] = e;
        rows.push(p.n_rows());
        p.push(block);
    }
    if sensing_rows {
        push_sensing_rows(&mut p, sc, &core_vars.iter().collect::<Vec<_>>());
    }
    let sol = p.solve("P2 master", rd.settings)?;
    let transmit = core
        .iter()
        .zip(&core_vars)
        .map(|(&slot, sv)| slot_cost(sv, fr, slot, &sol.x))
        .sum::<f64>()
        + columns
            .iter()
            .zip(&theta)
            .flat_map(|(cols, ids)| cols.iter().zip(ids).map(|(c, &t)| c.cost * sol.x[t]))
            .sum::<f64>();
    Ok(Master {
        transmit,
        lambda: rows.iter().map(|&r| sol.z[r].max(0.0)).collect(),
        slack: (0..k).map(|i| sol.x[slack0 + i].max(0.0)).collect(),
        iterations: sol.iterations,
        seconds: sol.seconds + sol.failed_seconds,
        core: core_vars,
        theta,
        x: sol.x,
    })
}

/// The core slots' part of the round solved on its own (their blocks and
/// C4/C6): valid when they carry no rate rows (P2's default form), since
/// then they share no row with the communication slots and the master
/// splits into this SDP, solved once per round, and a linear program over
/// the columns. None when there is no core slot and no target.
///
/// Without rate rows the users' covariances enter only through their sum,
/// so the SDP is built with one aggregated W per slot
/// ([`SlotUsers::Aggregate`]: K times fewer PSD cones) and its solution
/// is written in the per-user
/// layout with W_1 = W, W̃_1 = W̃ and the other users' covariances zero.
fn solve_core(rd: &RoundData, core: &[usize]) -> Result<CoreSolution> {
    if core.is_empty() && rd.sc.e() == 0 {
        return Ok(None);
    }
    let (sc, fr) = (rd.sc, rd.frame);
    let mut p = ConicProblem::new();
    let agg: Vec<SlotVars> = core
        .iter()
        .map(|&slot| push_slot_for(&mut p, sc, rd.geo, rd.point, fr, slot, SlotUsers::Aggregate))
        .collect();
    push_sensing_rows(&mut p, sc, &agg.iter().collect::<Vec<_>>());
    let sol = p.solve("P2 sensing slots", rd.settings)?;
    let transmit = core
        .iter()
        .zip(&agg)
        .map(|(&slot, sv)| slot_cost(sv, fr, slot, &sol.x))
        .sum();
    let mut full = ConicProblem::new();
    let vars: Vec<SlotVars> = core
        .iter()
        .map(|&slot| push_slot(&mut full, sc, rd.geo, rd.point, fr, slot))
        .collect();
    let mut x = vec![0.0; full.n_vars];
    for (a, v) in agg.iter().zip(&vars) {
        expand_aggregate(a, &sol.x, v, &mut x);
    }
    Ok(Some((vars, x, transmit)))
}

/// Writes an aggregated slot's solution (`agg`'s variables in `from`) into
/// the per-user layout `full` in `to`: user 1's W and W̃ carry the
/// aggregate, α as solved, every other variable stays as it is in `to`.
pub fn expand_aggregate(agg: &SlotVars, from: &[f64], full: &SlotVars, to: &mut [f64]) {
    let copy = |a: &HermVar, f: &HermVar, to: &mut [f64]| {
        let len = HermVar::len(a.m, a.real);
        to[f.start..f.start + len].copy_from_slice(&from[a.start..a.start + len]);
    };
    if let (Some(a), Some(f)) = (agg.w.first(), full.w.first()) {
        copy(a, f, to);
    }
    for ((_, aa, awt), (_, fa, fwt)) in agg.cand.iter().zip(&full.cand) {
        to[*fa] = from[*aa];
        if let (Some(a), Some(f)) = (awt.first(), fwt.first()) {
            copy(a, f, to);
        }
    }
}

/// Per communication slot, the weights θ_{n,j} ≥ 0 with Σ_j θ_{n,j} = 1 of
/// its columns, each costing its column's share of the objective.
fn push_convex_combinations(p: &mut ConicProblem, columns: &[Vec<Column>]) -> Vec<Vec<usize>> {
    let mut theta = Vec::with_capacity(columns.len());
    for cols in columns {
        let ids: Vec<usize> = cols
            .iter()
            .map(|c| {
                let t = p.add_vars(1);
                p.add_cost(&Affine::var(t, 1.0), c.cost);
                t
            })
            .collect();
        p.push(nonneg_block(
            ids.iter().map(|&t| Affine::var(t, 1.0)).collect(),
        ));
        let mut sum = Affine::constant(-1.0);
        for &t in &ids {
            sum = sum.plus_var(t, 1.0);
        }
        p.push(zero_block(vec![sum]));
        theta.push(ids);
    }
    theta
}

/// What a round's master and pricing solves add up to.
#[derive(Debug, Default)]
struct Tally {
    notes: Vec<String>,
    solver_iterations: u32,
    solver_seconds: f64,
}

/// Prices every communication slot at `lambda`, in parallel; the wall
/// time of the batch, capped by its summed solve times (see
/// [`SlotRound::solver_seconds`]).
fn price_all(rd: &RoundData, comm: &[usize], lambda: &[f64]) -> (Vec<Result<Priced>>, f64) {
    let t = Instant::now();
    let res: Vec<_> = comm
        .par_iter()
        .map(|&slot| price_slot(rd, slot, lambda))
        .collect();
    let summed: f64 = res.iter().flatten().map(|r| r.2).sum();
    let wall = t.elapsed().as_secs_f64().min(summed);
    (res, wall)
}

/// Each communication slot's best column value at `lambda`.
fn best_values(columns: &[Vec<Column>], lambda: &[f64]) -> Vec<f64> {
    columns
        .iter()
        .map(|cols| {
            cols.iter()
                .map(|c| c.value(lambda))
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Cheap pricing at `lambda` (see [`crate::optimize::p2::comm`]), in
/// parallel: adds each slot's scaled column where it beats the slot's best
/// value `best`. Returns Σ rc of the added columns (≤ 0) and per slot the
/// bound gap best_n − lower bound_n ≥ 0 (their sum bounds the round's gap).
fn price_cheap(
    rd: &RoundData,
    all: &[SlotVars],
    comm: &[usize],
    columns: &mut [Vec<Column>],
    best: &[f64],
    lambda: &[f64],
) -> (f64, Vec<f64>) {
    let fr = rd.frame;
    let found: Vec<(Option<Column>, f64)> = comm
        .par_iter()
        .zip(columns.par_iter())
        .zip(best.par_iter())
        .map(|((&slot, cols), &b)| {
            let base = cols
                .iter()
                .min_by(|x, y| x.value(lambda).total_cmp(&y.value(lambda)));
            let col = base.and_then(|c| scaled_column(&all[slot], fr, rd.point, slot, c, lambda));
            let gap = (b - pricing_lower_bound(fr, rd.point, slot, lambda)).max(0.0);
            (col, gap)
        })
        .collect();
    let mut gain = 0.0;
    let mut gaps = Vec::with_capacity(found.len());
    for ((col, g), (cols, b)) in found.into_iter().zip(columns.iter_mut().zip(best)) {
        gaps.push(g);
        if let Some(c) = col {
            gain += (c.value(lambda) - b).min(0.0);
            cols.push(c);
        }
    }
    (gain, gaps)
}

/// The communication slots (indices into `comm`) to price exactly: those
/// with the largest cheap bound gaps, until the others' gaps sum to at
/// most `keep` (their cheap bounds then stand in the round's bound).
pub fn slots_to_price(gaps: &[f64], keep: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..gaps.len()).collect();
    order.sort_by(|&a, &b| gaps[b].total_cmp(&gaps[a]));
    let mut rest: f64 = gaps.iter().sum();
    let mut picked = Vec::new();
    for i in order {
        if rest <= keep {
            break;
        }
        rest -= gaps[i];
        picked.push(i);
    }
    picked
}

/// Exact (Clarabel) pricing of the slots `picked` (indices into `comm`):
/// adds their columns that beat `best` and returns the round's gap bound
/// with the exact values there and the cheap bounds `gaps` elsewhere (a
/// slot whose pricing failed keeps its cheap bound, still valid; the
/// failure is noted).
#[allow(clippy::too_many_arguments)]
fn price_exact(
    rd: &RoundData,
    comm: &[usize],
    picked: &[usize],
    columns: &mut [Vec<Column>],
    best: &[f64],
    gaps: &[f64],
    lambda: &[f64],
    tally: &mut Tally,
) -> f64 {
    let slots: Vec<usize> = picked.iter().map(|&i| comm[i]).collect();
    let (priced, wall) = price_all(rd, &slots, lambda);
    tally.solver_seconds += wall;
    let mut gap: f64 = gaps.iter().sum();
    for (&i, res) in picked.iter().zip(priced) {
        match res {
            Ok((c, it, _)) => {
                tally.solver_iterations += it;
                let rc = (c.value(lambda) - best[i]).min(0.0);
                gap += -rc - gaps[i];
                if rc < 0.0 {
                    columns[i].push(c);
                }
            }
            Err(e) => {
                tally
                    .notes
                    .push(format!("{e}; slot skipped in this pricing"));
            }
        }
    }
    gap.max(0.0)
}

/// The core slots' solution when the master is split (see [`solve_core`]).
type CoreSolution = Option<(Vec<SlotVars>, Vec<f64>, f64)>;

/// One restricted master: the LP over the columns plus the core solved
/// once (`split`), or the core and the columns together.
fn master_of(
    rd: &RoundData,
    core: &[usize],
    split: &Option<CoreSolution>,
    columns: &[Vec<Column>],
    penalty: f64,
) -> Result<Master> {
    match split {
        Some(core_sol) => {
            let mut m = solve_master(rd, &[], false, columns, penalty)?;
            if let Some((_, _, transmit)) = core_sol {
                m.transmit += transmit;
            }
            Ok(m)
        }
        None => solve_master(rd, core, true, columns, penalty),
    }
}

/// The decomposition's working set: the slots' variables in the joint
/// layout, the core and communication slots, and the core solved once.
struct Split<'a> {
    all: &'a [SlotVars],
    core: &'a [usize],
    comm: &'a [usize],
    core_sol: Option<CoreSolution>,
}

/// The rate slack a master may leave per user, nats over the mission:
/// [`SLACK_SHARE`] of its C2c row's right-hand side, a hundredth of the
/// row's safety margin (the columns' rates carry a 1e-9 relative haircut,
/// so a master on the previous round's solution leans on ~1e-9 of the
/// row; counting that as a shortfall sent every round to exact pricing).
fn slack_tolerances(rd: &RoundData) -> Vec<f64> {
    (0..rd.sc.k())
        .map(|kk| {
            SLACK_SHARE
                * rd.frame.n as f64
                * c2c_target(rd.sc, kk, rd.rate_scale)
                * std::f64::consts::LN_2
        })
        .collect()
}

/// See [`slack_tolerances`]: 1e-7, against C2c's margin of 1e-5.
pub const SLACK_SHARE: f64 = 1e-7;

/// The master/pricing iterations of one round until the bounds meet (or
/// the limit): the last master, the iterations run and the last gap.
/// Each iteration prices cheaply ([`price_cheap`]) and stops if the
/// cheap bound already closes the gap; Clarabel prices the slots only as
/// `opts.exact_pricing` says ([`ExactPricing`]).
fn iterate(
    rd: &RoundData,
    sp: &Split,
    columns: &mut [Vec<Column>],
    opts: &SlotOptions,
    tally: &mut Tally,
    observer: &dyn Observer,
) -> Result<(Master, usize, Option<f64>)> {
    // Elastic slack's price: ten times the largest marginal price of a nat
    // (see price_scale), raised fourfold after every master that still
    // leans on the slack (at most MAX_ESCALATIONS times).
    let mut penalty = 10.0 * price_scale(rd.geo, rd.point, rd.frame, sp.comm);
    let offset = opts.constant_w / rd.frame.obj_unit;
    let mut escalations = 0;
    let mut iterations = 0;
    let slack_tol = slack_tolerances(rd);
    let mut prev_slack_sum = f64::INFINITY;
    loop {
        checkpoint(observer)?;
        iterations += 1;
        let master = master_of(rd, sp.core, &sp.core_sol, columns, penalty)?;
        tally.solver_iterations += master.iterations;
        tally.solver_seconds += master.seconds;
        let lambda = &master.lambda;
        let best = best_values(columns, lambda);
        let (cheap_gain, gaps) = price_cheap(rd, sp.all, sp.comm, columns, &best, lambda);
        let bound_gap: f64 = gaps.iter().sum();
        let scale = (master.transmit + offset).abs().max(1e-12);
        let tol = opts.rel_gap * scale;
        let mut gap = Some(bound_gap / scale);
        let slack_used = master.slack.iter().zip(&slack_tol).any(|(s, t)| s > t);
        let slack_sum: f64 = master.slack.iter().sum();
        // The cheap columns have stopped gaining: by less than the
        // tolerance per iteration before an exact pricing, by less than a
        // hundredth of it where they are all there is (a cheap pass costs
        // ~1/100 of an exact one).
        let stall = match opts.exact_pricing {
            ExactPricing::UntilProven => tol,
            ExactPricing::ForRatesOnly => 1e-2 * tol,
        };
        let stalled = bound_gap > tol && cheap_gain > -stall;
        let exact = match opts.exact_pricing {
            ExactPricing::UntilProven => stalled,
            // While the rates are short: as soon as the cheap columns stop
            // closing the shortfall (it did not halve), before the rising
            // penalty drives the prices (and the columns) to extremes.
            ExactPricing::ForRatesOnly => {
                slack_used && (stalled || slack_sum > 0.5 * prev_slack_sum)
            }
        };
        prev_slack_sum = slack_sum;
        if exact {
            // Clarabel where the cheap bound leaves most of the gap.
            let picked = slots_to_price(&gaps, 0.25 * tol);
            let exact_gap = price_exact(rd, sp.comm, &picked, columns, &best, &gaps, lambda, tally);
            gap = Some(exact_gap.min(bound_gap) / scale);
        }
        observer.observe(&Event::SlotIteration {
            iteration: iterations,
            relative_gap: gap,
            rate_slack_nats: slack_sum,
        });
        let converged = gap.is_some_and(|g| g <= opts.rel_gap) || (stalled && !exact);
        if slack_used {
            // The columns cannot meet the rates at this price yet: raise it,
            // so the next pricing offers more rate (the prices fall back to
            // their true values once the slack is unused).
            if converged && escalations >= MAX_ESCALATIONS {
                return Err(Error::NotFound(format!(
                    "P2 (slot decomposition): the average rates cannot be met on this trajectory (rate shortfall {:?} nats over the mission at the largest price tried)",
                    master.slack
                )));
            }
            if escalations < MAX_ESCALATIONS {
                escalations += 1;
                penalty *= 4.0;
            }
        } else if converged {
            return Ok((master, iterations, gap));
        }
        if iterations >= opts.max_iterations {
            if slack_used {
                return Err(Error::Solver(SolverFailure::NoConvergence {
                    iterations,
                    shortfall_nats: master.slack,
                }));
            }
            tally.notes.push(format!(
                "P2 slot decomposition stopped at its limit of {iterations} iterations with relative gap {}; its feasible solution is used",
                gap.map_or("unknown".into(), |g| format!("{g:.2e}"))
            ));
            return Ok((master, iterations, gap));
        }
    }
}

/// The round's solution in the joint layout: the core slots from the
/// master (or the core solved once), every communication slot as its
/// convex combination of columns.
fn write_back(sp: &Split, columns: &[Vec<Column>], master: &Master, n_vars: usize) -> Vec<f64> {
    let mut x = vec![0.0; n_vars];
    let (core_vars, core_x) = match &sp.core_sol {
        Some(Some((vars, cx, _))) => (vars.as_slice(), cx.as_slice()),
        Some(None) => (&[][..], &[][..]),
        None => (master.core.as_slice(), master.x.as_slice()),
    };
    for (sv, &slot) in core_vars.iter().zip(sp.core) {
        let dst = sp.all[slot].start;
        x[dst..dst + (sv.end - sv.start)].copy_from_slice(&core_x[sv.start..sv.end]);
    }
    for ((cols, ids), &slot) in columns.iter().zip(&master.theta).zip(sp.comm) {
        let th: Vec<f64> = ids.iter().map(|&t| master.x[t].max(0.0)).collect();
        let total: f64 = th.iter().sum();
        let dst = sp.all[slot].start;
        for (c, t) in cols.iter().zip(&th) {
            let w = if total > 0.0 { t / total } else { 0.0 };
            for (xi, ci) in x[dst..dst + c.x.len()].iter_mut().zip(&c.x) {
                *xi += w * ci;
            }
        }
    }
    x
}

/// One SCA round of P2 by slot decomposition (see the module doc); the
/// observer is asked at every master iteration whether to stop.
pub fn solve_round_by_slots(
    rd: &RoundData,
    opts: &SlotOptions,
    start: &SlotWarmStart,
    observer: &dyn Observer,
) -> Result<SlotRound> {
    let fr = rd.frame;
    // The joint layout, for writing the solution back (and its size).
    let mut joint = ConicProblem::new();
    let all: Vec<SlotVars> = (0..fr.n)
        .map(|slot| push_slot(&mut joint, rd.sc, rd.geo, rd.point, fr, slot))
        .collect();
    let n_psd = joint.n_psd_cones();
    let n_vars = joint.n_vars;
    drop(joint);
    let (core, comm) = split_slots(rd.geo);
    let mut tally = Tally::default();
    let mut columns: Vec<Vec<Column>> = comm
        .iter()
        .map(|&slot| {
            vec![column_of_covariances(
                &all[slot],
                fr,
                rd.point,
                slot,
                &start.covariances[slot],
            )]
        })
        .collect();
    // The core apart when it carries no rate rows (see solve_core).
    let core_sol = if fr.sensing_rates {
        None
    } else {
        let t = Instant::now();
        let sol = solve_core(rd, &core)?;
        tally.solver_seconds += t.elapsed().as_secs_f64();
        Some(sol)
    };
    let sp = Split {
        all: &all,
        core: &core,
        comm: &comm,
        core_sol,
    };
    let (master, iterations, rel_gap) = iterate(rd, &sp, &mut columns, opts, &mut tally, observer)?;
    let x = write_back(&sp, &columns, &master, n_vars);
    Ok(SlotRound {
        x,
        lay: Layout::of_slots(all, &fr.units, fr.basis.clone()),
        n_psd_cones: n_psd,
        lambda: master.lambda,
        iterations,
        solver_iterations: tally.solver_iterations,
        solver_seconds: tally.solver_seconds,
        rel_gap,
        notes: tally.notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::Silent;
    use crate::optimize::conic::SolveSettings;
    use crate::optimize::heuristic::{heuristic_decision, Via};
    use crate::optimize::p2::geometry::geometry;
    use crate::optimize::p2::layout::{build_round, p2_frame, P2Variant};
    use crate::optimize::p2::point::sca_point_from_beams;
    use crate::optimize::p2::solution::transmit_power;
    use crate::scenario::Scenario;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn slots_to_price_takes_the_largest_gaps_first() {
        // Gaps (1, 5, 2, 0.5), sum 8.5, keep 1.6: take 5 (rest 3.5), then 2
        // (rest 1.5 ≤ 1.6): slots 1 and 2; keep 10: none; keep 0: all four.
        let gaps = [1.0, 5.0, 2.0, 0.5];
        assert_eq!(slots_to_price(&gaps, 1.6), vec![1, 2]);
        assert!(slots_to_price(&gaps, 10.0).is_empty());
        assert_eq!(slots_to_price(&gaps, 0.0).len(), 4);
    }

    #[test]
    fn column_value_is_cost_minus_priced_rates() {
        // cost 2, rates (1, 3) nats at prices (0.5, 0.25): 2 − 0.5 − 0.75 = 0.75.
        let c = Column {
            x: vec![],
            cost: 2.0,
            r: vec![1.0, 3.0],
        };
        assert!((c.value(&[0.5, 0.25]) - 0.75).abs() < 1e-15);
    }

    /// Runs `f` on paper-fig3's first P2 round around the heuristic plan
    /// (its data and the warm start of its beams).
    fn with_fig3_round<R>(f: impl FnOnce(&RoundData, &SlotWarmStart) -> R) -> R {
        let sc = fig3();
        let d = heuristic_decision(&sc, Via::Targets).expect("heuristic");
        let geo = geometry(&sc, &d.positions, &d.velocities);
        let point = sca_point_from_beams(&sc, &geo, &d.beams, &d.sensing);
        let settings = SolveSettings::default();
        let frame = p2_frame(&sc, &geo, None, P2Variant::default());
        let rd = RoundData {
            sc: &sc,
            geo: &geo,
            point: &point,
            frame: &frame,
            rate_scale: 1.0,
            settings: &settings,
        };
        let start = SlotWarmStart {
            covariances: d
                .beams
                .iter()
                .map(|bs| bs.iter().map(|w| w * w.adjoint()).collect())
                .collect(),
            lambda: None,
        };
        f(&rd, &start)
    }

    #[test]
    fn slack_tolerance_is_a_ten_millionth_of_the_rate_row() {
        // paper-fig3: N = 55, R_min = 1 bps/Hz for both users: the row's
        // right-hand side is 55·(1·(1 + 1e-5) + 1e-7)·ln 2 = 38.1233 nats,
        // its 1e-7 is 3.81233e-6 nats.
        with_fig3_round(|rd, _| {
            let t = slack_tolerances(rd);
            let want = 1e-7 * 55.0 * (1.0 + 1e-5 + 1e-7) * std::f64::consts::LN_2;
            assert_eq!(t.len(), 2);
            assert!(t.iter().all(|v| (v - want).abs() < 1e-15), "{t:?}");
            assert!((want - 3.81233e-6).abs() < 1e-10);
        });
    }

    #[test]
    fn rates_only_pricing_meets_the_rows_near_the_certified_optimum() {
        // The same round without exact pricing once the rates are met: the
        // rows hold and the transmit power is within 1 % of the certified
        // round's (P2's transmit part is ~1e-4 of the objective here).
        with_fig3_round(|rd, start| {
            let exact = solve_round_by_slots(rd, &SlotOptions::default(), start, &Silent)
                .expect("certified round");
            let opts = SlotOptions {
                exact_pricing: ExactPricing::ForRatesOnly,
                ..SlotOptions::default()
            };
            let cheap = solve_round_by_slots(rd, &opts, start, &Silent).expect("cheap round");
            let (a, b) = (
                transmit_power(&exact.lay, &exact.x),
                transmit_power(&cheap.lay, &cheap.x),
            );
            assert!(b >= a * (1.0 - 1e-6) && b <= 1.01 * a, "{a} W vs {b} W");
            let (prob, _) = build_round(rd);
            let (_, worst) = prob.check_linear_rows(&cheap.x);
            assert!(worst <= 1e-6, "worst linear-row violation {worst}");
        });
    }

    #[test]
    fn decomposed_round_matches_the_joint_sdp_on_paper_fig3() {
        // The same convex round solved both ways: the decomposition's
        // objective (mean transmit power) equals the joint SDP's within the
        // decomposition's gap, and its solution meets the joint rows.
        with_fig3_round(|rd, start| {
            let sc = rd.sc;
            let settings = SolveSettings::default();
            let (prob, lay) = build_round(rd);
            let joint = prob.solve("joint", &settings).expect("joint P2 round");
            let split = solve_round_by_slots(rd, &SlotOptions::default(), start, &Silent)
                .expect("decomposed P2 round");
            let (a, b) = (
                transmit_power(&lay, &joint.x),
                transmit_power(&split.lay, &split.x),
            );
            assert!(
                split.rel_gap.is_some_and(|g| g <= 1e-7),
                "{:?}",
                split.rel_gap
            );
            assert!((a - b).abs() <= 1e-5 * a, "joint {a} W vs decomposed {b} W");
            assert_eq!(split.lay.slots, lay.slots);
            // The decomposed solution meets the joint problem's linear rows
            // (C1, C2b, C2c's averages, C4, C5/C6) and has its objective.
            let (obj, worst) = prob.check_linear_rows(&split.x);
            assert!(worst <= 1e-6, "worst linear-row violation {worst}");
            assert!(
                (obj - joint.objective).abs() <= 1e-5 * joint.objective.abs(),
                "{obj} vs {}",
                joint.objective
            );
            // Every user's average rate row holds for the decomposed solution.
            for kk in 0..sc.k() {
                let total: f64 = split
                    .lay
                    .r
                    .iter()
                    .filter_map(|r| r.get(kk))
                    .map(|&i| split.x[i])
                    .sum();
                let need = sc.n_slots() as f64 * c2c_target(sc, kk, 1.0) * std::f64::consts::LN_2;
                assert!(total >= need * (1.0 - 1e-7), "user {kk}: {total} < {need}");
            }
        });
    }
}
