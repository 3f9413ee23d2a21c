//! The "why?" of a link failure: the hints added to a missing heartbeat or a
//! transfer timeout, from what the reception task counted (signing drops,
//! other systems, silence).

use std::collections::BTreeSet;
use std::time::Duration;

use crate::link::stats::LinkStats;

/// What the reception saw while waiting for the vehicle's first heartbeat.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct HeartbeatWait {
    /// The configured target system, if any.
    pub(crate) target_system: Option<u8>,
    /// The configured target component, if any.
    pub(crate) target_component: Option<u8>,
    /// Whether we sign (have a key).
    pub(crate) signing: bool,
    /// The counters.
    pub(crate) stats: LinkStats,
    /// Non-GCS senders heard.
    pub(crate) seen: BTreeSet<(u8, u8)>,
}

/// ` (hint; hint…)` for [`crate::link::LinkError::NoHeartbeat`], or empty.
pub(crate) fn no_heartbeat_hint(w: &HeartbeatWait) -> String {
    let s = &w.stats;
    let mut hints = Vec::new();
    if s.dropped_bad_signature > 0 {
        hints.push(format!(
            "{} frame(s) with a MAVLink 2 signature that does not match our key were dropped: is the signing key right?",
            s.dropped_bad_signature
        ));
    }
    if s.dropped_unsigned > 0 {
        hints.push(format!(
            "{} unsigned frame(s) were dropped because signing is on: does the vehicle use signing?",
            s.dropped_unsigned
        ));
    }
    if !w.seen.is_empty() && (w.target_system.is_some() || w.target_component.is_some()) {
        let list: Vec<String> = w.seen.iter().map(|(s, c)| format!("{s}/{c}")).collect();
        hints.push(format!(
            "heard non-GCS heartbeats from {} but the target is {}/{}",
            list.join(", "),
            w.target_system.map_or("any".into(), |v| v.to_string()),
            w.target_component.map_or("any".into(), |v| v.to_string()),
        ));
    }
    if s.gcs_heartbeats > 0 && w.seen.is_empty() {
        hints.push("only ground-station heartbeats were heard".into());
    }
    if s.frames == 0 {
        hints.push(if w.signing {
            "no MAVLink frame was received at all; a vehicle that requires MAVLink 2 signing \
             ignores us if the key does not match"
                .into()
        } else {
            "no MAVLink frame was received at all; a vehicle that requires MAVLink 2 signing \
             ignores unsigned messages: supply its signing key"
                .into()
        });
    }
    if hints.is_empty() {
        String::new()
    } else {
        format!(" ({})", hints.join("; "))
    }
}

/// The state of the link when a transfer timed out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TimeoutContext {
    /// The counters.
    pub(crate) stats: LinkStats,
    /// Time since the vehicle's last heartbeat.
    pub(crate) since_heartbeat: Duration,
    /// Whether we sign (have a key).
    pub(crate) signing: bool,
    /// Whether the vehicle's heartbeat was signed.
    pub(crate) vehicle_signed: bool,
    /// Whether the vehicle answered the mission protocol at all.
    pub(crate) heard: bool,
}

/// `; hint` for [`crate::link::LinkError::Timeout`], or empty: link lost, or
/// a signing mismatch.
pub(crate) fn timeout_hint(c: &TimeoutContext) -> String {
    let s = &c.stats;
    if c.since_heartbeat > Duration::from_millis(3500) {
        format!(
            "; no heartbeat from the vehicle for {:.1} s either: link lost?",
            c.since_heartbeat.as_secs_f64()
        )
    } else if !c.signing && (c.vehicle_signed || s.signed_without_key > 0) {
        "; the vehicle signs its MAVLink 2 messages and probably ignores unsigned ones: \
         supply its signing key"
            .to_string()
    } else if c.signing && s.dropped_bad_signature > 0 && !c.heard {
        format!(
            "; {} frame(s) with a wrong MAVLink 2 signature were dropped: is the signing key right?",
            s.dropped_bad_signature
        )
    } else if !c.heard && !c.signing {
        "; the vehicle's heartbeats arrive but it never answered the mission protocol: \
         if it requires MAVLink 2 signing, supply its signing key"
            .to_string()
    } else if !c.heard {
        "; the vehicle's heartbeats arrive but it never answered the mission protocol: \
         does it use the same signing key?"
            .to_string()
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wait() -> HeartbeatWait {
        HeartbeatWait {
            target_system: None,
            target_component: None,
            signing: false,
            stats: LinkStats::default(),
            seen: BTreeSet::new(),
        }
    }

    #[test]
    fn silence_names_signing() {
        let h = no_heartbeat_hint(&wait());
        assert!(
            h.starts_with(" (no MAVLink frame was received at all"),
            "{h}"
        );
        assert!(h.ends_with("supply its signing key)"), "{h}");
    }

    #[test]
    fn wrong_target_and_wrong_key_named() {
        let w = HeartbeatWait {
            target_system: Some(3),
            signing: true,
            stats: LinkStats {
                frames: 9,
                dropped_bad_signature: 2,
                ..LinkStats::default()
            },
            seen: BTreeSet::from([(1, 1), (2, 1)]),
            ..wait()
        };
        assert_eq!(
            no_heartbeat_hint(&w),
            " (2 frame(s) with a MAVLink 2 signature that does not match our key were dropped: \
             is the signing key right?; heard non-GCS heartbeats from 1/1, 2/1 but the target is 3/any)"
        );
        let w = HeartbeatWait {
            stats: LinkStats {
                frames: 4,
                gcs_heartbeats: 4,
                ..LinkStats::default()
            },
            ..wait()
        };
        assert_eq!(
            no_heartbeat_hint(&w),
            " (only ground-station heartbeats were heard)"
        );
    }

    #[test]
    fn timeout_hints_in_order() {
        let c = TimeoutContext {
            stats: LinkStats::default(),
            since_heartbeat: Duration::from_millis(100),
            signing: false,
            vehicle_signed: false,
            heard: true,
        };
        assert_eq!(timeout_hint(&c), "");
        let lost = TimeoutContext {
            since_heartbeat: Duration::from_millis(4200),
            ..c
        };
        assert_eq!(
            timeout_hint(&lost),
            "; no heartbeat from the vehicle for 4.2 s either: link lost?"
        );
        let signs = TimeoutContext {
            vehicle_signed: true,
            ..c
        };
        assert!(timeout_hint(&signs).contains("supply its signing key"));
        let wrong_key = TimeoutContext {
            signing: true,
            heard: false,
            stats: LinkStats {
                dropped_bad_signature: 3,
                ..LinkStats::default()
            },
            ..c
        };
        assert!(timeout_hint(&wrong_key).contains("3 frame(s) with a wrong MAVLink 2 signature"));
        let deaf = TimeoutContext { heard: false, ..c };
        assert!(timeout_hint(&deaf).contains("never answered the mission protocol"));
    }
}
