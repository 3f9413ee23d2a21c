//! The resend / give-up clock of a transfer.
//!
//! Two deadlines: the next resend (`interval` after the last message of ours
//! that asked for something) and the end of the patience window (measured from
//! the last real progress, so answering duplicates never keeps a transfer alive
//! forever).

use std::time::Duration;

/// What the clock says at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum TickAction {
    /// Keep waiting.
    Nothing,
    /// Send the last message again.
    Resend,
    /// No progress for the whole patience window: give up.
    GiveUp,
}

/// Resend and patience deadlines, in the caller's time base.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct RetryTimer {
    last_progress: Duration,
    resend_at: Duration,
    resends_since_progress: u32,
}

impl RetryTimer {
    /// Real progress at `now`: restart the patience window and the resend timer.
    pub(super) fn progress(&mut self, now: Duration, interval: Duration) {
        self.last_progress = now;
        self.resends_since_progress = 0;
        self.resend_at = now.saturating_add(interval);
    }

    /// We sent something in answer: restart the resend timer only.
    pub(super) fn answered(&mut self, now: Duration, interval: Duration) {
        self.resend_at = now.saturating_add(interval);
    }

    /// At `now`: give up once `patience` passed since the last progress, else
    /// resend when the resend deadline passed (and set the next one `interval`
    /// later).
    pub(super) fn tick(
        &mut self,
        now: Duration,
        interval: Duration,
        patience: Duration,
    ) -> TickAction {
        if now >= self.last_progress.saturating_add(patience) {
            TickAction::GiveUp
        } else if now >= self.resend_at {
            self.resend_at = now.saturating_add(interval);
            self.resends_since_progress += 1;
            TickAction::Resend
        } else {
            TickAction::Nothing
        }
    }

    /// Resends since the last progress.
    pub(super) fn resends_since_progress(&self) -> u32 {
        self.resends_since_progress
    }

    /// Time from the last progress to `now`.
    pub(super) fn since_progress(&self, now: Duration) -> Duration {
        now.saturating_sub(self.last_progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    #[test]
    fn resends_every_interval_then_gives_up() {
        // interval 100 ms, patience 3 × 100 ms: resends at 100 and 200 ms,
        // gives up at 300 ms.
        let mut t = RetryTimer::default();
        t.progress(ms(0), ms(100));
        assert_eq!(t.tick(ms(99), ms(100), ms(300)), TickAction::Nothing);
        assert_eq!(t.tick(ms(100), ms(100), ms(300)), TickAction::Resend);
        assert_eq!(t.tick(ms(150), ms(100), ms(300)), TickAction::Nothing);
        assert_eq!(t.tick(ms(200), ms(100), ms(300)), TickAction::Resend);
        assert_eq!(t.resends_since_progress(), 2);
        assert_eq!(t.tick(ms(300), ms(100), ms(300)), TickAction::GiveUp);
        assert_eq!(t.since_progress(ms(300)), ms(300));
    }

    #[test]
    fn answering_delays_the_resend_not_the_patience() {
        let mut t = RetryTimer::default();
        t.progress(ms(0), ms(100));
        t.answered(ms(90), ms(100));
        assert_eq!(t.tick(ms(150), ms(100), ms(300)), TickAction::Nothing);
        assert_eq!(t.tick(ms(190), ms(100), ms(300)), TickAction::Resend);
        t.answered(ms(280), ms(100));
        assert_eq!(t.tick(ms(300), ms(100), ms(300)), TickAction::GiveUp);
        // Progress restarts both.
        t.progress(ms(310), ms(100));
        assert_eq!(t.resends_since_progress(), 0);
        assert_eq!(t.tick(ms(400), ms(100), ms(300)), TickAction::Nothing);
    }
}
