//! The upload machine: `MISSION_COUNT`, answer the vehicle's requests, finish
//! on its `MISSION_ACK`.

// The deprecated MISSION_REQUEST is answered on purpose (legacy vehicles).
#![allow(deprecated)]

use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA, MISSION_COUNT_DATA,
};
use mavlink::MavHeader;

use super::timer::TickAction;
use super::{
    msg_name, restartable, Core, Restart, Transfer, TransferConfig, TransferError, TransferStats,
    Waiting,
};
use crate::link::codec::item_to_message;
use crate::mission::MissionItem;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum UploadPhase {
    NotStarted,
    /// `MISSION_COUNT` sent, no request yet.
    Counting,
    /// At least one request answered.
    Items,
}

/// Uploads a mission: `MISSION_COUNT`, answer requests, finish on `MISSION_ACK`.
#[derive(Debug, Clone)]
pub struct Upload {
    core: Core,
    items: Vec<MavMessage>,
    /// Items the vehicle requested in this attempt.
    requested: Vec<bool>,
    n_requested: usize,
    /// Items sent at least once in this attempt (requested or probed ahead).
    sent: Vec<bool>,
    n_sent: usize,
    phase: UploadPhase,
    /// The latest request (`None`: `MISSION_COUNT` is the message to resend).
    last_request: Option<u16>,
    /// The highest item sent since the latest request (probing ahead).
    frontier: u16,
    /// Karn's rule: the answer awaited for a round-trip sample and when its
    /// request left (sent once only); `None` after a resend.
    sample: Option<(u16, Duration)>,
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
            wire.push(
                item_to_message(item, target_system, target_component)
                    .map_err(|e| TransferError::InvalidMission(e.to_string()))?,
            );
        }
        Ok(Self {
            core: Core::new(target_system, target_component, cfg),
            requested: vec![false; wire.len()],
            sent: vec![false; wire.len()],
            items: wire,
            n_requested: 0,
            n_sent: 0,
            phase: UploadPhase::NotStarted,
            last_request: None,
            frontier: 0,
            sample: None,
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

    fn waiting_for(&self) -> Waiting {
        match (self.phase, self.last_request) {
            (UploadPhase::Items, _) if self.n_requested == self.items.len() => Waiting::FinalAck,
            (UploadPhase::Items, Some(after)) => Waiting::NextRequest { after },
            _ => Waiting::FirstRequest,
        }
    }

    fn fail(&mut self, e: TransferError) {
        tracing::debug!("mission upload failed: {e}");
        self.outcome = Some(Err(e));
    }

    /// Item `seq` as sent now (marks it sent).
    fn item_out(&mut self, seq: u16) -> MavMessage {
        let i = usize::from(seq);
        if !self.sent[i] {
            self.sent[i] = true;
            self.n_sent += 1;
        }
        self.items[i].clone()
    }

    /// (Re)opens the transfer at `now`: `MISSION_COUNT`, every item unsent.
    fn open(&mut self, now: Duration) -> Vec<MavMessage> {
        self.phase = UploadPhase::Counting;
        self.requested.iter_mut().for_each(|r| *r = false);
        self.sent.iter_mut().for_each(|r| *r = false);
        (self.n_requested, self.n_sent) = (0, 0);
        self.last_request = None;
        self.frontier = 0;
        self.sample = Some((0, now));
        self.core.progress(now, self.core.cfg.timeout);
        let msg = self.count_message();
        self.core.out(vec![msg])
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
            let ack = self
                .core
                .ack(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE);
            return self.core.out(vec![ack]);
        }
        if let Some((awaited, sent_at)) = self.sample.take() {
            if awaited == seq {
                self.core.rtt_sample(now.saturating_sub(sent_at));
            }
        }
        let i = usize::from(seq);
        if self.requested[i] {
            self.core.stats.duplicates += 1;
            tracing::trace!("upload: item {seq} requested again");
            self.core.answered(now, self.core.cfg.timeout);
        } else {
            self.requested[i] = true;
            self.n_requested += 1;
            // The answer to a first request is a clean exchange (Karn).
            self.sample = Some((seq.saturating_add(1), now));
            self.core.progress(now, self.core.cfg.timeout);
        }
        self.phase = UploadPhase::Items;
        self.last_request = Some(seq);
        self.frontier = seq;
        let msg = self.item_out(seq);
        self.core.out(vec![msg])
    }

    fn on_ack(&mut self, d: &MISSION_ACK_DATA, now: Duration) -> Vec<MavMessage> {
        if !self.core.relevant(d.target_system, d.mission_type) {
            return Vec::new();
        }
        match d.mavtype {
            MavMissionResult::MAV_MISSION_ACCEPTED => {
                if self.n_sent == self.items.len() {
                    self.outcome = Some(Ok(()));
                } else {
                    let (requested, count) = (self.n_sent as u16, self.count());
                    self.fail(TransferError::AckTooEarly { requested, count });
                }
            }
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE => {
                // ArduPilot answers an item it did not expect (a duplicate or a late
                // resend) with this ack and carries on with the transfer.
                self.core.stats.stray_acks += 1;
                tracing::debug!(
                    "upload: tolerating a stray MISSION_ACK MAV_MISSION_INVALID_SEQUENCE"
                );
            }
            result
                if restartable(result, self.phase == UploadPhase::Items)
                    && self.core.try_restart(result, self.n_requested) =>
            {
                return self.open(now);
            }
            result => self.fail(TransferError::Rejected { result }),
        }
        Vec::new()
    }

    /// A resend after a timeout: `MISSION_COUNT` until the first request; then
    /// the last item requested and, adaptive, the next item not yet sent —
    /// or, once every item was sent, the last item (the vehicle may have the
    /// whole mission and its final ack was lost: it acknowledges the last item
    /// again). See the module doc: probing ahead.
    fn resend(&mut self) -> Vec<MavMessage> {
        self.sample = None;
        let Some(last) = self.last_request else {
            let msg = self.count_message();
            tracing::debug!("upload: timeout, resending MISSION_COUNT");
            return self.core.out(vec![msg]);
        };
        let mut out = vec![self.item_out(last)];
        if self.core.cfg.adaptive {
            let next = self.frontier.saturating_add(1);
            let ahead = if next < self.count() {
                self.frontier = next;
                self.core.stats.probes += 1;
                next
            } else {
                self.count() - 1
            };
            if ahead != last {
                out.push(self.item_out(ahead));
            }
        }
        tracing::debug!("upload: timeout, resending {}", msg_name(&out[0]));
        self.core.out(out)
    }

    fn retries(&self) -> u32 {
        if self.phase == UploadPhase::Counting {
            self.core.cfg.count_retries
        } else {
            self.core.cfg.item_retries
        }
    }
}

impl Transfer for Upload {
    type Output = ();

    fn start(&mut self, now: Duration) -> Vec<MavMessage> {
        if self.phase != UploadPhase::NotStarted || self.outcome.is_some() {
            return Vec::new();
        }
        self.open(now)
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
            MavMessage::MISSION_ACK(d) => self.on_ack(d, now),
            _ => Vec::new(),
        }
    }

    fn on_tick(&mut self, now: Duration) -> Vec<MavMessage> {
        if self.outcome.is_some() || self.phase == UploadPhase::NotStarted {
            return Vec::new();
        }
        let retries = self.retries();
        match self.core.tick(now, self.core.cfg.timeout, retries) {
            TickAction::Nothing => Vec::new(),
            TickAction::Resend => self.resend(),
            TickAction::GiveUp => {
                let e = self.core.timeout(self.waiting_for(), now);
                self.fail(e);
                let ack = self
                    .core
                    .ack(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
                self.core.out(vec![ack])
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
        (self.n_sent, self.items.len())
    }

    fn stats(&self) -> TransferStats {
        self.core.stats
    }

    fn heard_from_target(&self) -> bool {
        self.core.heard
    }

    fn next_deadline(&self) -> Option<Duration> {
        match (self.phase, &self.outcome) {
            (UploadPhase::NotStarted, _) | (_, Some(_)) => None,
            _ => Some(self.core.next_event(self.retries())),
        }
    }

    fn restarts(&self) -> &[Restart] {
        &self.core.restarts
    }
}
