//! Property tests of the scenario parser: random mutations of the valid
//! paper-fig3 text (lines deleted, duplicated, swapped; numbers replaced by
//! odd values; keys renamed; truncation; random characters) must never make
//! `Scenario::from_toml_str` panic, every error must be well formed, and every
//! scenario it accepts must satisfy the invariants that validation promises
//! (so downstream code may rely on them). For accepted scenarios the
//! heuristic planner must return Ok or Err — no panic, no hang — and an Ok
//! decision must be a feasible plan.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use isac_planner::decision::finish_plan;
use isac_planner::optimize::heuristic::{heuristic_decision, Via};
use isac_planner::scenario::{Scenario, ScenarioError};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const FIG3: &str = include_str!("../../missions/paper-fig3.toml");
const FILE: &str = "fuzz/mutated.toml";

/// Longest the heuristic may take on one small (N ≤ 200) scenario; it takes
/// ~0.1 s on paper-fig3 in a debug build.
const HEURISTIC_DEADLINE: Duration = Duration::from_secs(15);

/// Every key of the format, for renaming one key into another.
const KEYS: &[&str] = &[
    "name",
    "duration_s",
    "slot_s",
    "altitude_m",
    "start",
    "end",
    "start_at_rest",
    "end_at_rest",
    "lat_deg",
    "lon_deg",
    "alt_amsl_m",
    "v_max_mps",
    "a_max_mps2",
    "antennas",
    "antenna_spacing_wavelengths",
    "p_max_dbm",
    "blade_profile_power_w",
    "induced_power_w",
    "blade_angular_velocity_rps",
    "rotor_radius_m",
    "mean_induced_velocity_mps",
    "fuselage_drag_ratio",
    "air_density_kgpm3",
    "rotor_solidity",
    "rotor_disc_area_m2",
    "beta0_db",
    "noise_dbm",
    "desired_power_dbm",
    "beampattern_tolerance",
    "position",
    "min_rate_bps_hz",
    "rcs_m2",
    "snr_min_db",
    "max_sensing_slots",
    "hover_radius_m",
    "max_iterations",
    "tolerance",
    "users",
    "targets",
];

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// Replace the n-th number of the text.
    ReplaceNumber(usize, String),
    /// Rename the key of the n-th `key = value` line.
    ChangeKey(usize, String),
    /// Cut the text at a fraction (per mille) of its length.
    Truncate(u16),
    /// Insert text at a fraction (per mille) of the length.
    Insert(u16, String),
    /// Replace the character at a fraction (per mille) of the length.
    ReplaceChar(u16, char),
    /// Multiply the n-th number of the text by a factor (integers stay integers).
    ScaleNumber(usize, f64),
}

/// Odd values for a number: signs, zero, non-finite, huge, tiny, wrong types.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "0",
            "-0.0",
            "1",
            "-1",
            "nan",
            "+nan",
            "-nan",
            "inf",
            "-inf",
            "1e308",
            "-1e308",
            "1.7976931348623157e308",
            "5e-324",
            "1e-300",
            "1e-9",
            "0.5",
            "2.5",
            "64",
            "65",
            "100000",
            "100001",
            "9223372036854775807",
            "-9223372036854775808",
            "\"12\"",
            "\"\"",
            "true",
            "[]",
            "[1.0]",
            "[1.0, 2.0]",
            "[nan, 0.0]",
            "[1e7, 0]",
            "[1.0, 2.0, 3.0]",
            "{}",
            "1979-05-27",
            "0x10",
            "1_000",
            "00",
        ])
        .prop_map(str::to_string),
        any::<i64>().prop_map(|x| x.to_string()),
        (-1000i64..1000).prop_map(|x| x.to_string()),
        (-1e4..1e4f64).prop_map(|x| format!("{x:?}")),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| format!("{x:e}")),
        "[-+0-9.eE_a-z\"]{0,8}",
    ]
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(KEYS).prop_map(str::to_string),
        1 => "[a-z_]{1,12}",
        1 => "[a-z_.]{1,8}",
    ]
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        "[\\[\\]{}=,.\"'#\n a-z0-9]{1,6}",
        "\\PC{1,4}",
        "[\\x00-\\x7f]{1,4}",
        Just("\n[mission]\n".to_string()),
        Just("\n[[users]]\n".to_string()),
        Just("\n[[targets]]\n".to_string()),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        5 => (any::<usize>(), value()).prop_map(|(n, v)| Mutation::ReplaceNumber(n, v)),
        2 => (any::<usize>(), factor()).prop_map(|(n, f)| Mutation::ScaleNumber(n, f)),
        2 => (any::<usize>(), key()).prop_map(|(n, k)| Mutation::ChangeKey(n, k)),
        1 => (0u16..1000).prop_map(Mutation::Truncate),
        1 => (0u16..1000, text()).prop_map(|(p, t)| Mutation::Insert(p, t)),
        1 => (0u16..1000, any::<char>()).prop_map(|(p, c)| Mutation::ReplaceChar(p, c)),
    ]
}

/// Plausible numbers: what a user might mistype or try.
fn numeric() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1e3..1e3f64).prop_map(|x| format!("{x:?}")),
        (-5i64..200).prop_map(|x| x.to_string()),
        prop::sample::select(vec![
            "0", "1", "0.001", "1e-9", "1e-300", "1e6", "1e9", "1e300", "-1", "0.5"
        ])
        .prop_map(str::to_string),
    ]
}

/// Factors for [`Mutation::ScaleNumber`]: mostly mild, sometimes wild.
fn factor() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.25..4.0f64,
        1 => (-6i32..7).prop_map(|e| 10f64.powi(e)),
        1 => -2.0..0.0f64,
    ]
}

/// Mutations that mostly keep the file valid, to exercise the planner.
fn mild_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        6 => (any::<usize>(), factor()).prop_map(|(n, f)| Mutation::ScaleNumber(n, f)),
        2 => (any::<usize>(), numeric()).prop_map(|(n, v)| Mutation::ReplaceNumber(n, v)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
    ]
}

/// Byte offsets of the numbers of `text` (start, end): a digit, or a sign or
/// point before a digit, not inside a word such as `a_max_mps2`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+' | b'.')
                && b.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
        if starts && (i == 0 || !word(b[i - 1])) {
            let mut j = i + 1;
            while j < b.len() && (word(b[j]) || matches!(b[j], b'.' | b'-' | b'+')) {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// The byte offset at `per_mille` of `text`, on a char boundary.
fn at(text: &str, per_mille: u16) -> usize {
    let mut i = text.len() * per_mille as usize / 1000;
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut t = text.to_string();
    for m in muts {
        let mut lines: Vec<String> = t.split('\n').map(str::to_string).collect();
        let n = lines.len();
        match m {
            Mutation::DeleteLine(i) => {
                lines.remove(i % n);
                t = lines.join("\n");
            }
            Mutation::DuplicateLine(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
                t = lines.join("\n");
            }
            Mutation::SwapLines(a, b) => {
                lines.swap(a % n, b % n);
                t = lines.join("\n");
            }
            Mutation::ReplaceNumber(k, v) => {
                let nums = numbers(&t);
                if !nums.is_empty() {
                    let (s, e) = nums[k % nums.len()];
                    t.replace_range(s..e, v);
                }
            }
            Mutation::ScaleNumber(k, f) => {
                let nums = numbers(&t);
                if !nums.is_empty() {
                    let (s, e) = nums[k % nums.len()];
                    let tok = &t[s..e];
                    let scaled = if tok
                        .bytes()
                        .all(|c| c.is_ascii_digit() || c == b'-' || c == b'+')
                    {
                        tok.parse::<i64>()
                            .ok()
                            .map(|x| ((x as f64 * f).round() as i64).to_string())
                    } else {
                        tok.parse::<f64>().ok().map(|x| format!("{:?}", x * f))
                    };
                    if let Some(v) = scaled {
                        t.replace_range(s..e, &v);
                    }
                }
            }
            Mutation::ChangeKey(k, new) => {
                let keyed: Vec<usize> = (0..n)
                    .filter(|&i| !lines[i].trim_start().starts_with('#') && lines[i].contains('='))
                    .collect();
                if !keyed.is_empty() {
                    let i = keyed[k % keyed.len()];
                    let eq = lines[i].find('=').expect("a key line");
                    lines[i] = format!("{new} {}", &lines[i][eq..]);
                    t = lines.join("\n");
                }
            }
            Mutation::Truncate(p) => {
                let i = at(&t, *p);
                t.truncate(i);
            }
            Mutation::Insert(p, s) => {
                let i = at(&t, *p);
                t.insert_str(i, s);
            }
            Mutation::ReplaceChar(p, c) => {
                let i = at(&t, *p);
                if let Some(old) = t[i..].chars().next() {
                    t.replace_range(i..i + old.len_utf8(), &c.to_string());
                }
            }
        }
    }
    t
}

/// The lines of `text` that differ from paper-fig3 (for failure reports).
fn changed_lines(text: &str) -> Vec<String> {
    let orig: Vec<&str> = FIG3.lines().collect();
    text.lines()
        .enumerate()
        .filter(|(i, l)| orig.get(*i) != Some(l))
        .map(|(i, l)| format!("{}: {l}", i + 1))
        .collect()
}

/// The documented limits (README, "Scenario limits"; issue 18): every
/// accepted value is inside its range and every name is printable.
fn check_limits(sc: &Scenario) -> Result<(), TestCaseError> {
    use isac_planner::scenario::{is_unprintable, limits as lim};
    let inside = |v: f64, l: lim::Limit| l.check(v).is_ok();
    let m = &sc.mission;
    prop_assert!(inside(m.duration_s, lim::DURATION_S) && inside(m.slot_s, lim::SLOT_S));
    prop_assert!(inside(m.altitude_m, lim::ALTITUDE_M));
    prop_assert!(inside(sc.origin.alt_amsl_m, lim::ALT_AMSL_M));
    prop_assert!(
        inside(sc.uav.v_max_mps, lim::V_MAX_MPS),
        "{}",
        sc.uav.v_max_mps
    );
    prop_assert!(inside(sc.uav.a_max_mps2, lim::A_MAX_MPS2));
    prop_assert!(inside(sc.uav.p_max_dbm, lim::P_MAX_DBM));
    prop_assert!(inside(sc.channel.noise_dbm, lim::NOISE_DBM));
    prop_assert!(inside(sc.channel.beta0_db, lim::BETA0_DB));
    prop_assert!(inside(sc.sensing.noise_dbm, lim::NOISE_DBM));
    prop_assert!(inside(
        sc.sensing.beampattern_tolerance,
        lim::BEAMPATTERN_TOLERANCE
    ));
    let names = std::iter::once(&m.name)
        .chain(sc.users.iter().map(|u| &u.name))
        .chain(sc.targets.iter().map(|t| &t.name));
    for n in names {
        prop_assert!(!n.chars().any(is_unprintable), "{n:?}");
    }
    for t in &sc.targets {
        prop_assert!(inside(t.rcs_m2, lim::RCS_M2) && inside(t.snr_min_db, lim::SNR_MIN_DB));
        prop_assert!(inside(t.hover_radius_m, lim::HOVER_RADIUS_M));
    }
    for u in &sc.users {
        prop_assert!(inside(u.min_rate_bps_hz, lim::MIN_RATE_BPS_HZ));
    }
    Ok(())
}

/// What validation promises about an accepted scenario.
fn check_invariants(sc: &Scenario) -> Result<(), TestCaseError> {
    let m = &sc.mission;
    prop_assert!(!m.name.trim().is_empty());
    check_limits(sc)?;
    for x in [m.duration_s, m.slot_s, m.altitude_m] {
        prop_assert!(x.is_finite() && x > 0.0, "mission value {x}");
    }
    let n = m.duration_s / m.slot_s;
    prop_assert!(
        (n - n.round()).abs() <= 1e-9 * n.max(1.0),
        "N = {n} is not an integer"
    );
    prop_assert!(
        sc.n_slots() >= 1 && sc.n_slots() <= 100_000,
        "N = {}",
        sc.n_slots()
    );
    prop_assert!((sc.n_slots() as f64 - n).abs() < 1e-6 * n.max(1.0));
    for p in [m.start, m.end] {
        prop_assert!(p.iter().all(|x| x.is_finite() && x.abs() <= 1e6), "{p:?}");
    }
    let o = &sc.origin;
    prop_assert!((-90.0..=90.0).contains(&o.lat_deg), "lat {}", o.lat_deg);
    prop_assert!((-180.0..=180.0).contains(&o.lon_deg), "lon {}", o.lon_deg);
    prop_assert!(o.alt_amsl_m.is_finite());
    let u = &sc.uav;
    for x in [u.v_max_mps, u.a_max_mps2, u.antenna_spacing_wavelengths] {
        prop_assert!(x.is_finite() && x > 0.0, "uav value {x}");
    }
    prop_assert!((1..=64).contains(&u.antennas), "M = {}", u.antennas);
    prop_assert!(sc.m() >= 1);
    prop_assert!(u.p_max_dbm.is_finite());
    let r = &u.rotor;
    for x in [
        r.blade_profile_power_w,
        r.induced_power_w,
        r.blade_angular_velocity_rps,
        r.rotor_radius_m,
        r.mean_induced_velocity_mps,
        r.air_density_kgpm3,
        r.rotor_solidity,
        r.rotor_disc_area_m2,
    ] {
        prop_assert!(x.is_finite() && x > 0.0, "rotor value {x}");
    }
    prop_assert!(r.fuselage_drag_ratio.is_finite() && r.fuselage_drag_ratio >= 0.0);
    prop_assert!(sc.channel.beta0_db.is_finite() && sc.channel.noise_dbm.is_finite());
    let s = &sc.sensing;
    prop_assert!(s.noise_dbm.is_finite() && s.desired_power_dbm.is_finite());
    prop_assert!(s.beampattern_tolerance.is_finite() && s.beampattern_tolerance > 0.0);
    prop_assert!(s.desired_power_dbm <= u.p_max_dbm);
    prop_assert!(sc.k() >= 1, "K = 0 accepted");
    let mut names = std::collections::HashSet::new();
    for us in &sc.users {
        prop_assert!(!us.name.trim().is_empty());
        prop_assert!(names.insert(us.name.clone()), "duplicate user {}", us.name);
        prop_assert!(us.position.iter().all(|x| x.is_finite() && x.abs() <= 1e6));
        prop_assert!(us.min_rate_bps_hz.is_finite() && us.min_rate_bps_hz >= 0.0);
    }
    let mut names = std::collections::HashSet::new();
    for t in &sc.targets {
        prop_assert!(!t.name.trim().is_empty());
        prop_assert!(names.insert(t.name.clone()), "duplicate target {}", t.name);
        prop_assert!(t.position.iter().all(|x| x.is_finite() && x.abs() <= 1e6));
        prop_assert!(t.rcs_m2.is_finite() && t.rcs_m2 > 0.0);
        prop_assert!(t.snr_min_db.is_finite());
        prop_assert!(t.max_sensing_slots >= 1);
        prop_assert!(t.hover_radius_m.is_finite() && t.hover_radius_m > 0.0);
    }
    prop_assert!(sc.solver.max_iterations >= 1);
    prop_assert!(sc.solver.tolerance.is_finite() && sc.solver.tolerance > 0.0);
    Ok(())
}

/// What every rejection must look like.
fn check_error(e: &ScenarioError, text: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!(e.file.as_path(), Path::new(FILE));
    prop_assert!(!e.message.trim().is_empty(), "empty message: {:?}", e);
    let shown = e.to_string();
    prop_assert!(shown.starts_with(FILE), "{}", shown);
    prop_assert!(shown.contains(e.message.trim()), "{}", shown);
    if let Some((line, col)) = e.line_col {
        let lines = text.split('\n').count();
        prop_assert!(line >= 1 && line <= lines, "line {} of {}", line, lines);
        prop_assert!(col >= 1, "column {}", col);
        prop_assert!(
            shown.starts_with(&format!("{FILE}:{line}:{col}: ")),
            "{}",
            shown
        );
    }
    if let Some(k) = &e.key {
        prop_assert!(!k.trim().is_empty(), "empty key: {:?}", e);
        prop_assert!(shown.contains(&format!("key `{k}`")), "{}", shown);
    }
    Ok(())
}

/// Runs the heuristic (and finish_plan) on a thread: `None` on a timeout,
/// `Some(Err(panic message))` when it panicked.
fn heuristic_outcome(sc: &Scenario) -> Option<Result<Result<bool, String>, String>> {
    let sc = sc.clone();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| match heuristic_decision(&sc, Via::Targets) {
            Ok(d) => {
                assert_eq!(d.positions.len(), sc.n_slots(), "one position per slot");
                match finish_plan(&sc, "heuristic", &d) {
                    Ok((_, ev)) => Ok(ev.feasible()),
                    Err(e) => Err(format!("finish_plan: {e}")),
                }
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                Ok(true)
            }
        });
        let _ = tx.send(r.map_err(|p| {
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panic".into())
        }));
    });
    rx.recv_timeout(HEURISTIC_DEADLINE).ok()
}

fn config(cases: u32, max_shrink_ms: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // Keep failures in the report, not in files beside the tests.
        failure_persistence: None,
        max_shrink_time: max_shrink_ms,
        ..ProptestConfig::default()
    }
}

#[test]
fn the_unmutated_file_is_accepted() {
    let sc = Scenario::from_toml_str(FIG3, Path::new(FILE)).expect("paper-fig3 is valid");
    check_invariants(&sc).unwrap();
    assert_eq!(apply(FIG3, &[]), FIG3);
    // The number scanner finds the values, not the digits inside key names.
    let nums: Vec<&str> = numbers("a_max_mps2 = 5.0\nstart = [50.0, -2.5e1]\nx = 1e-3 # 3 m\n")
        .into_iter()
        .map(|(s, e)| &"a_max_mps2 = 5.0\nstart = [50.0, -2.5e1]\nx = 1e-3 # 3 m\n"[s..e])
        .collect();
    assert_eq!(nums, ["5.0", "50.0", "-2.5e1", "1e-3", "3"]);
}

#[test]
fn heuristic_returns_promptly_when_the_best_cruise_speed_is_tiny() {
    // A 4 mm rotor radius: U_tip = 1.2 m/s, so the blade term 3V²/U_tip²
    // pushes the power-minimising speed v* close to 0. One of the fuzz
    // cases; the planner must still answer (Ok or Err) promptly.
    let text = FIG3.replacen("rotor_radius_m = 0.4", "rotor_radius_m = 0.004", 1);
    let sc = Scenario::from_toml_str(&text, Path::new(FILE)).expect("a valid scenario");
    match heuristic_outcome(&sc) {
        None => panic!("heuristic_decision did not return within {HEURISTIC_DEADLINE:?} (rotor_radius_m = 0.004)"),
        Some(Err(p)) => panic!("panicked: {p}"),
        Some(Ok(Err(e))) => panic!("{e}"),
        Some(Ok(Ok(feasible))) => assert!(feasible, "an Ok heuristic decision must be feasible"),
    }
}

proptest! {
    #![proptest_config(config(1500, 20_000))]

    #[test]
    fn parser_never_panics_and_accepts_only_valid_scenarios(muts in prop::collection::vec(mutation(), 1..5)) {
        let text = apply(FIG3, &muts);
        match Scenario::from_toml_str(&text, Path::new(FILE)) {
            Ok(sc) => {
                check_invariants(&sc)?;
                // An accepted scenario survives a round trip through TOML.
                let again = toml::to_string(&sc).map_err(|e| TestCaseError::fail(format!("serialize: {e}")))?;
                let back = Scenario::from_toml_str(&again, Path::new(FILE))
                    .map_err(|e| TestCaseError::fail(format!("re-read: {e}\n{again}")))?;
                prop_assert_eq!(back, sc);
            }
            Err(e) => check_error(&e, &text)?,
        }
    }
}

proptest! {
    #![proptest_config(config(256, 10_000))]

    #[test]
    fn heuristic_never_panics_on_accepted_scenarios(muts in prop::collection::vec(mild_mutation(), 1..4)) {
        let text = apply(FIG3, &muts);
        let parsed = Scenario::from_toml_str(&text, Path::new(FILE));
        prop_assume!(parsed.is_ok());
        let sc = parsed.unwrap();
        // Small missions only, so the cases stay within seconds in debug builds.
        prop_assume!(sc.n_slots() <= 200);
        let changed = changed_lines(&text);
        match heuristic_outcome(&sc) {
            None => prop_assert!(false, "heuristic_decision did not return within {:?}; changed lines {:?}", HEURISTIC_DEADLINE, changed),
            Some(Err(panic)) => prop_assert!(false, "heuristic_decision or finish_plan panicked: {}; changed lines {:?}", panic, changed),
            Some(Ok(Err(e))) => prop_assert!(false, "{}; changed lines {:?}", e, changed),
            Some(Ok(Ok(feasible))) => prop_assert!(feasible, "heuristic_decision returned Ok with an infeasible plan; changed lines {:?}", changed),
        }
    }
}
