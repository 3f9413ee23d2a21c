//! One tokio task per vehicle owns its MAVLink link ([`Link`]: the
//! connection, signing and the mission transfer machines): it connects
//! (again after a loss), sends the service's heartbeat at 1 Hz with
//! [`SERVICE_SYSTEM_ID`], tracks the vehicle's heartbeat, mode, armed state
//! and position, emits telemetry once a second, and runs the uploads
//! (verified by readback), mission starts and clears it is asked for, one at
//! a time.

use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavModeFlag, MavType};
use mavlink::MavHeader;
use tokio::sync::mpsc;

use super::vehicles::{Command, Vehicle, SERVICE_SYSTEM_ID};
use crate::link::command::{auto_mission_mode_params, command_long, CommandConfig};
use crate::link::{
    clear_mission, flavor_of, upload_and_verify_with_progress, Link, LinkConfig, Messages,
    Operation, Progress, TransferConfig,
};
use crate::mission::Mission;

/// Runs vehicle `v`'s link until the service stops.
pub async fn run_vehicle(v: Arc<Vehicle>, mut commands: mpsc::Receiver<Command>) {
    loop {
        let cfg = LinkConfig {
            own_system: SERVICE_SYSTEM_ID,
            signing_key: v.spec.signing_key,
            heartbeat_timeout: Duration::from_secs(5),
            ..LinkConfig::new(v.spec.address.clone())
        };
        let connect = Link::connect(cfg);
        tokio::pin!(connect);
        let link = loop {
            tokio::select! {
                r = &mut connect => break r,
                c = commands.recv() => match c {
                    Some(c) => refuse(&v, c, "the vehicle is not connected"),
                    None => return,
                },
            }
        };
        match link {
            Ok(link) => {
                on_connect(&v, &link);
                if !serve_link(&v, &link, &mut commands).await {
                    return;
                }
                if let Ok(mut l) = v.live.lock() {
                    l.linked = false;
                }
            }
            Err(e) => {
                if let Ok(mut l) = v.live.lock() {
                    l.linked = false;
                    l.error = Some(e.to_string());
                }
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
        }
    }
}

fn on_connect(v: &Vehicle, link: &Link) {
    let info = link.vehicle();
    if let Ok(mut l) = v.live.lock() {
        l.linked = true;
        l.error = None;
        l.system_id = Some(info.system_id);
        l.flavor = info.flavor;
        l.last_heartbeat = Some(Instant::now());
    }
    tracing::info!(
        "vehicle {} connected (system {})",
        v.spec.name,
        info.system_id
    );
}

fn refuse(v: &Vehicle, c: Command, why: &str) {
    let id = match &c {
        Command::Upload { id, .. } | Command::Start { id } | Command::Clear { id } => id,
    };
    finish(v, id, Err(why.to_string()));
}

/// Serves an open link; false when the service is stopping.
async fn serve_link(v: &Vehicle, link: &Link, commands: &mut mpsc::Receiver<Command>) -> bool {
    let mut rx = link.subscribe();
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    loop {
        tokio::select! {
            m = rx.recv() => match m {
                Some((h, msg)) => on_message(v, &h, &msg),
                None => return true,
            },
            c = commands.recv() => match c {
                Some(c) => execute(v, link, &mut rx, c).await,
                None => return false,
            },
            _ = tick.tick() => {
                v.emit("telemetry", serde_json::to_string(&v.view()).unwrap_or_default());
                if link.is_closed() {
                    return true;
                }
            }
        }
    }
}

/// Folds one of the vehicle's messages into what is known of it.
fn on_message(v: &Vehicle, h: &MavHeader, m: &MavMessage) {
    let Ok(mut l) = v.live.lock() else {
        return;
    };
    if l.system_id.is_some_and(|s| u32::from(s) != h.system_id) {
        return;
    }
    match m {
        MavMessage::HEARTBEAT(hb) if hb.mavtype != MavType::MAV_TYPE_GCS => {
            l.last_heartbeat = Some(Instant::now());
            l.mode = Some(hb.custom_mode);
            l.armed = Some(
                hb.base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            );
            if let Some(f) = flavor_of(hb.autopilot) {
                l.flavor = Some(f);
            }
        }
        MavMessage::GLOBAL_POSITION_INT(p) => {
            l.position = Some(super::vehicles::Position {
                lat: f64::from(p.lat) / 1e7,
                lon: f64::from(p.lon) / 1e7,
                alt_m: f64::from(p.relative_alt) / 1000.0,
            });
        }
        _ => {}
    }
}

/// Records an action's outcome.
fn finish(v: &Vehicle, id: &str, outcome: Result<&'static str, String>) {
    if let Ok(Some(mut a)) = v.store.action(&v.spec.name, id) {
        match outcome {
            Ok(state) => {
                a.state = state.into();
                a.progress = 1.0;
            }
            Err(e) => {
                a.state = if e == CANCELLED {
                    "cancelled"
                } else {
                    "failed"
                }
                .into();
                a.error = Some(e);
            }
        }
        v.record(a);
    }
    v.done(id);
}

const CANCELLED: &str = "cancelled";

async fn execute(v: &Vehicle, link: &Link, rx: &mut Messages, c: Command) {
    let id = match &c {
        Command::Upload { id, .. } | Command::Start { id } | Command::Clear { id } => id.clone(),
    };
    let Some(cancel) = v.cancel_signal(&id) else {
        return;
    };
    let work = async {
        match c {
            Command::Upload { mission, .. } => upload(v, link, &id, &mission).await,
            Command::Start { .. } => start(v, link, rx).await.map(|()| "done"),
            Command::Clear { .. } => {
                let r = clear_mission(link, &TransferConfig::default()).await;
                if r.is_ok() {
                    if let Ok(mut l) = v.live.lock() {
                        l.mission_count = Some(0);
                    }
                }
                r.map(|()| "done").map_err(|e| e.to_string())
            }
        }
    };
    let outcome = tokio::select! {
        r = work => r,
        _ = cancel.notified() => Err(CANCELLED.to_string()),
    };
    finish(v, &id, outcome);
}

async fn upload(v: &Vehicle, link: &Link, id: &str, m: &Mission) -> Result<&'static str, String> {
    let cfg = TransferConfig::default();
    let mut last = -1.0;
    let mut report = |p: Progress| {
        let frac = if p.total == 0 {
            1.0
        } else {
            p.done as f64 / p.total as f64
        };
        let (state, progress) = match p.op {
            Operation::VerifyDownload => ("verifying", 0.8 + 0.2 * frac),
            _ => ("uploading", 0.8 * frac),
        };
        if progress - last < 0.01 && progress < 1.0 {
            return;
        }
        last = progress;
        if let Ok(Some(mut a)) = v.store.action(&v.spec.name, id) {
            a.state = state.into();
            a.progress = progress.min(1.0);
            v.record(a);
        }
    };
    let r = upload_and_verify_with_progress(link, &m.items, &cfg, &mut report).await;
    match r {
        Ok(_) => {
            if let Ok(mut l) = v.live.lock() {
                l.mission_count = u32::try_from(m.items.len()).ok();
            }
            Ok("verified")
        }
        Err(e) => Err(e.to_string()),
    }
}

async fn start(v: &Vehicle, link: &Link, rx: &mut Messages) -> Result<(), String> {
    let cc = CommandConfig::default();
    let flavor = link.vehicle().flavor;
    let mut other = |h: &MavHeader, m: &MavMessage| on_message(v, h, m);
    let steps = [
        (
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        (
            MavCmd::MAV_CMD_DO_SET_MODE,
            auto_mission_mode_params(flavor),
        ),
        (MavCmd::MAV_CMD_MISSION_START, [0.0; 7]),
    ];
    for (cmd, params) in steps {
        command_long(link, rx, cmd, params, cc, &mut other)
            .await
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
