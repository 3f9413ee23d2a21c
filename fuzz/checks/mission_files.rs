//! The mission-file readers: the first byte picks the reader (WPL, QGC
//! `.plan`, `isac-mission/1` JSON), the rest is its text. A file either
//! reads (and what it holds renders and reads back) or is refused. Never a
//! panic.
//!
//! Shared by the fuzz target `fuzz_targets/mission_files.rs` and the corpus replay
//! of the test suite (`tests/it/fuzz_corpus.rs`).

use std::path::Path;

use isac_planner::mission::{
    files::mission_json_string, parse_mission_json, parse_qgc_plan, parse_wpl, Autopilot,
};

/// One input: never a panic, and every promise above holds.
pub fn check(data: &[u8]) {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let path = Path::new("fuzz.mission");
    match which % 3 {
        0 => {
            if let Ok(w) = parse_wpl(text, path) {
                let _ = w.home();
                for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
                    let items = w.mission_items(ap);
                    assert!(items.iter().enumerate().all(|(i, it)| it.seq as usize == i));
                }
            }
        }
        1 => {
            if let Ok(p) = parse_qgc_plan(text, path) {
                let items = p.mission_items();
                assert!(items.iter().enumerate().all(|(i, it)| it.seq as usize == i));
            }
        }
        _ => {
            if let Ok(m) = parse_mission_json(text, path) {
                // What the reader accepted, the writer writes and the reader
                // takes back unchanged.
                let again = mission_json_string(&m).expect("an accepted mission renders");
                let back = parse_mission_json(&again, path).expect("and reads back");
                assert_eq!(back.items.len(), m.items.len());
                for (a, b) in back.items.iter().zip(&m.items) {
                    assert!(a.same_as(b), "{a:?} != {b:?}");
                }
            }
        }
    }
}
