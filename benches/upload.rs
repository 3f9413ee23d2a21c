//! Upload + verification time of the paper-fig3 heuristic mission against the
//! fake autopilot (`sitl/fake_autopilot.py`, needs `sitl/.venv`), on a clean link
//! and with 30 % of the datagrams lost in each direction.
//!
//! `cargo bench --bench upload` (BENCH_REPS=N for the repetitions, default 7;
//! the lossy case with the spec's timings, over a minute each, runs a third as
//! often). Under `cargo test --all-targets` (no `--bench` argument) it only
//! uploads once per flavour on a clean link, as a smoke test.
//! Prints, per case, the median / min / max wall time of one
//! `upload_and_verify` (MISSION_COUNT … MISSION_ACK, then the read-back).
//!
//! Timings: the clean link runs with the spec's defaults (1500 ms, 250 ms between
//! items), where nothing is ever resent. Under loss every lost datagram costs a
//! timeout, so the result is mostly the timeouts: the lossy cases are run with
//! the tight timings of the tests (300 ms / 60 ms here, the fake re-requesting
//! after 100 ms) and once with the spec's defaults.

// The integration tests' helpers (the built binary, the fake autopilot);
// this bench uses a part of them.
#[path = "../tests/it/common.rs"]
#[allow(dead_code)]
mod common;

use std::time::{Duration, Instant};

use common::{fig3_plan, Fake};
use isac_planner::link::{upload_and_verify, Link, LinkConfig, TransferConfig};
use isac_planner::mission::{load_mission, Autopilot, MissionItem, MissionOptions};

/// `n` items: the mission's items up to its TAKEOFF, then its later items
/// again and again (seq renumbered). The "110-item mission" is larger
/// than the heuristic fig3 mission (66 items), so it is measured as well.
fn stretched(items: &[MissionItem], n: usize) -> Vec<MissionItem> {
    let k = items
        .iter()
        .position(|i| i.command == 22)
        .map_or(0, |t| t + 1);
    let mut v: Vec<MissionItem> = items[..k].to_vec();
    let rest = &items[k..];
    while v.len() < n {
        let mut it = rest[(v.len() - k) % rest.len()].clone();
        it.seq = v.len() as u16;
        it.current = 0;
        v.push(it);
    }
    v
}

struct Case {
    name: &'static str,
    /// Repetitions: BENCH_REPS, divided by this (the slow cases run fewer).
    reps_div: usize,
    fake: Vec<&'static str>,
    cfg: TransferConfig,
}

fn fast() -> TransferConfig {
    TransferConfig {
        timeout: Duration::from_millis(300),
        item_timeout: Duration::from_millis(60),
        count_retries: 10,
        item_retries: 30,
        ..TransferConfig::default()
    }
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --all-targets` runs this binary
    // without it: then only one clean upload per flavour, as a smoke test.
    let bench = std::env::args().any(|a| a == "--bench");
    let reps: usize = std::env::var("BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(7);
    let reps = if bench { reps } else { 1 };
    let dir = tempfile::tempdir().unwrap();
    let plan = fig3_plan(dir.path());
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let cases = [
        Case {
            name: "0% loss, spec timings",
            reps_div: 1,
            fake: vec![],
            cfg: TransferConfig::default(),
        },
        Case {
            name: "30% loss, tight timings",
            reps_div: 1,
            fake: vec![
                "--drop",
                "0.3",
                "--request-timeout",
                "0.1",
                "--request-retries",
                "60",
            ],
            cfg: fast(),
        },
        Case {
            name: "30% loss, spec timings",
            reps_div: 3,
            fake: vec!["--drop", "0.3", "--request-retries", "20"],
            cfg: TransferConfig {
                count_retries: 20,
                item_retries: 30,
                ..TransferConfig::default()
            },
        },
    ];
    for flavour in [Autopilot::Ardupilot, Autopilot::Px4] {
        let fig3 = load_mission(&plan, &MissionOptions::for_autopilot(flavour))
            .unwrap()
            .items;
        let long = stretched(&fig3, 110);
        let runs = [(&fig3, cases.len()), (&long, 2)];
        for (items, n_cases) in runs {
            for case in cases.iter().take(if bench { n_cases } else { 1 }) {
                let mut args = vec!["--flavor", flavour.as_str(), "--seed", "42"];
                args.extend_from_slice(&case.fake);
                let fake = Fake::start(&args);
                let reps = (reps / case.reps_div).max(1);
                let mut times = Vec::with_capacity(reps);
                rt.block_on(async {
                    let address = fake.url().parse().unwrap();
                    let link = Link::connect(LinkConfig::new(address)).await.unwrap();
                    for _ in 0..reps {
                        let t0 = Instant::now();
                        upload_and_verify(&link, items, &case.cfg)
                            .await
                            .unwrap_or_else(|e| panic!("{}: {e}\n{}", case.name, fake.log_tail()));
                        times.push(t0.elapsed().as_secs_f64());
                    }
                });
                times.sort_by(f64::total_cmp);
                println!(
                "upload+verify {:3} items, {:9}, {:24}: median {:7.3} s  min {:7.3} s  max {:7.3} s  ({} runs)",
                items.len(),
                flavour.as_str(),
                case.name,
                times[times.len() / 2],
                times[0],
                times[times.len() - 1],
                reps
            );
            }
        }
    }
}
