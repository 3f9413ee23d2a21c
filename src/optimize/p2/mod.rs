//! P2 (Section III-A): beamforming covariances W_k\[n\] and the sensing
//! schedule α_{e,n} for a fixed trajectory, by semidefinite relaxation, the
//! big-M method (C12–C15) and SCA, solved with Clarabel.
//!
//! The files, in the order they use each other:
//! [`options`] and [`result`] (what goes in and out), [`geometry`](mod@geometry) (channels
//! and sensing candidates along the trajectory), [`basis`] (the real basis
//! the data are built in), [`blocks`] (one function per constraint),
//! [`point`] (the SCA point), [`layout`] (the variables and the assembly of
//! one round), [`solution`] (reading a round's solution back), [`slots`]
//! (one round by Dantzig–Wolfe decomposition over the slots, with the
//! communication slots' cheap columns and bound from [`comm`]), [`extract`]
//! (rank-one beams), [`sca`] (the SCA loop of one form) and [`forms`] (the
//! fallback chain of forms, [`solve_p2`]).

pub mod basis;
pub mod blocks;
pub mod comm;
pub mod extract;
pub mod forms;
pub mod geometry;
pub mod layout;
pub mod options;
pub mod point;
pub mod result;
pub mod sca;
pub mod slots;
pub mod solution;

pub use forms::solve_p2;
pub use geometry::{geometry, Geometry};
pub use options::{ExactPricing, P2Method, P2Options, SLOTS_ABOVE};
pub use result::{P2Result, P2Round};

#[cfg(test)]
mod tests;
