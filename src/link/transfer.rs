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

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use std::fmt;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA,
    MISSION_COUNT_DATA, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA,
};
use mavlink::{MavHeader, MavlinkVersion, MessageData};

use crate::mission::MissionItem;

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

/// `MAV_MISSION_RESULT`, as carried by `MISSION_ACK`. `Display` prints the spec
/// name (`MAV_MISSION_NO_SPACE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MissionResult {
    Accepted,
    Error,
    UnsupportedFrame,
    Unsupported,
    NoSpace,
    Invalid,
    InvalidParam1,
    InvalidParam2,
    InvalidParam3,
    InvalidParam4,
    InvalidParam5X,
    InvalidParam6Y,
    InvalidParam7,
    InvalidSequence,
    Denied,
    OperationCancelled,
}

impl MissionResult {
    /// Every value, in spec order (the index is the wire value).
    pub const ALL: [MissionResult; 16] = [
        Self::Accepted,
        Self::Error,
        Self::UnsupportedFrame,
        Self::Unsupported,
        Self::NoSpace,
        Self::Invalid,
        Self::InvalidParam1,
        Self::InvalidParam2,
        Self::InvalidParam3,
        Self::InvalidParam4,
        Self::InvalidParam5X,
        Self::InvalidParam6Y,
        Self::InvalidParam7,
        Self::InvalidSequence,
        Self::Denied,
        Self::OperationCancelled,
    ];

    /// The numeric value on the wire.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// From the numeric wire value, `None` if the spec does not define it.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(usize::from(code)).copied()
    }

    /// The spec name, e.g. `MAV_MISSION_NO_SPACE`.
    pub fn spec_name(self) -> &'static str {
        match self {
            Self::Accepted => "MAV_MISSION_ACCEPTED",
            Self::Error => "MAV_MISSION_ERROR",
            Self::UnsupportedFrame => "MAV_MISSION_UNSUPPORTED_FRAME",
            Self::Unsupported => "MAV_MISSION_UNSUPPORTED",
            Self::NoSpace => "MAV_MISSION_NO_SPACE",
            Self::Invalid => "MAV_MISSION_INVALID",
            Self::InvalidParam1 => "MAV_MISSION_INVALID_PARAM1",
            Self::InvalidParam2 => "MAV_MISSION_INVALID_PARAM2",
            Self::InvalidParam3 => "MAV_MISSION_INVALID_PARAM3",
            Self::InvalidParam4 => "MAV_MISSION_INVALID_PARAM4",
            Self::InvalidParam5X => "MAV_MISSION_INVALID_PARAM5_X",
            Self::InvalidParam6Y => "MAV_MISSION_INVALID_PARAM6_Y",
            Self::InvalidParam7 => "MAV_MISSION_INVALID_PARAM7",
            Self::InvalidSequence => "MAV_MISSION_INVALID_SEQUENCE",
            Self::Denied => "MAV_MISSION_DENIED",
            Self::OperationCancelled => "MAV_MISSION_OPERATION_CANCELLED",
        }
    }

    /// The spec's description of the value.
    pub fn description(self) -> &'static str {
        match self {
            Self::Accepted => "mission accepted",
            Self::Error => "generic error / not accepting mission commands at all right now",
            Self::UnsupportedFrame => "coordinate frame is not supported",
            Self::Unsupported => "command is not supported",
            Self::NoSpace => "mission items exceed storage space",
            Self::Invalid => "one of the parameters has an invalid value",
            Self::InvalidParam1 => "param1 has an invalid value",
            Self::InvalidParam2 => "param2 has an invalid value",
            Self::InvalidParam3 => "param3 has an invalid value",
            Self::InvalidParam4 => "param4 has an invalid value",
            Self::InvalidParam5X => "x / param5 has an invalid value",
            Self::InvalidParam6Y => "y / param6 has an invalid value",
            Self::InvalidParam7 => "z / param7 has an invalid value",
            Self::InvalidSequence => "mission item received out of sequence",
            Self::Denied => "not accepting any mission commands from this communication partner",
            Self::OperationCancelled => "current mission operation cancelled",
        }
    }

    /// From the `mavlink` crate's enum.
    pub fn from_mav(result: MavMissionResult) -> Self {
        // The crate's enum has exactly the spec's 16 values, 0..=15.
        Self::from_code(result as u8).unwrap_or(Self::Error)
    }

    /// To the `mavlink` crate's enum.
    pub fn to_mav(self) -> MavMissionResult {
        match self {
            Self::Accepted => MavMissionResult::MAV_MISSION_ACCEPTED,
            Self::Error => MavMissionResult::MAV_MISSION_ERROR,
            Self::UnsupportedFrame => MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
            Self::Unsupported => MavMissionResult::MAV_MISSION_UNSUPPORTED,
            Self::NoSpace => MavMissionResult::MAV_MISSION_NO_SPACE,
            Self::Invalid => MavMissionResult::MAV_MISSION_INVALID,
            Self::InvalidParam1 => MavMissionResult::MAV_MISSION_INVALID_PARAM1,
            Self::InvalidParam2 => MavMissionResult::MAV_MISSION_INVALID_PARAM2,
            Self::InvalidParam3 => MavMissionResult::MAV_MISSION_INVALID_PARAM3,
            Self::InvalidParam4 => MavMissionResult::MAV_MISSION_INVALID_PARAM4,
            Self::InvalidParam5X => MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
            Self::InvalidParam6Y => MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y,
            Self::InvalidParam7 => MavMissionResult::MAV_MISSION_INVALID_PARAM7,
            Self::InvalidSequence => MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            Self::Denied => MavMissionResult::MAV_MISSION_DENIED,
            Self::OperationCancelled => MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
        }
    }
}

impl fmt::Display for MissionResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.spec_name())
    }
}

/// What a transfer was waiting for when it gave up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waiting {
    /// Upload: the first `MISSION_REQUEST_INT` after `MISSION_COUNT`.
    FirstRequest,
    /// Upload: the request following item `after`.
    NextRequest { after: u16 },
    /// Upload: the final `MISSION_ACK` after every item was sent.
    FinalAck,
    /// Download: `MISSION_COUNT` after `MISSION_REQUEST_LIST`.
    Count,
    /// Download: item `seq`.
    Item { seq: u16 },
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
        waiting_for: Waiting,
        /// Messages sent again since the last progress.
        resends: u32,
        /// Time since the last progress.
        waited: Duration,
    },
    /// The vehicle answered with a `MISSION_ACK` other than `MAV_MISSION_ACCEPTED`.
    #[error("vehicle answered MISSION_ACK {result} ({})", result.description())]
    Rejected { result: MissionResult },
    /// The vehicle requested an item past the end of the mission.
    #[error(
        "vehicle requested item {seq} of a {count}-item mission (MAV_MISSION_INVALID_SEQUENCE)"
    )]
    RequestOutOfRange { seq: u16, count: u16 },
    /// `MISSION_ACK(ACCEPTED)` before every item was requested at least once.
    #[error(
        "vehicle sent MISSION_ACK MAV_MISSION_ACCEPTED after requesting only {requested} of \
         {count} items (ack too early): it did not get the whole mission"
    )]
    AckTooEarly { requested: u16, count: u16 },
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

// ---------------------------------------------------------------------------
// Conversions between `MissionItem` and the wire messages.

fn mission_type_is_mission(t: MavMissionType) -> bool {
    t == MavMissionType::MAV_MISSION_TYPE_MISSION
}

/// `MISSION_ITEM_INT` for `item`, addressed to the target.
///
/// The `mavlink` crate stores command and frame as enums; the numeric values are
/// converted by decoding the wire payload, so exactly the values the dialect
/// (ardupilotmega, which includes common) knows are accepted.
pub fn item_to_message(
    item: &MissionItem,
    target_system: u8,
    target_component: u8,
) -> Result<MavMessage, TransferError> {
    let mut p = [0u8; MISSION_ITEM_INT_DATA::ENCODED_LEN];
    p[0..4].copy_from_slice(&item.param1.to_le_bytes());
    p[4..8].copy_from_slice(&item.param2.to_le_bytes());
    p[8..12].copy_from_slice(&item.param3.to_le_bytes());
    p[12..16].copy_from_slice(&item.param4.to_le_bytes());
    p[16..20].copy_from_slice(&item.x.to_le_bytes());
    p[20..24].copy_from_slice(&item.y.to_le_bytes());
    p[24..28].copy_from_slice(&item.z.to_le_bytes());
    p[28..30].copy_from_slice(&item.seq.to_le_bytes());
    p[30..32].copy_from_slice(&item.command.to_le_bytes());
    p[32] = target_system;
    p[33] = target_component;
    p[34] = item.frame;
    p[35] = item.current;
    p[36] = item.autocontinue;
    p[37] = item.mission_type;
    MISSION_ITEM_INT_DATA::deser(MavlinkVersion::V2, &p)
        .map(MavMessage::MISSION_ITEM_INT)
        .map_err(|e| {
            TransferError::InvalidMission(format!(
                "item {} (command {}, frame {}) cannot be encoded: {e}",
                item.seq, item.command, item.frame
            ))
        })
}

/// `MissionItem` from a `MISSION_ITEM_INT`.
pub fn item_from_int(d: &MISSION_ITEM_INT_DATA) -> MissionItem {
    MissionItem {
        seq: d.seq,
        frame: d.frame as u8,
        command: d.command as u16,
        current: d.current,
        autocontinue: d.autocontinue,
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: d.x,
        y: d.y,
        z: d.z,
        mission_type: d.mission_type as u8,
    }
}

/// Scale of x/y in `MISSION_ITEM_INT` relative to `MISSION_ITEM`'s floats:
/// degE7 for global frames, metres × 1e4 for local frames, unscaled otherwise
/// (e.g. `MAV_FRAME_MISSION`, where x/y are plain param5/param6).
fn int_scale(frame: u8) -> f64 {
    match frame {
        // GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT,
        // GLOBAL_TERRAIN_ALT, GLOBAL_TERRAIN_ALT_INT
        0 | 3 | 5 | 6 | 10 | 11 => 1e7,
        // LOCAL_NED, LOCAL_ENU, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED,
        // BODY_FRD, LOCAL_FRD, LOCAL_FLU
        1 | 4 | 7 | 8 | 9 | 12 | 20 | 21 => 1e4,
        _ => 1.0,
    }
}

fn scale_to_i32(v: f32, scale: f64) -> i32 {
    let s = (f64::from(v) * scale).round();
    if s.is_nan() {
        0
    } else {
        // `as` saturates at the i32 range.
        s as i32
    }
}

/// `MissionItem` from a legacy float `MISSION_ITEM` (x/y × 1e7 for global frames).
pub fn item_from_float(d: &MISSION_ITEM_DATA) -> MissionItem {
    let frame = d.frame as u8;
    let scale = int_scale(frame);
    MissionItem {
        seq: d.seq,
        frame,
        command: d.command as u16,
        current: d.current,
        autocontinue: d.autocontinue,
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: scale_to_i32(d.x, scale),
        y: scale_to_i32(d.y, scale),
        z: d.z,
        mission_type: d.mission_type as u8,
    }
}

fn ack(target_system: u8, target_component: u8, result: MissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system,
        target_component,
        mavtype: result.to_mav(),
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

// ---------------------------------------------------------------------------
// Shared bookkeeping.

#[derive(Debug)]
enum TickAction {
    Nothing,
    Resend,
    GiveUp,
}

#[derive(Debug, Clone)]
struct Core {
    target_system: u8,
    target_component: u8,
    cfg: TransferConfig,
    last_progress: Duration,
    resend_at: Duration,
    resends_since_progress: u32,
    stats: TransferStats,
    heard: bool,
}

impl Core {
    fn new(target_system: u8, target_component: u8, cfg: TransferConfig) -> Self {
        Self {
            target_system,
            target_component,
            cfg,
            last_progress: Duration::ZERO,
            resend_at: Duration::ZERO,
            resends_since_progress: 0,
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
        let ok = mission_type_is_mission(mission_type)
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
        self.last_progress = now;
        self.resends_since_progress = 0;
        self.resend_at = now.saturating_add(interval);
    }

    /// We sent something in answer: restart the resend timer only.
    fn answered(&mut self, now: Duration, interval: Duration) {
        self.resend_at = now.saturating_add(interval);
    }

    fn tick(&mut self, now: Duration, interval: Duration, retries: u32) -> TickAction {
        if now
            >= self
                .last_progress
                .saturating_add(self.cfg.patience(retries))
        {
            TickAction::GiveUp
        } else if now >= self.resend_at {
            self.resend_at = now.saturating_add(interval);
            self.resends_since_progress += 1;
            self.stats.resends += 1;
            TickAction::Resend
        } else {
            TickAction::Nothing
        }
    }

    fn timeout(&self, waiting_for: Waiting, now: Duration) -> TransferError {
        TransferError::Timeout {
            waiting_for,
            resends: self.resends_since_progress,
            waited: now.saturating_sub(self.last_progress),
        }
    }

    fn out(&mut self, msgs: Vec<MavMessage>) -> Vec<MavMessage> {
        self.stats.sent += msgs.len() as u32;
        msgs
    }
}

// ---------------------------------------------------------------------------
// Upload.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum UploadPhase {
    NotStarted,
    /// `MISSION_COUNT` sent, no request yet.
    Counting,
    /// At least one request answered.
    Items,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LastSent {
    Count,
    Item(u16),
}

/// Uploads a mission: `MISSION_COUNT`, answer requests, finish on `MISSION_ACK`.
#[derive(Debug, Clone)]
pub struct Upload {
    core: Core,
    items: Vec<MavMessage>,
    requested: Vec<bool>,
    n_requested: usize,
    phase: UploadPhase,
    last_sent: LastSent,
    outcome: Option<Result<(), TransferError>>,
}

impl Upload {
    /// Prepares the upload of `items` (seq must be 0, 1, 2… in order; mission
    /// type 0; at most 65 535 items; command and frame known to the dialect).
    pub fn new(
        items: &[MissionItem],
        target_system: u8,
        target_component: u8,
        cfg: TransferConfig,
    ) -> Result<Self, TransferError> {
        if items.len() > usize::from(u16::MAX) {
            return Err(TransferError::InvalidMission(format!(
                "{} items: the mission protocol carries at most {}",
                items.len(),
                u16::MAX
            )));
        }
        let mut wire = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            if usize::from(item.seq) != i {
                return Err(TransferError::InvalidMission(format!(
                    "item at position {i} has seq {}: sequence numbers must be 0, 1, 2… in order",
                    item.seq
                )));
            }
            if item.mission_type != 0 {
                return Err(TransferError::InvalidMission(format!(
                    "item {i} has mission_type {}: only flight missions (0) are uploaded",
                    item.mission_type
                )));
            }
            wire.push(item_to_message(item, target_system, target_component)?);
        }
        Ok(Self {
            core: Core::new(target_system, target_component, cfg),
            requested: vec![false; wire.len()],
            items: wire,
            n_requested: 0,
            phase: UploadPhase::NotStarted,
            last_sent: LastSent::Count,
            outcome: None,
        })
    }

    fn count(&self) -> u16 {
        self.items.len() as u16
    }

    fn count_message(&self) -> MavMessage {
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: self.count(),
            target_system: self.core.target_system,
            target_component: self.core.target_component,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        })
    }

    fn last_message(&self) -> MavMessage {
        match self.last_sent {
            LastSent::Count => self.count_message(),
            LastSent::Item(seq) => self.items[usize::from(seq)].clone(),
        }
    }

    fn waiting_for(&self) -> Waiting {
        match (self.phase, self.last_sent) {
            (UploadPhase::Items, _) if self.n_requested == self.items.len() => Waiting::FinalAck,
            (UploadPhase::Items, LastSent::Item(after)) => Waiting::NextRequest { after },
            _ => Waiting::FirstRequest,
        }
    }

    fn fail(&mut self, e: TransferError) {
        tracing::debug!("mission upload failed: {e}");
        self.outcome = Some(Err(e));
    }

    fn on_request(
        &mut self,
        seq: u16,
        target_system: u8,
        mission_type: MavMissionType,
        legacy: bool,
        now: Duration,
    ) -> Vec<MavMessage> {
        if !self.core.relevant(target_system, mission_type) {
            return Vec::new();
        }
        if legacy {
            self.core.stats.legacy += 1;
        }
        let count = self.count();
        if seq >= count {
            self.fail(TransferError::RequestOutOfRange { seq, count });
            let (ts, tc) = (self.core.target_system, self.core.target_component);
            return self
                .core
                .out(vec![ack(ts, tc, MissionResult::InvalidSequence)]);
        }
        let i = usize::from(seq);
        if self.requested[i] {
            self.core.stats.duplicates += 1;
            tracing::trace!("upload: item {seq} requested again");
            self.core.answered(now, self.core.cfg.timeout);
        } else {
            self.requested[i] = true;
            self.n_requested += 1;
            self.core.progress(now, self.core.cfg.timeout);
        }
        self.phase = UploadPhase::Items;
        self.last_sent = LastSent::Item(seq);
        let msg = self.items[i].clone();
        self.core.out(vec![msg])
    }

    fn on_ack(&mut self, d: &MISSION_ACK_DATA) -> Vec<MavMessage> {
        if !self.core.relevant(d.target_system, d.mission_type) {
            return Vec::new();
        }
        match MissionResult::from_mav(d.mavtype) {
            MissionResult::Accepted => {
                if self.n_requested == self.items.len() {
                    self.outcome = Some(Ok(()));
                } else {
                    let (requested, count) = (self.n_requested as u16, self.count());
                    self.fail(TransferError::AckTooEarly { requested, count });
                }
            }
            MissionResult::InvalidSequence => {
                // ArduPilot answers an item it did not expect (a duplicate or a late
                // resend) with this ack and carries on with the transfer.
                self.core.stats.stray_acks += 1;
                tracing::debug!(
                    "upload: tolerating a stray MISSION_ACK MAV_MISSION_INVALID_SEQUENCE"
                );
            }
            result => self.fail(TransferError::Rejected { result }),
        }
        Vec::new()
    }
}

impl Transfer for Upload {
    type Output = ();

    fn start(&mut self, now: Duration) -> Vec<MavMessage> {
        if self.phase != UploadPhase::NotStarted || self.outcome.is_some() {
            return Vec::new();
        }
        self.phase = UploadPhase::Counting;
        self.last_sent = LastSent::Count;
        self.core.progress(now, self.core.cfg.timeout);
        let msg = self.count_message();
        self.core.out(vec![msg])
    }

    fn on_message(
        &mut self,
        header: &MavHeader,
        msg: &MavMessage,
        now: Duration,
    ) -> Vec<MavMessage> {
        if self.outcome.is_some() || self.phase == UploadPhase::NotStarted {
            return Vec::new();
        }
        let mission_msg = matches!(
            msg,
            MavMessage::MISSION_REQUEST_INT(_)
                | MavMessage::MISSION_REQUEST(_)
                | MavMessage::MISSION_ACK(_)
        );
        if !mission_msg || !self.core.is_from_target(header) {
            return Vec::new();
        }
        match msg {
            MavMessage::MISSION_REQUEST_INT(d) => {
                self.on_request(d.seq, d.target_system, d.mission_type, false, now)
            }
            MavMessage::MISSION_REQUEST(d) => {
                self.on_request(d.seq, d.target_system, d.mission_type, true, now)
            }
            MavMessage::MISSION_ACK(d) => self.on_ack(d),
            _ => Vec::new(),
        }
    }

    fn on_tick(&mut self, now: Duration) -> Vec<MavMessage> {
        if self.outcome.is_some() || self.phase == UploadPhase::NotStarted {
            return Vec::new();
        }
        let retries = if self.phase == UploadPhase::Counting {
            self.core.cfg.count_retries
        } else {
            self.core.cfg.item_retries
        };
        match self.core.tick(now, self.core.cfg.timeout, retries) {
            TickAction::Nothing => Vec::new(),
            TickAction::Resend => {
                // MISSION_COUNT until the first request; then the last item sent
                // (if it was the last one and the final ack was lost, PX4
                // acknowledges the mission again).
                let msg = self.last_message();
                tracing::debug!("upload: timeout, resending {}", msg_name(&msg));
                self.core.out(vec![msg])
            }
            TickAction::GiveUp => {
                let e = self.core.timeout(self.waiting_for(), now);
                self.fail(e);
                let (ts, tc) = (self.core.target_system, self.core.target_component);
                self.core
                    .out(vec![ack(ts, tc, MissionResult::OperationCancelled)])
            }
        }
    }

    fn outcome(&self) -> Option<&Result<(), TransferError>> {
        self.outcome.as_ref()
    }

    fn take_outcome(&mut self) -> Option<Result<(), TransferError>> {
        self.outcome.take()
    }

    fn progress(&self) -> (usize, usize) {
        (self.n_requested, self.items.len())
    }

    fn stats(&self) -> TransferStats {
        self.core.stats
    }

    fn heard_from_target(&self) -> bool {
        self.core.heard
    }
}

// ---------------------------------------------------------------------------
// Download.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DownloadPhase {
    NotStarted,
    Listing,
    Items,
    Done,
}

/// Downloads the mission: `MISSION_REQUEST_LIST`, `MISSION_COUNT`, pull every item.
#[derive(Debug, Clone)]
pub struct Download {
    core: Core,
    phase: DownloadPhase,
    items: Vec<Option<MissionItem>>,
    count: usize,
    received: usize,
    /// The missing item currently requested.
    current: u16,
    outcome: Option<Result<Vec<MissionItem>, TransferError>>,
}

impl Download {
    /// Prepares the download of the target's flight mission.
    pub fn new(target_system: u8, target_component: u8, cfg: TransferConfig) -> Self {
        Self {
            core: Core::new(target_system, target_component, cfg),
            phase: DownloadPhase::NotStarted,
            items: Vec::new(),
            count: 0,
            received: 0,
            current: 0,
            outcome: None,
        }
    }

    fn list_message(&self) -> MavMessage {
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: self.core.target_system,
            target_component: self.core.target_component,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    }

    fn request_message(&self, seq: u16) -> MavMessage {
        MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: self.core.target_system,
            target_component: self.core.target_component,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    }

    /// First missing item at or after `from`, wrapping around.
    fn next_missing(&self, from: usize) -> Option<usize> {
        let n = self.items.len();
        (from..n)
            .chain(0..from.min(n))
            .find(|&i| self.items[i].is_none())
    }

    fn fail(&mut self, e: TransferError) {
        tracing::debug!("mission download failed: {e}");
        self.phase = DownloadPhase::Done;
        self.outcome = Some(Err(e));
    }

    fn finish(&mut self) -> Vec<MavMessage> {
        self.phase = DownloadPhase::Done;
        let items = std::mem::take(&mut self.items)
            .into_iter()
            .flatten()
            .collect();
        self.outcome = Some(Ok(items));
        let (ts, tc) = (self.core.target_system, self.core.target_component);
        self.core.out(vec![ack(ts, tc, MissionResult::Accepted)])
    }

    fn on_count(&mut self, d: &MISSION_COUNT_DATA, now: Duration) -> Vec<MavMessage> {
        if !self.core.relevant(d.target_system, d.mission_type) {
            return Vec::new();
        }
        match self.phase {
            DownloadPhase::Listing => {}
            DownloadPhase::Items
                if self.received == 0 && usize::from(d.count) != self.items.len() =>
            {
                tracing::debug!(
                    "download: count changed to {} before any item arrived",
                    d.count
                );
            }
            _ => {
                self.core.stats.duplicates += 1;
                return Vec::new();
            }
        }
        self.items = vec![None; usize::from(d.count)];
        self.count = usize::from(d.count);
        self.received = 0;
        self.current = 0;
        if d.count == 0 {
            return self.finish();
        }
        self.phase = DownloadPhase::Items;
        self.core.progress(now, self.core.cfg.item_timeout);
        let msg = self.request_message(0);
        self.core.out(vec![msg])
    }

    fn on_item(
        &mut self,
        item: MissionItem,
        target_system: u8,
        mission_type: MavMissionType,
        legacy: bool,
        now: Duration,
    ) -> Vec<MavMessage> {
        if !self.core.relevant(target_system, mission_type) {
            return Vec::new();
        }
        if self.phase != DownloadPhase::Items {
            self.core.stats.ignored += 1;
            return Vec::new();
        }
        if legacy {
            self.core.stats.legacy += 1;
        }
        let seq = usize::from(item.seq);
        if seq >= self.items.len() {
            tracing::debug!(
                "download: ignoring item {seq} beyond the count {}",
                self.items.len()
            );
            self.core.stats.ignored += 1;
            return Vec::new();
        }
        if self.items[seq].is_some() {
            self.core.stats.duplicates += 1;
            return Vec::new();
        }
        self.items[seq] = Some(item);
        self.received += 1;
        self.core.progress(now, self.core.cfg.item_timeout);
        if self.received == self.items.len() {
            return self.finish();
        }
        if self.items[usize::from(self.current)].is_none() {
            // An unsolicited item arrived; the one requested is still on its way.
            return Vec::new();
        }
        let next = self
            .next_missing(usize::from(self.current) + 1)
            .unwrap_or(0);
        self.current = next as u16;
        let msg = self.request_message(self.current);
        self.core.out(vec![msg])
    }

    fn on_ack(&mut self, d: &MISSION_ACK_DATA) -> Vec<MavMessage> {
        if !self.core.relevant(d.target_system, d.mission_type) {
            return Vec::new();
        }
        match MissionResult::from_mav(d.mavtype) {
            MissionResult::Accepted | MissionResult::InvalidSequence => {
                self.core.stats.stray_acks += 1;
            }
            result => self.fail(TransferError::Rejected { result }),
        }
        Vec::new()
    }
}

impl Transfer for Download {
    type Output = Vec<MissionItem>;

    fn start(&mut self, now: Duration) -> Vec<MavMessage> {
        if self.phase != DownloadPhase::NotStarted {
            return Vec::new();
        }
        self.phase = DownloadPhase::Listing;
        self.core.progress(now, self.core.cfg.timeout);
        let msg = self.list_message();
        self.core.out(vec![msg])
    }

    fn on_message(
        &mut self,
        header: &MavHeader,
        msg: &MavMessage,
        now: Duration,
    ) -> Vec<MavMessage> {
        if matches!(self.phase, DownloadPhase::NotStarted | DownloadPhase::Done) {
            return Vec::new();
        }
        let mission_msg = matches!(
            msg,
            MavMessage::MISSION_COUNT(_)
                | MavMessage::MISSION_ITEM_INT(_)
                | MavMessage::MISSION_ITEM(_)
                | MavMessage::MISSION_ACK(_)
        );
        if !mission_msg || !self.core.is_from_target(header) {
            return Vec::new();
        }
        match msg {
            MavMessage::MISSION_COUNT(d) => self.on_count(d, now),
            MavMessage::MISSION_ITEM_INT(d) => self.on_item(
                item_from_int(d),
                d.target_system,
                d.mission_type,
                false,
                now,
            ),
            MavMessage::MISSION_ITEM(d) => self.on_item(
                item_from_float(d),
                d.target_system,
                d.mission_type,
                true,
                now,
            ),
            MavMessage::MISSION_ACK(d) => self.on_ack(d),
            _ => Vec::new(),
        }
    }

    fn on_tick(&mut self, now: Duration) -> Vec<MavMessage> {
        let (interval, retries) = match self.phase {
            DownloadPhase::Listing => (self.core.cfg.timeout, self.core.cfg.count_retries),
            DownloadPhase::Items => (self.core.cfg.item_timeout, self.core.cfg.item_retries),
            DownloadPhase::NotStarted | DownloadPhase::Done => return Vec::new(),
        };
        match self.core.tick(now, interval, retries) {
            TickAction::Nothing => Vec::new(),
            TickAction::Resend => {
                let msg = if self.phase == DownloadPhase::Listing {
                    self.list_message()
                } else {
                    self.request_message(self.current)
                };
                tracing::debug!("download: timeout, resending {}", msg_name(&msg));
                self.core.out(vec![msg])
            }
            TickAction::GiveUp => {
                let waiting_for = if self.phase == DownloadPhase::Listing {
                    Waiting::Count
                } else {
                    Waiting::Item { seq: self.current }
                };
                let e = self.core.timeout(waiting_for, now);
                self.fail(e);
                let (ts, tc) = (self.core.target_system, self.core.target_component);
                self.core
                    .out(vec![ack(ts, tc, MissionResult::OperationCancelled)])
            }
        }
    }

    fn outcome(&self) -> Option<&Result<Vec<MissionItem>, TransferError>> {
        self.outcome.as_ref()
    }

    fn take_outcome(&mut self) -> Option<Result<Vec<MissionItem>, TransferError>> {
        self.outcome.take()
    }

    fn progress(&self) -> (usize, usize) {
        (self.received, self.count)
    }

    fn stats(&self) -> TransferStats {
        self.core.stats
    }

    fn heard_from_target(&self) -> bool {
        self.core.heard
    }
}

// ---------------------------------------------------------------------------
// Clear.

/// Clears the flight mission: `MISSION_CLEAR_ALL` → `MISSION_ACK`.
#[derive(Debug, Clone)]
pub struct Clear {
    core: Core,
    started: bool,
    cleared: bool,
    outcome: Option<Result<(), TransferError>>,
}

impl Clear {
    /// Prepares the clearing of the target's flight mission.
    pub fn new(target_system: u8, target_component: u8, cfg: TransferConfig) -> Self {
        Self {
            core: Core::new(target_system, target_component, cfg),
            started: false,
            cleared: false,
            outcome: None,
        }
    }

    fn clear_message(&self) -> MavMessage {
        MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: self.core.target_system,
            target_component: self.core.target_component,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    }
}

impl Transfer for Clear {
    type Output = ();

    fn start(&mut self, now: Duration) -> Vec<MavMessage> {
        if self.started {
            return Vec::new();
        }
        self.started = true;
        self.core.progress(now, self.core.cfg.timeout);
        let msg = self.clear_message();
        self.core.out(vec![msg])
    }

    fn on_message(
        &mut self,
        header: &MavHeader,
        msg: &MavMessage,
        _now: Duration,
    ) -> Vec<MavMessage> {
        if !self.started || self.outcome.is_some() {
            return Vec::new();
        }
        let MavMessage::MISSION_ACK(d) = msg else {
            return Vec::new();
        };
        if !self.core.is_from_target(header) || !self.core.relevant(d.target_system, d.mission_type)
        {
            return Vec::new();
        }
        match MissionResult::from_mav(d.mavtype) {
            MissionResult::Accepted => {
                self.cleared = true;
                self.outcome = Some(Ok(()));
            }
            MissionResult::InvalidSequence => self.core.stats.stray_acks += 1,
            result => self.outcome = Some(Err(TransferError::Rejected { result })),
        }
        Vec::new()
    }

    fn on_tick(&mut self, now: Duration) -> Vec<MavMessage> {
        if !self.started || self.outcome.is_some() {
            return Vec::new();
        }
        match self
            .core
            .tick(now, self.core.cfg.timeout, self.core.cfg.count_retries)
        {
            TickAction::Nothing => Vec::new(),
            TickAction::Resend => {
                let msg = self.clear_message();
                self.core.out(vec![msg])
            }
            TickAction::GiveUp => {
                self.outcome = Some(Err(self.core.timeout(Waiting::ClearAck, now)));
                Vec::new()
            }
        }
    }

    fn outcome(&self) -> Option<&Result<(), TransferError>> {
        self.outcome.as_ref()
    }

    fn take_outcome(&mut self) -> Option<Result<(), TransferError>> {
        self.outcome.take()
    }

    fn progress(&self) -> (usize, usize) {
        (usize::from(self.cleared), 1)
    }

    fn stats(&self) -> TransferStats {
        self.core.stats
    }

    fn heard_from_target(&self) -> bool {
        self.core.heard
    }
}

/// The message's MAVLink name, for logs.
pub fn msg_name(msg: &MavMessage) -> &'static str {
    use mavlink::Message;
    msg.message_name()
}

#[cfg(test)]
mod tests;
