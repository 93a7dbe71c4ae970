//! The fraction of a disk or sphere between two parallel planes (the `slices` weight).
//!
//! Every formula works in units of the particle radius, on signed plane distances measured
//! from the particle centre, so that a scene far from the origin gives the same numbers.
//! Tiny caps are computed without the cancellation of the textbook forms (see
//! [`phi_minus_sin`]), so a particle just touching a plane still gets a weight accurate to
//! a few ulps of itself, not of the particle.

use granavg_model::{Dimension, Real};
use std::f64::consts::PI;

/// `φ − sin φ` without cancellation for small φ (where both terms are ≈ φ and the
/// difference is ≈ φ³/6): the Taylor series, nested, below φ = 1; the direct form above,
/// where at most a factor 6 of precision is lost.
pub fn phi_minus_sin(phi: Real) -> Real {
    if phi.abs() < 1.0 {
        let p2 = phi * phi;
        // φ³/3! (1 − φ²/(4·5) (1 − φ²/(6·7) (1 − …))): the omitted term is < 1e-16 at φ = 1.
        let mut t = 1.0;
        for d in [342.0, 272.0, 210.0, 156.0, 110.0, 72.0, 42.0, 20.0] {
            t = 1.0 - p2 / d * t;
        }
        phi * p2 / 6.0 * t
    } else {
        phi - phi.sin()
    }
}

/// Fraction of the particle (disk area in 2D, sphere volume in 3D) in a cap of height
/// `h` (in units of the radius, clamped to `0..=2`).
///
/// Disk: the cap subtends the angle φ = 4 asin(√(h/2)) at the centre (since
/// 1 − cos(φ/2) = h) and has area a²(φ − sin φ)/2, so the fraction is (φ − sin φ)/(2π).
/// Sphere: the cap volume is π a³ h²(3 − h)/3, so the fraction is h²(3 − h)/4.
pub fn cap_fraction(dim: Dimension, h: Real) -> Real {
    let h = h.clamp(0.0, 2.0);
    match dim {
        Dimension::Two => {
            let phi = 4.0 * (0.5 * h).sqrt().asin();
            phi_minus_sin(phi) / (2.0 * PI)
        }
        Dimension::Three => 0.25 * h * h * (3.0 - h),
    }
}

/// Fraction of a particle between the planes at signed distances `lo < hi` from its
/// centre, both in units of its radius (values beyond ±1 mean the plane misses it).
///
/// The fraction is written as a difference of caps taken on the side where they are
/// small, so thin slabs and tiny caps keep their relative accuracy; a slab holding the
/// whole particle gives exactly 1.
pub fn slab_fraction(dim: Dimension, lo: Real, hi: Real) -> Real {
    let lo = lo.max(-1.0);
    let hi = hi.min(1.0);
    if !(hi > lo) {
        return 0.0;
    }
    let f = if hi <= 0.0 {
        cap_fraction(dim, 1.0 + hi) - cap_fraction(dim, 1.0 + lo)
    } else if lo >= 0.0 {
        cap_fraction(dim, 1.0 - lo) - cap_fraction(dim, 1.0 - hi)
    } else {
        1.0 - cap_fraction(dim, 1.0 + lo) - cap_fraction(dim, 1.0 - hi)
    };
    f.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_minus_sin_matches_direct_form_where_that_is_accurate() {
        for &phi in &[0.999, 0.9, 0.5, 1.0, 2.0, 6.0] {
            let direct = phi - f64::sin(phi);
            assert!((phi_minus_sin(phi) - direct).abs() <= 1e-15 * direct.max(1e-3) * 20.0);
        }
        // Tiny angle: φ³/6 − φ⁵/120 to machine precision.
        let phi: Real = 1e-4;
        let series = phi * phi * phi / 6.0 - phi.powi(5) / 120.0;
        assert!((phi_minus_sin(phi) / series - 1.0).abs() < 1e-15);
    }

    #[test]
    fn hand_values() {
        // Half a disk/sphere on either side of a plane through the centre.
        for dim in [Dimension::Two, Dimension::Three] {
            assert!((slab_fraction(dim, -5.0, 0.0) - 0.5).abs() < 1e-15);
            assert!((slab_fraction(dim, 0.0, 5.0) - 0.5).abs() < 1e-15);
            assert_eq!(slab_fraction(dim, -1.0, 1.0), 1.0);
            assert_eq!(slab_fraction(dim, -7.0, 3.0), 1.0);
            assert_eq!(slab_fraction(dim, 1.0, 3.0), 0.0);
        }
        // Disk cap of height a/2: chord at distance a/2, half-angle π/3,
        // area a²(π/3 − √3/4), fraction 1/3 − √3/(4π).
        let f = slab_fraction(Dimension::Two, 0.5, 1.0);
        assert!((f - (1.0 / 3.0 - 3f64.sqrt() / (4.0 * PI))).abs() < 1e-15);
        // Sphere cap of height a/2: π a³ (1/4)(5/2)/3 = 5π/24 a³, fraction 5/32.
        let f = slab_fraction(Dimension::Three, 0.5, 1.0);
        assert!((f - 5.0 / 32.0).abs() < 1e-15);
        // Disk slab |x| < a/2: 1 − 2 (1/3 − √3/(4π)).
        let f = slab_fraction(Dimension::Two, -0.5, 0.5);
        assert!((f - (1.0 / 3.0 + 3f64.sqrt() / (2.0 * PI))).abs() < 1e-15);
    }

    #[test]
    fn tiny_caps_keep_relative_accuracy() {
        // Disk cap of height h ≪ a: area ≈ (4√2/3) a² h^{3/2} (1 − 3h/20), fraction /π.
        // h = 2⁻³³ so that 1 − h is exact and the test sees the formula, not the input.
        let h: Real = 0.5f64.powi(33);
        let approx = 4.0 * 2f64.sqrt() / 3.0 * h.powf(1.5) * (1.0 - 0.15 * h) / PI;
        let f = slab_fraction(Dimension::Two, 1.0 - h, 2.0);
        assert!((f / approx - 1.0).abs() < 1e-12, "{f} vs {approx}");
        // Sphere cap of height h: 3h²/4 − h³/4.
        let f = slab_fraction(Dimension::Three, -2.0, -1.0 + h);
        assert!((f / (0.75 * h * h - 0.25 * h * h * h) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn slabs_add_up() {
        for dim in [Dimension::Two, Dimension::Three] {
            let cuts = [-1.5, -0.7, -0.01, 0.0, 0.003, 0.4, 0.99, 1.2];
            let total: Real = cuts
                .windows(2)
                .map(|w| slab_fraction(dim, w[0], w[1]))
                .sum();
            assert!((total - 1.0).abs() < 1e-15);
        }
    }
}
