//! The OpenAPI 3 document of every `/v1` endpoint, generated from the
//! handlers' annotations (utoipa), served at `/v1/openapi.json`.

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

use super::api::{plans, scenarios, vehicles};
use super::error::ErrorBody;
use super::progress::JobProgress;
use super::schema::{AnyObject, SseEvent};
use super::store::{ActionRow, JobState};
use super::vehicles::{Position, VehicleView};

struct Bearer;

impl Modify for Bearer {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        let c = doc.components.get_or_insert_with(Default::default);
        c.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
    }
}

/// The document.
#[derive(OpenApi)]
#[openapi(
    info(title = "isac-planner service", description = "Plan jobs, their progress and results, and live vehicle links (shared/spec/service.md)."),
    paths(
        plans::create_plan, plans::list_plans, plans::get_plan, plans::plan_events,
        plans::delete_plan, plans::plan_json, plans::mission_plan, plans::mission_waypoints,
        plans::mission_json, plans::plot, scenarios::check_scenario, scenarios::plan_scenario,
        vehicles::list_vehicles, vehicles::get_vehicle, vehicles::vehicle_events_sse,
        vehicles::create_upload, vehicles::get_upload, vehicles::cancel_upload,
        vehicles::mission_start, vehicles::mission_clear,
    ),
    components(schemas(
        ErrorBody, JobState, JobProgress, ActionRow, Position, VehicleView, AnyObject, SseEvent,
        plans::CreatePlan, plans::Created, scenarios::CheckScenario, scenarios::ScenarioView, plans::PlanSummary, plans::PlanList, plans::JobView,
        vehicles::VehicleList, vehicles::CreateUpload, vehicles::ActionId,
    )),
    modifiers(&Bearer),
)]
pub struct ApiDoc;

/// The document as JSON text.
pub fn document() -> String {
    ApiDoc::openapi().to_json().unwrap_or_else(|_| "{}".into())
}
