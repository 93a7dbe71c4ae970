//! Lattices under uniform overlap: ν, F, σ, ε and the mean-field stiffness, exactly.

use crate::engine_scenes::*;
use crate::support::positions_by_id;
use granavg::engine::{AverageConfig, Branch, Coordinates};
use granavg::model::{Dimension, Partner, Real, SimBox, Snapshot, Vector};
use std::f64::consts::PI;

const TOL: Real = 1e-12;

fn diag_check(t: &granavg::engine::FieldTable, name: &str, axes: &[&str], want: Real) {
    for (i, a) in axes.iter().enumerate() {
        for (j, b) in axes.iter().enumerate() {
            let got = t.get(0, &format!("{name}_{a}{b}")).unwrap();
            let w = if i == j { want } else { 0.0 };
            // off-diagonal terms are zero up to rounding of the diagonal's size
            assert!(
                (got - w).abs() <= TOL * want.abs(),
                "{name}_{a}{b}: {got:e} vs {w:e}"
            );
        }
    }
}

#[test]
fn hexagonal_lattice_whole_box_2d() {
    let (a, delta, k, h) = (0.5e-3, 0.01e-3, 2.0e4, 0.25);
    let lat = hexagonal(12, 10, a, delta, k);
    let n = lat.snap.particles.len() as Real;
    for branch in [Branch::Contact, Branch::Radius] {
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.branch = branch;
        cfg.height = h;
        let t = average(whole_box(&lat.snap), cfg, &[&lat.snap]);
        let area = lat.volume;
        // ν = N π a² H / (A H); every disk has C = 6 contacts, so tr F = 6 ν, F = 3 ν I.
        let nu = n * PI * a * a / area;
        close(t.get(0, "nu").unwrap(), nu, TOL, "nu");
        close(t.get(0, "fabric_tr").unwrap(), 6.0 * nu, TOL, "tr F = nu C");
        diag_check(&t, "fabric", &["x", "y"], 3.0 * nu);
        // σ = (1/V) Σ_p Σ_c k δ |l| n n = N k δ |l| 3 I / (A H), |l| = a − δ/2 or a.
        let l = if branch == Branch::Contact {
            a - delta / 2.0
        } else {
            a
        };
        diag_check(
            &t,
            "sigma",
            &["x", "y"],
            n * k * delta * l * 3.0 / (area * h),
        );
        // ε = (δ/a) I with the radius branch, δ(2a − δ)/(2a²) I with the contact point.
        let eps = if branch == Branch::Contact {
            delta * (2.0 * a - delta) / (2.0 * a * a)
        } else {
            delta / a
        };
        diag_check(&t, "eps", &["x", "y"], eps);
        // Mean field: Ē = (k_n'/2π) tr F with k_n' = k/H the stiffness per unit height.
        close(
            t.get(0, "bulk_stiffness").unwrap(),
            k / h / (2.0 * PI) * t.get(0, "fabric_tr").unwrap(),
            TOL,
            "mean-field bulk stiffness",
        );
        close(t.get(0, "contacts").unwrap(), 6.0 * n, TOL, "contacts");
        // Isotropic: no deviator to divide by, no orientation; both NaN, never garbage.
        assert!(t.get(0, "shear_stiffness").unwrap().is_nan());
        assert!(t.get(0, "fabric_angle").unwrap().is_nan());
        // No tangential displacement in the data: κ is NaN, with a warning.
        assert!(t.get(0, "kappa_zx").unwrap().is_nan());
        assert!(
            t.warnings.iter().any(|w| w.contains("kappa")),
            "{:?}",
            t.warnings
        );
        // 2D leaves out z rows and columns, except where only z survives.
        assert!(t.column("sigma_xz").is_none() && t.column("flux_z").is_none());
        assert!(t.column("spin_z").is_some() && t.column("couple_zy").is_some());
        assert!(t.column("spin_x").is_none());
    }
}

#[test]
fn contact_points_from_the_file_give_the_same_stress() {
    // LIGGGHTS' contactPoint is x1 + a1/(a1+a2) (x2 − x1); given explicitly (and wrapped
    // into the box for periodic contacts) it must give the default's answer.
    let (a, delta, k) = (1.0, 0.02, 1.0e3);
    let mut lat = hexagonal(6, 4, a, delta, k);
    let base = average(
        whole_box(&lat.snap),
        AverageConfig::new(Dimension::Two),
        &[&lat.snap],
    );
    let s = &mut lat.snap;
    let pos = positions_by_id(s);
    let cps: Vec<Vector> = (0..s.contacts.len())
        .map(|i| {
            let Partner::Particle(id2) = s.contacts.partner[i] else {
                unreachable!()
            };
            let x1 = pos[&s.contacts.id1[i]];
            s.sim_box
                .wrap(&(x1 + s.sim_box.minimum_image(&(pos[&id2] - x1)) * 0.5))
        })
        .collect();
    s.contacts.contact_point.start().extend(cps);
    let with_cp = average(
        whole_box(&lat.snap),
        AverageConfig::new(Dimension::Two),
        &[&lat.snap],
    );
    for name in ["sigma_xx", "sigma_yy", "sigma_xy", "eps_xx", "eps_yy"] {
        close(
            with_cp.get(0, name).unwrap(),
            base.get(0, name).unwrap(),
            1e-12,
            name,
        );
    }
}

#[test]
fn fcc_lattice_whole_box_3d() {
    let (a, delta, k) = (1.0e-3, 0.02e-3, 5.0e4);
    let lat = fcc(3, a, delta, k);
    let n = lat.snap.particles.len() as Real;
    assert_eq!(n, 108.0);
    let t = average(
        whole_box(&lat.snap),
        AverageConfig::new(Dimension::Three),
        &[&lat.snap],
    );
    let v = lat.volume;
    let nu = n * 4.0 / 3.0 * PI * a * a * a / v;
    close(t.get(0, "nu").unwrap(), nu, TOL, "nu");
    close(
        t.get(0, "fabric_tr").unwrap(),
        12.0 * nu,
        TOL,
        "tr F = nu C",
    );
    let axes = ["x", "y", "z"];
    // Σ over the 12 FCC neighbours of n n = 4 I.
    diag_check(&t, "fabric", &axes, 4.0 * nu);
    diag_check(
        &t,
        "sigma",
        &axes,
        n * k * delta * (a - delta / 2.0) * 4.0 / v,
    );
    diag_check(&t, "eps", &axes, delta * (2.0 * a - delta) / (2.0 * a * a));
    // tr σ / tr ε = (12 N k δ (a − δ/2)/V) / (3 δ (2a − δ)/(2a²)) = 4 N k a² / V = k tr F / (4π a).
    close(
        t.get(0, "bulk_stiffness").unwrap(),
        k * t.get(0, "fabric_tr").unwrap() / (4.0 * PI * a),
        TOL,
        "3D mean-field bulk stiffness",
    );
    assert!(t.column("sigma_xz").is_some() && t.column("spin_x").is_some());
}

#[test]
fn few_contacts_give_nan_eps_with_a_warning() {
    // Two disks, one contact: the fabric has rank one and cannot be inverted.
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::new(10.0, 10.0, 1.0), [false; 3]),
        has_contacts: true,
        ..Snapshot::default()
    };
    s.particles.id.extend([1, 2]);
    s.particles
        .position
        .extend([Vector::new(3.0, 5.0, 0.0), Vector::new(4.9, 5.0, 0.0)]);
    s.particles.radius.start().extend([1.0, 1.0]);
    s.contacts.id1.push(1);
    s.contacts.partner.push(Partner::Particle(2));
    s.contacts.force.start().push(Vector::new(-0.1, 0.0, 0.0));
    let t = average(whole_box(&s), AverageConfig::new(Dimension::Two), &[&s]);
    for name in [
        "eps_xx",
        "eps_xy",
        "eps_yy",
        "bulk_stiffness",
        "shear_stiffness",
        "eps_tr",
    ] {
        let x = t.get(0, name).unwrap();
        assert!(x.is_nan(), "{name} = {x}");
    }
    assert!(t.get(0, "sigma_xx").unwrap() > 0.0, "compression positive");
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("volume 0") && w.contains("singular")),
        "{:?}",
        t.warnings
    );
    // An empty cell next to it: NaN everywhere, with its own warning.
    let grid = TestGrid {
        lo: Vector::zeros(),
        hi: Vector::new(10.0, 10.0, 1.0),
        n: [2, 1, 1],
        dim: Dimension::Two,
    };
    let t = average(
        Box::new(grid),
        config(Dimension::Two, Coordinates::Cartesian),
        &[&s],
    );
    assert!(t.get(1, "nu").unwrap() == 0.0 && t.get(1, "v_x").unwrap().is_nan());
    assert!(t.rows[1].iter().all(|x| !x.is_infinite()));
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("volume 1") && w.contains("no particle")),
        "{:?}",
        t.warnings
    );
}

#[test]
fn far_from_the_origin_gives_the_same_fields() {
    // The whole hexagonal scene shifted by 1e5 in x and y. Branch vectors are differences of
    // nearby points and centroids are offsets from the volume centre, so the engine adds no
    // error beyond the rounding of the shifted positions themselves: 1e5 · 1.1e-16 ≈ 1e-11
    // of a unit spacing. The overlap is given as a column, as engines write it: recomputed
    // from positions at 1e5 it would carry that rounding divided by δ/d.
    let (a, delta, k) = (0.5, 0.01, 1.0e4);
    let mut lat = hexagonal(10, 8, a, delta, k);
    let nc = lat.snap.contacts.len();
    lat.snap
        .contacts
        .overlap
        .start()
        .extend(std::iter::repeat(delta).take(nc));
    let mut shifted = lat.snap.clone();
    let shift = Vector::new(1e5, 1e5, 0.0);
    shifted.sim_box.lo += shift;
    shifted.sim_box.hi += shift;
    for x in &mut shifted.particles.position {
        *x += shift;
    }
    let cfg = AverageConfig::new(Dimension::Two);
    let near = average(whole_box(&lat.snap), cfg.clone(), &[&lat.snap]);
    let far = average(whole_box(&shifted), cfg, &[&shifted]);
    for name in [
        "nu",
        "fabric_xx",
        "fabric_yy",
        "sigma_xx",
        "sigma_yy",
        "eps_xx",
        "eps_yy",
        "bulk_stiffness",
    ] {
        let (x, y) = (near.get(0, name).unwrap(), far.get(0, name).unwrap());
        assert!((x - y).abs() <= 1e-9 * x.abs(), "{name}: {x} near, {y} far");
    }
}

/// A disk of radius a1 touching two disks of radius a2, along +x and +y, with tangential
/// springs ξ = s t (t = ẑ × n, for the central disk; the partners get −ξ) and forces
/// f = −k δ n − k_t ξ on the central disk.
fn two_contacts(a1: Real, a2: Real, delta: Real, s: Real, k: Real, kt: Real) -> Snapshot {
    let d = a1 + a2 - delta;
    let mut snap = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::new(20.0, 20.0, 1.0), [false; 3]),
        has_contacts: true,
        ..Snapshot::default()
    };
    let c = Vector::new(5.0, 5.0, 0.0);
    snap.particles.id.extend([1, 2, 3]);
    snap.particles.position.extend([
        c,
        c + Vector::new(d, 0.0, 0.0),
        c + Vector::new(0.0, d, 0.0),
    ]);
    snap.particles.radius.start().extend([a1, a2, a2]);
    snap.contacts.force.start();
    snap.contacts.history.start();
    for (id2, n) in [(2u64, Vector::x()), (3, Vector::y())] {
        let t = Vector::z().cross(&n);
        snap.contacts.id1.push(1);
        snap.contacts.partner.push(Partner::Particle(id2));
        snap.contacts.history.push(t * s);
        snap.contacts.force.push(-n * (k * delta) - t * (kt * s));
    }
    snap
}

#[test]
fn couple_stress_and_curvature_of_unequal_disks() {
    let (a1, a2, delta, s, k, kt) = (1.0, 0.6, 0.05, 0.002, 1.0e3, 400.0);
    let rel = |got: Real, want: Real, what: &str| {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{what}: got {got:e}, want {want:e}"
        );
    };
    let snap = two_contacts(a1, a2, delta, s, k, kt);
    let d = a1 + a2 - delta;
    let (l1, l2) = (a1 * d / (a1 + a2), a2 * d / (a1 + a2));
    let v = 400.0;
    // Per contact, (l × Δ) l = |l|² s n for the central disk and −|l2|² s n for its partner;
    // with V^p/a² = π H and F = (V1 + V2) I / V (one contact along x and one along y on each
    // side): κ_z· = (l1² − l2²) s (1, 1) / (a1² + a2²).
    let kappa = (l1 * l1 - l2 * l2) * s / (a1 * a1 + a2 * a2);
    // M = −(1/V) Σ (l × f) l with (l × f)_z = −|l| k_t s on both sides: M_z· = k_t s (l1² − l2²)/V.
    let couple = kt * s * (l1 * l1 - l2 * l2) / v;
    for kt_flag in [None, Some(kt)] {
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.kt = kt_flag;
        let mut with = snap.clone();
        if kt_flag.is_some() {
            // ξ = −F_t / k_t must give the same curvature without the history column.
            with.contacts.history.set_absent();
        }
        let t = average(whole_box(&with), cfg, &[&with]);
        for b in ["x", "y"] {
            rel(t.get(0, &format!("kappa_z{b}")).unwrap(), kappa, "kappa");
            rel(t.get(0, &format!("couple_z{b}")).unwrap(), couple, "couple");
        }
        // M and κ grow together: |M|/|κ| = k_t (a1² + a2²)/V.
        rel(
            t.get(0, "torque_resistance").unwrap(),
            kt * (a1 * a1 + a2 * a2) / v,
            "torque resistance",
        );
        assert!(t.column("kappa_xz").is_none());
    }
}
