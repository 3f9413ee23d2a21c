//! Robustness on generated scenarios (issue 15): every seed of [`SEEDS`]
//! ([`crate::generator`], sizes in [`RANGES`]) planned with proposed,
//! baseline 1, baseline 2 and the heuristic through the library
//! (`planner::plan`, as the binary does), and checked:
//!
//! - every plan passes `evaluate` (feasible, stated figures match);
//! - no scheme claims infeasibility (exit 3) on a scenario another scheme
//!   planned, and every such claim carries its proof;
//! - proposed plans whenever any scheme does, and is not above either
//!   baseline that planned.
//!
//! `cargo test --test it generated -- --nocapture` prints the table (seed,
//! K, E, N, M, average power per scheme, proposed's gap to the bound). A
//! failure names its seed: `generator::generate(seed, RANGES)` replays it.
//!
//! The ranges are smaller than the (K 1–8, E 0–8, N 30–200;
//! `generator::ISSUE`), and Algorithm 1 (proposed, baseline 1) makes at
//! most 2 rounds, so that the 30 seeds × 4 schemes stay near a minute of
//! the test profile on a 2-core machine (the whole test command must stay
//! under 15 minutes; N 30–50 with 30 rounds took 371 s).

use std::time::Instant;

use isac_planner::error::Error;
use isac_planner::evaluate::evaluate;
use isac_planner::observe::Silent;
use isac_planner::planner::plan;
use isac_planner::scenario::Scenario;
use isac_planner::scheme::Scheme;

use crate::generator::{generate, Ranges};

/// The seeds planned (keep the list: a failure is replayed by its seed).
const SEEDS: [u64; 30] = [
    1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26,
    27, 28, 29, 30,
];

/// The sizes of the test's scenarios (module doc).
const RANGES: Ranges = Ranges {
    users: (1, 3),
    targets: (0, 3),
    slots: (30, 40),
    antennas: (2, 6),
    max_iterations: 2,
};

/// The schemes compared (best runs proposed and baseline 1 itself).
const SCHEMES: [Scheme; 4] = [
    Scheme::Proposed,
    Scheme::Baseline1,
    Scheme::Baseline2,
    Scheme::Heuristic,
];

/// What one scheme did on one scenario.
#[derive(Debug)]
enum Outcome {
    /// A plan with its average power and gap to the bound.
    Planned { watts: f64, gap: f64 },
    /// Exit 3, with the proof.
    Infeasible(String),
    /// Exit 1: the scheme's search found nothing, or a solver failed.
    NoPlan(String),
}

/// Plans `sc` with `scheme`; a plan must pass `evaluate` (feasible, stated
/// figures matching) and an error must be one of exit 3's or exit 1's.
fn outcome(seed: u64, sc: &Scenario, scheme: Scheme) -> Outcome {
    match plan(sc, scheme, &Silent) {
        Ok(p) => {
            let ev = evaluate(&p, sc).expect("the plan has the scenario's shape");
            assert!(
                ev.feasible() && ev.mismatches.is_empty(),
                "seed {seed} {scheme}: evaluate rejects the plan: {:?} {:?}",
                ev.violations,
                ev.mismatches
            );
            Outcome::Planned {
                watts: p.average_power_w,
                gap: p.gap_to_bound.expect("every plan states its gap"),
            }
        }
        Err(Error::Infeasible(proof)) => Outcome::Infeasible(proof),
        Err(e @ (Error::NoPlanFound { .. } | Error::Solver(_))) => Outcome::NoPlan(e.to_string()),
        Err(e) => panic!("seed {seed} {scheme}: unexpected error: {e}"),
    }
}

/// The checks of the module doc on one seed's outcomes (in [`SCHEMES`] order).
fn check(seed: u64, out: &[Outcome]) {
    let planned = out.iter().any(|o| matches!(o, Outcome::Planned { .. }));
    for (s, o) in SCHEMES.iter().zip(out) {
        if let Outcome::Infeasible(proof) = o {
            assert!(
                !planned,
                "seed {seed}: {s} claims infeasibility ({proof}) but another scheme planned"
            );
            assert!(
                !proof.trim().is_empty(),
                "seed {seed}: {s}: exit 3 without a proof"
            );
        }
    }
    let w = |i: usize| match out[i] {
        Outcome::Planned { watts, .. } => Some(watts),
        _ => None,
    };
    if planned {
        let p = w(0).unwrap_or_else(|| panic!("seed {seed}: proposed found no plan: {:?}", out[0]));
        for i in [1, 2] {
            if let Some(b) = w(i) {
                assert!(
                    p <= b * (1.0 + 1e-9),
                    "seed {seed}: proposed {p:.6} W is above {} {b:.6} W",
                    SCHEMES[i]
                );
            }
        }
    }
}

fn cell(o: &Outcome) -> String {
    match o {
        Outcome::Planned { watts, .. } => format!("{watts:>10.4}"),
        Outcome::Infeasible(_) => format!("{:>10}", "exit 3"),
        Outcome::NoPlan(_) => format!("{:>10}", "exit 1"),
    }
}

#[test]
fn every_scheme_plans_generated_scenarios_within_the_rules() {
    let t0 = Instant::now();
    println!("seed  K  E   N  M   proposed  baseline1  baseline2  heuristic  gap(proposed)");
    for seed in SEEDS {
        let g = generate(seed, RANGES);
        let sc = Scenario::from_toml_str(&g.toml, format!("generated-{seed}.toml").as_ref())
            .unwrap_or_else(|e| panic!("seed {seed}: the generated scenario is invalid: {e}"));
        let out: Vec<Outcome> = SCHEMES.iter().map(|&s| outcome(seed, &sc, s)).collect();
        let gap = match out[0] {
            Outcome::Planned { gap, .. } => format!("{:.2} %", 100.0 * gap),
            _ => "-".into(),
        };
        println!(
            "{seed:>4} {:>2} {:>2} {:>3} {:>2} {} {} {} {} {gap:>10}",
            g.k,
            g.e,
            g.n,
            g.m,
            cell(&out[0]),
            cell(&out[1]),
            cell(&out[2]),
            cell(&out[3])
        );
        for (s, o) in SCHEMES.iter().zip(&out) {
            if let Outcome::NoPlan(why) | Outcome::Infeasible(why) = o {
                println!("      {s}: {why}");
            }
        }
        check(seed, &out);
    }
    println!(
        "{} seeds x {} schemes in {:.1} s",
        SEEDS.len(),
        SCHEMES.len(),
        t0.elapsed().as_secs_f64()
    );
}
