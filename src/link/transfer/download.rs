//! The download machine: `MISSION_REQUEST_LIST`, `MISSION_COUNT`, pull every
//! item, acknowledge.

// The deprecated MISSION_ITEM is accepted on purpose (legacy vehicles).
#![allow(deprecated)]

use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA, MISSION_COUNT_DATA,
    MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
};
use mavlink::MavHeader;

use super::timer::TickAction;
use super::{
    msg_name, restartable, Core, RawItem, Restart, Transfer, TransferConfig, TransferError,
    TransferStats, Waiting,
};
use crate::link::codec::{item_from_float, item_from_int};
use crate::mission::MissionItem;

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
    /// Karn's rule: the answer awaited for a round-trip sample (`None`: the
    /// count) and when its request left, sent once only.
    sample: Option<(Option<u16>, Duration)>,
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
            sample: None,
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
        let ack = self.core.ack(MavMissionResult::MAV_MISSION_ACCEPTED);
        self.core.out(vec![ack])
    }

    /// Takes a round-trip sample when `answer` is the one awaited.
    fn sampled(&mut self, answer: Option<u16>, now: Duration) {
        if let Some((awaited, sent_at)) = self.sample {
            if awaited == answer {
                self.sample = None;
                self.core.rtt_sample(now.saturating_sub(sent_at));
            }
        }
    }

    /// The first request for item `seq` (a clean exchange, for Karn's rule).
    fn request_first(&mut self, seq: u16, now: Duration) -> Vec<MavMessage> {
        self.current = seq;
        self.sample = Some((Some(seq), now));
        let msg = self.request_message(seq);
        self.core.out(vec![msg])
    }

    /// (Re)opens the download at `now`: `MISSION_REQUEST_LIST`.
    fn open(&mut self, now: Duration) -> Vec<MavMessage> {
        self.phase = DownloadPhase::Listing;
        self.items.clear();
        (self.count, self.received, self.current) = (0, 0, 0);
        self.sample = Some((None, now));
        self.core.progress(now, self.core.cfg.timeout);
        let msg = self.list_message();
        self.core.out(vec![msg])
    }

    fn on_count(&mut self, d: &MISSION_COUNT_DATA, now: Duration) -> Vec<MavMessage> {
        if !self.core.relevant(d.target_system, d.mission_type) {
            return Vec::new();
        }
        self.sampled(None, now);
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
        self.request_first(0, now)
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
        self.on_relevant_item(item, legacy, now)
    }

    /// An item the dialect cannot decode: kept as raw numbers when it is a
    /// flight-mission item for us.
    fn on_raw(&mut self, raw: &RawItem, now: Duration) -> Vec<MavMessage> {
        if raw.item.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION as u8 {
            self.core.stats.ignored += 1;
            return Vec::new();
        }
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        if !self.core.relevant(raw.target_system, mission) {
            return Vec::new();
        }
        if self.phase == DownloadPhase::Items
            && self
                .items
                .get(usize::from(raw.item.seq))
                .is_some_and(Option::is_none)
        {
            self.core.stats.unknown_items += 1;
            tracing::debug!(
                "download: item {} has command {} / frame {}, unknown to the dialect: kept as numbers",
                raw.item.seq,
                raw.item.command,
                raw.item.frame
            );
        }
        self.on_relevant_item(raw.item.clone(), raw.legacy, now)
    }

    fn on_relevant_item(
        &mut self,
        item: MissionItem,
        legacy: bool,
        now: Duration,
    ) -> Vec<MavMessage> {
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
        self.sampled(Some(item.seq), now);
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
        self.request_first(next as u16, now)
    }

    fn on_ack(&mut self, d: &MISSION_ACK_DATA, now: Duration) -> Vec<MavMessage> {
        if !self.core.relevant(d.target_system, d.mission_type) {
            return Vec::new();
        }
        match d.mavtype {
            MavMissionResult::MAV_MISSION_ACCEPTED
            | MavMissionResult::MAV_MISSION_INVALID_SEQUENCE => {
                self.core.stats.stray_acks += 1;
            }
            result
                if restartable(result, self.phase == DownloadPhase::Items)
                    && self.core.try_restart(result, self.received) =>
            {
                return self.open(now);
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
        self.open(now)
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
            MavMessage::MISSION_ACK(d) => self.on_ack(d, now),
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
                self.sample = None;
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
                let ack = self
                    .core
                    .ack(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
                self.core.out(vec![ack])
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

    fn on_raw_item(&mut self, header: &MavHeader, raw: &RawItem, now: Duration) -> Vec<MavMessage> {
        if matches!(self.phase, DownloadPhase::NotStarted | DownloadPhase::Done)
            || !self.core.is_from_target(header)
        {
            return Vec::new();
        }
        self.on_raw(raw, now)
    }

    fn next_deadline(&self) -> Option<Duration> {
        match self.phase {
            DownloadPhase::Listing => Some(self.core.next_event(self.core.cfg.count_retries)),
            DownloadPhase::Items => Some(self.core.next_event(self.core.cfg.item_retries)),
            DownloadPhase::NotStarted | DownloadPhase::Done => None,
        }
    }

    fn restarts(&self) -> &[Restart] {
        &self.core.restarts
    }
}
