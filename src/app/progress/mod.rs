//! What the binary shows while it works, on stderr: the solve's progress
//! lines and the `-v` log ([`CliProgress`], an [`Observer`]; the words are
//! [`lines`]'), and the bars of the figures sweep, the mission transfers and
//! a flight ([`bars`]). `-q` silences all of them; errors are still printed.

pub mod bars;
pub mod lines;

use std::sync::Mutex;
use std::time::Instant;

pub use bars::{flight_bar, SweepProgress, TransferBars};

use crate::observe::{CancelToken, Event, Observer};
use lines::Lines;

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

/// The command line's observer of a solve: the planner's progress lines
/// (`[  12.3 s] proposed round 2: P4 129.8512 W (3 of 4 steps accepted)
/// accepted`) on stderr unless quiet, every event on the debug log (`-v`),
/// and a stop when its [`CancelToken`] is cancelled.
#[derive(Debug)]
pub struct CliProgress {
    quiet: bool,
    t0: Instant,
    cancel: CancelToken,
    lines: Mutex<Lines>,
}

impl CliProgress {
    /// An observer whose clock starts now.
    pub fn new(quiet: bool) -> CliProgress {
        CliProgress {
            quiet,
            t0: Instant::now(),
            cancel: CancelToken::new(),
            lines: Mutex::new(Lines::default()),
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
        let texts = match self.lines.lock() {
            Ok(mut lines) => lines.lines(event),
            // A thread that panicked while holding the lock: no line.
            Err(_) => Vec::new(),
        };
        for text in texts {
            self.line(&text);
        }
    }

    fn should_stop(&self) -> bool {
        self.cancel.is_cancelled()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_observer_stops_when_cancelled() {
        let p = CliProgress::new(true);
        assert!(!p.should_stop());
        p.cancel_token().cancel();
        assert!(p.should_stop());
    }
}
