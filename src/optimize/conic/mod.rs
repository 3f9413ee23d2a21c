//! Conic-problem assembly for Clarabel, in the solver's own form
//! `min ½xᵀPx + qᵀx  s.t.  s = b − Ax ∈ K`.
//!
//! Every constraint block is built by a small function that returns a
//! [`Block`]: the cone and, for each of its rows, the slack `s` as an affine
//! expression of the variables. [`ConicProblem::push`] turns a block into rows
//! of A (−coefficients) and b (the constant), so the blocks can be unit-tested
//! on their own and reused by P2 and P4.
//!
//! Files: [`affine`] (affine expressions, symmetric matrices of them),
//! [`herm`] (Hermitian matrix variables), [`blocks`] (the cones),
//! [`problem`] (assembly) and [`solve`] (Clarabel, settings, fallbacks).

pub mod affine;
pub mod blocks;
pub mod herm;
pub mod problem;
pub mod solve;

pub use crate::error::KktSolver;
pub use affine::{Affine, SymAffine};
pub use blocks::{
    log_block, nonneg_block, pow_block, psd_block, soc_block, square_le_block, zero_block, Block,
};
pub use herm::HermVar;
pub use problem::ConicProblem;
pub use solve::{status_of, ConicSolution, SolveSettings};
