//! isac-planner: energy-aware trajectory and beamforming planner for UAV-enabled
//! integrated sensing and communication (ISAC), from the optimiser to the
//! MAVLink mission on the vehicle.
//!
//! Data flows one way; a module uses only what is upstream of it (the
//! README's "Architecture" section, enforced by `tests/it/architecture.rs`):
//!
//! 0. [`util`], [`scheme`] — I/O helpers, the [`Scheme`] enum;
//! 1. [`observe`] — progress events and cancellation ([`Observer`]);
//! 2. [`scenario`] — the scenario file;
//! 3. [`error`] — the core [`Error`] (typed solver outcomes, [`Error::Cancelled`]);
//! 4. [`model`] — the paper's channel, sensing and propulsion models;
//! 5. [`bound`] — the certified lower bound;
//! 6. [`plan`](mod@plan) — the `plan.json` types;
//! 7. [`evaluate`](mod@evaluate) — the exact figures and violations of a plan;
//! 8. [`decision`] — a [`Decision`] assembled into a plan;
//! 9. [`optimize`] — conic blocks, the heuristic, P2, P4, arcs, zero-forcing;
//! 10. [`planner`] — one function per scheme ([`planner::plan`]);
//! 11. [`mission`] — MAVLink mission items and their files;
//! 12. [`link`] — the MAVLink link and the mission protocol;
//! 13. [`flight`] — a flown track held against its plan;
//! 14. [`figures`] — plotters figures;
//! 15. [`service`] — `serve`: plan jobs, their store, vehicle links, the HTTP API;
//! 16. [`app`] — the binary's commands (arguments, exit codes, progress).
#![warn(missing_docs)]

pub mod app;
pub mod bound;
pub mod decision;
pub mod error;
pub mod evaluate;
pub mod figures;
pub mod flight;
pub mod link;
pub mod mission;
pub mod model;
pub mod observe;
pub mod optimize;
pub mod plan;
pub mod planner;
pub mod scenario;
pub mod scheme;
pub mod service;
pub mod util;

// The surface most callers need (benches and the binary use these paths).
pub use bound::{lower_bound, LowerBound};
pub use decision::{finish_plan, Decision};
pub use error::{Error, Result, SolveStatus, SolverFailure};
pub use evaluate::{evaluate, Constraint, Evaluation, Violation};
pub use link::{LinkAddress, LinkError};
pub use mission::{
    build_mission, Autopilot, Finish, Mission, MissionError, MissionItem, MissionOptions,
};
pub use observe::{CancelToken, Cancelled, Event, Observer, Phase, Silent};
pub use plan::Plan;
pub use planner::plan;
pub use scenario::Scenario;
pub use scheme::Scheme;

// The BLAS/LAPACK that Clarabel's SDP support calls is Debian's OpenBLAS,
// linked by build.rs.
