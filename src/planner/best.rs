//! `--scheme best` (issue 9): an outer search over what the paper's AO never
//! changes (target order, hover slot counts, hover timing), Algorithm 1 from
//! the chosen start, and the better of that and the proposed plan.

use std::time::Instant;

use itertools::Itertools;

use crate::decision::{finish_plan, Decision};
use crate::error::{Error, Result};
use crate::model::power::{min_power_speed, propulsion_power};
use crate::observe::checkpoint;
use crate::observe::{Event, InitialCandidate, InitialKind, Observer, Phase, Recovery};
use crate::optimize::arcs::lengthen;
use crate::optimize::geometry::vec2;
use crate::optimize::heuristic::{
    decision_of_trajectory, heuristic_trajectory, heuristic_trajectory_with, shortest_order,
    Choice, Trajectory, Via,
};
use crate::optimize::p4::P4Options;
use crate::plan::Plan;
use crate::planner::alternation::alternating_optimisation;
use crate::planner::baseline1::plan_baseline1;
use crate::planner::common::{finish_checked, unless_cancelled};
use crate::planner::initial::nearest_user_side;
use crate::planner::proposed::{not_above, plan_proposed};
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// Average propulsion power of a trajectory (W): the outer search's ranking
/// (the transmit part is ~1e-4 of the objective and is left to P2).
fn propulsion_of(sc: &Scenario, traj: &Trajectory) -> f64 {
    traj.velocities
        .iter()
        .map(|v| propulsion_power(&sc.uav.rotor, vec2(*v).norm()))
        .sum::<f64>()
        / traj.velocities.len().max(1) as f64
}

/// The target orders the search tries: every order for E ≤ 8 (in
/// lexicographic order), else the shortest one and its pairwise swaps.
fn target_orders(sc: &Scenario) -> Vec<Vec<usize>> {
    let e = sc.e();
    if e <= 8 {
        return (0..e).permutations(e).collect();
    }
    let base = shortest_order(
        sc.mission.start,
        sc.mission.end,
        &sc.targets.iter().map(|t| t.position).collect::<Vec<_>>(),
    );
    let mut v = vec![base.clone()];
    for i in 0..e {
        for j in i + 1..e {
            let mut o = base.clone();
            o.swap(i, j);
            v.push(o);
        }
    }
    v
}

/// The search's state: the best choice so far and its propulsion.
struct Search<'a> {
    sc: &'a Scenario,
    observer: &'a dyn Observer,
    best: Choice,
    best_w: f64,
}

impl Search<'_> {
    /// The propulsion of a choice's trajectory (None: it has none); a
    /// cancellation checkpoint per candidate.
    fn eval(&self, c: &Choice) -> Result<Option<f64>> {
        checkpoint(self.observer)?;
        Ok(heuristic_trajectory_with(self.sc, Via::Targets, c)
            .ok()
            .map(|t| propulsion_of(self.sc, &t)))
    }

    /// Every order of [`target_orders`]; the lowest propulsion is kept.
    fn orders(&mut self) -> Result<()> {
        let orders = target_orders(self.sc);
        let total = orders.len();
        // About twenty progress events, whatever the count (8! = 40320 orders).
        let stride = total.div_ceil(20).max(1);
        for (i, o) in orders.into_iter().enumerate() {
            if (i + 1) % stride == 0 || i + 1 == total {
                self.observer.observe(&Event::Progress {
                    scheme: Scheme::Best,
                    phase: Phase::Search,
                    done: i + 1,
                    total,
                });
            }
            let c = Choice {
                order: Some(o),
                ..Choice::default()
            };
            if let Some(w) = self.eval(&c)? {
                if w < self.best_w - 1e-9 {
                    self.best_w = w;
                    self.best = c;
                }
            }
        }
        Ok(())
    }

    /// One more hover slot per target while it lowers the propulsion.
    fn hover(&mut self) -> Result<()> {
        let e = self.sc.e();
        for t in 0..e {
            loop {
                let mut c = self.best.clone();
                c.extra_hover.resize(e, 0);
                c.extra_hover[t] += 1;
                match self.eval(&c)? {
                    Some(w) if w < self.best_w - 1e-9 => {
                        self.best_w = w;
                        self.best = c;
                    }
                    _ => break,
                }
            }
        }
        Ok(())
    }

    /// Moves one slot at a time between legs, the best move each time,
    /// while it lowers the propulsion (at most 200 moves).
    fn moves(&mut self) -> Result<()> {
        let legs = self.sc.e() + 1;
        for _ in 0..200 {
            let mut step: Option<(Choice, f64)> = None;
            for (from, to) in (0..legs).cartesian_product(0..legs) {
                if from == to {
                    continue;
                }
                let mut c = self.best.clone();
                c.moves.push((from, to));
                if let Some(w) = self.eval(&c)? {
                    if w < self.best_w - 1e-9 && step.as_ref().is_none_or(|s| w < s.1) {
                        step = Some((c, w));
                    }
                }
            }
            match step {
                Some((c, w)) => {
                    self.best = c;
                    self.best_w = w;
                }
                None => break,
            }
        }
        Ok(())
    }
}

/// The outer search of `--scheme best` over what the paper's AO never
/// changes: the target order (every order for E ≤ 8, else pairwise swaps of
/// the shortest one), then each target's hover slot count (one more at a
/// time, C6 permitting), then when each hover starts (moving one slot at a
/// time between legs), each step kept when it lowers the trajectory's
/// propulsion. Returns the best choice and its propulsion. Checks for
/// cancellation before every candidate.
pub fn search_choice(sc: &Scenario, observer: &dyn Observer) -> Result<(Choice, f64)> {
    let mut search = Search {
        sc,
        observer,
        best: Choice::default(),
        best_w: 0.0,
    };
    search.best_w = match search.eval(&Choice::default())? {
        Some(w) => w,
        // The default choice is the heuristic's: its own error says why.
        None => {
            return Err(heuristic_trajectory(sc, Via::Targets)
                .err()
                .unwrap_or_else(|| {
                    Error::Internal("heuristic trajectory without propulsion".into())
                }))
        }
    };
    search.orders()?;
    search.hover()?;
    search.moves()?;
    Ok((search.best, search.best_w))
}

/// `--scheme best`: the outer search (issue 9) picks the discrete choices,
/// Algorithm 1 runs from them (straight legs or arcs, the better), and the
/// result is compared with the proposed scheme's: the better plan is kept,
/// so best is never worse than proposed. Baseline 1 runs beside them (a
/// whole alternation: only here, where time is spent for quality), and
/// Algorithm 1 from its plan where that is lower ([`not_above`]), so best
/// is never worse than either baseline.
pub fn plan_best(sc: &Scenario, observer: &dyn Observer) -> Result<Plan> {
    let t0 = Instant::now();
    observer.observe(&Event::PhaseStarted {
        scheme: Scheme::Best,
        phase: Phase::Search,
    });
    let (choice, w) = search_choice(sc, observer)?;
    let seconds = t0.elapsed().as_secs_f64();
    let default_traj = heuristic_trajectory(sc, Via::Targets)?;
    let chosen_traj = heuristic_trajectory_with(sc, Via::Targets, &choice)?;
    let same = chosen_traj == default_traj;
    observer.observe(&Event::SearchChose {
        order: choice.order.clone(),
        extra_hover: choice.extra_hover.clone(),
        moves: choice.moves.len(),
        propulsion_w: w,
        seconds,
        same_as_heuristic: same,
    });
    // Algorithm 1 from the proposed initial point, from the searched one
    // (unless it is the same) and baseline 1, on both cores; the lowest
    // plan is kept (never above either baseline: proposed is not above
    // baseline 2, and Algorithm 1 runs from baseline 1's plan where that
    // is lower).
    let ((proposed, searched), b1) = rayon::join(
        || {
            rayon::join(
                || plan_proposed(sc, observer),
                || (!same).then(|| plan_searched(sc, chosen_traj, &choice, observer)),
            )
        },
        || plan_baseline1(sc, observer),
    );
    let b1 = match b1 {
        Err(e) => Err(unless_cancelled(observer, e)?),
        ok => ok,
    };
    // best's candidates: proposed, baseline 1, the searched start.
    let candidate = |index: usize, r: &Result<Plan>| {
        observer.observe(&Event::Candidate {
            index,
            total: if same { 2 } else { 3 },
            objective_w: r.as_ref().ok().map(|p| p.average_power_w),
        })
    };
    candidate(1, &proposed);
    candidate(2, &b1);
    if let Some(s) = &searched {
        candidate(3, s);
    }
    let proposed = match proposed {
        Err(e) => Err(unless_cancelled(observer, e)?),
        ok => ok,
    };
    let Some(searched) = searched else {
        let mut plan = not_above(sc, proposed, b1, Scheme::Baseline1, observer)?;
        plan.scheme = "best".into();
        plan.solve_seconds = t0.elapsed().as_secs_f64();
        return Ok(plan);
    };
    let proposed = not_above(sc, proposed, b1, Scheme::Baseline1, observer)?;
    let mut plan = match searched {
        Ok(p) if p.average_power_w <= proposed.average_power_w => p,
        Ok(_) => {
            observer.observe(&Event::Recovered {
                scheme: Scheme::Best,
                recovery: Recovery::ProposedPlan,
                cause: None,
            });
            proposed
        }
        Err(e) => {
            let e = unless_cancelled(observer, e)?;
            observer.observe(&Event::Recovered {
                scheme: Scheme::Best,
                recovery: Recovery::ProposedPlan,
                cause: Some(e.to_string()),
            });
            proposed
        }
    };
    plan.scheme = "best".into();
    plan.solve_seconds = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// Algorithm 1 from the searched trajectory (straight legs or arcs, the better).
fn plan_searched(
    sc: &Scenario,
    chosen: Trajectory,
    choice: &Choice,
    observer: &dyn Observer,
) -> Result<Plan> {
    let straight = decision_of_trajectory(sc, chosen)?;
    let (init, note) = better_of_straight_and_arcs(sc, straight, choice, observer)?;
    let run = alternating_optimisation(sc, &init, Scheme::Best, &P4Options::default(), observer)?;
    let (mut p, _) = finish_checked(sc, "best", &run.decision)?;
    let mut report = run.report;
    report.notes.insert(
        0,
        format!(
            "outer search: order {:?}, extra hover slots {:?}, slot moves between legs {:?}",
            choice.order, choice.extra_hover, choice.moves
        ),
    );
    report.notes.insert(1, note);
    p.iterations = run.iterations;
    p.report = Some(report);
    Ok(p)
}

/// The straight decision or its legs lengthened into arcs near the
/// power-minimising speed, whichever has the lower true objective (the
/// candidates reported as [`Event::InitialCandidates`], best first).
fn better_of_straight_and_arcs(
    sc: &Scenario,
    straight: Decision,
    choice: &Choice,
    observer: &dyn Observer,
) -> Result<(Decision, String)> {
    let (ps, _) = finish_checked(sc, "initial", &straight)?;
    let (v_star, _) = min_power_speed(&sc.uav.rotor, sc.uav.v_max_mps);
    let arc = heuristic_trajectory_with(sc, Via::Targets, choice)
        .ok()
        .map(|t| {
            lengthen(
                &t,
                v_star,
                sc.uav.a_max_mps2,
                sc.dt(),
                sc.mission.end,
                &nearest_user_side(sc),
            )
        })
        .and_then(|t| {
            let d = decision_of_trajectory(sc, t).ok()?;
            let (p, ev) = finish_plan(sc, "initial", &d).ok()?;
            ev.feasible().then_some((d, p.average_power_w))
        });
    let straight_c = InitialCandidate {
        kind: InitialKind::StraightViaTargets,
        objective_w: ps.average_power_w,
    };
    let arcs_c = |objective_w| InitialCandidate {
        kind: InitialKind::Arcs { speed_mps: v_star },
        objective_w,
    };
    let candidates = match &arc {
        Some((_, obj)) if *obj < ps.average_power_w => vec![arcs_c(*obj), straight_c],
        Some((_, obj)) => vec![straight_c, arcs_c(*obj)],
        None => vec![straight_c],
    };
    observer.observe(&Event::InitialCandidates {
        scheme: Scheme::Best,
        candidates,
    });
    match arc {
        Some((d, obj)) if obj < ps.average_power_w => Ok((
            d,
            format!("initial point: arcs near {v_star:.2} m/s ({obj:.4} W)"),
        )),
        _ => Ok((
            straight,
            format!("initial point: straight legs ({:.4} W)", ps.average_power_w),
        )),
    }
}
