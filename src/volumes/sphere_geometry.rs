//! Volumes of a ball intersected with cells and cylindrical shells (the `exact` weight
//! in 3D): the closed-form disk cross-sections of [`disk_geometry`] integrated over z
//! with [`tanh_sinh`] between the heights where the cross-section is not smooth.
//!
//! Tolerance: each piece is refined until successive levels agree to 1e-14 a³ (the error of the last level is far smaller: the convergence is quadratic in the level), so the
//! weight (volume / (4π a³/3)) is accurate to better than 1e-13 absolute, which the
//! tests check against closed forms (caps, octants, halves).

use super::{disk_geometry, tanh_sinh};
use granavg_model::Real;

/// Most breakpoints a prism cross-section can have: 2 per vertex and per edge of a
/// quadrilateral, plus the two ends.
const MAX_BREAKS: usize = 2 * 8 + 2;

/// Roots of `A z² + 2 B z + C = 0` inside `(lo, hi)`, appended to `out[..*len]`.
fn push_roots(
    aa: Real,
    b: Real,
    c: Real,
    lo: Real,
    hi: Real,
    out: &mut [Real; MAX_BREAKS],
    len: &mut usize,
) {
    let disc = b * b - aa * c;
    if !(disc > 0.0) || aa == 0.0 {
        return;
    }
    let sq = disc.sqrt();
    let big = -(b + if b >= 0.0 { sq } else { -sq });
    let roots = if big != 0.0 {
        [big / aa, c / big]
    } else {
        [-sq / aa, sq / aa]
    };
    for r in roots {
        if r > lo && r < hi && *len < MAX_BREAKS {
            out[*len] = r;
            *len += 1;
        }
    }
}

/// ∫ f over `[lo, hi]` split at the sorted breakpoints `breaks`.
fn integrate_pieces<F: FnMut(Real) -> Real>(mut f: F, breaks: &mut [Real], tol: Real) -> Real {
    breaks.sort_unstable_by(|a, b| a.total_cmp(b));
    let mut v = 0.0;
    for w in breaks.windows(2) {
        if w[1] > w[0] {
            v += tanh_sinh::integrate(&mut f, w[0], w[1], tol);
        }
    }
    v
}

/// Volume of the ball of radius `a` at the origin inside the prism cell whose
/// cross-section at height z (`z0 ≤ z ≤ z1`) is the convex polygon `poly + q z`
/// (vertices counter-clockwise; `q` is the shear of a triclinic cell, 0 for a box).
pub fn ball_prism_volume(a: Real, poly: &[[Real; 2]; 4], q: [Real; 2], z0: Real, z1: Real) -> Real {
    let lo = z0.max(-a);
    let hi = z1.min(a);
    if !(hi > lo) {
        return 0.0;
    }
    let mut breaks = [0.0; MAX_BREAKS];
    breaks[0] = lo;
    breaks[1] = hi;
    let mut len = 2;
    let qq = q[0] * q[0] + q[1] * q[1];
    for i in 0..4 {
        let p = poly[i];
        // A vertex on the circle: |p + q z|² = a² − z².
        let pp = p[0] * p[0] + p[1] * p[1];
        push_roots(
            qq + 1.0,
            p[0] * q[0] + p[1] * q[1],
            pp - a * a,
            lo,
            hi,
            &mut breaks,
            &mut len,
        );
        // An edge line tangent: (α + β z)² = a² − z², α, β along the edge's unit normal.
        let e = poly[(i + 1) % 4];
        let (dx, dy) = (e[0] - p[0], e[1] - p[1]);
        let l = (dx * dx + dy * dy).sqrt();
        if l > 0.0 {
            let n = [dy / l, -dx / l];
            let alpha = n[0] * p[0] + n[1] * p[1];
            let beta = n[0] * q[0] + n[1] * q[1];
            push_roots(
                beta * beta + 1.0,
                alpha * beta,
                alpha * alpha - a * a,
                lo,
                hi,
                &mut breaks,
                &mut len,
            );
        }
    }
    let tol = 1e-14 * a * a * a;
    integrate_pieces(
        |z| {
            let rho = ((a - z) * (a + z)).max(0.0).sqrt();
            let shifted = poly.map(|v| [v[0] + q[0] * z, v[1] + q[1] * z]);
            disk_geometry::disk_polygon_area(rho, &shifted)
        },
        &mut breaks[..len],
        tol,
    )
}

/// Volume of the ball of radius `a` whose centre is at distance `d` from the z axis,
/// inside the cylinder `r ≤ r_cyl` (unbounded in z): 2∫₀^a L(ρ(z), r_cyl, d) dz with the
/// lens L, split where the cross-section circle touches the cylinder (ρ = |d − r_cyl| or
/// ρ = d + r_cyl).
pub fn ball_cylinder_volume(a: Real, d: Real, r_cyl: Real) -> Real {
    if !(a > 0.0) || !(r_cyl > 0.0) || d >= a + r_cyl {
        return 0.0;
    }
    if d + a <= r_cyl {
        return 4.0 / 3.0 * std::f64::consts::PI * a * a * a;
    }
    let mut breaks = [0.0; MAX_BREAKS];
    breaks[1] = a;
    let mut len = 2;
    for rho in [(d - r_cyl).abs(), d + r_cyl] {
        if rho < a {
            let z = ((a - rho) * (a + rho)).sqrt();
            if z > 0.0 && z < a {
                breaks[len] = z;
                len += 1;
            }
        }
    }
    let tol = 0.5e-14 * a * a * a;
    2.0 * integrate_pieces(
        |z| {
            let rho = ((a - z) * (a + z)).max(0.0).sqrt();
            disk_geometry::lens_area(rho, r_cyl, d)
        },
        &mut breaks[..len],
        tol,
    )
}

/// Volume of the ball of radius `a` whose centre is at distance `d` from the z axis,
/// inside the cylindrical shell `r_lo ≤ r ≤ r_hi` (unbounded in z).
pub fn ball_shell_volume(a: Real, d: Real, r_lo: Real, r_hi: Real) -> Real {
    (ball_cylinder_volume(a, d, r_hi) - ball_cylinder_volume(a, d, r_lo)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rect(x0: Real, x1: Real, y0: Real, y1: Real) -> [[Real; 2]; 4] {
        [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    #[test]
    fn ball_in_boxes_by_symmetry_and_caps() {
        let a = 0.7;
        let v = 4.0 / 3.0 * PI * a * a * a;
        let big = 10.0;
        let f = |poly, z0, z1| ball_prism_volume(a, &poly, [0.0, 0.0], z0, z1) / v;
        assert!((f(rect(-big, big, -big, big), -big, big) - 1.0).abs() < 1e-13);
        assert!((f(rect(0.0, big, -big, big), -big, big) - 0.5).abs() < 1e-13);
        assert!((f(rect(0.0, big, 0.0, big), -big, big) - 0.25).abs() < 1e-13);
        assert!((f(rect(0.0, big, 0.0, big), 0.0, big) - 0.125).abs() < 1e-13);
        // Cap of height a/2 cut by x = a/2: 5/32 of the ball.
        assert!((f(rect(a / 2.0, big, -big, big), -big, big) - 5.0 / 32.0).abs() < 1e-13);
        // The same cap cut by z = a/2 (integration endpoint instead of breakpoint).
        assert!((f(rect(-big, big, -big, big), a / 2.0, big) - 5.0 / 32.0).abs() < 1e-13);
    }

    #[test]
    fn small_ball_in_a_huge_cell_keeps_its_precision() {
        // A ball of radius 1e-3 cut by x = 0 and z = 0 in a cell 1e6 radii wide: a quarter.
        let a = 1e-3;
        let v = 4.0 / 3.0 * PI * a * a * a;
        let w = ball_prism_volume(a, &rect(0.0, 1e3, -1e3, 1e3), [0.0, 0.0], 0.0, 1e3) / v;
        assert!((w - 0.25).abs() < 1e-13, "{w}");
        let w = ball_prism_volume(a, &rect(-1e3, 0.0, -1e3, 0.0), [0.0, 0.0], -1e3, 0.0) / v;
        assert!((w - 0.125).abs() < 1e-13, "{w}");
    }

    #[test]
    fn sheared_prism_equals_a_slab_when_only_z_cuts() {
        // A sheared prism that holds the ball sideways: only the z planes cut.
        let a = 1.0;
        let v = 4.0 / 3.0 * PI;
        let w = ball_prism_volume(a, &rect(-5.0, 5.0, -5.0, 5.0), [0.3, -0.2], -0.5, 2.0) / v;
        let cap = 0.25 * 0.25 * (3.0 - 0.5); // h = 0.5 below z = −0.5
        assert!((w - (1.0 - cap)).abs() < 1e-13);
    }

    #[test]
    fn ball_in_shells_by_hand() {
        let a = 0.5;
        let v = 4.0 / 3.0 * PI * a * a * a;
        // A shell holding the ball; the ball centred on the axis inside a cylinder.
        assert!((ball_shell_volume(a, 3.0, 2.0, 4.0) / v - 1.0).abs() < 1e-13);
        assert!((ball_shell_volume(a, 0.0, 0.0, 0.6) / v - 1.0).abs() < 1e-13);
        // Centred on the axis, cylinder r < a/2: ∫ π min(ρ², a²/4) dz closed form:
        // 2[π a²/4 z₀ + π ∫_{z₀}^{a} (a² − z²) dz], z₀ = √3 a / 2.
        let z0 = 3f64.sqrt() * a / 2.0;
        let want = 2.0
            * (PI * a * a / 4.0 * z0 + PI * (a * a * (a - z0) - (a.powi(3) - z0.powi(3)) / 3.0));
        assert!((ball_shell_volume(a, 0.0, 0.0, a / 2.0) / want - 1.0).abs() < 1e-13);
    }
}
