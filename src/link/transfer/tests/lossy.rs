//! Closed-loop simulations: a lossy, duplicating vehicle on the fake clock.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::MISSION_ITEM_DATA;

use super::*;
use crate::link::codec::item_from_int;
use proptest::prelude::*;

/// A tiny deterministic RNG (xorshift) so a proptest seed drives the faults.
pub(super) struct Rng(pub(super) u64);

impl Rng {
    pub(super) fn chance(&mut self, p: f64) -> bool {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 > 1.0 - p
    }
}

/// Delivers `msgs` through a link that drops with `loss` and duplicates with `dup`.
pub(super) fn lossy(msgs: Vec<MavMessage>, rng: &mut Rng, loss: f64, dup: f64) -> Vec<MavMessage> {
    let mut out = Vec::new();
    for m in msgs {
        if rng.chance(loss) {
            continue;
        }
        if rng.chance(dup) {
            out.push(m.clone());
        }
        out.push(m);
    }
    out
}

/// The vehicle side of an upload: requests items in order, re-requests after
/// `rerequest_ms` (100) of silence, acknowledges at the end and again if the
/// last item comes back (as PX4 and the fake autopilot do); with
/// `cancel_after`, ends the transfer with OPERATION_CANCELLED after that many
/// re-requests of one item (as the fake autopilot's `--request-retries`).
pub(super) struct SimVehicle {
    pub(super) count: Option<u16>,
    pub(super) expected: u16,
    pub(super) got: Vec<MissionItem>,
    last_req: u64,
    pub(super) done: bool,
    legacy: bool,
    pub(super) rerequest_ms: u64,
    pub(super) cancel_after: Option<u32>,
    retries: u32,
    pub(super) cancels: u32,
}

impl SimVehicle {
    pub(super) fn new(legacy: bool) -> Self {
        SimVehicle {
            count: None,
            expected: 0,
            got: vec![],
            last_req: 0,
            done: false,
            legacy,
            rerequest_ms: 100,
            cancel_after: None,
            retries: 0,
            cancels: 0,
        }
    }

    fn request(&self, seq: u16) -> MavMessage {
        if self.legacy {
            req_legacy(seq)
        } else {
            req_int(seq)
        }
    }

    pub(super) fn on_message(
        &mut self,
        m: &MavMessage,
        now: u64,
        stray_acks: bool,
    ) -> Vec<MavMessage> {
        match m {
            MavMessage::MISSION_COUNT(d) => {
                self.count = Some(d.count);
                self.retries = 0;
                self.expected = 0;
                self.got.clear();
                self.done = d.count == 0;
                self.last_req = now;
                if self.done {
                    vec![ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED)]
                } else {
                    vec![self.request(0)]
                }
            }
            MavMessage::MISSION_ITEM_INT(d) => {
                let Some(count) = self.count else {
                    return vec![];
                };
                if self.done {
                    return if d.seq + 1 == count {
                        vec![ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED)]
                    } else {
                        vec![]
                    };
                }
                if d.seq < self.expected {
                    return vec![];
                }
                if d.seq > self.expected {
                    let mut v = vec![self.request(self.expected)];
                    if stray_acks {
                        v.insert(0, ack_msg(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE));
                    }
                    return v;
                }
                self.got.push(item_from_int(d));
                self.expected += 1;
                self.last_req = now;
                self.retries = 0;
                if self.expected == count {
                    self.done = true;
                    vec![ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED)]
                } else {
                    vec![self.request(self.expected)]
                }
            }
            _ => vec![],
        }
    }

    pub(super) fn on_tick(&mut self, now: u64) -> Vec<MavMessage> {
        if self.count.is_some() && !self.done && now >= self.last_req + self.rerequest_ms {
            self.last_req = now;
            if self.cancel_after.is_some_and(|n| self.retries >= n) {
                self.count = None;
                self.cancels += 1;
                return vec![ack_msg(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED)];
            }
            self.retries += 1;
            vec![self.request(self.expected)]
        } else {
            vec![]
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn upload_completes_over_a_lossy_link(
        n in 0u16..40,
        seed in 1u64..u64::MAX,
        loss in 0.0f64..0.4,
        dup in 0.0f64..0.3,
        legacy: bool,
        stray: bool,
        adaptive: bool,
    ) {
        let c = TransferConfig { timeout: ms(300), count_retries: 20, item_retries: 40, adaptive, ..cfg() };
        let want = items(n);
        let mut up = Upload::new(&want, VS, VC, c).unwrap();
        let mut veh = SimVehicle::new(legacy);
        let mut rng = Rng(seed);
        let mut to_vehicle = lossy(up.start(ms(0)), &mut rng, loss, dup);
        let mut now = 0u64;
        while up.outcome().is_none() && now < 600_000 {
            let mut to_gcs = Vec::new();
            for m in to_vehicle.drain(..) {
                to_gcs.extend(veh.on_message(&m, now, stray));
            }
            to_gcs.extend(veh.on_tick(now));
            for m in lossy(to_gcs, &mut rng, loss, dup) {
                to_vehicle.extend(up.on_message(&vehicle(), &m, ms(now)));
            }
            now += 10;
            to_vehicle.extend(up.on_tick(ms(now)));
            to_vehicle = lossy(to_vehicle, &mut rng, loss, dup);
        }
        match up.outcome() {
            Some(Ok(())) => {
                prop_assert!(veh.done, "success although the vehicle is not done");
                prop_assert_eq!(veh.got.len(), want.len());
                for (g, w) in veh.got.iter().zip(&want) {
                    prop_assert!(g.same_as(w));
                }
            }
            // With 40 % loss the retries can run out; then it is a timeout, never
            // a false success and never another error.
            Some(Err(TransferError::Timeout { .. })) => prop_assert!(loss > 0.2, "timeout at loss {}", loss),
            other => prop_assert!(false, "unexpected outcome {:?}", other),
        }
    }

    #[test]
    fn download_completes_over_a_lossy_link(
        n in 0u16..60,
        seed in 1u64..u64::MAX,
        loss in 0.0f64..0.4,
        dup in 0.0f64..0.3,
        legacy_items: bool,
        adaptive: bool,
    ) {
        let c = TransferConfig { timeout: ms(300), count_retries: 20, item_retries: 40, adaptive, ..cfg() };
        let stored = items(n);
        let mut dl = Download::new(VS, VC, c);
        let mut rng = Rng(seed);
        let mut to_vehicle = lossy(dl.start(ms(0)), &mut rng, loss, dup);
        let mut now = 0u64;
        let mut acked = false;
        while dl.outcome().is_none() && now < 600_000 {
            let mut to_gcs = Vec::new();
            for m in to_vehicle.drain(..) {
                match m {
                    MavMessage::MISSION_REQUEST_LIST(_) => to_gcs.push(count_msg(n)),
                    MavMessage::MISSION_REQUEST_INT(d) if d.seq < n => {
                        let it = &stored[usize::from(d.seq)];
                        if legacy_items && d.seq % 2 == 1 {
                            // float MISSION_ITEM for every other item
                            to_gcs.push(MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                                param1: it.param1, param2: it.param2, param3: it.param3, param4: it.param4,
                                x: (f64::from(it.x) / 1e7) as f32, y: (f64::from(it.y) / 1e7) as f32, z: it.z,
                                seq: it.seq, command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                                target_system: GCS, target_component: 190,
                                frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                current: it.current, autocontinue: it.autocontinue,
                                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                            }));
                        } else {
                            to_gcs.push(item_int(it));
                        }
                    }
                    MavMessage::MISSION_ACK(d) if d.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED => acked = true,
                    _ => {}
                }
            }
            for m in lossy(to_gcs, &mut rng, loss, dup) {
                to_vehicle.extend(dl.on_message(&vehicle(), &m, ms(now)));
            }
            now += 10;
            to_vehicle.extend(dl.on_tick(ms(now)));
            to_vehicle = lossy(to_vehicle, &mut rng, loss, dup);
        }
        match dl.outcome() {
            Some(Ok(got)) => {
                prop_assert_eq!(got.len(), stored.len());
                for (g, w) in got.iter().zip(&stored) {
                    prop_assert_eq!(g.seq, w.seq);
                    if legacy_items && w.seq % 2 == 1 {
                        prop_assert!((g.x - w.x).abs() <= 64 && (g.y - w.y).abs() <= 64);
                    } else {
                        prop_assert!(g.same_as(w));
                    }
                }
                let _ = acked; // the final ack may itself be lost
            }
            Some(Err(TransferError::Timeout { .. })) => prop_assert!(loss > 0.2, "timeout at loss {}", loss),
            other => prop_assert!(false, "unexpected outcome {:?}", other),
        }
    }
}
