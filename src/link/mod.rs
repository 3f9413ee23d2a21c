//! The MAVLink link to a vehicle: mission transfer over UDP/TCP.
//!
//! Two layers, in the style of MAVSDK's mission transfer:
//! - [`transfer`]: the mission protocol as state machines that do no I/O
//!   (messages and clock ticks in, messages and an outcome out);
//! - this module and [`connection`]: a thin tokio driver. [`Link::connect`] opens
//!   the URL, sends our GCS heartbeat at 1 Hz and waits for the vehicle's; the
//!   transfer functions ([`upload_mission`], [`download_mission`],
//!   [`clear_mission`], [`upload_and_verify`]) run a machine, `select!`ing
//!   between the messages the reception task forwards and a 50 ms tick.
//!
//! Progress is reported through a callback `(Progress)`, so the binary can draw
//! a bar without the library knowing about terminals.

pub mod command;
pub mod connection;
pub mod transfer;
mod verify;

use std::time::{Duration, Instant};

pub use connection::{Flavor, Link, LinkConfig, LinkStats, VehicleInfo};
pub use transfer::{
    Clear, Download, MissionResult, Transfer, TransferConfig, TransferError, TransferStats, Upload,
    Waiting,
};
pub use verify::{compare_missions, first_difference};

use crate::mission::MissionItem;

/// How often the driver gives the state machine a clock tick, at most.
pub const TICK: Duration = Duration::from_millis(50);

/// The tick for `cfg`: 50 ms, finer when the timeouts are tight (tests).
fn tick_for(cfg: &TransferConfig) -> Duration {
    (cfg.timeout.min(cfg.item_timeout) / 5).clamp(Duration::from_millis(5), TICK)
}

/// Which operation a progress report or an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operation {
    Upload,
    Download,
    Clear,
    /// The download that checks an upload.
    VerifyDownload,
    /// A `COMMAND_LONG` (arm, mode, mission start).
    Command,
}

impl std::fmt::Display for Operation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Upload => "mission upload",
            Self::Download => "mission download",
            Self::Clear => "mission clear",
            Self::VerifyDownload => "verification download",
            Self::Command => "command",
        })
    }
}

/// A progress report: `done` of `total` items (requested by the vehicle during an
/// upload, received during a download).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    pub op: Operation,
    pub done: usize,
    pub total: usize,
}

/// Errors of the link layer. [`LinkError::exit_code`] gives the binary's exit code.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The URL is not of a supported form (exit 2).
    #[error(
        "bad link URL {url:?}: {reason} (expected e.g. udpin:0.0.0.0:14550, \
         udpout:127.0.0.1:14550 or tcpout:127.0.0.1:5760)"
    )]
    BadUrl { url: String, reason: String },
    /// The items cannot be sent as a mission (exit 2).
    #[error("invalid mission: {0}")]
    InvalidMission(String),
    /// Socket error (exit 4).
    #[error("link {url}: {source}")]
    Io {
        url: String,
        #[source]
        source: std::io::Error,
    },
    /// No vehicle heartbeat in time (exit 4).
    #[error("no heartbeat from a vehicle at {url} within {secs} s{hint}")]
    NoHeartbeat {
        url: String,
        secs: f64,
        hint: String,
    },
    /// The connection closed under us (exit 4).
    #[error("link {url} closed during the {op}")]
    Closed { url: String, op: Operation },
    /// The vehicle stopped answering; retries exhausted (exit 4).
    #[error("{op} failed: {source}{hint}")]
    Timeout {
        op: Operation,
        #[source]
        source: TransferError,
        hint: String,
    },
    /// The vehicle refused: NACK with a MAV_MISSION_RESULT, request out of range,
    /// ack too early (exit 5).
    #[error("{op} failed: {source}")]
    Rejected {
        op: Operation,
        #[source]
        source: TransferError,
    },
    /// The vehicle holds a different number of items than uploaded (exit 5).
    #[error("verification failed: the vehicle holds {on_vehicle} items, {uploaded} were uploaded")]
    VerifyCount { uploaded: usize, on_vehicle: usize },
    /// The vehicle refused a command (`COMMAND_ACK` other than ACCEPTED) (exit 5).
    #[error("the vehicle refused {command}: {result}")]
    CommandRejected { command: String, result: String },
    /// No `COMMAND_ACK` for a command (exit 4).
    #[error("no COMMAND_ACK for {command} after {attempts} attempt(s) over {secs:.1} s")]
    CommandTimeout {
        command: String,
        attempts: u32,
        secs: f64,
    },
    /// The vehicle's position telemetry stopped during a flight (exit 4).
    #[error("no position telemetry from the vehicle for {secs:.1} s: link lost?")]
    TelemetryLost { secs: f64 },
    /// An item read back differs from the one uploaded (exit 5).
    #[error(
        "verification failed: item {seq} differs in {field}: uploaded {uploaded}, the vehicle holds {on_vehicle}"
    )]
    VerifyMismatch {
        seq: u16,
        field: &'static str,
        uploaded: String,
        on_vehicle: String,
    },
}

impl LinkError {
    /// 2: bad input (URL, mission); 4: link or timeout failure; 5: the vehicle
    /// rejected the mission or holds something else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::BadUrl { .. } | Self::InvalidMission(_) => 2,
            Self::Io { .. }
            | Self::NoHeartbeat { .. }
            | Self::Closed { .. }
            | Self::Timeout { .. }
            | Self::CommandTimeout { .. }
            | Self::TelemetryLost { .. } => 4,
            Self::Rejected { .. }
            | Self::VerifyCount { .. }
            | Self::VerifyMismatch { .. }
            | Self::CommandRejected { .. } => 5,
        }
    }
}

/// What an upload did.
#[derive(Debug, Clone, PartialEq)]
pub struct UploadReport {
    pub items: usize,
    pub elapsed: Duration,
    pub stats: TransferStats,
}

/// What a download got.
#[derive(Debug, Clone, PartialEq)]
pub struct DownloadReport {
    pub items: Vec<MissionItem>,
    pub elapsed: Duration,
    pub stats: TransferStats,
}

/// What an upload followed by a verification download did.
#[derive(Debug, Clone, PartialEq)]
pub struct VerifyReport {
    pub upload: UploadReport,
    pub download: DownloadReport,
    /// Items compared (all, or all but the home item 0 on ArduPilot).
    pub compared: usize,
    /// Whether item 0 was left out as ArduPilot's home.
    pub home_skipped: bool,
}

fn no_progress(_: Progress) {}

/// The driver's transfer config: the user's timings with our own system id.
fn effective(link: &Link, cfg: &TransferConfig) -> TransferConfig {
    TransferConfig {
        own_system: link.own_ids().0,
        ..*cfg
    }
}

/// Runs one state machine over the link until it has an outcome.
async fn run<T: Transfer>(
    link: &Link,
    mut machine: T,
    tick_every: Duration,
    op: Operation,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<(T::Output, TransferStats, Duration), LinkError> {
    let mut rx = link.rx.lock().await;
    // Leftovers of an earlier transfer must not be taken for answers.
    while rx.try_recv().is_ok() {}
    let t0 = Instant::now();
    let mut out = machine.start(Duration::ZERO);
    let mut tick = tokio::time::interval(tick_every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut last = None;
    loop {
        for m in &out {
            link.send(m).await?;
        }
        let (done, total) = machine.progress();
        if last != Some((done, total)) {
            last = Some((done, total));
            progress(Progress { op, done, total });
        }
        if let Some(result) = machine.take_outcome() {
            let stats = machine.stats();
            let elapsed = t0.elapsed();
            return match result {
                Ok(v) => {
                    tracing::debug!("{op} done in {elapsed:?}: {stats:?}");
                    Ok((v, stats, elapsed))
                }
                Err(e) => Err(transfer_error(link, op, e, machine.heard_from_target())),
            };
        }
        out = tokio::select! {
            m = rx.recv() => match m {
                Some((header, msg)) => machine.on_message(&header, &msg, t0.elapsed()),
                None => return Err(LinkError::Closed { url: link.url().to_string(), op }),
            },
            _ = tick.tick() => {
                if link.is_closed() && rx.is_empty() {
                    return Err(LinkError::Closed { url: link.url().to_string(), op });
                }
                machine.on_tick(t0.elapsed())
            }
        };
    }
}

/// Maps a transfer failure to a link error, adding a signing hint to timeouts.
fn transfer_error(link: &Link, op: Operation, e: TransferError, heard: bool) -> LinkError {
    match e {
        TransferError::InvalidMission(m) => LinkError::InvalidMission(m),
        TransferError::Timeout { .. } => {
            let s = link.stats();
            let silent = link.since_vehicle_heartbeat();
            let hint = if silent > Duration::from_millis(3500) {
                format!(
                    "; no heartbeat from the vehicle for {:.1} s either: link lost?",
                    silent.as_secs_f64()
                )
            } else if !link.signing() && (link.vehicle().signed || s.signed_without_key > 0) {
                "; the vehicle signs its MAVLink 2 messages and probably ignores unsigned ones: \
                 supply its signing key"
                    .to_string()
            } else if link.signing() && s.dropped_bad_signature > 0 && !heard {
                format!(
                    "; {} frame(s) with a wrong MAVLink 2 signature were dropped: is the signing key right?",
                    s.dropped_bad_signature
                )
            } else if !heard && !link.signing() {
                "; the vehicle's heartbeats arrive but it never answered the mission protocol: \
                 if it requires MAVLink 2 signing, supply its signing key"
                    .to_string()
            } else if !heard {
                "; the vehicle's heartbeats arrive but it never answered the mission protocol: \
                 does it use the same signing key?"
                    .to_string()
            } else {
                String::new()
            };
            LinkError::Timeout {
                op,
                source: e,
                hint,
            }
        }
        e => LinkError::Rejected { op, source: e },
    }
}

/// Uploads `items` (seq 0, 1, 2…) as the vehicle's flight mission.
pub async fn upload_mission(
    link: &Link,
    items: &[MissionItem],
    cfg: &TransferConfig,
) -> Result<UploadReport, LinkError> {
    upload_mission_with_progress(link, items, cfg, &mut no_progress).await
}

/// [`upload_mission`] reporting progress.
pub async fn upload_mission_with_progress(
    link: &Link,
    items: &[MissionItem],
    cfg: &TransferConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<UploadReport, LinkError> {
    let v = link.vehicle();
    let machine = Upload::new(items, v.system_id, v.component_id, effective(link, cfg))
        .map_err(|e| transfer_error(link, Operation::Upload, e, false))?;
    let ((), stats, elapsed) =
        run(link, machine, tick_for(cfg), Operation::Upload, progress).await?;
    Ok(UploadReport {
        items: items.len(),
        elapsed,
        stats,
    })
}

/// Downloads the vehicle's flight mission.
pub async fn download_mission(
    link: &Link,
    cfg: &TransferConfig,
) -> Result<DownloadReport, LinkError> {
    download_mission_with_progress(link, cfg, &mut no_progress).await
}

/// [`download_mission`] reporting progress.
pub async fn download_mission_with_progress(
    link: &Link,
    cfg: &TransferConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<DownloadReport, LinkError> {
    download_as(link, cfg, Operation::Download, progress).await
}

async fn download_as(
    link: &Link,
    cfg: &TransferConfig,
    op: Operation,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<DownloadReport, LinkError> {
    let v = link.vehicle();
    let machine = Download::new(v.system_id, v.component_id, effective(link, cfg));
    let (items, stats, elapsed) = run(link, machine, tick_for(cfg), op, progress).await?;
    Ok(DownloadReport {
        items,
        elapsed,
        stats,
    })
}

/// Clears the vehicle's flight mission.
pub async fn clear_mission(link: &Link, cfg: &TransferConfig) -> Result<(), LinkError> {
    let v = link.vehicle();
    let machine = Clear::new(v.system_id, v.component_id, effective(link, cfg));
    run(
        link,
        machine,
        tick_for(cfg),
        Operation::Clear,
        &mut no_progress,
    )
    .await?;
    Ok(())
}

/// Uploads, downloads again and compares item by item ([`MissionItem::same_as`]);
/// on ArduPilot item 0 (home, which the vehicle rewrites) is not compared.
pub async fn upload_and_verify(
    link: &Link,
    items: &[MissionItem],
    cfg: &TransferConfig,
) -> Result<VerifyReport, LinkError> {
    upload_and_verify_with_progress(link, items, cfg, &mut no_progress).await
}

/// [`upload_and_verify`] reporting progress (upload, then verification download).
pub async fn upload_and_verify_with_progress(
    link: &Link,
    items: &[MissionItem],
    cfg: &TransferConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<VerifyReport, LinkError> {
    let upload = upload_mission_with_progress(link, items, cfg, progress).await?;
    let download = download_as(link, cfg, Operation::VerifyDownload, progress).await?;
    let home_skipped = link.vehicle().flavor == Flavor::ArduPilot && !items.is_empty();
    let compared = compare_missions(items, &download.items, home_skipped)?;
    Ok(VerifyReport {
        upload,
        download,
        compared,
        home_skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes() {
        let t = |e: TransferError| e;
        let timeout = t(TransferError::Timeout {
            waiting_for: Waiting::FirstRequest,
            resends: 5,
            waited: Duration::from_secs(9),
        });
        let cases: Vec<(LinkError, i32)> = vec![
            (
                LinkError::BadUrl {
                    url: "x".into(),
                    reason: "y".into(),
                },
                2,
            ),
            (LinkError::InvalidMission("m".into()), 2),
            (
                LinkError::Io {
                    url: "u".into(),
                    source: std::io::Error::other("boom"),
                },
                4,
            ),
            (
                LinkError::NoHeartbeat {
                    url: "u".into(),
                    secs: 5.0,
                    hint: String::new(),
                },
                4,
            ),
            (
                LinkError::Closed {
                    url: "u".into(),
                    op: Operation::Upload,
                },
                4,
            ),
            (
                LinkError::Timeout {
                    op: Operation::VerifyDownload,
                    source: timeout,
                    hint: String::new(),
                },
                4,
            ),
            (
                LinkError::Rejected {
                    op: Operation::Upload,
                    source: TransferError::Rejected {
                        result: MissionResult::NoSpace,
                    },
                },
                5,
            ),
            (
                LinkError::Rejected {
                    op: Operation::Upload,
                    source: TransferError::RequestOutOfRange { seq: 9, count: 3 },
                },
                5,
            ),
            (
                LinkError::VerifyCount {
                    uploaded: 3,
                    on_vehicle: 2,
                },
                5,
            ),
            (
                LinkError::VerifyMismatch {
                    seq: 1,
                    field: "x",
                    uploaded: "1".into(),
                    on_vehicle: "2".into(),
                },
                5,
            ),
        ];
        for (e, code) in cases {
            assert_eq!(e.exit_code(), code, "{e}");
        }
    }

    #[test]
    fn messages_name_the_cause() {
        let e = LinkError::NoHeartbeat {
            url: "udpout:127.0.0.1:9".into(),
            secs: 2.5,
            hint: String::new(),
        };
        assert_eq!(
            e.to_string(),
            "no heartbeat from a vehicle at udpout:127.0.0.1:9 within 2.5 s"
        );
        let e = LinkError::Rejected {
            op: Operation::Upload,
            source: TransferError::Rejected {
                result: MissionResult::NoSpace,
            },
        };
        assert!(e.to_string().contains("MAV_MISSION_NO_SPACE"), "{e}");
        let e = LinkError::Timeout {
            op: Operation::VerifyDownload,
            source: TransferError::Timeout {
                waiting_for: Waiting::Item { seq: 4 },
                resends: 30,
                waited: Duration::from_millis(16_500),
            },
            hint: String::new(),
        };
        assert_eq!(
            e.to_string(),
            "verification download failed: no MISSION_ITEM_INT 4 from the vehicle after 30 resend(s) over 16.5 s"
        );
    }
}
