//! The plan reader: any text either reads as a plan whose every number is
//! in range and every text printable — which then converts to a mission (or
//! is refused with a mission error) whose files read back, and evaluates
//! against paper-fig3 without a panic — or is refused. Never a panic.
//!
//! Shared by the fuzz target `fuzz_targets/plan_reader.rs` and the corpus replay
//! of the test suite (`tests/it/fuzz_corpus.rs`).

use std::path::Path;
use std::sync::OnceLock;

use isac_planner::mission::{
    build_mission, parse_mission_json, parse_qgc_plan, parse_wpl, render, Autopilot, ExportFormat,
    MissionOptions,
};
use isac_planner::plan::Plan;
use isac_planner::scenario::Scenario;

fn fig3() -> &'static Scenario {
    static SC: OnceLock<Scenario> = OnceLock::new();
    SC.get_or_init(|| {
        Scenario::from_toml_str(
            include_str!("../../missions/paper-fig3.toml"),
            Path::new("paper-fig3.toml"),
        )
        .expect("paper-fig3 is valid")
    })
}

/// One input: never a panic, and every promise above holds.
pub fn check(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.json");
    let Ok(plan) = Plan::from_json(text, path) else {
        return;
    };
    // Evaluating a plan of another shape is an error or a verdict, never a panic.
    if plan.slots.len() <= 2000 {
        let _ = isac_planner::evaluate(&plan, fig3());
    }
    for ap in [Autopilot::Ardupilot, Autopilot::Px4] {
        let Ok(m) = build_mission(&plan, &MissionOptions::for_autopilot(ap)) else {
            continue;
        };
        m.check().expect("a built mission keeps the invariants");
        for f in [ExportFormat::Plan, ExportFormat::Wpl, ExportFormat::Json] {
            let text = render(&m, f).expect("a built mission renders");
            match f {
                ExportFormat::Plan => {
                    parse_qgc_plan(&text, path).expect("our .plan reads back");
                }
                ExportFormat::Wpl => {
                    parse_wpl(&text, path).expect("our WPL reads back");
                }
                ExportFormat::Json => {
                    let back = parse_mission_json(&text, path).expect("our JSON reads back");
                    assert_eq!(back.items.len(), m.items.len());
                }
            }
        }
    }
}
