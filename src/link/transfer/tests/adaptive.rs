//! The adaptive machines (the default config): RTO from measured round trips
//! with Karn's rule, probing ahead during uploads, restarts after the
//! vehicle cancels, undecodable items kept by a download, and a closed-loop
//! 65-item upload through 30 % loss each way on the fake clock.

use std::collections::VecDeque;

use super::lossy::{lossy, Rng, SimVehicle};
use super::*;
use crate::link::codec::RawItem;

/// The default (adaptive) config with a 50 ms RTO floor, which the worked
/// numbers below use (the default floor is 20 ms).
fn adaptive() -> TransferConfig {
    TransferConfig {
        rto_floor: ms(50),
        ..TransferConfig::default()
    }
}

/// The seqs of the items in `out`, in order.
fn item_seqs(out: &[MavMessage]) -> Vec<u16> {
    out.iter()
        .map(|m| match m {
            MavMessage::MISSION_ITEM_INT(d) => d.seq,
            other => panic!("expected MISSION_ITEM_INT, got {other:?}"),
        })
        .collect()
}

#[test]
fn upload_resends_after_the_measured_round_trip_and_probes_ahead() {
    let mut up = Upload::new(&items(3), VS, VC, adaptive()).unwrap();
    assert!(is_count(&up.start(ms(0)), 3));
    // Nothing measured yet: the first resend waits RFC 6298's initial 1 s.
    assert_eq!(up.next_deadline(), Some(ms(1000)));
    // COUNT → request 0 after 20 ms: SRTT 20, RTTVAR 10, RTO 20 + 4·10 = 60 ms.
    assert_eq!(
        item_seqs(&up.on_message(&vehicle(), &req_int(0), ms(20))),
        [0]
    );
    assert_eq!(up.stats().rtt_samples, 1);
    assert_eq!(up.stats().srtt, Some(ms(20)));
    assert_eq!(up.next_deadline(), Some(ms(80)));
    assert!(up.on_tick(ms(79)).is_empty());
    // No request for item 1 within the RTO: item 0 again and item 1 ahead.
    assert_eq!(item_seqs(&up.on_tick(ms(80))), [0, 1]);
    // Four resends at the RTO, then doubling: 140 (0 and 2 ahead), 200, 260
    // (0 and the last item, 2, as every item was sent), 320, then 440.
    assert_eq!(item_seqs(&up.on_tick(ms(140))), [0, 2]);
    assert_eq!(item_seqs(&up.on_tick(ms(200))), [0, 2]);
    assert!(up.on_tick(ms(259)).is_empty());
    assert_eq!(item_seqs(&up.on_tick(ms(260))), [0, 2]);
    assert_eq!(item_seqs(&up.on_tick(ms(320))), [0, 2]);
    assert_eq!(up.next_deadline(), Some(ms(440)));
    assert_eq!((up.stats().probes, up.stats().resends), (2, 5));
    // Karn: the request after resends is no sample; the next clean one is.
    assert_eq!(
        item_seqs(&up.on_message(&vehicle(), &req_int(1), ms(450))),
        [1]
    );
    assert_eq!(up.stats().rtt_samples, 1);
    assert_eq!(
        item_seqs(&up.on_message(&vehicle(), &req_int(2), ms(460))),
        [2]
    );
    assert_eq!(up.stats().rtt_samples, 2);
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(470),
    );
    assert_eq!(up.outcome(), Some(&Ok(())));
    assert_eq!(up.next_deadline(), None);
}

#[test]
fn items_probed_ahead_count_as_sent_for_the_final_ack() {
    // The vehicle takes the probed item 1 (its request for 1 was lost) and
    // acknowledges: success, although item 1 was never requested.
    let mut up = Upload::new(&items(2), VS, VC, adaptive()).unwrap();
    up.start(ms(0));
    up.on_message(&vehicle(), &req_int(0), ms(10));
    assert_eq!(item_seqs(&up.on_tick(ms(60))), [0, 1]);
    assert_eq!(up.progress(), (2, 2));
    up.on_message(
        &vehicle(),
        &ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED),
        ms(65),
    );
    assert_eq!(up.outcome(), Some(&Ok(())));
}

#[test]
fn fixed_timings_never_probe() {
    let mut up = Upload::new(&items(3), VS, VC, TransferConfig::fixed()).unwrap();
    up.start(ms(0));
    up.on_message(&vehicle(), &req_int(0), ms(10));
    assert!(up.on_tick(ms(1509)).is_empty());
    assert_eq!(item_seqs(&up.on_tick(ms(1510))), [0]);
    assert_eq!(up.stats().probes, 0);
}

#[test]
fn upload_restarts_when_the_vehicle_cancels() {
    let mut up = Upload::new(&items(3), VS, VC, adaptive()).unwrap();
    up.start(ms(0));
    up.on_message(&vehicle(), &req_int(0), ms(10));
    up.on_message(&vehicle(), &req_int(1), ms(20));
    let cancelled = ack_msg(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
    // Cancelled after 2 items: MISSION_COUNT again, progress back to 0.
    assert!(is_count(&up.on_message(&vehicle(), &cancelled, ms(30)), 3));
    assert!(up.outcome().is_none());
    assert_eq!(up.progress(), (0, 3));
    let r = up.restarts();
    assert_eq!(r.len(), 1);
    assert_eq!(
        (r[0].attempt, r[0].max, r[0].cause, r[0].done),
        (1, 3, MavMissionResult::MAV_MISSION_OPERATION_CANCELLED, 2)
    );
    assert_eq!(
        r[0].to_string(),
        "the vehicle ended the transfer after 2 item(s) with MISSION_ACK \
         MAV_MISSION_OPERATION_CANCELLED: restart 1 of 3"
    );
    // A MAV_MISSION_ERROR once items flow restarts too; three restarts in all.
    up.on_message(&vehicle(), &req_int(0), ms(40));
    let error = ack_msg(MavMissionResult::MAV_MISSION_ERROR);
    assert!(is_count(&up.on_message(&vehicle(), &error, ms(50)), 3));
    assert!(is_count(&up.on_message(&vehicle(), &cancelled, ms(60)), 3));
    assert_eq!(up.stats().restarts, 3);
    // The fourth end is final.
    assert!(up.on_message(&vehicle(), &cancelled, ms(70)).is_empty());
    assert_eq!(
        up.outcome(),
        Some(&Err(TransferError::Rejected {
            result: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
        }))
    );
}

#[test]
fn refusals_are_not_restarted() {
    // NO_SPACE is the vehicle's verdict on the mission; ERROR before any
    // request is "not accepting missions now": both final at once.
    for (result, after_request) in [
        (MavMissionResult::MAV_MISSION_NO_SPACE, true),
        (MavMissionResult::MAV_MISSION_ERROR, false),
    ] {
        let mut up = Upload::new(&items(3), VS, VC, adaptive()).unwrap();
        up.start(ms(0));
        if after_request {
            up.on_message(&vehicle(), &req_int(0), ms(10));
        }
        up.on_message(&vehicle(), &ack_msg(result), ms(20));
        assert_eq!(up.outcome(), Some(&Err(TransferError::Rejected { result })));
        assert!(up.restarts().is_empty());
    }
}

#[test]
fn download_measures_round_trips_and_starts_from_a_hint() {
    // Hint 10 ms: SRTT 10, RTTVAR 5, RTO 30 ms raised to the 50 ms floor.
    let cfg = TransferConfig {
        rtt_hint: Some(ms(10)),
        ..adaptive()
    };
    let mut dl = Download::new(VS, VC, cfg);
    dl.start(ms(0));
    assert_eq!(dl.next_deadline(), Some(ms(50)));
    // REQUEST_LIST → COUNT after 4 ms: a sample.
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &count_msg(2), ms(4))),
        0
    );
    assert_eq!(dl.stats().rtt_samples, 1);
    // Item 0 lost: re-requested after the RTO (50 ms floor), not 250 ms.
    assert!(dl.on_tick(ms(53)).is_empty());
    assert_eq!(requested_seq(&dl.on_tick(ms(54))), 0);
    // Karn: its answer is no sample; item 1's clean exchange is.
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(60));
    assert_eq!(dl.stats().rtt_samples, 1);
    let out = dl.on_message(&vehicle(), &item_int(&item(1)), ms(63));
    assert!(is_ack(&out, MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(dl.stats().rtt_samples, 2);
}

#[test]
fn download_restarts_when_the_vehicle_cancels() {
    let mut dl = Download::new(VS, VC, adaptive());
    dl.start(ms(0));
    dl.on_message(&vehicle(), &count_msg(2), ms(5));
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(10));
    let cancelled = ack_msg(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
    let out = dl.on_message(&vehicle(), &cancelled, ms(20));
    assert!(matches!(
        out.as_slice(),
        [MavMessage::MISSION_REQUEST_LIST(_)]
    ));
    assert_eq!(dl.progress(), (0, 0));
    assert_eq!(dl.restarts()[0].done, 1);
    dl.on_message(&vehicle(), &count_msg(2), ms(25));
    dl.on_message(&vehicle(), &item_int(&item(0)), ms(30));
    dl.on_message(&vehicle(), &item_int(&item(1)), ms(35));
    assert_eq!(dl.outcome().unwrap().as_ref().unwrap().len(), 2);
}

/// Item `seq` with a command and frame the dialect does not define.
fn vendor_item(seq: u16) -> RawItem {
    RawItem {
        item: MissionItem {
            command: 50_000,
            frame: 99,
            ..item(seq)
        },
        target_system: GCS,
        target_component: 190,
        legacy: false,
    }
}

#[test]
fn download_keeps_items_the_dialect_does_not_know() {
    // Item 1 of 3 is command 50000 in frame 99: kept with its numbers, once.
    let mut dl = Download::new(VS, VC, adaptive());
    dl.start(ms(0));
    dl.on_message(&vehicle(), &count_msg(3), ms(5));
    assert_eq!(
        requested_seq(&dl.on_message(&vehicle(), &item_int(&item(0)), ms(10))),
        1
    );
    let raw = vendor_item(1);
    assert_eq!(requested_seq(&dl.on_raw_item(&vehicle(), &raw, ms(15))), 2);
    assert!(
        dl.on_raw_item(&vehicle(), &raw, ms(16)).is_empty(),
        "duplicate"
    );
    // Another sender's, or another mission type's, is ignored.
    assert!(dl
        .on_raw_item(&hdr(9, 9), &vendor_item(2), ms(17))
        .is_empty());
    let mut fence = vendor_item(2);
    fence.item.mission_type = 1;
    assert!(dl.on_raw_item(&vehicle(), &fence, ms(18)).is_empty());
    dl.on_message(&vehicle(), &item_int(&item(2)), ms(20));
    let got = dl.outcome().unwrap().as_ref().unwrap();
    assert_eq!((got[1].command, got[1].frame, got[1].seq), (50_000, 99, 1));
    assert!(got[1].same_as(&raw.item));
    let s = dl.stats();
    assert_eq!((s.unknown_items, s.duplicates), (1, 1));
}

#[test]
fn upload_and_clear_ignore_raw_items() {
    let mut up = Upload::new(&items(1), VS, VC, adaptive()).unwrap();
    up.start(ms(0));
    assert!(up
        .on_raw_item(&vehicle(), &vendor_item(0), ms(1))
        .is_empty());
    let mut cl = Clear::new(VS, VC, adaptive());
    cl.start(ms(0));
    assert!(cl
        .on_raw_item(&vehicle(), &vendor_item(0), ms(1))
        .is_empty());
    assert!(up.outcome().is_none() && cl.outcome().is_none());
}

/// A datagram in flight: when it arrives and what it is.
type InFlight = VecDeque<(u64, MavMessage)>;

/// Sends `msgs` through `loss` with a one-way delay of `delay` ms.
fn post(q: &mut InFlight, msgs: Vec<MavMessage>, rng: &mut Rng, loss: f64, now: u64, delay: u64) {
    for m in lossy(msgs, rng, loss, 0.0) {
        q.push_back((now + delay, m));
    }
}

/// Runs an upload of `n` items against a [`SimVehicle`] that re-requests after
/// 1.5 s and cancels after `cancel` re-requests (the fake autopilot's
/// defaults: 5),
/// through `loss` each way and 2 ms each way, in 1 ms steps. Returns the
/// simulated milliseconds and the upload's stats.
fn closed_loop(
    n: u16,
    seed: u64,
    loss: f64,
    cfg: TransferConfig,
    cancel: Option<u32>,
) -> (u64, TransferStats) {
    let want = items(n);
    let mut up = Upload::new(&want, VS, VC, cfg).unwrap();
    let mut veh = SimVehicle::new(false);
    veh.rerequest_ms = 1500;
    veh.cancel_after = cancel;
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let (mut to_veh, mut to_gcs) = (InFlight::new(), InFlight::new());
    let mut now = 0;
    post(&mut to_veh, up.start(ms(0)), &mut rng, loss, now, 2);
    while up.outcome().is_none() && now < 600_000 {
        now += 1;
        while to_veh.front().is_some_and(|(t, _)| *t <= now) {
            let (_, m) = to_veh.pop_front().unwrap();
            let out = veh.on_message(&m, now, true);
            post(&mut to_gcs, out, &mut rng, loss, now, 2);
        }
        let out = veh.on_tick(now);
        post(&mut to_gcs, out, &mut rng, loss, now, 2);
        while to_gcs.front().is_some_and(|(t, _)| *t <= now) {
            let (_, m) = to_gcs.pop_front().unwrap();
            let out = up.on_message(&vehicle(), &m, ms(now));
            post(&mut to_veh, out, &mut rng, loss, now, 2);
        }
        let out = up.on_tick(ms(now));
        post(&mut to_veh, out, &mut rng, loss, now, 2);
    }
    assert_eq!(up.outcome(), Some(&Ok(())), "seed {seed}: {:?}", up.stats());
    assert_eq!(veh.got.len(), want.len());
    for (g, w) in veh.got.iter().zip(&want) {
        assert!(g.same_as(w), "seed {seed}: {g:?} vs {w:?}");
    }
    (now, up.stats())
}

#[test]
fn sixty_five_items_through_30_percent_loss_cost_round_trips_not_seconds() {
    // Seeds 1–10, 65 items, 30 % loss each way, 4 ms round trip. Adaptive:
    // a loss costs ~the 50 ms RTO floor, so about 65 × (1 + 1.04) exchanges
    // take a few seconds; fixed (the spec's 1.5 s) takes over a minute.
    let mut adaptive_ms: Vec<u64> = (1..=10)
        .map(|seed| closed_loop(65, seed, 0.3, adaptive(), Some(5)).0)
        .collect();
    adaptive_ms.sort_unstable();
    let fixed = closed_loop(
        65,
        1,
        0.3,
        TransferConfig {
            item_retries: 40,
            count_retries: 40,
            ..TransferConfig::fixed()
        },
        None,
    );
    let (median, worst) = (adaptive_ms[5], adaptive_ms[9]);
    assert!(median <= 6_000, "median {median} ms: {adaptive_ms:?}");
    assert!(worst <= 15_000, "worst {worst} ms: {adaptive_ms:?}");
    assert!(
        fixed.0 > 5 * median,
        "fixed {} ms vs adaptive {median} ms",
        fixed.0
    );
}

#[test]
fn a_vehicle_that_cancels_is_outlasted_by_restarts() {
    // A vehicle that re-requests after 100 ms and cancels after 1 re-request,
    // 35 % loss: it cancels now and then; restarts carry the upload through.
    // Its acks always arrive (a lost cancel leaves the upload waiting for a
    // vehicle that stopped listening: a timeout, not what is tested here).
    let mut restarted = 0;
    for seed in 1..=10 {
        let want = items(20);
        let mut up = Upload::new(&want, VS, VC, adaptive()).unwrap();
        let mut veh = SimVehicle::new(false);
        veh.cancel_after = Some(1);
        let mut rng = Rng(seed * 7919);
        let mut to_vehicle = lossy(up.start(ms(0)), &mut rng, 0.35, 0.0);
        let mut now = 0u64;
        while up.outcome().is_none() && now < 120_000 {
            let mut to_gcs = Vec::new();
            for m in to_vehicle.drain(..) {
                to_gcs.extend(veh.on_message(&m, now, false));
            }
            to_gcs.extend(veh.on_tick(now));
            let (cancels, others): (Vec<_>, Vec<_>) = to_gcs
                .into_iter()
                .partition(|m| matches!(m, MavMessage::MISSION_ACK(_)));
            for m in cancels
                .into_iter()
                .chain(lossy(others, &mut rng, 0.35, 0.0))
            {
                to_vehicle.extend(up.on_message(&vehicle(), &m, ms(now)));
            }
            now += 5;
            to_vehicle.extend(up.on_tick(ms(now)));
            to_vehicle = lossy(to_vehicle, &mut rng, 0.35, 0.0);
        }
        match up.outcome() {
            Some(Ok(())) => assert!(veh.done && veh.got.len() == 20),
            Some(Err(TransferError::Rejected { result })) => {
                assert_eq!(*result, MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
                assert_eq!(up.restarts().len(), 3, "rejected only after 3 restarts");
            }
            other => panic!("seed {seed}: {other:?}"),
        }
        assert_eq!(up.restarts().len() as u32, up.stats().restarts);
        assert!(up.restarts().len() as u32 <= veh.cancels);
        restarted += up.restarts().len();
    }
    assert!(
        restarted > 0,
        "the vehicle never cancelled: the test tests nothing"
    );
}
