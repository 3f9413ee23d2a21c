//! P2 (beamforming SDP, Section III-A) wall time on the bundled scenarios,
//! starting from the heuristic decision (as `plan --scheme heuristic` does).
//!
//! `cargo bench --bench p2` — paper-fig3 is solved 3× (median reported),
//! scale-n300 once. Per scenario: wall seconds, SCA rounds, PSD cones,
//! Clarabel iterations per round and seconds per solver iteration.
//! An error (e.g. a solver status other than Solved) is printed with its
//! elapsed time instead of a result, and the bench exits non-zero.

use std::path::Path;
use std::time::Instant;

use isac_planner::observe::Silent;
use isac_planner::optimize::heuristic::{heuristic_decision, Via};
use isac_planner::optimize::p2::{geometry, solve_p2, P2Options, P2Result};
use isac_planner::scenario::Scenario;

fn run(name: &str, repeats: usize) -> bool {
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
    let init = match heuristic_decision(&sc, Via::Targets) {
        Ok(d) => d,
        Err(e) => {
            println!("{name}: heuristic error: {e}");
            return false;
        }
    };
    // The presolve's size (C7/C10): W_k[n] for every slot, and per sensing
    // candidate (slot, target) K more W̃ with 4 big-M PSD cones each.
    let geo = geometry(&sc, &init.positions, &init.velocities);
    let cands: usize = geo.candidates.iter().map(Vec::len).sum();
    println!(
        "{name}: N = {}, K = {}, E = {}, M = {}; {cands} sensing candidates (slot, target), {} PSD cones expected",
        sc.n_slots(),
        sc.k(),
        sc.e(),
        sc.m(),
        sc.n_slots() * sc.k() + 4 * cands * sc.k()
    );
    let mut runs: Vec<(f64, P2Result)> = Vec::with_capacity(repeats);
    for rep in 0..repeats {
        let t = Instant::now();
        let res = solve_p2(&sc, &init, &P2Options::default(), &Silent);
        let wall = t.elapsed().as_secs_f64();
        match res {
            Ok(r) => {
                println!("{name}: run {} of {repeats}: {wall:.2} s", rep + 1);
                runs.push((wall, r));
            }
            Err(e) => {
                println!("{name}: run {} FAILED after {wall:.2} s: {e}", rep + 1);
                return false;
            }
        }
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (wall, r) = &runs[runs.len() / 2];
    let iters: Vec<u32> = r.rounds.iter().map(|x| x.solver_iterations).collect();
    let total_iters: u32 = iters.iter().sum();
    let solve_secs: f64 = r.rounds.iter().map(|x| x.seconds).sum();
    let walls: Vec<String> = runs.iter().map(|x| format!("{:.2}", x.0)).collect();
    println!(
        "{name}: wall {wall:.2} s (median of [{}] s), {} SCA rounds, {} PSD cones",
        walls.join(", "),
        r.rounds.len(),
        r.n_psd_cones
    );
    println!(
        "{name}: solver iterations per round {iters:?}, {:.4} s per solver iteration (round time incl. assembly / iterations)",
        solve_secs / f64::from(total_iters.max(1))
    );
    println!(
        "{name}: objective per round (W) {:?}",
        r.rounds.iter().map(|x| x.objective_w).collect::<Vec<_>>()
    );
    println!(
        "{name}: rank-one ratio {:.6} (raw {:.6}), randomised slots {:?}",
        r.rank_one_worst_ratio, r.raw_rank_one_worst_ratio, r.randomised_slots
    );
    true
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --all-targets` runs bench
    // targets without it: nothing to measure then (the solves are minutes).
    if !std::env::args().any(|a| a == "--bench") {
        println!("p2 bench: run with `cargo bench --bench p2`");
        return;
    }
    // RUST_LOG=isac_planner=debug shows every SCA round and, on scale-n300,
    // every master/pricing iteration of the slot decomposition.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .try_init();
    let ok_small = std::env::var_os("ISAC_BENCH_SKIP_FIG3").is_some() || run("paper-fig3", 3);
    let ok_large = run("scale-n300", 1);
    if !(ok_small && ok_large) {
        std::process::exit(1);
    }
}
