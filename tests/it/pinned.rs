//! Pinned objectives: every bundled scenario in `missions/` planned with
//! every scheme by the built binary (`plan M --out DIR --scheme S -q`), and
//! the plan's `average_power_w` held to the value measured when the table
//! was written, within [`REL_TOL`] relative. A change that makes any scheme
//! plan worse (or better: then re-measure and update the table in the same
//! commit, saying why) fails here.
//!
//! `scale-n300` and `scale-n600` are not pinned here: their proposed solves
//! take 5 s and 27 s in release (more in the tests' build), `best` on
//! scale-n600 about 3 min, which would double the test run; the `ao` bench
//! pins their proposed plans (`cargo bench --bench ao`). [`every_bundled_scenario_is_pinned`]
//! fails when a scenario is added to `missions/` without a row here.
//!
//! One `#[test]` per scenario and scheme (`pinned::paper_fig3::proposed`),
//! so the harness runs them in parallel and a failure names its case.

use std::collections::BTreeSet;

use isac_planner::scheme::Scheme;

use crate::common::{mission_path, root, run, temp_dir};

/// Relative tolerance of a pinned average power.
const REL_TOL: f64 = 1e-4;

/// The bundled scenarios that are not pinned here, and why (module doc).
const NOT_PINNED: [&str; 2] = ["scale-n300", "scale-n600"];

/// Plans `scenario` with `scheme` and checks its average power against
/// `pinned_w`.
fn check(scenario: &str, scheme: &str, pinned_w: f64) {
    let dir = temp_dir();
    let out = dir.path().join("out");
    let r = run([
        "plan".as_ref(),
        mission_path(scenario).as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--scheme".as_ref(),
        scheme.as_ref(),
        "-q".as_ref(),
    ]);
    assert_eq!(
        r.code, 0,
        "{scenario} --scheme {scheme}: exit code\nstderr:\n{}",
        r.stderr
    );
    let text = std::fs::read_to_string(out.join("plan.json")).expect("plan.json");
    let plan: serde_json::Value = serde_json::from_str(&text).expect("plan.json is JSON");
    assert_eq!(
        plan["scheme"], scheme,
        "{scenario}: the plan names its scheme"
    );
    let got = plan["average_power_w"]
        .as_f64()
        .expect("average_power_w is a number");
    let rel = (got - pinned_w) / pinned_w;
    assert!(
        rel.abs() <= REL_TOL,
        "{scenario} --scheme {scheme}: average power {got:.6} W, pinned {pinned_w:.6} W \
         ({:+.4} % relative, tolerance {:.2} %); a quality regression, or an improvement \
         to re-measure and pin",
        100.0 * rel,
        100.0 * REL_TOL
    );
}

/// One module per scenario with one test per scheme.
macro_rules! pinned {
    ($($module:ident $scenario:literal {
        $($scheme:ident $watts:literal),* $(,)?
    })*) => {
        /// The table's scenarios, each with its schemes.
        const PINNED: &[(&str, &[&str])] = &[$(($scenario, $module::SCHEMES)),*];
        $(
            mod $module {
                /// The schemes pinned for this scenario.
                pub(super) const SCHEMES: &[&str] = &[$(stringify!($scheme)),*];
                $(
                    #[test]
                    fn $scheme() {
                        super::check($scenario, stringify!($scheme), $watts);
                    }
                )*
            }
        )*
    };
}

// average_power_w in W, measured on main at b90a137 (2026-12-17) with the
// debug build (`cargo build`, opt-level 2) by `plan M --out DIR --scheme S -q`.
// They agree with the last release run to its printed digits (paper-fig3:
// proposed 129.847, baseline1 133.163, baseline2 139.262, best 129.847;
// six-targets: proposed 130.335, best 130.184; long-t: proposed 127.743).
// The 30 plans took 211 s of CPU together; the longest are long-t best
// (33 s), six-targets best (21 s) and long-t proposed (19 s).
// proposed and best re-measured the same way on h-p4 (issue 15, trajectory
// quality: P4 moves hover slots within C7's disc and bends legs flown below
// the power-minimising speed, src/optimize/p4/lengthen.rs): lower on every
// scenario (paper-fig3 129.847372 → 129.637720), except long-t best, which
// moved from 127.742426 by +1.4e-5 W (1e-7 relative, noise of the outer
// search); baseline1 and the rest unchanged.
pinned! {
    paper_fig3 "paper-fig3" {
        proposed 129.637720,
        baseline1 133.162668,
        baseline2 139.262132,
        heuristic 129.847370,
        best 129.637720,
    }
    six_targets "six-targets" {
        proposed 130.146899,
        baseline1 130.926492,
        baseline2 138.679916,
        heuristic 131.454370,
        best 130.146899,
    }
    long_t "long-t" {
        proposed 127.742535,
        baseline1 146.518959,
        baseline2 138.926434,
        heuristic 150.410064,
        best 127.742440,
    }
    three_users_two_targets "three-users-two-targets" {
        proposed 128.748057,
        baseline1 130.292207,
        baseline2 139.074412,
        heuristic 135.449473,
        best 128.748057,
    }
    tight_hover "tight-hover" {
        proposed 131.705497,
        baseline1 135.048131,
        baseline2 140.833829,
        heuristic 131.904315,
        best 131.705497,
    }
    // Added with the proof rule (issue 15): the heuristic finds no plan
    // (its maximum-ratio beams reach 0.76 of u2's 1.5 bps/Hz; exit 1, see
    // scenario_errors::a_far_user_is_no_proof_of_infeasibility), so it has no row.
    far_user "far-user" {
        proposed 128.277650,
        baseline1 131.272731,
        baseline2 139.229272,
        heuristic 141.226905,
        best 128.277383,
    }
    two_users_four_targets "two-users-four-targets" {
        proposed 130.023721,
        baseline1 130.942654,
        baseline2 139.501107,
        heuristic 130.198190,
        best 130.023721,
    }
}

#[test]
fn every_bundled_scenario_is_pinned() {
    let bundled: BTreeSet<String> = std::fs::read_dir(root().join("missions"))
        .expect("missions/")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .filter(|name| !NOT_PINNED.contains(&name.as_str()))
        .collect();
    let pinned: BTreeSet<String> = PINNED.iter().map(|(s, _)| s.to_string()).collect();
    assert_eq!(
        bundled, pinned,
        "every scenario in missions/ (except {NOT_PINNED:?}) has a row in the table"
    );
    let every: Vec<&str> = Scheme::ALL.iter().map(|s| s.name()).collect();
    for (scenario, schemes) in PINNED {
        assert_eq!(*schemes, every, "{scenario}: every scheme is pinned");
    }
}

/// paper-fig3 with start, end and both targets at one point (T = 55 s):
/// the heuristic's straight legs have no length to absorb the spare time
/// (it does not model hovering longer than the sensing slots), but the
/// scenario is feasible (proposed plans it through the users): exit 1 with
/// "no feasible plan found by heuristic", never exit 3 (no proof exists).
#[test]
fn a_scheme_that_finds_no_plan_exits_1_without_claiming_infeasibility() {
    let dir = temp_dir();
    let fig3 = std::fs::read_to_string(mission_path("paper-fig3")).expect("paper-fig3");
    let mut text = fig3.clone();
    for (from, to) in [
        ("start = [50.0, 250.0]", "start = [150.0, 150.0]"),
        ("end = [450.0, 250.0]", "end = [150.0, 150.0]"),
        ("position = [350.0, 150.0]", "position = [150.0, 150.0]"),
    ] {
        assert!(text.contains(from), "paper-fig3 has {from}");
        text = text.replace(from, to);
    }
    let scenario = dir.path().join("coincide.toml");
    std::fs::write(&scenario, text).expect("write the scenario");
    let plan = |scheme: &str| {
        let out = dir.path().join(scheme);
        let r = run([
            "plan".as_ref(),
            scenario.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--scheme".as_ref(),
            scheme.as_ref(),
        ]);
        (r, out)
    };
    let (r, out) = plan("heuristic");
    assert_eq!(r.code, 1, "heuristic: stderr:\n{}", r.stderr);
    assert!(
        r.stderr
            .contains("error: no feasible plan found by heuristic: "),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("infeasible scenario"), "{}", r.stderr);
    assert!(!out.join("plan.json").exists(), "no plan is written");
    let (r, out) = plan("proposed");
    assert_eq!(r.code, 0, "proposed plans it: stderr:\n{}", r.stderr);
    assert!(out.join("plan.json").exists());
}
