//! The SCA loop of P2 for one form (see [`crate::optimize::p2::forms`]):
//! each round solves the convex P2 around the previous round's point
//! (C2a and C11b linearised), jointly or by slot decomposition, until the
//! objective stops changing with a binary schedule; then the beams are
//! extracted from the last round's covariances.

use std::time::Instant;

use nalgebra::Vector2;

use crate::decision::Decision;
use crate::error::{Error, Result, SolverFailure};
use crate::model::power::propulsion_power;
use crate::observe::{checkpoint, Event, Observer};
use crate::optimize::p2::extract::extract_beams;
use crate::optimize::p2::geometry::{check_rates_reachable, geometry, Geometry};
use crate::optimize::p2::layout::{build_round, p2_frame, Layout, P2Frame, P2Variant, RoundData};
use crate::optimize::p2::options::P2Options;
use crate::optimize::p2::point::{sca_point_from_beams, ScaPoint};
use crate::optimize::p2::result::{P2Result, P2Round};
use crate::optimize::p2::slots::{solve_round_by_slots, SlotOptions, SlotWarmStart};
use crate::optimize::p2::solution::{
    covariances_of, fractional_alphas, is_binary, sca_point_from_covariances, sensing_of,
    transmit_power,
};
use crate::optimize::termination::Termination;
use crate::scenario::Scenario;

/// One SCA round's solution in the joint layout, however it was solved.
struct RoundSolution {
    x: Vec<f64>,
    lay: Layout,
    n_psd: usize,
    iterations: u32,
    solver_seconds: f64,
}

/// What stays fixed over the rounds of one solve.
struct Instance<'a> {
    sc: &'a Scenario,
    opts: &'a P2Options,
    geo: Geometry,
    frame: P2Frame,
    /// Mean propulsion power of the fixed trajectory (constant in P2), W.
    propulsion_w: f64,
    decompose: bool,
}

/// The SCA's state between rounds.
struct State {
    point: ScaPoint,
    rounds: Vec<P2Round>,
    last: Option<RoundSolution>,
    /// The previous round's transmit power (∞ before the first round), W.
    prev_tx: f64,
    notes: Vec<String>,
    /// Where the decomposition starts each round: the last covariances (the
    /// initial beams w wᴴ in round 1) and the last round's prices.
    slot_start: SlotWarmStart,
}

/// [`crate::optimize::p2::solve_p2`] in one form: with or without the rate
/// rows of the sensing-candidate slots, with or without the presolve's α = 1.
/// Asks `observer` at every round whether to stop, and reports each round
/// as [`Event::ScaRound`].
pub fn solve_p2_with(
    sc: &Scenario,
    init: &Decision,
    opts: &P2Options,
    variant: P2Variant,
    observer: &dyn Observer,
) -> Result<P2Result> {
    let t0 = Instant::now();
    let geo = geometry(sc, &init.positions, &init.velocities);
    check_rates_reachable(sc, &geo)?;
    let n = init.positions.len();
    let propulsion_w = init
        .velocities
        .iter()
        .map(|v| propulsion_power(&sc.uav.rotor, Vector2::from(*v).norm()))
        .sum::<f64>()
        / n as f64;
    let mut st = State {
        point: sca_point_from_beams(sc, &geo, &init.beams, &init.sensing),
        rounds: Vec::new(),
        last: None,
        prev_tx: f64::INFINITY,
        notes: Vec::new(),
        slot_start: SlotWarmStart {
            covariances: init
                .beams
                .iter()
                .map(|bs| bs.iter().map(|w| w * w.adjoint()).collect())
                .collect(),
            lambda: None,
        },
    };
    let inst = Instance {
        sc,
        opts,
        frame: p2_frame(sc, &geo, opts.tau, variant),
        geo,
        propulsion_w,
        decompose: opts.method.decomposes(n, sc.k()),
    };
    let termination = run_rounds(&inst, &mut st, observer)?;
    checkpoint(observer)?;
    finish(&inst, init, st, termination, t0)
}

/// The SCA rounds: why they stopped.
fn run_rounds(inst: &Instance, st: &mut State, observer: &dyn Observer) -> Result<Termination> {
    for round in 0..inst.opts.max_rounds {
        checkpoint(observer)?;
        let started = Instant::now();
        let sol = match solve_round(inst, st, round, observer) {
            Ok(sol) => sol,
            Err(Error::Solver(f)) if f.is_primal_infeasible() => {
                return Err(Error::NotFound(format!(
                    "P2 has no feasible beamformers on this trajectory ({f}): the rate and sensing requirements cannot be met together within P_max"
                )))
            }
            Err(Error::Cancelled) => return Err(Error::Cancelled),
            Err(e) if st.last.is_some() => {
                // A later SCA round failed: the previous round's solution
                // is feasible for the original problem (SCA keeps
                // feasibility); keep it and say so.
                st.notes.push(format!("{e}; kept round {round}'s solution"));
                return Ok(Termination::KeptPrevious {
                    failed_round: round + 1,
                });
            }
            Err(e) => return Err(e),
        };
        if record_round(inst, st, sol, started, observer) {
            return Ok(Termination::Converged);
        }
    }
    Ok(Termination::RoundLimit)
}

/// Solves SCA round `round` (from 0) around the current point.
fn solve_round(
    inst: &Instance,
    st: &mut State,
    round: usize,
    observer: &dyn Observer,
) -> Result<RoundSolution> {
    let what = format!("P2 round {}", round + 1);
    let rd = RoundData {
        sc: inst.sc,
        geo: &inst.geo,
        point: &st.point,
        frame: &inst.frame,
        rate_scale: inst.opts.rate_scale,
        settings: &inst.opts.settings,
    };
    if inst.decompose {
        // Each round to the SCA's own tolerance on the whole objective (a
        // round solved more finely than the loop's stop rule is wasted).
        let slot_opts = SlotOptions {
            constant_w: inst.propulsion_w,
            rel_gap: inst.opts.rel_tol,
            exact_pricing: inst.opts.exact_pricing,
            ..SlotOptions::default()
        };
        let r = solve_round_by_slots(&rd, &slot_opts, &st.slot_start, observer)?;
        st.notes
            .extend(r.notes.iter().map(|m| format!("{what}: {m}")));
        st.slot_start.lambda = Some(r.lambda.clone());
        Ok(RoundSolution {
            x: r.x,
            lay: r.lay,
            n_psd: r.n_psd_cones,
            iterations: r.solver_iterations,
            solver_seconds: r.solver_seconds,
        })
    } else {
        let (prob, lay) = build_round(&rd);
        let sol = prob.solve(&what, &inst.opts.settings)?;
        st.notes.extend(
            sol.attempts
                .iter()
                .map(|a| format!("{a}; solved with the next settings")),
        );
        Ok(RoundSolution {
            x: sol.x,
            lay,
            n_psd: prob.n_psd_cones(),
            iterations: sol.iterations,
            solver_seconds: sol.seconds + sol.failed_seconds,
        })
    }
}

/// Records a solved round, moves the SCA point to its solution and reports
/// it; whether the loop has converged (the objective changed by less
/// than the tolerances, with a binary α).
fn record_round(
    inst: &Instance,
    st: &mut State,
    sol: RoundSolution,
    started: Instant,
    observer: &dyn Observer,
) -> bool {
    let tx = transmit_power(&sol.lay, &sol.x);
    let objective_w = tx + inst.propulsion_w;
    let seconds = started.elapsed().as_secs_f64();
    st.rounds.push(P2Round {
        objective_w,
        seconds,
        solver_iterations: sol.iterations,
        solver_seconds: sol.solver_seconds,
    });
    // Next SCA point: (μ, φ̄) recomputed from this solution's W (so that
    // μφ̄ = Tr(W_k H̄_k) holds exactly and the bound of C2a is tight there),
    // α of this solution.
    let covs = covariances_of(&sol.lay, &sol.x);
    st.point = sca_point_from_covariances(&inst.geo, &covs, &sol.lay, &sol.x);
    st.slot_start.covariances = covs;
    let binary = is_binary(&st.point);
    // Converge on the whole objective (relative; the propulsion part is
    // constant in P2, so this is the transmit part's change against the
    // whole), or stop once a round gains less than `min_gain_w`.
    let change = (st.prev_tx - tx).abs();
    let scale = objective_w.abs().max(1e-300);
    let converged = change <= inst.opts.rel_tol * scale || change <= inst.opts.min_gain_w;
    st.prev_tx = tx;
    observer.observe(&Event::ScaRound {
        round: st.rounds.len(),
        objective_w,
        residual: change / scale,
        solver_iterations: sol.iterations,
        seconds,
    });
    st.last = Some(sol);
    converged && binary
}

/// The result of the last kept round: C11 checked (a fractional α is an
/// error, not a rounded schedule), beams extracted.
fn finish(
    inst: &Instance,
    init: &Decision,
    st: State,
    termination: Termination,
    t0: Instant,
) -> Result<P2Result> {
    let sc = inst.sc;
    let last = st
        .last
        .ok_or_else(|| Error::Internal("P2 ran no round".into()))?;
    let fractional = fractional_alphas(sc, &last.lay, &last.x);
    if !fractional.is_empty() {
        return Err(Error::Solver(SolverFailure::FractionalSchedule {
            rounds: st.rounds.len(),
            fractional,
        }));
    }
    let covariances = covariances_of(&last.lay, &last.x);
    let sensing = sensing_of(&last.lay, &last.x);
    let ex = extract_beams(sc, &inst.geo, &covariances, &sensing);
    let decision = Decision {
        positions: init.positions.clone(),
        velocities: init.velocities.clone(),
        sensing,
        beams: ex.beams,
        sensing_beams: ex.sensing_beams,
    };
    Ok(P2Result {
        decision,
        covariances,
        rounds: st.rounds,
        termination,
        rank_one_worst_ratio: ex.worst_ratio,
        raw_rank_one_worst_ratio: ex.raw_worst_ratio,
        randomised_slots: ex.randomised_slots,
        n_psd_cones: last.n_psd,
        seconds: t0.elapsed().as_secs_f64(),
        notes: st.notes,
    })
}
