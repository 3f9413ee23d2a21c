//! The vehicle as its messages show it: which vehicle it is (the first
//! heartbeat that matches the target), when it was last heard (its
//! heartbeats), and the subscription to everything else it sends (telemetry,
//! `COMMAND_ACK`, `STATUSTEXT`: what `fly` records).

use std::collections::BTreeSet;
use std::sync::Mutex as StdMutex;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{MavAutopilot, MavMessage, MavType, HEARTBEAT_DATA};
use mavlink::MavHeader;
use tokio::sync::{mpsc, watch};

use crate::link::stats::{bump, Counters};
use crate::mission::Autopilot;

/// The receiver of [`crate::link::Link::subscribe`]: the vehicle's non-mission
/// messages with their headers.
pub type Messages = mpsc::Receiver<(MavHeader, MavMessage)>;

/// The vehicle found by its heartbeat.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleInfo {
    /// Its MAVLink system id.
    pub system_id: u8,
    /// Its MAVLink component id.
    pub component_id: u8,
    /// The `type` of its heartbeat.
    pub mav_type: MavType,
    /// The `autopilot` of its heartbeat.
    pub autopilot: MavAutopilot,
    /// The mission flavour: from the heartbeat ([`flavor_of`]) unless the
    /// link config sets it; `None` for an autopilot that is neither ArduPilot
    /// nor PX4.
    pub flavor: Option<Autopilot>,
    /// Its heartbeat arrived MAVLink 2 signed.
    pub signed: bool,
}

/// The mission flavour a heartbeat's `autopilot` announces: ArduPilot, PX4, or
/// `None` (generic), which changes mission semantics (ArduPilot's item 0 is home).
pub fn flavor_of(autopilot: MavAutopilot) -> Option<Autopilot> {
    match autopilot {
        MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA => Some(Autopilot::Ardupilot),
        MavAutopilot::MAV_AUTOPILOT_PX4 => Some(Autopilot::Px4),
        _ => None,
    }
}

/// Which heartbeats count as the vehicle's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct VehicleFilter {
    /// Our own (system, component): our echo on broadcast links is ignored.
    pub(crate) own: (u8, u8),
    /// Only this system (default: the first one heard).
    pub(crate) target_system: Option<u8>,
    /// Only this component (default: the first non-GCS one).
    pub(crate) target_component: Option<u8>,
}

/// Heartbeat tracking, shared by the reception task and the link: finds the
/// vehicle, remembers every non-GCS sender (for the no-heartbeat hint) and
/// when the vehicle's last heartbeat arrived.
#[derive(Debug)]
pub(crate) struct Heartbeats {
    filter: VehicleFilter,
    vehicle: watch::Sender<Option<VehicleInfo>>,
    seen: StdMutex<BTreeSet<(u8, u8)>>,
    last: StdMutex<Option<Instant>>,
}

impl Heartbeats {
    /// No vehicle yet.
    pub(crate) fn new(filter: VehicleFilter) -> Self {
        Self {
            filter,
            vehicle: watch::Sender::new(None),
            seen: StdMutex::new(BTreeSet::new()),
            last: StdMutex::new(None),
        }
    }

    /// A receiver that sees the vehicle once it is found.
    pub(crate) fn found(&self) -> watch::Receiver<Option<VehicleInfo>> {
        self.vehicle.subscribe()
    }

    /// The (system, component) of every non-GCS heartbeat heard.
    pub(crate) fn seen(&self) -> BTreeSet<(u8, u8)> {
        self.seen.lock().unwrap().clone()
    }

    /// Time since the vehicle's last heartbeat (`Duration::MAX` before the first).
    pub(crate) fn since_last(&self) -> Duration {
        self.last
            .lock()
            .unwrap()
            .map_or(Duration::MAX, |t| t.elapsed())
    }

    /// One heartbeat: our own echo and ground stations are not vehicles; the
    /// first one that passes the filter is the vehicle; later ones of the
    /// vehicle restart its clock.
    pub(crate) fn on_heartbeat(
        &self,
        header: &MavHeader,
        hb: &HEARTBEAT_DATA,
        signed: bool,
        counters: &Counters,
    ) {
        let Ok(sys) = u8::try_from(header.system_id) else {
            return;
        };
        let comp = header.component_id;
        if (sys, comp) == self.filter.own {
            return; // our own echo (broadcast links)
        }
        if hb.mavtype == MavType::MAV_TYPE_GCS {
            bump(&counters.gcs_heartbeats);
            return;
        }
        self.seen.lock().unwrap().insert((sys, comp));
        if let Some(v) = self.vehicle.borrow().as_ref() {
            if (v.system_id, v.component_id) == (sys, comp) {
                *self.last.lock().unwrap() = Some(Instant::now());
            }
            return;
        }
        if self.filter.target_system.is_some_and(|t| t != sys)
            || self.filter.target_component.is_some_and(|t| t != comp)
        {
            return;
        }
        let info = VehicleInfo {
            system_id: sys,
            component_id: comp,
            mav_type: hb.mavtype,
            autopilot: hb.autopilot,
            flavor: flavor_of(hb.autopilot),
            signed,
        };
        *self.last.lock().unwrap() = Some(Instant::now());
        self.vehicle.send_replace(Some(info));
    }
}

/// The optional subscriber of the vehicle's other messages.
#[derive(Debug, Default)]
pub(crate) struct Subscriber(StdMutex<Option<mpsc::Sender<(MavHeader, MavMessage)>>>);

impl Subscriber {
    /// A new subscription with a queue of `capacity`, replacing the previous one.
    pub(crate) fn subscribe(&self, capacity: usize) -> Messages {
        let (tx, rx) = mpsc::channel(capacity);
        *self.0.lock().unwrap() = Some(tx);
        rx
    }

    /// Hands a message to the subscriber, if any; `false` when it could not
    /// take it (queue full or receiver gone).
    pub(crate) fn forward(&self, header: MavHeader, msg: MavMessage) -> bool {
        match self.0.lock().unwrap().as_ref() {
            Some(tx) => tx.try_send((header, msg)).is_ok(),
            None => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hdr(sys: u8, comp: u8) -> MavHeader {
        MavHeader {
            system_id: u32::from(sys),
            component_id: comp,
            sequence: 0,
        }
    }

    fn hb(mavtype: MavType, autopilot: MavAutopilot) -> HEARTBEAT_DATA {
        HEARTBEAT_DATA {
            mavtype,
            autopilot,
            ..HEARTBEAT_DATA::default()
        }
    }

    #[test]
    fn flavor_from_autopilot() {
        assert_eq!(
            flavor_of(MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA),
            Some(Autopilot::Ardupilot)
        );
        assert_eq!(
            flavor_of(MavAutopilot::MAV_AUTOPILOT_PX4),
            Some(Autopilot::Px4)
        );
        assert_eq!(flavor_of(MavAutopilot::MAV_AUTOPILOT_INVALID), None);
        assert_eq!(flavor_of(MavAutopilot::MAV_AUTOPILOT_GENERIC), None);
    }

    #[test]
    fn first_matching_non_gcs_heartbeat_is_the_vehicle() {
        let hbs = Heartbeats::new(VehicleFilter {
            own: (255, 190),
            target_system: Some(2),
            target_component: None,
        });
        let counters = Counters::default();
        let quad = MavType::MAV_TYPE_QUADROTOR;
        let px4 = MavAutopilot::MAV_AUTOPILOT_PX4;
        // Our echo, a ground station, a vehicle that is not the target.
        hbs.on_heartbeat(&hdr(255, 190), &hb(quad, px4), false, &counters);
        hbs.on_heartbeat(
            &hdr(254, 190),
            &hb(MavType::MAV_TYPE_GCS, px4),
            false,
            &counters,
        );
        hbs.on_heartbeat(&hdr(1, 1), &hb(quad, px4), false, &counters);
        assert!(hbs.found().borrow().is_none());
        assert_eq!(hbs.since_last(), Duration::MAX);
        assert_eq!(counters.snapshot().gcs_heartbeats, 1);
        assert_eq!(hbs.seen(), BTreeSet::from([(1, 1)]));
        // The target.
        hbs.on_heartbeat(&hdr(2, 1), &hb(quad, px4), true, &counters);
        let v = hbs.found().borrow().clone().unwrap();
        assert_eq!((v.system_id, v.component_id, v.signed), (2, 1, true));
        assert_eq!(v.flavor, Some(Autopilot::Px4));
        assert!(hbs.since_last() < Duration::from_secs(5));
        // Another one later does not replace it.
        hbs.on_heartbeat(&hdr(2, 7), &hb(quad, px4), false, &counters);
        assert_eq!(hbs.found().borrow().as_ref().unwrap().component_id, 1);
    }

    #[test]
    fn subscriber_forwards_and_reports_overflow() {
        let s = Subscriber::default();
        assert!(s.forward(hdr(1, 1), MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())));
        let mut rx = s.subscribe(1);
        assert!(s.forward(hdr(1, 1), MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())));
        assert!(!s.forward(hdr(1, 1), MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())));
        assert!(rx.try_recv().is_ok());
    }
}
