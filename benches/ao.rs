//! The whole proposed solve (Algorithm 1: initial point, every P2 and P4 of
//! the alternating optimisation, the exact evaluations) on the bundled
//! scenarios, as `plan --scheme proposed` runs it.
//!
//! `cargo bench --bench ao` — paper-fig3 3× (median), scale-n300 and
//! scale-n600 once each (`ISAC_BENCH_SKIP_N300=1`, `ISAC_BENCH_SKIP_N600=1`
//! leave them out). Per run: wall seconds, AO rounds, Clarabel's own solve
//! time against the rest (assembly, exact evaluation, extraction), the
//! objective and its gap to the lower bound; per scenario the peak resident
//! memory of its runs (VmHWM, reset before each scenario) and the machine's
//! load average.
//! The last run's plan is written to target/bench-plans/NAME-proposed.json.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use isac_planner::observe::{Event, FnObserver, Phase};
use isac_planner::planner::plan;
use isac_planner::scenario::Scenario;
use isac_planner::scheme::Scheme;

/// The proposed plan's average power, W, pinned (1e-4 relative) so that a
/// quality regression shows here too; scale-n300 is pinned only here, since
/// its solve takes minutes (tests/it/pinned.rs pins the other scenarios).
/// Measured before the redesign of issue 14 (main at 48d1099).
/// paper-fig3 re-measured after issue 15's trajectory quality (P4's
/// lengthening step and movable hover slots); scale-n300 and scale-n600
/// after issue 15's P2 tolerance, rate-only pricing and P4 row pruning
/// (measured with this bench).
const PINNED_W: &[(&str, f64)] = &[
    ("paper-fig3", 129.637_719_523),
    ("scale-n300", 127.449_2),
    ("scale-n600", 127.432_0),
];

/// Whether `objective_w` is the pinned value of `name` (or none is pinned).
fn as_pinned(name: &str, objective_w: f64) -> bool {
    match PINNED_W.iter().find(|(n, _)| *n == name) {
        Some((_, want)) if ((objective_w - want) / want).abs() > 1e-4 => {
            println!("{name}: REGRESSION: {objective_w:.6} W, pinned {want:.6} W");
            false
        }
        _ => true,
    }
}

/// The process's peak resident set (VmHWM of /proc/self/status), MB.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Resets the peak resident set (Linux: "5" to /proc/self/clear_refs), so
/// each scenario's peak is its own; false where that is not supported.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The 1-minute load average (/proc/loadavg), for the record.
fn load_average() -> Option<String> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    s.split_whitespace().next().map(str::to_string)
}

fn run(name: &str, repeats: usize) -> bool {
    let reset = reset_peak_rss();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions")
        .join(format!("{name}.toml"));
    let sc = match Scenario::from_path(&path) {
        Ok(sc) => sc,
        Err(e) => {
            println!("{name}: scenario error: {e}");
            return false;
        }
    };
    let mut walls = Vec::with_capacity(repeats);
    for rep in 0..repeats {
        let t = Instant::now();
        // Progress on stderr (the n300 solve takes minutes); the AO rounds
        // are the alternation's P4 rounds.
        let p4_rounds = AtomicUsize::new(0);
        let observer = FnObserver::new(|e: &Event| {
            if matches!(
                e,
                Event::AlternationRound {
                    phase: Phase::P4,
                    ..
                }
            ) {
                p4_rounds.fetch_add(1, Ordering::Relaxed);
            }
            eprintln!("{name}: {e:?}");
        });
        let res = plan(&sc, Scheme::Proposed, &observer);
        let wall = t.elapsed().as_secs_f64();
        match res {
            Ok(plan) => {
                let report = plan.report.clone().unwrap_or_default();
                let solver = report.solver_seconds.unwrap_or(0.0);
                let rounds = p4_rounds.load(Ordering::Relaxed);
                println!(
                    "{name}: run {}/{repeats}: {wall:.2} s wall, {rounds} AO round(s), Clarabel {solver:.2} s, rest {:.2} s; {:.4} W, gap to bound {:.3} %",
                    rep + 1,
                    wall - solver,
                    plan.average_power_w,
                    100.0 * plan.gap_to_bound.unwrap_or(f64::NAN)
                );
                walls.push(wall);
                if !as_pinned(name, plan.average_power_w) {
                    return false;
                }
                // The last run's plan, for `isac-planner evaluate`.
                let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-plans");
                let file = dir.join(format!("{name}-proposed.json"));
                match std::fs::create_dir_all(&dir)
                    .map_err(|e| e.to_string())
                    .and_then(|_| plan.write(&file).map_err(|e| e.to_string()))
                {
                    Ok(()) => println!("{name}: plan written to {}", file.display()),
                    Err(e) => println!("{name}: could not write the plan: {e}"),
                }
            }
            Err(e) => {
                println!("{name}: run {} FAILED after {wall:.2} s: {e}", rep + 1);
                return false;
            }
        }
    }
    walls.sort_by(f64::total_cmp);
    println!(
        "{name}: median {:.2} s over {repeats} run(s) (min {:.2}, max {:.2}); peak RSS {}{}; load average {} on {} core(s)",
        walls[walls.len() / 2],
        walls[0],
        walls[walls.len() - 1],
        peak_rss_mb().map_or("unknown".into(), |mb| format!("{mb:.0} MB")),
        if reset { "" } else { " (process peak)" },
        load_average().unwrap_or_else(|| "unknown".into()),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    true
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --all-targets` runs bench
    // targets without it: nothing to measure then.
    if !std::env::args().any(|a| a == "--bench") {
        println!("ao bench: run with `cargo bench --bench ao`");
        return;
    }
    let mut ok = run("paper-fig3", 3);
    if std::env::var_os("ISAC_BENCH_SKIP_N300").is_none() {
        ok &= run("scale-n300", 1);
    }
    if std::env::var_os("ISAC_BENCH_SKIP_N600").is_none() {
        ok &= run("scale-n600", 1);
    }
    if !ok {
        std::process::exit(1);
    }
}
