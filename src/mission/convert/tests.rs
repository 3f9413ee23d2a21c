//! build_mission on hand-made plans: item order, frames, positions, speed
//! commands, merging and every error.

use super::*;
use crate::mission::item::*;
use crate::mission::test_plans::{huge_plan, plan_from, small_plan};

fn cmds(m: &Mission) -> Vec<u16> {
    m.items.iter().map(|i| i.command).collect()
}

fn opts(ap: Autopilot) -> MissionOptions {
    MissionOptions::for_autopilot(ap)
}

#[test]
fn item_order_ardupilot() {
    let m = build_mission(&small_plan(), &opts(Autopilot::Ardupilot)).unwrap();
    use super::super::item::{
        MAV_CMD_DO_CHANGE_SPEED as S, MAV_CMD_NAV_LOITER_TIME as L, MAV_CMD_NAV_TAKEOFF as T,
        MAV_CMD_NAV_WAYPOINT as W,
    };
    // home, takeoff, speed 5, 3 wp, loiter, 2 wp (speed unchanged), speed 8, 2 wp
    assert_eq!(cmds(&m), vec![W, T, S, W, W, W, L, W, W, S, W, W]);
    assert_eq!(m.items.len(), 12);
    assert_eq!(m.item_slots.len(), 12);
    assert_eq!(m.items[0].frame, MAV_FRAME_GLOBAL);
    assert_eq!(m.items[0].x, 495_730_000);
    assert_eq!(m.items[0].y, 110_270_000);
    assert_eq!(m.items[0].z, 280.0);
    assert_eq!(m.items[1].command, MAV_CMD_NAV_TAKEOFF);
    assert_eq!(m.takeoff_seq(), Some(1));
    m.check().unwrap();
    assert_eq!(m.max_merge_deviation_m, 0.0);
    // slot mapping
    assert_eq!(m.item_slots[0], None);
    assert_eq!(m.item_slots[1], None);
    assert_eq!(m.item_slots[2], Some(SlotRange::new(1, 1)));
    assert_eq!(m.item_slots[3], Some(SlotRange::new(1, 1)));
    assert_eq!(m.item_slots[6], Some(SlotRange::new(4, 7)));
    assert_eq!(m.item_for_slot(5), Some(6));
    assert_eq!(m.item_for_slot(10), Some(10));
}

#[test]
fn item_order_px4() {
    let m = build_mission(&small_plan(), &opts(Autopilot::Px4)).unwrap();
    assert_eq!(m.items[0].command, MAV_CMD_NAV_TAKEOFF);
    assert_eq!(m.items.len(), 11);
    assert_eq!(m.takeoff_seq(), Some(0));
    assert!(m.items.iter().all(|i| i.frame != MAV_FRAME_GLOBAL));
    m.check().unwrap();
    let a = build_mission(&small_plan(), &opts(Autopilot::Ardupilot)).unwrap();
    // Same items after the home item, renumbered.
    for (p, q) in m.items.iter().zip(&a.items[1..]) {
        assert_eq!(
            (p.command, p.frame, p.x, p.y, p.z),
            (q.command, q.frame, q.x, q.y, q.z)
        );
        assert_eq!(p.seq + 1, q.seq);
    }
    assert_eq!(&a.item_slots[1..], &m.item_slots[..]);
}

#[test]
fn frames_current_autocontinue() {
    for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
        for finish in [Finish::Hold, Finish::Land, Finish::Rtl] {
            let o = MissionOptions { finish, ..opts(ap) };
            let m = build_mission(&small_plan(), &o).unwrap();
            assert_eq!(m.items.iter().filter(|i| i.current == 1).count(), 1);
            assert_eq!(m.items[0].current, 1);
            for (k, it) in m.items.iter().enumerate() {
                assert_eq!(it.seq as usize, k);
                assert_eq!(it.autocontinue, 1);
                assert_eq!(it.mission_type, 0);
                for p in [it.param1, it.param2, it.param3, it.param4, it.z] {
                    assert!(p.is_finite(), "NaN in {it:?}");
                }
                match it.command {
                    MAV_CMD_DO_CHANGE_SPEED | MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                        assert_eq!(it.frame, MAV_FRAME_MISSION);
                        assert_eq!((it.x, it.y, it.z), (0, 0, 0.0));
                    }
                    _ if k == 0 && ap == Autopilot::Ardupilot => {
                        assert_eq!(it.frame, MAV_FRAME_GLOBAL)
                    }
                    _ => assert_eq!(it.frame, MAV_FRAME_GLOBAL_RELATIVE_ALT),
                }
            }
            let last = m.items.last().unwrap();
            match finish {
                Finish::Hold => assert_eq!(last.command, MAV_CMD_NAV_WAYPOINT),
                Finish::Land => assert_eq!(last.command, MAV_CMD_NAV_LAND),
                Finish::Rtl => assert_eq!(last.command, MAV_CMD_NAV_RETURN_TO_LAUNCH),
            }
        }
    }
}

#[test]
fn positions_and_altitude() {
    let plan = small_plan();
    let m = build_mission(&plan, &opts(Autopilot::Px4)).unwrap();
    // takeoff at start, to the mission altitude
    let (e, n) = m.local_of(&m.items[0]).unwrap();
    assert!((e - 50.0).abs() < 0.012 && (n - 250.0).abs() < 0.012);
    assert_eq!(m.items[0].z, 40.0);
    // every waypoint at q[n] of its last slot
    for (it, s) in m.items.iter().zip(&m.item_slots) {
        if it.command == MAV_CMD_NAV_WAYPOINT {
            let r = s.unwrap();
            let slot = &plan.slots[r.last - 1];
            let q = [
                slot.position[0] + slot.velocity[0],
                slot.position[1] + slot.velocity[1],
            ];
            let (e, n) = m.local_of(it).unwrap();
            assert!((e - q[0]).hypot(n - q[1]) < 0.012, "{e},{n} vs {q:?}");
            assert_eq!(it.param1, 0.0);
            assert_eq!(it.param2, 1.0);
            assert_eq!(it.z, 40.0);
        }
    }
    // the last waypoint is the end
    let w = m
        .items
        .iter()
        .rev()
        .find(|i| i.command == MAV_CMD_NAV_WAYPOINT)
        .unwrap();
    let (e, n) = m.local_of(w).unwrap();
    assert!((e - plan.end[0]).hypot(n - plan.end[1]) < 0.012);
}

#[test]
fn one_loiter_per_sensing_run() {
    // two runs of t1 and one of t2 right after it, idle hover at the end
    let mut steps: Vec<([f64; 2], Option<&str>)> = vec![([4.0, 3.0], None); 2];
    steps.extend(vec![([0.0, 0.0], Some("t1")); 3]);
    steps.extend(vec![([0.0, 0.0], Some("t2")); 2]);
    steps.extend(vec![([-3.0, 4.0], None); 2]);
    steps.extend(vec![([0.0, 0.0], Some("t1")); 5]);
    steps.extend(vec![([0.0, 0.0], None); 2]);
    let plan = plan_from([0.0, 0.0], 2.0, &steps);
    let m = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
    let loiters: Vec<(usize, &MissionItem)> = m
        .items
        .iter()
        .enumerate()
        .filter(|(_, i)| i.command == MAV_CMD_NAV_LOITER_TIME)
        .collect();
    assert_eq!(loiters.len(), 4);
    let expect = [
        (3, 5, [16.0, 12.0]),
        (6, 7, [16.0, 12.0]),
        (10, 14, [4.0, 28.0]),
        (15, 16, [4.0, 28.0]),
    ];
    for ((k, it), (first, last, at)) in loiters.iter().zip(expect) {
        assert_eq!(m.item_slots[*k], Some(SlotRange::new(first, last)));
        assert_eq!(it.param1, ((last - first + 1) as f64 * 2.0) as f32);
        assert_eq!((it.param2, it.param3, it.param4), (0.0, 0.0, 0.0));
        let (e, n) = m.local_of(it).unwrap();
        assert!((e - at[0]).hypot(n - at[1]) < 0.012, "{e},{n} vs {at:?}");
    }
    // ends in a hover: a waypoint at the end is appended
    let last = m.items.last().unwrap();
    assert_eq!(last.command, MAV_CMD_NAV_WAYPOINT);
    assert_eq!(*m.item_slots.last().unwrap(), None);
    let (e, n) = m.local_of(last).unwrap();
    assert!((e - 4.0).hypot(n - 28.0) < 0.012);
    // one speed command per distinct speed (5 m/s both legs): only the first
    let speeds: Vec<f32> = m
        .items
        .iter()
        .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
        .map(|i| i.param2)
        .collect();
    assert_eq!(speeds, vec![5.0]);
}

#[test]
fn speed_commands_follow_tolerance() {
    let speeds = [5.0, 5.004, 5.009, 5.02, 5.02, 7.5, 7.5, 3.333333];
    let steps: Vec<([f64; 2], Option<&str>)> =
        speeds.iter().map(|s| ([0.6 * s, 0.8 * s], None)).collect();
    let plan = plan_from([10.0, -20.0], 1.0, &steps);
    let m = build_mission(&plan, &opts(Autopilot::Px4)).unwrap();
    let mut commanded: Option<f32> = None;
    let mut issued = vec![];
    for (it, s) in m.items.iter().zip(&m.item_slots) {
        match it.command {
            MAV_CMD_DO_CHANGE_SPEED => {
                assert_eq!((it.param1, it.param3, it.param4), (1.0, -1.0, 0.0));
                commanded = Some(it.param2);
                issued.push(s.unwrap().first);
            }
            MAV_CMD_NAV_WAYPOINT => {
                let n = s.unwrap().first;
                let v = speeds[n - 1];
                assert!(
                    (commanded.unwrap() as f64 - v).abs() <= 0.01 + 1e-6,
                    "slot {n}"
                );
            }
            _ => {}
        }
    }
    // 5.0 (slot 1); 5.004 and 5.009 within 0.01 of 5.0; 5.02 new; 7.5; 3.33
    assert_eq!(issued, vec![1, 4, 6, 8]);
    // a speed command sits right before the waypoint of its slot
    for (k, it) in m.items.iter().enumerate() {
        if it.command == MAV_CMD_DO_CHANGE_SPEED {
            assert_eq!(m.items[k + 1].command, MAV_CMD_NAV_WAYPOINT);
            assert_eq!(m.item_slots[k], m.item_slots[k + 1]);
        }
    }
    // a tiny speed tolerance: every change is commanded
    let o = MissionOptions {
        speed_tolerance: 1e-9,
        ..opts(Autopilot::Px4)
    };
    let m0 = build_mission(&plan, &o).unwrap();
    let n0 = m0
        .items
        .iter()
        .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
        .count();
    assert_eq!(n0, 6);
}

#[test]
fn merging_reduces_items_and_reports_deviation() {
    // a gentle arc: heading turns 1° per slot at 10 m/s over 60 slots
    let steps: Vec<([f64; 2], Option<&str>)> = (0..60)
        .map(|k| {
            let a = (k as f64).to_radians();
            ([10.0 * a.cos(), 10.0 * a.sin()], None)
        })
        .collect();
    let plan = plan_from([0.0, 0.0], 1.0, &steps);
    let full = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
    assert_eq!(full.max_merge_deviation_m, 0.0);
    let wp = |m: &Mission| {
        m.items
            .iter()
            .filter(|i| i.command == MAV_CMD_NAV_WAYPOINT)
            .count()
    };
    assert_eq!(wp(&full), 1 + 60);
    let o = MissionOptions {
        merge_tolerance: Some(1.0),
        ..opts(Autopilot::Ardupilot)
    };
    let merged = build_mission(&plan, &o).unwrap();
    assert!(
        merged.items.len() < full.items.len() / 3,
        "{}",
        merged.items.len()
    );
    assert!(merged.max_merge_deviation_m > 0.01);
    assert!(
        merged.max_merge_deviation_m < 5.0,
        "{}",
        merged.max_merge_deviation_m
    );
    merged.check().unwrap();
    // slot ranges cover 1..=60 without gaps, and the last waypoint is the end
    let mut next = 1;
    for (it, s) in merged.items.iter().zip(&merged.item_slots) {
        if it.command == MAV_CMD_NAV_WAYPOINT {
            if let Some(r) = s {
                assert_eq!(r.first, next);
                next = r.last + 1;
            }
        }
    }
    assert_eq!(next, 61);
    let last = merged.items.last().unwrap();
    let (e, n) = merged.local_of(last).unwrap();
    assert!((e - plan.end[0]).hypot(n - plan.end[1]) < 0.012);
    // merged legs keep the timing: speed = chord / duration
    for (k, it) in merged.items.iter().enumerate() {
        if it.command == MAV_CMD_DO_CHANGE_SPEED {
            let r = merged.item_slots[k].unwrap();
            let a = plan.slots[r.first - 1].position;
            let b = if r.last == 60 {
                plan.end
            } else {
                plan.slots[r.last].position
            };
            let v = dist(b, a) / r.len() as f64;
            assert!((it.param2 as f64 - v).abs() < 1e-4);
        }
    }
    // a tolerance of zero merges nothing
    let o0 = MissionOptions {
        merge_tolerance: Some(0.0),
        ..opts(Autopilot::Ardupilot)
    };
    assert_eq!(build_mission(&plan, &o0).unwrap().items, full.items);
}

#[test]
fn error_infeasible() {
    let mut p = small_plan();
    p.feasible = false;
    p.violations = vec!["C4 target t2: SNR -1.3 dB < 0 dB".into()];
    let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
    assert!(matches!(e, MissionError::Infeasible { .. }));
    assert!(e.to_string().contains("C4 target t2"), "{e}");
    assert_eq!(e.exit_code(), 2);
    let mut p = small_plan();
    p.violations = vec!["C2 user u1".into()];
    assert!(matches!(
        build_mission(&p, &MissionOptions::default()),
        Err(MissionError::Infeasible { .. })
    ));
}

#[test]
fn error_broken_chain_names_the_slot() {
    let mut p = small_plan();
    p.slots[5].position[1] += 0.5;
    let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
    match &e {
        MissionError::BrokenChain { slot, .. } => assert_eq!(*slot, 6),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("slot 6"), "{e}");
    // start
    let mut p = small_plan();
    p.start = [0.0, 0.0];
    assert!(matches!(
        build_mission(&p, &MissionOptions::default()),
        Err(MissionError::BrokenChain { slot: 1, .. })
    ));
    // end
    let mut p = small_plan();
    p.end[0] += 1.0;
    let n = p.slots.len();
    assert!(matches!(
        build_mission(&p, &MissionOptions::default()),
        Err(MissionError::BrokenChain { slot, .. }) if slot == n
    ));
    // a velocity that does not lead to the next position
    let mut p = small_plan();
    p.slots[1].velocity[0] = 6.0;
    assert!(matches!(
        build_mission(&p, &MissionOptions::default()),
        Err(MissionError::BrokenChain { slot: 3, .. })
    ));
    // rounding-level noise is accepted
    let mut p = small_plan();
    p.slots[5].position[0] *= 1.0 + 1e-9;
    assert!(build_mission(&p, &MissionOptions::default()).is_ok());
}

#[test]
fn error_bad_origin() {
    for (lat, lon) in [(91.0, 0.0), (-90.5, 0.0), (f64::NAN, 0.0), (0.0, 181.0)] {
        let mut p = small_plan();
        p.origin.lat_deg = lat;
        p.origin.lon_deg = lon;
        let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
        assert!(matches!(e, MissionError::BadOrigin(_)), "{e:?}");
    }
}

#[test]
fn error_position_out_of_range() {
    let steps = vec![([1000.0, 0.0], None); 60];
    let p = plan_from([0.0, 0.0], 1.0, &steps);
    let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
    assert!(
        matches!(e, MissionError::OutOfRange { slot: 51, .. }),
        "{e:?}"
    );
}

#[test]
fn error_sensing_slot_that_moves() {
    let mut p = small_plan();
    // slot 5 senses but moves: also breaks nothing else if the rest follows
    p.slots[4].velocity = [1.0, 0.0];
    for s in &mut p.slots[5..] {
        s.position[0] += 1.0;
    }
    p.end[0] += 1.0;
    let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
    assert!(matches!(e, MissionError::InvalidPlan(_)), "{e:?}");
    assert!(e.to_string().contains("slot 5"));
}

#[test]
fn error_too_many_items() {
    let p = huge_plan();
    let e = build_mission(&p, &MissionOptions::default()).unwrap_err();
    match &e {
        MissionError::TooManyItems { count, max } => {
            assert!(*count > 65_535);
            assert_eq!(*max, 65_535);
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("--merge-tolerance"), "{msg}");
    assert!(msg.contains(&format!("{}", 66_002)), "{msg}");
    // merging fixes it
    let o = MissionOptions {
        merge_tolerance: Some(0.2),
        ..Default::default()
    };
    let m = build_mission(&p, &o).unwrap();
    assert!(m.items.len() < 100, "{}", m.items.len());
}

#[test]
fn error_bad_options() {
    for o in [
        MissionOptions {
            merge_tolerance: Some(-1.0),
            ..Default::default()
        },
        MissionOptions {
            speed_tolerance: f64::NAN,
            ..Default::default()
        },
        MissionOptions {
            acceptance_radius_m: 300.0,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            build_mission(&small_plan(), &o),
            Err(MissionError::BadOptions(_))
        ));
    }
}

#[test]
fn idle_zero_velocity_slot_becomes_loiter() {
    let mut steps: Vec<([f64; 2], Option<&str>)> = vec![([3.0, 0.0], None); 2];
    steps.push(([0.0, 0.0], None));
    steps.extend(vec![([3.0, 0.0], None); 2]);
    let plan = plan_from([0.0, 0.0], 0.5, &steps);
    let m = build_mission(&plan, &opts(Autopilot::Ardupilot)).unwrap();
    let k = m
        .items
        .iter()
        .position(|i| i.command == MAV_CMD_NAV_LOITER_TIME)
        .unwrap();
    assert_eq!(m.items[k].param1, 0.5);
    assert_eq!(m.item_slots[k], Some(SlotRange::new(3, 3)));
    assert!(m.notes.iter().any(|n| n.contains("whole seconds")));
    // the speed is not re-commanded after the hover
    let n_speed = m
        .items
        .iter()
        .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
        .count();
    assert_eq!(n_speed, 1);
}

#[test]
fn parse_and_display() {
    assert_eq!(
        "ardupilot".parse::<Autopilot>().unwrap(),
        Autopilot::Ardupilot
    );
    assert_eq!("PX4".parse::<Autopilot>().unwrap(), Autopilot::Px4);
    assert!("inav".parse::<Autopilot>().is_err());
    assert_eq!(Autopilot::Px4.to_string(), "px4");
    assert_eq!(
        serde_json::to_string(&Autopilot::Ardupilot).unwrap(),
        "\"ardupilot\""
    );
    assert_eq!("rtl".parse::<Finish>().unwrap(), Finish::Rtl);
    assert_eq!(Finish::default(), Finish::Hold);
    assert_eq!(Finish::Land.to_string(), "land");
}

#[test]
fn values_beyond_float32_are_refused_naming_the_plan_key() {
    // 1e308 and 3.5e38 round to inf as float32 (f32::MAX = 3.4028235e38);
    // 3.4e38 still fits (and is absurd, but a number the wire carries).
    for (alt, ok) in [(1e308, false), (3.5e38, false), (3.4e38, true)] {
        let mut p = small_plan();
        p.altitude_m = alt;
        let r = build_mission(&p, &opts(Autopilot::Px4));
        match (ok, r) {
            (true, Ok(m)) => assert!(m.items.iter().all(|i| i.z.is_finite())),
            (false, Err(e)) => {
                assert_eq!(e.exit_code(), 2);
                assert!(e.to_string().contains("altitude_m = "), "{e}");
                assert!(e.to_string().contains("float32 z"), "{e}");
            }
            (ok, r) => panic!("altitude {alt}: want ok = {ok}, got {r:?}"),
        }
    }
    let mut p = small_plan();
    p.origin.alt_amsl_m = -1e39;
    let e = build_mission(&p, &opts(Autopilot::Ardupilot)).unwrap_err();
    assert!(e.to_string().contains("origin.alt_amsl_m = -1e39"), "{e}");
    // LOITER_TIME's seconds: slots × slot_s.
    let mut p = small_plan();
    p.slot_s = 1e38;
    let e = build_mission(&p, &opts(Autopilot::Px4)).unwrap_err();
    assert!(e.to_string().contains("slot_s = "), "{e}");
    // A PX4 acceptance radius beyond float32.
    let o = MissionOptions {
        acceptance_radius_m: 1e39,
        ..opts(Autopilot::Px4)
    };
    let e = build_mission(&small_plan(), &o).unwrap_err();
    assert!(e.to_string().contains("float32"), "{e}");
}
