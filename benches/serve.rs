//! Throughput and responsiveness of `isac-planner serve`: 40 paper-fig3
//! jobs (`proposed`) submitted at once to a service with 2 workers, against
//! the time one job takes alone; and the latency of `GET /v1/plans/{id}`
//! while both workers solve (p50 / p99 over a bounded number of requests,
//! all to 127.0.0.1).
//!
//! `cargo bench --bench serve` (BENCH_JOBS=N, default 40). Under `cargo test
//! --benches` (no `--bench` argument) it is a smoke run: 2 heuristic jobs
//! and 50 GETs.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reqwest::blocking::Client;
use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_isac-planner");

struct Service {
    child: Child,
    base: String,
    token: String,
    client: Client,
    _data: tempfile::TempDir,
}

impl Service {
    fn start(workers: usize) -> Service {
        let data = tempfile::tempdir().unwrap();
        let mut child = Command::new(BIN)
            .args([
                "serve",
                "--listen",
                "127.0.0.1:0",
                "--workers",
                &workers.to_string(),
            ])
            .arg("--data")
            .arg(data.path())
            .env("OPENBLAS_NUM_THREADS", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start serve");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let base = line
            .trim()
            .strip_prefix("LISTENING ")
            .expect("start line")
            .to_string();
        let token = std::fs::read_to_string(data.path().join("token")).unwrap();
        Service {
            child,
            base,
            token: token.trim().to_string(),
            client: Client::builder()
                .timeout(Duration::from_secs(60))
                .build()
                .unwrap(),
            _data: data,
        }
    }

    fn submit(&self, toml: &str, scheme: &str) -> String {
        let r = self
            .client
            .post(format!("{}/v1/plans", self.base))
            .bearer_auth(&self.token)
            .json(&json!({"scenario_toml": toml, "scheme": scheme}))
            .send()
            .unwrap();
        assert_eq!(r.status().as_u16(), 202);
        r.json::<Value>().unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string()
    }

    /// The job's state and the request's latency.
    fn state(&self, id: &str) -> (String, Duration) {
        let t0 = Instant::now();
        let v: Value = self
            .client
            .get(format!("{}/v1/plans/{id}", self.base))
            .bearer_auth(&self.token)
            .send()
            .unwrap()
            .json()
            .unwrap();
        (v["state"].as_str().unwrap().to_string(), t0.elapsed())
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Waits until every job is final; samples GET latencies meanwhile (one
/// request every 10 ms while any job runs, at most `max_samples`).
fn drain(s: &Service, ids: &[String], max_samples: usize) -> Vec<Duration> {
    let mut lat = Vec::new();
    let mut open: Vec<&String> = ids.iter().collect();
    let t0 = Instant::now();
    while !open.is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(3600),
            "jobs did not finish"
        );
        let mut still = Vec::new();
        for id in open {
            let (st, d) = s.state(id);
            if lat.len() < max_samples {
                lat.push(d);
            }
            match st.as_str() {
                "queued" | "running" => still.push(id),
                "succeeded" => {}
                other => panic!("job {id} ended {other}"),
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        open = still;
    }
    lat
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let toml = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml"),
    )
    .unwrap();
    let (scheme, jobs, samples) = if full {
        let n = std::env::var("BENCH_JOBS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(40);
        ("proposed", n, 5000)
    } else {
        ("heuristic", 2, 50)
    };
    let s = Service::start(2);
    let t0 = Instant::now();
    let one = s.submit(&toml, scheme);
    drain(&s, &[one], 0);
    let single = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let ids: Vec<String> = (0..jobs).map(|_| s.submit(&toml, scheme)).collect();
    let mut lat = drain(&s, &ids, samples);
    let total = t0.elapsed().as_secs_f64();
    lat.sort();
    let rate = jobs as f64 / total;
    let ideal = 2.0 / single;
    println!(
        "serve: {jobs} {scheme} paper-fig3 jobs on 2 workers in {total:.1} s: {rate:.3} jobs/s; \
         one job alone {single:.2} s, 2/single = {ideal:.3} jobs/s, ratio {:.2}",
        rate / ideal
    );
    println!(
        "serve: GET /v1/plans/{{id}} while solving: {} requests, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        lat.len(),
        percentile(&lat, 0.5).as_secs_f64() * 1e3,
        percentile(&lat, 0.99).as_secs_f64() * 1e3,
        lat.last().unwrap().as_secs_f64() * 1e3
    );
}
