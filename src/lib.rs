//! isac-planner: energy-aware trajectory and beamforming planner for UAV-enabled
//! integrated sensing and communication (ISAC), from the optimiser to the
//! MAVLink mission on the vehicle.
//!
//! Data flows one way: [`scenario`] → [`model`] → [`bound`] → [`optimize`] → [`plan`] →
//! [`mission`] → [`link`]. A module uses what is upstream of it, never downstream.
//! [`planner`] runs the schemes (optimize → evaluate → plan). [`figures`]
//! draws plans (downstream of [`plan`]). [`flight`] holds a flown track
//! against its plan (plan, mission, model, scenario; no I/O, no link).
//! [`app`] is the binary's orchestration (command line, exit codes, progress,
//! one body per command) and may use everything.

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
pub mod util;

// The BLAS/LAPACK that Clarabel's SDP support calls is Debian's OpenBLAS,
// linked by build.rs.
