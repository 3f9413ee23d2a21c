//! The plan file (`plan.json`, format `isac-plan/1`, see `shared/spec/plan-format.md`):
//! the one hand-over between the optimiser and everything after it.
//!
//! A plan holds enough to recompute every figure it states; [`crate::evaluate`](mod@crate::evaluate)
//! does exactly that.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::scenario::Origin;

/// The format tag every plan carries.
pub const PLAN_FORMAT: &str = "isac-plan/1";

/// A complex number as written in plan.json: `[re, im]`.
pub type ComplexPair = [f64; 2];

/// A whole plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// [`PLAN_FORMAT`].
    pub format: String,
    /// `[mission].name` of the scenario.
    pub scenario: String,
    /// `proposed`, `baseline1`, `baseline2` or `heuristic`.
    pub scheme: String,
    /// δt, s.
    pub slot_s: f64,
    /// H, m above home.
    pub altitude_m: f64,
    /// The scenario's origin: the anchor of the local frame on Earth.
    pub origin: Origin,
    /// q_I, the start (east, north m).
    pub start: [f64; 2],
    /// q_F, the end (east, north m).
    pub end: [f64; 2],
    /// (1/N) Σ_n [Σ_k ‖w_k\[n\]‖² + P(|v\[n\]|)] in W (the objective of P1).
    pub average_power_w: f64,
    /// (1/N) Σ_n P(|v\[n\]|), W.
    pub propulsion_power_w: f64,
    /// (1/N) Σ_n Σ_k ‖w_k\[n\]‖², W.
    pub transmit_power_w: f64,
    /// average_power_w × T.
    pub energy_j: f64,
    /// A proven lower bound on average_power_w for ANY feasible plan of the
    /// scenario (`crate::bound`, proof in the README). Always written by this
    /// tool; optional when read, since plan-format.md does not list it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_bound_w: Option<f64>,
    /// (average_power_w − lower_bound_w) / lower_bound_w, a fraction (0.01 = 1 % above the bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_to_bound: Option<f64>,
    /// Every constraint holds (the evaluator's verdict).
    pub feasible: bool,
    /// One line per violated constraint (`crate::evaluate::Violation`'s text).
    pub violations: Vec<String>,
    /// Wall time of the solve, s.
    pub solve_seconds: f64,
    /// The history of the objective.
    pub iterations: Vec<Iteration>,
    /// Per user of the scenario, in order.
    pub users: Vec<UserSummary>,
    /// Per target of the scenario, in order.
    pub targets: Vec<TargetSummary>,
    /// The N slots.
    pub slots: Vec<Slot>,
    /// How the plan was made: solver statuses, rank-one extraction, notes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<SolveReport>,
}

/// One round of the optimiser (the history of the objective).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// The objective after the round, W.
    pub objective_w: f64,
    /// Time since the start of the solve, s.
    pub seconds: f64,
    /// What the round did (`heuristic`, `P2`, `P4`, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<String>,
    /// Whether the round's result was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accepted: Option<bool>,
}

/// One user's figure in the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UserSummary {
    /// The user's name.
    pub name: String,
    /// Average rate (1/N) Σ_n log2(1 + SINR_k\[n\]) (C2).
    pub rate_bps_hz: f64,
}

/// One target's figures in the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetSummary {
    /// The target's name.
    pub name: String,
    /// Accumulated sensing SNR Γ_e (C4) in dB.
    pub snr_db: f64,
    /// Slot numbers n (1-based) in which this target is sensed.
    pub sensing_slots: Vec<usize>,
}

/// One time slot n = 1..N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Slot {
    /// n, 1-based.
    pub n: usize,
    /// q\[n−1\]: where the slot starts (its channel and sensing geometry).
    pub position: [f64; 2],
    /// v\[n\]: the slot's velocity; q\[n\] = q\[n−1\] + v\[n\]·δt.
    pub velocity: [f64; 2],
    /// The target sensed in the slot (α_e,n = 1), if any.
    pub sensing_target: Option<String>,
    /// Σ_k ‖w_k\[n\]‖² (+ ‖sensing beam‖²) in W.
    pub transmit_power_w: f64,
    /// P(|v\[n\]|) in W.
    pub propulsion_power_w: f64,
    /// K vectors w_k\[n\] of M complex entries, in √W.
    pub beamformers: Vec<Vec<ComplexPair>>,
    /// A dedicated sensing beam (baseline 2).
    #[serde(default)]
    pub sensing_beamformer: Option<Vec<ComplexPair>>,
}

/// Facts about the solve that are not recomputable figures.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Smallest λ₁/Tr(W) over all slots and users of the last SDP (1 = rank one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rank_one_worst_ratio: Option<f64>,
    /// The same over the solver's raw W before rank reduction (W carrying at
    /// least 1 % of their slot's largest trace).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raw_rank_one_worst_ratio: Option<f64>,
    /// Slots whose beamformers came from Gaussian randomisation.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub randomised_slots: Vec<usize>,
    /// Clarabel's own solve time summed over every solve of the plan, s
    /// (the rest of solve_seconds is problem assembly, evaluation, I/O).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver_seconds: Option<f64>,
    /// Clarabel statuses of the solves, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub solver_statuses: Vec<String>,
    /// Free-text notes (what was done and why).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl Plan {
    /// Reads and parses a plan file.
    pub fn from_path(path: &Path) -> Result<Plan> {
        let text = crate::util::read_to_string(path)?;
        let plan: Plan = serde_json::from_str(&text).map_err(|e| Error::BadPlan {
            path: path.to_path_buf(),
            message: format!("line {} column {}: {}", e.line(), e.column(), e),
        })?;
        if plan.format != PLAN_FORMAT {
            return Err(Error::BadPlan {
                path: path.to_path_buf(),
                message: format!(
                    "format is \"{}\", this tool reads \"{}\"",
                    plan.format, PLAN_FORMAT
                ),
            });
        }
        Ok(plan)
    }

    /// Number of slots N.
    pub fn n_slots(&self) -> usize {
        self.slots.len()
    }

    /// T = N·δt.
    pub fn duration_s(&self) -> f64 {
        self.slots.len() as f64 * self.slot_s
    }

    /// Writes the plan as pretty JSON, atomically (temporary file + rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        let text =
            serde_json::to_string_pretty(self).map_err(|e| Error::Internal(e.to_string()))?;
        Ok(crate::util::write_atomic(path, text.as_bytes())?)
    }
}
