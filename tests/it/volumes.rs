//! Volumes and weights (issue 4 "Volumes, weights"; issue 7 awkward geometry).
//!
//! Truths used here: closed forms written out in the tests (caps, halves, a disk inside
//! a cell), the independent quadrature and polygon kernels against the slab formula,
//! conservation (weights sum to the part of the particle inside the region), and the
//! known volume fraction of a lattice.

use granavg::model::{Dimension, Real, SimBox, Vector};
use granavg::volumes::disk_geometry::disk_polygon_area;
use granavg::volumes::slab_fraction::slab_fraction;
use granavg::volumes::sphere_geometry::ball_prism_volume;
use granavg::volumes::{CartesianGrid, CylindricalRings, Volumes, WeightScheme};
use proptest::prelude::*;
use std::f64::consts::PI;

const SCHEMES: [WeightScheme; 3] = [
    WeightScheme::Center,
    WeightScheme::Slices,
    WeightScheme::Exact,
];

fn dims() -> [Dimension; 2] {
    [Dimension::Two, Dimension::Three]
}

fn weights(
    v: &dyn Volumes,
    x: Vector,
    a: Real,
    dim: Dimension,
    s: WeightScheme,
) -> Vec<(u32, Real)> {
    let mut out = Vec::new();
    v.weights(&x, a, dim, s, &mut out);
    out
}

fn total(w: &[(u32, Real)]) -> Real {
    w.iter().map(|e| e.1).sum()
}

fn assert_well_formed(w: &[(u32, Real)], n: usize) {
    for p in w.windows(2) {
        assert!(p[0].0 < p[1].0, "indices ascending and unique: {w:?}");
    }
    for &(i, x) in w {
        assert!((i as usize) < n);
        assert!(x.is_finite() && x > 0.0 && x <= 1.0, "{w:?}");
    }
}

fn particle_volume(dim: Dimension, a: Real) -> Real {
    match dim {
        Dimension::Two => PI * a * a,
        Dimension::Three => 4.0 / 3.0 * PI * a * a * a,
    }
}

#[test]
fn slices_equal_exact_for_cartesian_slabs() {
    // Slabs along x over a box that holds the particles sideways: the slab formula
    // (closed-form caps) against the independent polygon area (2D) and the quadrature
    // of polygon areas over z (3D), for many positions and radii, to 1e-12.
    let lo = Vector::new(-3.0, -3.0, -3.0);
    let hi = Vector::new(3.0, 3.0, 3.0);
    let b = SimBox::orthogonal(lo, hi, [false; 3]);
    let mut worst: Real = 0.0;
    for dim in dims() {
        let g = CartesianGrid::new(&b, dim, &[24], None).unwrap();
        let dx = 6.0 / 24.0;
        for k in 0..40 {
            let x = -1.0 + 0.0537 * k as Real;
            let a = 0.01 + 0.017 * (k % 13) as Real;
            let p = Vector::new(x, 0.3, -0.2);
            let w = weights(&g, p, a, dim, WeightScheme::Slices);
            let e = weights(&g, p, a, dim, WeightScheme::Exact);
            assert_eq!(w.len(), e.len());
            for (ws, we) in w.iter().zip(&e) {
                assert_eq!(ws.0, we.0);
                // Independent: the cell as a rectangle in local coordinates.
                let x0 = -3.0 + ws.0 as Real * dx - x;
                let x1 = x0 + dx;
                let rect = [[x0, -3.3], [x1, -3.3], [x1, 2.7], [x0, 2.7]];
                let indep = match dim {
                    Dimension::Two => disk_polygon_area(a, &rect),
                    Dimension::Three => ball_prism_volume(a, &rect, [0.0, 0.0], -2.8, 3.2),
                } / particle_volume(dim, a);
                worst = worst.max((ws.1 - indep).abs()).max((ws.1 - we.1).abs());
            }
        }
    }
    assert!(worst < 1e-12, "largest slices − exact difference {worst:e}");
}

/// Volume fraction per cell of a jittered square (2D) / cubic (3D) lattice of particles
/// of radius 1 at spacing 2.5, in `n` cells per side over a region incommensurate with
/// the lattice (offset by `offset` spacings).
fn lattice_nu(dim: Dimension, scheme: WeightScheme, n: usize, offset: Real) -> Vec<Real> {
    let a = 1.0;
    let s = 2.5 * a;
    let m = 26; // lattice sites per side
    let nd = dim.count();
    let len = m as Real * s;
    let b = SimBox::orthogonal(Vector::zeros(), Vector::new(len, len, len), [false; 3]);
    let (lo, hi) = ((1.0 + offset) * s, (1.0 + offset + 22.37) * s);
    let region = [lo, hi, lo, hi, lo, hi];
    let g = CartesianGrid::new(&b, dim, &vec![n; nd], Some(&region[..2 * nd])).unwrap();
    let mut sum = vec![0.0; g.len()];
    let mut out = Vec::new();
    let vp = particle_volume(dim, a);
    // Deterministic jitter of ±0.2a breaks the lattice's commensurability with cells.
    let jit = |i: usize, j: usize, k: usize, c: usize| {
        let h = (i * 73856093) ^ (j * 19349663) ^ (k * 83492791) ^ (c * 2654435761);
        ((h % 1000) as Real / 1000.0 - 0.5) * 0.4 * a
    };
    for i in 0..m {
        for j in 0..m {
            for k in 0..if nd == 3 { m } else { 1 } {
                let x = Vector::new(
                    i as Real * s + jit(i, j, k, 0),
                    j as Real * s + jit(i, j, k, 1),
                    if nd == 3 {
                        k as Real * s + jit(i, j, k, 2)
                    } else {
                        0.0
                    },
                );
                g.weights(&x, a, dim, scheme, &mut out);
                for &(v, w) in &out {
                    sum[v as usize] += w * vp;
                }
            }
        }
    }
    sum.iter()
        .enumerate()
        .map(|(v, m)| m / g.measure(v))
        .collect()
}

#[test]
fn the_three_weights_converge_as_volumes_grow() {
    // As cells grow from ~2.6 to ~11 spacings, the centre and slices fields approach
    // the exact-intersection field (RMS over cells and 3 region offsets), roughly as
    // particle size / cell size; all approach the lattice's ν = π a²/s² (π/(6·…) in 3D).
    for dim in dims() {
        let sizes: &[usize] = if dim == Dimension::Two {
            &[9, 6, 4, 2]
        } else {
            &[6, 4, 2]
        };
        let nu_true = match dim {
            Dimension::Two => PI / 6.25,
            Dimension::Three => 4.0 / 3.0 * PI / 2.5f64.powi(3),
        };
        let mut rows = Vec::new();
        for &n in sizes {
            let (mut dc, mut ds, mut de, mut cnt) = (0.0, 0.0, 0.0, 0.0);
            for off in [0.0, 0.31, 0.67] {
                let c = lattice_nu(dim, WeightScheme::Center, n, off);
                let s = lattice_nu(dim, WeightScheme::Slices, n, off);
                let e = lattice_nu(dim, WeightScheme::Exact, n, off);
                for v in 0..e.len() {
                    dc += (c[v] - e[v]).powi(2);
                    ds += (s[v] - e[v]).powi(2);
                    de += (e[v] - nu_true).powi(2);
                    cnt += 1.0;
                }
            }
            rows.push([(dc / cnt).sqrt(), (ds / cnt).sqrt(), (de / cnt).sqrt()]);
        }
        println!("{dim:?}: cells per side {sizes:?}: RMS [center−exact, slices−exact, exact−ν]: {rows:.4?}");
        for r in rows.windows(2) {
            assert!(r[1][0] < r[0][0] && r[1][1] < r[0][1], "{dim:?}: {rows:?}");
        }
        let (first, last) = (rows[0], rows[rows.len() - 1]);
        assert!(
            last[2] < first[2],
            "{dim:?}: exact vs lattice ν must shrink: {rows:?}"
        );
        // Slices is the closer approximation of the exact shares at every size.
        for r in &rows {
            assert!(r[1] < r[0], "{dim:?}: {rows:?}");
        }
    }
}

#[test]
fn exact_ring_weights_of_thin_rings_match_the_arc_length_rule() {
    // Rings 1/200 of a diameter wide: the exact annulus share is ≈ Δr × (length of the
    // circle of radius R inside the disk) / (π a²) with the arc's half-angle θ from
    // cos θ = (R² + d² − a²)/(2 R d), to the midpoint rule's error.
    let a: Real = 0.004;
    let d = 0.2;
    let dr = 2.0 * a / 200.0;
    let b = SimBox::orthogonal(
        Vector::new(-1.0, -1.0, 0.0),
        Vector::new(1.0, 1.0, 1.0),
        [false; 3],
    );
    let g = CylindricalRings::new(
        &b,
        Dimension::Two,
        [0.0, 0.0],
        0.1,
        0.3,
        (0.2 / dr).round() as usize,
    )
    .unwrap();
    let x = Vector::new(d * 0.6, d * 0.8, 0.0);
    for s in [WeightScheme::Slices, WeightScheme::Exact] {
        let w = weights(&g, x, a, Dimension::Two, s);
        assert_well_formed(&w, g.len());
        assert!(w.len() >= 200 && w.len() <= 202);
        assert!((total(&w) - 1.0).abs() < 1e-12, "{s:?} {}", total(&w));
    }
    let w = weights(&g, x, a, Dimension::Two, WeightScheme::Exact);
    let mut worst: Real = 0.0;
    // Away from the ends of the particle's radial range, where the arc length has
    // square-root behaviour that the midpoint rule does not follow.
    for &(v, wv) in &w[20..w.len() - 20] {
        let r = g.centre(v as usize, 0);
        let c = ((r * r + d * d - a * a) / (2.0 * r * d)).clamp(-1.0, 1.0);
        let arc = 2.0 * r * c.acos();
        let approx = arc * dr / (PI * a * a);
        worst = worst.max((wv / approx - 1.0).abs());
    }
    assert!(
        worst < 1e-4,
        "thin-ring exact weights off the arc rule by {worst:e}"
    );
}

#[test]
fn particles_bigger_than_the_volumes() {
    // A disk of radius 1 over cells of 0.1: a cell wholly inside the disk gets exactly
    // its area over the disk's, 0.01/π.
    let b = SimBox::orthogonal(Vector::zeros(), Vector::new(4.0, 4.0, 0.0), [false; 3]);
    let g = CartesianGrid::new(&b, Dimension::Two, &[40, 40], None).unwrap();
    let x = Vector::new(2.0, 2.0, 0.0);
    let w = weights(&g, x, 1.0, Dimension::Two, WeightScheme::Exact);
    assert_well_formed(&w, g.len());
    assert!((total(&w) - 1.0).abs() < 1e-12);
    let centre_cell = 20 + 40 * 20;
    let wc = w.iter().find(|e| e.0 == centre_cell).unwrap().1;
    assert!((wc - 0.01 / PI).abs() < 1e-15);
    // In 3D, a ball of radius 1 over cells of 0.25: the inner cell's share is
    // 0.25³ / (4π/3), and the weights sum to 1 (slices and exact).
    let b = SimBox::orthogonal(Vector::zeros(), Vector::new(4.0, 4.0, 4.0), [false; 3]);
    let g = CartesianGrid::new(&b, Dimension::Three, &[16, 16, 16], None).unwrap();
    let x = Vector::new(2.0, 2.0, 2.0);
    for s in [WeightScheme::Slices, WeightScheme::Exact] {
        let w = weights(&g, x, 1.0, Dimension::Three, s);
        assert_well_formed(&w, g.len());
        assert!((total(&w) - 1.0).abs() < 1e-12, "{s:?} {}", total(&w));
    }
    let w = weights(&g, x, 1.0, Dimension::Three, WeightScheme::Exact);
    let inner = 8 + 16 * (8 + 16 * 8);
    let wi = w.iter().find(|e| e.0 == inner).unwrap().1;
    assert!((wi - 0.25f64.powi(3) / (4.0 * PI / 3.0)).abs() < 1e-15);
}

#[test]
fn a_scene_shifted_by_1e5_gets_the_same_weights() {
    // Positions on a 2⁻¹⁰ lattice so that adding 1e5 is exact: any difference comes
    // from the weights' arithmetic, which works relative to the particle centre.
    let shift = 1e5;
    let pts: Vec<(Vector, Real)> = (0..60)
        .map(|k| {
            let f = |m: u32| ((k * m + 7) % 1024) as Real / 1024.0;
            (Vector::new(f(37), f(101), f(13)), 0.02 + 0.1 * f(59))
        })
        .collect();
    for dim in dims() {
        let mk_box = |o: Real| {
            SimBox::orthogonal(
                Vector::new(o, o, o),
                Vector::new(o + 1.0, o + 1.0, o + 1.0),
                [true, false, true],
            )
        };
        let bins: &[usize] = if dim == Dimension::Two {
            &[7, 5]
        } else {
            &[7, 5, 3]
        };
        let g0 = CartesianGrid::new(&mk_box(0.0), dim, bins, None).unwrap();
        let g1 = CartesianGrid::new(&mk_box(shift), dim, bins, None).unwrap();
        let r0 = CylindricalRings::new(&mk_box(0.0), dim, [0.5, 0.5], 0.0, 0.6, 9).unwrap();
        let r1 =
            CylindricalRings::new(&mk_box(shift), dim, [0.5 + shift, 0.5 + shift], 0.0, 0.6, 9)
                .unwrap();
        let sh = Vector::new(
            shift,
            shift,
            if dim == Dimension::Two { 0.0 } else { shift },
        );
        for (v0, v1) in [(&g0 as &dyn Volumes, &g1 as &dyn Volumes), (&r0, &r1)] {
            for s in SCHEMES {
                for (x, a) in &pts {
                    let mut x = *x;
                    if dim == Dimension::Two {
                        x.z = 0.0;
                    }
                    let w0 = weights(v0, x, *a, dim, s);
                    let w1 = weights(v1, x + sh, *a, dim, s);
                    assert_eq!(w0.len(), w1.len(), "{dim:?} {s:?} {x:?}");
                    for (p, q) in w0.iter().zip(&w1) {
                        assert_eq!(p.0, q.0);
                        assert!(
                            (p.1 - q.1).abs() <= 1e-9 * p.1.max(1e-3),
                            "{dim:?} {s:?} {p:?} {q:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn weights_do_not_allocate_once_warm() {
    let b = SimBox::orthogonal(Vector::zeros(), Vector::new(1.0, 1.0, 1.0), [true; 3]);
    let g = CartesianGrid::new(&b, Dimension::Three, &[10, 10, 10], None).unwrap();
    let mut out = Vec::with_capacity(64);
    let ptr = out.as_ptr();
    for k in 0..1000 {
        let x = Vector::new(k as Real * 0.0137, k as Real * 0.0071, k as Real * 0.0029);
        for s in SCHEMES {
            g.weights(&x, 0.02, Dimension::Three, s, &mut out);
            assert!(!out.is_empty());
        }
    }
    assert_eq!(out.as_ptr(), ptr, "the caller's buffer was reallocated");
}

fn grid_case() -> impl Strategy<Value = (usize, Vec<usize>, [bool; 3], Vec<Real>, Real)> {
    (
        2usize..=3,
        prop::collection::vec(1usize..6, 3),
        prop::array::uniform3(any::<bool>()),
        prop::collection::vec(0.0..1.0f64, 3),
        0.005..1.5f64,
    )
        .prop_map(|(d, bins, per, u, rel)| (d, bins, per, u, rel))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// A particle wholly inside the region (or anywhere in a periodic one) gives weights
    /// that sum to 1, with ascending unique indices, under every scheme.
    #[test]
    fn cartesian_weights_sum_to_one((d, bins, per, u, rel) in grid_case(), on_edge in any::<bool>()) {
        let dim = Dimension::from_count(d).unwrap();
        let len = Vector::new(2.0, 1.5, 1.0);
        let b = SimBox::orthogonal(Vector::new(-0.5, 3.0, -1.0), Vector::new(1.5, 4.5, 0.0), per);
        let bins = &bins[..d];
        let g = CartesianGrid::new(&b, dim, bins, None).unwrap();
        // Radius relative to the smallest bin; bigger than the region only if periodic.
        let minbin = (0..d).map(|k| len[k] / bins[k] as Real).fold(Real::INFINITY, Real::min);
        let mut a = rel * minbin;
        for k in 0..d {
            if !per[k] {
                a = a.min(0.45 * len[k]);
            }
        }
        let mut x = Vector::zeros();
        for k in 0..d {
            let (lo, l) = (b.lo[k], len[k]);
            x[k] = if per[k] { lo + u[k] * l * 1.2 - 0.1 * l } else { lo + a + u[k] * (l - 2.0 * a) };
            if on_edge {
                // Snap onto the nearest bin boundary that keeps the particle inside.
                let dx = l / bins[k] as Real;
                let snapped = lo + ((x[k] - lo) / dx).round() * dx;
                if per[k] || (snapped - a >= lo && snapped + a <= lo + l) {
                    x[k] = snapped;
                }
            }
        }
        for s in SCHEMES {
            let w = weights(&g, x, a, dim, s);
            assert_well_formed(&w, g.len());
            prop_assert!((total(&w) - 1.0).abs() < 1e-12, "{:?} {:?} {}", s, w, total(&w));
        }
    }

    /// Rings: a particle inside [r_min, r_max] (or crossing the axis when r_min = 0)
    /// gives weights summing to 1 in 2D and 3D; its local frame is orthonormal.
    #[test]
    fn ring_weights_sum_to_one(d3 in any::<bool>(), n in 1usize..40, r_min0 in any::<bool>(),
                               u in 0.0..1.0f64, phi in 0.0..6.3f64, rel in 0.01..3.0f64) {
        let dim = if d3 { Dimension::Three } else { Dimension::Two };
        let b = SimBox::orthogonal(Vector::new(-5.0, -5.0, 0.0), Vector::new(5.0, 5.0, 1.0), [false; 3]);
        let (r_min, r_max) = if r_min0 { (0.0, 2.0) } else { (0.5, 2.0) };
        let g = CylindricalRings::new(&b, dim, [0.1, -0.2], r_min, r_max, n).unwrap();
        let a = (rel * (r_max - r_min) / n as Real).min(if r_min0 { 0.99 } else { 0.7 });
        let dist = if r_min0 { u * (r_max - a) } else { r_min + a + u * (r_max - r_min - 2.0 * a) };
        let x = Vector::new(0.1 + dist * phi.cos(), -0.2 + dist * phi.sin(), 0.5);
        for s in SCHEMES {
            let w = weights(&g, x, a, dim, s);
            assert_well_formed(&w, g.len());
            prop_assert!((total(&w) - 1.0).abs() < 1e-12, "{:?} {:?}", s, total(&w));
        }
        let f = g.frame(&x);
        prop_assert!((f * f.transpose() - granavg::model::Matrix::identity()).norm() < 1e-14);
    }

    /// Partly outside a non-periodic region, slices and exact both keep exactly the
    /// part inside, the cap fraction of the region's planes.
    #[test]
    fn weights_sum_to_the_part_inside(d3 in any::<bool>(), t in -0.99..0.99f64) {
        let dim = if d3 { Dimension::Three } else { Dimension::Two };
        let b = SimBox::orthogonal(Vector::zeros(), Vector::new(1.0, 1.0, 1.0), [false; 3]);
        let g = CartesianGrid::new(&b, dim, &[4, 3, if d3 { 2 } else { 1 }], None).unwrap();
        let a = 0.1;
        let x = Vector::new(t * a, 0.5, if d3 { 0.4 } else { 0.0 });
        let inside = slab_fraction(dim, -t, 20.0);
        for s in [WeightScheme::Slices, WeightScheme::Exact] {
            let w = weights(&g, x, a, dim, s);
            prop_assert!((total(&w) - inside).abs() < 1e-12);
        }
    }
}

#[test]
fn degenerate_particles_and_grids() {
    let b = SimBox::orthogonal(Vector::zeros(), Vector::new(1.0, 1.0, 1.0), [false; 3]);
    let g = CartesianGrid::new(&b, Dimension::Three, &[4, 4, 4], None).unwrap();
    let r = CylindricalRings::new(&b, Dimension::Three, [0.5, 0.5], 0.0, 0.5, 5).unwrap();
    for v in [&g as &dyn Volumes, &r] {
        for s in SCHEMES {
            // A zero-radius particle is a point: all of it where its centre is.
            let w = weights(v, Vector::new(0.3, 0.55, 0.6), 0.0, Dimension::Three, s);
            assert_eq!(w.len(), 1);
            assert_eq!(w[0].1, 1.0);
            // Non-finite input gets no weight (the caller warns), never NaN weights.
            assert!(weights(
                v,
                Vector::new(Real::NAN, 0.5, 0.5),
                0.1,
                Dimension::Three,
                s
            )
            .is_empty());
            assert!(weights(
                v,
                Vector::new(0.5, 0.5, 0.5),
                Real::INFINITY,
                Dimension::Three,
                s
            )
            .is_empty());
        }
    }
    // 2D data has no z binning: asking for it is an error naming the flag.
    let e = CartesianGrid::new(&b, Dimension::Two, &[4, 4, 2], None).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("--bins 4,4,2: 2D data has no z binning"),
        "{e}"
    );
    // Volume indices are 32-bit: 2000³ cells is refused, not wrapped around.
    let e = CartesianGrid::new(&b, Dimension::Three, &[2000, 2000, 2000], None).unwrap_err();
    assert!(e.to_string().contains("8000000000 volumes"), "{e}");
    // A 2D box whose z extent is empty is fine for 2D data.
    let flat = SimBox::orthogonal(Vector::zeros(), Vector::new(1.0, 1.0, 0.0), [false; 3]);
    assert!(CartesianGrid::new(&flat, Dimension::Two, &[4, 4], None).is_ok());
    assert!(CartesianGrid::new(&flat, Dimension::Three, &[4, 4], None).is_err());
}

#[test]
fn thin_shells_in_3d_conserve_and_stay_near_slices() {
    // Shells 1/200 of a diameter wide about an axis 50 radii away: shares are positive,
    // sum to 1, and the exact shares differ from the straight-cut ones only by the
    // curvature of the shells over the particle, O(a/R) = 2 %.
    let a: Real = 0.004;
    let d = 0.2;
    let dr = 2.0 * a / 200.0;
    let b = SimBox::orthogonal(
        Vector::new(-1.0, -1.0, 0.0),
        Vector::new(1.0, 1.0, 1.0),
        [false; 3],
    );
    let g = CylindricalRings::new(
        &b,
        Dimension::Three,
        [0.0, 0.0],
        0.1,
        0.3,
        (0.2 / dr).round() as usize,
    )
    .unwrap();
    let x = Vector::new(-d * 0.28, d * 0.96, 0.5);
    let e = weights(&g, x, a, Dimension::Three, WeightScheme::Exact);
    let s = weights(&g, x, a, Dimension::Three, WeightScheme::Slices);
    assert_well_formed(&e, g.len());
    assert!((total(&e) - 1.0).abs() < 1e-12 && (total(&s) - 1.0).abs() < 1e-12);
    let worst = e
        .iter()
        .zip(&s)
        .map(|(p, q)| (p.1 - q.1).abs())
        .fold(0.0, Real::max);
    let peak = s.iter().map(|p| p.1).fold(0.0, Real::max);
    assert!(
        worst < 0.03 * peak && worst > 1e-6 * peak,
        "{worst} vs peak {peak}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Triclinic periodic boxes binned in fractional coordinates: every particle's
    /// weights sum to 1 under every scheme, 2D (parallelogram cells, closed form) and 3D
    /// (sheared prisms, quadrature), also for particles bigger than a cell.
    #[test]
    fn triclinic_weights_sum_to_one(d3 in any::<bool>(), tilt in prop::array::uniform3(-0.5..0.5f64),
                                    bins in prop::collection::vec(1usize..5, 3),
                                    u in prop::array::uniform3(0.0..1.0f64), rel in 0.05..1.2f64) {
        let dim = if d3 { Dimension::Three } else { Dimension::Two };
        let l = Vector::new(2.0, 1.5, 1.0);
        let t = if d3 { [tilt[0] * l.x, tilt[1] * l.x, tilt[2] * l.y] } else { [tilt[0] * l.x, 0.0, 0.0] };
        let b = SimBox {
            lo: Vector::new(-1.0, 0.5, 2.0),
            hi: Vector::new(1.0, 2.0, 3.0),
            tilt: t,
            boundary: [[granavg::model::Boundary::Periodic; 2]; 3],
        };
        let nb = if d3 { &bins[..3] } else { &bins[..2] };
        let g = CartesianGrid::new(&b, dim, nb, None).unwrap();
        let a = rel * 0.25;
        let mut x = b.from_fractional(&Vector::from(u));
        if !d3 {
            x.z = 0.0;
        }
        for s in SCHEMES {
            let w = weights(&g, x, a, dim, s);
            assert_well_formed(&w, g.len());
            prop_assert!((total(&w) - 1.0).abs() < 1e-12, "{:?} {:?}", s, total(&w));
        }
    }
}

#[test]
fn ring_slices_approach_exact_as_rings_grow_relative_to_particles() {
    // Straight cuts are exact for straight boundaries; rings curve over the particle by
    // ~a/R, so the largest slices − exact difference must fall roughly like a/R.
    let b = SimBox::orthogonal(
        Vector::new(-1e3, -1e3, 0.0),
        Vector::new(1e3, 1e3, 1.0),
        [false; 3],
    );
    for dim in dims() {
        let a = 1.0;
        let mut errs = Vec::new();
        for r in [6.0, 24.0, 96.0, 384.0] {
            // Rings of width a/2 around radius r; the particle straddles several.
            let g =
                CylindricalRings::new(&b, dim, [0.0, 0.0], r - 4.0 * a, r + 4.0 * a, 16).unwrap();
            let x = Vector::new(r * 0.8 + 0.1, r * 0.6, 0.5);
            let s = weights(&g, x, a, dim, WeightScheme::Slices);
            let e = weights(&g, x, a, dim, WeightScheme::Exact);
            assert_eq!(s.len(), e.len());
            errs.push(
                s.iter()
                    .zip(&e)
                    .map(|(p, q)| (p.1 - q.1).abs())
                    .fold(0.0, Real::max),
            );
        }
        println!("{dim:?}: max |slices − exact| at R/a = 6, 24, 96, 384: {errs:?}");
        for w in errs.windows(2) {
            // Each step is 4× the radius: at least a factor 3 smaller.
            assert!(w[1] < w[0] / 3.0, "{dim:?}: {errs:?}");
        }
    }
}
