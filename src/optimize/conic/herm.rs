//! Hermitian (or real symmetric) matrix variables stored as real variables.

use crate::model::CMat;
use crate::optimize::conic::affine::{Affine, SymAffine};

/// A complex Hermitian M×M matrix variable W = X + jY stored as M² reals:
/// X_ij for i ≤ j, then Y_ij for i < j. With `real`, W = X is real
/// symmetric and only the M(M+1)/2 entries of X exist (P2 in a basis where
/// all its data are real, see [`crate::optimize::p2::basis::real_basis`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HermVar {
    /// Index of its first real variable.
    pub start: usize,
    /// The matrix is M×M.
    pub m: usize,
    /// Real symmetric (X only) instead of complex Hermitian.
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
}
