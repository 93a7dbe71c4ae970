//! Closed-form areas of a disk intersected with convex polygons and annuli (the `exact`
//! weight in 2D, and the cross-sections integrated over z in 3D).
//!
//! All functions take coordinates relative to the disk centre, so that their accuracy
//! does not depend on where the scene lies.

use super::slab_fraction::phi_minus_sin;
use granavg_model::Real;
use std::f64::consts::PI;

/// Most vertices of a clipped polygon handled without allocating.
const MAX_VERTS: usize = 24;

/// Area of the disk of radius `r` centred at the origin inside the convex polygon
/// `poly` (vertices counter-clockwise, at most 16).
///
/// The polygon is first clipped to the disk's bounding square (exactly, for the
/// axis-parallel edges of Cartesian cells), so that a cell much larger than the particle
/// does not bring its far corners into the arithmetic. The clipped polygon is then the
/// signed sum of the triangles (origin, P_i, P_{i+1}); each triangle meets the disk in
/// straight pieces (where the edge runs inside the circle: triangle area ½ u × v) and
/// circular sectors (where it runs outside: ½ r² ∠(u, v)).
pub fn disk_polygon_area(r: Real, poly: &[[Real; 2]]) -> Real {
    if !(r > 0.0) || poly.len() < 3 || poly.len() > 16 {
        return 0.0;
    }
    let mut a = [[0.0; 2]; MAX_VERTS];
    let mut b = [[0.0; 2]; MAX_VERTS];
    a[..poly.len()].copy_from_slice(poly);
    let mut n = poly.len();
    // Keep the side k·x ≥ −r of each of the square's four sides.
    for (axis, sign) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
        n = clip(&a[..n], &mut b, axis, sign, r);
        a = b;
        if n < 3 {
            return 0.0;
        }
    }
    let mut area = 0.0;
    for i in 0..n {
        area += triangle_disk_area(r, a[i], a[(i + 1) % n]);
    }
    area.clamp(0.0, PI * r * r)
}

/// Sutherland–Hodgman: the part of `poly` with `sign · x[axis] ≥ −r`, into `out`.
fn clip(
    poly: &[[Real; 2]],
    out: &mut [[Real; 2]; MAX_VERTS],
    axis: usize,
    sign: Real,
    r: Real,
) -> usize {
    let inside = |p: &[Real; 2]| sign * p[axis] >= -r;
    let bound = -sign * r;
    let mut n = 0;
    for i in 0..poly.len() {
        let p = poly[i];
        let q = poly[(i + 1) % poly.len()];
        let (pi, qi) = (inside(&p), inside(&q));
        if pi && n < MAX_VERTS {
            out[n] = p;
            n += 1;
        }
        if pi != qi && n < MAX_VERTS {
            // Crossing point on the clip line; exact along an edge parallel to the axis
            // perpendicular to it (q[o] == p[o]).
            let o = 1 - axis;
            let t = (bound - p[axis]) / (q[axis] - p[axis]);
            let mut x = [0.0; 2];
            x[axis] = bound;
            x[o] = if q[o] == p[o] {
                p[o]
            } else {
                p[o] + t * (q[o] - p[o])
            };
            out[n] = x;
            n += 1;
        }
    }
    n
}

/// Signed area of the disk (radius `r`, origin) ∩ triangle (origin, `p`, `q`).
fn triangle_disk_area(r: Real, p: [Real; 2], q: [Real; 2]) -> Real {
    let cross = |u: [Real; 2], v: [Real; 2]| u[0] * v[1] - u[1] * v[0];
    let dot = |u: [Real; 2], v: [Real; 2]| u[0] * v[0] + u[1] * v[1];
    let sector = |u: [Real; 2], v: [Real; 2]| 0.5 * r * r * cross(u, v).atan2(dot(u, v));
    let d = [q[0] - p[0], q[1] - p[1]];
    let aa = dot(d, d);
    if aa == 0.0 {
        return 0.0;
    }
    // |p + t d|² = r²  ⇔  aa t² + 2 b t + c = 0.
    let b = dot(p, d);
    let c = dot(p, p) - r * r;
    // b² − aa·c = |d|² r² − (p × d)², without the cancellation of the first form.
    let pd = cross(p, d);
    let disc = aa * r * r - pd * pd;
    let (mut t1, mut t2) = (0.0, 0.0);
    if disc > 0.0 {
        let sq = disc.sqrt();
        // Stable roots: the larger-magnitude one first, the other from the product.
        let big = -(b + b.signum() * sq);
        let (r1, r2) = if big != 0.0 {
            let x = big / aa;
            let y = c / big;
            (x.min(y), x.max(y))
        } else {
            (-sq / aa, sq / aa)
        };
        t1 = r1.clamp(0.0, 1.0);
        t2 = r2.clamp(0.0, 1.0);
    }
    // The ends themselves where the segment starts or ends inside: p + 1·(q − p) is not q
    // in floating point, and next to the centre the sector between two nearby but unequal
    // points can span any angle (a cell corner 2e-16 from the centre made 0.3 % of error).
    let at = |t: Real| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            [p[0] + t * d[0], p[1] + t * d[1]]
        }
    };
    if t2 <= t1 {
        return sector(p, q);
    }
    let (u, v) = (at(t1), at(t2));
    sector(p, u) + 0.5 * cross(u, v) + sector(v, q)
}

/// Area of the intersection of the disk of radius `r1` at the origin with the disk of
/// radius `r2` whose centre is at distance `d` (the lens).
///
/// The lens is two circular segments cut by the common chord. The chord lies at
/// x₁ = (d² + r₁² − r₂²)/(2d) from the first centre and has half-length c (Heron's
/// formula over the triangle of the two radii and d, factored so that d ≈ r₂ ≫ r₁ — a
/// small particle on a large ring — keeps its precision); each segment of half-angle θ
/// has area r²(2θ − sin 2θ)/2, evaluated without cancellation for small θ.
pub fn lens_area(r1: Real, r2: Real, d: Real) -> Real {
    if !(r1 > 0.0 && r2 > 0.0) {
        return 0.0;
    }
    let d = d.abs();
    if d >= r1 + r2 {
        return 0.0;
    }
    if d <= (r1 - r2).abs() {
        let r = r1.min(r2);
        return PI * r * r;
    }
    let t = d - r2;
    let x1 = (t * (d + r2) + r1 * r1) / (2.0 * d);
    let x2 = ((d - r1) * (d + r1) + r2 * r2) / (2.0 * d);
    let heron = (r1 - t) * (r1 + t) * ((d + r2) - r1) * ((d + r2) + r1);
    let c = heron.max(0.0).sqrt() / (2.0 * d);
    let th1 = c.atan2(x1);
    let th2 = c.atan2(x2);
    0.5 * (r1 * r1 * phi_minus_sin(2.0 * th1) + r2 * r2 * phi_minus_sin(2.0 * th2))
}

/// Area of the disk of radius `a` whose centre is at distance `d` from the axis, inside
/// the annulus `r_lo ≤ r ≤ r_hi` about the axis.
pub fn disk_annulus_area(a: Real, d: Real, r_lo: Real, r_hi: Real) -> Real {
    (lens_area(a, r_hi, d) - lens_area(a, r_lo, d)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: Real, x1: Real, y0: Real, y1: Real) -> [[Real; 2]; 4] {
        [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    #[test]
    fn disk_in_rectangles_by_hand() {
        let a = 2.0;
        let full = PI * a * a;
        // Rectangle holding the disk; half-planes through the centre; a quadrant.
        assert!((disk_polygon_area(a, &rect(-3.0, 3.0, -3.0, 3.0)) - full).abs() < 1e-14);
        assert!((disk_polygon_area(a, &rect(0.0, 3.0, -3.0, 3.0)) - full / 2.0).abs() < 1e-14);
        assert!((disk_polygon_area(a, &rect(0.0, 3.0, 0.0, 3.0)) - full / 4.0).abs() < 1e-14);
        // Rectangle inside the disk: its own area.
        assert!((disk_polygon_area(a, &rect(-1.0, 1.0, -0.5, 1.2)) - 2.0 * 1.7).abs() < 1e-14);
        // Missing the disk.
        assert_eq!(disk_polygon_area(a, &rect(2.5, 3.0, -1.0, 1.0)), 0.0);
        // Strip a/2 < x: segment with half-angle π/3: a²(π/3 − √3/4).
        let seg = a * a * (PI / 3.0 - 3f64.sqrt() / 4.0);
        assert!((disk_polygon_area(a, &rect(1.0, 9.0, -9.0, 9.0)) - seg).abs() < 1e-14);
        // Quadrant x > a/2, y > a/2 by an independent integral: ∫_{a/2}^{√(a²−a²/4)}
        // (√(a²−x²) − a/2) dx with the antiderivative ½(x√(a²−x²) + a² asin(x/a)) − x a/2.
        let g = |x: Real| 0.5 * (x * (a * a - x * x).sqrt() + a * a * (x / a).asin()) - x * a / 2.0;
        let q = g((a * a * 0.75).sqrt()) - g(a / 2.0);
        assert!((disk_polygon_area(a, &rect(1.0, 9.0, 1.0, 9.0)) - q).abs() < 1e-13);
    }

    #[test]
    fn disk_cut_by_a_tilted_edge_is_a_segment() {
        // A big parallelogram whose left edge is the line through (0.3, 0) with direction
        // (1, 2)/√5: the disk (r = 1) part to its right of it is the segment beyond the
        // chord at distance 0.3·2/√5 from the centre, half-angle acos(that).
        let s5 = 5f64.sqrt();
        let poly = [
            [0.3 - 10.0, -20.0],
            [40.0, -20.0],
            [40.0 + 20.0, 20.0],
            [0.3 + 10.0, 20.0],
        ];
        let h = 0.6 / s5;
        let th = h.acos();
        let seg = th - h * (1.0 - h * h).sqrt();
        let got = disk_polygon_area(1.0, &poly);
        assert!((got - seg).abs() < 1e-14, "{got} vs {seg}");
    }

    #[test]
    fn lens_by_hand_and_limits() {
        // Two unit disks at distance 1: 2π/3 − √3/2.
        assert!((lens_area(1.0, 1.0, 1.0) - (2.0 * PI / 3.0 - 3f64.sqrt() / 2.0)).abs() < 1e-15);
        assert_eq!(lens_area(1.0, 1.0, 2.0), 0.0);
        assert!((lens_area(0.5, 3.0, 1.0) - PI * 0.25).abs() < 1e-15);
        // A small disk on a huge circle through its centre: half of it, nearly (the
        // big circle's curvature takes a²·a/(… R) away): compare with the half-plane.
        let r = lens_area(1e-3, 1e3, 1e3);
        assert!((r / (PI * 1e-6 * 0.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn annulus_against_a_fine_grid_count() {
        // Independent check: count the cells of a fine grid over the disk whose centres
        // lie in the annulus (midpoint rule; error ~ perimeter × cell size).
        let (a, d, rl, rh) = (1.0, 1.3, 0.8, 1.9);
        let m = 4000;
        let h = 2.0 * a / m as Real;
        let mut count = 0usize;
        for i in 0..m {
            let x = -a + (i as Real + 0.5) * h;
            for j in 0..m {
                let y = -a + (j as Real + 0.5) * h;
                let r = ((x + d) * (x + d) + y * y).sqrt();
                if x * x + y * y <= a * a && r >= rl && r <= rh {
                    count += 1;
                }
            }
        }
        let grid = count as Real * h * h;
        let exact = disk_annulus_area(a, d, rl, rh);
        assert!((grid - exact).abs() < 2e-4, "{grid} vs {exact}");
    }
}
