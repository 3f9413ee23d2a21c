//! Who may talk to the service: the access token in `DIR/token` (made at
//! first start, mode 0600), checked in constant time from an `Authorization:
//! Bearer` header or the page's cookie, and the `Host` allow-list that keeps
//! a DNS-rebinding page from reaching a loopback service.

use std::io::Write;
use std::net::IpAddr;
use std::path::Path;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use rand::RngCore;
use subtle::ConstantTimeEq;

use super::error::ApiError;

/// The cookie `GET /?token=…` sets for the page's requests.
pub const COOKIE: &str = "isac_token";

/// The token of `DIR/token`, created (32 random bytes as hex, mode 0600)
/// when the file does not exist.
pub fn load_or_create_token(dir: &Path) -> std::io::Result<String> {
    let path = dir.join("token");
    match std::fs::read_to_string(&path) {
        Ok(t) if !t.trim().is_empty() => return Ok(t.trim().to_string()),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    let mut b = [0u8; 32];
    rand::rngs::OsRng.fill_bytes(&mut b);
    let token: String = b.iter().map(|x| format!("{x:02x}")).collect();
    let mut opts = std::fs::OpenOptions::new();
    opts.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(0o600);
    }
    let mut f = opts.open(&path)?;
    writeln!(f, "{token}")?;
    Ok(token)
}

/// Constant-time equality of the token and what a request offers.
pub fn token_matches(expected: &str, offered: &str) -> bool {
    expected.as_bytes().ct_eq(offered.as_bytes()).into()
}

/// The token a request offers: `Authorization: Bearer T`, else the cookie.
pub fn offered_token(headers: &HeaderMap) -> Option<String> {
    if let Some(v) = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
    {
        return v.strip_prefix("Bearer ").map(|t| t.trim().to_string());
    }
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .find_map(|c| {
            c.trim()
                .strip_prefix(COOKIE)?
                .strip_prefix('=')
                .map(str::to_string)
        })
}

/// The host part of a `Host` header (`[::1]:8080` → `::1`, `a:1` → `a`).
pub fn host_name(host: &str) -> &str {
    if let Some(rest) = host.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    match host.rsplit_once(':') {
        Some((h, port)) if port.chars().all(|c| c.is_ascii_digit()) => h,
        _ => host,
    }
}

/// What the guard allows.
#[derive(Debug, Clone)]
pub struct Guard {
    /// The access token.
    pub token: String,
    /// Host names allowed besides the loopback ones (`localhost`, any
    /// loopback address): the listen address and `--allow-host` names.
    pub hosts: Vec<String>,
}

impl Guard {
    /// Whether a request with this `Host` header may be answered.
    pub fn host_allowed(&self, host: &str) -> bool {
        let name = host_name(host).to_ascii_lowercase();
        if name == "localhost" || name.ends_with(".localhost") {
            return true;
        }
        if name.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback()) {
            return true;
        }
        self.hosts.iter().any(|h| h.eq_ignore_ascii_case(&name))
    }
}

/// Refuses a foreign `Host` with 421 (every route).
pub async fn check_host(State(g): State<Arc<Guard>>, req: Request, next: Next) -> Response {
    let host = req
        .headers()
        .get(header::HOST)
        .and_then(|v| v.to_str().ok())
        .or_else(|| req.uri().authority().map(|a| a.as_str()))
        .unwrap_or("");
    if !g.host_allowed(host) {
        return ApiError::new(
            StatusCode::MISDIRECTED_REQUEST,
            format!("host {host:?} is not served here"),
        )
        .into_response();
    }
    next.run(req).await
}

/// Refuses a `/v1` request without the right token with 401.
pub async fn require_token(State(g): State<Arc<Guard>>, req: Request, next: Next) -> Response {
    match offered_token(req.headers()) {
        Some(t) if token_matches(&g.token, &t) => next.run(req).await,
        Some(_) => ApiError::new(StatusCode::UNAUTHORIZED, "wrong token").into_response(),
        None => ApiError::new(
            StatusCode::UNAUTHORIZED,
            "missing token: send Authorization: Bearer TOKEN (the token is in DIR/token)",
        )
        .into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_and_hosts() {
        assert!(token_matches("abc", "abc"));
        assert!(!token_matches("abc", "abd"));
        assert!(!token_matches("abc", "ab"));
        assert_eq!(host_name("[::1]:8080"), "::1");
        assert_eq!(host_name("127.0.0.1:80"), "127.0.0.1");
        assert_eq!(host_name("example.org"), "example.org");
        let g = Guard {
            token: "t".into(),
            hosts: vec!["10.1.2.3".into()],
        };
        assert!(g.host_allowed("localhost:1234"));
        assert!(g.host_allowed("127.0.0.2:1"));
        assert!(g.host_allowed("[::1]:9"));
        assert!(g.host_allowed("10.1.2.3:8080"));
        assert!(!g.host_allowed("evil.example:8080"));
        assert!(!g.host_allowed(""));
        let mut h = HeaderMap::new();
        h.insert(header::COOKIE, "a=b; isac_token=xyz".parse().unwrap());
        assert_eq!(offered_token(&h).as_deref(), Some("xyz"));
        h.insert(header::AUTHORIZATION, "Bearer qq".parse().unwrap());
        assert_eq!(offered_token(&h).as_deref(), Some("qq"));
    }

    #[test]
    fn the_token_file_is_private_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let t = load_or_create_token(dir.path()).unwrap();
        assert_eq!(t.len(), 64);
        assert_eq!(load_or_create_token(dir.path()).unwrap(), t);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(dir.path().join("token"))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
        }
    }
}
