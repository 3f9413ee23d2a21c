//! The MAVLink connection to one vehicle: the socket, MAVLink 2 signing of
//! what we send, our 1 Hz GCS heartbeat, and the wait for the vehicle's.
//!
//! Outgoing frames are signed with the crate's [`SigningData::sign_message`]
//! and sent with `send_raw`, under one lock so the signature timestamps leave
//! in increasing order (the receiver rejects a timestamp older than the last
//! one of the stream as a replay). Reception is `receive.rs`; heartbeat
//! tracking and the telemetry subscription are [`crate::link::telemetry`].

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavComponent, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
};
use mavlink::{
    AsyncMavConnection, MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, SigningConfig,
    SigningData,
};
use tokio::sync::{mpsc, watch, Mutex};
use tokio::task::JoinHandle;

use crate::link::address::LinkAddress;
use crate::link::error::LinkError;
use crate::link::hints::{no_heartbeat_hint, HeartbeatWait};
use crate::link::receive::{receive_loop, Conn, Inbound, Reception};
use crate::link::stats::{Counters, LinkStats};
use crate::link::telemetry::{Heartbeats, Messages, Subscriber, VehicleFilter, VehicleInfo};
use crate::mission::Autopilot;

/// `MAV_COMP_ID_MISSIONPLANNER` (190), our default component id.
pub const MAV_COMP_ID_MISSIONPLANNER: u8 = MavComponent::MAV_COMP_ID_MISSIONPLANNER as u8;
/// The conventional GCS system id.
pub const GCS_SYSTEM_ID: u8 = 255;

/// How to open a [`Link`].
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// The vehicle's address: `udpin:0.0.0.0:14550`, `udpout:127.0.0.1:14550`,
    /// `tcpout:127.0.0.1:5760`, `tcpin:…`, `udpbcast:…`.
    pub address: LinkAddress,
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
    /// Mission flavour, overriding what the heartbeat says.
    pub flavor: Option<Autopilot>,
}

impl LinkConfig {
    /// Defaults for `address`.
    pub fn new(address: LinkAddress) -> Self {
        Self {
            address,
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
    address: LinkAddress,
    sender: Arc<Sender>,
    rx: Mutex<mpsc::Receiver<(MavHeader, Inbound)>>,
    vehicle: VehicleInfo,
    counters: Arc<Counters>,
    heartbeats: Arc<Heartbeats>,
    has_key: bool,
    closed: watch::Receiver<bool>,
    telemetry: Arc<Subscriber>,
    tasks: Vec<JoinHandle<()>>,
    /// The smoothed round trip the latest transfer measured.
    round_trip: std::sync::Mutex<Option<Duration>>,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link")
            .field("address", &self.address)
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
/// transfer (and of a telemetry subscription); when nobody reads, further
/// messages are dropped (and counted).
const QUEUE: usize = 4096;

/// Opens the socket; a connection that does not open within `timeout` counts
/// as no heartbeat.
async fn open(address: &LinkAddress, timeout: Duration) -> Result<Conn, LinkError> {
    let url = address.to_string();
    let secs = timeout.as_secs_f64();
    match tokio::time::timeout(
        timeout,
        mavlink::connect_async::<MavMessage>(address.as_str()),
    )
    .await
    {
        Ok(Ok(c)) => Ok(c),
        Ok(Err(e)) if e.kind() == std::io::ErrorKind::AddrNotAvailable => Err(LinkError::BadUrl {
            url,
            reason: e.to_string(),
        }),
        Ok(Err(source)) => Err(LinkError::Io { url, source }),
        Err(_) => Err(LinkError::NoHeartbeat {
            url,
            secs,
            hint: " (nothing connected / the connection did not open)".into(),
        }),
    }
}

/// The crate's signing state for `key` (outgoing frames signed, unsigned
/// incoming ones not allowed).
fn signing_data(key: [u8; 32], link_id: u8) -> Arc<SigningData> {
    Arc::new(SigningData::from_config(SigningConfig::new(
        key, link_id, true, false,
    )))
}

impl Link {
    /// Opens `cfg.address`, starts the 1 Hz GCS heartbeat (the first one at
    /// once, so a `udpout` vehicle learns our address) and waits for the
    /// vehicle's heartbeat.
    pub async fn connect(cfg: LinkConfig) -> Result<Link, LinkError> {
        let mut conn = open(&cfg.address, cfg.heartbeat_timeout).await?;
        conn.set_protocol_version(mavlink::MavlinkVersion::V2);
        conn.set_allow_recv_any_version(true);
        let conn = Arc::new(conn);
        let signing = cfg
            .signing_key
            .map(|key| signing_data(key, cfg.signing_link_id));
        let sender = Arc::new(Sender {
            conn: conn.clone(),
            own_system: cfg.own_system,
            own_component: cfg.own_component,
            sequence: AtomicU8::new(0),
            signing: signing.clone(),
            lock: Mutex::new(()),
        });
        let counters = Arc::new(Counters::default());
        let heartbeats = Arc::new(Heartbeats::new(VehicleFilter {
            own: (cfg.own_system, cfg.own_component),
            target_system: cfg.target_system,
            target_component: cfg.target_component,
        }));
        let telemetry = Arc::new(Subscriber::default());
        let (tx, rx) = mpsc::channel(QUEUE);
        let (closed_tx, closed_rx) = watch::channel(false);
        let mut found = heartbeats.found();
        let rx_task = tokio::spawn(receive_loop(Reception {
            conn,
            signing: signing.zip(cfg.signing_key),
            counters: counters.clone(),
            mission: tx,
            heartbeats: heartbeats.clone(),
            telemetry: telemetry.clone(),
            closed: closed_tx,
        }));
        let hb_task = tokio::spawn(heartbeat_loop(sender.clone()));
        let tasks = vec![rx_task, hb_task];

        let waited =
            tokio::time::timeout(cfg.heartbeat_timeout, found.wait_for(Option::is_some)).await;
        let Ok(Ok(v)) = waited else {
            for t in &tasks {
                t.abort();
            }
            let hint = no_heartbeat_hint(&HeartbeatWait {
                target_system: cfg.target_system,
                target_component: cfg.target_component,
                signing: cfg.signing_key.is_some(),
                stats: counters.snapshot(),
                seen: heartbeats.seen(),
            });
            return Err(LinkError::NoHeartbeat {
                url: cfg.address.to_string(),
                secs: cfg.heartbeat_timeout.as_secs_f64(),
                hint,
            });
        };
        let mut vehicle = v.clone().expect("waited for Some");
        drop(v);
        if let Some(f) = cfg.flavor {
            vehicle.flavor = Some(f);
        }
        tracing::info!(
            "vehicle {}/{} ({:?}, {:?}) at {}{}",
            vehicle.system_id,
            vehicle.component_id,
            vehicle.mav_type,
            vehicle.autopilot,
            cfg.address,
            if vehicle.signed { ", signed" } else { "" }
        );
        Ok(Link {
            address: cfg.address,
            sender,
            rx: Mutex::new(rx),
            vehicle,
            counters,
            heartbeats,
            has_key: cfg.signing_key.is_some(),
            closed: closed_rx,
            telemetry,
            tasks,
            round_trip: std::sync::Mutex::new(None),
        })
    }

    /// The vehicle found at connect time.
    pub fn vehicle(&self) -> &VehicleInfo {
        &self.vehicle
    }

    /// The address this link was opened with.
    pub fn address(&self) -> &LinkAddress {
        &self.address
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
        self.heartbeats.since_last()
    }

    /// The smoothed round trip the latest transfer on this link measured
    /// (the next transfer's resend timeout starts from it).
    pub fn round_trip(&self) -> Option<Duration> {
        *self.round_trip.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Records a transfer's smoothed round trip.
    pub(crate) fn set_round_trip(&self, rtt: Duration) {
        *self.round_trip.lock().unwrap_or_else(|e| e.into_inner()) = Some(rtt);
    }

    /// Whether the reception side ended (TCP peer closed the connection).
    pub fn is_closed(&self) -> bool {
        *self.closed.borrow()
    }

    /// The queue of mission-protocol messages (one transfer at a time holds it).
    pub(crate) fn mission_messages(&self) -> &Mutex<mpsc::Receiver<(MavHeader, Inbound)>> {
        &self.rx
    }

    /// Subscribes to every message of the vehicle that is not part of the mission
    /// protocol (telemetry, `COMMAND_ACK`, `STATUSTEXT`, its heartbeats), from
    /// now on; a new subscription replaces the previous one. When the receiver
    /// lags by more than the queue (4096 messages) newer messages are dropped
    /// and counted as `queue_overflow`.
    pub fn subscribe(&self) -> Messages {
        self.telemetry.subscribe(QUEUE)
    }

    /// Sends one message with our header (signed when a key is set).
    pub async fn send(&self, msg: &MavMessage) -> Result<(), LinkError> {
        self.sender.send(msg).await.map_err(|source| LinkError::Io {
            url: self.address.to_string(),
            source,
        })
    }
}

/// Our GCS heartbeat, once a second, the first one at once.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults() {
        let c = LinkConfig::new("udpout:127.0.0.1:14550".parse().unwrap());
        assert_eq!((c.own_system, c.own_component), (255, 190));
        assert_eq!(c.heartbeat_timeout, Duration::from_secs(5));
        assert_eq!(c.address.port(), 14550);
        assert!(c.flavor.is_none() && c.signing_key.is_none());
    }

    #[tokio::test]
    async fn silent_port_is_no_heartbeat_naming_the_address() {
        // Nobody listens on a freshly released port: the heartbeat wait runs out.
        let port = std::net::UdpSocket::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let address: LinkAddress = format!("udpout:127.0.0.1:{port}").parse().unwrap();
        let cfg = LinkConfig {
            heartbeat_timeout: Duration::from_millis(300),
            ..LinkConfig::new(address.clone())
        };
        let e = Link::connect(cfg).await.unwrap_err();
        assert!(matches!(e, LinkError::NoHeartbeat { .. }), "{e}");
        assert!(
            e.to_string().starts_with(&format!(
                "no heartbeat from a vehicle at {address} within 0.3 s"
            )),
            "{e}"
        );
    }
}
