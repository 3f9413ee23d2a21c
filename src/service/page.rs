//! `GET /`: the operator's page (a placeholder until the map page of the
//! follow-up issue). Opened as `/?token=TOKEN` it sets the token cookie the
//! page's requests and EventSource use (HttpOnly, SameSite=Strict).

use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use serde::Deserialize;

use super::auth::{token_matches, Guard, COOKIE};
use super::error::ApiError;

/// `?token=`.
#[derive(Debug, Deserialize)]
pub struct PageQuery {
    /// The access token.
    pub token: Option<String>,
}

const PAGE: &str = r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>isac-planner</title>
<meta name="viewport" content="width=device-width, initial-scale=1"></head>
<body><main><h1>isac-planner service</h1>
<p>The API is at <code>/v1</code> (<a href="/v1/openapi.json">OpenAPI</a>).</p>
</main></body></html>
"#;

/// The page; with a right `?token=` also the cookie.
pub async fn index(
    State(g): State<Arc<Guard>>,
    q: Result<Query<PageQuery>, QueryRejection>,
) -> Response {
    let token = q.ok().and_then(|Query(q)| q.token);
    match token {
        Some(t) if token_matches(&g.token, &t) => {
            let cookie = format!("{COOKIE}={t}; Path=/; HttpOnly; SameSite=Strict");
            ([(header::SET_COOKIE, cookie)], Html(PAGE)).into_response()
        }
        Some(_) => ApiError::new(StatusCode::UNAUTHORIZED, "wrong token").into_response(),
        None => Html(PAGE).into_response(),
    }
}
