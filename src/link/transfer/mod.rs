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
//! Timing (see [`TransferConfig`]): a transfer gives up when it made no
//! progress for `timeout × (retries + 1)` (`timeout` default 1500 ms, the
//! spec's recommendation), with `count_retries` (5) while the transfer is being
//! opened and `item_retries` (10) once items flow. Within that window the last
//! message is sent again after the resend timeout: by default (`adaptive`) the
//! timeout measured from the round trips (`timer.rs`: RFC 6298's SRTT/RTTVAR,
//! RTO = SRTT + 4·RTTVAR in `[rto_floor, timeout]`, Karn's rule), so that a lost
//! datagram costs a round trip rather than seconds; with `adaptive = false`
//! the fixed `timeout` (and `item_timeout`, 250 ms, for a missing item of a
//! download) as the spec describes.
//!
//! Adaptive uploads also *probe ahead*: when the request after item `k` does
//! not come within the RTO, item `k` is sent again together with the next
//! item not yet sent. The vehicle either lost item `k` (it takes the resend), or
//! it has `k` and its request was lost (it takes the next item as the one it
//! expects), or it expects an earlier one (and re-requests that one at once,
//! as ArduPilot and PX4 do for an out-of-sequence item); a lost request then
//! costs a round trip instead of the vehicle's own 1.5 s re-request timer.
//!
//! Restarts: when the vehicle ends a transfer with `MISSION_ACK`
//! `MAV_MISSION_OPERATION_CANCELLED` (or `MAV_MISSION_ERROR` once items flow)
//! — its own timeouts ran out — the whole transfer is opened again, at most
//! `max_restarts` (3) times; each restart is reported ([`Transfer::restarts`],
//! [`Restart`]).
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

pub use crate::link::codec::RawItem;
use timer::{RetryTimer, Rto, TickAction};

/// Timeouts and retries of a mission transfer.
///
/// Defaults: adaptive resend timeouts (RTO floor 20 ms, ceiling `timeout`),
/// at most 3 restarts, and `timeout` 1500 ms and `count_retries` 5 (the mission spec's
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
    /// Resend after the measured round-trip timeout (and probe ahead during
    /// uploads) instead of the fixed `timeout` / `item_timeout`.
    pub adaptive: bool,
    /// The lowest adaptive resend timeout (default 20 ms). It binds only on
    /// fast links (a radio's round trip is tens of milliseconds): through the
    /// fake autopilot on localhost (round trips of 0.3–2 ms) with 30 % loss
    /// each way, paper-fig3's upload + verification took a median 2.7 s with
    /// 20 ms and 6.1 s with 50 ms (`benches/upload.rs`, seeds 1–5). A resend
    /// that was not needed costs a duplicate the vehicle ignores.
    pub rto_floor: Duration,
    /// A round trip measured earlier on the same link (e.g. by the upload before
    /// a verification download): the estimator starts from it.
    pub rtt_hint: Option<Duration>,
    /// Whole-transfer restarts when the vehicle cancels or errors mid-transfer.
    pub max_restarts: u32,
}

impl Default for TransferConfig {
    fn default() -> Self {
        Self {
            timeout: Duration::from_millis(1500),
            item_timeout: Duration::from_millis(250),
            count_retries: 5,
            item_retries: 10,
            own_system: 255,
            adaptive: true,
            rto_floor: Duration::from_millis(20),
            rtt_hint: None,
            max_restarts: 3,
        }
    }
}

impl TransferConfig {
    /// How long a phase may go without progress: `timeout × (retries + 1)`.
    fn patience(&self, retries: u32) -> Duration {
        self.timeout.saturating_mul(retries.saturating_add(1))
    }

    /// The spec's fixed timings (no RTT estimate, no probing ahead), as
    /// before adaptive timeouts.
    pub fn fixed() -> Self {
        Self {
            adaptive: false,
            ..Self::default()
        }
    }
}

/// A whole-transfer restart after the vehicle ended the transfer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restart {
    /// 1 for the first restart.
    pub attempt: u32,
    /// The most restarts allowed.
    pub max: u32,
    /// The vehicle's `MISSION_ACK` result that ended the previous attempt.
    pub cause: MavMissionResult,
    /// Items done when the previous attempt ended.
    pub done: usize,
}

impl fmt::Display for Restart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the vehicle ended the transfer after {} item(s) with MISSION_ACK {:?}: restart {} of {}",
            self.done, self.cause, self.attempt, self.max
        )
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
    /// Upload: items sent ahead of a request (probing after a lost request).
    pub probes: u32,
    /// Round-trip samples taken (Karn's rule: none from resent requests).
    pub rtt_samples: u32,
    /// The smoothed round trip at the end, once measured.
    pub srtt: Option<Duration>,
    /// Whole-transfer restarts after the vehicle cancelled or errored.
    pub restarts: u32,
    /// Items whose command or frame the dialect does not know (kept as raw numbers).
    pub unknown_items: u32,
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
    /// Feed one `MISSION_ITEM_INT` / `MISSION_ITEM` that the dialect cannot
    /// decode (unknown command, frame or mission type), as raw numbers; only a
    /// download takes it.
    fn on_raw_item(&mut self, header: &MavHeader, raw: &RawItem, now: Duration) -> Vec<MavMessage> {
        let _ = (header, raw, now);
        Vec::new()
    }
    /// When the next resend or give-up is due (a driver may sleep until then);
    /// `None` when nothing is pending.
    fn next_deadline(&self) -> Option<Duration> {
        None
    }
    /// The restarts so far, the latest last.
    fn restarts(&self) -> &[Restart] {
        &[]
    }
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

/// The estimator for `cfg`: floor `rto_floor`, ceiling `timeout`, seeded
/// with `rtt_hint`.
fn new_rto(cfg: &TransferConfig) -> Rto {
    let mut rto = Rto::new(cfg.rto_floor, cfg.timeout);
    if let Some(r) = cfg.rtt_hint {
        rto.sample(r);
    }
    rto
}

/// Whether a vehicle's `MISSION_ACK` `result` ends a transfer because of the
/// vehicle's own timeouts or trouble (a restart may help), as opposed to a
/// refusal of the mission.
fn restartable(result: MavMissionResult, items_flowing: bool) -> bool {
    result == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
        || (items_flowing && result == MavMissionResult::MAV_MISSION_ERROR)
}

/// The bookkeeping every machine keeps: whom it talks to, its timer and counters.
#[derive(Debug, Clone)]
struct Core {
    target_system: u8,
    target_component: u8,
    cfg: TransferConfig,
    timer: RetryTimer,
    rto: Rto,
    stats: TransferStats,
    heard: bool,
    restarts: Vec<Restart>,
}

impl Core {
    fn new(target_system: u8, target_component: u8, cfg: TransferConfig) -> Self {
        Self {
            target_system,
            target_component,
            cfg,
            timer: RetryTimer::default(),
            rto: new_rto(&cfg),
            stats: TransferStats::default(),
            heard: false,
            restarts: Vec::new(),
        }
    }

    /// A round-trip sample (Karn's rule is the caller's: only from exchanges
    /// sent once).
    fn rtt_sample(&mut self, r: Duration) {
        self.rto.sample(r);
        self.stats.rtt_samples += 1;
        self.stats.srtt = self.rto.srtt();
    }

    /// Whether another restart is allowed; records it when so.
    fn try_restart(&mut self, cause: MavMissionResult, done: usize) -> bool {
        let attempt = self.restarts.len() as u32 + 1;
        if attempt > self.cfg.max_restarts {
            return false;
        }
        tracing::debug!("transfer restart {attempt}: vehicle sent {cause:?} after {done} items");
        self.restarts.push(Restart {
            attempt,
            max: self.cfg.max_restarts,
            cause,
            done,
        });
        self.stats.restarts = attempt;
        true
    }

    /// When the clock next has something to do, for `retries`.
    fn next_event(&self, retries: u32) -> Duration {
        self.timer.next_event(self.cfg.patience(retries))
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

    /// Real progress: restart the patience window and the resend timer
    /// (`fixed` is the interval without adaptive timeouts).
    fn progress(&mut self, now: Duration, fixed: Duration) {
        self.timer.progress(now, fixed);
        let interval = self.interval(fixed, 0);
        self.timer.answered(now, interval);
    }

    /// We sent something in answer: restart the resend timer only.
    fn answered(&mut self, now: Duration, fixed: Duration) {
        let interval = self.interval(fixed, self.timer.resends_since_progress());
        self.timer.answered(now, interval);
    }

    /// The resend interval after `resends` resends without progress: the
    /// backed-off RTO once a round trip was measured (adaptive); before that
    /// `fixed` or RFC 6298's initial 1 s, whichever is shorter; `fixed` when
    /// not adaptive.
    fn interval(&self, fixed: Duration, resends: u32) -> Duration {
        match (self.cfg.adaptive, self.rto.srtt()) {
            (true, Some(_)) => self.rto.backed_off(resends),
            (true, None) => fixed.min(self.rto.current()),
            (false, _) => fixed,
        }
    }

    /// The clock: resend after the interval, give up after
    /// `timeout × (retries + 1)` without progress.
    fn tick(&mut self, now: Duration, fixed: Duration, retries: u32) -> TickAction {
        let next = self.timer.resends_since_progress().saturating_add(1);
        let interval = self.interval(fixed, next);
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
