//! Upload + verification time of paper-fig3's heuristic mission against the
//! fake autopilot (`sitl/fake_autopilot.py`, needs `sitl/.venv`), through 0 %,
//! 10 % and 30 % datagram loss each way, seeds 1–10 (a fresh fake autopilot
//! per seed, with its default timings: re-request after 1.5 s, cancel after 5).
//!
//! `cargo bench --bench upload` prints per loss rate the median and worst wall
//! time of one `upload_and_verify` (MISSION_COUNT … MISSION_ACK, then the
//! read-back and the item-by-item comparison) with the default, adaptive
//! transfer config, and whether every upload was verified; `BENCH_SEEDS=N`
//! runs seeds 1–N. Issue 18's bar: at 30 %, every upload verified, median
//! ≤ 10 s, worst ≤ 30 s. A failed upload is reported (not a panic), so the
//! table is always complete; `BENCH_VERBOSE=1` adds each run's counters.
//!
//! Under `cargo test --benches` (no `--bench` argument) it is a smoke run of a
//! few seconds: one clean upload of the whole mission and one of its first 20
//! items at 30 % loss, each of which must verify.

// The integration tests' helpers (the built binary, the fake autopilot);
// this bench uses a part of them.
#[path = "../tests/it/common.rs"]
#[allow(dead_code)]
mod common;

use std::time::{Duration, Instant};

use common::{fig3_plan, Fake};
use isac_planner::link::{upload_and_verify, Link, LinkConfig, TransferConfig, TransferStats};
use isac_planner::mission::{load_mission, Autopilot, MissionItem, MissionOptions};

/// One upload + verification through a fresh fake autopilot: wall seconds and
/// the upload's counters, or the error.
fn one(
    rt: &tokio::runtime::Runtime,
    items: &[MissionItem],
    loss: f64,
    seed: u64,
) -> Result<(f64, TransferStats), String> {
    let (drop, seed) = (loss.to_string(), seed.to_string());
    let fake = Fake::start(&["--flavor", "ardupilot", "--drop", &drop, "--seed", &seed]);
    rt.block_on(async {
        let address = fake.url().parse().map_err(|e| format!("{e}"))?;
        let link = Link::connect(LinkConfig::new(address))
            .await
            .map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        let cfg = TransferConfig {
            rto_floor: std::env::var("BENCH_RTO_FLOOR_MS")
                .ok()
                .and_then(|s| s.parse().ok())
                .map_or(TransferConfig::default().rto_floor, Duration::from_millis),
            ..TransferConfig::default()
        };
        let r = upload_and_verify(&link, items, &cfg)
            .await
            .map_err(|e| format!("{e}\n{}", fake.log_tail()))?;
        if std::env::var_os("BENCH_VERBOSE").is_some() {
            println!(
                "    seed {seed}: upload {:.2} s {:?}\n    read-back {:.2} s {:?}",
                r.upload.elapsed.as_secs_f64(),
                r.upload.stats,
                r.download.elapsed.as_secs_f64(),
                r.download.stats
            );
        }
        Ok((t0.elapsed().as_secs_f64(), r.upload.stats))
    })
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` runs this binary
    // without it: then only the smoke run.
    let bench = std::env::args().any(|a| a == "--bench");
    let seeds: u64 = std::env::var("BENCH_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let dir = tempfile::tempdir().unwrap();
    let plan = fig3_plan(dir.path());
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let fig3 = load_mission(&plan, &MissionOptions::for_autopilot(Autopilot::Ardupilot))
        .unwrap()
        .items;
    if !bench {
        let t = Instant::now();
        one(&rt, &fig3, 0.0, 1).unwrap_or_else(|e| panic!("clean link: {e}"));
        one(&rt, &fig3[..20], 0.3, 1).unwrap_or_else(|e| panic!("30 % loss: {e}"));
        println!(
            "upload smoke: {} items clean, 20 items at 30 % loss, verified, {:.1} s",
            fig3.len(),
            t.elapsed().as_secs_f64()
        );
        return;
    }
    println!(
        "upload+verify of paper-fig3's heuristic mission ({} items, ArduPilot), seeds 1-{seeds}, \
         adaptive timeouts",
        fig3.len()
    );
    println!("  loss  verified  median s  worst s  (all times, s)");
    for loss in [0.0, 0.1, 0.3] {
        let mut times = Vec::new();
        let mut failures = Vec::new();
        let mut restarts = 0;
        for seed in 1..=seeds {
            match one(&rt, &fig3, loss, seed) {
                Ok((t, stats)) => {
                    times.push(t);
                    restarts += stats.restarts;
                }
                Err(e) => failures.push(format!("seed {seed}: {e}")),
            }
        }
        let mut sorted = times.clone();
        sorted.sort_by(f64::total_cmp);
        let median = if sorted.is_empty() {
            f64::NAN
        } else {
            let n = sorted.len();
            (sorted[(n - 1) / 2] + sorted[n / 2]) / 2.0
        };
        let worst = sorted.last().copied().unwrap_or(f64::NAN);
        let all: Vec<String> = times.iter().map(|t| format!("{t:.2}")).collect();
        println!(
            "  {:3.0} %  {:>2}/{:<2}   {median:8.2}  {worst:7.2}  ({}; {restarts} restart(s))",
            loss * 100.0,
            times.len(),
            seeds,
            all.join(" ")
        );
        for f in failures {
            println!("    FAILED {f}");
        }
    }
}
