//! Constraint blocks: a cone and its rows, each row's slack an affine
//! expression (see [`crate::optimize::conic::problem::ConicProblem::push`]).

use clarabel::solver::SupportedConeT;

use crate::optimize::conic::affine::{Affine, SymAffine};

/// A cone and its rows, each row's slack given as an affine expression.
#[derive(Debug, Clone)]
pub struct Block {
    /// The cone (Clarabel's).
    pub cone: SupportedConeT<f64>,
    /// Each row's slack s = b − Ax as an affine expression.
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
