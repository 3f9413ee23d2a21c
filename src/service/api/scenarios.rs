//! The scenario as the page edits it: `POST /v1/scenarios/check` parses and
//! validates a scenario exactly as `check` does (the CLI's message on a bad
//! one) and answers its structure as JSON; `GET /v1/plans/{id}/scenario`
//! answers a job's stored scenario the same way (`/?token=…#plan=ID` opens
//! a job with its users and targets on the map).

use axum::extract::rejection::{JsonRejection, PathRejection};
use axum::extract::{Path, State};
use axum::Json;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{json_rejection, path_rejection};
use crate::service::error::{ApiError, ErrorBody};
use crate::service::input::{from_json, from_toml, ParsedScenario};
use crate::service::state::AppState;

/// `POST /v1/scenarios/check`: exactly one of the two forms.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckScenario {
    /// The scenario as TOML (`missions/*.toml`).
    pub scenario_toml: Option<String>,
    /// Or the same structure as JSON.
    #[schema(value_type = Option<Object>)]
    pub scenario: Option<Value>,
}

/// A validated scenario as JSON with the TOML's structure.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct ScenarioView {
    /// `[mission]`, `[origin]`, `[uav]`, …, `[[users]]`, `[[targets]]`.
    #[schema(value_type = Object)]
    pub scenario: Value,
    /// N = T / δt.
    pub slots: usize,
}

/// The JSON form of a parsed scenario's TOML text.
fn view(parsed: &ParsedScenario) -> Result<ScenarioView, ApiError> {
    let scenario: Value = toml::from_str(&parsed.toml)
        .map_err(|e| ApiError::bad_request(format!("scenario.toml: {e}")))?;
    Ok(ScenarioView {
        scenario,
        slots: parsed.scenario.n_slots(),
    })
}

/// Validates a scenario as `check` does and answers it as JSON.
#[utoipa::path(post, path = "/v1/scenarios/check", tag = "plans",
    request_body = CheckScenario,
    responses(
        (status = 200, description = "valid", body = ScenarioView),
        (status = 400, description = "bad scenario (the CLI's message)", body = ErrorBody),
        (status = 401, description = "no or wrong token", body = ErrorBody),
        (status = 413, description = "body over 1 MB", body = ErrorBody),
        (status = 415, description = "not JSON", body = ErrorBody),
    ),
    security(("bearer" = [])))]
pub async fn check_scenario(
    body: Result<Json<CheckScenario>, JsonRejection>,
) -> Result<Json<ScenarioView>, ApiError> {
    let Json(body) = body.map_err(json_rejection)?;
    let parsed = match (&body.scenario_toml, &body.scenario) {
        (Some(t), None) => from_toml(t),
        (None, Some(v)) => from_json(v),
        _ => Err("give the scenario as exactly one of scenario_toml or scenario".into()),
    }
    .map_err(ApiError::bad_request)?;
    view(&parsed).map(Json)
}

/// A job's scenario as JSON.
#[utoipa::path(get, path = "/v1/plans/{id}/scenario", tag = "plans",
    params(("id" = String, Path, description = "job id")),
    responses((status = 200, body = ScenarioView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn plan_scenario(
    State(s): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Json<ScenarioView>, ApiError> {
    let Path(id) = id.map_err(path_rejection)?;
    let job = s
        .store
        .job(&id)?
        .ok_or_else(|| ApiError::not_found(format!("plan {id:?}")))?;
    let parsed = from_toml(&job.job.scenario_toml).map_err(ApiError::bad_request)?;
    view(&parsed).map(Json)
}
