//! Algorithm 1's alternation (Section III-C): P2 on the trajectory, then
//! rounds of P4 (from beams with [`RATE_ROOM`] more rate) and P2, each
//! result judged by the exact evaluator and taken only if it is feasible
//! and not worse. Algorithm 1 and baseline 1 (P4 on a fixed path) run it.

use std::time::Instant;

use crate::decision::{finish_plan, Decision};
use crate::error::Result;
use crate::observe::checkpoint;
use crate::observe::{Event, Observer, Phase, Recovery};
use crate::optimize::p2::{solve_p2, P2Options};
use crate::optimize::p4::{solve_p4, P4Options, P4Result, StepOutcome};
use crate::plan::{Iteration, SolveReport};
use crate::planner::common::{
    add_solver_seconds, finish_checked, p2_report, p2_solver_seconds, planning_p2_options,
    unless_cancelled,
};
use crate::scenario::Scenario;
use crate::scheme::Scheme;

/// Extra rate (relative) that P2 gives the users before P4, so that P4 has
/// room to move the trajectory (see [`alternating_optimisation`]).
pub const RATE_ROOM: f64 = 0.1;

/// Why the alternation stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlternationEnd {
    /// A round improved the objective by at most `solver.tolerance` relative.
    Converged,
    /// `solver.max_iterations` rounds were made.
    RoundLimit,
    /// A round's P4 found nothing better than the current plan.
    NoBetterTrajectory,
    /// The P2 after a P4 round failed; the plan is that round's P4 result.
    P2Failed,
}

/// The result of [`alternating_optimisation`].
#[derive(Debug, Clone)]
pub struct Alternation {
    /// The best decision found.
    pub decision: Decision,
    /// Every step's exact objective, non-increasing.
    pub iterations: Vec<Iteration>,
    /// Solver statuses and times, rank-one figures and notes.
    pub report: SolveReport,
    /// Why it stopped.
    pub end: AlternationEnd,
}

/// One alternating-optimisation run from an initial decision (Algorithm 1,
/// and baseline 1 with `p4.path` set): P2 on the trajectory, then rounds of
/// P4 (trust-region SCA with the options `p4`) and P2 until the objective
/// improves by less than `solver.tolerance` relative or
/// `solver.max_iterations` rounds. Every recorded objective is the exact
/// evaluator's, of a feasible plan, and the sequence is non-increasing: a
/// P2 or P4 result that is worse than the current plan is not taken.
/// Reports [`Event::AlternationRound`] per P2 and P4, and checks for
/// cancellation before every round.
pub fn alternating_optimisation(
    sc: &Scenario,
    init: &Decision,
    scheme: Scheme,
    p4: &P4Options,
    observer: &dyn Observer,
) -> Result<Alternation> {
    checkpoint(observer)?;
    observer.observe(&Event::PhaseStarted {
        scheme,
        phase: Phase::Alternation,
    });
    let mut run = Run::start(sc, init, scheme, observer)?;
    run.p2_round(init, 0)?;
    let tol = sc.solver.tolerance;
    let mut rounds = 0;
    let mut end = AlternationEnd::RoundLimit;
    for round in 1..=sc.solver.max_iterations.max(1) as usize {
        rounds = round;
        checkpoint(observer)?;
        let before = run.best_obj;
        if !run.p4_round(round, p4)? {
            end = AlternationEnd::NoBetterTrajectory;
            break;
        }
        let d = run.best.clone();
        if let Err(e) = run.p2_round(&d, round) {
            run.p2_failed(round, unless_cancelled(observer, e)?);
            end = AlternationEnd::P2Failed;
            break;
        }
        if before - run.best_obj <= tol * run.best_obj {
            end = AlternationEnd::Converged;
            break;
        }
    }
    Ok(run.finish(rounds, end))
}

/// The state of one alternation: the best plan so far and what was recorded.
struct Run<'a> {
    sc: &'a Scenario,
    scheme: Scheme,
    observer: &'a dyn Observer,
    t0: Instant,
    best: Decision,
    best_obj: f64,
    iterations: Vec<Iteration>,
    report: SolveReport,
}

impl<'a> Run<'a> {
    /// The initial point, its exact objective the first iteration.
    fn start(
        sc: &'a Scenario,
        init: &Decision,
        scheme: Scheme,
        observer: &'a dyn Observer,
    ) -> Result<Run<'a>> {
        let t0 = Instant::now();
        let (p0, _) = finish_checked(sc, scheme.name(), init)?;
        let best_obj = p0.average_power_w;
        let iterations = vec![Iteration {
            objective_w: best_obj,
            seconds: t0.elapsed().as_secs_f64(),
            step: Some("initial point".into()),
            accepted: Some(true),
        }];
        observer.observe(&Event::InitialPoint {
            scheme,
            objective_w: best_obj,
        });
        Ok(Run {
            sc,
            scheme,
            observer,
            t0,
            best: init.clone(),
            best_obj,
            iterations,
            report: SolveReport::default(),
        })
    }

    fn label(&self) -> &'static str {
        self.scheme.name()
    }

    fn elapsed(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// P2 (beamformers, sensing schedule) on `d`'s trajectory; its result
    /// becomes the best plan if it is feasible and not worse.
    fn p2_round(&mut self, d: &Decision, round: usize) -> Result<()> {
        let sc = self.sc;
        let base = planning_p2_options(sc);
        let p2_opts = P2Options {
            min_gain_w: base.rel_tol * self.best_obj,
            ..base
        };
        let r = solve_p2(sc, d, &p2_opts, self.observer)?;
        add_solver_seconds(&mut self.report, p2_solver_seconds(&r));
        let (plan, ev) = finish_plan(sc, self.label(), &r.decision)?;
        let ok = ev.feasible() && plan.average_power_w <= self.best_obj;
        self.iterations.push(Iteration {
            objective_w: if ok {
                plan.average_power_w
            } else {
                self.best_obj
            },
            seconds: self.elapsed(),
            step: Some(format!(
                "round {round}: P2 {}",
                if ok {
                    "accepted".to_string()
                } else if !ev.feasible() {
                    format!("rejected (infeasible: {})", plan.violations.join("; "))
                } else {
                    format!("rejected ({:.6} W is worse)", plan.average_power_w)
                }
            )),
            accepted: Some(ok),
        });
        self.report
            .solver_statuses
            .extend(r.rounds.iter().map(|_| "Solved".to_string()));
        if ok {
            self.best = r.decision.clone();
            self.best_obj = plan.average_power_w;
            let rep = p2_report(&r);
            self.report.rank_one_worst_ratio = rep.rank_one_worst_ratio;
            self.report.raw_rank_one_worst_ratio = rep.raw_rank_one_worst_ratio;
            self.report.randomised_slots = rep.randomised_slots;
        }
        self.observer.observe(&Event::AlternationRound {
            scheme: self.scheme,
            round,
            phase: Phase::P2,
            objective_w: self.best_obj,
            accepted: ok,
            candidate_w: plan.average_power_w,
            inner_steps: r.rounds.len(),
            inner_accepted: r.rounds.len(),
            seconds: r.seconds,
        });
        Ok(())
    }

    /// P4's starting point: P4 with fixed beams cannot lower any user's
    /// rate, and P2 leaves every rate exactly at its target, so the
    /// trajectory would be frozen. So P4 starts from beams that P2 made for
    /// [`RATE_ROOM`] more rate (transmit power is ~1e-4 of the objective
    /// here), if that P2 succeeds with a feasible plan; else from the best
    /// plan. A failure is noted in the report.
    fn roomy_start(&mut self, round: usize) -> Result<(Decision, f64)> {
        let sc = self.sc;
        let opts = P2Options {
            rate_scale: 1.0 + RATE_ROOM,
            // Only P4's starting point: one SCA round is enough.
            max_rounds: 1,
            ..planning_p2_options(sc)
        };
        let r = match solve_p2(sc, &self.best, &opts, self.observer) {
            Ok(r) => r,
            Err(e) => {
                let e = unless_cancelled(self.observer, e)?;
                self.report.notes.push(format!(
                    "round {round}: P2 with {:.0} % more rate for P4's start failed ({e}); P4 started from the current beams",
                    100.0 * RATE_ROOM
                ));
                return Ok((self.best.clone(), self.best_obj));
            }
        };
        add_solver_seconds(&mut self.report, p2_solver_seconds(&r));
        match finish_plan(sc, self.label(), &r.decision) {
            Ok((plan, ev)) if ev.feasible() => Ok((r.decision, plan.average_power_w)),
            _ => Ok((self.best.clone(), self.best_obj)),
        }
    }

    /// One round's P4 from [`Run::roomy_start`]; its result becomes the
    /// best plan if it beats it. Returns whether it did.
    fn p4_round(&mut self, round: usize, p4: &P4Options) -> Result<bool> {
        let (start, start_obj) = self.roomy_start(round)?;
        let t = Instant::now();
        let r4 = solve_p4(self.sc, &start, start_obj, p4, self.observer)?;
        let seconds = t.elapsed().as_secs_f64();
        add_solver_seconds(&mut self.report, r4.solver_seconds());
        self.record_p4_statuses(&r4);
        let accepted = r4.accepted_steps();
        let better = r4.objective_w < self.best_obj;
        self.iterations.push(Iteration {
            objective_w: if better {
                r4.objective_w
            } else {
                self.best_obj
            },
            seconds: self.elapsed(),
            step: Some(format!(
                "round {round}: P4, {accepted} of {} trust-region steps accepted, {}",
                r4.steps.len(),
                if better {
                    "accepted"
                } else {
                    "no better: rejected"
                }
            )),
            accepted: Some(better),
        });
        let (steps, objective) = (r4.steps.len(), r4.objective_w);
        if better {
            self.best = r4.decision;
            self.best_obj = r4.objective_w;
        }
        self.observer.observe(&Event::AlternationRound {
            scheme: self.scheme,
            round,
            phase: Phase::P4,
            objective_w: self.best_obj,
            accepted: better,
            candidate_w: objective,
            inner_steps: steps,
            inner_accepted: accepted,
            seconds,
        });
        Ok(better)
    }

    /// Each P4 step's solver status: the failure's text where the solve
    /// ended with a status other than Solved.
    fn record_p4_statuses(&mut self, r4: &P4Result) {
        for s in &r4.steps {
            self.report.solver_statuses.push(match &s.outcome {
                StepOutcome::SolverFailed { failure } => format!("solver: {failure}"),
                _ => "Solved".into(),
            });
        }
    }

    /// The P2 after round `round`'s P4 failed with `e`: the P4 plan is
    /// feasible and kept; a P2 that no solver setting brings to Solved ends
    /// the alternation (reported, not hidden).
    fn p2_failed(&mut self, round: usize, e: crate::error::Error) {
        self.observer.observe(&Event::Recovered {
            scheme: self.scheme,
            recovery: Recovery::KeptP4Plan { round },
            cause: Some(e.to_string()),
        });
        self.report.notes.push(format!(
            "round {round}: P2 failed ({e}); the plan is round {round}'s P4 result"
        ));
        self.iterations.push(Iteration {
            objective_w: self.best_obj,
            seconds: self.elapsed(),
            step: Some(format!("round {round}: P2 failed: {e}")),
            accepted: Some(false),
        });
    }

    fn finish(mut self, rounds: usize, end: AlternationEnd) -> Alternation {
        self.report.notes.push(format!(
            "{}: {rounds} AO round(s), {:.4} W, {:.1} s",
            self.label(),
            self.best_obj,
            self.elapsed()
        ));
        Alternation {
            decision: self.best,
            iterations: self.iterations,
            report: self.report,
            end,
        }
    }
}
