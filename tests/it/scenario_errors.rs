//! Bad scenario files, derived from `missions/paper-fig3.toml` one defect at a
//! time, driven through the built binary: each must exit 2 (bad input) or 3
//! (infeasible scenario) with a message on stderr that names the file and
//! what is wrong (shared/spec/scenario-format.md, shared/spec/cli.md).

use std::path::{Path, PathBuf};
use std::time::Duration;

use isac_planner::scenario::Scenario;

use crate::common::{fig3_path, run, run_within, temp_dir, Output};

fn fig3() -> String {
    std::fs::read_to_string(fig3_path()).expect("missions/paper-fig3.toml")
}

/// `text` with the first `from` replaced by `to`; `from` must occur.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "fixture text has no {from:?}");
    text.replacen(from, to, 1)
}

/// 1-based number of the first line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no line contains {needle:?}"))
        + 1
}

/// The fig3 text without any `[[users]]` table.
fn without_users(text: &str) -> String {
    let mut out = String::new();
    let mut skipping = false;
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('[') {
            skipping = t.starts_with("[[users]]");
        }
        if !skipping {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(!out.contains("[[users]]") && out.contains("[[targets]]"));
    out
}

/// Writes `text` as `name` in a fresh temporary directory.
fn write(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = temp_dir();
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("write scenario");
    (dir, path)
}

/// `isac-planner check` on `text` saved as `name`.
fn check(name: &str, text: &str) -> Output {
    let (_dir, path) = write(name, text);
    run(["check".as_ref(), path.as_os_str()])
}

/// `isac-planner plan --scheme heuristic` on `text` saved as `name`.
fn plan(name: &str, text: &str) -> Output {
    let (dir, path) = write(name, text);
    let out = dir.path().join("out");
    run([
        "plan".as_ref(),
        path.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
    ])
}

/// Exit code 2, nothing on stdout, and an `error: NAME...` line on stderr
/// that contains every one of `needles`.
fn assert_bad_input(r: &Output, name: &str, needles: &[&str]) {
    assert_eq!(r.code, 2, "exit code for {name}; stderr:\n{}", r.stderr);
    assert!(
        r.stdout.is_empty(),
        "nothing on stdout for {name}, got:\n{}",
        r.stdout
    );
    let first = r.stderr.lines().next().unwrap_or("");
    assert!(
        first.starts_with("error: "),
        "stderr starts with `error: `, got:\n{}",
        r.stderr
    );
    assert!(
        first.contains(name),
        "the message names the file {name}:\n{}",
        r.stderr
    );
    for n in needles {
        assert!(
            r.stderr.contains(n),
            "the message for {name} contains {n:?}:\n{}",
            r.stderr
        );
    }
}

#[test]
fn toml_syntax_error_names_file_line_and_column() {
    let text = edit(&fig3(), "duration_s = 55.0", "duration_s = = 55.0");
    let line = line_of(&text, "duration_s = = 55.0");
    // The second `=` is at column 14 of `duration_s = = 55.0`.
    let r = check("syntax-error.toml", &text);
    assert_bad_input(
        &r,
        "syntax-error.toml",
        &[&format!("syntax-error.toml:{line}:14")],
    );

    // An unterminated table header on the last line.
    let text = format!("{}[solver\n", fig3());
    let line = text.lines().count();
    let r = check("open-header.toml", &text);
    assert_bad_input(
        &r,
        "open-header.toml",
        &[&format!("open-header.toml:{line}:")],
    );

    // A file cut off right after `slot_s =`: toml itself gives no message
    // for this, ours must still say what is wrong.
    let text = fig3();
    let cut = text.find("slot_s = ").unwrap() + "slot_s = ".len();
    let text = &text[..cut];
    let line = line_of(text, "slot_s = ");
    let r = check("cut.toml", text);
    assert_bad_input(
        &r,
        "cut.toml",
        &[
            &format!("cut.toml:{line}:10: key `mission.slot_s`: "),
            "the file ends where a value should be",
        ],
    );
}

#[test]
fn unknown_key_is_named() {
    let text = edit(&fig3(), "v_max_mps = 15.0", "v_maxx_mps = 15.0");
    let line = line_of(&text, "v_maxx_mps");
    let r = check("typo.toml", &text);
    assert_bad_input(
        &r,
        "typo.toml",
        &[
            "v_maxx_mps",
            "unknown field",
            &format!("typo.toml:{line}:1"),
        ],
    );

    // An unknown table is as much an error as an unknown key.
    let text = edit(&fig3(), "[solver]", "[solverr]");
    let r = check("typo-table.toml", &text);
    assert_bad_input(&r, "typo-table.toml", &["solverr", "unknown field"]);

    // ... and so is an unknown key inside an array-of-tables entry.
    let text = edit(&fig3(), "rcs_m2 = 1.0", "rcs_m2 = 1.0\nrcs_dbsm = 0.0");
    let r = check("typo-target.toml", &text);
    assert_bad_input(&r, "typo-target.toml", &["rcs_dbsm", "unknown field"]);
}

#[test]
fn wrong_type_names_line_column_and_key() {
    let text = edit(&fig3(), "v_max_mps = 15.0", "v_max_mps = \"fast\"");
    let line = line_of(&text, "v_max_mps = \"fast\"");
    let r = check("wrong-type.toml", &text);
    // `v_max_mps = "fast"`: the value starts at column 13.
    assert_bad_input(
        &r,
        "wrong-type.toml",
        &[
            &format!("wrong-type.toml:{line}:13"),
            "uav.v_max_mps",
            "invalid type",
            "string",
        ],
    );

    // A number for a string, inside the second [[users]] entry.
    let text = edit(&fig3(), "name = \"u2\"", "name = 2");
    let r = check("wrong-type-name.toml", &text);
    assert_bad_input(
        &r,
        "wrong-type-name.toml",
        &["users[1].name", "invalid type"],
    );

    // A scalar where the position pair belongs.
    let text = edit(&fig3(), "position = [350.0, 150.0]", "position = 350.0");
    let r = check("wrong-type-position.toml", &text);
    assert_bad_input(
        &r,
        "wrong-type-position.toml",
        &["targets[1].position", "invalid type"],
    );
}

#[test]
fn negative_values_name_the_dotted_key() {
    let r = check(
        "neg-vmax.toml",
        &edit(&fig3(), "v_max_mps = 15.0", "v_max_mps = -15.0"),
    );
    assert_bad_input(
        &r,
        "neg-vmax.toml",
        &["key `uav.v_max_mps`", "-15 must be > 0"],
    );

    let r = check(
        "neg-rotor.toml",
        &edit(&fig3(), "rotor_radius_m = 0.4", "rotor_radius_m = -0.4"),
    );
    assert_bad_input(
        &r,
        "neg-rotor.toml",
        &["key `uav.rotor.rotor_radius_m`", "-0.4 must be > 0"],
    );

    // The second target's RCS: the index in the key is 0-based.
    let text = fig3();
    let at = text.rfind("rcs_m2 = 1.0").expect("second rcs");
    let text = format!(
        "{}rcs_m2 = -1.0{}",
        &text[..at],
        &text[at + "rcs_m2 = 1.0".len()..]
    );
    let r = check("neg-rcs.toml", &text);
    assert_bad_input(
        &r,
        "neg-rcs.toml",
        &["key `targets[1].rcs_m2`", "-1 must be > 0"],
    );

    let r = check(
        "neg-rate.toml",
        &edit(&fig3(), "min_rate_bps_hz = 1.0", "min_rate_bps_hz = -0.5"),
    );
    assert_bad_input(
        &r,
        "neg-rate.toml",
        &["key `users[0].min_rate_bps_hz`", "-0.5 must be >= 0"],
    );

    let r = check(
        "zero-alt.toml",
        &edit(&fig3(), "altitude_m = 40.0", "altitude_m = 0.0"),
    );
    assert_bad_input(
        &r,
        "zero-alt.toml",
        &["key `mission.altitude_m`", "must be > 0"],
    );

    let r = check(
        "zero-radius.toml",
        &edit(&fig3(), "hover_radius_m = 5.0", "hover_radius_m = 0"),
    );
    // `0` is an integer; TOML integers are accepted for floats.
    assert_bad_input(
        &r,
        "zero-radius.toml",
        &["key `targets[0].hover_radius_m`", "must be > 0"],
    );
}

#[test]
fn slot_count_must_be_a_whole_number() {
    let r = check(
        "n-frac.toml",
        &edit(&fig3(), "slot_s = 1.0", "slot_s = 0.7"),
    );
    assert_bad_input(
        &r,
        "n-frac.toml",
        &["key `mission.slot_s`", "55 / 0.7", "whole number of slots"],
    );

    let r = check(
        "n-frac2.toml",
        &edit(&fig3(), "duration_s = 55.0", "duration_s = 55.5"),
    );
    assert_bad_input(
        &r,
        "n-frac2.toml",
        &["key `mission.slot_s`", "55.5 / 1", "whole number of slots"],
    );

    // T < δt: N would be 0.
    let r = check(
        "n-zero.toml",
        &edit(&fig3(), "slot_s = 1.0", "slot_s = 100.0"),
    );
    assert_bad_input(&r, "n-zero.toml", &["key `mission.slot_s`", "N >= 1"]);

    // More than 100000 slots.
    let r = check(
        "n-huge.toml",
        &edit(&fig3(), "slot_s = 1.0", "slot_s = 0.0001"),
    );
    assert_bad_input(
        &r,
        "n-huge.toml",
        &["key `mission.slot_s`", "more than 100000"],
    );

    // A whole number of slots that is not a whole number of seconds is fine.
    let r = check("n-ok.toml", &edit(&fig3(), "slot_s = 1.0", "slot_s = 0.5"));
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("N = 110 slots"), "{}", r.stdout);
}

#[test]
fn antenna_count_must_be_a_positive_integer() {
    let r = check("m0.toml", &edit(&fig3(), "antennas = 6", "antennas = 0"));
    assert_bad_input(
        &r,
        "m0.toml",
        &["key `uav.antennas`", "0 must be between 1 and 64"],
    );

    let r = check(
        "m-neg.toml",
        &edit(&fig3(), "antennas = 6", "antennas = -6"),
    );
    assert_bad_input(
        &r,
        "m-neg.toml",
        &["key `uav.antennas`", "-6 must be between 1 and 64"],
    );

    let text = edit(&fig3(), "antennas = 6", "antennas = 2.5");
    let line = line_of(&text, "antennas = 2.5");
    let r = check("m-frac.toml", &text);
    assert_bad_input(
        &r,
        "m-frac.toml",
        &[
            &format!("m-frac.toml:{line}:12"),
            "uav.antennas",
            "2.5",
            "expected i64",
        ],
    );
}

#[test]
fn scenario_without_users_is_rejected() {
    // No [[users]] table at all.
    let r = check("k0.toml", &without_users(&fig3()));
    assert_bad_input(&r, "k0.toml", &["missing field `users`"]);

    // An explicit empty list (top-level keys come before the first table).
    let text = format!("users = []\n{}", without_users(&fig3()));
    let r = check("k0-empty.toml", &text);
    assert_bad_input(&r, "k0-empty.toml", &["key `users`", "K >= 1"]);
}

#[test]
fn max_sensing_slots_must_be_at_least_one() {
    let r = check(
        "ns0.toml",
        &edit(&fig3(), "max_sensing_slots = 5", "max_sensing_slots = 0"),
    );
    assert_bad_input(
        &r,
        "ns0.toml",
        &["key `targets[0].max_sensing_slots`", "0 must be >= 1"],
    );

    let r = check(
        "ns-frac.toml",
        &edit(&fig3(), "max_sensing_slots = 5", "max_sensing_slots = 2.5"),
    );
    assert_bad_input(
        &r,
        "ns-frac.toml",
        &["targets[0].max_sensing_slots", "expected i64"],
    );
}

#[test]
fn non_finite_positions_are_rejected() {
    for (name, value) in [
        ("pos-nan.toml", "nan"),
        ("pos-inf.toml", "inf"),
        ("pos-ninf.toml", "-inf"),
    ] {
        let text = edit(
            &fig3(),
            "position = [150.0, 220.0]",
            &format!("position = [{value}, 220.0]"),
        );
        let r = check(name, &text);
        assert_bad_input(
            &r,
            name,
            &["key `users[0].position`", "is not a finite position"],
        );
    }
    let r = check(
        "start-nan.toml",
        &edit(&fig3(), "start = [50.0, 250.0]", "start = [50.0, nan]"),
    );
    assert_bad_input(
        &r,
        "start-nan.toml",
        &["key `mission.start`", "NaN", "is not a finite position"],
    );

    // Finite but absurdly far (more than 1000 km from the origin).
    let r = check(
        "target-far.toml",
        &edit(
            &fig3(),
            "position = [150.0, 150.0]",
            "position = [2e6, 150.0]",
        ),
    );
    assert_bad_input(
        &r,
        "target-far.toml",
        &["key `targets[0].position`", "within 1000 km"],
    );

    // A non-finite number anywhere else.
    let r = check(
        "beta-nan.toml",
        &edit(&fig3(), "beta0_db = -30.0", "beta0_db = nan"),
    );
    assert_bad_input(
        &r,
        "beta-nan.toml",
        &["key `channel.beta0_db`", "NaN is not a finite number"],
    );
    let r = check(
        "pmax-inf.toml",
        &edit(&fig3(), "p_max_dbm = 40.0", "p_max_dbm = inf"),
    );
    assert_bad_input(
        &r,
        "pmax-inf.toml",
        &["key `uav.p_max_dbm`", "inf is not a finite number"],
    );
}

#[test]
fn missing_required_keys_are_named() {
    let text = edit(&fig3(), "altitude_m = 40.0\n", "");
    let line = line_of(&text, "[mission]");
    let r = check("no-alt.toml", &text);
    assert_bad_input(
        &r,
        "no-alt.toml",
        &[
            "missing field `altitude_m`",
            &format!("no-alt.toml:{line}:"),
        ],
    );

    let r = check(
        "no-rotor-key.toml",
        &edit(&fig3(), "rotor_solidity = 0.05\n", ""),
    );
    assert_bad_input(&r, "no-rotor-key.toml", &["missing field `rotor_solidity`"]);

    let r = check(
        "no-uav.toml",
        &edit(&fig3(), "[uav]\n", "[uav_removed_header_is_unknown]\n"),
    );
    assert_bad_input(&r, "no-uav.toml", &["uav_removed_header_is_unknown"]);

    let r = check(
        "no-rate.toml",
        &edit(&fig3(), "min_rate_bps_hz = 1.0\n", ""),
    );
    assert_bad_input(&r, "no-rate.toml", &["missing field `min_rate_bps_hz`"]);
}

#[test]
fn duplicate_names_are_rejected() {
    let r = check(
        "dup-user.toml",
        &edit(&fig3(), "name = \"u2\"", "name = \"u1\""),
    );
    assert_bad_input(
        &r,
        "dup-user.toml",
        &["key `users[1].name`", "duplicate name \"u1\""],
    );

    let r = check(
        "dup-target.toml",
        &edit(&fig3(), "name = \"t2\"", "name = \"t1\""),
    );
    assert_bad_input(
        &r,
        "dup-target.toml",
        &["key `targets[1].name`", "duplicate name \"t1\""],
    );

    let r = check(
        "empty-user.toml",
        &edit(&fig3(), "name = \"u2\"", "name = \"  \""),
    );
    assert_bad_input(
        &r,
        "empty-user.toml",
        &["key `users[1].name`", "must not be empty"],
    );

    let r = check(
        "empty-mission.toml",
        &edit(&fig3(), "name = \"paper-fig3\"", "name = \"\""),
    );
    assert_bad_input(
        &r,
        "empty-mission.toml",
        &["key `mission.name`", "must not be empty"],
    );
}

#[test]
fn geodetic_origin_must_be_on_earth() {
    let r = check(
        "lat.toml",
        &edit(&fig3(), "lat_deg = 49.5730", "lat_deg = 95.0"),
    );
    assert_bad_input(
        &r,
        "lat.toml",
        &["key `origin.lat_deg`", "95 is not a latitude in [-90, 90]"],
    );

    let r = check(
        "lat-neg.toml",
        &edit(&fig3(), "lat_deg = 49.5730", "lat_deg = -90.5"),
    );
    assert_bad_input(
        &r,
        "lat-neg.toml",
        &["key `origin.lat_deg`", "-90.5 is not a latitude"],
    );

    let r = check(
        "lon.toml",
        &edit(&fig3(), "lon_deg = 11.0270", "lon_deg = 180.5"),
    );
    assert_bad_input(
        &r,
        "lon.toml",
        &["key `origin.lon_deg`", "180.5 is not a longitude"],
    );

    // The poles themselves are fine.
    let r = check(
        "pole.toml",
        &edit(&fig3(), "lat_deg = 49.5730", "lat_deg = -90.0"),
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
}

#[test]
fn desired_beam_above_p_max_is_rejected() {
    let r = check(
        "pd.toml",
        &edit(
            &fig3(),
            "desired_power_dbm = 30.0",
            "desired_power_dbm = 41.0",
        ),
    );
    assert_bad_input(
        &r,
        "pd.toml",
        &[
            "key `sensing.desired_power_dbm`",
            "41 dBm exceeds uav.p_max_dbm = 40 dBm",
        ],
    );
}

#[test]
fn unreadable_file_is_bad_input() {
    let dir = temp_dir();
    let missing = dir.path().join("no-such-scenario.toml");
    let r = run(["check".as_ref(), missing.as_os_str()]);
    assert_bad_input(&r, "no-such-scenario.toml", &["cannot read the file"]);

    // A directory is not a scenario either.
    let r = run(["check".as_ref(), dir.path().as_os_str()]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.starts_with("error: "), "{}", r.stderr);
}

#[test]
fn error_message_is_printed_once() {
    // One defect, one message: stderr must not repeat the same text as a
    // "caused by:" line.
    let r = check(
        "typo-once.toml",
        &edit(&fig3(), "v_max_mps = 15.0", "v_maxx_mps = 15.0"),
    );
    assert_eq!(r.code, 2);
    let n = r.stderr.matches("unknown field `v_maxx_mps`").count();
    assert_eq!(
        n, 1,
        "the message appears {n} times on stderr:\n{}",
        r.stderr
    );
}

#[test]
fn target_out_of_reach_is_infeasible_and_named() {
    // t2 800 m south of the route: 55 s at 15 m/s cannot get there and back.
    let text = edit(
        &fig3(),
        "position = [350.0, 150.0]",
        "position = [350.0, -800.0]",
    );
    let r = plan("far-target.toml", &text);
    assert_eq!(r.code, 3, "exit code; stderr:\n{}", r.stderr);
    assert!(
        r.stderr.starts_with("error: infeasible scenario: "),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains("target t2"),
        "names the target: {}",
        r.stderr
    );
    assert!(
        r.stderr.contains("out of reach within T = 55 s"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("v_max = 15 m/s"), "{}", r.stderr);
    assert!(
        !r.stderr.contains("target t1"),
        "only t2 is out of reach: {}",
        r.stderr
    );

    // `check` runs the same cheap proof (issue 18): exit 3 with it.
    let r = check("far-target.toml", &text);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("target t2") && r.stderr.contains("out of reach"),
        "{}",
        r.stderr
    );
}

#[test]
fn end_out_of_reach_is_infeasible() {
    // No target in the way; the end is 2 km from the start.
    let text = edit(&fig3(), "end = [450.0, 250.0]", "end = [2050.0, 250.0]");
    let r = plan("far-end.toml", &text);
    assert_eq!(r.code, 3, "exit code; stderr:\n{}", r.stderr);
    assert!(r.stderr.contains("infeasible scenario"), "{}", r.stderr);
    assert!(r.stderr.contains("out of reach"), "{}", r.stderr);
}

#[test]
fn unreachable_snr_threshold_is_infeasible_and_named() {
    // t1 needs 30 dB: one nadir slot gives about 7.1 dB at c = 1.1, so it
    // needs ~195 slots, far more than max_sensing_slots = 5.
    let text = edit(&fig3(), "snr_min_db = 0.0", "snr_min_db = 30.0");
    let r = plan("snr.toml", &text);
    assert_eq!(r.code, 3, "exit code; stderr:\n{}", r.stderr);
    assert!(
        r.stderr.starts_with("error: infeasible scenario: "),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains("target t1"),
        "names the target: {}",
        r.stderr
    );
    assert!(r.stderr.contains("30 dB"), "{}", r.stderr);
    assert!(r.stderr.contains("max_sensing_slots = 5"), "{}", r.stderr);
    assert!(!r.stderr.contains("target t2"), "{}", r.stderr);
}

#[test]
fn unreachable_rate_is_infeasible_and_named() {
    // 40 bps/Hz needs an SINR of 2^40 on average: impossible within 10 W.
    let text = edit(&fig3(), "min_rate_bps_hz = 1.0", "min_rate_bps_hz = 40.0");
    let r = plan("rate.toml", &text);
    assert_eq!(r.code, 3, "exit code; stderr:\n{}", r.stderr);
    assert!(r.stderr.contains("infeasible scenario"), "{}", r.stderr);
    assert!(r.stderr.contains("user u1"), "names the user: {}", r.stderr);
    assert!(r.stderr.contains("40 bps/Hz"), "{}", r.stderr);
}

#[test]
fn very_slow_uav_is_infeasible_promptly() {
    // v_max = 1 mm/s: t1 (141 m from the start) is hopelessly out of reach
    // in 55 s. The planner must say so (exit 3, naming t1) and not grind
    // through a 100000-slot search first.
    let text = edit(&fig3(), "v_max_mps = 15.0", "v_max_mps = 0.001");
    let (dir, path) = write("slow.toml", &text);
    let out = dir.path().join("out");
    let args: [&std::ffi::OsStr; 6] = [
        "plan".as_ref(),
        path.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--scheme".as_ref(),
        "heuristic".as_ref(),
    ];
    let r = run_within(args, Duration::from_secs(10))
        .expect("`plan --scheme heuristic` with v_max = 0.001 m/s did not finish within 10 s");
    assert_eq!(r.code, 3, "exit code; stderr:\n{}", r.stderr);
    assert!(r.stderr.contains("target t1"), "{}", r.stderr);
}

#[test]
fn good_file_check_prints_the_summary() {
    let r = run(["check".as_ref(), fig3_path().as_os_str()]);
    assert_eq!(r.code, 0, "stderr:\n{}", r.stderr);
    assert!(r.stderr.is_empty(), "nothing on stderr, got:\n{}", r.stderr);
    let s = r.stdout.trim();
    assert_eq!(s.lines().count(), 1, "one paragraph: {s}");
    for needle in [
        "paper-fig3.toml",
        "mission \"paper-fig3\"",
        "T = 55 s in N = 55 slots of 1 s",
        "H = 40 m",
        "from [50.0, 250.0] to [450.0, 250.0]",
        "M = 6 antennas",
        "P_max = 40 dBm",
        "v_max = 15 m/s",
        "a_max = 5 m/s²",
        "K = 2 user(s) (u1 ≥ 1 bps/Hz, u2 ≥ 1 bps/Hz)",
        "E = 2 target(s) (t1 ≥ 0 dB in ≤ 5 slots, t2 ≥ 0 dB in ≤ 5 slots)",
        "origin 49.573000 N 11.027000 E, 280 m AMSL",
    ] {
        assert!(s.contains(needle), "summary contains {needle:?}: {s}");
    }
}

#[test]
fn optional_keys_take_their_defaults() {
    let mut text = fig3();
    for line in [
        "start_at_rest = true\n",
        "end_at_rest = true\n",
        "alt_amsl_m = 280.0\n",
        "antenna_spacing_wavelengths = 0.5\n",
        "[solver]\n",
        "max_iterations = 30\n",
        "tolerance = 1e-3\n",
    ] {
        text = edit(&text, line, "");
    }
    let (_dir, path) = write("defaults.toml", &text);
    let sc = Scenario::from_path(&path).expect("defaults are filled in");
    let full = Scenario::from_path(&fig3_path()).unwrap();
    assert!(sc.mission.start_at_rest && sc.mission.end_at_rest);
    assert_eq!(sc.origin.alt_amsl_m, 0.0);
    assert_eq!(sc.uav.antenna_spacing_wavelengths, 0.5);
    assert_eq!(sc.solver.max_iterations, 30);
    assert_eq!(sc.solver.tolerance, 1e-3);
    assert_eq!(sc.users, full.users);
    assert_eq!(sc.targets, full.targets);

    // No targets at all (E = 0) is a valid scenario.
    let mut text = fig3();
    let at = text.find("[[targets]]").unwrap();
    let solver = text.find("[solver]").unwrap();
    text.replace_range(at..solver, "");
    let r = check("no-targets.toml", &text);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("E = 0 target(s)"), "{}", r.stdout);
}

#[test]
fn scenario_error_fields() {
    let file = Path::new("x/fig3-variant.toml");
    // Validation errors: the dotted key, no line.
    let text = edit(&fig3(), "a_max_mps2 = 5.0", "a_max_mps2 = 0.0");
    let e = Scenario::from_toml_str(&text, file).unwrap_err();
    assert_eq!(e.file, file);
    assert_eq!(e.key.as_deref(), Some("uav.a_max_mps2"));
    assert_eq!(e.line_col, None);
    assert_eq!(
        e.to_string(),
        "x/fig3-variant.toml: key `uav.a_max_mps2`: 0 must be > 0"
    );

    // Type errors: the line, the column and the key of the value.
    let text = edit(&fig3(), "rcs_m2 = 1.0", "rcs_m2 = true");
    let line = line_of(&text, "rcs_m2 = true");
    let e = Scenario::from_toml_str(&text, file).unwrap_err();
    assert_eq!(e.line_col, Some((line, 10)));
    assert_eq!(e.key.as_deref(), Some("targets[0].rcs_m2"));
    assert!(
        e.message.contains("invalid type: boolean `true`"),
        "{}",
        e.message
    );
    assert!(
        e.to_string().starts_with(&format!(
            "x/fig3-variant.toml:{line}:10: key `targets[0].rcs_m2`: "
        )),
        "{e}"
    );

    // A dotted key inside a table.
    // ([uav.rotor] written as `rotor.x = ...` keys of [uav]).
    let mut text = String::new();
    let mut in_rotor = false;
    for line in fig3().lines() {
        if line.starts_with('[') {
            in_rotor = line.starts_with("[uav.rotor]");
            if in_rotor {
                continue;
            }
        }
        if in_rotor && line.contains('=') {
            text.push_str("rotor.");
        }
        text.push_str(line);
        text.push('\n');
    }
    assert!(
        Scenario::from_toml_str(&text, file).is_ok(),
        "dotted rotor keys are valid TOML"
    );
    let text = edit(
        &text,
        "rotor.blade_profile_power_w = 80.0",
        "rotor.blade_profile_power_w = \"x\"",
    );
    let e = Scenario::from_toml_str(&text, file).unwrap_err();
    assert_eq!(
        e.key.as_deref(),
        Some("uav.rotor.blade_profile_power_w"),
        "{e}"
    );
}
