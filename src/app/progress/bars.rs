//! The bars on stderr: the figures sweep's plans ([`SweepProgress`]), a
//! vehicle command's mission transfers ([`TransferBars`]) and a flight's
//! mission items ([`flight_bar`]). Hidden with `-q` (and by indicatif when
//! stderr is not a terminal).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::link::{Operation, Progress, ProgressEvent};
use crate::observe::Observer;

/// The figures sweep: a bar of plans made (hidden when quiet); as the jobs'
/// observer it shows none of their events (they run in parallel, and a
/// sweep is stopped with the process).
pub struct SweepProgress {
    bar: ProgressBar,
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
        SweepProgress { bar }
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

impl Observer for SweepProgress {}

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
            if let ProgressEvent::Restarted(r) = p.event {
                if !self.quiet {
                    bar.suspend(|| eprintln!("{}: {r}", p.op));
                }
            }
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

    #[test]
    fn the_sweep_stops_only_when_cancelled() {
        let s = SweepProgress::new(3, true);
        assert!(!s.should_stop());
        s.job_done();
        s.finish();
    }
}
