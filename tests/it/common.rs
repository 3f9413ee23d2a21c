//! The one helper module of the integration tests (`tests/it/`): the built
//! binary and how to run it, the bundled scenarios, temporary directories,
//! the `sitl/.venv` Python, and the fake autopilot
//! (`sitl/fake_autopilot.py`) started on a free loopback port, with its
//! stored mission read back.
//!
//! The fake-autopilot and pymavlink helpers need `sitl/.venv` (run
//! `sitl/setup.sh`, which scripts/test.sh does); a missing venv fails the
//! tests, it never skips them.
//!
//! `benches/upload.rs` includes this file as well (`#[path]`), so it uses
//! only the library, std, tempfile and serde_json.

use std::ffi::{OsStr, OsString};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use isac_planner::mission::MissionItem;
use serde_json::Value;

/// The fake autopilot's default home, WGS84 degrees.
pub const HOME_LAT: f64 = 49.573;
/// The fake autopilot's default home, WGS84 degrees.
pub const HOME_LON: f64 = 11.027;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Python of `sitl/.venv` (made by `sitl/setup.sh`, with pymavlink).
/// Never skipped: the test fails when the venv is missing.
pub fn venv_python() -> PathBuf {
    let py = root().join("sitl/.venv/bin/python");
    assert!(
        py.exists(),
        "{} is missing: run sitl/setup.sh (scripts/test.sh does) to create the \
         virtualenv with pymavlink and the fake autopilot's packages",
        py.display()
    );
    py
}

/// The venv Python, checked to have the fake autopilot beside it.
pub fn python() -> PathBuf {
    let script = root().join("sitl/fake_autopilot.py");
    assert!(
        script.exists(),
        "{} is missing: the fake autopilot is part of the repository",
        script.display()
    );
    venv_python()
}

/// One fake autopilot process, killed on drop.
pub struct Fake {
    child: Child,
    /// The UDP port it listens on.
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
        let dir = temp_dir();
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

    /// The URL our side connects with.
    pub fn url(&self) -> String {
        format!("udpout:127.0.0.1:{}", self.port)
    }

    /// Its `--store` JSON.
    pub fn store(&self) -> Value {
        let text = std::fs::read_to_string(self.dir.path().join("store.json")).expect("store file");
        serde_json::from_str(&text).expect("store JSON")
    }

    /// The mission it holds.
    pub fn stored_items(&self) -> Vec<MissionItem> {
        self.store()["items"]
            .as_array()
            .expect("items")
            .iter()
            .map(stored_item)
            .collect()
    }

    /// The last 40 lines of its log.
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

/// A UDP port that was free a moment ago.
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
    /// The exit code.
    pub code: i32,
    /// Everything it printed on stdout.
    pub stdout: String,
    /// Everything it printed on stderr.
    pub stderr: String,
}

/// [`run`] that kills the binary (and fails the test, with its stderr) after
/// `limit`.
pub fn run_bin(args: &[&str], limit: Duration) -> Output {
    let os: Vec<OsString> = args.iter().map(OsString::from).collect();
    run_limited(&os, Some(limit)).unwrap_or_else(|killed| {
        panic!(
            "isac-planner {args:?} did not finish within {limit:?}\nstderr:\n{}",
            killed.stderr
        )
    })
}

/// Runs the binary; `Err` with what it printed when it was killed at `limit`.
fn run_limited(args: &[OsString], limit: Option<Duration>) -> Result<Output, Output> {
    let t0 = Instant::now();
    let mut child = Command::new(BIN)
        .args(args)
        .env("NO_COLOR", "1")
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run isac-planner");
    let t_out = drain(child.stdout.take().expect("piped stdout"));
    let t_err = drain(child.stderr.take().expect("piped stderr"));
    let mut killed = false;
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait for isac-planner") {
            break st;
        }
        if limit.is_some_and(|l| t0.elapsed() > l) {
            let _ = child.kill();
            killed = true;
            break child.wait().expect("wait for isac-planner");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = Output {
        code: if killed {
            -1
        } else {
            status.code().expect("exit code (not killed by a signal)")
        },
        stdout: t_out.join().unwrap_or_default(),
        stderr: t_err.join().unwrap_or_default(),
    };
    if killed {
        Err(out)
    } else {
        Ok(out)
    }
}

/// Reads a pipe to its end on a thread (so a full stderr never blocks stdout).
fn drain(mut pipe: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = pipe.read_to_end(&mut s);
        String::from_utf8_lossy(&s).into_owned()
    })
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
    let scenario = fig3_path();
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

/// The built `isac-planner` binary.
pub const BIN: &str = env!("CARGO_BIN_EXE_isac-planner");

/// `missions/paper-fig3.toml`.
pub fn fig3_path() -> PathBuf {
    mission_path("paper-fig3")
}

/// `missions/NAME.toml`, a bundled scenario.
pub fn mission_path(name: &str) -> PathBuf {
    root().join("missions").join(format!("{name}.toml"))
}

/// A fresh temporary directory, removed when dropped.
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("isac-it-")
        .tempdir()
        .expect("temporary directory")
}

/// Runs `isac-planner ARGS` to its end (stdin closed, `NO_COLOR=1`, without
/// RUST_LOG so the default log levels apply).
pub fn run<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let args: Vec<OsString> = args.into_iter().map(|a| a.as_ref().to_owned()).collect();
    run_limited(&args, None).expect("no time limit")
}

/// [`run`] with a time limit: `None` when the binary had to be killed.
pub fn run_within<I, S>(args: I, limit: Duration) -> Option<Output>
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let args: Vec<OsString> = args.into_iter().map(|a| a.as_ref().to_owned()).collect();
    run_limited(&args, Some(limit)).ok()
}

/// A fake-autopilot store file (`--store FILE --load-store`) in `dir` holding
/// a PX4 mission of 3 items whose item 1 has command 50000 and frame 99,
/// neither in the MAVLink dialect (a vendor's own command).
pub fn vendor_store(dir: &Path) -> PathBuf {
    let lat = (HOME_LAT * 1e7) as i64;
    let lon = (HOME_LON * 1e7) as i64;
    let item = |seq: u16, frame: u8, command: u16, z: f64| {
        serde_json::json!({
            "seq": seq, "frame": frame, "command": command, "current": u8::from(seq == 0),
            "autocontinue": 1, "param1": 1.5, "param2": 0.0, "param3": 0.0, "param4": 0.0,
            "x": lat + i64::from(seq), "y": lon, "z": z, "mission_type": 0,
        })
    };
    let doc = serde_json::json!({
        "flavor": "px4",
        "count": 3,
        "items": [item(0, 3, 22, 20.0), item(1, 99, 50_000, 7.25), item(2, 3, 16, 20.0)],
        "uploads_completed": 1,
        "clears": 0,
        "home": {"lat": HOME_LAT, "lon": HOME_LON, "alt": 280.0},
    });
    let p = dir.join("vendor-store.json");
    std::fs::write(&p, doc.to_string()).unwrap();
    p
}
