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
