//! Solving a [`ConicProblem`] with Clarabel: the settings, the measured
//! fallbacks and the typed outcome ([`SolverFailure`] for any status other
//! than Solved).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};

use crate::error::{AttemptSettings, KktSolver, SolveStatus, SolverAttempt, SolverFailure};
use crate::optimize::conic::problem::ConicProblem;

/// What a solve returned.
#[derive(Debug, Clone)]
pub struct ConicSolution {
    /// The primal solution.
    pub x: Vec<f64>,
    /// Clarabel's dual variables, one per row, in row order: with s = b − Ax
    /// ∈ K (see [`ConicProblem::push`]) the Lagrangian is qᵀx − zᵀs, so a
    /// nonnegative row's z ≥ 0 is the objective's price of that row.
    pub z: Vec<f64>,
    /// How the solve ended (Solved for [`ConicProblem::solve`]).
    pub status: SolveStatus,
    /// The objective value.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time, s.
    pub seconds: f64,
    /// Failed attempts before this solution (statuses and settings).
    pub attempts: Vec<SolverAttempt>,
    /// Clarabel's solve time of those failed attempts, s.
    pub failed_seconds: f64,
}

/// Solver settings used throughout (measured choices, see the README).
#[derive(Debug, Clone)]
pub struct SolveSettings {
    /// Gap and feasibility tolerance (absolute and relative).
    pub tolerance: f64,
    /// Largest number of interior-point iterations.
    pub max_iter: u32,
    /// Clarabel prints its iterations (on stdout; for debugging only).
    pub verbose: bool,
    /// The KKT factorisation.
    pub kkt: KktSolver,
    /// Clarabel's max_step_fraction (fraction of the step to the boundary).
    pub max_step_fraction: f64,
    /// On a status other than Solved (or an infeasibility certificate), try
    /// [`SolveSettings::fallbacks`] in turn.
    pub fallback: bool,
}

impl Default for SolveSettings {
    fn default() -> Self {
        SolveSettings {
            tolerance: 1e-7,
            max_iter: 200,
            verbose: false,
            kkt: KktSolver::Faer,
            max_step_fraction: 0.99,
            fallback: true,
        }
    }
}

impl SolveSettings {
    /// The variants tried after a failed solve, in order. Measured on P2 of
    /// paper-fig3 and of baseline 1's path: Clarabel's NumericalError /
    /// AlmostSolved depend on the factorisation's rounding and the step
    /// length, and an instance that fails with one variant solves with
    /// another at the same tolerance.
    pub fn fallbacks(&self) -> Vec<SolveSettings> {
        let base = SolveSettings {
            fallback: false,
            ..self.clone()
        };
        vec![
            SolveSettings {
                kkt: KktSolver::Qdldl,
                ..base.clone()
            },
            SolveSettings {
                max_step_fraction: 0.95,
                ..base.clone()
            },
            SolveSettings {
                kkt: KktSolver::Qdldl,
                max_step_fraction: 0.95,
                ..base.clone()
            },
            SolveSettings {
                tolerance: base.tolerance.max(1e-6),
                ..base
            },
        ]
    }

    /// What an attempt with these settings records.
    pub fn attempt_settings(&self) -> AttemptSettings {
        AttemptSettings {
            kkt: self.kkt,
            tolerance: self.tolerance,
            max_step_fraction: self.max_step_fraction,
        }
    }
}

extern "C" {
    /// OpenBLAS's run-time thread setting (libopenblas, linked by `build.rs`).
    fn openblas_set_num_threads(num_threads: std::os::raw::c_int);
}

/// Runs OpenBLAS on one thread, once per process. Measured here: the PSD
/// cones' 12×12 BLAS calls are no faster on two threads, and a threaded
/// OpenBLAS on a loaded 2-core machine made Clarabel's P2 end in
/// NumericalError where one thread solves it (the reductions change order).
fn single_threaded_blas() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // SAFETY: a plain setter of libopenblas with no preconditions; called
        // once, before any BLAS call of this process's solves.
        unsafe { openblas_set_num_threads(1) }
    });
}

impl ConicProblem {
    /// Solves with Clarabel. Any status but Solved is a
    /// [`SolverFailure::Status`] naming it (and `what`), never a silently
    /// used iterate. With
    /// `settings.fallback`, a failed solve that is not an infeasibility
    /// certificate is retried with [`SolveSettings::fallbacks`]; the failed
    /// attempts are listed in [`ConicSolution::attempts`] (and in the error).
    pub fn solve(
        &self,
        what: &str,
        settings: &SolveSettings,
    ) -> Result<ConicSolution, SolverFailure> {
        let mut attempts = Vec::new();
        let mut failed_seconds = 0.0;
        let mut variants = vec![settings.clone()];
        if settings.fallback {
            variants.extend(settings.fallbacks());
        }
        for v in &variants {
            let mut sol = self.solve_any(v)?;
            if sol.status == SolveStatus::Solved {
                sol.attempts = attempts;
                sol.failed_seconds = failed_seconds;
                return Ok(sol);
            }
            failed_seconds += sol.seconds;
            attempts.push(SolverAttempt {
                what: what.to_string(),
                status: sol.status,
                iterations: sol.iterations,
                seconds: sol.seconds,
                settings: v.attempt_settings(),
            });
            if sol.status.is_certificate() {
                break;
            }
        }
        Err(SolverFailure::Status { attempts })
    }

    /// Solves and returns whatever status Clarabel reached.
    pub fn solve_any(&self, settings: &SolveSettings) -> Result<ConicSolution, SolverFailure> {
        single_threaded_blas();
        let n = self.n_vars;
        let m = self.b.len();
        let a = CscMatrix::new_from_triplets(
            m,
            n,
            self.rows_i.clone(),
            self.rows_j.clone(),
            self.rows_v.clone(),
        );
        let (pi, pj, pv) =
            self.p_triplets
                .iter()
                .fold((vec![], vec![], vec![]), |mut acc, &(i, j, v)| {
                    acc.0.push(i.min(j));
                    acc.1.push(i.max(j));
                    acc.2.push(v);
                    acc
                });
        let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let t = settings.tolerance;
        let s = DefaultSettings {
            max_step_fraction: settings.max_step_fraction,
            verbose: settings.verbose,
            max_iter: settings.max_iter,
            tol_gap_abs: t,
            tol_gap_rel: t,
            tol_feas: t,
            tol_ktratio: 1e-6,
            direct_solve_method: match settings.kkt {
                KktSolver::Faer => "faer",
                KktSolver::Qdldl => "qdldl",
            }
            .to_string(),
            max_threads: 1,
            presolve_enable: true,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, s).map_err(|e| {
                SolverFailure::DataRejected {
                    reason: format!("{e:?}"),
                }
            })?;
        solver.solve();
        let sol = &solver.solution;
        Ok(ConicSolution {
            x: sol.x.clone(),
            z: sol.z.clone(),
            status: status_of(sol.status),
            objective: sol.obj_val,
            iterations: sol.iterations,
            seconds: sol.solve_time,
            attempts: Vec::new(),
            failed_seconds: 0.0,
        })
    }
}

/// Clarabel's status as this crate's [`SolveStatus`].
pub fn status_of(s: SolverStatus) -> SolveStatus {
    match s {
        SolverStatus::Solved => SolveStatus::Solved,
        SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
        SolverStatus::PrimalInfeasible => SolveStatus::PrimalInfeasible,
        SolverStatus::DualInfeasible => SolveStatus::DualInfeasible,
        SolverStatus::AlmostPrimalInfeasible => SolveStatus::AlmostPrimalInfeasible,
        SolverStatus::AlmostDualInfeasible => SolveStatus::AlmostDualInfeasible,
        SolverStatus::MaxIterations => SolveStatus::MaxIterations,
        SolverStatus::MaxTime => SolveStatus::MaxTime,
        SolverStatus::NumericalError => SolveStatus::NumericalError,
        SolverStatus::InsufficientProgress => SolveStatus::InsufficientProgress,
        SolverStatus::CallbackTerminated => SolveStatus::CallbackTerminated,
        SolverStatus::Unsolved => SolveStatus::Unsolved,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::CMat;
    use crate::optimize::conic::affine::Affine;
    use crate::optimize::conic::blocks::{log_block, nonneg_block, psd_block, square_le_block};
    use num_complex::Complex64;

    #[test]
    fn tiny_sdp_log_and_square_blocks_solve() {
        // min Tr(W) s.t. W ⪰ 0 (2×2 Hermitian), Tr(W G) ≥ 1 with G = diag(1, 4):
        // optimum puts everything on the second diagonal: Tr(W) = 1/4.
        let mut p = ConicProblem::new();
        let w = p.add_herm(2);
        p.add_cost(&w.trace(), 1.0);
        p.push(psd_block(&w.embed()));
        let g = CMat::from_diagonal(&nalgebra::DVector::from_vec(vec![
            Complex64::new(1.0, 0.0),
            Complex64::new(4.0, 0.0),
        ]));
        p.push(nonneg_block(vec![w.inner(&g).plus_const(-1.0)]));
        let sol = p.solve("test", &SolveSettings::default()).unwrap();
        assert!((sol.objective - 0.25).abs() < 1e-6, "{}", sol.objective);

        // max r s.t. r ≤ ln(u), u ≤ e²  → r = 2.
        let mut p = ConicProblem::new();
        let r = p.add_vars(1);
        let u = p.add_vars(1);
        p.add_cost(&Affine::var(r, 1.0), -1.0);
        p.push(log_block(Affine::var(r, 1.0), Affine::var(u, 1.0)));
        p.push(nonneg_block(vec![
            Affine::constant(2f64.exp()).plus_var(u, -1.0)
        ]));
        let sol = p.solve("test", &SolveSettings::default()).unwrap();
        assert!((sol.x[r] - 2.0).abs() < 1e-6, "{}", sol.x[r]);

        // max x s.t. x² ≤ 2·y, y ≤ 8 → x = 4.
        let mut p = ConicProblem::new();
        let x = p.add_vars(1);
        let y = p.add_vars(1);
        p.add_cost(&Affine::var(x, 1.0), -1.0);
        p.push(square_le_block(Affine::var(x, 1.0), &Affine::var(y, 1.0)));
        p.push(nonneg_block(vec![Affine::constant(8.0).plus_var(y, -1.0)]));
        let sol = p.solve("test", &SolveSettings::default()).unwrap();
        assert!((sol.x[x] - 4.0).abs() < 1e-5, "{}", sol.x[x]);
    }
}
