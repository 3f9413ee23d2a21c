//! The MAVLink mission protocol as state machines that do no I/O.
//!
//! Each machine ([`Upload`], [`Download`], [`Clear`]) is fed decoded messages
//! ([`Transfer::on_message`]) and clock ticks ([`Transfer::on_tick`]) and answers
//! with the messages to send. Time is a [`Duration`] since an arbitrary start that
//! the caller chooses (the tokio driver uses the transfer's start, tests a fake
//! clock), so the whole protocol — retries and timeouts included — is testable
//! without sockets.
//!
//! Protocol facts followed here (mavlink.io "Mission Protocol"):
//! - upload: `MISSION_COUNT` → the vehicle pulls each item with
//!   `MISSION_REQUEST_INT` (or the deprecated `MISSION_REQUEST`, which is still
//!   answered with `MISSION_ITEM_INT`, as QGroundControl does) → `MISSION_ACK`;
//! - download: `MISSION_REQUEST_LIST` → `MISSION_COUNT` → we pull each item with
//!   `MISSION_REQUEST_INT` → we send `MISSION_ACK(ACCEPTED)`;
//! - clear: `MISSION_CLEAR_ALL` → `MISSION_ACK`.
//!
//! Timing (see [`TransferConfig`]): after `timeout` (default 1500 ms, the spec's
//! recommendation) without an answer the last message is sent again; a transfer
//! gives up when it made no progress for `timeout × (retries + 1)`, with
//! `count_retries` (5) while the transfer is being opened and `item_retries` (10)
//! once items flow. During a download a missing item is re-requested sooner,
//! after `item_timeout` (250 ms, the spec's item timeout), without shortening
//! that patience.
//!
//! Only messages from the target system/component, with `mission_type` 0
//! (`MAV_MISSION_TYPE_MISSION`) and addressed to us (or broadcast) count;
//! everything else is ignored.
//!
//! This file holds what the machines share (configuration, outcome, the
//! [`Transfer`] trait and the bookkeeping); `timer.rs` the resend/give-up clock;
//! `upload.rs`, `download.rs` and `clear.rs` one machine each.

use std::fmt;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA,
};
use mavlink::MavHeader;

mod clear;
mod download;
mod timer;
mod upload;

#[cfg(test)]
mod tests;

pub use clear::Clear;
pub use download::Download;
pub use upload::Upload;

use timer::{RetryTimer, TickAction};

/// Timeouts and retries of a mission transfer.
///
/// Defaults: `timeout` 1500 ms and `count_retries` 5 (the mission spec's
/// recommendation, and QGroundControl's passive wait with its retry count), and
/// `item_retries` 10 once items flow — a long mission over a lossy radio loses
/// the same item several times in a row far more often than a short one, and
/// the vehicle keeps its own retry timer anyway, so more patience mid-transfer
/// costs nothing. `item_timeout` 250 ms is the spec's "between items" timeout,
/// used (like QGroundControl's shorter active-retry timer) to re-request a
/// missing item during a download; it does not shorten the patience, which
/// stays `timeout × (retries + 1)` without progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TransferConfig {
    /// Time without an answer after which the last message is sent again.
    pub timeout: Duration,
    /// Download only: time to wait for a requested item before re-requesting it.
    pub item_timeout: Duration,
    /// Resends while opening the transfer (`MISSION_COUNT`, `MISSION_REQUEST_LIST`,
    /// `MISSION_CLEAR_ALL`) before giving up.
    pub count_retries: u32,
    /// Resends without progress once items flow (including the wait for the final
    /// `MISSION_ACK` of an upload) before giving up.
    pub item_retries: u32,
    /// Our own system id: messages addressed to another system are ignored
    /// (`target_system` 0, broadcast, is accepted).
    pub own_system: u8,
}

impl Default for TransferConfig {
    fn default() -> Self {
        Self {
            timeout: Duration::from_millis(1500),
            item_timeout: Duration::from_millis(250),
            count_retries: 5,
            item_retries: 10,
            own_system: 255,
        }
    }
}

impl TransferConfig {
    /// How long a phase may go without progress: `timeout × (retries + 1)`.
    fn patience(&self, retries: u32) -> Duration {
        self.timeout.saturating_mul(retries.saturating_add(1))
    }
}

/// The spec's description of a `MAV_MISSION_RESULT` (its `Debug` form is the
/// spec name, e.g. `MAV_MISSION_NO_SPACE`).
pub fn describe_result(result: MavMissionResult) -> &'static str {
    use MavMissionResult::*;
    match result {
        MAV_MISSION_ACCEPTED => "mission accepted",
        MAV_MISSION_ERROR => "generic error / not accepting mission commands at all right now",
        MAV_MISSION_UNSUPPORTED_FRAME => "coordinate frame is not supported",
        MAV_MISSION_UNSUPPORTED => "command is not supported",
        MAV_MISSION_NO_SPACE => "mission items exceed storage space",
        MAV_MISSION_INVALID => "one of the parameters has an invalid value",
        MAV_MISSION_INVALID_PARAM1 => "param1 has an invalid value",
        MAV_MISSION_INVALID_PARAM2 => "param2 has an invalid value",
        MAV_MISSION_INVALID_PARAM3 => "param3 has an invalid value",
        MAV_MISSION_INVALID_PARAM4 => "param4 has an invalid value",
        MAV_MISSION_INVALID_PARAM5_X => "x / param5 has an invalid value",
        MAV_MISSION_INVALID_PARAM6_Y => "y / param6 has an invalid value",
        MAV_MISSION_INVALID_PARAM7 => "z / param7 has an invalid value",
        MAV_MISSION_INVALID_SEQUENCE => "mission item received out of sequence",
        MAV_MISSION_DENIED => "not accepting any mission commands from this communication partner",
        MAV_MISSION_OPERATION_CANCELLED => "current mission operation cancelled",
    }
}

/// What a transfer was waiting for when it gave up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waiting {
    /// Upload: the first `MISSION_REQUEST_INT` after `MISSION_COUNT`.
    FirstRequest,
    /// Upload: the request following item `after`.
    NextRequest {
        /// The last item sent.
        after: u16,
    },
    /// Upload: the final `MISSION_ACK` after every item was sent.
    FinalAck,
    /// Download: `MISSION_COUNT` after `MISSION_REQUEST_LIST`.
    Count,
    /// Download: item `seq`.
    Item {
        /// The item requested.
        seq: u16,
    },
    /// Clear: `MISSION_ACK` after `MISSION_CLEAR_ALL`.
    ClearAck,
}

impl fmt::Display for Waiting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::FirstRequest => {
                f.write_str("MISSION_REQUEST_INT for item 0 (answer to MISSION_COUNT)")
            }
            Self::NextRequest { after } => {
                write!(f, "MISSION_REQUEST_INT for the item after {after}")
            }
            Self::FinalAck => f.write_str("final MISSION_ACK (every item was sent)"),
            Self::Count => f.write_str("MISSION_COUNT (answer to MISSION_REQUEST_LIST)"),
            Self::Item { seq } => write!(f, "MISSION_ITEM_INT {seq}"),
            Self::ClearAck => f.write_str("MISSION_ACK (answer to MISSION_CLEAR_ALL)"),
        }
    }
}

/// Why a transfer failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransferError {
    /// Nothing useful arrived within the retries.
    #[error("no {waiting_for} from the vehicle after {resends} resend(s) over {:.1} s", waited.as_secs_f64())]
    Timeout {
        /// The answer that never came.
        waiting_for: Waiting,
        /// Messages sent again since the last progress.
        resends: u32,
        /// Time since the last progress.
        waited: Duration,
    },
    /// The vehicle answered with a `MISSION_ACK` other than `MAV_MISSION_ACCEPTED`.
    #[error("vehicle answered MISSION_ACK {result:?} ({})", describe_result(*result))]
    Rejected {
        /// The ack's `MAV_MISSION_RESULT`.
        result: MavMissionResult,
    },
    /// The vehicle requested an item past the end of the mission.
    #[error(
        "vehicle requested item {seq} of a {count}-item mission (MAV_MISSION_INVALID_SEQUENCE)"
    )]
    RequestOutOfRange {
        /// The item requested.
        seq: u16,
        /// Items in the mission.
        count: u16,
    },
    /// `MISSION_ACK(ACCEPTED)` before every item was requested at least once.
    #[error(
        "vehicle sent MISSION_ACK MAV_MISSION_ACCEPTED after requesting only {requested} of \
         {count} items (ack too early): it did not get the whole mission"
    )]
    AckTooEarly {
        /// Distinct items requested.
        requested: u16,
        /// Items in the mission.
        count: u16,
    },
    /// The items cannot be sent as a mission (bad sequence numbers, unknown command…).
    #[error("invalid mission: {0}")]
    InvalidMission(String),
}

/// Counters of what happened during a transfer (for logs and reports).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TransferStats {
    /// Messages produced for sending, resends included.
    pub sent: u32,
    /// Messages sent again after a timeout.
    pub resends: u32,
    /// Requests or items that arrived again (answered or ignored).
    pub duplicates: u32,
    /// Tolerated `MISSION_ACK(MAV_MISSION_INVALID_SEQUENCE)` during a transfer.
    pub stray_acks: u32,
    /// Legacy `MISSION_REQUEST` / `MISSION_ITEM` messages handled.
    pub legacy: u32,
    /// Messages ignored (other sender, other mission type, not addressed to us…).
    pub ignored: u32,
}

/// The interface shared by the three machines, for a generic driver.
pub trait Transfer {
    /// What a successful transfer yields.
    type Output;
    /// Open the transfer; returns the first message(s). Calling it again does nothing.
    fn start(&mut self, now: Duration) -> Vec<MavMessage>;
    /// Feed one received message with its header.
    fn on_message(
        &mut self,
        header: &MavHeader,
        msg: &MavMessage,
        now: Duration,
    ) -> Vec<MavMessage>;
    /// Let time pass: resends and timeouts happen here.
    fn on_tick(&mut self, now: Duration) -> Vec<MavMessage>;
    /// `Some` once finished; stays the same from then on.
    fn outcome(&self) -> Option<&Result<Self::Output, TransferError>>;
    /// Takes the outcome out (the machine then reports `None`).
    fn take_outcome(&mut self) -> Option<Result<Self::Output, TransferError>>;
    /// `(done, total)`: items requested by the vehicle (upload) or received (download).
    fn progress(&self) -> (usize, usize);
    /// Counters so far.
    fn stats(&self) -> TransferStats;
    /// Whether any mission-protocol message from the target arrived.
    fn heard_from_target(&self) -> bool;
}

/// `MISSION_ACK` with `result` for the flight mission, addressed to the target.
pub fn ack_message(
    target_system: u8,
    target_component: u8,
    result: MavMissionResult,
) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system,
        target_component,
        mavtype: result,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

/// The message's MAVLink name, for logs.
pub fn msg_name(msg: &MavMessage) -> &'static str {
    use mavlink::Message;
    msg.message_name()
}

/// The bookkeeping every machine keeps: whom it talks to, its timer and counters.
#[derive(Debug, Clone)]
struct Core {
    target_system: u8,
    target_component: u8,
    cfg: TransferConfig,
    timer: RetryTimer,
    stats: TransferStats,
    heard: bool,
}

impl Core {
    fn new(target_system: u8, target_component: u8, cfg: TransferConfig) -> Self {
        Self {
            target_system,
            target_component,
            cfg,
            timer: RetryTimer::default(),
            stats: TransferStats::default(),
            heard: false,
        }
    }

    /// From the target system/component?
    fn is_from_target(&mut self, header: &MavHeader) -> bool {
        let ok = header.system_id == u32::from(self.target_system)
            && header.component_id == self.target_component;
        if !ok {
            self.stats.ignored += 1;
        }
        ok
    }

    /// A mission message of ours: mission type 0 and addressed to us (or broadcast).
    fn relevant(&mut self, target_system: u8, mission_type: MavMissionType) -> bool {
        let ok = mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION
            && (target_system == 0 || target_system == self.cfg.own_system);
        if ok {
            self.heard = true;
        } else {
            self.stats.ignored += 1;
        }
        ok
    }

    /// Real progress: restart the patience window and the resend timer.
    fn progress(&mut self, now: Duration, interval: Duration) {
        self.timer.progress(now, interval);
    }

    /// We sent something in answer: restart the resend timer only.
    fn answered(&mut self, now: Duration, interval: Duration) {
        self.timer.answered(now, interval);
    }

    /// The clock: resend every `interval`, give up after `retries` resends
    /// without progress.
    fn tick(&mut self, now: Duration, interval: Duration, retries: u32) -> TickAction {
        let action = self.timer.tick(now, interval, self.cfg.patience(retries));
        if action == TickAction::Resend {
            self.stats.resends += 1;
        }
        action
    }

    /// The timeout error when giving up at `now`.
    fn timeout(&self, waiting_for: Waiting, now: Duration) -> TransferError {
        TransferError::Timeout {
            waiting_for,
            resends: self.timer.resends_since_progress(),
            waited: self.timer.since_progress(now),
        }
    }

    /// A `MISSION_ACK` with `result` to the target.
    fn ack(&self, result: MavMissionResult) -> MavMessage {
        ack_message(self.target_system, self.target_component, result)
    }

    /// Counts `msgs` as sent and hands them out.
    fn out(&mut self, msgs: Vec<MavMessage>) -> Vec<MavMessage> {
        self.stats.sent += msgs.len() as u32;
        msgs
    }
}
