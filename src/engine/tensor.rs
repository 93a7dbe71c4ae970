//! Small tensor algebra on the model's 3×3 matrices, restricted to the first `d` axes.
//!
//! In 2D every tensor is stored 3×3 with zero z rows and columns; the invariants (trace,
//! eigenvalues, inverse) must see only the in-plane block, or the zero z eigenvalue would
//! make every 2D fabric look singular.

use granavg_model::{Matrix, Real, Vector};
use std::f64::consts::{FRAC_PI_2, PI};

/// Largest condition number of the fabric that is still inverted. A fabric this
/// ill-conditioned comes from a volume whose contacts nearly all lie along one line (or
/// one plane in 3D); inverting it would amplify noise in ε and κ by that factor.
pub const MAX_FABRIC_CONDITION: Real = 1e8;

/// Relative eigenvalue gap below which an orientation is undefined (returned as NaN).
pub const DEGENERATE_GAP: Real = 1e-9;

/// The symmetric part ½(T + Tᵀ).
pub fn sym(t: &Matrix) -> Matrix {
    (t + t.transpose()) * 0.5
}

/// Trace over the first `d` axes.
pub fn trace(t: &Matrix, d: usize) -> Real {
    (0..d).map(|i| t[(i, i)]).sum()
}

/// Eigenvalues (ascending) and the eigenvector of the largest, of the symmetric part of
/// `t` restricted to the first `d` axes. Eigenvalues beyond `d` are NaN.
pub fn sym_eigen(t: &Matrix, d: usize) -> ([Real; 3], Vector) {
    let s = sym(t);
    if s.iter().any(|v| !v.is_finite()) {
        return ([Real::NAN; 3], Vector::repeat(Real::NAN));
    }
    if d == 2 {
        let (a, b, c) = (s[(0, 0)], s[(0, 1)], s[(1, 1)]);
        let mean = 0.5 * (a + c);
        let half = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        let theta = 0.5 * (2.0 * b).atan2(a - c);
        (
            [mean - half, mean + half, Real::NAN],
            Vector::new(theta.cos(), theta.sin(), 0.0),
        )
    } else {
        let e = nalgebra::SymmetricEigen::new(s);
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
        let vals = idx.map(|i| e.eigenvalues[i]);
        let v = e.eigenvectors.column(idx[2]).into_owned();
        (vals, v)
    }
}

/// Eigenvalues (ascending) and major eigenvector, as [`sym_eigen`] gives them.
pub type Eigen = ([Real; 3], Vector);

/// λmax − λmin of the symmetric part.
pub fn deviator(t: &Matrix, d: usize) -> Real {
    deviator_of(&sym_eigen(t, d), d)
}

/// [`deviator`] from the tensor's [`sym_eigen`].
pub fn deviator_of((l, _): &Eigen, d: usize) -> Real {
    l[d - 1] - l[0]
}

/// Angle of the major eigenvector of the symmetric part from axis 0 (x or r), in
/// (−π/2, π/2]. In 3D the angle is that of the eigenvector's projection on the plane of
/// axes 0 and 1. NaN where the major eigenvalue is (nearly) degenerate, or (3D) where
/// the major eigenvector is (nearly) along axis 2.
pub fn orientation(t: &Matrix, d: usize) -> Real {
    orientation_of(&sym_eigen(t, d), d)
}

/// [`orientation`] from the tensor's [`sym_eigen`].
pub fn orientation_of((l, v): &Eigen, d: usize) -> Real {
    let scale = l[..d].iter().map(|x| x.abs()).fold(0.0, Real::max);
    if scale.is_nan() || scale <= 0.0 || l[d - 1] - l[d - 2] <= DEGENERATE_GAP * scale {
        return Real::NAN;
    }
    if d == 2 {
        // The closed form gives ½ atan2(·) ∈ (−π/2, π/2] directly.
        return v.y.atan2(v.x);
    }
    if v.x.hypot(v.y) <= DEGENERATE_GAP.sqrt() {
        return Real::NAN;
    }
    fold_half_turn(v.y.atan2(v.x))
}

/// Maps an angle in (−π, π] to the equivalent direction angle in (−π/2, π/2].
pub fn fold_half_turn(mut a: Real) -> Real {
    if a > FRAC_PI_2 {
        a -= PI;
    } else if a <= -FRAC_PI_2 {
        a += PI;
    }
    a
}

/// The inverse of a symmetric positive semi-definite tensor (a fabric) on the first `d`
/// axes, or `None` where it is singular or its condition number exceeds
/// [`MAX_FABRIC_CONDITION`]. Components beyond `d` are zero.
pub fn inverse_spd(f: &Matrix, d: usize) -> Option<Matrix> {
    inverse_spd_of(f, &sym_eigen(f, d), d)
}

/// [`inverse_spd`] where `f`'s [`sym_eigen`] is at hand.
pub fn inverse_spd_of(f: &Matrix, (l, _): &Eigen, d: usize) -> Option<Matrix> {
    let (lmin, lmax) = (l[0], l[d - 1]);
    if lmax.is_nan() || lmax <= 0.0 || lmin.is_nan() || lmin <= lmax / MAX_FABRIC_CONDITION {
        return None;
    }
    let s = sym(f);
    if d == 2 {
        let det = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
        let mut inv = Matrix::zeros();
        inv[(0, 0)] = s[(1, 1)] / det;
        inv[(1, 1)] = s[(0, 0)] / det;
        inv[(0, 1)] = -s[(0, 1)] / det;
        inv[(1, 0)] = -s[(1, 0)] / det;
        Some(inv)
    } else {
        s.try_inverse()
    }
}

/// Frobenius norm over the components that exist in dimension `d` (`rows`, `cols` give
/// which rows and columns take part).
pub fn norm_of(t: &Matrix, rows: &[usize], cols: &[usize]) -> Real {
    let mut s = 0.0;
    for &i in rows {
        for &j in cols {
            s += t[(i, j)] * t[(i, j)];
        }
    }
    s.sqrt()
}

/// `a / b`; NaN where it is undefined (0/0, x/0, NaN or infinite inputs). A quotient of
/// finite numbers beyond the range of a double stays infinite, so that the table, which
/// writes every infinity as NaN, says that it overflowed (`FieldTable::build`).
pub fn ratio(a: Real, b: Real) -> Real {
    let r = a / b;
    if r.is_finite() || (r.is_infinite() && a.is_finite() && b.is_finite() && b != 0.0) {
        r
    } else {
        Real::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_2d_of_a_rotated_diagonal_tensor() {
        for &theta in &[0.0, 0.3, -0.7, 1.2, 1.55, -1.5] {
            let (c, s) = (theta as Real).cos_sin_pair();
            let r = Matrix::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            let t = r * Matrix::from_diagonal(&Vector::new(3.0, 1.0, 0.0)) * r.transpose();
            let a = orientation(&t, 2);
            let expect = fold_half_turn(theta);
            assert!((a - expect).abs() < 1e-12, "{theta}: {a} vs {expect}");
            assert!((deviator(&t, 2) - 2.0).abs() < 1e-12);
            let t3 = r * Matrix::from_diagonal(&Vector::new(3.0, 1.0, 0.5)) * r.transpose();
            assert!((orientation(&t3, 3) - expect).abs() < 1e-9);
            assert!((deviator(&t3, 3) - 2.5).abs() < 1e-12);
        }
    }

    #[test]
    fn isotropic_tensors_have_no_orientation() {
        let t = Matrix::identity() * 2.5;
        assert!(orientation(&t, 2).is_nan());
        assert!(orientation(&t, 3).is_nan());
        // A perturbation at rounding level does not make one up.
        let mut p = t;
        p[(0, 1)] = 1e-17;
        p[(1, 0)] = 1e-17;
        assert!(orientation(&p, 2).is_nan());
    }

    #[test]
    fn singular_and_ill_conditioned_fabrics_are_not_inverted() {
        let n = Vector::new(0.6, 0.8, 0.0);
        let one_contact = n * n.transpose();
        assert!(inverse_spd(&one_contact, 2).is_none());
        assert!(inverse_spd(&Matrix::zeros(), 2).is_none());
        let two =
            one_contact + Vector::new(0.8, -0.6, 0.0) * Vector::new(0.8, -0.6, 0.0).transpose();
        assert!(inverse_spd(&two, 3).is_none(), "rank 2 in 3D");
        let inv = inverse_spd(&two, 2).unwrap();
        let id = two * inv;
        for i in 0..2 {
            for j in 0..2 {
                assert!((id[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        let nearly = Matrix::from_diagonal(&Vector::new(1.0, 1e-9, 0.0));
        assert!(inverse_spd(&nearly, 2).is_none());
    }

    #[test]
    fn ratio_is_nan_where_undefined_and_infinite_only_where_it_overflows() {
        assert!(ratio(1.0, 0.0).is_nan());
        assert!(ratio(0.0, 0.0).is_nan());
        assert!(ratio(Real::INFINITY, 2.0).is_nan());
        assert_eq!(ratio(1.0, 4.0), 0.25);
        assert_eq!(ratio(1e300, -1e-10), Real::NEG_INFINITY);
    }

    trait CosSin {
        fn cos_sin_pair(self) -> (Real, Real);
    }
    impl CosSin for Real {
        fn cos_sin_pair(self) -> (Real, Real) {
            (self.cos(), self.sin())
        }
    }
}
