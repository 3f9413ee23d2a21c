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
