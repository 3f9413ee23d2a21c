//! The MAVLink connection to one vehicle: socket, GCS heartbeat, reception task,
//! MAVLink 2 signing.
//!
//! Frames are read raw (`recv_raw`) and decoded here rather than by the
//! `mavlink` crate's `recv`, so that signing is enforced and *observed*: the
//! crate, when given a `SigningConfig` with `allow_unsigned = false`, does drop
//! unsigned and badly signed frames, but silently — and we want to log the drops
//! and to tell the user "wrong key?" or "the vehicle signs its messages" when a
//! transfer fails. Outgoing frames are signed with the crate's
//! [`SigningData::sign_message`] and sent with `send_raw`, under one lock so the
//! signature timestamps leave in increasing order (the receiver rejects a
//! timestamp older than the last one of the stream as a replay).

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Mutex as StdMutex};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
};
use mavlink::error::{MessageReadError, ParserError};
use mavlink::{
    AsyncMavConnection, MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, Message, SigningConfig,
    SigningData,
};
use tokio::sync::{mpsc, watch, Mutex};
use tokio::task::JoinHandle;

use super::LinkError;

/// `MAV_COMP_ID_MISSIONPLANNER`.
pub const MAV_COMP_ID_MISSIONPLANNER: u8 = 190;
/// The conventional GCS system id.
pub const GCS_SYSTEM_ID: u8 = 255;

type Conn = mavlink::AsyncConnection<MavMessage>;

/// How to open a [`Link`].
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// `udpin:0.0.0.0:14550`, `udpout:127.0.0.1:14550`, `tcpout:127.0.0.1:5760`,
    /// `tcpin:…`, `udpbcast:…` (the `mavlink` crate's forms).
    pub url: String,
    /// Our system id (default 255).
    pub own_system: u8,
    /// Our component id (default 190, `MAV_COMP_ID_MISSIONPLANNER`).
    pub own_component: u8,
    /// Only a vehicle with this system id counts (default: the first one heard).
    pub target_system: Option<u8>,
    /// Only this component of the vehicle counts (default: the first non-GCS one).
    pub target_component: Option<u8>,
    /// How long to wait for the vehicle's first heartbeat (default 5 s).
    pub heartbeat_timeout: Duration,
    /// MAVLink 2 signing key: when set, every outgoing frame is signed and
    /// unsigned or wrongly signed incoming frames are dropped.
    pub signing_key: Option<[u8; 32]>,
    /// Signing link id (default 0).
    pub signing_link_id: u8,
    /// Firmware flavour, overriding what the heartbeat says.
    pub flavor: Option<Flavor>,
}

impl LinkConfig {
    /// Defaults for `url`.
    pub fn new(url: impl Into<String>) -> Self {
        Self {
            url: url.into(),
            own_system: GCS_SYSTEM_ID,
            own_component: MAV_COMP_ID_MISSIONPLANNER,
            target_system: None,
            target_component: None,
            heartbeat_timeout: Duration::from_secs(5),
            signing_key: None,
            signing_link_id: 0,
            flavor: None,
        }
    }
}

/// Firmware family, which changes mission semantics (ArduPilot's item 0 is home).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavor {
    ArduPilot,
    Px4,
    Generic,
}

impl Flavor {
    /// From the `autopilot` field of a heartbeat.
    pub fn from_autopilot(autopilot: MavAutopilot) -> Self {
        match autopilot {
            MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA => Self::ArduPilot,
            MavAutopilot::MAV_AUTOPILOT_PX4 => Self::Px4,
            _ => Self::Generic,
        }
    }
}

/// The vehicle found by its heartbeat.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleInfo {
    pub system_id: u8,
    pub component_id: u8,
    pub mav_type: MavType,
    pub autopilot: MavAutopilot,
    pub flavor: Flavor,
    /// Its heartbeat arrived MAVLink 2 signed.
    pub signed: bool,
}

/// Counters kept by the reception task (for diagnostics and error hints).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames that passed CRC (before any signing check).
    pub frames: u64,
    /// Signed frames seen while we have no key.
    pub signed_without_key: u64,
    /// Unsigned frames dropped because signing is on.
    pub dropped_unsigned: u64,
    /// Signed frames dropped: the signature does not match our key.
    pub dropped_bad_signature: u64,
    /// Signed frames dropped: right key, but a timestamp not newer than the
    /// stream's last one (a replay, or a duplicated/reordered datagram).
    pub dropped_replay: u64,
    /// Frames that passed CRC but did not decode.
    pub undecodable: u64,
    /// Heartbeats from ground stations (ignored as vehicles).
    pub gcs_heartbeats: u64,
    /// Mission-protocol messages forwarded to the transfer.
    pub mission_messages: u64,
    /// Mission-protocol messages dropped because the queue was full.
    pub queue_overflow: u64,
}

#[derive(Default)]
struct Counters {
    frames: AtomicU64,
    signed_without_key: AtomicU64,
    dropped_unsigned: AtomicU64,
    dropped_bad_signature: AtomicU64,
    dropped_replay: AtomicU64,
    undecodable: AtomicU64,
    gcs_heartbeats: AtomicU64,
    mission_messages: AtomicU64,
    queue_overflow: AtomicU64,
    /// When the chosen vehicle's last heartbeat arrived.
    vehicle_heartbeat: StdMutex<Option<Instant>>,
}

impl Counters {
    fn snapshot(&self) -> LinkStats {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        LinkStats {
            frames: g(&self.frames),
            signed_without_key: g(&self.signed_without_key),
            dropped_unsigned: g(&self.dropped_unsigned),
            dropped_bad_signature: g(&self.dropped_bad_signature),
            dropped_replay: g(&self.dropped_replay),
            undecodable: g(&self.undecodable),
            gcs_heartbeats: g(&self.gcs_heartbeats),
            mission_messages: g(&self.mission_messages),
            queue_overflow: g(&self.queue_overflow),
        }
    }
}

fn bump(a: &AtomicU64) {
    a.fetch_add(1, Ordering::Relaxed);
}

/// The writing half shared by the heartbeat task and the transfers.
struct Sender {
    conn: Arc<Conn>,
    own_system: u8,
    own_component: u8,
    sequence: AtomicU8,
    signing: Option<Arc<SigningData>>,
    /// Held across sign + send so signature timestamps leave in order.
    lock: Mutex<()>,
}

impl Sender {
    async fn send(&self, msg: &MavMessage) -> std::io::Result<()> {
        let _guard = self.lock.lock().await;
        let header = MavHeader {
            system_id: u32::from(self.own_system),
            component_id: self.own_component,
            sequence: self.sequence.fetch_add(1, Ordering::Relaxed),
        };
        let mut raw = MAVLinkV2MessageRaw::new();
        match &self.signing {
            Some(sd) => {
                raw.serialize_message_for_signing(header, msg);
                sd.sign_message(&mut raw);
            }
            None => raw.serialize_message(header, msg),
        }
        self.conn
            .send_raw(&MAVLinkMessageRaw::V2(raw))
            .await
            .map(|_| ())
            .map_err(|e| match e {
                mavlink::error::MessageWriteError::Io(io) => io,
                other => std::io::Error::other(other.to_string()),
            })
    }
}

/// An open MAVLink link to one vehicle. Dropping it stops its tasks and closes
/// the socket.
pub struct Link {
    url: String,
    sender: Arc<Sender>,
    pub(super) rx: Mutex<mpsc::Receiver<(MavHeader, MavMessage)>>,
    vehicle: VehicleInfo,
    counters: Arc<Counters>,
    has_key: bool,
    closed: watch::Receiver<bool>,
    telemetry: Telemetry,
    tasks: Vec<JoinHandle<()>>,
}

/// The optional subscriber of the vehicle's other messages (see [`Link::subscribe`]).
type Telemetry = Arc<StdMutex<Option<mpsc::Sender<(MavHeader, MavMessage)>>>>;

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link")
            .field("url", &self.url)
            .field("vehicle", &self.vehicle)
            .field("signing", &self.has_key)
            .finish()
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

/// Capacity of the queue of mission messages between the reception task and a
/// transfer; when no transfer reads, further messages are dropped (and counted).
const QUEUE: usize = 4096;

/// Checks the URL's form: `scheme:host:port` with a supported scheme.
pub fn validate_url(url: &str) -> Result<(), LinkError> {
    let bad = |reason: &str| LinkError::BadUrl {
        url: url.to_string(),
        reason: reason.to_string(),
    };
    let (scheme, addr) = url.split_once(':').ok_or_else(|| bad("missing scheme"))?;
    match scheme {
        "udpin" | "udpout" | "udpbcast" | "tcpin" | "tcpout" => {}
        "serial" => return Err(bad("serial links are not built into this program")),
        _ => return Err(bad(&format!("unsupported scheme {scheme:?}"))),
    }
    let (host, port) = addr.rsplit_once(':').ok_or_else(|| bad("missing :port"))?;
    if host.is_empty() {
        return Err(bad("missing host"));
    }
    match port.parse::<u16>() {
        Ok(0) if !matches!(scheme, "udpin" | "tcpin") => Err(bad("port 0")),
        Ok(_) => Ok(()),
        Err(_) => Err(bad(&format!("bad port {port:?}"))),
    }
}

impl Link {
    /// Opens `cfg.url`, starts the 1 Hz GCS heartbeat (the first one at once, so a
    /// `udpout` vehicle learns our address) and waits for the vehicle's heartbeat.
    pub async fn connect(cfg: LinkConfig) -> Result<Link, LinkError> {
        validate_url(&cfg.url)?;
        let url = cfg.url.clone();
        let secs = cfg.heartbeat_timeout.as_secs_f64();
        let mut conn = match tokio::time::timeout(
            cfg.heartbeat_timeout,
            mavlink::connect_async::<MavMessage>(&url),
        )
        .await
        {
            Ok(Ok(c)) => c,
            Ok(Err(e)) if e.kind() == std::io::ErrorKind::AddrNotAvailable => {
                return Err(LinkError::BadUrl {
                    url,
                    reason: e.to_string(),
                })
            }
            Ok(Err(source)) => return Err(LinkError::Io { url, source }),
            Err(_) => {
                return Err(LinkError::NoHeartbeat {
                    url,
                    secs,
                    hint: " (nothing connected / the connection did not open)".into(),
                })
            }
        };
        conn.set_protocol_version(mavlink::MavlinkVersion::V2);
        conn.set_allow_recv_any_version(true);
        let conn = Arc::new(conn);
        let signing = cfg.signing_key.map(|key| {
            Arc::new(SigningData::from_config(SigningConfig::new(
                key,
                cfg.signing_link_id,
                true,
                false,
            )))
        });
        let sender = Arc::new(Sender {
            conn: conn.clone(),
            own_system: cfg.own_system,
            own_component: cfg.own_component,
            sequence: AtomicU8::new(0),
            signing: signing.clone(),
            lock: Mutex::new(()),
        });
        let counters = Arc::new(Counters::default());
        let (tx, rx) = mpsc::channel(QUEUE);
        let (vehicle_tx, mut vehicle_rx) = watch::channel::<Option<VehicleInfo>>(None);
        let (closed_tx, closed_rx) = watch::channel(false);
        let seen_systems = Arc::new(StdMutex::new(BTreeSet::new()));
        let telemetry: Telemetry = Arc::new(StdMutex::new(None));

        let rx_task = tokio::spawn(receive_loop(ReceiveCtx {
            conn,
            signing: signing.zip(cfg.signing_key),
            counters: counters.clone(),
            tx,
            vehicle: vehicle_tx,
            closed: closed_tx,
            cfg: cfg.clone(),
            seen_systems: seen_systems.clone(),
            telemetry: telemetry.clone(),
        }));
        let hb_task = tokio::spawn(heartbeat_loop(sender.clone()));
        let tasks = vec![rx_task, hb_task];

        let found =
            tokio::time::timeout(cfg.heartbeat_timeout, vehicle_rx.wait_for(Option::is_some)).await;
        let vehicle = match found {
            Ok(Ok(v)) => v.clone().expect("waited for Some"),
            _ => {
                for t in &tasks {
                    t.abort();
                }
                let hint =
                    no_heartbeat_hint(&cfg, &counters.snapshot(), &seen_systems.lock().unwrap());
                return Err(LinkError::NoHeartbeat { url, secs, hint });
            }
        };
        let mut vehicle = vehicle;
        if let Some(f) = cfg.flavor {
            vehicle.flavor = f;
        }
        tracing::info!(
            "vehicle {}/{} ({:?}, {:?}) at {url}{}",
            vehicle.system_id,
            vehicle.component_id,
            vehicle.mav_type,
            vehicle.autopilot,
            if vehicle.signed { ", signed" } else { "" }
        );
        Ok(Link {
            url,
            sender,
            rx: Mutex::new(rx),
            vehicle,
            counters,
            has_key: cfg.signing_key.is_some(),
            closed: closed_rx,
            telemetry,
            tasks,
        })
    }

    /// The vehicle found at connect time.
    pub fn vehicle(&self) -> &VehicleInfo {
        &self.vehicle
    }

    /// The URL this link was opened with.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Our (system, component) ids.
    pub fn own_ids(&self) -> (u8, u8) {
        (self.sender.own_system, self.sender.own_component)
    }

    /// Whether outgoing frames are signed.
    pub fn signing(&self) -> bool {
        self.has_key
    }

    /// Reception counters so far.
    pub fn stats(&self) -> LinkStats {
        self.counters.snapshot()
    }

    /// Time since the vehicle's last heartbeat.
    pub fn since_vehicle_heartbeat(&self) -> Duration {
        self.counters
            .vehicle_heartbeat
            .lock()
            .unwrap()
            .map_or(Duration::MAX, |t| t.elapsed())
    }

    /// Whether the reception side ended (TCP peer closed the connection).
    pub fn is_closed(&self) -> bool {
        *self.closed.borrow()
    }

    /// Subscribes to every message of the vehicle that is not part of the mission
    /// protocol (telemetry, `COMMAND_ACK`, `STATUSTEXT`, its heartbeats), from
    /// now on; a new subscription replaces the previous one. When the receiver
    /// lags by more than the queue (4096 messages) newer messages are dropped
    /// and counted as `queue_overflow`.
    pub fn subscribe(&self) -> mpsc::Receiver<(MavHeader, MavMessage)> {
        let (tx, rx) = mpsc::channel(QUEUE);
        *self.telemetry.lock().unwrap() = Some(tx);
        rx
    }

    /// Sends one message with our header (signed when a key is set).
    pub async fn send(&self, msg: &MavMessage) -> Result<(), LinkError> {
        self.sender.send(msg).await.map_err(|source| LinkError::Io {
            url: self.url.clone(),
            source,
        })
    }
}

fn no_heartbeat_hint(cfg: &LinkConfig, s: &LinkStats, seen: &BTreeSet<(u8, u8)>) -> String {
    let mut hints = Vec::new();
    if s.dropped_bad_signature > 0 {
        hints.push(format!(
            "{} frame(s) with a MAVLink 2 signature that does not match our key were dropped: is the signing key right?",
            s.dropped_bad_signature
        ));
    }
    if s.dropped_unsigned > 0 {
        hints.push(format!(
            "{} unsigned frame(s) were dropped because signing is on: does the vehicle use signing?",
            s.dropped_unsigned
        ));
    }
    if !seen.is_empty() && (cfg.target_system.is_some() || cfg.target_component.is_some()) {
        let list: Vec<String> = seen.iter().map(|(s, c)| format!("{s}/{c}")).collect();
        hints.push(format!(
            "heard non-GCS heartbeats from {} but the target is {}/{}",
            list.join(", "),
            cfg.target_system.map_or("any".into(), |v| v.to_string()),
            cfg.target_component.map_or("any".into(), |v| v.to_string()),
        ));
    }
    if s.gcs_heartbeats > 0 && seen.is_empty() {
        hints.push("only ground-station heartbeats were heard".into());
    }
    if s.frames == 0 {
        hints.push(if cfg.signing_key.is_some() {
            "no MAVLink frame was received at all; a vehicle that requires MAVLink 2 signing \
             ignores us if the key does not match"
                .into()
        } else {
            "no MAVLink frame was received at all; a vehicle that requires MAVLink 2 signing \
             ignores unsigned messages: supply its signing key"
                .into()
        });
    }
    if hints.is_empty() {
        String::new()
    } else {
        format!(" ({})", hints.join("; "))
    }
}

async fn heartbeat_loop(sender: Arc<Sender>) {
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let mut every = tokio::time::interval(Duration::from_secs(1));
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        every.tick().await;
        if let Err(e) = sender.send(&hb).await {
            tracing::debug!("heartbeat not sent: {e}");
        }
    }
}

struct ReceiveCtx {
    conn: Arc<Conn>,
    signing: Option<(Arc<SigningData>, [u8; 32])>,
    counters: Arc<Counters>,
    tx: mpsc::Sender<(MavHeader, MavMessage)>,
    vehicle: watch::Sender<Option<VehicleInfo>>,
    closed: watch::Sender<bool>,
    cfg: LinkConfig,
    seen_systems: Arc<StdMutex<BTreeSet<(u8, u8)>>>,
    telemetry: Telemetry,
}

/// MISSION_ACK's message id, and the offset of its `type` byte in the payload.
const MISSION_ACK_ID: u32 = 47;
const MISSION_ACK_TYPE_OFFSET: usize = 2;

fn is_mission_message(msg: &MavMessage) -> bool {
    matches!(
        msg,
        MavMessage::MISSION_ITEM(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_CLEAR_ALL(_)
            | MavMessage::MISSION_ACK(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_REQUEST_LIST(_)
    )
}

/// Decodes a raw frame; a `MISSION_ACK` whose result is not a value the spec
/// defines is decoded as `MAV_MISSION_ERROR` (a refusal must not be ignored).
fn decode(raw: &MAVLinkMessageRaw) -> Result<MavMessage, ParserError> {
    match MavMessage::parse(raw.version(), raw.message_id(), raw.payload()) {
        Err(ParserError::InvalidEnum { enum_type, value })
            if raw.message_id() == MISSION_ACK_ID && enum_type == "MavMissionResult" =>
        {
            tracing::warn!("MISSION_ACK with unknown result {value}, taken as MAV_MISSION_ERROR");
            let mut p = raw.payload().to_vec();
            if p.len() > MISSION_ACK_TYPE_OFFSET {
                p[MISSION_ACK_TYPE_OFFSET] = 1;
            }
            MavMessage::parse(raw.version(), raw.message_id(), &p)
        }
        other => other,
    }
}

async fn receive_loop(ctx: ReceiveCtx) {
    loop {
        let raw = match ctx.conn.recv_raw().await {
            Ok(raw) => raw,
            Err(MessageReadError::Io(e)) => {
                tracing::debug!("link receive ended: {e}");
                break;
            }
            Err(e) => {
                tracing::debug!("receive error: {e}");
                continue;
            }
        };
        bump(&ctx.counters.frames);
        let signed = matches!(&raw, MAVLinkMessageRaw::V2(v2) if v2.incompatibility_flags() & mavlink::consts::v2::IFLAG_SIGNED != 0);
        if let Some((sd, key)) = &ctx.signing {
            let ok = match &raw {
                MAVLinkMessageRaw::V1(_) => false,
                MAVLinkMessageRaw::V2(v2) => sd.verify_signature(v2),
            };
            if !ok {
                if let (true, MAVLinkMessageRaw::V2(v2)) = (signed, &raw) {
                    let mut sig = [0u8; mavlink::consts::v2::SIGNATURE_VALUE_SIZE];
                    v2.calculate_signature(key, &mut sig);
                    if sig == v2.signature_value() {
                        bump(&ctx.counters.dropped_replay);
                        tracing::debug!(
                            "dropped a frame (msg id {}) from {}/{}: replayed signature timestamp",
                            raw.message_id(),
                            raw.system_id(),
                            raw.component_id()
                        );
                    } else {
                        bump(&ctx.counters.dropped_bad_signature);
                        tracing::debug!("dropped a frame (msg id {}) from {}/{}: signature does not match our key", raw.message_id(), raw.system_id(), raw.component_id());
                    }
                } else {
                    bump(&ctx.counters.dropped_unsigned);
                    tracing::debug!(
                        "dropped an unsigned frame (msg id {}) from {}/{}: signing is required",
                        raw.message_id(),
                        raw.system_id(),
                        raw.component_id()
                    );
                }
                continue;
            }
        } else if signed {
            bump(&ctx.counters.signed_without_key);
        }
        let msg = match decode(&raw) {
            Ok(m) => m,
            Err(e) => {
                bump(&ctx.counters.undecodable);
                tracing::debug!("undecodable frame (msg id {}): {e}", raw.message_id());
                continue;
            }
        };
        let header = MavHeader {
            system_id: raw.system_id(),
            component_id: raw.component_id(),
            sequence: raw.sequence(),
        };
        if let MavMessage::HEARTBEAT(hb) = &msg {
            on_heartbeat(&ctx, &header, hb, signed);
        }
        if is_mission_message(&msg) {
            bump(&ctx.counters.mission_messages);
            if ctx.tx.try_send((header, msg)).is_err() {
                bump(&ctx.counters.queue_overflow);
            }
        } else if let Some(tx) = ctx.telemetry.lock().unwrap().as_ref() {
            if tx.try_send((header, msg)).is_err() {
                bump(&ctx.counters.queue_overflow);
            }
        }
    }
    let _ = ctx.closed.send(true);
}

fn on_heartbeat(ctx: &ReceiveCtx, header: &MavHeader, hb: &HEARTBEAT_DATA, signed: bool) {
    let Ok(sys) = u8::try_from(header.system_id) else {
        return;
    };
    let comp = header.component_id;
    if (sys, comp) == (ctx.cfg.own_system, ctx.cfg.own_component) {
        return; // our own echo (broadcast links)
    }
    if hb.mavtype == MavType::MAV_TYPE_GCS {
        bump(&ctx.counters.gcs_heartbeats);
        return;
    }
    ctx.seen_systems.lock().unwrap().insert((sys, comp));
    if let Some(v) = ctx.vehicle.borrow().as_ref() {
        if (v.system_id, v.component_id) == (sys, comp) {
            *ctx.counters.vehicle_heartbeat.lock().unwrap() = Some(Instant::now());
        }
        return;
    }
    if ctx.cfg.target_system.is_some_and(|t| t != sys)
        || ctx.cfg.target_component.is_some_and(|t| t != comp)
    {
        return;
    }
    let info = VehicleInfo {
        system_id: sys,
        component_id: comp,
        mav_type: hb.mavtype,
        autopilot: hb.autopilot,
        flavor: Flavor::from_autopilot(hb.autopilot),
        signed,
    };
    *ctx.counters.vehicle_heartbeat.lock().unwrap() = Some(Instant::now());
    let _ = ctx.vehicle.send(Some(info));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_validated() {
        for ok in [
            "udpin:0.0.0.0:14550",
            "udpout:127.0.0.1:14550",
            "tcpout:localhost:5760",
            "udpin:127.0.0.1:0",
            "tcpin:0.0.0.0:5760",
        ] {
            assert!(validate_url(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "127.0.0.1:14550",
            "udp:1.2.3.4:5",
            "udpout:1.2.3.4",
            "udpout::5",
            "udpout:1.2.3.4:x",
            "udpout:1.2.3.4:70000",
            "serial:/dev/ttyUSB0:57600",
            "file:/tmp/x",
            "udpout:1.2.3.4:0",
        ] {
            let e = validate_url(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad}: {e}");
            assert!(e.to_string().contains(bad), "{e}");
        }
    }

    #[test]
    fn flavor_from_autopilot() {
        assert_eq!(
            Flavor::from_autopilot(MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA),
            Flavor::ArduPilot
        );
        assert_eq!(
            Flavor::from_autopilot(MavAutopilot::MAV_AUTOPILOT_PX4),
            Flavor::Px4
        );
        assert_eq!(
            Flavor::from_autopilot(MavAutopilot::MAV_AUTOPILOT_INVALID),
            Flavor::Generic
        );
    }

    #[test]
    fn unknown_ack_result_decoded_as_error() {
        let ack = MavMessage::MISSION_ACK(mavlink::dialects::ardupilotmega::MISSION_ACK_DATA {
            target_system: 1,
            target_component: 1,
            mavtype: mavlink::dialects::ardupilotmega::MavMissionResult::MAV_MISSION_NO_SPACE,
            mission_type:
                mavlink::dialects::ardupilotmega::MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 7,
        });
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(MavHeader::default(), &ack);
        let mut bytes = raw.into_inner();
        // payload starts after STX + 9 header bytes
        bytes[10 + MISSION_ACK_TYPE_OFFSET] = 99;
        let patched = MAVLinkV2MessageRaw::from_bytes_unparsed(bytes);
        let m = decode(&MAVLinkMessageRaw::V2(patched)).unwrap();
        match m {
            MavMessage::MISSION_ACK(d) => {
                assert_eq!(
                    d.mavtype,
                    mavlink::dialects::ardupilotmega::MavMissionResult::MAV_MISSION_ERROR
                )
            }
            other => panic!("{other:?}"),
        }
    }

    use crate::link::transfer::{Transfer, TransferConfig, Upload};
    use crate::mission::MissionItem;
    use proptest::prelude::*;

    /// Message ids of the mission protocol (what the decoder hands to a transfer).
    const MISSION_IDS: [u32; 8] = [39, 40, 43, 44, 45, 47, 51, 73];

    fn wp(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: 3,
            command: 16,
            current: u8::from(seq == 0),
            autocontinue: 1,
            param1: 0.0,
            param2: 1.0,
            param3: 0.0,
            param4: 0.0,
            x: 495_730_000 + i32::from(seq),
            y: 110_270_000,
            z: 40.0,
            mission_type: 0,
        }
    }

    /// A MAVLink 2 frame with an arbitrary payload (length and bytes) for one
    /// of the mission message ids, from system 1/1, as the reception task would
    /// see it once the CRC passed.
    fn frame(id_pick: usize, payload: &[u8], sys: u8) -> MAVLinkMessageRaw {
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(
            MavHeader {
                system_id: u32::from(sys),
                component_id: 1,
                sequence: 0,
            },
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        );
        let mut bytes = raw.into_inner();
        let id = MISSION_IDS[id_pick % MISSION_IDS.len()];
        bytes[1] = payload.len() as u8;
        bytes[7..10].copy_from_slice(&id.to_le_bytes()[..3]);
        bytes[10..10 + payload.len()].copy_from_slice(payload);
        MAVLinkMessageRaw::V2(MAVLinkV2MessageRaw::from_bytes_unparsed(bytes))
    }

    #[test]
    fn crafted_frame_decodes() {
        // MISSION_REQUEST_INT (id 51, index 6) wire order: seq u16 LE, target
        // system, target component, mission_type: seq 3 for 255/190.
        let raw = frame(6, &[3, 0, 255, 190, 0], 1);
        match decode(&raw).unwrap() {
            MavMessage::MISSION_REQUEST_INT(d) => {
                assert_eq!((d.seq, d.target_system, d.target_component), (3, 255, 190))
            }
            other => panic!("{other:?}"),
        }
        // MISSION_ACK (id 47, index 5): target 255/190, type 0 = ACCEPTED.
        let raw = frame(5, &[255, 190, 0], 1);
        assert!(matches!(decode(&raw).unwrap(), MavMessage::MISSION_ACK(_)));
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

        /// Random byte strings through the decoder into an upload: never a
        /// panic, and success only after an ACCEPTED MISSION_ACK from the
        /// vehicle once every item was requested.
        #[test]
        fn random_frames_never_fake_an_upload(
            frames in prop::collection::vec(
                (0usize..8, prop::collection::vec(any::<u8>(), 0..60), prop::bool::weighted(0.9), 0u64..400),
                0..120,
            ),
            n in 1u16..5,
        ) {
            let items: Vec<MissionItem> = (0..n).map(wp).collect();
            let cfg = TransferConfig::default();
            let mut up = Upload::new(&items, 1, 1, cfg).unwrap();
            let mut now = Duration::ZERO;
            up.start(now);
            let mut requested = vec![false; usize::from(n)];
            for (id, payload, from_vehicle, dt) in frames {
                now += Duration::from_millis(dt);
                let raw = frame(id, &payload, if from_vehicle { 1 } else { 7 });
                let Ok(msg) = decode(&raw) else { continue };
                let before = up.outcome().is_some();
                let h = MavHeader { system_id: raw.system_id(), component_id: raw.component_id(), sequence: 0 };
                let for_us = |t: u8| t == 255 || t == 0;
                match &msg {
                    MavMessage::MISSION_REQUEST_INT(d) if from_vehicle && for_us(d.target_system) && d.seq < n
                        && d.mission_type == mavlink::dialects::ardupilotmega::MavMissionType::MAV_MISSION_TYPE_MISSION => {
                        requested[usize::from(d.seq)] = true;
                    }
                    MavMessage::MISSION_REQUEST(d) if from_vehicle && for_us(d.target_system) && d.seq < n
                        && d.mission_type == mavlink::dialects::ardupilotmega::MavMissionType::MAV_MISSION_TYPE_MISSION => {
                        requested[usize::from(d.seq)] = true;
                    }
                    _ => {}
                }
                up.on_message(&h, &msg, now);
                up.on_tick(now);
                if !before {
                    if let Some(Ok(())) = up.outcome() {
                        let accepted = matches!(&msg, MavMessage::MISSION_ACK(a)
                            if a.mavtype == mavlink::dialects::ardupilotmega::MavMissionResult::MAV_MISSION_ACCEPTED);
                        prop_assert!(from_vehicle && accepted, "success without the vehicle's ACCEPTED ack: {:?}", msg);
                        prop_assert!(requested.iter().all(|&r| r), "success before every item was requested");
                    }
                }
            }
        }
    }
}
