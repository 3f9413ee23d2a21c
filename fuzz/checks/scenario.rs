//! The scenario parser and validation: any text either parses into a
//! scenario that keeps validation's promises (and whose cheap infeasibility
//! proofs and, when small, lower bound run without a panic) or is refused
//! with a well-formed message. Never a panic.
//!
//! Shared by the fuzz target `fuzz_targets/scenario.rs` and the corpus replay
//! of the test suite (`tests/it/fuzz_corpus.rs`).

use std::path::Path;

use isac_planner::bound::{lower_bound, quick_infeasibility};
use isac_planner::scenario::{is_unprintable, Scenario};

/// One input: never a panic, and every promise above holds.
pub fn check(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new("fuzz.toml");
    match Scenario::from_toml_str(text, file) {
        Ok(sc) => {
            let n = sc.n_slots();
            assert!((1..=100_000).contains(&n), "N = {n}");
            assert!(sc.k() >= 1 && (1..=64).contains(&sc.m()));
            let names = std::iter::once(&sc.mission.name)
                .chain(sc.users.iter().map(|u| &u.name))
                .chain(sc.targets.iter().map(|t| &t.name));
            for name in names {
                assert!(!name.chars().any(is_unprintable), "{name:?}");
            }
            let _ = quick_infeasibility(&sc);
            // The bound's path part tries every order for E ≤ 8: keep it small.
            if sc.e() <= 3 && n <= 2000 {
                let b = lower_bound(&sc);
                assert!(!b.lower_bound_w.is_nan(), "{b}");
            }
        }
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with("fuzz.toml"), "{shown}");
            assert!(!e.message.trim().is_empty(), "{e:?}");
        }
    }
}
