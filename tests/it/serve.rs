//! `isac-planner serve` driven as its users drive it: the real binary on
//! 127.0.0.1:0 with a temporary data directory, the start line read from
//! its stdout, a real HTTP client (reqwest), the fake autopilot for the
//! vehicle links. `shared/spec/service.md` is the contract.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use reqwest::blocking::{Client, Response};
use reqwest::StatusCode;
use serde_json::{json, Value};

use crate::common::{fig3_path, key_file, mission_path, temp_dir, Fake, BIN};

/// One running `serve`, killed on drop.
pub struct Service {
    child: Child,
    /// `http://127.0.0.1:PORT`.
    pub base: String,
    /// The access token of `DIR/token`.
    pub token: String,
    client: Client,
}

impl Service {
    /// `serve --listen 127.0.0.1:0 --data DATA ARGS`, waiting for its start line.
    pub fn start(data: &Path, args: &[&str]) -> Service {
        let mut child = Command::new(BIN)
            .args(["serve", "--listen", "127.0.0.1:0", "--data"])
            .arg(data)
            .args(args)
            .env_remove("RUST_LOG")
            .env("OPENBLAS_NUM_THREADS", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start serve");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(stdout);
            let mut line = String::new();
            let _ = r.read_line(&mut line);
            let _ = tx.send(line);
            let mut rest = Vec::new();
            let _ = r.read_to_end(&mut rest);
        });
        let line = rx
            .recv_timeout(Duration::from_secs(30))
            .unwrap_or_else(|_| {
                let _ = child.kill();
                panic!("serve printed no start line within 30 s")
            });
        let base = line
            .trim()
            .strip_prefix("LISTENING ")
            .unwrap_or_else(|| panic!("unexpected start line {line:?}"))
            .to_string();
        let token = std::fs::read_to_string(data.join("token"))
            .expect("DIR/token")
            .trim()
            .to_string();
        let client = Client::builder()
            .timeout(Duration::from_secs(120))
            .build()
            .unwrap();
        Service {
            child,
            base,
            token,
            client,
        }
    }

    /// An authorised request.
    pub fn req(&self, method: reqwest::Method, path: &str) -> reqwest::blocking::RequestBuilder {
        self.client
            .request(method, format!("{}{path}", self.base))
            .bearer_auth(&self.token)
    }

    /// GET `path` as JSON (asserting 200).
    pub fn get_json(&self, path: &str) -> Value {
        let r = self.req(reqwest::Method::GET, path).send().expect("GET");
        assert_eq!(r.status(), StatusCode::OK, "GET {path}");
        r.json().expect("JSON")
    }

    /// POST `body` to `/v1/plans`.
    pub fn post_plan(&self, body: &Value) -> Response {
        self.req(reqwest::Method::POST, "/v1/plans")
            .json(body)
            .send()
            .expect("POST /v1/plans")
    }

    /// Submits `missions/NAME.toml` with `scheme`; the new job's id.
    pub fn submit(&self, name: &str, scheme: &str) -> String {
        let toml = std::fs::read_to_string(mission_path(name)).unwrap();
        let r = self.post_plan(&json!({"scenario_toml": toml, "scheme": scheme}));
        assert_eq!(r.status(), StatusCode::ACCEPTED);
        let loc = r.headers()["location"].to_str().unwrap().to_string();
        let v: Value = r.json().unwrap();
        let id = v["id"].as_str().unwrap().to_string();
        assert_eq!(loc, format!("/v1/plans/{id}"));
        assert_eq!(v["state"], "queued");
        id
    }

    /// Polls the job until `pred` holds for its state (or panics after `limit`).
    pub fn wait_for(&self, id: &str, limit: Duration, pred: impl Fn(&str) -> bool) -> Value {
        let t0 = Instant::now();
        loop {
            let j = self.get_json(&format!("/v1/plans/{id}"));
            if pred(j["state"].as_str().unwrap()) {
                return j;
            }
            assert!(t0.elapsed() < limit, "job {id} still {j} after {limit:?}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Stops it with SIGTERM and returns its exit code.
    pub fn stop(mut self) -> Option<i32> {
        let pid = self.child.id().to_string();
        let _ = Command::new("kill").args(["-TERM", &pid]).status();
        let t0 = Instant::now();
        loop {
            if let Some(st) = self.child.try_wait().unwrap() {
                return st.code();
            }
            if t0.elapsed() > Duration::from_secs(10) {
                return None;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// `kill -9`.
    pub fn kill9(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One parsed Server-Sent Event.
#[derive(Debug, Clone, PartialEq)]
pub struct Sse {
    id: u64,
    event: String,
    data: Value,
}

/// Parses a finished event stream (comments — keep-alives — skipped).
fn parse_sse(text: &str) -> Vec<Sse> {
    let mut out = Vec::new();
    for block in text.split("\n\n") {
        let (mut id, mut event, mut data) = (None, String::new(), String::new());
        for line in block.lines() {
            if let Some(v) = line.strip_prefix("id:") {
                id = v.trim().parse().ok();
            } else if let Some(v) = line.strip_prefix("event:") {
                event = v.trim().to_string();
            } else if let Some(v) = line.strip_prefix("data:") {
                data.push_str(v.trim());
            }
        }
        if let Some(id) = id {
            out.push(Sse {
                id,
                event,
                data: serde_json::from_str(&data).expect("event data is JSON"),
            });
        }
    }
    out
}

fn cli_plan(dir: &Path, scenario: &Path, scheme: &str) -> Value {
    let o = crate::common::run_bin(
        &[
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--scheme",
            scheme,
            "-q",
        ],
        Duration::from_secs(300),
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap()
}

#[test]
fn plan_fig3_as_the_cli_does_follow_and_replay_its_events_and_read_it_after_a_restart() {
    let data = temp_dir();
    let s = Service::start(data.path(), &["--workers", "2"]);
    let health: Value = s
        .client
        .get(format!("{}/healthz", s.base))
        .send()
        .unwrap()
        .json()
        .unwrap();
    assert_eq!(health, json!({"ok": true}));
    let id = s.submit("paper-fig3", "proposed");
    // The stream follows the job to its final state, then ends.
    let text = s
        .req(reqwest::Method::GET, &format!("/v1/plans/{id}/events"))
        .send()
        .unwrap()
        .text()
        .unwrap();
    let events = parse_sse(&text);
    let ids: Vec<u64> = events.iter().map(|e| e.id).collect();
    assert!(
        ids.windows(2).all(|w| w[1] == w[0] + 1) && ids[0] == 1,
        "{ids:?}"
    );
    let last = events.last().unwrap();
    assert_eq!(
        (last.event.as_str(), &last.data["state"]),
        ("state", &json!("succeeded"))
    );
    let progress: Vec<&Sse> = events.iter().filter(|e| e.event == "progress").collect();
    assert!(progress.len() >= 3, "{text}");
    let p = &progress.last().unwrap().data;
    for k in ["phase", "round", "objective_w", "gap_to_bound"] {
        assert!(p.get(k).is_some(), "progress lacks {k}: {p}");
    }
    assert!(p["gap_to_bound"].as_f64().unwrap() >= 0.0);
    // Replay after event 3: exactly the rest.
    let replay = s
        .req(reqwest::Method::GET, &format!("/v1/plans/{id}/events"))
        .header("Last-Event-ID", "3")
        .send()
        .unwrap()
        .text()
        .unwrap();
    assert_eq!(parse_sse(&replay), events[3..].to_vec());

    let job = s.get_json(&format!("/v1/plans/{id}"));
    assert_eq!(job["state"], "succeeded");
    let served = s
        .req(reqwest::Method::GET, &format!("/v1/plans/{id}/plan.json"))
        .send()
        .unwrap()
        .text()
        .unwrap();
    let plan: Value = serde_json::from_str(&served).unwrap();
    let out = temp_dir();
    let cli = cli_plan(out.path(), &fig3_path(), "proposed");
    let (a, b) = (
        plan["average_power_w"].as_f64().unwrap(),
        cli["average_power_w"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 1e-9 * b.abs(), "service {a} W, CLI {b} W");
    assert_eq!(job["average_power_w"].as_f64(), Some(a));
    // The same mission bytes as `export` of that plan.
    let saved = out.path().join("served.json");
    std::fs::write(&saved, &served).unwrap();
    for (file, format, ap, finish) in [
        ("mission.plan", "plan", "ardupilot", "hold"),
        ("mission.waypoints", "wpl", "px4", "land"),
        ("mission.json", "json", "ardupilot", "rtl"),
    ] {
        let f = out.path().join(file);
        let o = crate::common::run([
            "export",
            saved.to_str().unwrap(),
            "--format",
            format,
            "--autopilot",
            ap,
            "--finish",
            finish,
            "-o",
            f.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let got = s
            .req(
                reqwest::Method::GET,
                &format!("/v1/plans/{id}/{file}?autopilot={ap}&finish={finish}"),
            )
            .send()
            .unwrap();
        assert_eq!(got.status(), StatusCode::OK);
        assert_eq!(
            got.text().unwrap(),
            std::fs::read_to_string(&f).unwrap(),
            "{file}"
        );
    }
    let svg = s
        .req(
            reqwest::Method::GET,
            &format!("/v1/plans/{id}/plots/trajectory.svg"),
        )
        .send()
        .unwrap();
    assert_eq!(svg.headers()["content-type"], "image/svg+xml");
    assert!(svg.text().unwrap().contains("<svg"));
    let list = s.get_json("/v1/plans");
    assert_eq!(list["plans"][0]["id"], json!(id));
    assert_eq!(list["plans"][0]["scenario"], "paper-fig3");

    // A clean stop (exit 0), a restart: the job and its plan are still there.
    assert_eq!(s.stop(), Some(0));
    let s = Service::start(data.path(), &[]);
    let again = s.get_json(&format!("/v1/plans/{id}"));
    assert_eq!(again["state"], "succeeded");
    let text2 = s
        .req(reqwest::Method::GET, &format!("/v1/plans/{id}/plan.json"))
        .send()
        .unwrap()
        .text()
        .unwrap();
    assert_eq!(text2, served);
    // A finished job is removed by DELETE.
    let d = s
        .req(reqwest::Method::DELETE, &format!("/v1/plans/{id}"))
        .send()
        .unwrap();
    assert_eq!(d.status(), StatusCode::NO_CONTENT);
    let g = s
        .req(reqwest::Method::GET, &format!("/v1/plans/{id}"))
        .send()
        .unwrap();
    assert_eq!(g.status(), StatusCode::NOT_FOUND);
}

#[test]
fn a_running_300_slot_job_is_cancelled_within_2_s() {
    let data = temp_dir();
    let s = Service::start(data.path(), &["--workers", "1"]);
    let id = s.submit("scale-n300", "proposed");
    s.wait_for(&id, Duration::from_secs(60), |st| st == "running");
    std::thread::sleep(Duration::from_millis(1500));
    let t0 = Instant::now();
    let d = s
        .req(reqwest::Method::DELETE, &format!("/v1/plans/{id}"))
        .send()
        .unwrap();
    assert_eq!(d.status(), StatusCode::ACCEPTED);
    s.wait_for(&id, Duration::from_secs(2), |st| st == "cancelled");
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    // The stream ends with the final state.
    let text = s
        .req(reqwest::Method::GET, &format!("/v1/plans/{id}/events"))
        .send()
        .unwrap()
        .text()
        .unwrap();
    let ev = parse_sse(&text);
    assert_eq!(ev.last().unwrap().data["state"], "cancelled");
    // The worker is free again: the next job runs (the solve stopped).
    let next = s.submit("paper-fig3", "heuristic");
    s.wait_for(&next, Duration::from_secs(60), |st| st == "succeeded");
}

#[test]
fn a_job_running_at_kill_9_is_interrupted_after_the_restart() {
    let data = temp_dir();
    let s = Service::start(data.path(), &["--workers", "1"]);
    let id = s.submit("scale-n300", "proposed");
    s.wait_for(&id, Duration::from_secs(60), |st| st == "running");
    s.kill9();
    let s = Service::start(data.path(), &["--workers", "1"]);
    let j = s.get_json(&format!("/v1/plans/{id}"));
    assert_eq!(j["state"], "interrupted", "{j}");
    assert!(j["error"].as_str().unwrap().contains("stopped"));
}

fn bad_toml_cli_message(dir: &Path, text: &str) -> String {
    std::fs::write(dir.join("scenario.toml"), text).unwrap();
    let o = Command::new(BIN)
        .args(["check", "scenario.toml"])
        .current_dir(dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    err.trim().strip_prefix("error: ").unwrap().to_string()
}

#[test]
fn errors_have_their_status_codes_and_messages() {
    let data = temp_dir();
    let s = Service::start(data.path(), &["--workers", "1", "--queue", "1"]);
    let fig3 = std::fs::read_to_string(fig3_path()).unwrap();
    // 400 with the CLI's message: a bad value and a TOML type error.
    let dir = temp_dir();
    for bad in [
        fig3.replacen("v_max_mps = 15.0", "v_max_mps = -15.0", 1),
        fig3.replacen("v_max_mps = 15.0", "v_max_mps = \"fast\"", 1),
    ] {
        let cli = bad_toml_cli_message(dir.path(), &bad);
        let r = s.post_plan(&json!({"scenario_toml": bad}));
        assert_eq!(r.status(), StatusCode::BAD_REQUEST);
        let v: Value = r.json().unwrap();
        assert_eq!(v["error"].as_str().unwrap(), cli);
    }
    let r = s.post_plan(&json!({"scenario_toml": fig3, "scheme": "fastest"}));
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    // 401: no token, wrong token.
    let url = format!("{}/v1/plans", s.base);
    let r = s.client.get(&url).send().unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    assert!(r.json::<Value>().unwrap()["error"].is_string());
    let r = s.client.get(&url).bearer_auth("nope").send().unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    // 404.
    let r = s
        .req(reqwest::Method::GET, "/v1/plans/0123456789abcdef")
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    assert!(r.json::<Value>().unwrap()["error"].is_string());
    // 413: a body over 1 MB.
    let big = json!({"scenario_toml": "#".repeat(1_100_000)});
    let r = s.post_plan(&big);
    assert_eq!(r.status(), StatusCode::PAYLOAD_TOO_LARGE);
    // 421: a foreign Host (DNS rebinding).
    let r = s
        .req(reqwest::Method::GET, "/v1/plans")
        .header("Host", "evil.example:8080")
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::MISDIRECTED_REQUEST);
    // The JSON form of a scenario, and Idempotency-Key.
    let sc: Value =
        serde_json::to_value(isac_planner::Scenario::from_path(&fig3_path()).unwrap()).unwrap();
    let post_keyed = |key: &str| {
        s.req(reqwest::Method::POST, "/v1/plans")
            .header("Idempotency-Key", key)
            .json(&json!({"scenario": sc, "scheme": "heuristic"}))
            .send()
            .unwrap()
    };
    let a: Value = post_keyed("k-1").json().unwrap();
    let b: Value = post_keyed("k-1").json().unwrap();
    assert_eq!(a["id"], b["id"]);
    s.wait_for(a["id"].as_str().unwrap(), Duration::from_secs(60), |st| {
        st == "succeeded"
    });
    // 503 + Retry-After: one worker busy, a queue of one.
    let n300 = std::fs::read_to_string(mission_path("scale-n300")).unwrap();
    let mut full = None;
    let mut ids = Vec::new();
    for _ in 0..6 {
        let r = s.post_plan(&json!({"scenario_toml": n300}));
        if r.status() == StatusCode::SERVICE_UNAVAILABLE {
            full = Some(r);
            break;
        }
        assert_eq!(r.status(), StatusCode::ACCEPTED);
        ids.push(
            r.json::<Value>().unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
        std::thread::sleep(Duration::from_millis(300));
    }
    let full = full.expect("a full queue answers 503");
    assert!(full.headers().contains_key("retry-after"));
    assert!(full.json::<Value>().unwrap()["error"].is_string());
    for id in ids {
        s.req(reqwest::Method::DELETE, &format!("/v1/plans/{id}"))
            .send()
            .unwrap();
    }
}

#[test]
fn a_non_loopback_listen_needs_allow_remote() {
    let data = temp_dir();
    let o = crate::common::run_bin(
        &[
            "serve",
            "--listen",
            "0.0.0.0:0",
            "--data",
            data.path().to_str().unwrap(),
        ],
        Duration::from_secs(20),
    );
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("--allow-remote"), "{}", o.stderr);
}

fn wait_connected(s: &Service, name: &str, limit: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        let v = s.get_json(&format!("/v1/vehicles/{name}"));
        if v["connected"] == json!(true) {
            return v;
        }
        assert!(t0.elapsed() < limit, "vehicle {name} not connected: {v}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Reads a vehicle's event stream (from its start) until `stop` holds for
/// an event or `limit` passes.
fn vehicle_events_until(
    s: &Service,
    name: &str,
    limit: Duration,
    stop: impl Fn(&Sse) -> bool,
) -> Vec<Sse> {
    let mut r = s
        .req(reqwest::Method::GET, &format!("/v1/vehicles/{name}/events"))
        .header("Last-Event-ID", "0")
        .timeout(limit)
        .send()
        .unwrap();
    let mut buf = String::new();
    let mut chunk = [0u8; 4096];
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        let n = r.read(&mut chunk).unwrap_or(0);
        if n == 0 {
            break;
        }
        buf.push_str(&String::from_utf8_lossy(&chunk[..n]));
        let complete = &buf[..buf.rfind("\n\n").map_or(0, |i| i + 2)];
        let ev = parse_sse(complete);
        if ev.iter().any(&stop) {
            return ev;
        }
    }
    panic!("no matching event within {limit:?}: {buf}")
}

fn upload_through(s: &Service, name: &str, plan: &str) -> (String, Vec<Sse>) {
    let r = s
        .req(
            reqwest::Method::POST,
            &format!("/v1/vehicles/{name}/uploads"),
        )
        .json(&json!({"plan": plan}))
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let up = r.json::<Value>().unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let ev = vehicle_events_until(s, name, Duration::from_secs(180), |e| {
        e.event == "upload"
            && e.data["id"] == json!(up)
            && e.data["state"] != "queued"
            && ["verified", "failed"].contains(&e.data["state"].as_str().unwrap_or(""))
    });
    (up, ev)
}

#[test]
fn upload_through_the_service_over_a_lossy_link_and_a_signed_one() {
    let keys = temp_dir();
    let key = [42u8; 32];
    let kf = key_file(keys.path(), &key);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&kf, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    let lossy = Fake::start(&["--drop", "0.2", "--seed", "7"]);
    let signed = Fake::start(&["--require-signing", &kf]);
    let refusing = Fake::start(&["--require-signing", &kf]);
    let data = temp_dir();
    let v1 = format!("lossy={}", lossy.url());
    let v2 = format!("signed={}", signed.url());
    let v3 = format!("unsigned={}", refusing.url());
    let k2 = format!("signed={kf}");
    let s = Service::start(
        data.path(),
        &[
            "--vehicle",
            &v1,
            "--vehicle",
            &v2,
            "--vehicle",
            &v3,
            "--vehicle-key",
            &k2,
        ],
    );
    let id = s.submit("paper-fig3", "heuristic");
    s.wait_for(&id, Duration::from_secs(120), |st| st == "succeeded");
    let mission: Value = s.get_json(&format!("/v1/plans/{id}/mission.json?autopilot=ardupilot"));
    let n_items = mission["items"].as_array().unwrap().len();

    let v = wait_connected(&s, "lossy", Duration::from_secs(30));
    assert_eq!(v["autopilot"], "ardupilot");
    assert!(v["system_id"].is_u64() && v["last_heartbeat_s"].as_f64().unwrap() < 5.0);
    let (up, ev) = upload_through(&s, "lossy", &id);
    let ups: Vec<&Sse> = ev
        .iter()
        .filter(|e| e.event == "upload" && e.data["id"] == json!(up))
        .collect();
    assert_eq!(ups.last().unwrap().data["state"], "verified", "{ups:?}");
    let p: Vec<f64> = ups
        .iter()
        .map(|e| e.data["progress"].as_f64().unwrap())
        .collect();
    assert!(p.windows(2).all(|w| w[1] >= w[0]), "{p:?}");
    assert!(
        p.iter().any(|x| *x > 0.0 && *x < 1.0) && *p.last().unwrap() == 1.0,
        "{p:?}"
    );
    assert_eq!(lossy.stored_items().len(), n_items, "{}", lossy.log_tail());
    let rec = s.get_json(&format!("/v1/vehicles/lossy/uploads/{up}"));
    assert_eq!(
        (rec["state"].as_str(), rec["plan"].as_str()),
        (Some("verified"), Some(id.as_str()))
    );
    assert_eq!(
        s.get_json("/v1/vehicles/lossy")["mission_count"],
        json!(n_items)
    );

    // The signed link works; the same vehicle without the key never connects.
    wait_connected(&s, "signed", Duration::from_secs(30));
    let (_, ev) = upload_through(&s, "signed", &id);
    assert_eq!(
        ev.iter().rev().find(|e| e.event == "upload").unwrap().data["state"],
        "verified"
    );
    assert_eq!(signed.stored_items().len(), n_items);
    // Start, then clear: each outcome on the events stream, each recorded.
    for (name, what, check) in [
        ("signed", "start", "armed"),
        ("lossy", "clear", "mission_count"),
    ] {
        let r = s
            .req(
                reqwest::Method::POST,
                &format!("/v1/vehicles/{name}/mission/{what}"),
            )
            .send()
            .unwrap();
        assert_eq!(r.status(), StatusCode::ACCEPTED);
        let aid = r.json::<Value>().unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string();
        let ev = vehicle_events_until(&s, name, Duration::from_secs(60), |e| {
            e.event == "mission"
                && e.data["id"] == json!(aid)
                && ["done", "failed"].contains(&e.data["state"].as_str().unwrap_or(""))
        });
        let last = ev
            .iter()
            .rev()
            .find(|e| e.data["id"] == json!(aid))
            .unwrap();
        assert_eq!(last.data["state"], "done", "{what}: {:?}", last.data);
        let t0 = Instant::now();
        let want = if what == "start" {
            json!(true)
        } else {
            json!(0)
        };
        while s.get_json(&format!("/v1/vehicles/{name}"))[check] != want {
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "{what}: {check} never {want}"
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
    let list = s.get_json("/v1/vehicles");
    let unsigned = list["vehicles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "unsigned")
        .unwrap();
    assert_eq!(unsigned["connected"], json!(false), "{unsigned}");
    let r = s
        .req(reqwest::Method::POST, "/v1/vehicles/unsigned/uploads")
        .json(&json!({"plan": id}))
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::CONFLICT);
}

/// GET without the token (the page's own requests carry its cookie).
fn get_plain(s: &Service, path: &str, cookie: Option<&str>) -> Response {
    let c = Client::new();
    let mut r = c.get(format!("{}{path}", s.base));
    if let Some(v) = cookie {
        r = r.header("cookie", v);
    }
    r.send().expect("GET")
}

#[test]
fn the_page_carries_its_test_hooks_and_a_strict_csp_and_edits_scenarios_through_the_api() {
    let data = temp_dir();
    let s = Service::start(data.path(), &["--workers", "1"]);
    // `/?token=` sets the cookie the page's /v1 requests carry.
    let r = get_plain(&s, &format!("/?token={}", s.token), None);
    assert_eq!(r.status(), StatusCode::OK);
    let h = r.headers().clone();
    assert_eq!(h["content-type"], "text/html; charset=utf-8");
    let csp = h["content-security-policy"].to_str().unwrap().to_string();
    for part in [
        "default-src 'none'",
        "script-src 'self'",
        "style-src 'self'",
        "img-src 'self' data:;",
        "connect-src 'self'",
        "frame-ancestors 'none'",
    ] {
        assert!(csp.contains(part), "{part} in {csp}");
    }
    assert!(
        !csp.contains("http"),
        "no other origin without --tiles: {csp}"
    );
    let cookie = h["set-cookie"].to_str().unwrap().to_string();
    assert!(cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"));
    let html = r.text().unwrap();
    assert!(html.contains(r#"data-testid="average-power""#));
    assert!(html.contains(r#"<meta name="isac-tiles" content="">"#));
    assert!(!html.contains("https://") && !html.contains("http://"));
    // The scripts, with the hooks they create, and the vendored Leaflet.
    let mut scripts = String::new();
    for (path, ct) in [
        ("/page/app.js", "text/javascript; charset=utf-8"),
        ("/page/planview.js", "text/javascript; charset=utf-8"),
        ("/page/vehicle.js", "text/javascript; charset=utf-8"),
        (
            "/page/vendor/leaflet/leaflet.js",
            "text/javascript; charset=utf-8",
        ),
        ("/page/style.css", "text/css; charset=utf-8"),
        (
            "/page/vendor/leaflet/leaflet.css",
            "text/css; charset=utf-8",
        ),
        ("/page/icon.svg", "image/svg+xml"),
    ] {
        assert!(
            html.contains(path) || path.ends_with(".js"),
            "{path} linked"
        );
        let r = get_plain(&s, path, None);
        assert_eq!(r.status(), StatusCode::OK, "{path}");
        assert_eq!(r.headers()["content-type"], ct, "{path}");
        assert!(r.headers().contains_key("content-security-policy"));
        scripts.push_str(&r.text().unwrap());
    }
    for hook in [
        "'trajectory'",
        "'data-vertices'",
        "'hover-marker'",
        "'vehicle'",
    ] {
        assert!(scripts.contains(hook), "{hook} in the page's scripts");
    }
    assert_eq!(
        get_plain(&s, "/page/../Cargo.toml", None).status(),
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        get_plain(&s, "/page/nope.js", None).status(),
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        get_plain(&s, "/?token=wrong", None).status(),
        StatusCode::UNAUTHORIZED
    );
    // With the cookie: a scenario checked as `check` does, answered as JSON.
    let jar = cookie.split(';').next().unwrap().to_string();
    assert_eq!(
        get_plain(&s, "/v1/vehicles", Some(&jar)).status(),
        StatusCode::OK
    );
    let fig3 = std::fs::read_to_string(fig3_path()).unwrap();
    let r = s
        .req(reqwest::Method::POST, "/v1/scenarios/check")
        .json(&json!({ "scenario_toml": fig3 }))
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let v: Value = r.json().unwrap();
    assert_eq!(v["slots"], 55);
    assert_eq!(
        v["scenario"]["targets"][0]["position"],
        json!([150.0, 150.0])
    );
    // The JSON form goes back as it came, edited (t1 50 m east).
    let mut sc = v["scenario"].clone();
    sc["targets"][0]["position"] = json!([200, 150]);
    let r = s
        .req(reqwest::Method::POST, "/v1/scenarios/check")
        .json(&json!({ "scenario": sc }))
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let bad = fig3.replacen("v_max_mps = 15.0", "v_max_mps = -15.0", 1);
    let cli = bad_toml_cli_message(temp_dir().path(), &bad);
    let r = s
        .req(reqwest::Method::POST, "/v1/scenarios/check")
        .json(&json!({ "scenario_toml": bad }))
        .send()
        .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_eq!(r.json::<Value>().unwrap()["error"].as_str().unwrap(), cli);
    // A job's scenario, as the page opens `#plan=ID`.
    let id = s.submit("paper-fig3", "heuristic");
    let v = s.get_json(&format!("/v1/plans/{id}/scenario"));
    assert_eq!(v["scenario"]["mission"]["name"], "paper-fig3");
    assert_eq!(
        s.req(reqwest::Method::GET, "/v1/plans/nope/scenario")
            .send()
            .unwrap()
            .status(),
        StatusCode::NOT_FOUND
    );
}

#[test]
fn tiles_open_the_csp_to_the_tile_server_alone_and_a_bad_template_is_refused() {
    let data = temp_dir();
    let s = Service::start(
        data.path(),
        &["--tiles", "https://{s}.tiles.example/{z}/{x}/{y}.png"],
    );
    let r = get_plain(&s, "/", None);
    let csp = r.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(
        csp.contains("img-src 'self' data: https://*.tiles.example;"),
        "{csp}"
    );
    assert!(csp.contains("connect-src 'self';"), "{csp}");
    assert!(r
        .text()
        .unwrap()
        .contains(r#"content="https://{s}.tiles.example/{z}/{x}/{y}.png""#));
    let o = Command::new(BIN)
        .args(["serve", "--listen", "127.0.0.1:0", "--data"])
        .arg(data.path())
        .args(["--tiles", "https://tiles.example/{z}/{x}.png"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs {z}, {x} and {y}"));
}

#[test]
fn sigterm_stops_serve_while_an_event_stream_is_open() {
    // A vehicle's event stream never ends by itself; graceful shutdown
    // waits for it at most SHUTDOWN_GRACE (3 s), then drops it: exit 0
    // well within stop()'s 10 s. The vehicle address answers nothing.
    let dir = temp_dir();
    let s = Service::start(dir.path(), &["--vehicle", "quiet=udpout:127.0.0.1:9"]);
    let stream = s
        .req(reqwest::Method::GET, "/v1/vehicles/quiet/events")
        .send()
        .expect("GET events");
    assert_eq!(stream.status(), StatusCode::OK);
    let t0 = Instant::now();
    assert_eq!(s.stop(), Some(0), "serve did not stop with a stream open");
    assert!(t0.elapsed() < Duration::from_secs(8), "{:?}", t0.elapsed());
    drop(stream);
}
