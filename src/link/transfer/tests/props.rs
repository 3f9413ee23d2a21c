//! Property tests: random message sequences into each machine.

// The deprecated MISSION_ITEM / MISSION_REQUEST are handled on purpose (legacy vehicles).
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::{MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA};

use super::*;
use proptest::prelude::*;

#[derive(Debug, Clone)]
enum Ev {
    Tick(u64),
    Msg {
        from_target: bool,
        for_us: bool,
        mission: bool,
        kind: u8,
        seq: u16,
        result: u8,
    },
}

fn ev() -> impl Strategy<Value = Ev> {
    prop_oneof![
        (0u64..3000).prop_map(Ev::Tick),
        (
            prop::bool::weighted(0.85),
            prop::bool::weighted(0.9),
            prop::bool::weighted(0.9),
            0u8..8,
            0u16..8,
            0u8..16
        )
            .prop_map(
                |(from_target, for_us, mission, kind, seq, result)| Ev::Msg {
                    from_target,
                    for_us,
                    mission,
                    kind,
                    seq,
                    result
                }
            ),
    ]
}

fn build(kind: u8, seq: u16, result: u8, for_us: bool, mission: bool) -> MavMessage {
    let ts = if for_us { GCS } else { 17 };
    let mt = if mission {
        MavMissionType::MAV_MISSION_TYPE_MISSION
    } else {
        MavMissionType::MAV_MISSION_TYPE_RALLY
    };
    let mut it = item(seq);
    it.seq = seq;
    match kind {
        0 => MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: ts,
            target_component: 190,
            mission_type: mt,
        }),
        1 => MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system: ts,
            target_component: 190,
            mission_type: mt,
        }),
        2 => MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: ts,
            target_component: 190,
            mavtype: ALL_RESULTS[usize::from(result)],
            mission_type: mt,
            opaque_id: 0,
        }),
        3 => MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: seq,
            target_system: ts,
            target_component: 190,
            mission_type: mt,
            opaque_id: 0,
        }),
        4 | 5 => {
            let mut m = item_to_message(&it, ts, 190).unwrap();
            if let MavMessage::MISSION_ITEM_INT(d) = &mut m {
                d.mission_type = mt;
            }
            m
        }
        6 => heartbeat(),
        _ => MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: ts,
            target_component: 190,
            mission_type: mt,
        }),
    }
}

/// Whether the message is a request the upload must count: from the target,
/// for us, for the flight mission.
fn counts(from_target: bool, for_us: bool, mission: bool) -> bool {
    from_target && for_us && mission
}

/// The fixed timings without restarts: the models below follow one attempt
/// (the restarts and the adaptive machine are the fuzz target's and
/// `adaptive.rs`'s).
fn props_cfg() -> TransferConfig {
    TransferConfig {
        max_restarts: 0,
        ..cfg()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn upload_never_panics_and_succeeds_only_after_full_ack(
        n in 0u16..6,
        events in prop::collection::vec(ev(), 0..80),
    ) {
        let mut up = Upload::new(&items(n), VS, VC, props_cfg()).unwrap();
        let mut now = 0u64;
        let mut out = up.start(ms(now));
        prop_assert!(is_count(&out, n));
        let mut requested = vec![false; usize::from(n)];
        let mut was_done = false;
        for e in events {
            let before = up.outcome().cloned();
            match e {
                Ev::Tick(dt) => {
                    now += dt;
                    out = up.on_tick(ms(now));
                    if let Some(Ok(())) = up.outcome() {
                        prop_assert!(before == Some(Ok(())), "success on a tick");
                    }
                }
                Ev::Msg { from_target, for_us, mission, kind, seq, result } => {
                    let m = build(kind, seq, result, for_us, mission);
                    let h = if from_target { vehicle() } else { hdr(VS, 42) };
                    out = up.on_message(&h, &m, ms(now));
                    let valid = counts(from_target, for_us, mission);
                    if valid && kind <= 1 && seq < n && before.is_none() {
                        requested[usize::from(seq)] = true;
                        prop_assert_eq!(sent_item_seq(&out), seq);
                    }
                    if before.is_none() {
                        if let Some(Ok(())) = up.outcome() {
                            prop_assert!(valid && kind == 2 && result == 0, "success without an ACCEPTED ack from the target");
                            prop_assert!(requested.iter().all(|&r| r), "success before every item was requested");
                        }
                    }
                }
            }
            for m in &out {
                // Only mission-protocol messages for the target.
                let ok = match m {
                    MavMessage::MISSION_COUNT(d) => d.count == n && d.target_system == VS,
                    MavMessage::MISSION_ITEM_INT(d) => d.seq < n && requested[usize::from(d.seq)] && d.target_system == VS,
                    MavMessage::MISSION_ACK(d) => d.target_system == VS,
                    _ => false,
                };
                prop_assert!(ok, "unexpected output {:?}", m);
            }
            if was_done {
                prop_assert_eq!(up.outcome().cloned(), before, "outcome changed after the end");
                prop_assert!(out.is_empty());
            }
            was_done = up.outcome().is_some();
            let (done, total) = up.progress();
            prop_assert!(done <= total && total == usize::from(n));
        }
    }

    #[test]
    fn download_never_panics_and_returns_only_received_items(
        events in prop::collection::vec(ev(), 0..120),
    ) {
        let mut dl = Download::new(VS, VC, props_cfg());
        let mut now = 0u64;
        dl.start(ms(now));
        let mut count: Option<u16> = None;
        let mut got_item = vec![false; 8];
        let mut was_done = false;
        for e in events {
            let before = dl.outcome().cloned();
            let out = match e {
                Ev::Tick(dt) => {
                    now += dt;
                    dl.on_tick(ms(now))
                }
                Ev::Msg { from_target, for_us, mission, kind, seq, result } => {
                    let m = build(kind, seq, result, for_us, mission);
                    let h = if from_target { vehicle() } else { hdr(VS, 42) };
                    let valid = counts(from_target, for_us, mission) && before.is_none();
                    if valid && kind == 3 && (count.is_none() || !got_item.iter().any(|&g| g)) {
                        count = Some(seq);
                        got_item = vec![false; 8];
                    }
                    if valid && (kind == 4 || kind == 5) && count.is_some_and(|c| seq < c) {
                        got_item[usize::from(seq)] = true;
                    }
                    dl.on_message(&h, &m, ms(now))
                }
            };
            if before.is_none() {
                if let Some(Ok(v)) = dl.outcome() {
                    let c = count.expect("success without a MISSION_COUNT");
                    prop_assert_eq!(v.len(), usize::from(c));
                    for (i, it) in v.iter().enumerate() {
                        prop_assert_eq!(usize::from(it.seq), i);
                        prop_assert!(got_item[i], "item {} never arrived", i);
                        prop_assert!(it.same_as(&item(it.seq)));
                    }
                    prop_assert!(is_ack(&out, MavMissionResult::MAV_MISSION_ACCEPTED));
                }
            }
            if was_done {
                prop_assert!(out.is_empty());
            }
            for m in &out {
                let ok = matches!(m,
                    MavMessage::MISSION_REQUEST_LIST(_) | MavMessage::MISSION_ACK(_))
                    || matches!(m, MavMessage::MISSION_REQUEST_INT(d) if count.is_some_and(|c| d.seq < c));
                prop_assert!(ok, "unexpected output {:?}", m);
            }
            was_done = dl.outcome().is_some();
        }
    }

    #[test]
    fn clear_never_panics(events in prop::collection::vec(ev(), 0..60)) {
        let mut cl = Clear::new(VS, VC, props_cfg());
        cl.start(ms(0));
        let mut now = 0;
        for e in events {
            let before = cl.outcome().cloned();
            match e {
                Ev::Tick(dt) => { now += dt; cl.on_tick(ms(now)); }
                Ev::Msg { from_target, for_us, mission, kind, seq, result } => {
                    let h = if from_target { vehicle() } else { hdr(VS, 42) };
                    cl.on_message(&h, &build(kind, seq, result, for_us, mission), ms(now));
                    if before.is_none() && cl.outcome() == Some(&Ok(())) {
                        prop_assert!(counts(from_target, for_us, mission) && kind == 2 && result == 0);
                    }
                }
            }
            if before.is_some() {
                prop_assert_eq!(cl.outcome().cloned(), before);
            }
        }
    }
}
