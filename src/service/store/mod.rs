//! What the service keeps: plan jobs with their events and results, and the
//! record of every upload, mission start and clear. The [`Store`] trait is
//! small on purpose, so that a store shared by several service instances
//! (PostgreSQL) can stand beside [`sqlite::SqliteStore`].

pub mod sqlite;

use serde::Serialize;

/// The state of a plan job (`shared/spec/service.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    /// Waiting for a worker.
    Queued,
    /// A worker is solving it.
    Running,
    /// Solved; its plan is stored.
    Succeeded,
    /// The planner failed (infeasible, solver failure, time limit).
    Failed,
    /// Cancelled by `DELETE` before it finished.
    Cancelled,
    /// The service died while it was running.
    Interrupted,
}

impl JobState {
    /// The name in the API and the store.
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Succeeded => "succeeded",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
            JobState::Interrupted => "interrupted",
        }
    }

    /// The state named `s` (as [`JobState::as_str`] writes it).
    pub fn parse(s: &str) -> Option<JobState> {
        [
            JobState::Queued,
            JobState::Running,
            JobState::Succeeded,
            JobState::Failed,
            JobState::Cancelled,
            JobState::Interrupted,
        ]
        .into_iter()
        .find(|j| j.as_str() == s)
    }

    /// Whether the job will not change any more.
    pub fn is_final(self) -> bool {
        !matches!(self, JobState::Queued | JobState::Running)
    }
}

/// A new job as `POST /v1/plans` stores it.
#[derive(Debug, Clone, PartialEq)]
pub struct NewJob {
    /// The job id.
    pub id: String,
    /// The scenario's `mission.name`.
    pub scenario_name: String,
    /// The scheme's name.
    pub scheme: String,
    /// The scenario as TOML text (what the worker parses again).
    pub scenario_toml: String,
    /// RFC 3339 UTC time of the request.
    pub created: String,
    /// The request's `Idempotency-Key`, when it had one.
    pub idempotency_key: Option<String>,
}

/// A stored job.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRow {
    /// The job as it was submitted.
    pub job: NewJob,
    /// Its state.
    pub state: JobState,
    /// The last progress object (JSON text).
    pub progress_json: String,
    /// Why it failed.
    pub error: Option<String>,
    /// The plan's average power, W, once succeeded.
    pub average_power_w: Option<f64>,
}

/// One stored event of a job's stream.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRow {
    /// The event's id within its job, from 1.
    pub seq: u64,
    /// `progress` or `state`.
    pub kind: String,
    /// The event's data (JSON text).
    pub data: String,
}

/// One upload, mission start or clear, as recorded.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ActionRow {
    /// The action's id (an upload's id).
    pub id: String,
    /// The vehicle's name.
    pub vehicle: String,
    /// `upload`, `start` or `clear`.
    pub kind: String,
    /// The plan uploaded (uploads only).
    pub plan: Option<String>,
    /// The uploaded mission's content hash (FNV-1a 64 of its `isac-mission/1` JSON, hex).
    pub content_hash: Option<String>,
    /// RFC 3339 UTC time it was requested.
    pub created: String,
    /// `queued`, `uploading`, `verifying`, `verified`, `done`, `failed`, `cancelled`.
    pub state: String,
    /// 0..1.
    pub progress: f64,
    /// Why it failed.
    pub error: Option<String>,
}

/// A store failure (an internal error of the service: 500).
#[derive(Debug, thiserror::Error)]
#[error("store: {0}")]
pub struct StoreError(pub String);

impl From<rusqlite::Error> for StoreError {
    fn from(e: rusqlite::Error) -> Self {
        StoreError(e.to_string())
    }
}

/// The result of a store call.
pub type StoreResult<T> = Result<T, StoreError>;

/// Where jobs, events and vehicle actions are kept. Every change of a job's
/// state or progress appends the matching event in the same transaction.
pub trait Store: Send + Sync {
    /// Inserts a queued job.
    fn insert_job(&self, job: &NewJob) -> StoreResult<()>;
    /// The job `id`.
    fn job(&self, id: &str) -> StoreResult<Option<JobRow>>;
    /// The job submitted with this `Idempotency-Key`.
    fn job_by_key(&self, key: &str) -> StoreResult<Option<String>>;
    /// Every job, oldest first.
    fn jobs(&self) -> StoreResult<Vec<JobRow>>;
    /// Moves a job that is not final yet to `to` (with `error`), appending a
    /// `state` event; `None` when the job was already final (or is gone).
    fn transition(&self, id: &str, to: JobState, error: Option<&str>) -> StoreResult<Option<u64>>;
    /// Stores a running job's plan and moves it to `succeeded`; `None` when it
    /// was no longer running (cancelled meanwhile).
    fn succeed(&self, id: &str, plan_json: &str, average_power_w: f64) -> StoreResult<Option<u64>>;
    /// Replaces a job's progress and appends a `progress` event.
    fn progress(&self, id: &str, progress_json: &str) -> StoreResult<u64>;
    /// The events of job `id` after event `after`, in order.
    fn events_after(&self, id: &str, after: u64) -> StoreResult<Vec<EventRow>>;
    /// The plan of a succeeded job (the exact text `plan --out` writes).
    fn plan_json(&self, id: &str) -> StoreResult<Option<String>>;
    /// Removes a job with its events and plan; whether it existed.
    fn delete_job(&self, id: &str) -> StoreResult<bool>;
    /// At start: every job left `running` becomes `interrupted`; returns them.
    fn interrupt_running(&self) -> StoreResult<Vec<String>>;
    /// The jobs still queued, oldest first.
    fn queued(&self) -> StoreResult<Vec<String>>;
    /// Inserts or replaces a vehicle action.
    fn put_action(&self, action: &ActionRow) -> StoreResult<()>;
    /// The action `id` of `vehicle`.
    fn action(&self, vehicle: &str, id: &str) -> StoreResult<Option<ActionRow>>;
}
