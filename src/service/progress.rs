//! A job's [`Observer`]: turns the planner's typed [`Event`]s into the job's
//! progress object (phase, round, objective, gap to the bound), stores each
//! change as a `progress` event, and tells the planner to stop when the job
//! is cancelled or over its time limit (the planner asks at every SCA round).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::sync::watch;

use super::store::Store;
use crate::observe::{CancelToken, Event, Observer, Phase};

/// The progress object of `GET /v1/plans/{id}` and of `event: progress`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct JobProgress {
    /// The phase of the solve (`lower_bound`, `initial_point`, `search`,
    /// `p2`, `p4`, `alternation`, `assemble`), `null` before the first.
    #[schema(value_type = Option<String>)]
    pub phase: Option<Phase>,
    /// Algorithm 1's alternation round (P2 ↔ P4, from 0), else the SCA
    /// round of the running P2.
    pub round: Option<u64>,
    /// The best exact average power so far, W.
    pub objective_w: Option<f64>,
    /// (objective − lower bound) / lower bound.
    pub gap_to_bound: Option<f64>,
    /// The certified lower bound, W.
    pub lower_bound_w: Option<f64>,
    /// The SCA round of the running P2 (C2a–C2c linearised), from 1.
    pub sca_round: Option<u64>,
}

impl JobProgress {
    fn gap(&mut self) {
        self.gap_to_bound = match (self.objective_w, self.lower_bound_w) {
            (Some(o), Some(b)) if b > 0.0 => Some((o - b) / b),
            _ => None,
        };
    }

    /// Folds one event in; whether the progress changed enough to report.
    pub fn apply(&mut self, event: &Event) -> bool {
        match event {
            Event::PhaseStarted { phase, .. } => self.phase = Some(*phase),
            Event::InitialPoint { objective_w, .. } => {
                if self.objective_w.is_none_or(|o| *objective_w < o) {
                    self.objective_w = Some(*objective_w);
                }
            }
            Event::ScaRound { round, .. } => {
                self.sca_round = Some(*round as u64);
                if self.phase.is_none() {
                    self.phase = Some(Phase::P2);
                }
            }
            Event::AlternationRound {
                round,
                phase,
                objective_w,
                ..
            } => {
                self.round = Some(*round as u64);
                self.phase = Some(*phase);
                self.objective_w = Some(*objective_w);
            }
            Event::Finished { objective_w, .. } => self.objective_w = Some(*objective_w),
            Event::LowerBound { lower_bound_w } => self.lower_bound_w = Some(*lower_bound_w),
            _ => return false,
        }
        if self.round.is_none() {
            self.round = self.sca_round;
        }
        self.gap();
        true
    }
}

/// Why a job's observer asked the planner to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// `DELETE /v1/plans/{id}`.
    Cancelled,
    /// The job ran past its time limit.
    TimeLimit,
}

/// The observer of one running job.
pub struct JobObserver {
    id: String,
    store: Arc<dyn Store>,
    changes: watch::Sender<u64>,
    cancel: CancelToken,
    deadline: Instant,
    progress: Mutex<JobProgress>,
}

impl JobObserver {
    /// The observer of job `id`, stopping on `cancel` or after `limit`.
    pub fn new(
        id: &str,
        store: Arc<dyn Store>,
        changes: watch::Sender<u64>,
        cancel: CancelToken,
        limit: Duration,
    ) -> JobObserver {
        JobObserver {
            id: id.to_string(),
            store,
            changes,
            cancel,
            deadline: Instant::now() + limit,
            progress: Mutex::new(JobProgress::default()),
        }
    }

    /// Why the planner was stopped, if it was.
    pub fn stop_reason(&self) -> Option<StopReason> {
        if self.cancel.is_cancelled() {
            Some(StopReason::Cancelled)
        } else if Instant::now() >= self.deadline {
            Some(StopReason::TimeLimit)
        } else {
            None
        }
    }

    /// Stores `progress` as the job's and as a `progress` event.
    pub fn report(&self, progress: &JobProgress) {
        let json = serde_json::to_string(progress).unwrap_or_default();
        match self.store.progress(&self.id, &json) {
            Ok(_) => {
                self.changes.send_modify(|n| *n += 1);
            }
            Err(e) => tracing::warn!("job {}: progress not stored: {e}", self.id),
        }
    }

    /// The progress so far with the plan's own figures.
    pub fn finish(&self, objective_w: f64, lower_bound_w: Option<f64>, gap: Option<f64>) {
        let mut p = self.progress.lock().map(|p| p.clone()).unwrap_or_default();
        p.phase = Some(Phase::Assemble);
        p.objective_w = Some(objective_w);
        p.lower_bound_w = lower_bound_w.or(p.lower_bound_w);
        p.gap_to_bound = gap;
        self.report(&p);
    }
}

impl Observer for JobObserver {
    fn observe(&self, event: &Event) {
        let snapshot = {
            let Ok(mut p) = self.progress.lock() else {
                return;
            };
            if !p.apply(event) {
                return;
            }
            p.clone()
        };
        self.report(&snapshot);
    }

    fn should_stop(&self) -> bool {
        self.stop_reason().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheme::Scheme;

    #[test]
    fn progress_follows_the_events() {
        let mut p = JobProgress::default();
        assert!(p.apply(&Event::LowerBound {
            lower_bound_w: 100.0
        }));
        assert!(p.apply(&Event::InitialPoint {
            scheme: Scheme::Proposed,
            objective_w: 110.0
        }));
        // (110 − 100)/100 = 0.1
        assert!((p.gap_to_bound.unwrap() - 0.1).abs() < 1e-12);
        assert!(p.apply(&Event::ScaRound {
            round: 3,
            objective_w: 0.5,
            residual: 1e-3,
            solver_iterations: 20,
            seconds: 0.1
        }));
        assert_eq!((p.round, p.sca_round), (Some(3), Some(3)));
        assert!(p.apply(&Event::AlternationRound {
            scheme: Scheme::Proposed,
            round: 1,
            phase: Phase::P4,
            objective_w: 105.0,
            accepted: true,
            candidate_w: 105.0,
            inner_steps: 2,
            inner_accepted: 2,
            seconds: 0.3
        }));
        assert_eq!(p.round, Some(1));
        assert_eq!(p.phase, Some(Phase::P4));
        // (105 − 100)/100 = 0.05
        assert!((p.gap_to_bound.unwrap() - 0.05).abs() < 1e-12);
        assert!(!p.apply(&Event::Candidate {
            index: 1,
            total: 2,
            objective_w: None
        }));
        let json = serde_json::to_value(&p).unwrap();
        assert_eq!(json["phase"], "p4");
    }
}
