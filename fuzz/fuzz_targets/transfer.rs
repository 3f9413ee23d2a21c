//! The transfer machines (`isac_planner::link::transfer`) under arbitrary
//! message sequences and clock ticks: upload, download and clear, adaptive or
//! fixed timings, with restarts.
//!
//! Checked on every input: no panic; nothing happens before the machine's own
//! `next_deadline`; an outcome never changes once set and nothing is sent
//! after it; progress stays within its total; at most `max_restarts`
//! restarts; every message sent is for the vehicle; an upload succeeds only on
//! the vehicle's ACCEPTED ack once every item was sent, a download only with
//! the items that arrived for the latest count, in order; and the machine
//! always ends by itself: one tick past its patience ends it.
//!
//! `scripts/fuzz.sh 20 transfer`.

#![no_main]
#![allow(deprecated)] // the legacy MISSION_REQUEST is fed on purpose

use std::time::Duration;

use arbitrary::Arbitrary;
use isac_planner::link::codec::{item_to_message, RawItem};
use isac_planner::link::transfer::ack_message;
use isac_planner::link::{Clear, Download, Transfer, TransferConfig, Upload};
use isac_planner::mission::MissionItem;
use libfuzzer_sys::fuzz_target;
use mavlink::dialects::ardupilotmega::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_COUNT_DATA, MISSION_REQUEST_DATA,
    MISSION_REQUEST_INT_DATA,
};
use mavlink::{MavHeader, MavlinkVersion, Message};

/// The vehicle and our ids.
const VS: u8 = 1;
const VC: u8 = 1;
const GCS: u8 = 255;

/// Something that happens to the machine.
#[derive(Arbitrary, Debug)]
enum Step {
    /// Time passes by this many milliseconds, then a tick.
    Tick(u16),
    /// `MISSION_REQUEST_INT` (or the legacy `MISSION_REQUEST`) for `seq`.
    Request { seq: u16, legacy: bool, bad: Bad },
    /// `MISSION_ACK` with the result's wire value (16 and above are not results).
    Ack { result: u8, bad: Bad },
    /// `MISSION_COUNT`.
    Count { count: u16, bad: Bad },
    /// An item (`MISSION_ITEM_INT`, or undecodable and passed as raw numbers
    /// when its command or frame is not in the dialect).
    Item {
        seq: u16,
        command: u16,
        frame: u8,
        bad: Bad,
    },
    /// A mission message parsed from arbitrary payload bytes.
    Bytes {
        pick: u8,
        payload: Vec<u8>,
        bad: Bad,
    },
}

/// What may be wrong with a message: another sender, addressed to another
/// system, another mission type.
#[derive(Arbitrary, Debug, Clone, Copy)]
struct Bad(u8);

impl Bad {
    fn header(self) -> MavHeader {
        let system_id = if self.0 & 1 != 0 { 7 } else { u32::from(VS) };
        MavHeader {
            system_id,
            component_id: VC,
            sequence: 0,
        }
    }
    fn target(self) -> u8 {
        match self.0 & 6 {
            2 => 42,
            4 => 0, // broadcast counts
            _ => GCS,
        }
    }
    fn mission_type(self) -> MavMissionType {
        if self.0 & 8 != 0 {
            MavMissionType::MAV_MISSION_TYPE_FENCE
        } else {
            MavMissionType::MAV_MISSION_TYPE_MISSION
        }
    }
}

/// Whether a fed message counts: from the vehicle, for us (or broadcast), for
/// the flight mission (read from the message itself, also when it was parsed
/// from arbitrary bytes).
fn valid(h: &MavHeader, fed: &Fed) -> bool {
    #[allow(deprecated)]
    let (target, mission_type) = match fed {
        Fed::Raw(r) => (r.target_system, r.item.mission_type),
        Fed::Msg(m) => match m {
            MavMessage::MISSION_REQUEST_INT(d) => (d.target_system, d.mission_type as u8),
            MavMessage::MISSION_REQUEST(d) => (d.target_system, d.mission_type as u8),
            MavMessage::MISSION_ACK(d) => (d.target_system, d.mission_type as u8),
            MavMessage::MISSION_COUNT(d) => (d.target_system, d.mission_type as u8),
            MavMessage::MISSION_ITEM_INT(d) => (d.target_system, d.mission_type as u8),
            MavMessage::MISSION_ITEM(d) => (d.target_system, d.mission_type as u8),
            _ => return false,
        },
    };
    h.system_id == u32::from(VS)
        && h.component_id == VC
        && (target == GCS || target == 0)
        && mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION as u8
}

#[derive(Arbitrary, Debug)]
struct Input {
    /// 0: upload, 1: download, 2: clear.
    machine: u8,
    items: u8,
    adaptive: bool,
    floor_ms: u8,
    timeout_ms: u16,
    max_restarts: u8,
    hint_ms: Option<u16>,
    steps: Vec<Step>,
}

fn config(i: &Input) -> TransferConfig {
    TransferConfig {
        timeout: Duration::from_millis(u64::from(i.timeout_ms % 3000) + 1),
        item_timeout: Duration::from_millis(u64::from(i.timeout_ms % 500) + 1),
        adaptive: i.adaptive,
        rto_floor: Duration::from_millis(u64::from(i.floor_ms)),
        rtt_hint: i.hint_ms.map(|h| Duration::from_millis(u64::from(h))),
        max_restarts: u32::from(i.max_restarts % 5),
        ..TransferConfig::default()
    }
}

fn item(seq: u16, command: u16, frame: u8) -> MissionItem {
    MissionItem {
        seq,
        frame,
        command,
        current: u8::from(seq == 0),
        autocontinue: 1,
        param1: 0.0,
        param2: 1.0,
        param3: 0.0,
        param4: f32::NAN,
        x: 473_977_420 + i32::from(seq),
        y: 85_455_940,
        z: 30.0,
        mission_type: 0,
    }
}

/// The message of a step (`None` for a tick), and for items the raw form
/// when the dialect cannot carry it.
enum Fed {
    Msg(MavMessage),
    Raw(RawItem),
}

fn message(step: &Step) -> Option<(MavHeader, Fed)> {
    let (fed, bad) = match *step {
        Step::Tick(_) => return None,
        Step::Request { seq, legacy, bad } => {
            let (target_system, mission_type) = (bad.target(), bad.mission_type());
            let m = if legacy {
                #[allow(deprecated)]
                MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                    seq,
                    target_system,
                    target_component: 190,
                    mission_type,
                })
            } else {
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq,
                    target_system,
                    target_component: 190,
                    mission_type,
                })
            };
            (Fed::Msg(m), bad)
        }
        Step::Ack { result, bad } => {
            let p = [bad.target(), 190, result, bad.mission_type() as u8];
            let m = MavMessage::parse(MavlinkVersion::V2, 47, &p).unwrap_or_else(|_| {
                ack_message(bad.target(), 190, MavMissionResult::MAV_MISSION_ERROR)
            });
            (Fed::Msg(m), bad)
        }
        Step::Count { count, bad } => (
            Fed::Msg(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count,
                target_system: bad.target(),
                target_component: 190,
                mission_type: bad.mission_type(),
                opaque_id: 0,
            })),
            bad,
        ),
        Step::Item {
            seq,
            command,
            frame,
            bad,
        } => {
            let mut it = item(seq, command, frame);
            it.mission_type = bad.mission_type() as u8;
            match item_to_message(&it, bad.target(), 190) {
                Ok(m) => (Fed::Msg(m), bad),
                Err(_) => (
                    Fed::Raw(RawItem {
                        item: it,
                        target_system: bad.target(),
                        target_component: 190,
                        legacy: false,
                    }),
                    bad,
                ),
            }
        }
        Step::Bytes {
            pick,
            ref payload,
            bad,
        } => {
            const IDS: [u32; 8] = [39, 40, 43, 44, 45, 47, 51, 73];
            let id = IDS[usize::from(pick) % IDS.len()];
            let m = MavMessage::parse(MavlinkVersion::V2, id, payload).ok()?;
            (Fed::Msg(m), bad)
        }
    };
    Some((bad.header(), fed))
}

/// Every message the machine sends is for the vehicle.
fn for_vehicle(m: &MavMessage) -> bool {
    match m {
        MavMessage::MISSION_COUNT(d) => d.target_system == VS,
        MavMessage::MISSION_ITEM_INT(d) => d.target_system == VS,
        MavMessage::MISSION_REQUEST_INT(d) => d.target_system == VS,
        MavMessage::MISSION_REQUEST_LIST(d) => d.target_system == VS,
        MavMessage::MISSION_CLEAR_ALL(d) => d.target_system == VS,
        MavMessage::MISSION_ACK(d) => d.target_system == VS,
        _ => false,
    }
}

/// What the model of the exchange knows so far.
#[derive(Default)]
struct Model {
    /// Upload: items the machine sent.
    sent: Vec<bool>,
    /// Download: the latest valid count and the items fed since.
    count: Option<u16>,
    fed: Vec<Option<(u16, u8)>>,
}

fn run<T: Transfer>(mut m: T, input: &Input, n: u16, cfg: &TransferConfig)
where
    T::Output: Clone + PartialEq + std::fmt::Debug + Outcome,
{
    let mut model = Model {
        sent: vec![false; usize::from(n)],
        ..Model::default()
    };
    let mut now = Duration::ZERO;
    let mut out = m.start(now);
    for step in &input.steps {
        check_out(&out, &mut model);
        let before = m.outcome().cloned();
        let fed = match step {
            Step::Tick(_) => None,
            // Bytes that do not parse as a mission message: nothing arrives.
            _ => match message(step) {
                Some(f) => Some(f),
                None => continue,
            },
        };
        out = match fed {
            None => {
                let dt = if let Step::Tick(dt) = step { *dt } else { 0 };
                let next = now + Duration::from_millis(u64::from(dt));
                if let Some(d) = m.next_deadline() {
                    if next < d {
                        assert!(
                            m.on_tick(next).is_empty(),
                            "a tick before the deadline acted"
                        );
                        assert_eq!(same(m.outcome()), same(before.as_ref()));
                    }
                }
                now = next;
                m.on_tick(now)
            }
            Some((h, fed)) => {
                let ok = valid(&h, &fed);
                if let Fed::Msg(MavMessage::MISSION_COUNT(d)) = &fed {
                    if ok && model.fed.iter().all(Option::is_none) {
                        model.count = Some(d.count);
                        model.fed = vec![None; usize::from(d.count)];
                    }
                }
                #[allow(deprecated)]
                let item = match &fed {
                    Fed::Msg(MavMessage::MISSION_ITEM_INT(d)) => {
                        Some((d.seq, d.command as u16, d.frame as u8))
                    }
                    Fed::Msg(MavMessage::MISSION_ITEM(d)) => {
                        Some((d.seq, d.command as u16, d.frame as u8))
                    }
                    Fed::Raw(r) => Some((r.item.seq, r.item.command, r.item.frame)),
                    _ => None,
                };
                if let Some((seq, command, frame)) = item {
                    if ok {
                        if let Some(slot) = model.fed.get_mut(usize::from(seq)) {
                            slot.get_or_insert((command, frame));
                        }
                    }
                }
                let accepted = matches!(&fed, Fed::Msg(MavMessage::MISSION_ACK(a))
                    if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)
                    && ok;
                let restarts = m.restarts().len();
                let o = match &fed {
                    Fed::Msg(msg) => m.on_message(&h, msg, now),
                    Fed::Raw(r) => m.on_raw_item(&h, r, now),
                };
                if m.restarts().len() != restarts {
                    // The transfer opened again: a new count comes.
                    model.count = None;
                    model.fed.clear();
                }
                if before.is_none() {
                    if let Some(Ok(v)) = m.outcome() {
                        v.check(accepted, &model, &o);
                    }
                }
                o
            }
        };
        if let Some(b) = &before {
            assert_eq!(same(m.outcome()), same(Some(b)), "the outcome changed");
            assert!(out.is_empty(), "sent after the end: {out:?}");
        }
        let (done, total) = m.progress();
        assert!(done <= total, "progress {done}/{total}");
        assert!(m.restarts().len() <= cfg.max_restarts as usize);
    }
    check_out(&out, &mut model);
    // Always ends by itself: past the longest patience, one tick gives up.
    if m.outcome().is_none() {
        let patience = cfg.timeout * (cfg.count_retries.max(cfg.item_retries) + 1);
        m.on_tick(now + patience + Duration::from_millis(1));
        assert!(
            m.outcome().is_some(),
            "no outcome one tick past the patience"
        );
    }
}

/// An outcome as text, for comparisons: items carry NaN params (PX4's
/// "unused"), which `==` never finds equal to themselves.
fn same<T: std::fmt::Debug>(o: Option<&T>) -> String {
    format!("{o:?}")
}

fn check_out(out: &[MavMessage], model: &mut Model) {
    for msg in out {
        assert!(for_vehicle(msg), "not for the vehicle: {msg:?}");
        if let MavMessage::MISSION_ITEM_INT(d) = msg {
            model.sent[usize::from(d.seq)] = true;
        }
    }
}

/// The success check of each machine's output.
trait Outcome {
    fn check(&self, accepted: bool, model: &Model, out: &[MavMessage]);
}

impl Outcome for () {
    fn check(&self, accepted: bool, model: &Model, _out: &[MavMessage]) {
        assert!(accepted, "success without the vehicle's ACCEPTED ack");
        assert!(
            model.sent.iter().all(|&s| s),
            "success before every item was sent"
        );
    }
}

impl Outcome for Vec<MissionItem> {
    fn check(&self, _accepted: bool, model: &Model, out: &[MavMessage]) {
        assert_eq!(
            Some(self.len()),
            model.count.map(usize::from),
            "items vs count"
        );
        for (i, it) in self.iter().enumerate() {
            assert_eq!(usize::from(it.seq), i);
            assert_eq!(
                model.fed[i],
                Some((it.command, it.frame)),
                "item {i} never arrived"
            );
        }
        assert!(
            matches!(out, [MavMessage::MISSION_ACK(a)] if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED),
            "the download must acknowledge: {out:?}"
        );
    }
}

fuzz_target!(|input: Input| {
    let cfg = config(&input);
    let n = u16::from(input.items % 12);
    match input.machine % 3 {
        0 => {
            let items: Vec<MissionItem> = (0..n).map(|s| item(s, 16, 3)).collect();
            let up = Upload::new(&items, VS, VC, cfg).expect("a valid mission");
            run(up, &input, n, &cfg);
        }
        1 => run(Download::new(VS, VC, cfg), &input, 0, &cfg),
        _ => run(Clear::new(VS, VC, cfg), &input, 0, &cfg),
    }
});
