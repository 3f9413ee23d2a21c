//! `GET /`: the operator's page (issue 17): the mission on a map, the job's
//! progress, the plan, the vehicles (`web/page/`, embedded by [`assets`]).
//! Opened as `/?token=TOKEN` it sets the token cookie the page's requests
//! and EventSource use (HttpOnly, SameSite=Strict). Every answer carries a
//! strict Content-Security-Policy: scripts, styles and requests only to this
//! origin, images also from the `--tiles` server ([`tiles`]), nothing else.

pub mod assets;
pub mod tiles;

use std::sync::Arc;

use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderName, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use self::tiles::Tiles;
use super::auth::{token_matches, Guard, COOKIE};
use super::error::ApiError;

/// `?token=`.
#[derive(Debug, Deserialize)]
pub struct PageQuery {
    /// The access token.
    pub token: Option<String>,
}

/// What the page is served with: its HTML (the tile template filled in)
/// and the Content-Security-Policy.
#[derive(Debug, Clone)]
pub struct PageConfig {
    /// The page's HTML.
    pub html: String,
    /// The `Content-Security-Policy` header's value.
    pub csp: String,
}

/// `&`, `<`, `>`, `"` and `'` as HTML entities.
fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

impl PageConfig {
    /// The page for an optional tile server.
    pub fn new(tiles: Option<&Tiles>) -> PageConfig {
        let template = tiles.map_or(String::new(), |t| escape_html(&t.template));
        let img = tiles.map_or(String::new(), |t| format!(" {}", t.csp_source));
        PageConfig {
            html: assets::INDEX.replace("__TILES__", &template),
            csp: format!(
                "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:{img}; \
                 connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
            ),
        }
    }
}

/// The headers every page answer carries.
fn secured(cfg: &PageConfig, content_type: &'static str, body: impl IntoResponse) -> Response {
    let mut r = body.into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    if let Ok(v) = HeaderValue::from_str(&cfg.csp) {
        h.insert(header::CONTENT_SECURITY_POLICY, v);
    }
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(
        HeaderName::from_static("cross-origin-resource-policy"),
        HeaderValue::from_static("same-origin"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

/// The page; with a right `?token=` also the cookie.
pub async fn index(
    State(g): State<Arc<Guard>>,
    State(cfg): State<Arc<PageConfig>>,
    q: Result<Query<PageQuery>, QueryRejection>,
) -> Response {
    let token = q.ok().and_then(|Query(q)| q.token);
    let html = "text/html; charset=utf-8";
    match token {
        Some(t) if token_matches(&g.token, &t) => {
            let cookie = format!("{COOKIE}={t}; Path=/; HttpOnly; SameSite=Strict");
            let mut r = secured(&cfg, html, cfg.html.clone());
            if let Ok(v) = HeaderValue::from_str(&cookie) {
                r.headers_mut().insert(header::SET_COOKIE, v);
            }
            r
        }
        Some(_) => ApiError::new(StatusCode::UNAUTHORIZED, "wrong token").into_response(),
        None => secured(&cfg, html, cfg.html.clone()),
    }
}

/// `GET /page/{*path}`: one embedded file, 404 for any other path.
pub async fn asset(
    State(cfg): State<Arc<PageConfig>>,
    path: Result<Path<String>, PathRejection>,
) -> Response {
    match path.ok().and_then(|Path(p)| assets::find(&p)) {
        Some(a) => secured(&cfg, a.content_type, a.bytes),
        None => ApiError::not_found("page file").into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csp_names_no_origin_but_the_tile_server() {
        let c = PageConfig::new(None);
        assert!(c.csp.contains("default-src 'none'"));
        assert!(c.csp.contains("img-src 'self' data:;"));
        assert!(!c.csp.contains("http"));
        assert!(c.html.contains("content=\"\""));
        let t = tiles::parse("https://{s}.t.example/{z}/{x}/{y}.png?a=1&b=2").unwrap();
        let c = PageConfig::new(Some(&t));
        assert!(c.csp.contains("img-src 'self' data: https://*.t.example;"));
        assert!(c.html.contains("{y}.png?a=1&amp;b=2"));
        assert_eq!(
            escape_html("<a href='x'>&\""),
            "&lt;a href=&#39;x&#39;&gt;&amp;&quot;"
        );
    }
}
