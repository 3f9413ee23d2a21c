//! Helpers shared by the integration tests: run the built binary, find the
//! bundled scenario.

//!
//! Shared by the tests that run against the fake autopilot
//! (`sitl/fake_autopilot.py`): starting it on a free loopback port, reading its
//! stored mission, running the built binary with a time limit.
//!
//! Needs `sitl/.venv` (run `sitl/setup.sh`, which scripts/test.sh does); a
//! missing venv fails the tests, it never skips them.

#![allow(dead_code)] // each test crate uses a different part

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use isac_planner::mission::MissionItem;
use serde_json::Value;

pub const HOME_LAT: f64 = 49.573;
pub const HOME_LON: f64 = 11.027;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn python() -> PathBuf {
    let py = root().join("sitl/.venv/bin/python");
    let script = root().join("sitl/fake_autopilot.py");
    assert!(
        script.exists(),
        "{} is missing: the fake autopilot is part of the repository",
        script.display()
    );
    assert!(
        py.exists(),
        "{} is missing: run sitl/setup.sh to create the fake autopilot's virtualenv",
        py.display()
    );
    py
}

/// One fake autopilot process, killed on drop.
pub struct Fake {
    child: Child,
    pub port: u16,
    dir: tempfile::TempDir,
}

impl Fake {
    /// `--listen udpin:127.0.0.1:0` (we connect with `udpout`).
    pub fn start(args: &[&str]) -> Fake {
        Self::spawn("udpin:127.0.0.1:0", args)
    }

    /// `--listen udpout:127.0.0.1:PORT`: the fake sends to us, we bind `udpin`.
    pub fn start_sending_to(gcs_port: u16, args: &[&str]) -> Fake {
        Self::spawn(&format!("udpout:127.0.0.1:{gcs_port}"), args)
    }

    fn spawn(listen: &str, args: &[&str]) -> Fake {
        let py = python();
        let dir = tempfile::tempdir().unwrap();
        let store = dir.path().join("store.json");
        let log = dir.path().join("fake.log");
        let mut child = Command::new(py)
            .arg(root().join("sitl/fake_autopilot.py"))
            .args(["--listen", listen])
            .arg("--store")
            .arg(&store)
            .arg("--log")
            .arg(&log)
            .args(["--exit-after", "300"])
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start the fake autopilot");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(l) => l,
            Err(_) => {
                let _ = child.kill();
                panic!("the fake autopilot did not print READY within 30 s");
            }
        };
        let port = line
            .strip_prefix("READY ")
            .and_then(|p| p.trim().parse().ok())
            .unwrap_or_else(|| {
                let _ = child.kill();
                panic!("unexpected first line from the fake autopilot: {line:?}")
            });
        Fake { child, port, dir }
    }

    pub fn url(&self) -> String {
        format!("udpout:127.0.0.1:{}", self.port)
    }

    pub fn store(&self) -> Value {
        let text = std::fs::read_to_string(self.dir.path().join("store.json")).expect("store file");
        serde_json::from_str(&text).expect("store JSON")
    }

    pub fn stored_items(&self) -> Vec<MissionItem> {
        self.store()["items"]
            .as_array()
            .expect("items")
            .iter()
            .map(stored_item)
            .collect()
    }

    pub fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(self.dir.path().join("fake.log")).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(40)..].join("\n")
    }
}

impl Drop for Fake {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A key file outside any fake's directory (needed before the fake starts).
pub fn key_file(dir: &Path, key: &[u8; 32]) -> String {
    let p = dir.join("key.bin");
    std::fs::write(&p, key).unwrap();
    p.display().to_string()
}

pub fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn json_f32(v: &Value) -> f32 {
    if v.is_null() {
        f32::NAN
    } else {
        v.as_f64().expect("number") as f32
    }
}

/// One item of the fake's store JSON.
pub fn stored_item(v: &Value) -> MissionItem {
    let u = |k: &str| v[k].as_u64().unwrap_or_else(|| panic!("{k} in {v}"));
    let i = |k: &str| v[k].as_i64().unwrap_or_else(|| panic!("{k} in {v}"));
    MissionItem {
        seq: u("seq") as u16,
        frame: u("frame") as u8,
        command: u("command") as u16,
        current: u("current") as u8,
        autocontinue: u("autocontinue") as u8,
        param1: json_f32(&v["param1"]),
        param2: json_f32(&v["param2"]),
        param3: json_f32(&v["param3"]),
        param4: json_f32(&v["param4"]),
        x: i("x") as i32,
        y: i("y") as i32,
        z: json_f32(&v["z"]),
        mission_type: u("mission_type") as u8,
    }
}

/// What a run of the binary produced.
#[derive(Debug)]
pub struct Output {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
}

/// Runs the built `isac-planner` with `args`; kills it (and fails) after `limit`.
pub fn run_bin(args: &[&str], limit: Duration) -> Output {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_isac-planner"))
        .args(args)
        .env("NO_COLOR", "1")
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run isac-planner");
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait") {
            break st;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "isac-planner {args:?} did not finish within {limit:?}\nstderr:\n{}",
                t_err.join().unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        code: status.code().unwrap_or(-1),
        stdout: t_out.join().unwrap_or_default(),
        stderr: t_err.join().unwrap_or_default(),
        elapsed: t0.elapsed(),
    }
}

/// The heuristic plan of paper-fig3 in `dir/plan.json` with its mission files
/// (`--export dir`, ArduPilot flavour: `dir/plan.mission.json`).
pub fn fig3_plan(dir: &Path) -> PathBuf {
    fig3_plan_scheme(dir, "heuristic")
}

/// paper-fig3 planned with `scheme` into `dir` (plan.json and the --export
/// files); returns the plan's path.
pub fn fig3_plan_scheme(dir: &Path, scheme: &str) -> PathBuf {
    let d = dir.display().to_string();
    let scenario = root().join("missions/paper-fig3.toml");
    let o = run_bin(
        &[
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            &d,
            "--scheme",
            scheme,
            "--export",
            &d,
            "-q",
        ],
        Duration::from_secs(120),
    );
    assert_eq!(o.code, 0, "plan failed: {}", o.stderr);
    dir.join("plan.json")
}

/// The items of an `isac-mission/1` file.
pub fn mission_items(path: &Path) -> Vec<MissionItem> {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(stored_item)
        .collect()
}

pub const BIN: &str = env!("CARGO_BIN_EXE_isac-planner");

/// `missions/paper-fig3.toml`.
pub fn fig3_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml")
}

/// What one run of the binary did.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `isac-planner ARGS` (without RUST_LOG, so the default log levels apply).
pub fn run<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = Command::new(BIN)
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .expect("run isac-planner");
    Run {
        code: out.status.code().expect("exit code"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}
