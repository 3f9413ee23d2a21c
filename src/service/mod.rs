//! `isac-planner serve`: the planner as a long-running service
//! (`shared/spec/service.md`) on axum + tokio. Plan jobs go through a
//! bounded queue to solver threads ([`jobs`]) and report progress from the
//! planner's typed events ([`progress`]); jobs, events, results and vehicle
//! actions persist in SQLite ([`store`]); one task per vehicle owns its
//! MAVLink link ([`vehicle_task`]); every `/v1` endpoint is in the OpenAPI
//! document ([`openapi`]).
//!
//! Files, upstream first: [`clock`], [`store`], [`error`], [`input`]
//! (a request's scenario, parsed as the CLI parses it), [`progress`],
//! [`jobs`], [`vehicles`], [`vehicle_task`], [`state`], [`auth`] (token and
//! `Host` allow-list), [`sse`], [`schema`], [`api`], [`openapi`], [`page`], and this
//! file: the router and [`run`].
//!
//! Security defaults: loopback only unless `allow_remote`; every `/v1`
//! request needs the token of `DIR/token`; a foreign `Host` gets 421; no
//! CORS headers (browsers keep other origins out); bodies over 1 MB get 413.

pub mod api;
pub mod auth;
pub mod clock;
pub mod error;
pub mod input;
pub mod jobs;
pub mod openapi;
pub mod page;
pub mod progress;
pub mod schema;
pub mod sse;
pub mod state;
pub mod store;
pub mod vehicle_task;
pub mod vehicles;

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::DefaultBodyLimit;
use axum::http::{header, StatusCode};
use axum::response::IntoResponse;
use axum::routing::{get, post};
use axum::{middleware, Json, Router};

use self::auth::Guard;
use self::error::{ApiError, ServiceError};
use self::jobs::{Jobs, JobsConfig};
use self::state::AppState;
use self::store::sqlite::SqliteStore;
use self::store::Store;
use self::vehicles::{Vehicle, VehicleSpec};

/// The largest request body, bytes (1 MB).
pub const BODY_LIMIT: usize = 1 << 20;

/// How `serve` runs.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// Where to listen (port 0: a free one).
    pub listen: SocketAddr,
    /// Whether a non-loopback `listen` is allowed.
    pub allow_remote: bool,
    /// Host names allowed in `Host` besides the loopback ones.
    pub allow_hosts: Vec<String>,
    /// The data directory (token, SQLite store).
    pub data: PathBuf,
    /// The vehicles.
    pub vehicles: Vec<VehicleSpec>,
    /// The job queue.
    pub jobs: JobsConfig,
    /// `--tiles`: the page's tile server (none: the local metre grid only).
    pub tiles: Option<page::tiles::Tiles>,
}

/// Refuses a non-loopback address unless it is allowed.
pub fn check_listen(listen: &SocketAddr, allow_remote: bool) -> Result<(), ServiceError> {
    if listen.ip().is_loopback() || allow_remote {
        Ok(())
    } else {
        Err(ServiceError::Config(format!(
            "--listen {listen}: not a loopback address; the service is reachable from other \
             machines only with --allow-remote"
        )))
    }
}

/// The router: `/healthz`, `/`, and `/v1/…` behind the token; the `Host`
/// check and the body limit on everything.
pub fn router(state: AppState) -> Router {
    use api::{plans as p, scenarios, vehicles as v};
    let guard = state.guard.clone();
    let v1 = Router::new()
        .route("/v1/plans", post(p::create_plan).get(p::list_plans))
        .route("/v1/plans/{id}", get(p::get_plan).delete(p::delete_plan))
        .route("/v1/plans/{id}/events", get(p::plan_events))
        .route("/v1/plans/{id}/plan.json", get(p::plan_json))
        .route("/v1/plans/{id}/mission.plan", get(p::mission_plan))
        .route(
            "/v1/plans/{id}/mission.waypoints",
            get(p::mission_waypoints),
        )
        .route("/v1/plans/{id}/mission.json", get(p::mission_json))
        .route("/v1/plans/{id}/plots/{name}", get(p::plot))
        .route("/v1/plans/{id}/scenario", get(scenarios::plan_scenario))
        .route("/v1/scenarios/check", post(scenarios::check_scenario))
        .route("/v1/vehicles", get(v::list_vehicles))
        .route("/v1/vehicles/{name}", get(v::get_vehicle))
        .route("/v1/vehicles/{name}/events", get(v::vehicle_events_sse))
        .route("/v1/vehicles/{name}/uploads", post(v::create_upload))
        .route(
            "/v1/vehicles/{name}/uploads/{id}",
            get(v::get_upload).delete(v::cancel_upload),
        )
        .route("/v1/vehicles/{name}/mission/start", post(v::mission_start))
        .route("/v1/vehicles/{name}/mission/clear", post(v::mission_clear))
        .route("/v1/openapi.json", get(openapi_json))
        .route_layer(middleware::from_fn_with_state(
            guard.clone(),
            auth::require_token,
        ));
    Router::new()
        .route("/healthz", get(healthz))
        .route("/", get(page::index))
        .route("/page/{*path}", get(page::asset))
        .merge(v1)
        .fallback(not_found)
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(middleware::from_fn_with_state(guard, auth::check_host))
        .with_state(state)
}

async fn healthz() -> Json<serde_json::Value> {
    Json(serde_json::json!({ "ok": true }))
}

async fn not_found() -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, "no such endpoint")
}

async fn openapi_json() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "application/json")],
        openapi::document(),
    )
}

/// Runs the service until SIGINT or SIGTERM: opens the data directory (the
/// token, the store; jobs left running become `interrupted`), starts the
/// workers and the vehicle tasks, binds `listen` and calls `on_listening`
/// with the bound address once it accepts connections.
pub fn run(cfg: ServeConfig, on_listening: impl FnOnce(SocketAddr)) -> Result<(), ServiceError> {
    check_listen(&cfg.listen, cfg.allow_remote)?;
    let io = |what: String| move |source| ServiceError::Io { what, source };
    std::fs::create_dir_all(&cfg.data).map_err(io(format!("{}", cfg.data.display())))?;
    let token = auth::load_or_create_token(&cfg.data)
        .map_err(io(format!("{}", cfg.data.join("token").display())))?;
    let store: Arc<dyn Store> = Arc::new(SqliteStore::open(&cfg.data.join("service.sqlite"))?);
    let interrupted = store.interrupt_running()?;
    if !interrupted.is_empty() {
        tracing::warn!(
            "{} job(s) were running when the service stopped: interrupted",
            interrupted.len()
        );
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(io("tokio runtime".into()))?;
    rt.block_on(async move {
        let jobs = Jobs::start(store.clone(), cfg.jobs)?;
        let mut vehicles = BTreeMap::new();
        for spec in cfg.vehicles {
            let (v, rx) = Vehicle::new(spec, store.clone());
            tokio::spawn(vehicle_task::run_vehicle(v.clone(), rx));
            vehicles.insert(v.spec.name.clone(), v);
        }
        let mut hosts = cfg.allow_hosts;
        hosts.push(cfg.listen.ip().to_string());
        let state = AppState {
            store,
            jobs,
            vehicles: Arc::new(vehicles),
            guard: Arc::new(Guard { token, hosts }),
            page: Arc::new(page::PageConfig::new(cfg.tiles.as_ref())),
        };
        let listener = tokio::net::TcpListener::bind(cfg.listen)
            .await
            .map_err(io(format!("--listen {}", cfg.listen)))?;
        let addr = listener.local_addr().map_err(io("local address".into()))?;
        on_listening(addr);
        // Graceful: at the signal no new connection is taken and requests
        // in flight finish; event streams never end by themselves, so what
        // is still open after SHUTDOWN_GRACE is dropped.
        let signalled = Arc::new(tokio::sync::Notify::new());
        let on_signal = signalled.clone();
        let server = axum::serve(listener, router(state)).with_graceful_shutdown(async move {
            shutdown().await;
            on_signal.notify_one();
        });
        tokio::select! {
            served = server => served.map_err(io("serving".into())),
            () = async {
                signalled.notified().await;
                tokio::time::sleep(SHUTDOWN_GRACE).await;
            } => Ok(()),
        }
    })?;
    rt.shutdown_timeout(Duration::from_secs(1));
    Ok(())
}

/// How long `serve` waits at SIGINT/SIGTERM for open connections (an
/// event stream stays open until its client leaves) before it drops them.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(3);

/// Resolves at SIGINT or SIGTERM.
async fn shutdown() {
    let int = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(t) => t,
                Err(_) => return int.await.unwrap_or(()),
            };
        tokio::select! {
            _ = int => {},
            _ = term.recv() => {},
        }
    }
    #[cfg(not(unix))]
    let _ = int.await;
}
