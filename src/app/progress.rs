//! What the binary shows while it works, on stderr: the solve's progress
//! lines and the `-v` log ([`CliProgress`], an [`Observer`]), the bar of the
//! figures sweep ([`SweepProgress`]) and the bars of mission transfers
//! ([`TransferBars`]). `-q` silences all of them; errors are still printed.

use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::link::{Operation, Progress};
use crate::observe::{CancelToken, Event, InitialKind, Observer, Phase, Recovery};

/// Sets up the `tracing` log on stderr: errors only with `-q`, else info,
/// debug with `-v`, trace with `-vv`; `RUST_LOG` overrides.
pub fn init_logging(quiet: bool, verbose: u8) {
    let default = if quiet {
        "error"
    } else {
        match verbose {
            0 => "info",
            1 => "debug",
            _ => "trace",
        }
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
}

/// The command line's observer of a solve: one progress line per coarse
/// step (`[  12.3 s] proposed round 2: P4 129.8512 W (…) accepted`) on
/// stderr unless quiet, every event on the debug log (`-v`), and a stop
/// when its [`CancelToken`] is cancelled.
#[derive(Debug, Clone)]
pub struct CliProgress {
    quiet: bool,
    t0: Instant,
    cancel: CancelToken,
}

impl CliProgress {
    /// An observer whose clock starts now.
    pub fn new(quiet: bool) -> CliProgress {
        CliProgress {
            quiet,
            t0: Instant::now(),
            cancel: CancelToken::new(),
        }
    }

    /// The token that stops the solves this observer watches.
    pub fn cancel_token(&self) -> CancelToken {
        self.cancel.clone()
    }

    /// Prints one progress line, prefixed with the seconds since [`CliProgress::new`].
    pub fn line(&self, text: &str) {
        if !self.quiet {
            eprintln!("[{:6.1} s] {text}", self.t0.elapsed().as_secs_f64());
        }
    }
}

impl Observer for CliProgress {
    fn observe(&self, event: &Event) {
        tracing::debug!(?event, "progress");
        for text in progress_lines(event) {
            self.line(&text);
        }
    }

    fn should_stop(&self) -> bool {
        self.cancel.is_cancelled()
    }
}

/// The progress lines of an event, in the words the planner's lines had
/// before the observer; none for the events that only the `-v` log shows
/// (phase starts, P4 trust-region steps).
pub fn progress_lines(e: &Event) -> Vec<String> {
    use crate::scheme::Scheme as S;
    let verdict = |ok: bool| if ok { "accepted" } else { "rejected" };
    let line = match e {
        Event::InitialPoint {
            scheme: S::Heuristic,
            objective_w,
        } => format!("heuristic trajectory, maximum-ratio beams: {objective_w:.4} W"),
        Event::InitialPoint {
            scheme,
            objective_w,
        } => format!("{scheme}: initial point {objective_w:.4} W"),
        Event::ScaRound {
            round,
            objective_w,
            solver_iterations,
            seconds,
            ..
        } => format!(
            "P2 round {round}: {objective_w:.6} W ({solver_iterations} solver iterations, {seconds:.2} s)"
        ),
        Event::AlternationRound {
            scheme,
            round,
            phase: Phase::P2,
            accepted,
            candidate_w,
            inner_steps,
            seconds,
            ..
        } => format!(
            "{scheme} round {round}: P2 {candidate_w:.4} W ({inner_steps} SCA rounds, {seconds:.1} s) {}",
            verdict(*accepted)
        ),
        Event::AlternationRound {
            scheme,
            round,
            phase: Phase::P4,
            accepted,
            candidate_w,
            inner_steps,
            inner_accepted,
            ..
        } => format!(
            "{scheme} round {round}: P4 {candidate_w:.4} W ({inner_accepted} of {inner_steps} steps accepted) {}",
            verdict(*accepted)
        ),
        Event::InitialCandidates {
            scheme: S::Best,
            candidates,
        } => match candidates.as_slice() {
            [a, b, ..] if matches!(a.kind, InitialKind::Arcs { .. }) => format!(
                "initial point: arcs ({:.4} W) beat straight legs ({:.4} W)",
                a.objective_w, b.objective_w
            ),
            _ => return Vec::new(),
        },
        Event::InitialCandidates { candidates, .. } => {
            let Some(c0) = candidates.first() else {
                return Vec::new();
            };
            let tried: Vec<String> = candidates
                .iter()
                .map(|c| format!("{} {:.4} W", c.kind, c.objective_w))
                .collect();
            format!(
                "initial point: {} ({:.4} W; candidates: {})",
                c0.kind,
                c0.objective_w,
                tried.join(", ")
            )
        }
        Event::Recovered {
            scheme,
            recovery,
            cause,
        } => {
            let cause = cause.as_deref().unwrap_or_default();
            match recovery {
                Recovery::KeptP4Plan { round } => {
                    format!("{scheme} round {round}: P2 failed ({cause}); keeping the P4 plan")
                }
                Recovery::NextInitialPoint => {
                    format!("{scheme}: Algorithm 1 failed from this initial point: {cause}")
                }
                Recovery::MaximumRatioBeams => {
                    format!("{scheme}: {cause}; keeping maximum-ratio beams, P4 on the path")
                }
                Recovery::ProposedPlan if cause.is_empty() => format!(
                    "{scheme}: the searched start ended above the proposed plan; kept the proposed plan"
                ),
                Recovery::ProposedPlan => {
                    format!("{scheme}: the searched start failed ({cause}); kept the proposed plan")
                }
            }
        }
        Event::PathFixed { scheme, vertices } => {
            format!("{scheme}: fixed path via users and targets ({vertices} vertices)")
        }
        Event::SearchChose {
            order,
            extra_hover,
            moves,
            propulsion_w,
            seconds,
            same_as_heuristic,
        } => {
            let mut lines = vec![format!(
                "best: outer search chose order {order:?}, extra hover {extra_hover:?}, {moves} slot move(s): propulsion {propulsion_w:.4} W ({seconds:.1} s)"
            )];
            if *same_as_heuristic {
                lines.push("best: the search kept the heuristic's choices; Algorithm 1 from them is the proposed plan".into());
            }
            return lines;
        }
        Event::Finished {
            scheme: S::Baseline1,
            objective_w,
        } => format!("baseline1: {objective_w:.4} W"),
        Event::Finished {
            scheme: S::Baseline2,
            objective_w,
        } => format!("baseline2: arcs at v_max, zero-forcing beams {objective_w:.4} W"),
        _ => return Vec::new(),
    };
    vec![line]
}

/// The figures sweep: a bar of plans made (hidden when quiet); as the jobs'
/// observer it shows none of their events (they run in parallel) and stops
/// them when its token is cancelled.
pub struct SweepProgress {
    bar: ProgressBar,
    cancel: CancelToken,
}

impl SweepProgress {
    /// A bar for `jobs` plans.
    pub fn new(jobs: usize, quiet: bool) -> SweepProgress {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new(jobs as u64);
            if let Ok(style) = ProgressStyle::with_template(
                "planning {bar:30} {pos}/{len} plans [{elapsed}] {msg}",
            ) {
                bar.set_style(style);
            }
            bar
        };
        SweepProgress {
            bar,
            cancel: CancelToken::new(),
        }
    }

    /// One more plan made (or failed).
    pub fn job_done(&self) {
        self.bar.inc(1);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Observer for SweepProgress {
    fn should_stop(&self) -> bool {
        self.cancel.is_cancelled()
    }
}

/// The progress bars of one vehicle command: one bar per operation (upload,
/// then the verification download), on stderr; hidden with `-q` (and by
/// indicatif when stderr is not a terminal).
pub struct TransferBars {
    quiet: bool,
    current: Option<(Operation, ProgressBar)>,
}

impl TransferBars {
    /// No bar yet; the first [`TransferBars::update`] draws one.
    pub fn new(quiet: bool) -> TransferBars {
        TransferBars {
            quiet,
            current: None,
        }
    }

    /// Shows `p`: on the current bar, or on a new one for a new operation.
    pub fn update(&mut self, p: Progress) {
        if self.current.as_ref().map(|(op, _)| *op) != Some(p.op) {
            self.finish();
            let bar = if self.quiet {
                ProgressBar::hidden()
            } else {
                ProgressBar::with_draw_target(Some(p.total as u64), ProgressDrawTarget::stderr())
            };
            bar.set_style(
                ProgressStyle::with_template("{msg:22} [{bar:30}] {pos}/{len} items {elapsed}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_message(p.op.to_string());
            self.current = Some((p.op, bar));
        }
        if let Some((_, bar)) = &self.current {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
        }
    }

    /// Finishes the current bar (left on screen).
    pub fn finish(&mut self) {
        if let Some((_, bar)) = self.current.take() {
            bar.finish();
        }
    }
}

/// The bar of a flight: the mission's current item of `items` (hidden when quiet).
pub fn flight_bar(items: usize, quiet: bool) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(items as u64), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:32} [{bar:30}] {pos}/{len}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheme::Scheme;

    #[test]
    fn events_print_the_planner_lines() {
        let line = |e: Event| progress_lines(&e).into_iter().next();
        assert_eq!(
            line(Event::InitialPoint {
                scheme: Scheme::Proposed,
                objective_w: 130.123_456
            })
            .as_deref(),
            Some("proposed: initial point 130.1235 W")
        );
        assert_eq!(
            line(Event::InitialPoint {
                scheme: Scheme::Heuristic,
                objective_w: 131.0
            })
            .as_deref(),
            Some("heuristic trajectory, maximum-ratio beams: 131.0000 W")
        );
        assert_eq!(
            line(Event::AlternationRound {
                scheme: Scheme::Baseline1,
                round: 2,
                phase: Phase::P4,
                objective_w: 129.851_2,
                accepted: false,
                candidate_w: 129.9,
                inner_steps: 9,
                inner_accepted: 0,
                seconds: 0.5,
            })
            .as_deref(),
            Some("baseline1 round 2: P4 129.9000 W (0 of 9 steps accepted) rejected")
        );
        assert_eq!(
            line(Event::ScaRound {
                round: 3,
                objective_w: 129.5,
                residual: 1e-7,
                solver_iterations: 41,
                seconds: 0.256,
            })
            .as_deref(),
            Some("P2 round 3: 129.500000 W (41 solver iterations, 0.26 s)")
        );
        assert_eq!(
            line(Event::P4Step {
                step: 1,
                trust_radius_m: 5.0,
                objective_w: None,
                accepted: false
            }),
            None
        );
    }

    #[test]
    fn the_observer_stops_when_cancelled() {
        let p = CliProgress::new(true);
        assert!(!p.should_stop());
        p.cancel_token().cancel();
        assert!(p.should_stop());
        let s = SweepProgress::new(3, true);
        assert!(!s.should_stop());
    }
}
