//! [`LinkError`]: every failure of the link layer, with the binary's exit code.

use crate::link::address::AddressError;
use crate::link::operation::Operation;
use crate::link::transfer::TransferError;

/// Errors of the link layer. [`LinkError::exit_code`] gives the binary's exit code.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The URL is not of a supported form, or names an address that cannot be
    /// used here (exit 2).
    #[error("{}", AddressError { url: url.clone(), reason: reason.clone() })]
    BadUrl {
        /// The URL as given.
        url: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The items cannot be sent as a mission (exit 2).
    #[error("invalid mission: {0}")]
    InvalidMission(String),
    /// Socket error (exit 4).
    #[error("link {url}: {source}")]
    Io {
        /// The link's URL.
        url: String,
        /// The socket error.
        #[source]
        source: std::io::Error,
    },
    /// No vehicle heartbeat in time (exit 4).
    #[error("no heartbeat from a vehicle at {url} within {secs} s{hint}")]
    NoHeartbeat {
        /// The link's URL.
        url: String,
        /// How long we waited.
        secs: f64,
        /// What the reception saw meanwhile (signing, other systems…), or empty.
        hint: String,
    },
    /// The connection closed under us (exit 4).
    #[error("link {url} closed during the {op}")]
    Closed {
        /// The link's URL.
        url: String,
        /// What was under way.
        op: Operation,
    },
    /// The whole link command ran past its `--deadline` (exit 4).
    #[error(
        "{command}: not finished within the deadline of {secs} s (--deadline bounds the whole \
         link command: connection, transfers, verification, commands)"
    )]
    Deadline {
        /// The command (`upload`, `download`, `clear`, `fly`…).
        command: &'static str,
        /// The deadline.
        secs: f64,
    },
    /// The vehicle stopped answering; retries exhausted (exit 4).
    #[error("{op} failed: {source}{hint}")]
    Timeout {
        /// What was under way.
        op: Operation,
        /// What the transfer was waiting for.
        #[source]
        source: TransferError,
        /// The likely cause (link lost, signing), or empty.
        hint: String,
    },
    /// The vehicle refused: NACK with a MAV_MISSION_RESULT, request out of range,
    /// ack too early (exit 5).
    #[error("{op} failed: {source}")]
    Rejected {
        /// What was under way.
        op: Operation,
        /// How the vehicle refused.
        #[source]
        source: TransferError,
    },
    /// The vehicle holds a different number of items than uploaded (exit 5).
    #[error("verification failed: the vehicle holds {on_vehicle} items, {uploaded} were uploaded")]
    VerifyCount {
        /// Items uploaded.
        uploaded: usize,
        /// Items read back.
        on_vehicle: usize,
    },
    /// The vehicle refused a command (`COMMAND_ACK` other than ACCEPTED) (exit 5).
    #[error("the vehicle refused {command}: {result}")]
    CommandRejected {
        /// The `MAV_CMD` name.
        command: String,
        /// The `MAV_RESULT` name.
        result: String,
    },
    /// No `COMMAND_ACK` for a command (exit 4).
    #[error("no COMMAND_ACK for {command} after {attempts} attempt(s) over {secs:.1} s")]
    CommandTimeout {
        /// The `MAV_CMD` name.
        command: String,
        /// Sends, the first one included.
        attempts: u32,
        /// Time waited in all.
        secs: f64,
    },
    /// The vehicle's position telemetry stopped during a flight (exit 4).
    #[error("no position telemetry from the vehicle for {secs:.1} s: link lost?")]
    TelemetryLost {
        /// Time without telemetry.
        secs: f64,
    },
    /// An item read back differs from the one uploaded (exit 5).
    #[error(
        "verification failed: item {seq} differs in {field}: uploaded {uploaded}, the vehicle holds {on_vehicle}"
    )]
    VerifyMismatch {
        /// The item's sequence number.
        seq: u16,
        /// The first field that differs.
        field: &'static str,
        /// The field's value as uploaded.
        uploaded: String,
        /// The field's value as read back.
        on_vehicle: String,
    },
}

impl From<AddressError> for LinkError {
    fn from(e: AddressError) -> Self {
        Self::BadUrl {
            url: e.url,
            reason: e.reason,
        }
    }
}

impl LinkError {
    /// 2: bad input (URL, mission); 4: link or timeout failure; 5: the vehicle
    /// rejected the mission or holds something else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::BadUrl { .. } | Self::InvalidMission(_) => 2,
            Self::Io { .. }
            | Self::NoHeartbeat { .. }
            | Self::Closed { .. }
            | Self::Timeout { .. }
            | Self::Deadline { .. }
            | Self::CommandTimeout { .. }
            | Self::TelemetryLost { .. } => 4,
            Self::Rejected { .. }
            | Self::VerifyCount { .. }
            | Self::VerifyMismatch { .. }
            | Self::CommandRejected { .. } => 5,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use mavlink::dialects::ardupilotmega::MavMissionResult;

    use super::*;
    use crate::link::address::LinkAddress;
    use crate::link::transfer::Waiting;

    #[test]
    fn exit_codes() {
        let timeout = TransferError::Timeout {
            waiting_for: Waiting::FirstRequest,
            resends: 5,
            waited: Duration::from_secs(9),
        };
        let cases: Vec<(LinkError, i32)> = vec![
            (
                LinkError::BadUrl {
                    url: "x".into(),
                    reason: "y".into(),
                },
                2,
            ),
            (LinkError::InvalidMission("m".into()), 2),
            (
                LinkError::Io {
                    url: "u".into(),
                    source: std::io::Error::other("boom"),
                },
                4,
            ),
            (
                LinkError::NoHeartbeat {
                    url: "u".into(),
                    secs: 5.0,
                    hint: String::new(),
                },
                4,
            ),
            (
                LinkError::Closed {
                    url: "u".into(),
                    op: Operation::Upload,
                },
                4,
            ),
            (
                LinkError::Timeout {
                    op: Operation::VerifyDownload,
                    source: timeout,
                    hint: String::new(),
                },
                4,
            ),
            (
                LinkError::Rejected {
                    op: Operation::Upload,
                    source: TransferError::Rejected {
                        result: MavMissionResult::MAV_MISSION_NO_SPACE,
                    },
                },
                5,
            ),
            (
                LinkError::Rejected {
                    op: Operation::Upload,
                    source: TransferError::RequestOutOfRange { seq: 9, count: 3 },
                },
                5,
            ),
            (
                LinkError::VerifyCount {
                    uploaded: 3,
                    on_vehicle: 2,
                },
                5,
            ),
            (
                LinkError::VerifyMismatch {
                    seq: 1,
                    field: "x",
                    uploaded: "1".into(),
                    on_vehicle: "2".into(),
                },
                5,
            ),
        ];
        for (e, code) in cases {
            assert_eq!(e.exit_code(), code, "{e}");
        }
    }

    #[test]
    fn messages_name_the_cause() {
        let e = LinkError::NoHeartbeat {
            url: "udpout:127.0.0.1:9".into(),
            secs: 2.5,
            hint: String::new(),
        };
        assert_eq!(
            e.to_string(),
            "no heartbeat from a vehicle at udpout:127.0.0.1:9 within 2.5 s"
        );
        let e = LinkError::Rejected {
            op: Operation::Upload,
            source: TransferError::Rejected {
                result: MavMissionResult::MAV_MISSION_NO_SPACE,
            },
        };
        assert_eq!(
            e.to_string(),
            "mission upload failed: vehicle answered MISSION_ACK MAV_MISSION_NO_SPACE \
             (mission items exceed storage space)"
        );
        let e = LinkError::Timeout {
            op: Operation::VerifyDownload,
            source: TransferError::Timeout {
                waiting_for: Waiting::Item { seq: 4 },
                resends: 30,
                waited: Duration::from_millis(16_500),
            },
            hint: String::new(),
        };
        assert_eq!(
            e.to_string(),
            "verification download failed: no MISSION_ITEM_INT 4 from the vehicle after 30 resend(s) over 16.5 s"
        );
    }

    #[test]
    fn bad_address_is_a_bad_url_with_the_same_message() {
        let a = "udp:1.2.3.4:5".parse::<LinkAddress>().unwrap_err();
        let text = a.to_string();
        let e = LinkError::from(a);
        assert!(matches!(e, LinkError::BadUrl { .. }), "{e}");
        assert_eq!(e.exit_code(), 2);
        assert_eq!(e.to_string(), text);
    }
}
