//! The integration tests, one test binary (`cargo test --test it`): each
//! module is one former `tests/*.rs` file, `common` is the one set of shared
//! helpers (the built binary, temporary directories, the fake autopilot).
//! One binary links Clarabel, faer, OpenBLAS, mavlink, tokio and plotters
//! once instead of eleven times.
//!
//! Run one module or one test with a filter:
//! `cargo test --test it cli_plan::` or `cargo test --test it pinned::paper_fig3`.
//! The fake-autopilot and pymavlink tests need `sitl/.venv` (`sitl/setup.sh`).

mod common;

mod architecture;
mod cli_bound;
mod cli_export;
mod cli_figures;
mod cli_fly;
mod cli_plan;
mod cli_upload;
mod evaluate_violations;
mod fuzz_corpus;
mod generated;
mod generator;
mod link_sitl;
mod mission_export;
mod pinned;
mod robustness;
mod scenario_errors;
mod scenario_fuzz;
mod serve;
