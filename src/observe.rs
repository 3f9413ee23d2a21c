//! Progress and cancellation for long computations (the argmin style of
//! observers): an algorithm reports typed [`Event`]s to an [`Observer`] and
//! asks it, at every checkpoint (at least once per SCA round and per P4
//! step), whether to stop. Algorithms never print; the command line's
//! progress lines, the `-v` log and the service's job progress are observers.
//!
//! This module is at the bottom of the layer order (it uses only
//! [`crate::scheme`]), so every layer may report to it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use serde::Serialize;

use crate::scheme::Scheme;

/// The phase of a solve an [`Event`] belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The certified lower bound (`bound`).
    LowerBound,
    /// Building the initial point (heuristic trajectory, arcs, candidates).
    InitialPoint,
    /// The outer search of `best` (target order, hover counts, timing).
    Search,
    /// P2: beamformers and sensing schedule for a fixed trajectory.
    P2,
    /// P4: trajectory and velocity for fixed beams.
    P4,
    /// The alternation of Algorithm 1 (P2 ↔ P4).
    Alternation,
    /// Writing the plan: every figure recomputed by the evaluator.
    Assemble,
}

/// What a long computation reports. Every objective is the exact
/// evaluator's average power in W unless the field says otherwise.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// A phase began.
    PhaseStarted {
        /// The scheme being solved.
        scheme: Scheme,
        /// The phase.
        phase: Phase,
    },
    /// An initial point (or a candidate start) was evaluated.
    InitialPoint {
        /// The scheme being solved.
        scheme: Scheme,
        /// Its average power, W.
        objective_w: f64,
    },
    /// One SCA round of P2 (C2a–C2c linearised at the previous round's point).
    ScaRound {
        /// The round, from 1.
        round: usize,
        /// P2's objective after the round (relaxed SDP), W.
        objective_w: f64,
        /// Relative change of the objective against the previous round.
        residual: f64,
        /// Conic solver iterations in the round.
        solver_iterations: u32,
        /// Wall time of the round, s.
        seconds: f64,
    },
    /// One master/pricing iteration of P2's slot decomposition (the
    /// Dantzig–Wolfe solve of one SCA round of a long mission).
    SlotIteration {
        /// The iteration within the round, from 1.
        iteration: usize,
        /// (upper − lower bound)/upper of the round's transmit power, when
        /// every slot's pricing solve succeeded.
        relative_gap: Option<f64>,
        /// The elastic slack the master still needs on the rate rows (C2c),
        /// nats over the mission (0 once the columns meet every rate).
        rate_slack_nats: f64,
    },
    /// One trust-region step of P4.
    P4Step {
        /// The step, from 1.
        step: usize,
        /// The trust radius of the step, m.
        trust_radius_m: f64,
        /// The exact objective of the step's plan, when it could be evaluated.
        objective_w: Option<f64>,
        /// Whether the step was taken.
        accepted: bool,
    },
    /// One round of the alternation finished (P2 or P4 of Algorithm 1).
    AlternationRound {
        /// The scheme being solved.
        scheme: Scheme,
        /// The round, from 0 (the first P2 on the initial point).
        round: usize,
        /// P2 or P4.
        phase: Phase,
        /// The current best objective, W.
        objective_w: f64,
        /// Whether the round's result was taken.
        accepted: bool,
        /// The exact objective of the round's result, taken or not, W.
        candidate_w: f64,
        /// P2's SCA rounds, or P4's trust-region steps.
        inner_steps: usize,
        /// How many of P4's trust-region steps were accepted (P2: its SCA rounds).
        inner_accepted: usize,
        /// Wall time of the round's P2 or P4 solve, s.
        seconds: f64,
    },
    /// The initial points of Algorithm 1 (or of `best`'s searched start)
    /// were evaluated; they are listed best first, the first is taken.
    InitialCandidates {
        /// The scheme being solved.
        scheme: Scheme,
        /// Every feasible candidate with its exact objective, best first.
        candidates: Vec<InitialCandidate>,
    },
    /// A scheme's step failed or did not help, and the scheme went on
    /// without it (what it did instead is `recovery`).
    Recovered {
        /// The scheme being solved.
        scheme: Scheme,
        /// What the scheme did instead.
        recovery: Recovery,
        /// The failure's message, for display only (None: the step's
        /// result was feasible but worse).
        cause: Option<String>,
    },
    /// Baseline 1's fixed path is known.
    PathFixed {
        /// The scheme being solved.
        scheme: Scheme,
        /// Vertices of the polyline, start and end included.
        vertices: usize,
    },
    /// `best`'s outer search chose its discrete choices.
    SearchChose {
        /// The target order (None: the shortest path's).
        order: Option<Vec<usize>>,
        /// Hover slots per target above the fewest that meet C4.
        extra_hover: Vec<usize>,
        /// Slot moves between legs.
        moves: usize,
        /// The chosen trajectory's average propulsion power, W.
        propulsion_w: f64,
        /// Wall time of the search, s.
        seconds: f64,
        /// Whether the choice is the heuristic's own (then Algorithm 1
        /// from it is the proposed plan).
        same_as_heuristic: bool,
    },
    /// A scheme finished with a feasible plan.
    Finished {
        /// The scheme.
        scheme: Scheme,
        /// The plan's average power, W.
        objective_w: f64,
    },
    /// A candidate of a search (an initial point, an order of `best`).
    Candidate {
        /// The candidate, from 1.
        index: usize,
        /// How many candidates there are.
        total: usize,
        /// Its average power, W, when it planned.
        objective_w: Option<f64>,
    },
    /// Progress through a phase's candidates (`best`'s order search, the
    /// initial points): `done` of `total` tried.
    Progress {
        /// The scheme being solved.
        scheme: Scheme,
        /// The phase.
        phase: Phase,
        /// Candidates tried so far.
        done: usize,
        /// Candidates in all.
        total: usize,
    },
    /// The lower bound is known (reported once per solve).
    LowerBound {
        /// The certified lower bound on the average power, W.
        lower_bound_w: f64,
    },
}

/// How an initial point of Algorithm 1 was built (step 1, which the paper
/// leaves open).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialKind {
    /// The heuristic's straight legs through the targets.
    StraightViaTargets,
    /// The same legs lengthened into arcs flown near `speed_mps`.
    Arcs {
        /// The arcs' cruise speed, m/s.
        speed_mps: f64,
    },
    /// The heuristic's straight legs through the users and the targets.
    StraightViaUsersAndTargets,
}

impl std::fmt::Display for InitialKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InitialKind::StraightViaTargets => f.write_str("straight legs through the targets"),
            InitialKind::Arcs { speed_mps } => {
                write!(f, "legs lengthened into arcs flown near {speed_mps:.2} m/s")
            }
            InitialKind::StraightViaUsersAndTargets => {
                f.write_str("straight legs through the users and the targets")
            }
        }
    }
}

/// One initial point of Algorithm 1 and its exact objective.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InitialCandidate {
    /// How it was built.
    pub kind: InitialKind,
    /// Its average power, W.
    pub objective_w: f64,
}

/// What a scheme did when one of its steps failed or did not help
/// ([`Event::Recovered`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Recovery {
    /// The P2 after a P4 round failed: the alternation ends with that
    /// round's P4 plan.
    KeptP4Plan {
        /// The alternation round.
        round: usize,
    },
    /// Algorithm 1 failed from an initial point: the next one is tried.
    NextInitialPoint,
    /// Baseline 1's P2 failed: the maximum-ratio beams are kept and only
    /// the speed profile along the path is optimised.
    MaximumRatioBeams,
    /// `best`'s searched start failed or ended above the proposed plan:
    /// the proposed plan is kept.
    ProposedPlan,
    /// Algorithm 1 ended above a baseline's plan (or found none): it runs
    /// again from that plan, and the lower result is kept.
    FromBaseline {
        /// The baseline whose plan was lower.
        baseline: Scheme,
    },
}

/// A solve was stopped because its observer asked it to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;

/// Receives a solve's events and decides whether it goes on. Implementations
/// are shared between threads (`best` and the P2 decomposition run in
/// parallel), so they take `&self`.
pub trait Observer: Sync {
    /// Called for every event; the default ignores it.
    fn observe(&self, event: &Event) {
        let _ = event;
    }
    /// Whether the solve should stop at its next checkpoint; the default never.
    fn should_stop(&self) -> bool {
        false
    }
}

impl<O: Observer + ?Sized> Observer for &O {
    fn observe(&self, event: &Event) {
        (**self).observe(event)
    }
    fn should_stop(&self) -> bool {
        (**self).should_stop()
    }
}

/// A checkpoint: `Err(Cancelled)` when the observer asks the solve to stop.
pub fn checkpoint(observer: &dyn Observer) -> Result<(), Cancelled> {
    if observer.should_stop() {
        Err(Cancelled)
    } else {
        Ok(())
    }
}

/// An observer that ignores every event and never stops (tests, benches).
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {}

/// A cancellation flag that can be shared with another thread; as an
/// observer it ignores events and stops once [`CancelToken::cancel`] was called.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token that is not cancelled.
    pub fn new() -> CancelToken {
        CancelToken::default()
    }
    /// Asks every solve that checks this token to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// Whether [`CancelToken::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

impl Observer for CancelToken {
    fn should_stop(&self) -> bool {
        self.is_cancelled()
    }
}

/// Events forwarded to a closure, with an optional cancellation token.
pub struct FnObserver<F: Fn(&Event) + Sync> {
    f: F,
    cancel: Option<CancelToken>,
}

impl<F: Fn(&Event) + Sync> FnObserver<F> {
    /// Calls `f` for every event; never stops.
    pub fn new(f: F) -> FnObserver<F> {
        FnObserver { f, cancel: None }
    }
    /// Calls `f` for every event; stops when `token` is cancelled.
    pub fn with_cancel(f: F, token: CancelToken) -> FnObserver<F> {
        FnObserver {
            f,
            cancel: Some(token),
        }
    }
}

impl<F: Fn(&Event) + Sync> Observer for FnObserver<F> {
    fn observe(&self, event: &Event) {
        (self.f)(event)
    }
    fn should_stop(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelToken::is_cancelled)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn checkpoint_follows_the_token() {
        let token = CancelToken::new();
        assert_eq!(checkpoint(&token), Ok(()));
        token.clone().cancel();
        assert_eq!(checkpoint(&token), Err(Cancelled));
        assert_eq!(checkpoint(&Silent), Ok(()));
    }

    #[test]
    fn fn_observer_receives_events_and_stops_on_cancel() {
        let seen = Mutex::new(Vec::new());
        let token = CancelToken::new();
        let obs = FnObserver::with_cancel(
            |e: &Event| seen.lock().unwrap().push(e.clone()),
            token.clone(),
        );
        let ev = Event::LowerBound {
            lower_bound_w: 129.636,
        };
        obs.observe(&ev);
        assert!(!obs.should_stop());
        token.cancel();
        assert!(obs.should_stop());
        assert_eq!(seen.lock().unwrap().as_slice(), &[ev]);
    }

    #[test]
    fn planner_events_serialize_with_typed_fields() {
        let ev = Event::Recovered {
            scheme: Scheme::Proposed,
            recovery: Recovery::KeptP4Plan { round: 2 },
            cause: None,
        };
        assert_eq!(
            serde_json::to_string(&ev).unwrap(),
            r#"{"kind":"recovered","scheme":"proposed","recovery":{"kept_p4_plan":{"round":2}},"cause":null}"#
        );
        let ev = Event::InitialCandidates {
            scheme: Scheme::Best,
            candidates: vec![InitialCandidate {
                kind: InitialKind::StraightViaTargets,
                objective_w: 129.5,
            }],
        };
        assert_eq!(
            serde_json::to_string(&ev).unwrap(),
            r#"{"kind":"initial_candidates","scheme":"best","candidates":[{"kind":"straight_via_targets","objective_w":129.5}]}"#
        );
    }

    #[test]
    fn initial_kinds_read_as_the_plan_notes() {
        assert_eq!(
            InitialKind::StraightViaTargets.to_string(),
            "straight legs through the targets"
        );
        // Two decimals: 10.2071 m/s → "10.21".
        assert_eq!(
            InitialKind::Arcs { speed_mps: 10.2071 }.to_string(),
            "legs lengthened into arcs flown near 10.21 m/s"
        );
        assert_eq!(
            InitialKind::StraightViaUsersAndTargets.to_string(),
            "straight legs through the users and the targets"
        );
    }

    #[test]
    fn events_serialize_with_their_kind() {
        // The service sends events as JSON: the tag names the variant.
        let ev = Event::P4Step {
            step: 2,
            trust_radius_m: 5.0,
            objective_w: None,
            accepted: false,
        };
        let json = serde_json::to_string(&ev).unwrap();
        assert_eq!(
            json,
            r#"{"kind":"p4_step","step":2,"trust_radius_m":5.0,"objective_w":null,"accepted":false}"#
        );
    }
}
