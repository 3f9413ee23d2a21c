//! `COMMAND_LONG` with its `COMMAND_ACK` (MAVLink command protocol): arm, set
//! mode, start the mission, set message intervals.
//!
//! The command protocol (mavlink.io "Command Protocol"): send `COMMAND_LONG`,
//! wait for the `COMMAND_ACK` of that command; without one, resend with
//! `confirmation` incremented; `MAV_RESULT_IN_PROGRESS` means "keep waiting".
//! Defaults follow MAVSDK (1 s per attempt, 3 resends).

use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    CopterMode, MavCmd, MavMessage, MavModeFlag, MavResult, COMMAND_LONG_DATA,
};
use mavlink::MavHeader;

use crate::link::connection::Link;
use crate::link::error::LinkError;
use crate::link::operation::Operation;
use crate::link::telemetry::Messages;
use crate::mission::Autopilot;

/// ArduPilot Copter's custom mode number of AUTO (`COPTER_MODE_AUTO`, 3).
pub const ARDUPILOT_COPTER_AUTO: f32 = CopterMode::COPTER_MODE_AUTO as u32 as f32;
/// PX4's main mode AUTO (`PX4_CUSTOM_MAIN_MODE_AUTO`).
pub const PX4_MAIN_MODE_AUTO: f32 = 4.0;
/// PX4's AUTO sub mode MISSION (`PX4_CUSTOM_SUB_MODE_AUTO_MISSION`).
pub const PX4_SUB_MODE_AUTO_MISSION: f32 = 4.0;

/// Timing of one command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandConfig {
    /// Time to wait for the `COMMAND_ACK` before resending.
    pub timeout: Duration,
    /// Resends before giving up.
    pub retries: u32,
}

impl Default for CommandConfig {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(1),
            retries: 3,
        }
    }
}

/// Sends `command` with `params` (param1..7) and waits for its accepted
/// `COMMAND_ACK`. Other messages arriving meanwhile are handed to `other`.
/// Errors: [`LinkError::CommandRejected`] (exit 5) for any result other than
/// ACCEPTED / IN_PROGRESS, [`LinkError::CommandTimeout`] (exit 4) without an ack.
pub async fn command_long(
    link: &Link,
    rx: &mut Messages,
    command: MavCmd,
    params: [f32; 7],
    cfg: CommandConfig,
    other: &mut (dyn FnMut(&MavHeader, &MavMessage) + Send),
) -> Result<(), LinkError> {
    let v = link.vehicle().clone();
    for confirmation in 0..=cfg.retries {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: params[0],
            param2: params[1],
            param3: params[2],
            param4: params[3],
            param5: params[4],
            param6: params[5],
            param7: params[6],
            command,
            target_system: v.system_id,
            target_component: v.component_id,
            confirmation: u8::try_from(confirmation).unwrap_or(u8::MAX),
        });
        link.send(&msg).await?;
        let deadline = tokio::time::Instant::now() + cfg.timeout;
        loop {
            let got = tokio::time::timeout_at(deadline, rx.recv()).await;
            let (h, m) = match got {
                Err(_) => break, // resend
                Ok(None) => {
                    return Err(LinkError::Closed {
                        url: link.address().to_string(),
                        op: Operation::Command,
                    })
                }
                Ok(Some(x)) => x,
            };
            match &m {
                MavMessage::COMMAND_ACK(ack)
                    if ack.command == command
                        && u8::try_from(h.system_id).ok() == Some(v.system_id) =>
                {
                    match ack.result {
                        MavResult::MAV_RESULT_ACCEPTED => return Ok(()),
                        MavResult::MAV_RESULT_IN_PROGRESS => {}
                        r => {
                            return Err(LinkError::CommandRejected {
                                command: format!("{command:?}"),
                                result: format!("{r:?}"),
                            })
                        }
                    }
                }
                _ => other(&h, &m),
            }
        }
    }
    Err(LinkError::CommandTimeout {
        command: format!("{command:?}"),
        attempts: cfg.retries + 1,
        secs: cfg.timeout.as_secs_f64() * f64::from(cfg.retries + 1),
    })
}

/// The `MAV_CMD_DO_SET_MODE` params that select the mission-executing mode:
/// ArduPilot Copter AUTO (custom mode 3), PX4 AUTO.MISSION (main 4, sub 4);
/// param1 = `MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`. A vehicle that is neither
/// (`None`, generic) is sent the PX4 form, which MAVSDK-based autopilots understand.
pub fn auto_mission_mode_params(flavor: Option<Autopilot>) -> [f32; 7] {
    let custom = f32::from(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits());
    match flavor {
        Some(Autopilot::Ardupilot) => [custom, ARDUPILOT_COPTER_AUTO, 0.0, 0.0, 0.0, 0.0, 0.0],
        Some(Autopilot::Px4) | None => [
            custom,
            PX4_MAIN_MODE_AUTO,
            PX4_SUB_MODE_AUTO_MISSION,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_mode_params() {
        // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1; ArduPilot AUTO = 3; PX4 AUTO = 4, MISSION = 4.
        assert_eq!(
            auto_mission_mode_params(Some(Autopilot::Ardupilot))[..3],
            [1.0, 3.0, 0.0]
        );
        assert_eq!(
            auto_mission_mode_params(Some(Autopilot::Px4))[..3],
            [1.0, 4.0, 4.0]
        );
        assert_eq!(auto_mission_mode_params(None)[..3], [1.0, 4.0, 4.0]);
    }
}
