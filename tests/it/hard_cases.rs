//! Hard cases of the averaging engine (issue 7, part 2). Each test states the expected
//! behaviour first; `docs/reliability.md` lists them all with the simulator's cases
//! (`hard_cases_sim.rs`) and the fuzzing record.

use crate::engine_scenes::{average, fcc, hexagonal, whole_box};
use granavg::engine::tensor::orientation;
use granavg::engine::{AverageConfig, Averager, Coordinates, FieldTable};
use granavg::model::{Dimension, Matrix, Partner, Real, SimBox, Snapshot, Vector};
use granavg::volumes::{CartesianGrid, CylindricalRings, Volumes, WeightScheme};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Columns that need an inverted fabric.
const NEED_INVERSE: [&str; 5] = [
    "eps_xx",
    "eps_yy",
    "bulk_stiffness",
    "shear_stiffness",
    "eps_tr",
];

fn bare(dim: Dimension, hi: Vector, periodic: [bool; 3]) -> Snapshot {
    let mut s = Snapshot {
        dimension: dim,
        sim_box: SimBox::orthogonal(Vector::zeros(), hi, periodic),
        has_contacts: true,
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    s.contacts.force.start();
    s
}

fn push_particle(s: &mut Snapshot, id: u64, x: Vector, a: Real) {
    s.particles.id.push(id);
    s.particles.position.push(x);
    s.particles.radius.push(a);
    s.particles.mass.push(1.0);
    s.particles.velocity.push(Vector::zeros());
}

/// A central particle of radius 1 at (5, 5, 5) with `dirs.len()` partners touching it
/// along the unit vectors `dirs` (overlap 0.01), forces f = −100 δ n on the centre one.
fn star(dim: Dimension, dirs: &[Vector]) -> Snapshot {
    let mut s = bare(dim, Vector::repeat(10.0), [false; 3]);
    let c = Vector::new(5.0, 5.0, if dim == Dimension::Three { 5.0 } else { 0.0 });
    push_particle(&mut s, 1, c, 1.0);
    for (k, n) in dirs.iter().enumerate() {
        let n = n.normalize();
        push_particle(&mut s, k as u64 + 2, c + n * 1.99, 1.0);
        s.contacts.id1.push(1);
        s.contacts.partner.push(Partner::Particle(k as u64 + 2));
        s.contacts.force.push(-n);
    }
    s
}

fn assert_no_infinity(t: &FieldTable) {
    for (r, row) in t.rows.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            assert!(!x.is_infinite(), "row {r} {} = {x}", t.columns[c].name);
        }
    }
}

fn singular_warning(t: &FieldTable) -> bool {
    t.warnings.iter().any(|w| w.contains("singular"))
}

/// Few contacts: with fewer independent contact directions than dimensions the fabric is
/// singular; ε, κ and the stiffnesses are NaN with a warning, never infinite or huge.
/// Two nearly parallel contacts (angle 1e-7) make a fabric of condition number ~1e14:
/// also NaN, not a huge ε. Enough directions give finite, moderate ε.
#[test]
fn few_contacts_give_nan_with_a_warning_never_garbage() {
    let tilt = |t: Real| Vector::new(t.cos(), t.sin(), 0.0);
    let cases: [(Dimension, Vec<Vector>, bool); 7] = [
        (Dimension::Two, vec![], false),
        (Dimension::Two, vec![Vector::x()], false),
        (Dimension::Two, vec![Vector::x(), -Vector::x()], false),
        (Dimension::Two, vec![tilt(0.0), tilt(1e-7)], false),
        (Dimension::Three, vec![Vector::x(), Vector::y()], false),
        (Dimension::Two, vec![Vector::x(), Vector::y()], true),
        (
            Dimension::Three,
            vec![Vector::x(), Vector::y(), Vector::z()],
            true,
        ),
    ];
    for (dim, dirs, invertible) in cases {
        let s = star(dim, &dirs);
        let t = average(whole_box(&s), AverageConfig::new(dim), &[&s]);
        assert_no_infinity(&t);
        let what = format!("{dim:?} with {} contacts {dirs:?}", dirs.len());
        for name in NEED_INVERSE {
            let x = t.get(0, name).unwrap();
            if invertible && name == "shear_stiffness" {
                // Equal overlaps along x and y: ε is isotropic, its deviator zero, so the
                // shear stiffness is 0/0 = NaN; finite only if there is a deviator.
                continue;
            }
            if invertible {
                // δ/d ~ 1e-2 of strain spread over the box: |ε| ≤ 1.
                assert!(x.is_finite(), "{what}: {name} = {x}");
                if name.starts_with("eps") {
                    assert!(x.abs() < 1.0, "{what}: {name} = {x}");
                }
            } else {
                assert!(x.is_nan(), "{what}: {name} = {x}");
            }
        }
        // No contact at all: the fabric is zero, which is singular too, with the same
        // warning.
        assert_eq!(
            singular_warning(&t),
            !invertible,
            "{what}: {:?}",
            t.warnings
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Any set of up to d − 1 contact directions: NaN ε and stiffnesses, never ±∞.
    #[test]
    fn rank_deficient_fabrics_are_never_inverted(
        d3 in any::<bool>(),
        angles in prop::collection::vec((0.0..2.0 * PI, -1.0..1.0f64), 0..3),
    ) {
        let dim = if d3 { Dimension::Three } else { Dimension::Two };
        let max = if d3 { 2 } else { 1 };
        let dirs: Vec<Vector> = angles
            .iter()
            .take(max)
            .map(|&(phi, z)| {
                if d3 {
                    let s = (1.0 - z * z).sqrt();
                    Vector::new(s * phi.cos(), s * phi.sin(), z)
                } else {
                    Vector::new(phi.cos(), phi.sin(), 0.0)
                }
            })
            .collect();
        let s = star(dim, &dirs);
        let t = average(whole_box(&s), AverageConfig::new(dim), &[&s]);
        assert_no_infinity(&t);
        for name in NEED_INVERSE {
            prop_assert!(t.get(0, name).unwrap().is_nan(), "{name}");
        }
    }

    /// Degenerate eigenvalues: for T = λ I + ε B (B a fixed anisotropic tensor with major
    /// axis at angle θ) the orientation is either NaN or θ (up to the rounding of λ I over
    /// ε), for every ε from 1e-17 up: it never takes another value.
    #[test]
    fn near_degenerate_orientation_is_nan_or_stable(
        theta in -1.5..1.5f64,
        log_eps in -17.0..-1.0f64,
        lambda in 0.1..10.0f64,
        d3 in any::<bool>(),
    ) {
        let d = if d3 { 3 } else { 2 };
        let eps = 10f64.powf(log_eps);
        let (c, s) = (theta.cos(), theta.sin());
        // B = e e^T with e the unit vector at θ in the xy plane.
        let e = Vector::new(c, s, 0.0);
        let mut t = Matrix::identity() * lambda + e * e.transpose() * eps;
        if !d3 {
            t[(2, 2)] = 0.0;
        }
        let a = orientation(&t, d);
        if !a.is_nan() {
            // The angle's error is about the rounding of λ over the gap ε.
            let tol = 1e3 * f64::EPSILON * lambda / eps;
            let mut diff = a - theta;
            diff -= (diff / PI).round() * PI;
            let diff = diff.abs();
            prop_assert!(diff <= tol.max(1e-12), "ε = {eps:e}: angle {a} vs {theta}");
        }
        // A perturbation well below the degeneracy threshold gives the same verdict.
        let mut t2 = t;
        t2[(0, 1)] += 1e-3 * eps * lambda.min(1.0) * 1e-9;
        t2[(1, 0)] = t2[(0, 1)];
        let a2 = orientation(&t2, d);
        if a.is_nan() || a2.is_nan() {
            // Only near the threshold (gap ≈ 1e-9 λ) may the two verdicts differ.
            if a.is_nan() != a2.is_nan() {
                prop_assert!((eps / lambda / 1e-9).ln().abs() < 0.1, "ε = {eps:e}");
            }
        } else {
            prop_assert!((a - a2).abs() < 1e-6, "{a} vs {a2}");
        }
    }
}

/// Degenerate eigenvalues through the engine: the hexagonal lattice has an isotropic
/// fabric and stress, so their angles are NaN, and they stay NaN when every position is
/// perturbed by 1e-12 d (the anisotropy it makes is far below the 1e-9 threshold).
#[test]
fn isotropic_lattice_angles_are_nan_and_stay_nan_under_perturbation() {
    let lat = hexagonal(8, 8, 0.5, 0.01, 1e4);
    let mut perturbed = lat.snap.clone();
    let mut rng = crate::engine_scenes::Lcg(7);
    for x in &mut perturbed.particles.position {
        x.x += 1e-12 * (rng.next() - 0.5);
        x.y += 1e-12 * (rng.next() - 0.5);
    }
    for s in [&lat.snap, &perturbed] {
        let t = average(whole_box(s), AverageConfig::new(Dimension::Two), &[s]);
        for name in ["fabric_angle", "sigma_angle"] {
            let a = t.get(0, name).unwrap();
            assert!(a.is_nan(), "{name} = {a}");
        }
        assert!(t.get(0, "fabric_dev").unwrap().abs() < 1e-9);
    }
}

fn weights_of(
    v: &dyn Volumes,
    x: Vector,
    a: Real,
    dim: Dimension,
    w: WeightScheme,
) -> Vec<(u32, Real)> {
    let mut out = Vec::new();
    v.weights(&x, a, dim, w, &mut out);
    out
}

/// Bin boundaries: a particle whose centre lies exactly on a bin plane (or a corner) is
/// split evenly by `slices` and `exact`, and `center` gives it wholly to exactly one bin;
/// the weights sum to one in every case.
#[test]
fn particles_exactly_on_bin_planes() {
    let s = bare(Dimension::Two, Vector::new(4.0, 4.0, 1.0), [false; 3]);
    let grid = CartesianGrid::new(&s.sim_box, Dimension::Two, &[4, 4], None).unwrap();
    for x in [
        Vector::new(2.0, 2.5, 0.0),
        Vector::new(2.0, 2.0, 0.0),
        Vector::new(0.0, 0.5, 0.0),
    ] {
        for scheme in [
            WeightScheme::Slices,
            WeightScheme::Exact,
            WeightScheme::Center,
        ] {
            let w = weights_of(&grid, x, 0.3, Dimension::Two, scheme);
            let total: Real = w.iter().map(|p| p.1).sum();
            let inside = if x.x == 0.0 { 0.5 } else { 1.0 };
            if scheme == WeightScheme::Center {
                assert_eq!(w.len(), 1, "{x:?} center: {w:?}");
                assert_eq!(w[0].1, 1.0);
            } else {
                assert!((total - inside).abs() < 1e-13, "{x:?} {scheme:?}: {total}");
                let shares = if x == Vector::new(2.0, 2.0, 0.0) {
                    4
                } else if x.x == 0.0 {
                    1
                } else {
                    2
                };
                assert_eq!(w.len(), shares, "{x:?} {scheme:?}: {w:?}");
                for &(_, f) in &w {
                    assert!(
                        (f - inside / shares as Real).abs() < 1e-13,
                        "{x:?} {scheme:?}: {w:?}"
                    );
                }
            }
        }
    }
}

/// The cylinder axis r = 0: a disk centred on the axis belongs to the rings about it in
/// proportion to the annulus areas it covers; its frame (e_r undefined at r = 0) must not
/// make NaN or ∞ of the scalar fields, and ν of the inner rings is exact.
#[test]
fn particle_on_the_cylinder_axis() {
    let mut s = bare(Dimension::Two, Vector::new(2.0, 2.0, 1.0), [false; 3]);
    let sim_box = SimBox::orthogonal(
        Vector::new(-2.0, -2.0, 0.0),
        Vector::new(2.0, 2.0, 1.0),
        [false; 3],
    );
    s.sim_box = sim_box;
    push_particle(&mut s, 1, Vector::zeros(), 0.25);
    s.particles.velocity.buffer_mut()[0] = Vector::new(0.1, 0.0, 0.0);
    s.has_contacts = false;
    let dr = 0.1;
    let rings =
        CylindricalRings::new(&s.sim_box, Dimension::Two, [0.0, 0.0], 0.0, 1.0, 10).unwrap();
    for scheme in [WeightScheme::Slices, WeightScheme::Exact] {
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.coordinates = Coordinates::Cylindrical { center: [0.0, 0.0] };
        cfg.weight = scheme;
        let rings2 =
            CylindricalRings::new(&s.sim_box, Dimension::Two, [0.0, 0.0], 0.0, 1.0, 10).unwrap();
        let t = average(Box::new(rings2), cfg, &[&s]);
        // Rings 0 and 1 lie wholly inside the disk: ν = 1; ring 2 (0.2..0.3) is covered
        // from 0.2 to 0.25: ν = (0.25² − 0.2²)/(0.3² − 0.2²) = 0.45; beyond, 0.
        let want = [1.0, 1.0, 0.45, 0.0];
        for (i, w) in want.iter().enumerate() {
            let nu = t.get(i, "nu").unwrap();
            assert!((nu - w).abs() < 1e-12, "{scheme:?} ring {i}: ν = {nu}");
        }
        for i in 0..3 {
            for name in ["nu", "rho", "ekin"] {
                assert!(
                    t.get(i, name).unwrap().is_finite(),
                    "{scheme:?} ring {i} {name}"
                );
            }
        }
        assert_no_infinity(&t);
    }
    let w = weights_of(
        &rings,
        Vector::zeros(),
        0.25,
        Dimension::Two,
        WeightScheme::Center,
    );
    assert_eq!(w, vec![(0, 1.0)]);
    let _ = dr;
}

/// Rings thinner than 1/100 of a diameter: 500 rings of width a/250 across one disk; the
/// weights sum to one, and Σ ν_i A_i over the rings is the disk's area (ν is exact in
/// each ring, so the sum telescopes to the disk area to rounding).
#[test]
fn rings_thinner_than_a_hundredth_of_a_diameter() {
    let a = 0.5;
    let mut s = bare(Dimension::Two, Vector::new(3.0, 3.0, 1.0), [false; 3]);
    s.sim_box = SimBox::orthogonal(
        Vector::new(-3.0, -3.0, 0.0),
        Vector::new(3.0, 3.0, 1.0),
        [false; 3],
    );
    s.has_contacts = false;
    push_particle(&mut s, 1, Vector::new(1.0, 0.7, 0.0), a);
    let r = 1.0f64.hypot(0.7);
    let (r_min, r_max, n) = (r - a, r + a, 250);
    assert!((r_max - r_min) / n as Real <= 2.0 * a / 100.0);
    for scheme in [WeightScheme::Exact, WeightScheme::Slices] {
        let rings =
            CylindricalRings::new(&s.sim_box, Dimension::Two, [0.0, 0.0], r_min, r_max, n).unwrap();
        let w = weights_of(&rings, s.particles.position[0], a, Dimension::Two, scheme);
        let total: Real = w.iter().map(|p| p.1).sum();
        assert!((total - 1.0).abs() < 1e-9, "{scheme:?}: Σw = {total}");
        assert!(
            w.iter().all(|&(_, f)| (0.0..=1.0).contains(&f)),
            "{scheme:?}"
        );
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.coordinates = Coordinates::Cylindrical { center: [0.0, 0.0] };
        cfg.weight = scheme;
        let t = average(Box::new(rings), cfg, &[&s]);
        let area: Real = t
            .rows
            .iter()
            .enumerate()
            .map(|(i, _)| {
                let (lo, hi) = (t.get(i, "r_lo").unwrap(), t.get(i, "r_hi").unwrap());
                t.get(i, "nu").unwrap() * PI * (hi * hi - lo * lo)
            })
            .sum();
        assert!(
            (area / (PI * a * a) - 1.0).abs() < 1e-9,
            "{scheme:?}: {area}"
        );
        assert_no_infinity(&t);
    }
}

/// Particles larger than the volumes: a disk of radius 3 on 1 × 1 bins, centred on the
/// grid's left edge, is half inside: its weights sum to ½ (slices and exact), and Σ ν_i A_i
/// is half its area.
#[test]
fn particles_larger_than_the_volumes() {
    let mut s = bare(Dimension::Two, Vector::new(8.0, 8.0, 1.0), [false; 3]);
    s.has_contacts = false;
    push_particle(&mut s, 1, Vector::new(0.0, 4.0, 0.0), 3.0);
    for scheme in [WeightScheme::Exact, WeightScheme::Slices] {
        let grid = CartesianGrid::new(&s.sim_box, Dimension::Two, &[8, 8], None).unwrap();
        let w = weights_of(&grid, s.particles.position[0], 3.0, Dimension::Two, scheme);
        let total: Real = w.iter().map(|p| p.1).sum();
        assert!((total - 0.5).abs() < 1e-12, "{scheme:?}: Σw = {total}");
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.weight = scheme;
        let t = average(Box::new(grid), cfg, &[&s]);
        let covered: Real = (0..t.rows.len()).map(|i| t.get(i, "nu").unwrap()).sum();
        assert!(
            (covered - 0.5 * PI * 9.0).abs() < 1e-10,
            "{scheme:?}: {covered}"
        );
    }
}

/// The quantity a column is measured against: `sigma` for `sigma_xy` and `sigma_tr`, `v`
/// for `v_x`. Couple stress and curvature vanish in these scenes but for rounding (central
/// forces, l ∥ f); their natural scale is that of σ and ε (|l| |f| / V, |l| δ / V).
fn family(name: &str) -> &str {
    match name.split('_').next().unwrap_or(name) {
        "couple" => "sigma",
        "kappa" => "eps",
        f => f,
    }
}

/// Compares two tables column by column: |x − y| ≤ tol · (largest |value| of any column of
/// the same quantity, e.g. of every σ component for `sigma_xy`: a component that is zero
/// but for rounding is compared on the tensor's scale), NaN only where the other is NaN.
/// Angles (`*_angle`) are compared to 1e-6 rad where both are defined.
fn same_fields(a: &FieldTable, b: &FieldTable, tol: Real, skip: &[&str], what: &str) {
    assert_eq!(a.columns.len(), b.columns.len());
    for (c, col) in a.columns.iter().enumerate() {
        if skip.iter().any(|s| col.name.starts_with(s)) || col.name.ends_with("_sem") {
            continue;
        }
        let fam = family(&col.name);
        let scale = if col.name.ends_with("_angle") {
            1e-6 / tol
        } else {
            a.columns
                .iter()
                .enumerate()
                .filter(|(_, k)| {
                    family(&k.name) == fam
                        && !k.name.ends_with("_sem")
                        && !k.name.ends_with("_angle")
                })
                .flat_map(|(k, _)| a.rows.iter().map(move |r| r[k].abs()))
                .filter(|x| x.is_finite())
                .fold(0.0, Real::max)
        };
        for (r, (ra, rb)) in a.rows.iter().zip(&b.rows).enumerate() {
            let (x, y) = (ra[c], rb[c]);
            if x.is_nan() || y.is_nan() {
                assert!(
                    x.is_nan() && y.is_nan(),
                    "{what}: row {r} {}: {x} vs {y}",
                    col.name
                );
                continue;
            }
            assert!(
                (x - y).abs() <= tol * scale,
                "{what}: row {r} {}: {x:e} vs {y:e} (scale {scale:e})",
                col.name
            );
        }
    }
}

/// Far from the origin: an FCC block of spheres with an affine velocity field, shifted
/// by 1e5 in x, y and z, averaged on a 3 × 3 × 3 grid with slices and exact weights, gives
/// every field (ν, ϱ, v, σ, F, ε, the velocity gradient, ...) to 1e-9 of the column's
/// size. Only the bins' own coordinates (x_lo, x, ...) move.
#[test]
fn a_scene_shifted_by_1e5_gives_the_same_fields() {
    let (a, delta, k) = (0.5, 0.01, 1.0e4);
    let mut lat = fcc(3, a, delta, k);
    let nc = lat.snap.contacts.len();
    lat.snap
        .contacts
        .overlap
        .start()
        .extend(std::iter::repeat(delta).take(nc));
    let l = Matrix::new(0.0, 0.3, 0.0, -0.1, 0.0, 0.2, 0.05, 0.0, 0.1);
    let v: Vec<Vector> = lat.snap.particles.position.iter().map(|x| l * x).collect();
    lat.snap.particles.velocity.start().extend(v);
    let mut far = lat.snap.clone();
    let shift = Vector::repeat(1e5);
    far.sim_box.lo += shift;
    far.sim_box.hi += shift;
    for x in &mut far.particles.position {
        *x += shift;
    }
    for scheme in [WeightScheme::Slices, WeightScheme::Exact] {
        let mut cfg = AverageConfig::new(Dimension::Three);
        cfg.weight = scheme;
        let run = |s: &Snapshot| {
            let grid = CartesianGrid::new(&s.sim_box, Dimension::Three, &[3, 3, 3], None).unwrap();
            average(Box::new(grid), cfg.clone(), &[s])
        };
        let (near, far) = (run(&lat.snap), run(&far));
        same_fields(
            &near,
            &far,
            1e-9,
            &["x", "y", "z", "bin"],
            &format!("FCC {scheme:?}"),
        );
        assert!(near.get(13, "sigma_xx").unwrap() > 0.0);
    }
    // 2D rings about an axis 1e5 away from the origin.
    let hex = hexagonal(12, 12, 0.5, 0.01, 1e4);
    let mut far2 = hex.snap.clone();
    let shift = Vector::new(1e5, 1e5, 0.0);
    far2.sim_box.lo += shift;
    far2.sim_box.hi += shift;
    for x in &mut far2.particles.position {
        *x += shift;
    }
    let centre = (hex.snap.sim_box.lo + hex.snap.sim_box.hi) * 0.5;
    let run = |s: &Snapshot, c: Vector| {
        let rings =
            CylindricalRings::new(&s.sim_box, Dimension::Two, [c.x, c.y], 0.5, 4.0, 7).unwrap();
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.coordinates = Coordinates::Cylindrical { center: [c.x, c.y] };
        average(Box::new(rings), cfg, &[s])
    };
    same_fields(
        &run(&hex.snap, centre),
        &run(&far2, centre + shift),
        1e-9,
        &["bin"],
        "rings",
    );
}

/// Long runs: 1e5 snapshots of one particle whose velocity cycles through values that are
/// not representable (0.1 k + 1e4), the time mean of v_x is exact to a few ulps (the
/// accumulator sums compensated within blocks and pairwise across them); a naive running
/// sum would be off by ~1e5 ulps. The block SEM is finite.
#[test]
fn sums_stay_accurate_over_1e5_snapshots() {
    let mut s = bare(Dimension::Two, Vector::new(1.0, 1.0, 1.0), [false; 3]);
    s.has_contacts = false;
    push_particle(&mut s, 1, Vector::new(0.5, 0.5, 0.0), 0.1);
    let grid = CartesianGrid::new(&s.sim_box, Dimension::Two, &[1, 1], None).unwrap();
    let mut av = Averager::new(Box::new(grid), AverageConfig::new(Dimension::Two));
    let n = 100_000u64;
    let value = |i: u64| 1e4 + 0.1 * (i % 7) as Real;
    let mut naive = 0.0;
    for i in 0..n {
        s.timestep = i;
        s.particles.velocity.buffer_mut()[0].x = value(i);
        naive += value(i);
        av.add_snapshot(&s).unwrap();
    }
    let t = av.finish();
    // Exact mean: 1e4 + 0.1 · Σ (i mod 7) / n, the sum done in integers.
    let cycles: u64 = (0..n).map(|i| i % 7).sum();
    let exact = 1e4 + 0.1 * cycles as Real / n as Real;
    let v = t.get(0, "v_x").unwrap();
    assert!(
        (v - exact).abs() <= 4.0 * f64::EPSILON * exact,
        "{v} vs {exact}"
    );
    // The naive sum is what the engine must beat (checks the test can fail).
    assert!((naive / n as Real - exact).abs() > 10.0 * (v - exact).abs());
    assert!(t.get(0, "v_x_sem").unwrap().is_finite());
}

/// A periodic box with particles straddling it: the hexagonal lattice moved by a third
/// of a spacing in x and y (a whole column of disks is cut by each periodic plane) has the
/// same whole-box fields as unmoved, and the binned ν still sums to the box's ν.
#[test]
fn periodic_boxes_with_straddling_particles() {
    let lat = hexagonal(8, 8, 0.5, 0.01, 1e4);
    let mut moved = lat.snap.clone();
    let (lo, hi) = (moved.sim_box.lo, moved.sim_box.hi);
    for x in &mut moved.particles.position {
        // Shift, then wrap into the box: the files always hold wrapped positions.
        let mut y = *x + Vector::new(0.33, -0.21, 0.0);
        for k in 0..2 {
            let l = hi[k] - lo[k];
            y[k] -= ((y[k] - lo[k]) / l).floor() * l;
        }
        *x = y;
    }
    for scheme in [WeightScheme::Slices, WeightScheme::Exact] {
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.weight = scheme;
        let whole = |s: &Snapshot| {
            let g = CartesianGrid::new(&s.sim_box, Dimension::Two, &[1, 1], None).unwrap();
            average(Box::new(g), cfg.clone(), &[s])
        };
        same_fields(
            &whole(&lat.snap),
            &whole(&moved),
            1e-12,
            &["bin"],
            &format!("{scheme:?}"),
        );
        let g = CartesianGrid::new(&moved.sim_box, Dimension::Two, &[5, 3], None).unwrap();
        let t = average(Box::new(g), cfg.clone(), &[&moved]);
        let mean: Real = (0..15).map(|i| t.get(i, "nu").unwrap()).sum::<Real>() / 15.0;
        let nu = whole(&lat.snap).get(0, "nu").unwrap();
        assert!((mean - nu).abs() < 1e-12, "{scheme:?}: {mean} vs {nu}");
    }
}

/// Every pair closer than 2a under the box's minimum image touches: id1 < id2, force
/// −k δ n on id1.
fn contacts_from_geometry(s: &mut Snapshot, a: Real, k: Real) {
    s.contacts = Default::default();
    s.contacts.force.start();
    let p = &s.particles;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = s.sim_box.minimum_image(&(p.position[j] - p.position[i]));
            let dist = d.norm();
            if dist < 2.0 * a {
                s.contacts.id1.push(p.id[i]);
                s.contacts.partner.push(Partner::Particle(p.id[j]));
                s.contacts.force.push(-(d / dist) * (k * (2.0 * a - dist)));
            }
        }
    }
    s.has_contacts = true;
}

/// A triclinic periodic box: the same infinite hexagonal lattice described with a box
/// tilted by one lattice spacing (xy = d, which maps the lattice onto itself) gives the
/// same whole-box fields as the orthogonal box; contacts across the tilted planes use the
/// triclinic minimum image (the contacts are found from the positions in each box, six
/// per disk in both).
#[test]
fn triclinic_box_of_the_same_lattice_gives_the_same_fields() {
    let mut lat = hexagonal(8, 8, 0.5, 0.01, 1e4);
    let d = 2.0 * lat.a - lat.delta;
    contacts_from_geometry(&mut lat.snap, lat.a, lat.k);
    assert_eq!(lat.snap.contacts.len(), 3 * 64);
    let mut tilted = lat.snap.clone();
    tilted.sim_box.tilt = [d, 0.0, 0.0];
    let ly = tilted.sim_box.hi.y - tilted.sim_box.lo.y;
    for x in &mut tilted.particles.position {
        // Wrap into the tilted cell: x within [lo + xy (y − lo_y)/ly, … + lx).
        let lx = tilted.sim_box.hi.x - tilted.sim_box.lo.x;
        let start = tilted.sim_box.lo.x + d * (x.y - tilted.sim_box.lo.y) / ly;
        x.x -= ((x.x - start) / lx).floor() * lx;
    }
    assert!(tilted.sim_box.is_triclinic());
    contacts_from_geometry(&mut tilted, lat.a, lat.k);
    assert_eq!(tilted.contacts.len(), 3 * 64);
    let cfg = AverageConfig::new(Dimension::Two);
    let whole = |s: &Snapshot| {
        let g = CartesianGrid::new(&s.sim_box, Dimension::Two, &[1, 1], None).unwrap();
        average(Box::new(g), cfg.clone(), &[s])
    };
    let (a, b) = (whole(&lat.snap), whole(&tilted));
    same_fields(&a, &b, 1e-12, &["bin", "x", "y"], "triclinic");
    assert!(b.get(0, "sigma_xx").unwrap() > 0.0);
}

/// Degenerate particles: a zero or negative radius is an error naming the particle and
/// the snapshot, and so is a negative mass; an overlap larger than the smaller radius and a
/// zero mass are warnings;
/// an empty snapshot averages to NaN fields with the "no particle" warning.
#[test]
fn degenerate_particles_get_a_clear_error_or_warning() {
    for r in [0.0, -1.0, Real::NAN] {
        let mut s = star(Dimension::Two, &[Vector::x()]);
        s.particles.radius.buffer_mut()[1] = r;
        s.timestep = 42;
        let mut av = Averager::new(whole_box(&s), AverageConfig::new(Dimension::Two));
        let e = av.add_snapshot(&s).unwrap_err().to_string();
        assert!(e.contains("42") && e.contains('2'), "radius {r}: {e}");
    }
    // Partner 1.2 radii deep into the centre particle.
    let mut s = star(Dimension::Two, &[Vector::x(), Vector::y(), -Vector::x()]);
    s.particles.position[2] = s.particles.position[0] + Vector::new(0.8, 0.0, 0.0);
    let t = average(whole_box(&s), AverageConfig::new(Dimension::Two), &[&s]);
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("overlap") && w.contains("radius")),
        "{:?}",
        t.warnings
    );
    assert_no_infinity(&t);
    let mut s = star(Dimension::Two, &[Vector::x(), Vector::y()]);
    s.particles.mass.buffer_mut()[0] = 0.0;
    let t = average(whole_box(&s), AverageConfig::new(Dimension::Two), &[&s]);
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("1 particle(s) with zero mass")),
        "{:?}",
        t.warnings
    );
    assert!(t.get(0, "rho").unwrap().is_finite());
    // A negative mass is no particle: ρ and ekin would come out negative. One error naming
    // the particle and the snapshot.
    let mut s = star(Dimension::Two, &[Vector::x(), Vector::y()]);
    s.particles.mass.buffer_mut()[2] = -0.5;
    s.timestep = 7;
    let mut av = Averager::new(whole_box(&s), AverageConfig::new(Dimension::Two));
    let e = av.add_snapshot(&s).unwrap_err().to_string();
    let id = s.particles.id[2];
    assert_eq!(
        e,
        format!(
            "snapshot at TIMESTEP 7: particle id {id} has mass -0.5 (need a mass of zero or more)"
        )
    );
    // Empty snapshot.
    let e = bare(Dimension::Two, Vector::new(4.0, 4.0, 1.0), [false; 3]);
    let t = average(whole_box(&e), AverageConfig::new(Dimension::Two), &[&e]);
    assert!(t.get(0, "nu").unwrap() == 0.0 && t.get(0, "v_x").unwrap().is_nan());
    assert!(
        t.warnings.iter().any(|w| w.contains("no particle")),
        "{:?}",
        t.warnings
    );
    assert_no_infinity(&t);
}

/// A cell corner within rounding of a particle's centre (what a lattice on bin planes, or
/// a scene far from the origin, gives): the disk ∩ quadrant area is π r²/4 − r (e₁ + e₂) + e₁ e₂
/// up to O(e³/r) in the corner's offset (e₁, e₂). Before the fix, an edge ending inside
/// the disk ended at p + (q − p) ≠ q, and the sector between that point and q, both next
/// to the centre, spanned a random angle: 0.3 % of error, and 3D `exact` weights of 0.2539
/// instead of 0.25 for a sphere on a cell edge.
#[test]
fn exact_area_with_a_cell_corner_at_the_centre() {
    use granavg::volumes::disk_geometry::disk_polygon_area;
    let offsets = [0.0, 2.2e-16, -2.2e-16, 1e-12, -1e-12, 3e-9];
    for e1 in offsets {
        for e2 in offsets {
            for r in [0.5, 0.3, 1e-3] {
                let poly = [[e1, e2], [1.4, e2], [1.4, 1.4], [e1, 1.4]];
                let got = disk_polygon_area(r, &poly);
                let want = PI * r * r / 4.0 - r * (e1 + e2) + e1 * e2;
                assert!(
                    (got - want).abs() <= 1e-14 * r * r,
                    "corner ({e1:e}, {e2:e}), r = {r}: {got:e} vs {want:e}"
                );
            }
        }
    }
    // The sphere on a cell edge (x = y = a plane, z inside): a quarter in each cell.
    let l = 4.2;
    let b = SimBox::orthogonal(Vector::zeros(), Vector::repeat(l), [true; 3]);
    let g = CartesianGrid::new(&b, Dimension::Three, &[3, 3, 3], None).unwrap();
    let w = weights_of(
        &g,
        Vector::new(l / 3.0, l / 3.0, 0.7),
        0.5,
        Dimension::Three,
        WeightScheme::Exact,
    );
    assert_eq!(w.len(), 4);
    for (_, f) in w {
        assert!((f - 0.25).abs() < 1e-14, "{f}");
    }
}
