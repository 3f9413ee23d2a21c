//! The reception counters of a link ([`LinkStats`]), for diagnostics and
//! error hints.

use std::sync::atomic::{AtomicU64, Ordering};

/// Counters kept by the reception task (for diagnostics and error hints).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames that passed CRC (before any signing check).
    pub frames: u64,
    /// Signed frames seen while we have no key.
    pub signed_without_key: u64,
    /// Unsigned frames dropped because signing is on.
    pub dropped_unsigned: u64,
    /// Signed frames dropped: the signature does not match our key.
    pub dropped_bad_signature: u64,
    /// Signed frames dropped: right key, but a timestamp not newer than the
    /// stream's last one (a replay, or a duplicated/reordered datagram).
    pub dropped_replay: u64,
    /// Frames that passed CRC but did not decode.
    pub undecodable: u64,
    /// Heartbeats from ground stations (ignored as vehicles).
    pub gcs_heartbeats: u64,
    /// Mission-protocol messages forwarded to the transfer.
    pub mission_messages: u64,
    /// Mission-protocol messages dropped because the queue was full.
    pub queue_overflow: u64,
}

/// The live counters, shared by the reception task and the [`crate::link::Link`].
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub(crate) frames: AtomicU64,
    pub(crate) signed_without_key: AtomicU64,
    pub(crate) dropped_unsigned: AtomicU64,
    pub(crate) dropped_bad_signature: AtomicU64,
    pub(crate) dropped_replay: AtomicU64,
    pub(crate) undecodable: AtomicU64,
    pub(crate) gcs_heartbeats: AtomicU64,
    pub(crate) mission_messages: AtomicU64,
    pub(crate) queue_overflow: AtomicU64,
}

impl Counters {
    /// The counters now.
    pub(crate) fn snapshot(&self) -> LinkStats {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        LinkStats {
            frames: g(&self.frames),
            signed_without_key: g(&self.signed_without_key),
            dropped_unsigned: g(&self.dropped_unsigned),
            dropped_bad_signature: g(&self.dropped_bad_signature),
            dropped_replay: g(&self.dropped_replay),
            undecodable: g(&self.undecodable),
            gcs_heartbeats: g(&self.gcs_heartbeats),
            mission_messages: g(&self.mission_messages),
            queue_overflow: g(&self.queue_overflow),
        }
    }
}

/// Adds one to a counter.
pub(crate) fn bump(a: &AtomicU64) {
    a.fetch_add(1, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_counter_lands_in_its_field() {
        let c = Counters::default();
        bump(&c.frames);
        bump(&c.frames);
        bump(&c.dropped_replay);
        bump(&c.queue_overflow);
        let s = c.snapshot();
        assert_eq!(
            s,
            LinkStats {
                frames: 2,
                dropped_replay: 1,
                queue_overflow: 1,
                ..LinkStats::default()
            }
        );
    }
}
