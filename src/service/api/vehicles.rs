//! `/v1/vehicles`: the links the service holds, their events, uploads of a
//! job's plan (verified by readback), mission start and clear.

use axum::extract::rejection::{JsonRejection, PathRejection};
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::sse::{KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};

use super::{json_rejection, path_rejection};
use crate::mission::{build_mission, render, Autopilot, ExportFormat, Finish, MissionOptions};
use crate::plan::Plan;
use crate::service::clock::new_id;
use crate::service::error::{ApiError, ErrorBody};
use crate::service::schema::SseEvent;
use crate::service::sse::{last_event_id, vehicle_events};
use crate::service::state::AppState;
use crate::service::store::{ActionRow, JobState};
use crate::service::vehicles::{fnv1a64, new_action, Command, Vehicle, VehicleView};

/// `GET /v1/vehicles`.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct VehicleList {
    /// Every `--vehicle`, by name.
    pub vehicles: Vec<VehicleView>,
}

/// `POST /v1/vehicles/{name}/uploads`.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateUpload {
    /// The id of a succeeded plan job.
    pub plan: String,
    /// `ardupilot` or `px4` (default: what the vehicle announces, else ardupilot).
    #[schema(value_type = Option<String>)]
    pub autopilot: Option<Autopilot>,
    /// `hold` (default), `land` or `rtl`.
    #[schema(value_type = Option<String>)]
    pub finish: Option<Finish>,
}

/// The id of a new upload, start or clear.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct ActionId {
    /// Its id (`GET /v1/vehicles/{name}/uploads/{id}` for an upload).
    pub id: String,
}

fn vehicle_or_404<'a>(
    s: &'a AppState,
    name: &str,
) -> Result<&'a std::sync::Arc<Vehicle>, ApiError> {
    s.vehicle(name)
        .ok_or_else(|| ApiError::not_found(format!("vehicle {name:?}")))
}

fn connected(v: &Vehicle) -> Result<(), ApiError> {
    if v.view().connected {
        Ok(())
    } else {
        Err(ApiError::conflict(format!(
            "vehicle {:?} is not connected",
            v.spec.name
        )))
    }
}

/// Lists the vehicles.
#[utoipa::path(get, path = "/v1/vehicles", tag = "vehicles",
    responses((status = 200, body = VehicleList), (status = 401, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn list_vehicles(State(s): State<AppState>) -> Json<VehicleList> {
    Json(VehicleList {
        vehicles: s.vehicles.values().map(|v| v.view()).collect(),
    })
}

/// One vehicle: link state, heartbeat age, position, mission count.
#[utoipa::path(get, path = "/v1/vehicles/{name}", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name")),
    responses((status = 200, body = VehicleView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn get_vehicle(
    State(s): State<AppState>,
    name: Result<Path<String>, PathRejection>,
) -> Result<Json<VehicleView>, ApiError> {
    let Path(name) = name.map_err(path_rejection)?;
    Ok(Json(vehicle_or_404(&s, &name)?.view()))
}

/// The vehicle's events (`telemetry`, `upload`, `mission`) as Server-Sent Events.
#[utoipa::path(get, path = "/v1/vehicles/{name}/events", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name"),
        ("Last-Event-ID" = Option<String>, Header, description = "replay the kept events after this one")),
    responses((status = 200, content_type = "text/event-stream", body = SseEvent), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn vehicle_events_sse(
    State(s): State<AppState>,
    headers: HeaderMap,
    name: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let Path(name) = name.map_err(path_rejection)?;
    let v = vehicle_or_404(&s, &name)?;
    let (rx, past) = v.subscribe(last_event_id(&headers));
    Ok(Sse::new(vehicle_events(rx, past))
        .keep_alive(KeepAlive::default())
        .into_response())
}

/// Uploads a succeeded job's plan as a mission, verified by readback.
#[utoipa::path(post, path = "/v1/vehicles/{name}/uploads", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name")),
    request_body = CreateUpload,
    responses((status = 202, body = ActionId), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, description = "plan not succeeded or vehicle not connected", body = ErrorBody),
        (status = 413, body = ErrorBody), (status = 415, body = ErrorBody), (status = 503, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn create_upload(
    State(s): State<AppState>,
    name: Result<Path<String>, PathRejection>,
    body: Result<Json<CreateUpload>, JsonRejection>,
) -> Result<Response, ApiError> {
    let Path(name) = name.map_err(path_rejection)?;
    let v = vehicle_or_404(&s, &name)?;
    let Json(body) = body.map_err(json_rejection)?;
    let job = s
        .store
        .job(&body.plan)?
        .ok_or_else(|| ApiError::not_found(format!("plan {:?}", body.plan)))?;
    if job.state != JobState::Succeeded {
        return Err(ApiError::conflict(format!(
            "plan {:?} is {}, not succeeded",
            body.plan,
            job.state.as_str()
        )));
    }
    connected(v)?;
    let text = s.store.plan_json(&body.plan)?.unwrap_or_default();
    let plan: Plan = serde_json::from_str(&text)
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    let flavor = v.live.lock().ok().and_then(|l| l.flavor);
    let opts = MissionOptions {
        finish: body.finish.unwrap_or_default(),
        ..MissionOptions::for_autopilot(body.autopilot.or(flavor).unwrap_or(Autopilot::Ardupilot))
    };
    let mission = build_mission(&plan, &opts).map_err(|e| ApiError::conflict(e.to_string()))?;
    let file =
        render(&mission, ExportFormat::Json).map_err(|e| ApiError::conflict(e.to_string()))?;
    let id = new_id();
    let action = ActionRow {
        plan: Some(body.plan.clone()),
        content_hash: Some(fnv1a64(file.as_bytes())),
        ..new_action(&id, &name, "upload")
    };
    let cmd = Command::Upload {
        id: id.clone(),
        mission: Box::new(mission),
    };
    request(v, action, cmd, id)
}

fn request(v: &Vehicle, action: ActionRow, cmd: Command, id: String) -> Result<Response, ApiError> {
    if !v.request(action, cmd) {
        return Err(ApiError {
            retry_after: Some(2),
            ..ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "the vehicle's command queue is full",
            )
        });
    }
    Ok((StatusCode::ACCEPTED, Json(ActionId { id })).into_response())
}

/// An upload's state and progress.
#[utoipa::path(get, path = "/v1/vehicles/{name}/uploads/{id}", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name"), ("id" = String, Path, description = "upload id")),
    responses((status = 200, body = ActionRow), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn get_upload(
    State(s): State<AppState>,
    p: Result<Path<(String, String)>, PathRejection>,
) -> Result<Json<ActionRow>, ApiError> {
    let Path((name, id)) = p.map_err(path_rejection)?;
    vehicle_or_404(&s, &name)?;
    s.store
        .action(&name, &id)?
        .map(Json)
        .ok_or_else(|| ApiError::not_found(format!("upload {id:?}")))
}

/// Cancels a queued or running upload.
#[utoipa::path(delete, path = "/v1/vehicles/{name}/uploads/{id}", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name"), ("id" = String, Path, description = "upload id")),
    responses((status = 202, description = "cancelling"), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, description = "already finished", body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn cancel_upload(
    State(s): State<AppState>,
    p: Result<Path<(String, String)>, PathRejection>,
) -> Result<StatusCode, ApiError> {
    let Path((name, id)) = p.map_err(path_rejection)?;
    let v = vehicle_or_404(&s, &name)?;
    if s.store.action(&name, &id)?.is_none() {
        return Err(ApiError::not_found(format!("upload {id:?}")));
    }
    if v.cancel(&id) {
        Ok(StatusCode::ACCEPTED)
    } else {
        Err(ApiError::conflict(format!("upload {id:?} has finished")))
    }
}

/// Arms the vehicle, selects the mission mode and starts the mission.
#[utoipa::path(post, path = "/v1/vehicles/{name}/mission/start", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name")),
    responses((status = 202, body = ActionId), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 503, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn mission_start(
    State(s): State<AppState>,
    name: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    mission_command(&s, name, "start", |id| Command::Start { id })
}

/// Clears the vehicle's mission.
#[utoipa::path(post, path = "/v1/vehicles/{name}/mission/clear", tag = "vehicles",
    params(("name" = String, Path, description = "the --vehicle name")),
    responses((status = 202, body = ActionId), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 503, body = ErrorBody)),
    security(("bearer" = [])))]
pub async fn mission_clear(
    State(s): State<AppState>,
    name: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    mission_command(&s, name, "clear", |id| Command::Clear { id })
}

/// A mission command (`kind` "start" or "clear") for the vehicle named in
/// the path: recorded as an action and handed to its link task.
fn mission_command(
    s: &AppState,
    name: Result<Path<String>, PathRejection>,
    kind: &str,
    command: impl FnOnce(String) -> Command,
) -> Result<Response, ApiError> {
    let Path(name) = name.map_err(path_rejection)?;
    let v = vehicle_or_404(s, &name)?;
    connected(v)?;
    let id = new_id();
    request(v, new_action(&id, &name, kind), command(id.clone()), id)
}
