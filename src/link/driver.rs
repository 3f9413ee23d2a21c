//! The thin tokio driver of the transfer machines: [`upload_mission`],
//! [`download_mission`] and [`clear_mission`] run one machine of
//! [`crate::link::transfer`] over a [`Link`], `select!`ing between the
//! messages the reception task forwards and a clock tick, and turn its outcome
//! into a report or a [`LinkError`].

use std::time::Duration;

use crate::link::connection::Link;
use crate::link::error::LinkError;
use crate::link::hints::{timeout_hint, TimeoutContext};
use crate::link::operation::{Operation, Progress, ProgressEvent};
use crate::link::receive::Inbound;
use crate::link::transfer::{
    Clear, Download, Transfer, TransferConfig, TransferError, TransferStats, Upload,
};
use crate::mission::MissionItem;

/// How often the driver gives the state machine a clock tick, at most.
pub const TICK: Duration = Duration::from_millis(50);

/// What an upload did.
#[derive(Debug, Clone, PartialEq)]
pub struct UploadReport {
    /// Items uploaded.
    pub items: usize,
    /// Wall time of the transfer.
    pub elapsed: Duration,
    /// The machine's counters.
    pub stats: TransferStats,
}

/// What a download got.
#[derive(Debug, Clone, PartialEq)]
pub struct DownloadReport {
    /// The vehicle's items, seq 0, 1, 2…
    pub items: Vec<MissionItem>,
    /// Wall time of the transfer.
    pub elapsed: Duration,
    /// The machine's counters.
    pub stats: TransferStats,
}

/// A progress callback that ignores the reports.
pub(crate) fn no_progress(_: Progress) {}

/// The tick for `cfg`: 50 ms, finer when the timeouts are tight (tests).
fn tick_for(cfg: &TransferConfig) -> Duration {
    (cfg.timeout.min(cfg.item_timeout) / 5).clamp(Duration::from_millis(5), TICK)
}

/// The driver's transfer config: the user's timings with our own system id,
/// the resend timeout starting from the round trip the link measured last.
fn effective(link: &Link, cfg: &TransferConfig) -> TransferConfig {
    TransferConfig {
        own_system: link.own_ids().0,
        rtt_hint: cfg.rtt_hint.or(link.round_trip()),
        ..*cfg
    }
}

/// Runs one state machine over the link until it has an outcome: sleeps until
/// the next message or the machine's next deadline (at most `tick_every`, so a
/// closed link is noticed), reports progress and restarts.
async fn run<T: Transfer>(
    link: &Link,
    mut machine: T,
    tick_every: Duration,
    op: Operation,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<(T::Output, TransferStats, Duration), LinkError> {
    let closed = || LinkError::Closed {
        url: link.address().to_string(),
        op,
    };
    let mut rx = link.mission_messages().lock().await;
    // Leftovers of an earlier transfer must not be taken for answers.
    while rx.try_recv().is_ok() {}
    let t0 = tokio::time::Instant::now();
    let mut out = machine.start(Duration::ZERO);
    let mut last = None;
    let mut restarts = 0;
    loop {
        for m in &out {
            link.send(m).await?;
        }
        let (done, total) = machine.progress();
        for r in machine.restarts().iter().skip(restarts) {
            progress(Progress {
                op,
                done,
                total,
                event: ProgressEvent::Restarted(*r),
            });
        }
        restarts = machine.restarts().len();
        if last != Some((done, total)) {
            last = Some((done, total));
            progress(Progress {
                op,
                done,
                total,
                event: ProgressEvent::Items,
            });
        }
        if let Some(result) = machine.take_outcome() {
            let stats = machine.stats();
            let elapsed = t0.elapsed();
            return match result {
                Ok(v) => {
                    tracing::debug!("{op} done in {elapsed:?}: {stats:?}");
                    if let Some(rtt) = stats.srtt {
                        link.set_round_trip(rtt);
                    }
                    Ok((v, stats, elapsed))
                }
                Err(e) => Err(transfer_error(link, op, e, machine.heard_from_target())),
            };
        }
        if machine.next_deadline().is_some_and(|d| d <= t0.elapsed()) {
            // Due already (messages kept the select busy): the clock first.
            out = machine.on_tick(t0.elapsed());
            continue;
        }
        let wake = machine
            .next_deadline()
            .map_or(tick_every, |d| d.saturating_sub(t0.elapsed()))
            .min(tick_every);
        out = tokio::select! {
            m = rx.recv() => match m {
                Some((header, Inbound::Message(msg))) => {
                    machine.on_message(&header, &msg, t0.elapsed())
                }
                Some((header, Inbound::RawItem(item))) => {
                    machine.on_raw_item(&header, &item, t0.elapsed())
                }
                None => return Err(closed()),
            },
            _ = tokio::time::sleep(wake) => {
                if link.is_closed() && rx.is_empty() {
                    return Err(closed());
                }
                machine.on_tick(t0.elapsed())
            }
        };
    }
}

/// Maps a transfer failure to a link error, adding a hint to timeouts.
fn transfer_error(link: &Link, op: Operation, e: TransferError, heard: bool) -> LinkError {
    match e {
        TransferError::InvalidMission(m) => LinkError::InvalidMission(m),
        TransferError::Timeout { .. } => {
            let hint = timeout_hint(&TimeoutContext {
                stats: link.stats(),
                since_heartbeat: link.since_vehicle_heartbeat(),
                signing: link.signing(),
                vehicle_signed: link.vehicle().signed,
                heard,
            });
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

/// A download reported as `op` (a plain download, or the verification one).
pub(crate) async fn download_as(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_follows_tight_timeouts() {
        // Spec timings: min(1500, 250) / 5 = 50 ms, the cap; 300/60 ms: 12 ms;
        // 10/10 ms: 2 ms, raised to the 5 ms floor.
        assert_eq!(tick_for(&TransferConfig::default()), TICK);
        let tight = TransferConfig {
            timeout: Duration::from_millis(300),
            item_timeout: Duration::from_millis(60),
            ..TransferConfig::default()
        };
        assert_eq!(tick_for(&tight), Duration::from_millis(12));
        let tiny = TransferConfig {
            timeout: Duration::from_millis(10),
            item_timeout: Duration::from_millis(10),
            ..TransferConfig::default()
        };
        assert_eq!(tick_for(&tiny), Duration::from_millis(5));
    }

    /// The driver's futures must be `Send` (the binary may run them on any runtime).
    #[allow(dead_code)]
    fn driver_futures_are_send(link: &Link, items: &[MissionItem], cfg: &TransferConfig) {
        fn send<T: Send>(_: T) {}
        send(upload_mission(link, items, cfg));
        send(download_mission(link, cfg));
        send(clear_mission(link, cfg));
    }
}
