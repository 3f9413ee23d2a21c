//! Affine expressions of a conic problem's variables, and symmetric
//! matrices of them (the entries of a PSD cone).

/// An affine expression Σ cᵢ xᵢ + constant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Affine {
    /// (variable index, coefficient) pairs; an index may repeat (summed).
    pub terms: Vec<(usize, f64)>,
    /// The constant term.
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

/// A symmetric matrix of affine expressions (upper triangle stored).
#[derive(Debug, Clone)]
pub struct SymAffine {
    /// The matrix is n×n.
    pub n: usize,
    upper: Vec<Affine>,
}

impl SymAffine {
    /// The n×n zero matrix.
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
    /// Entry (i, j) (= (j, i)).
    pub fn get(&self, i: usize, j: usize) -> &Affine {
        &self.upper[Self::idx(i, j)]
    }
    /// Entry (i, j) (= (j, i)), mutable.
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
    /// c·self
    pub fn scale_all(self, c: f64) -> SymAffine {
        let z = SymAffine::zeros(self.n);
        z.add_scaled(&self, c)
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
