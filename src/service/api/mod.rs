//! The `/v1` handlers, thin: they check the request, call the store, the
//! job queue or a vehicle, and shape the answer. Extractor rejections become
//! `{"error": …}` answers with their status (an oversize body: 413).

pub mod plans;
pub mod scenarios;
pub mod vehicles;

use axum::extract::rejection::{JsonRejection, PathRejection, QueryRejection};
use axum::http::StatusCode;

use super::error::ApiError;

/// A rejected JSON body: its own status (413 over the limit, 415 without a
/// JSON content type), 400 for a body that does not fit the request type.
pub fn json_rejection(e: JsonRejection) -> ApiError {
    let status = match e.status() {
        StatusCode::UNPROCESSABLE_ENTITY => StatusCode::BAD_REQUEST,
        s => s,
    };
    ApiError::new(status, e.body_text())
}

/// A rejected query string: 400.
pub fn query_rejection(e: QueryRejection) -> ApiError {
    ApiError::bad_request(e.body_text())
}

/// A rejected path parameter: 400.
pub fn path_rejection(e: PathRejection) -> ApiError {
    ApiError::bad_request(e.body_text())
}
