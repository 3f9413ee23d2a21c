//! Conic-problem assembly for Clarabel, in the solver's own form
//! `min ½xᵀPx + qᵀx  s.t.  s = b − Ax ∈ K`.
//!
//! Every constraint block is built by a small function that returns a
//! [`Block`]: the cone and, for each of its rows, the slack `s` as an affine
//! expression of the variables. [`ConicProblem::push`] turns a block into rows
//! of A (−coefficients) and b (the constant), so the blocks can be unit-tested
//! on their own and reused by P2 and P4.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

pub use crate::error::KktSolver;
use crate::error::{AttemptSettings, SolveStatus, SolverAttempt, SolverFailure};
use crate::model::CMat;

/// An affine expression Σ cᵢ xᵢ + constant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Affine {
    pub terms: Vec<(usize, f64)>,
    pub constant: f64,
}

impl Affine {
    /// The constant `c`.
    pub fn constant(c: f64) -> Affine {
        Affine {
            terms: vec![],
            constant: c,
        }
    }
    /// The variable `x_i` times `c`.
    pub fn var(i: usize, c: f64) -> Affine {
        Affine {
            terms: vec![(i, c)],
            constant: 0.0,
        }
    }
    /// self + c·other
    pub fn add_scaled(mut self, other: &Affine, c: f64) -> Affine {
        self.terms
            .extend(other.terms.iter().map(|&(i, v)| (i, v * c)));
        self.constant += c * other.constant;
        self
    }
    /// self + c·x_i
    pub fn plus_var(mut self, i: usize, c: f64) -> Affine {
        self.terms.push((i, c));
        self
    }
    /// self + c
    pub fn plus_const(mut self, c: f64) -> Affine {
        self.constant += c;
        self
    }
    /// c·self
    pub fn scale(mut self, c: f64) -> Affine {
        for t in &mut self.terms {
            t.1 *= c;
        }
        self.constant *= c;
        self
    }
    /// Value at `x`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.terms.iter().map(|&(i, c)| c * x[i]).sum::<f64>() + self.constant
    }
}

/// A cone and its rows, each row's slack given as an affine expression.
#[derive(Debug, Clone)]
pub struct Block {
    pub cone: SupportedConeT<f64>,
    pub slacks: Vec<Affine>,
}

/// `e ≥ 0` for each expression (nonnegative orthant).
pub fn nonneg_block(exprs: Vec<Affine>) -> Block {
    Block {
        cone: SupportedConeT::NonnegativeConeT(exprs.len()),
        slacks: exprs,
    }
}

/// `e = 0` for each expression.
pub fn zero_block(exprs: Vec<Affine>) -> Block {
    Block {
        cone: SupportedConeT::ZeroConeT(exprs.len()),
        slacks: exprs,
    }
}

/// `‖(e₁, …, e_k)‖ ≤ t` (second-order cone).
pub fn soc_block(t: Affine, rest: Vec<Affine>) -> Block {
    let mut slacks = vec![t];
    slacks.extend(rest);
    Block {
        cone: SupportedConeT::SecondOrderConeT(slacks.len()),
        slacks,
    }
}

/// `r ≤ ln(u)` as (r, 1, u) in Clarabel's exponential cone
/// {(x, y, z): y·exp(x/y) ≤ z, y > 0}.
pub fn log_block(r: Affine, u: Affine) -> Block {
    Block {
        cone: SupportedConeT::ExponentialConeT(),
        slacks: vec![r, Affine::constant(1.0), u],
    }
}

/// `x^a·y^(1−a) ≥ |z|`, x, y ≥ 0, in Clarabel's 3-D power cone.
pub fn pow_block(x: Affine, y: Affine, z: Affine, a: f64) -> Block {
    Block {
        cone: SupportedConeT::PowerConeT(a),
        slacks: vec![x, y, z],
    }
}

/// `x² ≤ 2·y` for affine x, y, as the rotated cone ‖(x, y/2 − 1)‖ ≤ y/2 + 1
/// (from (y/2+1)² − (y/2−1)² = 2y).
pub fn square_le_block(x: Affine, y: &Affine) -> Block {
    let half = y.clone().scale(0.5);
    soc_block(half.clone().plus_const(1.0), vec![x, half.plus_const(-1.0)])
}

/// A symmetric n×n matrix of affine entries is PSD. Clarabel's
/// `PSDTriangleConeT(n)` takes the upper triangle column by column with the
/// off-diagonal entries scaled by √2.
pub fn psd_block(mat: &SymAffine) -> Block {
    let n = mat.n;
    let s2 = std::f64::consts::SQRT_2;
    let mut slacks = Vec::with_capacity(n * (n + 1) / 2);
    for j in 0..n {
        for i in 0..=j {
            let e = mat.get(i, j).clone();
            slacks.push(if i == j { e } else { e.scale(s2) });
        }
    }
    Block {
        cone: SupportedConeT::PSDTriangleConeT(n),
        slacks,
    }
}

/// A symmetric matrix of affine expressions (upper triangle stored).
#[derive(Debug, Clone)]
pub struct SymAffine {
    pub n: usize,
    upper: Vec<Affine>,
}

impl SymAffine {
    pub fn zeros(n: usize) -> SymAffine {
        SymAffine {
            n,
            upper: vec![Affine::default(); n * (n + 1) / 2],
        }
    }
    fn idx(i: usize, j: usize) -> usize {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        j * (j + 1) / 2 + i
    }
    pub fn get(&self, i: usize, j: usize) -> &Affine {
        &self.upper[Self::idx(i, j)]
    }
    pub fn get_mut(&mut self, i: usize, j: usize) -> &mut Affine {
        &mut self.upper[Self::idx(i, j)]
    }
    /// self + c·other
    pub fn add_scaled(mut self, other: &SymAffine, c: f64) -> SymAffine {
        for (a, b) in self.upper.iter_mut().zip(&other.upper) {
            *a = std::mem::take(a).add_scaled(b, c);
        }
        self
    }
    /// self + e·I (e affine).
    pub fn add_identity(mut self, e: &Affine) -> SymAffine {
        for i in 0..self.n {
            let slot = self.get_mut(i, i);
            *slot = std::mem::take(slot).add_scaled(e, 1.0);
        }
        self
    }
}

/// A complex Hermitian M×M matrix variable W = X + jY stored as M² reals:
/// X_ij for i ≤ j, then Y_ij for i < j. With `real`, W = X is real
/// symmetric and only the M(M+1)/2 entries of X exist (P2 in a basis where
/// all its data are real, see `beamforming::real_basis`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HermVar {
    pub start: usize,
    pub m: usize,
    pub real: bool,
}

impl HermVar {
    /// A complex Hermitian variable at `start`.
    pub fn complex(start: usize, m: usize) -> HermVar {
        HermVar {
            start,
            m,
            real: false,
        }
    }
    /// Number of real variables for an M×M Hermitian matrix (real: symmetric).
    pub fn len(m: usize, real: bool) -> usize {
        if real {
            m * (m + 1) / 2
        } else {
            m * m
        }
    }
    /// Index of X_ij (real part), any order of i, j.
    pub fn re(&self, i: usize, j: usize) -> usize {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.start + j * (j + 1) / 2 + i
    }
    /// Index of Y_ij for i < j (imaginary part; Y_ji = −Y_ij); complex only.
    pub fn im(&self, i: usize, j: usize) -> usize {
        debug_assert!(i < j && !self.real);
        self.start + self.m * (self.m + 1) / 2 + j * (j - 1) / 2 + i
    }
    /// Tr(W) = Σ X_ii.
    pub fn trace(&self) -> Affine {
        Affine {
            terms: (0..self.m).map(|i| (self.re(i, i), 1.0)).collect(),
            constant: 0.0,
        }
    }
    /// Tr(W G) for Hermitian G: Σ_i X_ii G_ii + 2 Σ_{i<j} (X_ij Re G_ij + Y_ij Im G_ij)
    /// (for a real W, G's imaginary part is ignored: the caller's G is real).
    pub fn inner(&self, g: &CMat) -> Affine {
        let mut terms = Vec::with_capacity(self.m * self.m);
        for i in 0..self.m {
            terms.push((self.re(i, i), g[(i, i)].re));
            for j in i + 1..self.m {
                terms.push((self.re(i, j), 2.0 * g[(i, j)].re));
                if !self.real {
                    terms.push((self.im(i, j), 2.0 * g[(i, j)].im));
                }
            }
        }
        Affine {
            terms,
            constant: 0.0,
        }
    }
    /// The real embedding [[X, −Y], [Y, X]] (2M×2M), PSD iff W is; for a
    /// real W, X itself (M×M).
    pub fn embed(&self) -> SymAffine {
        let m = self.m;
        if self.real {
            let mut s = SymAffine::zeros(m);
            for i in 0..m {
                for j in i..m {
                    *s.get_mut(i, j) = Affine::var(self.re(i, j), 1.0);
                }
            }
            return s;
        }
        let mut s = SymAffine::zeros(2 * m);
        for i in 0..m {
            for j in i..m {
                *s.get_mut(i, j) = Affine::var(self.re(i, j), 1.0);
                *s.get_mut(i + m, j + m) = Affine::var(self.re(i, j), 1.0);
            }
        }
        // Upper-right block (rows 0..m, cols m..2m) is −Y: entry (i, j+m) = −Y_ij.
        for i in 0..m {
            for j in 0..m {
                let e = match i.cmp(&j) {
                    std::cmp::Ordering::Less => Affine::var(self.im(i, j), -1.0),
                    std::cmp::Ordering::Greater => Affine::var(self.im(j, i), 1.0),
                    std::cmp::Ordering::Equal => Affine::default(),
                };
                *s.get_mut(i, j + m) = e;
            }
        }
        s
    }
    /// The real coordinates of W − G for a constant Hermitian G, scaled so
    /// that their Euclidean norm is ‖W − G‖_F: (X_ii − G_ii, √2(X_ij − Re G_ij), √2(Y_ij − Im G_ij)).
    pub fn frobenius_coords(&self, g: &CMat) -> Vec<Affine> {
        let s2 = std::f64::consts::SQRT_2;
        let mut out = Vec::with_capacity(self.m * self.m);
        for i in 0..self.m {
            out.push(Affine::var(self.re(i, i), 1.0).plus_const(-g[(i, i)].re));
            for j in i + 1..self.m {
                out.push(Affine::var(self.re(i, j), s2).plus_const(-s2 * g[(i, j)].re));
                if self.real {
                    // ‖W − G‖_F with real W: G's imaginary part is a constant
                    // coordinate (zero for the real data P2 builds).
                    if g[(i, j)].im != 0.0 {
                        out.push(Affine::constant(-s2 * g[(i, j)].im));
                    }
                } else {
                    out.push(Affine::var(self.im(i, j), s2).plus_const(-s2 * g[(i, j)].im));
                }
            }
        }
        out
    }
    /// Writes W into a solution vector (the inverse of [`HermVar::value`];
    /// W's lower triangle is taken as the conjugate of its upper one).
    pub fn set(&self, x: &mut [f64], w: &CMat) {
        for i in 0..self.m {
            x[self.re(i, i)] = w[(i, i)].re;
            for j in i + 1..self.m {
                x[self.re(i, j)] = w[(i, j)].re;
                if !self.real {
                    x[self.im(i, j)] = w[(i, j)].im;
                }
            }
        }
    }
    /// Reads W back from a solution vector.
    pub fn value(&self, x: &[f64]) -> CMat {
        use num_complex::Complex64;
        let m = self.m;
        let mut w = CMat::zeros(m, m);
        for i in 0..m {
            w[(i, i)] = Complex64::new(x[self.re(i, i)], 0.0);
            for j in i + 1..m {
                let im = if self.real { 0.0 } else { x[self.im(i, j)] };
                let v = Complex64::new(x[self.re(i, j)], im);
                w[(i, j)] = v;
                w[(j, i)] = v.conj();
            }
        }
        w
    }
}

/// A conic problem under construction.
#[derive(Debug, Default)]
pub struct ConicProblem {
    pub n_vars: usize,
    pub q: Vec<f64>,
    rows_i: Vec<usize>,
    rows_j: Vec<usize>,
    rows_v: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// P (upper triangle triplets), for quadratic objectives.
    p_triplets: Vec<(usize, usize, f64)>,
}

/// What a solve returned.
#[derive(Debug, Clone)]
pub struct ConicSolution {
    pub x: Vec<f64>,
    /// Clarabel's dual variables, one per row, in row order: with s = b − Ax
    /// ∈ K (see [`ConicProblem::push`]) the Lagrangian is qᵀx − zᵀs, so a
    /// nonnegative row's z ≥ 0 is the objective's price of that row.
    pub z: Vec<f64>,
    pub status: SolveStatus,
    pub objective: f64,
    pub iterations: u32,
    pub seconds: f64,
    /// Failed attempts before this solution (statuses and settings).
    pub attempts: Vec<SolverAttempt>,
    /// Clarabel's solve time of those failed attempts, s.
    pub failed_seconds: f64,
}

/// Solver settings used throughout (measured choices, see the README).
#[derive(Debug, Clone)]
pub struct SolveSettings {
    pub tolerance: f64,
    pub max_iter: u32,
    pub verbose: bool,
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
    /// OpenBLAS's run-time thread setting (libopenblas, linked through openblas-src).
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
    pub fn new() -> ConicProblem {
        ConicProblem::default()
    }
    /// Adds `count` variables with zero cost; returns the first index.
    pub fn add_vars(&mut self, count: usize) -> usize {
        let s = self.n_vars;
        self.n_vars += count;
        self.q.resize(self.n_vars, 0.0);
        s
    }
    /// Adds a Hermitian M×M matrix variable.
    pub fn add_herm(&mut self, m: usize) -> HermVar {
        self.add_matrix(m, false)
    }
    /// Adds a Hermitian (or, with `real`, real symmetric) M×M matrix variable.
    pub fn add_matrix(&mut self, m: usize, real: bool) -> HermVar {
        HermVar {
            start: self.add_vars(HermVar::len(m, real)),
            m,
            real,
        }
    }
    /// Adds c·e to the linear objective (e's constant is dropped).
    pub fn add_cost(&mut self, e: &Affine, c: f64) {
        for &(i, v) in &e.terms {
            self.q[i] += c * v;
        }
    }
    /// Adds ½ c x_i² to the objective.
    pub fn add_square_cost(&mut self, i: usize, c: f64) {
        self.p_triplets.push((i, i, c));
    }
    /// Appends a block's rows: s = b − A x, so A = −coefficients, b = constant.
    pub fn push(&mut self, block: Block) {
        for e in &block.slacks {
            let r = self.b.len();
            // Coefficients below 1e-13 of the row's largest are rounding noise.
            let big = e.terms.iter().fold(0.0f64, |a, t| a.max(t.1.abs()));
            for &(j, v) in &e.terms {
                if v.abs() > 1e-13 * big {
                    self.rows_i.push(r);
                    self.rows_j.push(j);
                    self.rows_v.push(-v);
                }
            }
            self.b.push(e.constant);
        }
        self.cones.push(block.cone);
    }
    /// The objective qᵀx and the largest violation of the zero and
    /// nonnegative rows at x (for checking a solution obtained otherwise).
    pub fn check_linear_rows(&self, x: &[f64]) -> (f64, f64) {
        let mut s = self.b.clone();
        for ((&i, &j), &v) in self.rows_i.iter().zip(&self.rows_j).zip(&self.rows_v) {
            s[i] -= v * x[j];
        }
        let mut worst = 0.0f64;
        let mut row = 0;
        for c in &self.cones {
            let d = match c {
                SupportedConeT::ZeroConeT(d) => {
                    worst = s[row..row + d].iter().fold(worst, |w, v| w.max(v.abs()));
                    *d
                }
                SupportedConeT::NonnegativeConeT(d) => {
                    worst = s[row..row + d].iter().fold(worst, |w, v| w.max(-v));
                    *d
                }
                SupportedConeT::SecondOrderConeT(d) => *d,
                SupportedConeT::PSDTriangleConeT(d) => d * (d + 1) / 2,
                _ => 3,
            };
            row += d;
        }
        let obj = self.q.iter().zip(x).map(|(q, x)| q * x).sum();
        (obj, worst)
    }
    /// Number of constraint rows so far.
    pub fn n_rows(&self) -> usize {
        self.b.len()
    }
    /// Number of cones of the PSD kind (for reports and benchmarks).
    pub fn n_psd_cones(&self) -> usize {
        self.cones
            .iter()
            .filter(|c| matches!(c, SupportedConeT::PSDTriangleConeT(_)))
            .count()
    }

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
    use num_complex::Complex64;

    #[test]
    fn herm_set_is_the_inverse_of_value() {
        // W = [[2, 1+i], [1−i, 3]] written and read back unchanged.
        let h = HermVar::complex(1, 2);
        let w = CMat::from_row_slice(
            2,
            2,
            &[
                Complex64::new(2.0, 0.0),
                Complex64::new(1.0, 1.0),
                Complex64::new(1.0, -1.0),
                Complex64::new(3.0, 0.0),
            ],
        );
        let mut x = vec![0.0; 5];
        h.set(&mut x, &w);
        assert_eq!(x[0], 0.0);
        assert!((h.value(&x) - w).norm() < 1e-15);
    }

    #[test]
    fn herm_inner_matches_complex_trace() {
        // W = [[2, 1+i],[1−i, 3]], G = [[1, 2−i],[2+i, 4]]:
        // Tr(WG) = 2·1 + (1+i)(2+i) + (1−i)(2−i) + 3·4 = 2 + (1+3i) + (1−3i) + 12 = 16.
        let h = HermVar::complex(0, 2);
        let mut x = vec![0.0; 4];
        x[h.re(0, 0)] = 2.0;
        x[h.re(1, 1)] = 3.0;
        x[h.re(0, 1)] = 1.0;
        x[h.im(0, 1)] = 1.0;
        let g = CMat::from_row_slice(
            2,
            2,
            &[
                Complex64::new(1.0, 0.0),
                Complex64::new(2.0, -1.0),
                Complex64::new(2.0, 1.0),
                Complex64::new(4.0, 0.0),
            ],
        );
        assert!((h.inner(&g).eval(&x) - 16.0).abs() < 1e-12);
        assert!((h.trace().eval(&x) - 5.0).abs() < 1e-12);
        let w = h.value(&x);
        assert_eq!(w[(1, 0)], Complex64::new(1.0, -1.0));
    }

    #[test]
    fn psd_block_packs_upper_triangle_with_sqrt2() {
        // 2×2 [[a, b],[b, c]] → (a, √2 b, c).
        let mut s = SymAffine::zeros(2);
        *s.get_mut(0, 0) = Affine::var(0, 1.0);
        *s.get_mut(0, 1) = Affine::var(1, 1.0);
        *s.get_mut(1, 1) = Affine::var(2, 1.0);
        let b = psd_block(&s);
        let x = [1.0, 2.0, 3.0];
        let v: Vec<f64> = b.slacks.iter().map(|e| e.eval(&x)).collect();
        assert_eq!(v, vec![1.0, 2.0 * std::f64::consts::SQRT_2, 3.0]);
    }

    #[test]
    fn embedding_of_hermitian_is_real_symmetric_form() {
        // W = [[1, i],[−i, 1]] → [[1,0,0,−1],[0,1,1,0],[0,1,1,0],[−1,0,0,1]].
        let h = HermVar::complex(0, 2);
        let mut x = vec![0.0; 4];
        x[h.re(0, 0)] = 1.0;
        x[h.re(1, 1)] = 1.0;
        x[h.im(0, 1)] = 1.0;
        let e = h.embed();
        let want = [
            [1.0, 0.0, 0.0, -1.0],
            [0.0, 1.0, 1.0, 0.0],
            [0.0, 1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0, 1.0],
        ];
        for (i, row) in want.iter().enumerate() {
            for (j, &w) in row.iter().enumerate() {
                assert_eq!(e.get(i, j).eval(&x), w, "({i},{j})");
            }
        }
    }

    #[test]
    fn frobenius_coords_norm() {
        // W = [[1, i],[−i, 1]], G = 0: ‖W‖_F² = 1 + 1 + 2·1 = 4.
        let h = HermVar::complex(0, 2);
        let mut x = vec![0.0; 4];
        x[h.re(0, 0)] = 1.0;
        x[h.re(1, 1)] = 1.0;
        x[h.im(0, 1)] = 1.0;
        let n2: f64 = h
            .frobenius_coords(&CMat::zeros(2, 2))
            .iter()
            .map(|e| e.eval(&x).powi(2))
            .sum();
        assert!((n2 - 4.0).abs() < 1e-12);
    }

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
