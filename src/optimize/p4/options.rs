//! The options of P4's trust-region SCA.

use crate::optimize::conic::SolveSettings;

/// Options of P4's trust-region SCA.
#[derive(Debug, Clone)]
pub struct P4Options {
    /// Initial trust radius on each coordinate of q (m).
    pub trust_radius_m: f64,
    /// Stop when the trust radius falls below this (m).
    pub min_radius_m: f64,
    /// Largest number of P4 solves (accepted or rejected).
    pub max_steps: usize,
    /// Stop when an accepted step gains less than this, relative.
    pub rel_tol: f64,
    /// Clarabel's settings for every step.
    pub settings: SolveSettings,
    /// A fixed polyline (vertices in flight order, start to end) that every
    /// waypoint must stay on (baseline 1); None = free trajectory (Algorithm 1).
    pub path: Option<Vec<[f64; 2]>>,
}

impl Default for P4Options {
    fn default() -> Self {
        P4Options {
            trust_radius_m: 20.0,
            min_radius_m: 0.05,
            max_steps: 20,
            rel_tol: 1e-4,
            settings: SolveSettings::default(),
            path: None,
        }
    }
}
