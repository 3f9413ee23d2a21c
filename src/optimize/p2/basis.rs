//! The centro-Hermitian real basis of P2: every matrix P2 uses (H̄_k\[n\],
//! G_e\[n\], R_d) is centro-Hermitian for a ULA, so in the basis Q below they
//! are all real, and W' = Qᴴ W Q can be real symmetric (M×M PSD cones
//! instead of the 2M×2M real embedding of a Hermitian W).

use num_complex::Complex64;

use crate::model::CMat;
use crate::optimize::p2::geometry::Geometry;

/// Q = (1/√2)[[I, jI], [J, −jJ]] (M = 2p; for M = 2p + 1 a middle row and
/// column √2·e_p), unitary, with Qᴴ A Q real for every centro-Hermitian A
/// (J A* J = A, J the exchange matrix; Lee 1980). Every matrix P2 uses is
/// one: a aᴴ for a ULA steering vector a = [1, e^{jx}, …, e^{j(M−1)x}]
/// satisfies J a* = e^{−j(M−1)x} a, so J (a aᴴ)* J = a aᴴ.
pub fn centro_hermitian_basis(m: usize) -> CMat {
    let p = m / 2;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let mut q = CMat::zeros(m, m);
    for i in 0..p {
        q[(i, i)] = Complex64::new(s, 0.0);
        q[(i, m - p + i)] = Complex64::new(0.0, s);
        q[(m - 1 - i, i)] = Complex64::new(s, 0.0);
        q[(m - 1 - i, m - p + i)] = Complex64::new(0.0, -s);
    }
    if m % 2 == 1 {
        q[(p, p)] = Complex64::new(1.0, 0.0);
    }
    q
}

/// Qᴴ A Q, and whether it is real (imaginary parts ≤ 1e-12 of the largest entry).
fn to_real_basis(q: &CMat, a: &CMat) -> (CMat, bool) {
    let t = q.adjoint() * a * q;
    let big = t.iter().fold(0.0f64, |m, v| m.max(v.norm()));
    let real = t.iter().all(|v| v.im.abs() <= 1e-12 * big.max(1e-300));
    (t.map(|v| Complex64::new(v.re, 0.0)), real)
}

/// The data of P2 (H̄, G, R_d) in the basis of [`centro_hermitian_basis`]
/// if all of them are real there — then the real symmetric W' = Qᴴ W Q
/// lose nothing: for any feasible Hermitian W', Re W' is feasible with the
/// same objective (every row is Tr(W' A) with A real symmetric, Re keeps
/// W' ⪰ 0 and the big-M PSD rows, and ‖Re(ΣW̃') − R_d'‖_F ≤ ‖ΣW̃' − R_d'‖_F) —
/// else None and the data as they are.
pub fn real_basis(m: usize, geo: &Geometry, r_d: &CMat) -> BasisData {
    let q = centro_hermitian_basis(m);
    let mut all_real = true;
    let mut conv = |a: &CMat| {
        let (t, real) = to_real_basis(&q, a);
        all_real &= real;
        t
    };
    let hbar: Vec<Vec<CMat>> = geo
        .hbar
        .iter()
        .map(|hs| hs.iter().map(&mut conv).collect())
        .collect();
    let g: Vec<Vec<CMat>> = geo
        .candidates
        .iter()
        .map(|cs| cs.iter().map(|(_, g)| conv(g)).collect())
        .collect();
    let rd = conv(r_d);
    if all_real {
        BasisData {
            basis: Some(q),
            hbar,
            g,
            r_d: rd,
        }
    } else {
        BasisData {
            basis: None,
            hbar: geo.hbar.clone(),
            g: geo
                .candidates
                .iter()
                .map(|cs| cs.iter().map(|(_, g)| g.clone()).collect())
                .collect(),
            r_d: r_d.clone(),
        }
    }
}

/// P2's data in the basis it is built in (see [`real_basis`]).
#[derive(Debug, Clone)]
pub struct BasisData {
    /// Q if the data are real in it, else None.
    pub basis: Option<CMat>,
    /// H̄_k\[n\] per slot and user.
    pub hbar: Vec<Vec<CMat>>,
    /// G_e\[n\] per slot and candidate.
    pub g: Vec<Vec<CMat>>,
    /// R_d.
    pub r_d: CMat,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centro_hermitian_basis_is_unitary_and_makes_steering_products_real() {
        // For M = 2 … 7 and a ULA phase step x = 2π·0.5·cos θ with cos θ = 0.3:
        // QᴴQ = I, and Qᴴ a aᴴ Q is real while a aᴴ itself is not.
        for m in 2..8 {
            let q = centro_hermitian_basis(m);
            assert!(
                (q.adjoint() * &q - CMat::identity(m, m)).norm() < 1e-12,
                "M = {m}"
            );
            let a = crate::model::channel::steering_vector_cos(0.3, m, 0.5);
            let aa = &a * a.adjoint();
            assert!(aa.iter().any(|v| v.im.abs() > 0.1));
            let (t, real) = to_real_basis(&q, &aa);
            assert!(real, "M = {m}");
            assert!((&q * t * q.adjoint() - aa).norm() < 1e-12, "M = {m}");
        }
        // A matrix that is not centro-Hermitian stays complex: no basis then.
        let mut g = CMat::zeros(2, 2);
        g[(0, 1)] = Complex64::new(0.0, 1.0);
        g[(1, 0)] = Complex64::new(0.0, -1.0);
        g[(0, 0)] = Complex64::new(1.0, 0.0);
        assert!(!to_real_basis(&centro_hermitian_basis(2), &g).1);
    }
}
