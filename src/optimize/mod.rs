//! The optimiser: the heuristic initial plan, P2 (beamformers and sensing
//! schedule) and P4 (trajectory and velocity) of the paper's Algorithm 1.

pub mod beamforming;
pub mod conic;
pub mod heuristic;

#[cfg(test)]
mod bound_brute_force;
