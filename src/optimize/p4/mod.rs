//! P4 (Section III-B): trajectory q\[n\] and velocity v\[n\] for fixed
//! beamformers and sensing schedule, by SCA with a trust region, solved with
//! Clarabel.
//!
//! - Kinematics C8 (erratum 7: q\[n\] = q[n−1] + v\[n\]·δt, slot n evaluated at
//!   q[n−1]), start and end fixed, C9 acceleration (from and to rest where the
//!   scenario says so), C10 speed, v = 0 in sensing slots ([`blocks`]).
//! - Sensing slots move within C7's disc ‖q − d_e‖ ≤ ρ_e ≤ D − min(1 m, D/5)
//!   around their target (erratum 6; the margin is for the flight), ρ_e small enough that C4 holds anywhere in it
//!   (erratum 8: P4 as printed leaves C4 out although the sensing SNR
//!   depends on q; [`hover`]); where no such disc reaches the current hover
//!   point, and on baseline 1's fixed path, they stay where P2 left them.
//! - Propulsion through Zeng's y-variable: P_o(1 + 3‖v‖²/U_tip²) + P_i·y +
//!   ½ r₀ρsA·‖v‖³, with C17 linearised, y⁻² ≤ yᵗ² + 2yᵗ(y − yᵗ) +
//!   (‖vᵗ‖² + 2vᵗ·(v − vᵗ))/v₀², y⁻² through a power cone; ‖v‖³ through a SOC
//!   and a power cone. The surrogate is an upper bound of P(‖v‖), tight at vᵗ.
//! - Rates as the paper builds them ([`rates`]): per moving slot and user,
//!   s_k ≥ ‖q − d_k‖² + H² (C18), the user's own gain J_k and the other
//!   beams' gains expanded to first order in s_k (eq. (J_tilde); C2a-hat with
//!   the DC bound of the product μ'β, C2b-hat), log(1 + μ') through the
//!   exponential cone, and C2c's average over the slots (fixed slots — the
//!   start, hover slots, a fixed path's corners — count their exact rate).
//! - Because the expansions are not bounds, q moves inside a trust region
//!   (shrunk on rejection) and a step is accepted only if the exact evaluator
//!   says the new plan is feasible and its true objective is not larger
//!   ([`solve`]). A step whose predicted gain is at most the tolerance
//!   ends the loop (the model is stationary there: shrinking the region
//!   cannot help).
//! - Straight legs flown below the power-minimising speed are saddle points
//!   that the tangent of C17 cannot leave; once the SCA stops, one step is
//!   solved around the legs bent to a V* cruise ([`lengthen`], where the
//!   finding is written down) and, if the exact evaluator takes it, the SCA
//!   goes on from there.
//! - Baseline 1 (Section IV, erratum 10) runs P4 on a fixed polyline
//!   ([`P4Options::path`]): each moving waypoint stays on the segment it lies
//!   on ([`blocks::path_segment_block`], [`path::segment_of`]), re-assigned
//!   after every step, so only the speed profile along the path's arc length
//!   is free (same C9, C10 and propulsion surrogate).

pub mod blocks;
pub mod build;
pub mod hover;
pub mod lengthen;
pub mod options;
pub mod outcome;
pub mod path;
pub mod rates;
pub mod solve;

pub use options::P4Options;
pub use outcome::{P4Result, P4Step, StepKind, StepOutcome};
pub use solve::solve_p4;
