//! The clear machine: `MISSION_CLEAR_ALL` → `MISSION_ACK`.

use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_CLEAR_ALL_DATA,
};
use mavlink::MavHeader;

use super::timer::TickAction;
use super::{Core, Transfer, TransferConfig, TransferError, TransferStats, Waiting};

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
        match d.mavtype {
            MavMissionResult::MAV_MISSION_ACCEPTED => {
                self.cleared = true;
                self.outcome = Some(Ok(()));
            }
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE => self.core.stats.stray_acks += 1,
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

    fn next_deadline(&self) -> Option<Duration> {
        (self.started && self.outcome.is_none())
            .then(|| self.core.next_event(self.core.cfg.count_retries))
    }
}
