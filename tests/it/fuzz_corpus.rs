//! The fuzz targets' checks (`fuzz/checks/`, the same code the libFuzzer
//! targets run) on every committed input of `fuzz/corpus/TARGET`: the
//! seeds, and every input a fuzz run found worth keeping once it is copied
//! there. A replay costs nothing beyond this test binary; the fuzzing
//! itself is `scripts/fuzz.sh` (README, "Fuzzing").

use std::path::Path;

#[path = "../../fuzz/checks/mission_files.rs"]
mod mission_files;
#[path = "../../fuzz/checks/plan_reader.rs"]
mod plan_reader;
#[path = "../../fuzz/checks/scenario.rs"]
mod scenario;

use crate::common::root;

/// Runs `check` on every file of `fuzz/corpus/TARGET`; returns how many.
fn replay(target: &str, check: fn(&[u8])) -> usize {
    let dir = root().join("fuzz/corpus").join(target);
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let p = e.unwrap().path();
        let data = std::fs::read(&p).unwrap();
        let r = std::panic::catch_unwind(|| check(&data));
        assert!(r.is_ok(), "{} fails its fuzz check", short(&p));
        n += 1;
    }
    n
}

fn short(p: &Path) -> String {
    p.strip_prefix(root()).unwrap_or(p).display().to_string()
}

#[test]
fn the_fuzz_corpus_passes_every_check() {
    // The seeds: 8 scenarios, 2 plans, 9 mission files at least.
    assert!(replay("scenario", scenario::check) >= 8);
    assert!(replay("plan_reader", plan_reader::check) >= 2);
    assert!(replay("mission_files", mission_files::check) >= 9);
}

#[test]
fn the_checks_see_what_the_seeds_hold() {
    // The seeds are accepted by their readers, so the checks run their
    // promises on them (not only the refusal path).
    let fig3 =
        std::fs::read_to_string(root().join("fuzz/corpus/scenario/paper-fig3.toml")).unwrap();
    assert!(isac_planner::Scenario::from_toml_str(&fig3, Path::new("x.toml")).is_ok());
    let plan =
        std::fs::read_to_string(root().join("fuzz/corpus/plan_reader/tiny-plan.json")).unwrap();
    assert!(isac_planner::Plan::from_json(&plan, Path::new("x.json")).is_ok());
    let m = std::fs::read(root().join("fuzz/corpus/mission_files/tiny-px4.mission.json")).unwrap();
    assert_eq!(m[0], 2, "the selector byte of a mission JSON seed");
    let text = std::str::from_utf8(&m[1..]).unwrap();
    assert!(isac_planner::mission::parse_mission_json(text, Path::new("x")).is_ok());
}
