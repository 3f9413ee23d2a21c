//! `/v1/plans`: submit a scenario, follow the job, read its plan, mission
//! files and plots, cancel or remove it.

use std::path::Path as FsPath;

use axum::body::Body;
use axum::extract::rejection::{JsonRejection, PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{json_rejection, path_rejection, query_rejection};
use crate::figures::plan_plots::write_plan_plots;
use crate::mission::{build_mission, render, Autopilot, ExportFormat, Finish, MissionOptions};
use crate::plan::Plan;
use crate::scheme::Scheme;
use crate::service::clock::{new_id, now_rfc3339};
use crate::service::error::{ApiError, ErrorBody};
use crate::service::input::{from_json, from_toml, ParsedScenario};
use crate::service::jobs::{Cancel, Submitted};
use crate::service::progress::JobProgress;
use crate::service::schema::{AnyObject, SseEvent};
use crate::service::sse::{job_events, last_event_id};
use crate::service::state::AppState;
use crate::service::store::{JobRow, JobState, NewJob};

/// `POST /v1/plans`.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreatePlan {
    /// The scenario as TOML (`missions/*.toml`).
    pub scenario_toml: Option<String>,
    /// Or the same structure as JSON.
    #[schema(value_type = Option<Object>)]
    pub scenario: Option<Value>,
    /// `proposed` (default), `baseline1`, `baseline2`, `heuristic`, `best`.
    pub scheme: Option<String>,
}

/// A job's id and state (the answer to `POST /v1/plans`).
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct Created {
    /// The job id.
    pub id: String,
    /// Its state.
    pub state: JobState,
}

/// One job of `GET /v1/plans`.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct PlanSummary {
    /// The job id.
    pub id: String,
    /// Its state.
    pub state: JobState,
    /// The scenario's `mission.name`.
    pub scenario: String,
    /// The scheme.
    pub scheme: String,
    /// When it was submitted (RFC 3339 UTC).
    pub created: String,
}

/// `GET /v1/plans`.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct PlanList {
    /// Every job, oldest first.
    pub plans: Vec<PlanSummary>,
}

/// `GET /v1/plans/{id}`.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct JobView {
    /// The job id.
    pub id: String,
    /// Its state.
    pub state: JobState,
    /// Progress from the planner's events.
    #[schema(value_type = JobProgress)]
    pub progress: Value,
    /// Why it failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The plan's average power, W, once succeeded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub average_power_w: Option<f64>,
    /// The scenario's `mission.name`.
    pub scenario: String,
    /// The scheme.
    pub scheme: String,
    /// When it was submitted (RFC 3339 UTC).
    pub created: String,
}

/// `?autopilot=&finish=` of the mission files.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
pub struct MissionQuery {
    /// `ardupilot` (default) or `px4`.
    #[param(value_type = Option<String>)]
    pub autopilot: Option<Autopilot>,
    /// `hold` (default), `land` or `rtl`.
    #[param(value_type = Option<String>)]
    pub finish: Option<Finish>,
}

fn summary(r: &JobRow) -> PlanSummary {
    PlanSummary {
        id: r.job.id.clone(),
        state: r.state,
        scenario: r.job.scenario_name.clone(),
        scheme: r.job.scheme.clone(),
        created: r.job.created.clone(),
    }
}

fn scheme_of(name: Option<&str>) -> Result<Scheme, ApiError> {
    let name = name.unwrap_or("proposed");
    Scheme::ALL
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| {
            ApiError::bad_request(format!(
                "unknown scheme {name:?} (proposed, baseline1, baseline2, heuristic or best)"
            ))
        })
}

fn parse_scenario(body: &CreatePlan) -> Result<ParsedScenario, ApiError> {
    match (&body.scenario_toml, &body.scenario) {
        (Some(t), None) => from_toml(t),
        (None, Some(v)) => from_json(v),
        _ => Err("give the scenario as exactly one of scenario_toml or scenario".into()),
    }
    .map_err(ApiError::bad_request)
}

fn accepted(id: &str, state: JobState) -> Response {
    let mut r = (
        StatusCode::ACCEPTED,
        Json(Created {
            id: id.into(),
            state,
        }),
    )
        .into_response();
    if let Ok(v) = format!("/v1/plans/{id}").parse() {
        r.headers_mut().insert(header::LOCATION, v);
    }
    r
}

fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    match headers.get("idempotency-key") {
        None => Ok(None),
        Some(v) => match v.to_str() {
            Ok(k) if !k.is_empty() && k.len() <= 200 => Ok(Some(k.to_string())),
            _ => Err(ApiError::bad_request(
                "Idempotency-Key must be 1 to 200 visible ASCII characters",
            )),
        },
    }
}

/// Submits a plan job.
#[utoipa::path(post, path = "/v1/plans", tag = "plans",
    request_body = CreatePlan,
    params(("Idempotency-Key" = Option<String>, Header, description = "a retried POST with the same key returns the same job")),
    responses(
        (status = 202, description = "queued", body = Created,
            headers(("Location" = String, description = "/v1/plans/{id}"))),
        (status = 400, description = "bad scenario (the CLI's message)", body = ErrorBody),
        (status = 401, description = "no or wrong token", body = ErrorBody),
        (status = 413, description = "body over 1 MB", body = ErrorBody),
        (status = 415, description = "not JSON", body = ErrorBody),
        (status = 503, description = "queue full", body = ErrorBody,
            headers(("Retry-After" = String, description = "seconds"))),
    ),
    security(("bearer" = [])))]
pub async fn create_plan(
    State(s): State<AppState>,
    headers: HeaderMap,
    body: Result<Json<CreatePlan>, JsonRejection>,
) -> Result<Response, ApiError> {
    let Json(body) = body.map_err(json_rejection)?;
    let key = idempotency_key(&headers)?;
    if let Some(k) = &key {
        if let Some(id) = s.store.job_by_key(k)? {
            let state = s.store.job(&id)?.map_or(JobState::Queued, |j| j.state);
            return Ok(accepted(&id, state));
        }
    }
    let scheme = scheme_of(body.scheme.as_deref())?;
    let parsed = parse_scenario(&body)?;
    let job = NewJob {
        id: new_id(),
        scenario_name: parsed.scenario.mission.name.clone(),
        scheme: scheme.name().into(),
        scenario_toml: parsed.toml,
        created: now_rfc3339(),
        idempotency_key: key.clone(),
    };
    let jobs = s.jobs.clone();
    let submitted = tokio::task::spawn_blocking(move || jobs.submit(&job))
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    match submitted {
        Ok(Submitted::Queued(id)) => Ok(accepted(&id, JobState::Queued)),
        Ok(Submitted::QueueFull) => Err(ApiError {
            retry_after: Some(5),
            ..ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "the job queue is full; retry later",
            )
        }),
        // The same key raced in: answer with the job it made.
        Err(e) => match key.map(|k| s.store.job_by_key(&k)) {
            Some(Ok(Some(id))) => Ok(accepted(&id, JobState::Queued)),
            _ => Err(e.into()),
        },
    }
}

/// Lists the jobs.
#[utoipa::path(get, path = "/v1/plans", tag = "plans",
    responses((status = 200, body = PlanList), (status = 401, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn list_plans(State(s): State<AppState>) -> Result<Json<PlanList>, ApiError> {
    let plans = s.store.jobs()?.iter().map(summary).collect();
    Ok(Json(PlanList { plans }))
}

fn job_or_404(s: &AppState, id: &str) -> Result<JobRow, ApiError> {
    s.store
        .job(id)?
        .ok_or_else(|| ApiError::not_found(format!("plan {id:?}")))
}

/// One job: state, progress, error, average power.
#[utoipa::path(get, path = "/v1/plans/{id}", tag = "plans",
    params(("id" = String, Path, description = "job id")),
    responses((status = 200, body = JobView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn get_plan(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Json<JobView>, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    let r = job_or_404(&s, &id)?;
    let sum = summary(&r);
    Ok(Json(JobView {
        id: sum.id,
        state: r.state,
        progress: serde_json::from_str(&r.progress_json).unwrap_or(Value::Null),
        error: r.error,
        average_power_w: r.average_power_w,
        scenario: sum.scenario,
        scheme: sum.scheme,
        created: sum.created,
    }))
}

/// The job's events as Server-Sent Events, to its final state.
#[utoipa::path(get, path = "/v1/plans/{id}/events", tag = "plans",
    params(("id" = String, Path, description = "job id"),
        ("Last-Event-ID" = Option<String>, Header, description = "replay after this event")),
    responses((status = 200, description = "`event: progress` and `event: state`, each with an id", content_type = "text/event-stream", body = SseEvent),
        (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn plan_events(
    State(s): State<AppState>,
    headers: HeaderMap,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    job_or_404(&s, &id)?;
    let after = last_event_id(&headers).unwrap_or(0);
    let stream = job_events(s.store.clone(), s.jobs.changes(), id, after);
    Ok(Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response())
}

/// Cancels a queued or running job (202), or removes a finished one (204).
#[utoipa::path(delete, path = "/v1/plans/{id}", tag = "plans",
    params(("id" = String, Path, description = "job id")),
    responses((status = 202, description = "cancelled"), (status = 204, description = "removed"),
        (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn delete_plan(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<StatusCode, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    match s.jobs.cancel(&id)? {
        Cancel::Cancelled => Ok(StatusCode::ACCEPTED),
        Cancel::Removed => Ok(StatusCode::NO_CONTENT),
        Cancel::NotFound => Err(ApiError::not_found(format!("plan {id:?}"))),
    }
}

/// The plan text of a succeeded job and the job.
fn plan_text(s: &AppState, id: &str) -> Result<(JobRow, String), ApiError> {
    let r = job_or_404(s, id)?;
    if r.state != JobState::Succeeded {
        return Err(ApiError::conflict(format!(
            "plan {id:?} is {}, not succeeded",
            r.state.as_str()
        )));
    }
    let text = s
        .store
        .plan_json(id)?
        .ok_or_else(|| ApiError::conflict(format!("plan {id:?} has no plan stored")))?;
    Ok((r, text))
}

fn typed(content_type: &'static str, body: impl Into<Body>) -> Response {
    ([(header::CONTENT_TYPE, content_type)], body.into()).into_response()
}

/// The plan, exactly as `plan --out` writes it.
#[utoipa::path(get, path = "/v1/plans/{id}/plan.json", tag = "plans",
    params(("id" = String, Path, description = "job id")),
    responses((status = 200, body = AnyObject), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, description = "not succeeded", body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn plan_json(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    let (_, text) = plan_text(&s, &id)?;
    Ok(typed("application/json", text))
}

fn mission_file(
    s: &AppState,
    id: &str,
    q: Result<Query<MissionQuery>, QueryRejection>,
    format: ExportFormat,
) -> Result<String, ApiError> {
    let Query(q) = q.map_err(query_rejection)?;
    let (_, text) = plan_text(s, id)?;
    let plan: Plan = serde_json::from_str(&text)
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    let autopilot = q.autopilot.unwrap_or(Autopilot::Ardupilot);
    let opts = MissionOptions {
        finish: q.finish.unwrap_or_default(),
        ..MissionOptions::for_autopilot(autopilot)
    };
    let m = build_mission(&plan, &opts).map_err(|e| ApiError::conflict(e.to_string()))?;
    render(&m, format).map_err(|e| ApiError::conflict(e.to_string()))
}

/// The mission as a QGroundControl `.plan` (the same bytes as `export --format plan`).
#[utoipa::path(get, path = "/v1/plans/{id}/mission.plan", tag = "missions",
    params(("id" = String, Path, description = "job id"), MissionQuery),
    responses((status = 200, body = AnyObject), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn mission_plan(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<MissionQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    let text = mission_file(&s, &id, q, ExportFormat::Plan)?;
    Ok(typed("application/json", text))
}

/// The mission as a `QGC WPL 110` file (the same bytes as `export --format wpl`).
#[utoipa::path(get, path = "/v1/plans/{id}/mission.waypoints", tag = "missions",
    params(("id" = String, Path, description = "job id"), MissionQuery),
    responses((status = 200, content_type = "text/plain", body = String), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn mission_waypoints(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<MissionQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    let text = mission_file(&s, &id, q, ExportFormat::Wpl)?;
    Ok(typed("text/plain; charset=utf-8", text))
}

/// The mission items as `isac-mission/1` JSON (the same bytes as `export --format json`).
#[utoipa::path(get, path = "/v1/plans/{id}/mission.json", tag = "missions",
    params(("id" = String, Path, description = "job id"), MissionQuery),
    responses((status = 200, body = AnyObject), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn mission_json(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<MissionQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    let text = mission_file(&s, &id, q, ExportFormat::Json)?;
    Ok(typed("application/json", text))
}

/// The names of `plots/{name}.svg` (the plots of `plan --plots`).
pub const PLOTS: [&str; 3] = ["trajectory", "speed-power", "transmit-power"];

/// One plot of the plan as SVG: `trajectory`, `speed-power`, `transmit-power`.
#[utoipa::path(get, path = "/v1/plans/{id}/plots/{name}", tag = "plans",
    params(("id" = String, Path, description = "job id"),
        ("name" = String, Path, description = "trajectory.svg, speed-power.svg or transmit-power.svg")),
    responses((status = 200, content_type = "image/svg+xml", body = String), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn plot(
    State(s): State<AppState>,
    p: Result<Path<(String, String)>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path((id, name)) = p.map_err(path_rejection)?;
    let stem = name
        .strip_suffix(".svg")
        .filter(|n| PLOTS.contains(n))
        .ok_or_else(|| ApiError::not_found(format!("plot {name:?}")))?
        .to_string();
    let (row, text) = plan_text(&s, &id)?;
    let svg = tokio::task::spawn_blocking(move || draw(&row.job.scenario_toml, &text, &stem))
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))??;
    Ok(typed("image/svg+xml", svg))
}

fn draw(scenario_toml: &str, plan_text: &str, stem: &str) -> Result<String, ApiError> {
    let internal = |e: String| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e);
    let sc = from_toml(scenario_toml).map_err(internal)?.scenario;
    let plan: Plan = serde_json::from_str(plan_text).map_err(|e| internal(e.to_string()))?;
    let dir = tempfile::tempdir().map_err(|e| internal(e.to_string()))?;
    write_plan_plots(&sc, &plan, dir.path(), "plan").map_err(|e| internal(e.to_string()))?;
    let path = dir.path().join(format!("plan-{stem}.svg"));
    std::fs::read_to_string(FsPath::new(&path)).map_err(|e| internal(e.to_string()))
}
