//! What P2 returns: the decision with the new beams and schedule, the SDP's
//! covariances, one record per SCA round and why the loop stopped.

use crate::decision::Decision;
use crate::model::CMat;
use crate::optimize::termination::Termination;

/// One SCA round of P2.
#[derive(Debug, Clone)]
pub struct P2Round {
    /// Average transmit power + average propulsion (the P1 objective), W.
    pub objective_w: f64,
    /// Wall time of the round (assembly and solve), s.
    pub seconds: f64,
    /// Clarabel's iterations in the round (all solves of a decomposed round).
    pub solver_iterations: u32,
    /// Clarabel's own solve time of this round (all attempts), s.
    pub solver_seconds: f64,
}

/// What P2 returns.
#[derive(Debug, Clone)]
pub struct P2Result {
    /// The trajectory as given, with the new schedule and extracted beams.
    pub decision: Decision,
    /// The SDP's W_k\[n\].
    pub covariances: Vec<Vec<CMat>>,
    /// The SCA rounds, in order.
    pub rounds: Vec<P2Round>,
    /// Why the SCA loop stopped.
    pub termination: Termination,
    /// Worst rank-one ratio of the solution after rank reduction (see
    /// [`crate::optimize::p2::extract::extract_beams`]): 1 in slots without
    /// sensing, λ₁/Tr of the dropped covariance in sensing slots.
    pub rank_one_worst_ratio: f64,
    /// min over slots and users of λ₁/Tr(W_k\[n\]) of the solver's raw W
    /// (W carrying at least [`crate::optimize::p2::extract::BEAM_SHARE`] of
    /// their slot's largest trace).
    pub raw_rank_one_worst_ratio: f64,
    /// Slots (from 1) whose beams came from Gaussian randomisation.
    pub randomised_slots: Vec<usize>,
    /// PSD cones of the (joint) problem after the presolve.
    pub n_psd_cones: usize,
    /// Wall time of the whole solve, s.
    pub seconds: f64,
    /// Solver statuses other than Solved and what was done about them.
    pub notes: Vec<String>,
}
