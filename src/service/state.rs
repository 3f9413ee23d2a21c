//! The state every handler gets: the store, the job queue and the vehicles.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::extract::FromRef;

use super::auth::Guard;
use super::jobs::Jobs;
use super::page::PageConfig;
use super::store::Store;
use super::vehicles::Vehicle;

/// What the handlers share (cheap to clone).
#[derive(Clone)]
pub struct AppState {
    /// Jobs, events, results, vehicle actions.
    pub store: Arc<dyn Store>,
    /// The plan job queue.
    pub jobs: Arc<Jobs>,
    /// The vehicles by name.
    pub vehicles: Arc<BTreeMap<String, Arc<Vehicle>>>,
    /// The token and the `Host` allow-list.
    pub guard: Arc<Guard>,
    /// The page's HTML and Content-Security-Policy.
    pub page: Arc<PageConfig>,
}

impl FromRef<AppState> for Arc<PageConfig> {
    fn from_ref(s: &AppState) -> Arc<PageConfig> {
        s.page.clone()
    }
}

impl FromRef<AppState> for Arc<Guard> {
    fn from_ref(s: &AppState) -> Arc<Guard> {
        s.guard.clone()
    }
}

impl AppState {
    /// The vehicle `name`.
    pub fn vehicle(&self, name: &str) -> Option<&Arc<Vehicle>> {
        self.vehicles.get(name)
    }
}
