//! The vehicles the service holds links to: what is known of each (link
//! state, last heartbeat, mode, armed, position, mission count), the
//! commands its link task takes, and its event stream (telemetry once a
//! second, upload progress, mission start and clear), kept in memory with
//! the last [`HISTORY`] events for `Last-Event-ID` replay.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::Serialize;
use tokio::sync::{broadcast, mpsc, Notify};

use super::clock::now_rfc3339;
use super::store::{ActionRow, Store};
use crate::link::LinkAddress;
use crate::mission::{Autopilot, Mission};

/// Events kept per vehicle for replay.
pub const HISTORY: usize = 512;

/// The MAVLink system id the service's heartbeats and commands carry: not
/// 255, which QGroundControl and MAVProxy use, so both can share a vehicle.
pub const SERVICE_SYSTEM_ID: u8 = 250;

/// One `--vehicle NAME=URL` with its options.
#[derive(Clone)]
pub struct VehicleSpec {
    /// The name in `/v1/vehicles/{name}`.
    pub name: String,
    /// Its MAVLink address.
    pub address: LinkAddress,
    /// The MAVLink 2 signing key (never returned or logged).
    pub signing_key: Option<[u8; 32]>,
}

impl std::fmt::Debug for VehicleSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VehicleSpec")
            .field("name", &self.name)
            .field("address", &self.address)
            .field("signing", &self.signing_key.is_some())
            .finish()
    }
}

/// A position in WGS84 with the altitude above home.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Position {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude above home, m.
    pub alt_m: f64,
}

/// A vehicle as `GET /v1/vehicles/{name}` shows it.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct VehicleView {
    /// Its name.
    pub name: String,
    /// Its MAVLink address.
    pub url: String,
    /// A link is open and the vehicle's heartbeat is at most 5 s old.
    pub connected: bool,
    /// Age of its last heartbeat, s.
    pub last_heartbeat_s: Option<f64>,
    /// Its MAVLink system id.
    pub system_id: Option<u8>,
    /// Its mission flavour (`ardupilot`, `px4`), when it announces one.
    pub autopilot: Option<String>,
    /// Its last `GLOBAL_POSITION_INT`.
    pub position: Option<Position>,
    /// Items of the mission the service last uploaded (0 after a clear).
    pub mission_count: Option<u32>,
    /// Its heartbeat's custom mode.
    pub mode: Option<u32>,
    /// Whether its heartbeat says armed.
    pub armed: Option<bool>,
    /// Whether the link signs its frames.
    pub signing: bool,
    /// Why the last connection attempt failed.
    pub error: Option<String>,
}

/// What the link task knows of the vehicle.
#[derive(Debug, Clone, Default)]
pub struct Live {
    /// A link is open.
    pub linked: bool,
    /// When its last heartbeat arrived.
    pub last_heartbeat: Option<Instant>,
    /// Its system id.
    pub system_id: Option<u8>,
    /// Its flavour.
    pub flavor: Option<Autopilot>,
    /// Its position.
    pub position: Option<Position>,
    /// Items of the last uploaded mission.
    pub mission_count: Option<u32>,
    /// Custom mode.
    pub mode: Option<u32>,
    /// Armed.
    pub armed: Option<bool>,
    /// The last connection error.
    pub error: Option<String>,
}

/// One event of a vehicle's stream.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleEvent {
    /// Its id within the vehicle's stream, from 1.
    pub seq: u64,
    /// `telemetry`, `upload` or `mission`.
    pub kind: &'static str,
    /// JSON text.
    pub data: String,
}

/// What a vehicle's link task is asked to do.
pub enum Command {
    /// Upload and verify `mission`.
    Upload {
        /// The upload's id.
        id: String,
        /// The mission.
        mission: Box<Mission>,
    },
    /// Arm, select the mission mode, start.
    Start {
        /// The action's id.
        id: String,
    },
    /// Clear the mission.
    Clear {
        /// The action's id.
        id: String,
    },
}

/// One vehicle: its spec, what is known, its events, its command queue.
pub struct Vehicle {
    /// The spec.
    pub spec: VehicleSpec,
    /// What the link task knows.
    pub live: Mutex<Live>,
    events: broadcast::Sender<VehicleEvent>,
    history: Mutex<VecDeque<VehicleEvent>>,
    seq: AtomicU64,
    commands: mpsc::Sender<Command>,
    cancels: Mutex<HashMap<String, Arc<Notify>>>,
    /// Where its actions are recorded.
    pub store: Arc<dyn Store>,
}

impl Vehicle {
    /// A vehicle and the receiving end of its command queue.
    pub fn new(
        spec: VehicleSpec,
        store: Arc<dyn Store>,
    ) -> (Arc<Vehicle>, mpsc::Receiver<Command>) {
        let (tx, rx) = mpsc::channel(16);
        let (events, _) = broadcast::channel(HISTORY);
        let v = Vehicle {
            spec,
            live: Mutex::new(Live::default()),
            events,
            history: Mutex::new(VecDeque::new()),
            seq: AtomicU64::new(0),
            commands: tx,
            cancels: Mutex::new(HashMap::new()),
            store,
        };
        (Arc::new(v), rx)
    }

    /// The vehicle as the API shows it.
    pub fn view(&self) -> VehicleView {
        let l = self.live.lock().map(|l| l.clone()).unwrap_or_default();
        let age = l.last_heartbeat.map(|t| t.elapsed().as_secs_f64());
        VehicleView {
            name: self.spec.name.clone(),
            url: self.spec.address.to_string(),
            connected: l.linked && age.is_some_and(|a| a <= 5.0),
            last_heartbeat_s: age,
            system_id: l.system_id,
            autopilot: l.flavor.map(|f| f.as_str().to_string()),
            position: l.position,
            mission_count: l.mission_count,
            mode: l.mode,
            armed: l.armed,
            signing: self.spec.signing_key.is_some(),
            error: l.error,
        }
    }

    /// Emits one event to the stream and the replay history.
    pub fn emit(&self, kind: &'static str, data: String) {
        let ev = VehicleEvent {
            seq: self.seq.fetch_add(1, Ordering::SeqCst) + 1,
            kind,
            data,
        };
        if let Ok(mut h) = self.history.lock() {
            if h.len() == HISTORY {
                h.pop_front();
            }
            h.push_back(ev.clone());
        }
        let _ = self.events.send(ev);
    }

    /// A live subscription and the kept events after `after`.
    pub fn subscribe(
        &self,
        after: Option<u64>,
    ) -> (broadcast::Receiver<VehicleEvent>, Vec<VehicleEvent>) {
        let h = self.history.lock();
        let rx = self.events.subscribe();
        let past = match (after, h) {
            (Some(a), Ok(h)) => h.iter().filter(|e| e.seq > a).cloned().collect(),
            _ => Vec::new(),
        };
        (rx, past)
    }

    /// Records a new action and hands its command to the link task; false
    /// when the queue is full.
    pub fn request(&self, action: ActionRow, command: Command) -> bool {
        let id = action.id.clone();
        if let Ok(mut c) = self.cancels.lock() {
            c.insert(id.clone(), Arc::new(Notify::new()));
        }
        if self.commands.try_send(command).is_err() {
            self.done(&id);
            return false;
        }
        self.record(action);
        true
    }

    /// The cancel signal of action `id`.
    pub fn cancel_signal(&self, id: &str) -> Option<Arc<Notify>> {
        self.cancels.lock().ok().and_then(|c| c.get(id).cloned())
    }

    /// Cancels a queued or running action; whether it was known.
    pub fn cancel(&self, id: &str) -> bool {
        match self.cancel_signal(id) {
            Some(n) => {
                n.notify_one();
                true
            }
            None => false,
        }
    }

    /// The action ended: no more cancel signal.
    pub fn done(&self, id: &str) {
        if let Ok(mut c) = self.cancels.lock() {
            c.remove(id);
        }
    }

    /// Stores `action` and emits it (`upload` for uploads, else `mission`).
    pub fn record(&self, action: ActionRow) {
        if let Err(e) = self.store.put_action(&action) {
            tracing::warn!("vehicle {}: action not recorded: {e}", self.spec.name);
        }
        let mut data = serde_json::json!({
            "id": action.id,
            "kind": action.kind,
            "progress": action.progress,
            "state": action.state,
        });
        if let Some(e) = &action.error {
            data["error"] = e.clone().into();
        }
        let kind = if action.kind == "upload" {
            "upload"
        } else {
            "mission"
        };
        self.emit(kind, data.to_string());
    }
}

/// A new action of `vehicle`, queued.
pub fn new_action(id: &str, vehicle: &str, kind: &str) -> ActionRow {
    ActionRow {
        id: id.to_string(),
        vehicle: vehicle.to_string(),
        kind: kind.to_string(),
        plan: None,
        content_hash: None,
        created: now_rfc3339(),
        state: "queued".into(),
        progress: 0.0,
        error: None,
    }
}

/// FNV-1a 64 of `bytes` as 16 hex digits (the content hash of an uploaded
/// mission; not a security hash).
pub fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_of_known_strings() {
        // FNV-1a 64 test vectors: "" → cbf29ce484222325, "a" → af63dc4c8601ec8c.
        assert_eq!(fnv1a64(b""), "cbf29ce484222325");
        assert_eq!(fnv1a64(b"a"), "af63dc4c8601ec8c");
    }
}
