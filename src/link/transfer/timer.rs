//! The resend / give-up clock of a transfer, and the adaptive resend timeout.
//!
//! Two deadlines: the next resend (`interval` after the last message of ours
//! that asked for something) and the end of the patience window (measured from
//! the last real progress, so answering duplicates never keeps a transfer alive
//! forever).
//!
//! [`Rto`] is the resend interval measured from the round trips, as TCP does
//! (RFC 6298): SRTT and RTTVAR smoothed from each sample R (α = 1/8, β = 1/4),
//! RTO = SRTT + 4·RTTVAR clamped to `[floor, ceiling]` (the ceiling is the
//! spec's 1500 ms), 1 s (RFC 6298 §2.1, at most the ceiling) before the first
//! sample. Karn's rule: the caller takes no sample from an exchange
//! whose request was sent more than once (the answer cannot be matched to one
//! send). Backoff: after four resends in a row without progress the interval
//! doubles per further resend (up to the ceiling). A radio link mostly *loses*
//! datagrams rather than slowing down, so doubling from the first loss (TCP's
//! congestion answer) would make a run of losses cost seconds at 30 % loss
//! (five in a row happen with 0.51⁵ ≈ 3.5 % there); a round trip that really
//! grew beyond the RTO is still caught after four resends.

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

    /// The next time something happens (a resend or giving up), for a driver
    /// that sleeps until then.
    pub(super) fn next_event(&self, patience: Duration) -> Duration {
        self.resend_at
            .min(self.last_progress.saturating_add(patience))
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

/// RFC 6298's initial RTO, before any round trip was measured.
const INITIAL: Duration = Duration::from_secs(1);

/// The adaptive resend timeout (RFC 6298's estimator, see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Rto {
    srtt: Option<Duration>,
    rttvar: Duration,
    floor: Duration,
    ceiling: Duration,
}

impl Rto {
    /// No sample yet: the timeout is 1 s (at most `ceiling`) until the first one.
    pub(super) fn new(floor: Duration, ceiling: Duration) -> Self {
        Self {
            srtt: None,
            rttvar: Duration::ZERO,
            floor: floor.min(ceiling),
            ceiling,
        }
    }

    /// One round-trip sample `r` (RFC 6298 §2.2–2.3: the first sets SRTT = R,
    /// RTTVAR = R/2; then RTTVAR ← ¾·RTTVAR + ¼·|SRTT − R|, SRTT ← ⅞·SRTT + ⅛·R).
    pub(super) fn sample(&mut self, r: Duration) {
        // Samples beyond a minute are nonsense for this protocol (clock jumps).
        let r = r.min(Duration::from_secs(60));
        match self.srtt {
            None => {
                self.srtt = Some(r);
                self.rttvar = r / 2;
            }
            Some(s) => {
                let diff = s.abs_diff(r);
                self.rttvar = (self.rttvar * 3 + diff) / 4;
                self.srtt = Some((s * 7 + r) / 8);
            }
        }
    }

    /// RTO = SRTT + 4·RTTVAR in `[floor, ceiling]`; before any sample RFC
    /// 6298's initial 1 s (at most `ceiling`).
    pub(super) fn current(&self) -> Duration {
        match self.srtt {
            None => INITIAL.min(self.ceiling),
            Some(s) => (s + self.rttvar * 4).clamp(self.floor, self.ceiling),
        }
    }

    /// The interval before the next resend after `resends` resends in a row
    /// without progress: RTO, doubled per resend beyond the fourth, at most
    /// `ceiling`.
    pub(super) fn backed_off(&self, resends: u32) -> Duration {
        let doublings = resends.saturating_sub(4).min(16);
        self.current()
            .saturating_mul(1u32 << doublings)
            .min(self.ceiling)
            .max(self.current())
    }

    /// The smoothed round trip, once measured.
    pub(super) fn srtt(&self) -> Option<Duration> {
        self.srtt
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
        assert_eq!(t.next_event(ms(300)), ms(100));
        assert_eq!(t.tick(ms(99), ms(100), ms(300)), TickAction::Nothing);
        assert_eq!(t.tick(ms(100), ms(100), ms(300)), TickAction::Resend);
        assert_eq!(t.tick(ms(150), ms(100), ms(300)), TickAction::Nothing);
        assert_eq!(t.tick(ms(200), ms(100), ms(300)), TickAction::Resend);
        assert_eq!(t.next_event(ms(300)), ms(300), "the patience ends first");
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

    #[test]
    fn rto_follows_rfc_6298() {
        // Before a sample: 1 s (a ceiling below it wins).
        assert_eq!(Rto::new(ms(50), ms(300)).current(), ms(300));
        let mut r = Rto::new(ms(50), ms(1500));
        assert_eq!(r.current(), ms(1000));
        assert_eq!(r.srtt(), None);
        // First sample 200 ms: SRTT 200, RTTVAR 100, RTO 200 + 400 = 600 ms.
        r.sample(ms(200));
        assert_eq!((r.srtt(), r.current()), (Some(ms(200)), ms(600)));
        // Second, 100 ms: RTTVAR = (3·100 + |200 − 100|)/4 = 100,
        // SRTT = (7·200 + 100)/8 = 187.5; RTO = 187.5 + 400 = 587.5 ms.
        r.sample(ms(100));
        assert_eq!(r.current(), Duration::from_micros(587_500));
    }

    #[test]
    fn rto_is_clamped_to_floor_and_ceiling() {
        // Localhost: 1 ms round trips give 1 + 4·0.5 = 3 ms, raised to the 50 ms floor.
        let mut r = Rto::new(ms(50), ms(1500));
        r.sample(ms(1));
        assert_eq!(r.current(), ms(50));
        for _ in 0..50 {
            r.sample(ms(1));
        }
        assert_eq!(r.current(), ms(50));
        // A 2 s round trip: 2000 + 4·1000 capped at 1500.
        let mut r = Rto::new(ms(50), ms(1500));
        r.sample(ms(2000));
        assert_eq!(r.current(), ms(1500));
        // A floor above the ceiling is lowered to it.
        let mut r = Rto::new(ms(5000), ms(1500));
        r.sample(ms(1));
        assert_eq!(r.backed_off(0), ms(1500));
    }

    #[test]
    fn converges_to_a_steady_round_trip() {
        // 80 ms steady: RTTVAR shrinks by ¾ per sample, SRTT → 80 ms, RTO → 80 ms.
        let mut r = Rto::new(ms(10), ms(1500));
        for _ in 0..60 {
            r.sample(ms(80));
        }
        let rto = r.current();
        assert!(rto >= ms(80) && rto < ms(81), "{rto:?}");
    }

    #[test]
    fn backoff_waits_four_resends_then_doubles() {
        // RTO 50 ms: 50 after 0…4 resends; then 100, 200, 400, 800, 1500 (capped).
        let mut r = Rto::new(ms(50), ms(1500));
        r.sample(ms(1));
        let seq: Vec<Duration> = (0..10).map(|k| r.backed_off(k)).collect();
        assert_eq!(
            seq,
            [50, 50, 50, 50, 50, 100, 200, 400, 800, 1500]
                .map(ms)
                .to_vec()
        );
        assert_eq!(r.backed_off(u32::MAX), ms(1500));
    }
}
