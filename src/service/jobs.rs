//! Plan jobs: a bounded queue feeding `--workers` solver threads (planning
//! is CPU-bound and blocking, so it runs on its own threads, never on the
//! async runtime's). Each job runs [`planner::plan`] with a [`JobObserver`];
//! a cancelled job is marked `cancelled` at once and its solve stops at the
//! next SCA round.

use std::collections::HashMap;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::watch;

use super::input::{from_toml, SCENARIO_NAME};
use super::progress::{JobObserver, StopReason};
use super::store::{JobState, NewJob, Store, StoreResult};
use crate::error::Error;
use crate::observe::CancelToken;
use crate::planner;
use crate::scheme::Scheme;

/// How the job queue is sized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JobsConfig {
    /// Solver threads.
    pub workers: usize,
    /// Jobs that may wait for a worker.
    pub queue: usize,
    /// The longest one job may solve.
    pub time_limit: Duration,
}

/// What `submit` did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Submitted {
    /// A new job, queued.
    Queued(String),
    /// The queue is full: retry later.
    QueueFull,
}

/// What `cancel` did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cancel {
    /// The job was queued or running and is now cancelled.
    Cancelled,
    /// The job was finished and is removed.
    Removed,
    /// No such job.
    NotFound,
}

/// The queue, the running jobs' cancellation tokens and the change counter
/// that wakes the event streams.
pub struct Jobs {
    store: Arc<dyn Store>,
    queue: SyncSender<String>,
    running: Mutex<HashMap<String, CancelToken>>,
    changes: watch::Sender<u64>,
    time_limit: Duration,
}

impl Jobs {
    /// Starts the worker threads; jobs left queued by a previous run are
    /// queued again (those that no longer fit become `interrupted`).
    pub fn start(store: Arc<dyn Store>, cfg: JobsConfig) -> StoreResult<Arc<Jobs>> {
        let (tx, rx) = sync_channel(cfg.queue.max(1));
        let jobs = Arc::new(Jobs {
            store: store.clone(),
            queue: tx,
            running: Mutex::new(HashMap::new()),
            changes: watch::Sender::new(0),
            time_limit: cfg.time_limit,
        });
        let rx = Arc::new(Mutex::new(rx));
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
        let threads = (cores / cfg.workers.max(1)).max(1);
        for i in 0..cfg.workers.max(1) {
            let (jobs, rx) = (jobs.clone(), rx.clone());
            std::thread::Builder::new()
                .name(format!("plan-worker-{i}"))
                .spawn(move || worker(&jobs, &rx, threads))
                .map_err(|e| super::store::StoreError(format!("worker thread: {e}")))?;
        }
        for id in store.queued()? {
            if jobs.queue.try_send(id.clone()).is_err() {
                store.transition(
                    &id,
                    JobState::Interrupted,
                    Some("the queue was full at restart"),
                )?;
            }
        }
        Ok(jobs)
    }

    /// The store the jobs live in.
    pub fn store(&self) -> &Arc<dyn Store> {
        &self.store
    }

    /// A receiver that changes whenever a job's event is stored.
    pub fn changes(&self) -> watch::Receiver<u64> {
        self.changes.subscribe()
    }

    fn changed(&self) {
        self.changes.send_modify(|n| *n += 1);
    }

    /// Stores `job` and queues it; when the queue is full it is not stored.
    pub fn submit(&self, job: &NewJob) -> StoreResult<Submitted> {
        self.store.insert_job(job)?;
        match self.queue.try_send(job.id.clone()) {
            Ok(()) => Ok(Submitted::Queued(job.id.clone())),
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.store.delete_job(&job.id)?;
                Ok(Submitted::QueueFull)
            }
        }
    }

    /// Cancels a queued or running job, or removes a finished one.
    pub fn cancel(&self, id: &str) -> StoreResult<Cancel> {
        let Some(row) = self.store.job(id)? else {
            return Ok(Cancel::NotFound);
        };
        if row.state.is_final() {
            self.store.delete_job(id)?;
            return Ok(Cancel::Removed);
        }
        if let Some(t) = self.running.lock().ok().and_then(|r| r.get(id).cloned()) {
            t.cancel();
        }
        self.store.transition(id, JobState::Cancelled, None)?;
        self.changed();
        Ok(Cancel::Cancelled)
    }

    /// Runs one job to its end on this (worker) thread.
    fn run(&self, id: &str) -> StoreResult<()> {
        let Some(row) = self.store.job(id)? else {
            return Ok(()); // removed meanwhile
        };
        if row.state != JobState::Queued {
            return Ok(()); // cancelled while queued
        }
        let token = CancelToken::new();
        if let Ok(mut r) = self.running.lock() {
            r.insert(id.to_string(), token.clone());
        }
        let result = self.solve(id, &row.job, token);
        if let Ok(mut r) = self.running.lock() {
            r.remove(id);
        }
        self.changed();
        result
    }

    fn solve(&self, id: &str, job: &NewJob, token: CancelToken) -> StoreResult<()> {
        let fail = |msg: String| -> StoreResult<()> {
            self.store.transition(id, JobState::Failed, Some(&msg))?;
            Ok(())
        };
        let parsed = match from_toml(&job.scenario_toml) {
            Ok(p) => p,
            Err(e) => return fail(e),
        };
        let Some(scheme) = Scheme::ALL.into_iter().find(|s| s.name() == job.scheme) else {
            return fail(format!("unknown scheme {:?}", job.scheme));
        };
        if self
            .store
            .transition(id, JobState::Running, None)?
            .is_none()
        {
            return Ok(());
        }
        self.changed();
        let obs = JobObserver::new(
            id,
            self.store.clone(),
            self.changes.clone(),
            token,
            self.time_limit,
        );
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            planner::plan(&parsed.scenario, scheme, &obs)
        }));
        match outcome {
            Ok(Ok(plan)) => {
                let text = match plan.to_json_string() {
                    Ok(t) => t,
                    Err(e) => return fail(e.to_string()),
                };
                obs.finish(plan.average_power_w, plan.lower_bound_w, plan.gap_to_bound);
                self.store.succeed(id, &text, plan.average_power_w)?;
            }
            Ok(Err(Error::Cancelled)) => match obs.stop_reason() {
                Some(StopReason::TimeLimit) => fail(format!(
                    "the job ran past its time limit of {} s",
                    self.time_limit.as_secs_f64()
                ))?,
                _ => {
                    self.store.transition(id, JobState::Cancelled, None)?;
                }
            },
            Ok(Err(e)) => fail(format!("{SCENARIO_NAME}: {e}"))?,
            Err(_) => fail("internal error: the planner panicked".into())?,
        }
        Ok(())
    }
}

/// One worker: its jobs run in a rayon pool of its own with its share of
/// the cores (cores / workers, at least one thread), so that parallel parts
/// of a solve never oversubscribe the machine when every worker is busy.
fn worker(jobs: &Jobs, rx: &Mutex<Receiver<String>>, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("plan-pool-{i}"))
        .build();
    loop {
        let next = match rx.lock() {
            Ok(r) => r.recv(),
            Err(_) => return,
        };
        let Ok(id) = next else {
            return; // the service is gone
        };
        let result = match &pool {
            Ok(p) => p.install(|| jobs.run(&id)),
            Err(_) => jobs.run(&id),
        };
        if let Err(e) = result {
            tracing::error!("job {id}: {e}");
        }
    }
}
