//! The state every handler gets: the store, the job queue and the vehicles.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::extract::FromRef;

use super::auth::Guard;
use super::jobs::Jobs;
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
