//! The words of the progress lines: what each [`Event`] of a solve prints
//! on the command line, in the planner's words from before it reported
//! typed events. Most events give one line or none; [`Lines`] remembers the
//! little that the text needs across events (which scheme is being planned,
//! the slot decomposition's iterations within an SCA round).

use crate::observe::{Event, InitialCandidate, InitialKind, Phase, Recovery};
use crate::scheme::Scheme;

/// What the lines remember between events.
#[derive(Debug, Default)]
pub struct Lines {
    /// The scheme `planner::plan` is planning (its first event names it).
    scheme: Option<Scheme>,
    /// Master/pricing iterations of the slot decomposition since the last SCA round.
    slot_iterations: usize,
    /// The last of those iterations' relative gap.
    slot_gap: Option<f64>,
}

impl Lines {
    /// The progress lines of `event` (none for the events only the `-v`
    /// log shows: phase starts, P4 trust-region steps, search candidates).
    pub fn lines(&mut self, event: &Event) -> Vec<String> {
        match event {
            Event::PhaseStarted {
                scheme,
                phase: Phase::InitialPoint,
            } => {
                self.scheme = Some(*scheme);
                Vec::new()
            }
            Event::SlotIteration { relative_gap, .. } => {
                self.slot_iterations += 1;
                self.slot_gap = *relative_gap;
                Vec::new()
            }
            Event::ScaRound {
                round,
                objective_w,
                solver_iterations,
                seconds,
                ..
            } => {
                let mut out = Vec::new();
                if self.slot_iterations > 0 {
                    // A long mission's round takes tens of seconds: say how
                    // the decomposition went.
                    out.push(format!(
                        "P2 SCA round {round} by slot decomposition: {} master/pricing iterations, gap {}, {seconds:.1} s",
                        self.slot_iterations,
                        self.slot_gap.map_or("unknown".into(), |g| format!("{g:.1e}"))
                    ));
                    self.slot_iterations = 0;
                    self.slot_gap = None;
                }
                // The heuristic's P2 is its whole solve: each round is a line.
                if self.scheme == Some(Scheme::Heuristic) {
                    out.push(format!(
                        "P2 round {round}: {objective_w:.6} W ({solver_iterations} solver iterations, {seconds:.2} s)"
                    ));
                }
                out
            }
            Event::SearchChose {
                order,
                extra_hover,
                moves,
                propulsion_w,
                seconds,
                same_as_heuristic,
            } => {
                let mut out = vec![format!(
                    "best: outer search chose order {order:?}, extra hover {extra_hover:?}, {moves} slot move(s): propulsion {propulsion_w:.4} W ({seconds:.1} s)"
                )];
                if *same_as_heuristic {
                    out.push(
                        "best: the search kept the heuristic's choices; Algorithm 1 from them is the proposed plan"
                            .into(),
                    );
                }
                out
            }
            Event::Candidate {
                index,
                total,
                objective_w,
            } => {
                let scheme = self.scheme.map_or("plan".into(), |s| s.to_string());
                vec![match objective_w {
                    Some(w) => format!("{scheme}: candidate {index} of {total}: {w:.4} W"),
                    None => format!("{scheme}: candidate {index} of {total}: no plan"),
                }]
            }
            other => line(other).into_iter().collect(),
        }
    }
}

/// The line of an event that needs no memory, if it has one.
fn line(event: &Event) -> Option<String> {
    match event {
        Event::InitialPoint {
            scheme: Scheme::Heuristic,
            objective_w,
        } => Some(format!(
            "heuristic trajectory, maximum-ratio beams: {objective_w:.4} W"
        )),
        Event::InitialPoint {
            scheme,
            objective_w,
        } => Some(format!("{scheme}: initial point {objective_w:.4} W")),
        Event::AlternationRound { .. } => Some(alternation_round(event)),
        Event::InitialCandidates { scheme, candidates } => initial_candidates(*scheme, candidates),
        Event::Recovered {
            scheme,
            recovery,
            cause,
        } => Some(recovered(*scheme, *recovery, cause.as_deref())),
        Event::PathFixed { scheme, vertices } => Some(format!(
            "{scheme}: fixed path via users and targets ({vertices} vertices)"
        )),
        Event::Finished {
            scheme: Scheme::Baseline1,
            objective_w,
        } => Some(format!("baseline1: {objective_w:.4} W")),
        Event::Finished {
            scheme: Scheme::Baseline2,
            objective_w,
        } => Some(format!(
            "baseline2: arcs at v_max, zero-forcing beams {objective_w:.4} W"
        )),
        Event::LowerBound { lower_bound_w } => Some(format!("lower bound {lower_bound_w:.4} W")),
        Event::Progress {
            scheme,
            phase,
            done,
            total,
        } => Some(format!(
            "{scheme}: {} {done} of {total}",
            phase_words(*phase)
        )),
        Event::Finished { .. }
        | Event::PhaseStarted { .. }
        | Event::SlotIteration { .. }
        | Event::ScaRound { .. }
        | Event::SearchChose { .. }
        | Event::P4Step { .. }
        | Event::Candidate { .. } => None,
    }
}

/// What a phase's candidates are, in a progress line.
fn phase_words(phase: Phase) -> &'static str {
    match phase {
        Phase::Search => "outer search, trajectory",
        Phase::InitialPoint => "initial point",
        Phase::LowerBound => "lower bound, step",
        Phase::P2 => "P2, step",
        Phase::P4 => "P4, step",
        Phase::Alternation => "alternation, round",
        Phase::Assemble => "assembly, step",
    }
}

/// `proposed round 2: P4 129.8512 W (3 of 4 steps accepted) accepted`.
fn alternation_round(event: &Event) -> String {
    let Event::AlternationRound {
        scheme,
        round,
        phase,
        accepted,
        candidate_w,
        inner_steps,
        inner_accepted,
        seconds,
        ..
    } = event
    else {
        return String::new();
    };
    let verdict = if *accepted { "accepted" } else { "rejected" };
    match phase {
        Phase::P4 => format!(
            "{scheme} round {round}: P4 {candidate_w:.4} W ({inner_accepted} of {inner_steps} steps accepted) {verdict}"
        ),
        Phase::P2 => format!(
            "{scheme} round {round}: P2 {candidate_w:.4} W ({inner_steps} SCA rounds, {seconds:.1} s) {verdict}"
        ),
        other => format!("{scheme} round {round}: {other:?} {candidate_w:.4} W {verdict}"),
    }
}

/// Algorithm 1's initial points, the taken one first; `best`'s searched
/// start says so only when its arcs beat its straight legs.
fn initial_candidates(scheme: Scheme, candidates: &[InitialCandidate]) -> Option<String> {
    let first = candidates.first()?;
    if scheme == Scheme::Best {
        return match (first.kind, candidates.get(1)) {
            (InitialKind::Arcs { .. }, Some(straight)) => Some(format!(
                "initial point: arcs ({:.4} W) beat straight legs ({:.4} W)",
                first.objective_w, straight.objective_w
            )),
            _ => None,
        };
    }
    let tried: Vec<String> = candidates
        .iter()
        .map(|c| format!("{} {:.4} W", c.kind, c.objective_w))
        .collect();
    Some(format!(
        "initial point: {} ({:.4} W; candidates: {})",
        first.kind,
        first.objective_w,
        tried.join(", ")
    ))
}

/// What a scheme did instead of a step that failed (`cause`) or did not help.
fn recovered(scheme: Scheme, recovery: Recovery, cause: Option<&str>) -> String {
    match (recovery, cause) {
        (Recovery::ProposedPlan, None) => format!(
            "{scheme}: the searched start ended above the proposed plan; kept the proposed plan"
        ),
        (Recovery::ProposedPlan, Some(cause)) => {
            format!("{scheme}: the searched start failed ({cause}); kept the proposed plan")
        }
        (Recovery::KeptP4Plan { round }, cause) => format!(
            "{scheme} round {round}: P2 failed ({}); keeping the P4 plan",
            cause.unwrap_or("no better")
        ),
        (Recovery::NextInitialPoint, cause) => format!(
            "{scheme}: Algorithm 1 failed from this initial point: {}",
            cause.unwrap_or("no better")
        ),
        (Recovery::FromBaseline { baseline }, None) => format!(
            "{scheme}: Algorithm 1 ended above {baseline}'s plan; Algorithm 1 from that plan"
        ),
        (Recovery::FromBaseline { baseline }, Some(cause)) => format!(
            "{scheme}: Algorithm 1 found no plan ({cause}); Algorithm 1 from {baseline}'s plan"
        ),
        (Recovery::MaximumRatioBeams, cause) => format!(
            "{scheme}: {}; keeping maximum-ratio beams, P4 on the path",
            cause.unwrap_or("P2 failed")
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(lines: &mut Lines, e: Event) -> Vec<String> {
        lines.lines(&e)
    }

    #[test]
    fn progress_candidates_and_baseline_starts_have_lines() {
        let mut l = Lines::default();
        let p = Event::Progress {
            scheme: Scheme::Best,
            phase: Phase::Search,
            done: 2016,
            total: 40320,
        };
        assert_eq!(
            one(&mut l, p),
            ["best: outer search, trajectory 2016 of 40320"]
        );
        // The candidate line names the scheme being planned.
        one(
            &mut l,
            Event::PhaseStarted {
                scheme: Scheme::Best,
                phase: Phase::InitialPoint,
            },
        );
        let c = |objective_w| Event::Candidate {
            index: 2,
            total: 3,
            objective_w,
        };
        assert_eq!(
            one(&mut l, c(Some(130.9265))),
            ["best: candidate 2 of 3: 130.9265 W"]
        );
        assert_eq!(one(&mut l, c(None)), ["best: candidate 2 of 3: no plan"]);
        assert_eq!(
            recovered(
                Scheme::Proposed,
                Recovery::FromBaseline {
                    baseline: Scheme::Baseline2
                },
                None
            ),
            "proposed: Algorithm 1 ended above baseline2's plan; Algorithm 1 from that plan"
        );
    }

    #[test]
    fn alternation_lines_read_as_the_planners() {
        let mut l = Lines::default();
        let round = |phase, accepted| Event::AlternationRound {
            scheme: Scheme::Proposed,
            round: 2,
            phase,
            objective_w: 129.9,
            accepted,
            candidate_w: 129.851_24,
            inner_steps: 4,
            inner_accepted: 3,
            seconds: 2.345,
        };
        assert_eq!(
            one(&mut l, round(Phase::P4, true)),
            ["proposed round 2: P4 129.8512 W (3 of 4 steps accepted) accepted"]
        );
        assert_eq!(
            one(&mut l, round(Phase::P2, false)),
            ["proposed round 2: P2 129.8512 W (4 SCA rounds, 2.3 s) rejected"]
        );
        assert_eq!(
            one(
                &mut l,
                Event::InitialPoint {
                    scheme: Scheme::Baseline1,
                    objective_w: 130.123_456
                }
            ),
            ["baseline1: initial point 130.1235 W"]
        );
        assert!(one(
            &mut l,
            Event::P4Step {
                step: 1,
                trust_radius_m: 5.0,
                objective_w: None,
                accepted: false
            }
        )
        .is_empty());
    }

    #[test]
    fn sca_rounds_are_lines_of_the_heuristic_only() {
        let sca = || Event::ScaRound {
            round: 3,
            objective_w: 129.5,
            residual: 1e-7,
            solver_iterations: 41,
            seconds: 0.256,
        };
        let started = |scheme| Event::PhaseStarted {
            scheme,
            phase: Phase::InitialPoint,
        };
        let mut l = Lines::default();
        assert!(one(&mut l, started(Scheme::Proposed)).is_empty());
        assert!(one(&mut l, sca()).is_empty());
        one(&mut l, started(Scheme::Heuristic));
        assert_eq!(
            one(&mut l, sca()),
            ["P2 round 3: 129.500000 W (41 solver iterations, 0.26 s)"]
        );
        assert_eq!(
            one(
                &mut l,
                Event::InitialPoint {
                    scheme: Scheme::Heuristic,
                    objective_w: 131.0
                }
            ),
            ["heuristic trajectory, maximum-ratio beams: 131.0000 W"]
        );
    }

    #[test]
    fn a_decomposed_round_sums_its_iterations() {
        let mut l = Lines::default();
        one(
            &mut l,
            Event::PhaseStarted {
                scheme: Scheme::Proposed,
                phase: Phase::InitialPoint,
            },
        );
        for gap in [None, Some(3.2e-4), Some(4.0e-8)] {
            let it = Event::SlotIteration {
                iteration: 1,
                relative_gap: gap,
                rate_slack_nats: 0.0,
            };
            assert!(one(&mut l, it).is_empty());
        }
        let sca = Event::ScaRound {
            round: 1,
            objective_w: 140.0,
            residual: 1.0,
            solver_iterations: 300,
            seconds: 31.26,
        };
        assert_eq!(
            one(&mut l, sca.clone()),
            ["P2 SCA round 1 by slot decomposition: 3 master/pricing iterations, gap 4.0e-8, 31.3 s"]
        );
        // The next round counts afresh (a joint round says nothing).
        assert!(one(&mut l, sca).is_empty());
    }

    #[test]
    fn initial_points_and_recoveries() {
        let c = |kind, objective_w| InitialCandidate { kind, objective_w };
        let arcs = InitialKind::Arcs { speed_mps: 18.456 };
        let cands = vec![c(arcs, 129.9), c(InitialKind::StraightViaTargets, 131.25)];
        assert_eq!(
            initial_candidates(Scheme::Proposed, &cands).unwrap(),
            "initial point: legs lengthened into arcs flown near 18.46 m/s (129.9000 W; candidates: \
             legs lengthened into arcs flown near 18.46 m/s 129.9000 W, straight legs through the targets 131.2500 W)"
        );
        assert_eq!(
            initial_candidates(Scheme::Best, &cands).unwrap(),
            "initial point: arcs (129.9000 W) beat straight legs (131.2500 W)"
        );
        assert_eq!(initial_candidates(Scheme::Best, &cands[1..]), None);
        let mut l = Lines::default();
        let chose = |same_as_heuristic| Event::SearchChose {
            order: Some(vec![1, 0]),
            extra_hover: vec![0, 2],
            moves: 1,
            propulsion_w: 129.123_46,
            seconds: 3.21,
            same_as_heuristic,
        };
        assert_eq!(
            one(&mut l, chose(false)),
            ["best: outer search chose order Some([1, 0]), extra hover [0, 2], 1 slot move(s): propulsion 129.1235 W (3.2 s)"]
        );
        assert_eq!(one(&mut l, chose(true)).len(), 2);
        assert_eq!(
            recovered(Scheme::Best, Recovery::ProposedPlan, None),
            "best: the searched start ended above the proposed plan; kept the proposed plan"
        );
        assert_eq!(
            recovered(
                Scheme::Proposed,
                Recovery::KeptP4Plan { round: 3 },
                Some("solver: x")
            ),
            "proposed round 3: P2 failed (solver: x); keeping the P4 plan"
        );
        assert_eq!(
            recovered(Scheme::Baseline1, Recovery::MaximumRatioBeams, Some("x")),
            "baseline1: x; keeping maximum-ratio beams, P4 on the path"
        );
    }
}
