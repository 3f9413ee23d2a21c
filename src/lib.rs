//! isac-planner: energy-aware trajectory and beamforming planner for UAV-enabled
//! integrated sensing and communication (ISAC), from the optimiser to the
//! MAVLink mission on the vehicle.
//!
//! Data flows one way: [`scenario`] → [`model`] → [`bound`] → [`optimize`] → [`plan`] →
//! [`mission`] → [`link`]. A module uses what is upstream of it, never downstream.
//! [`figures`] draws plans (downstream of [`plan`]); [`cli`] and
//! [`cmd_figures`] are the orchestrators that may use everything.

pub mod bound;
pub mod cli;
pub mod cmd_figures;
pub mod error;
pub mod evaluate;
pub mod figures;
pub mod link;
pub mod mission;
pub mod model;
pub mod optimize;
pub mod plan;
pub mod planner;
pub mod scenario;
pub mod util;

// The BLAS/LAPACK that Clarabel's SDP support calls: Debian's OpenBLAS
// through blas-src/lapack-src (linked, never called directly).
extern crate blas_src as _;
extern crate lapack_src as _;
