//! The optimiser: the heuristic initial plan, P2 (beamformers and sensing
//! schedule) and P4 (trajectory and velocity) of the paper's Algorithm 1,
//! and the baselines' pieces (arcs, zero-forcing).

pub mod arcs;
pub mod conic;
pub mod geometry;
pub mod heuristic;
pub mod hover_points;
pub mod p2;
pub mod p4;
pub mod schedule;
pub mod termination;
pub mod zero_forcing;

#[cfg(test)]
mod bound_brute_force;
