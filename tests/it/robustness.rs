//! Issue 18, driven through the built binary: outputs onto a FIFO, a
//! symbolic link and standard output (never a system device); values that
//! do not fit MAVLink's wire types; absurd scenario values; positions with
//! extra elements; cheap infeasibility proofs; capped inputs; control
//! characters in names.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::common::{fig3_path, fig3_plan, run, run_bin, run_within, temp_dir, Output};

fn fig3() -> String {
    std::fs::read_to_string(fig3_path()).expect("missions/paper-fig3.toml")
}

/// `text` with the first `from` replaced by `to`; `from` must occur.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "fixture text has no {from:?}");
    text.replacen(from, to, 1)
}

/// Writes `text` as `dir/name`.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write the file");
    p
}

/// `isac-planner check FILE` on `text` saved as `name` in `dir`.
fn check_text(dir: &Path, name: &str, text: &str) -> Output {
    let p = write(dir, name, text);
    run(["check".as_ref(), p.as_os_str()])
}

/// `isac-planner export PLAN --format wpl --autopilot ardupilot -o OUT`.
fn export_wpl(plan: &Path, out: &Path) -> Output {
    run([
        "export".as_ref(),
        plan.as_os_str(),
        "--format".as_ref(),
        "wpl".as_ref(),
        "--autopilot".as_ref(),
        "ardupilot".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ])
}

/// The entries of a directory, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
#[cfg(unix)]
fn export_writes_into_a_fifo_through_a_symlink_and_to_stdout() {
    use std::os::unix::fs::FileTypeExt;
    let dir = temp_dir();
    let plan = fig3_plan(dir.path());
    let regular = dir.path().join("regular.waypoints");
    let out = export_wpl(&plan, &regular);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let want = std::fs::read_to_string(&regular).unwrap();
    assert!(want.starts_with("QGC WPL 110\n"), "{want}");

    // A FIFO: its reader gets the whole file, and it stays a FIFO.
    let fifo = dir.path().join("pipe.waypoints");
    let st = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo");
    assert!(st.success());
    let (tx, rx) = mpsc::channel();
    {
        let fifo = fifo.clone();
        // Blocks until the writer opens the FIFO; a writer that replaced the
        // FIFO instead would leave it blocked (the recv below times out).
        std::thread::spawn(move || {
            let _ = tx.send(std::fs::read_to_string(&fifo));
        });
    }
    let out = export_wpl(&plan, &fifo);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let got = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("the FIFO's reader got nothing: the FIFO was replaced")
        .unwrap();
    assert_eq!(got, want);
    let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(ft.is_fifo(), "still a FIFO: {ft:?}");

    // A symlink into another directory: the target is replaced there, the
    // link stays a link, no temporary file is left in either directory.
    let real_dir = dir.path().join("real");
    std::fs::create_dir(&real_dir).unwrap();
    let target = write(&real_dir, "mission.waypoints", "old contents\n");
    let link_dir = dir.path().join("links");
    std::fs::create_dir(&link_dir).unwrap();
    let link = link_dir.join("mission.waypoints");
    std::os::unix::fs::symlink("../real/mission.waypoints", &link).unwrap();
    let out = export_wpl(&plan, &link);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), want);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(
        std::fs::read_link(&link).unwrap(),
        Path::new("../real/mission.waypoints")
    );
    assert_eq!(entries(&real_dir), ["mission.waypoints"]);
    assert_eq!(entries(&link_dir), ["mission.waypoints"]);

    // `-o -`: the file on stdout, the summary line on stderr.
    let out = export_wpl(&plan, Path::new("-"));
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.stdout, want);
    assert!(out.stderr.contains("wrote -"), "{}", out.stderr);
    assert!(!dir.path().join("-").exists());
}

#[test]
fn positions_with_extra_elements_are_refused_naming_the_key() {
    let dir = temp_dir();
    for (name, from, to, key) in [
        (
            "start3.toml",
            "start = [50.0, 250.0]",
            "start = [50, 250, 999]",
            "mission.start",
        ),
        (
            "junk.toml",
            "position = [150.0, 220.0]",
            "position = [150, 220, \"junk\", true]",
            "users[0].position",
        ),
        (
            "one.toml",
            "position = [150.0, 150.0]",
            "position = [150.0]",
            "targets[0].position",
        ),
    ] {
        let r = check_text(dir.path(), name, &edit(&fig3(), from, to));
        assert_eq!(r.code, 2, "{name}: {}", r.stderr);
        assert!(r.stderr.contains(&format!("key `{key}`")), "{}", r.stderr);
        assert!(
            r.stderr
                .contains("expected an array of exactly 2 numbers [east, north]"),
            "{}",
            r.stderr
        );
        assert!(r.stderr.contains("invalid length"), "{}", r.stderr);
    }
}

#[test]
fn absurd_values_are_bad_input_with_their_limit() {
    let dir = temp_dir();
    for (from, to, key, says) in [
        (
            "v_max_mps = 15.0",
            "v_max_mps = 1e100",
            "uav.v_max_mps",
            "is above 100 m/s",
        ),
        (
            "noise_dbm = -110.0",
            "noise_dbm = -1e308",
            "channel.noise_dbm",
            "must be >= -250",
        ),
        (
            "rcs_m2 = 1.0",
            "rcs_m2 = 1e308",
            "targets[0].rcs_m2",
            "is above 1000000 m²",
        ),
        (
            "beampattern_tolerance = 0.1",
            "beampattern_tolerance = 1e308",
            "sensing.beampattern_tolerance",
            "is above 1,",
        ),
        (
            "altitude_m = 40.0",
            "altitude_m = 1e308",
            "mission.altitude_m",
            "is above 10000 m",
        ),
    ] {
        let r = check_text(dir.path(), "absurd.toml", &edit(&fig3(), from, to));
        assert_eq!(r.code, 2, "{to}: {}", r.stderr);
        assert!(r.stderr.contains(&format!("key `{key}`")), "{}", r.stderr);
        assert!(r.stderr.contains(says), "{to}: {}", r.stderr);
        assert!(r.stderr.contains("Scenario limits") || !says.contains("above"));
    }
}

#[test]
fn heuristic_plans_with_a_tiny_beampattern_tolerance() {
    // With 1e-9 P2's interior point is coarser than the C3 ball: the scheme
    // keeps its maximum-ratio plan (feasible by construction) and says why,
    // instead of exit 1. With 1e-6 Clarabel ends AlmostSolved twice and the
    // third settings solve it, so P2's beams are used (the report says
    // either which beams it used or why not P2's).
    let dir = temp_dir();
    for tol in ["1e-9", "1e-6"] {
        let text = edit(
            &fig3(),
            "beampattern_tolerance = 0.1",
            &format!("beampattern_tolerance = {tol}"),
        );
        let sc = write(dir.path(), &format!("tol{tol}.toml"), &text);
        let out = dir.path().join(format!("out{tol}"));
        let (s, o) = (sc.display().to_string(), out.display().to_string());
        let r = run_bin(
            &["plan", &s, "--out", &o, "--scheme", "heuristic", "-q"],
            Duration::from_secs(300),
        );
        assert_eq!(r.code, 0, "tolerance {tol}: {}", r.stderr);
        let plan = out.join("plan.json");
        let text = std::fs::read_to_string(&plan).unwrap();
        let fell_back = text.contains("P2 on that trajectory gave no usable plan");
        let from_p2 = text.contains("beamformers and sensing schedule from P2 on that trajectory");
        assert!(
            fell_back || from_p2,
            "tolerance {tol}: the report says whose beams the plan has"
        );
        if tol == "1e-9" {
            assert!(
                fell_back,
                "tolerance 1e-9: the report says why not P2's beams"
            );
        }
        let p = plan.display().to_string();
        let r = run_bin(&["evaluate", &p, &s], Duration::from_secs(60));
        assert_eq!(r.code, 0, "tolerance {tol}: {}{}", r.stdout, r.stderr);
    }
}

#[test]
fn control_characters_in_names_are_refused_and_shown_escaped() {
    let dir = temp_dir();
    for (from, to, key, shown) in [
        (
            "name = \"paper-fig3\"",
            "name = \"fig\\u001b[31m3\"",
            "mission.name",
            "\\u{1b}",
        ),
        (
            "name = \"u1\"",
            "name = \"u\\u0000\"",
            "users[0].name",
            "\\0",
        ),
        (
            "name = \"t2\"",
            "name = \"t\\r\\n2\"",
            "targets[1].name",
            "\\r\\n",
        ),
    ] {
        let r = check_text(dir.path(), "ctrl.toml", &edit(&fig3(), from, to));
        assert_eq!(r.code, 2, "{to}: {}", r.stderr);
        assert!(r.stderr.contains(&format!("key `{key}`")), "{}", r.stderr);
        assert!(r.stderr.contains(shown), "{}", r.stderr);
        assert!(r.stderr.contains("control character"), "{}", r.stderr);
        assert!(
            !r.stderr.contains(['\u{1b}', '\0', '\r']),
            "printed raw: {:?}",
            r.stderr
        );
        assert!(r.stdout.is_empty());
    }
}

/// paper-fig3 with `extra` more targets on a grid (names x0, x1, …).
fn with_targets(extra: usize) -> String {
    let mut text = fig3();
    for i in 0..extra {
        text.push_str(&format!(
            "\n[[targets]]\nname = \"x{i}\"\nposition = [{}.0, {}.0]\nrcs_m2 = 1.0\n\
             snr_min_db = 0.0\nmax_sensing_slots = 5\nhover_radius_m = 5.0\n",
            100 + (i % 40) * 8,
            100 + (i / 40) * 8
        ));
    }
    text
}

#[test]
fn two_thousand_targets_in_55_slots_are_infeasible_at_once() {
    let dir = temp_dir();
    let p = write(dir.path(), "crowd.toml", &with_targets(1998));
    let s = p.display().to_string();
    let out = dir.path().join("out").display().to_string();
    let t0 = Instant::now();
    let r = run_bin(&["check", &s], Duration::from_secs(20));
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("E = 2000 targets") && r.stderr.contains("N = 55 slots"),
        "the proof is in the message: {}",
        r.stderr
    );
    for scheme in ["proposed", "heuristic", "best"] {
        let r = run_within(
            ["plan", &s, "--out", &out, "--scheme", scheme, "-q"],
            Duration::from_secs(20),
        )
        .unwrap_or_else(|| panic!("plan --scheme {scheme} ran over 20 s"));
        assert_eq!(r.code, 3, "{scheme}: {}", r.stderr);
        assert!(r.stderr.contains("E = 2000 targets"), "{}", r.stderr);
    }
    // Four runs, each parsing 2000 targets: seconds, not minutes.
    assert!(t0.elapsed() < Duration::from_secs(40), "{:?}", t0.elapsed());
    assert!(!dir.path().join("out/plan.json").exists());
}

#[test]
fn check_proves_the_sum_of_hover_slots_and_the_path_too_long() {
    let dir = temp_dir();
    // 30 targets at 10 dB need 2 slots each: 60 > 55.
    let text = with_targets(28).replace("snr_min_db = 0.0", "snr_min_db = 10.0");
    let r = check_text(dir.path(), "hover.toml", &text);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("need 60 sensing slots in all"),
        "{}",
        r.stderr
    );
    // The end 2 km away in 55 s at 15 m/s.
    let text = edit(&fig3(), "end = [450.0, 250.0]", "end = [2050.0, 250.0]");
    let r = check_text(dir.path(), "far.toml", &text);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("out of reach within T = 55 s"),
        "{}",
        r.stderr
    );
    // The bundled scenario passes.
    let r = run(["check".as_ref(), fig3_path().as_os_str()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// The plan at `plan` with `key` set to `value` (a JSON edit), as `dir/name`.
fn edited_plan(
    plan: &Path,
    dir: &Path,
    name: &str,
    edit: impl Fn(&mut serde_json::Value),
) -> PathBuf {
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plan).unwrap()).unwrap();
    edit(&mut doc);
    write(dir, name, &serde_json::to_string_pretty(&doc).unwrap())
}

#[test]
fn values_beyond_float32_are_refused_naming_the_key() {
    let dir = temp_dir();
    let plan = fig3_plan(dir.path());
    for alt in [1e308, 3.5e38] {
        let bad = edited_plan(&plan, dir.path(), "high.json", |d| {
            d["altitude_m"] = serde_json::json!(alt)
        });
        for format in ["plan", "wpl", "json"] {
            let out = dir.path().join(format!("never.{format}"));
            let r = run([
                "export".as_ref(),
                bad.as_os_str(),
                "--format".as_ref(),
                format.as_ref(),
                "--autopilot".as_ref(),
                "ardupilot".as_ref(),
                "-o".as_ref(),
                out.as_os_str(),
            ]);
            assert_eq!(r.code, 2, "{alt} {format}: {}", r.stderr);
            assert!(r.stderr.contains("key `altitude_m`"), "{}", r.stderr);
            assert!(!out.exists(), "nothing written");
        }
        // upload refuses it before any traffic (nobody listens on port 9).
        let r = run_bin(
            &[
                "upload",
                bad.to_str().unwrap(),
                "--autopilot",
                "px4",
                "--connect",
                "udpout:127.0.0.1:9",
                "--heartbeat-timeout",
                "30",
            ],
            Duration::from_secs(20),
        );
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert!(r.stderr.contains("altitude_m"), "{}", r.stderr);
    }
    // A mission file whose item carries z = 1e39 (inf as float32).
    let mission = dir.path().join("plan.mission.json");
    let bad = edited_plan(&mission, dir.path(), "inf.mission.json", |d| {
        d["items"][3]["z"] = serde_json::json!(1e39)
    });
    let out = dir.path().join("never.waypoints");
    let r = export_wpl(&bad, &out);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("item 3: z is inf"), "{}", r.stderr);
    assert!(!out.exists());
}

#[test]
#[cfg(target_os = "linux")]
fn endless_inputs_stop_at_their_cap() {
    // /dev/zero is only read from, never written.
    let dir = temp_dir();
    let plan = fig3_plan(dir.path());
    let t0 = Instant::now();
    let r = run_bin(&["check", "/dev/zero"], Duration::from_secs(20));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("larger than 16 MiB, the limit for a scenario"),
        "{}",
        r.stderr
    );
    let fig3_file = fig3_path().display().to_string();
    let r = run_bin(
        &["evaluate", "/dev/zero", &fig3_file],
        Duration::from_secs(30),
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("the limit for a plan"), "{}", r.stderr);
    let r = run_bin(
        &[
            "export",
            "/dev/zero",
            "--format",
            "wpl",
            "--autopilot",
            "px4",
            "-o",
            "-",
        ],
        Duration::from_secs(30),
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stdout.is_empty());
    let r = run_bin(
        &[
            "upload",
            plan.to_str().unwrap(),
            "--autopilot",
            "px4",
            "--connect",
            "udpout:127.0.0.1:9",
            "--signing-key",
            "/dev/zero",
        ],
        Duration::from_secs(20),
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("exactly 32 bytes, this one has more"),
        "{}",
        r.stderr
    );
    assert!(t0.elapsed() < Duration::from_secs(40), "{:?}", t0.elapsed());
    // A scenario file one byte over 16 MiB (valid TOML: comment lines).
    let mut text = fig3();
    let line = format!("#{}\n", "x".repeat(1023));
    while text.len() <= 16 * 1024 * 1024 {
        text.push_str(&line);
    }
    let r = check_text(dir.path(), "big.toml", &text);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("larger than 16 MiB"), "{}", r.stderr);
}
