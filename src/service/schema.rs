//! OpenAPI schemas that no Rust type of the API carries.

use utoipa::openapi::{ObjectBuilder, RefOr, Schema};
use utoipa::{PartialSchema, ToSchema};

/// Any JSON object (the plan file, a QGroundControl `.plan`, `isac-mission/1`).
pub struct AnyObject;

impl PartialSchema for AnyObject {
    fn schema() -> RefOr<Schema> {
        RefOr::T(Schema::Object(ObjectBuilder::new().build()))
    }
}

impl ToSchema for AnyObject {}

/// One Server-Sent Event as the OpenAPI document describes a
/// `text/event-stream` answer: its id, its name and its data (JSON text).
#[derive(utoipa::ToSchema)]
pub struct SseEvent {
    /// The event id (`Last-Event-ID` replays after it).
    pub id: String,
    /// `progress` or `state` (a job); `telemetry`, `upload` or `mission` (a vehicle).
    pub event: String,
    /// The event's data, JSON text.
    pub data: String,
}
