//! A conic problem under construction, in Clarabel's form
//! `min ½xᵀPx + qᵀx  s.t.  s = b − Ax ∈ K`.

use clarabel::solver::SupportedConeT;

use crate::optimize::conic::affine::Affine;
use crate::optimize::conic::blocks::Block;
use crate::optimize::conic::herm::HermVar;

/// A conic problem under construction.
#[derive(Debug, Default)]
pub struct ConicProblem {
    /// Number of variables.
    pub n_vars: usize,
    /// The linear objective q.
    pub q: Vec<f64>,
    /// A's triplets: rows …
    pub(super) rows_i: Vec<usize>,
    /// … columns …
    pub(super) rows_j: Vec<usize>,
    /// … and values.
    pub(super) rows_v: Vec<f64>,
    /// b, one entry per row.
    pub(super) b: Vec<f64>,
    /// The cones, in row order.
    pub(super) cones: Vec<SupportedConeT<f64>>,
    /// P (upper triangle triplets), for quadratic objectives.
    pub(super) p_triplets: Vec<(usize, usize, f64)>,
}

impl ConicProblem {
    /// An empty problem.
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
}
