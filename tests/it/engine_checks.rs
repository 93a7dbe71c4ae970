//! Hand-calculated checks of items of the averaging that no other test pins to numbers:
//! wall contacts in σ and F, the local (r, φ, z) frame of real rings in 2D and 3D, and the
//! points drawn in the SVG profiles.

use crate::engine_scenes::close;
use granavg::engine::{AverageConfig, Averager, Coordinates, FieldTable};
use granavg::model::{Dimension, Partner, Real, SimBox, Snapshot, Vector};
use granavg::volumes::{GeometrySpec, WeightScheme};
use std::f64::consts::PI;

fn average(snap: &Snapshot, spec: GeometrySpec, cfg: AverageConfig) -> FieldTable {
    let mut av = Averager::new(spec.build(&snap.sim_box, snap.dimension).unwrap(), cfg);
    assert!(av.add_snapshot(snap).unwrap());
    av.finish()
}

/// One disk (radius a, centre (0.5, a − δ)) pressed on the bottom wall y = 0: a wall
/// contact with contact point (0.5, 0) and force `force` on the disk, listed among the
/// wall contacts (`in_walls`) or among the contacts.
fn disk_on_a_wall(a: Real, delta: Real, force: Vector, in_walls: bool) -> Snapshot {
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::new(0.0, 0.0, -0.5),
            Vector::new(1.0, 1.0, 0.5),
            [false; 3],
        ),
        ..Snapshot::default()
    };
    s.particles.id.push(7);
    s.particles.position.push(Vector::new(0.5, a - delta, 0.0));
    s.particles.radius.start().push(a);
    s.particles.mass.start().push(1.0);
    let list = if in_walls {
        &mut s.walls
    } else {
        &mut s.contacts
    };
    list.id1.push(7);
    list.partner.push(Partner::Wall(0));
    list.force.start().push(force);
    list.contact_point.start().push(Vector::new(0.5, 0.0, 0.0));
    s.has_contacts = true;
    s
}

#[test]
fn a_wall_contact_counts_like_any_contact_of_its_particle() {
    let (a, delta, ft, f) = (0.1, 0.004, 0.3, 2.0);
    // l = x_c − x_p = (0, −(a − δ)); n = (0, −1). Over the whole box (V = 1 × 1 × H, H = 1):
    // σ_ab = −f_a l_b / V: σ_yy = F (a − δ), σ_xy = ft (a − δ), σ_xx = σ_yx = 0;
    // F_yy = V^p / V = π a², F_xx = 0; one contact.
    for in_walls in [true, false] {
        let s = disk_on_a_wall(a, delta, Vector::new(ft, f, 0.0), in_walls);
        let mut cfg = AverageConfig::new(Dimension::Two);
        cfg.weight = WeightScheme::Center;
        let t = average(&s, GeometrySpec::cartesian(Some("1"), None).unwrap(), cfg);
        let g = |n: &str| t.get(0, n).unwrap();
        close(g("sigma_yy"), f * (a - delta), 1e-15, "sigma_yy");
        close(g("sigma_xy"), ft * (a - delta), 1e-15, "sigma_xy");
        assert_eq!(g("sigma_xx"), 0.0);
        assert_eq!(g("sigma_yx"), 0.0);
        close(g("fabric_yy"), PI * a * a, 1e-15, "fabric_yy");
        assert_eq!(g("fabric_xx"), 0.0);
        assert_eq!(g("contacts"), 1.0);
        // Couple stress: l × f = (0, −(a − δ), 0) × (ft, F, 0) = (0, 0, ft (a − δ)), so
        // M_zy = −ft (a − δ) l_y / V = ft (a − δ)².
        close(
            g("couple_zy"),
            ft * (a - delta) * (a - delta),
            1e-15,
            "couple_zy",
        );
        // One contact direction: F is singular, so ε is NaN (not infinite).
        assert!(g("eps_yy").is_nan());
    }
}

/// A wall contact with a force but neither contact point nor overlap (a LIGGGHTS
/// `wall/gran/local id force`): its normal is −f_n/|f_n|, but the branch vector
/// l = n (a − δ) needs the overlap δ. Everything built on l is NaN and the warning names
/// each such field; what needs only n (fabric, the count) and no contact (ν, ϱ) is defined.
#[test]
fn a_wall_contact_without_contact_point_or_overlap_says_which_fields_are_nan() {
    let (a, f) = (0.1, 2.0);
    let mut s = disk_on_a_wall(a, 0.004, Vector::new(0.0, f, 0.0), true);
    s.walls.contact_point.set_absent();
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.weight = WeightScheme::Center;
    let t = average(&s, GeometrySpec::cartesian(Some("1"), None).unwrap(), cfg);
    let g = |n: &str| t.get(0, n).unwrap();
    let nan = [
        "sigma_yy",
        "eps_yy",
        "couple_zy",
        "kappa_zy",
        "bulk_stiffness",
        "shear_stiffness",
        "torque_resistance",
    ];
    for name in nan {
        assert!(g(name).is_nan(), "{name} = {}", g(name));
    }
    // n = (0, −1): F_yy = V^p / V = π a²; one contact; ν = π a² (V = 1 × 1 × 1).
    close(g("fabric_yy"), PI * a * a, 1e-15, "fabric_yy");
    assert_eq!(g("contacts"), 1.0);
    close(g("nu"), PI * a * a, 1e-15, "nu");
    let w = t
        .warnings
        .iter()
        .find(|w| w.contains("neither contact point nor overlap"))
        .expect("a warning for the wall contact");
    for name in [
        "sigma",
        "eps",
        "couple",
        "kappa",
        "bulk_stiffness",
        "shear_stiffness",
        "torque_resistance",
    ] {
        assert!(w.contains(name), "the warning names {name}: {w}");
    }
}

/// `n` particles at angles 2πk/n on the circle of radius `r` about `c` (z = `z`), moving
/// with u e_r + w e_φ + vz e_z, each paired with a partner further out on the same ray
/// (centre distance 2a − δ), the pair pushed apart by k δ.
fn radial_pairs(
    dim: Dimension,
    c: [Real; 2],
    r: Real,
    n: usize,
    [u, w, vz]: [Real; 3],
) -> Snapshot {
    let (a, delta, k) = (0.05, 0.002, 100.0);
    let mut s = Snapshot {
        dimension: dim,
        sim_box: SimBox::orthogonal(
            Vector::new(c[0] - 1.0, c[1] - 1.0, -0.5),
            Vector::new(c[0] + 1.0, c[1] + 1.0, 0.5),
            [false; 3],
        ),
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    s.contacts.force.start();
    let z = if dim == Dimension::Three { 0.1 } else { 0.0 };
    let vz = if dim == Dimension::Three { vz } else { 0.0 };
    for i in 0..n {
        let th = 2.0 * PI * i as Real / n as Real + 0.1;
        let (er, ephi) = (
            Vector::new(th.cos(), th.sin(), 0.0),
            Vector::new(-th.sin(), th.cos(), 0.0),
        );
        for (j, rho) in [r, r + 2.0 * a - delta].iter().enumerate() {
            let id = (2 * i + j) as u64 + 1;
            s.particles.id.push(id);
            s.particles
                .position
                .push(Vector::new(c[0], c[1], z) + er * *rho);
            s.particles.radius.push(a);
            s.particles.mass.push(2.0);
            s.particles
                .velocity
                .push(er * u + ephi * w + Vector::new(0.0, 0.0, vz));
        }
        // Force on the inner particle (id1) from the outer: pushed inwards.
        s.contacts.id1.push(2 * i as u64 + 1);
        s.contacts.partner.push(Partner::Particle(2 * i as u64 + 2));
        s.contacts.force.push(-er * (k * delta));
    }
    s.has_contacts = true;
    s
}

#[test]
fn rings_take_components_in_the_local_frame_at_each_particle_in_2d_and_3d() {
    let (a, delta, k) = (0.05, 0.002, 100.0);
    let c = [0.3, -0.2];
    let (u, w, vz) = (0.7, -0.4, 0.25);
    for dim in [Dimension::Two, Dimension::Three] {
        let n = 24;
        let s = radial_pairs(dim, c, 0.5, n, [u, w, vz]);
        // One ring 0.3 ≤ r < 0.8 holds every particle whole (`center`): in the global
        // frame the radial velocities and fabrics of the 24 rays would cancel; in the
        // local frame they add up.
        let spec = GeometrySpec::Cylindrical {
            center: c,
            r_min: 0.3,
            r_max: 0.8,
            rings: 1,
        };
        let mut cfg = AverageConfig::new(dim);
        cfg.weight = WeightScheme::Center;
        cfg.coordinates = Coordinates::Cylindrical { center: c };
        let t = average(&s, spec, cfg);
        let g = |name: &str| t.get(0, name).unwrap();
        // 2D: area × H (H = 1); 3D: the shell over the box height (z from −0.5 to 0.5).
        let vol = PI * (0.8f64.powi(2) - 0.3f64.powi(2));
        let vp = match dim {
            Dimension::Two => PI * a * a,
            Dimension::Three => 4.0 / 3.0 * PI * a * a * a,
        };
        let np = (2 * n) as Real;
        close(g("v_r"), u, 1e-13, "v_r");
        close(g("v_phi"), w, 1e-13, "v_phi");
        // ϱ v v: Σ m v_A v_B / V.
        close(g("sigdyn_rr"), np * 2.0 * u * u / vol, 1e-13, "sigdyn_rr");
        close(
            g("sigdyn_rphi"),
            np * 2.0 * u * w / vol,
            1e-13,
            "sigdyn_rphi",
        );
        // Every contact lies along e_r at its particles: F_rr = Σ V^p / V, F_rφ = F_φφ = 0.
        close(g("fabric_rr"), np * vp / vol, 1e-13, "fabric_rr");
        close(g("fabric_rphi"), 0.0, 1e-13, "fabric_rphi");
        close(g("fabric_phiphi"), 0.0, 1e-13, "fabric_phiphi");
        // σ_rr = Σ_p k δ (a − δ/2) / V (both particles of a pair, branch to the contact
        // point at the radii's ratio, here the middle); σ_rφ = 0.
        close(
            g("sigma_rr"),
            np * k * delta * (a - delta / 2.0) / vol,
            1e-13,
            "sigma_rr",
        );
        close(g("sigma_rphi"), 0.0, 1e-13, "sigma_rphi");
        close(g("sigma_phir"), 0.0, 1e-13, "sigma_phir");
        if dim == Dimension::Three {
            close(g("v_z"), vz, 1e-13, "v_z");
            close(g("sigdyn_rz"), np * 2.0 * u * vz / vol, 1e-13, "sigdyn_rz");
            close(g("fabric_zz"), 0.0, 1e-13, "fabric_zz");
        } else {
            assert!(t.column("v_z").is_none());
        }
    }
}

#[test]
fn profiles_draw_one_point_per_finite_value_in_value_order() {
    use granavg::output::plots::write_plots;
    // Disks on a line with v_x = x² in 6 bins along x over [0, 6]; bins 4 and 5 are empty
    // (v_x NaN there): the profile of v_x has 4 points, higher values drawn higher up.
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::new(0.0, 0.0, -0.5),
            Vector::new(6.0, 1.0, 0.5),
            [false; 3],
        ),
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    for i in 0..4 {
        let x = i as Real + 0.5;
        s.particles.id.push(i as u64 + 1);
        s.particles.position.push(Vector::new(x, 0.5, 0.0));
        s.particles.radius.push(0.1);
        s.particles.mass.push(1.0);
        s.particles.velocity.push(Vector::new(x * x, 0.0, 0.0));
    }
    let t = average(
        &s,
        GeometrySpec::cartesian(Some("6"), None).unwrap(),
        AverageConfig::new(Dimension::Two),
    );
    assert!(t.get(4, "v_x").unwrap().is_nan());
    let dir = crate::support::tempdir("engine_checks_plots");
    let written = write_plots(&t, &dir).unwrap();
    assert_eq!(written, t.fields, "one SVG per field");
    let svg = std::fs::read_to_string(dir.join("v_x.svg")).unwrap();
    let attr = |tag: &str, name: &str| -> Real {
        let k = tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        tag[k..k + tag[k..].find('"').unwrap()].parse().unwrap()
    };
    let circles: Vec<(Real, Real)> = svg
        .split("<circle")
        .skip(1)
        .map(|c| (attr(c, "cx"), attr(c, "cy")))
        .collect();
    assert_eq!(circles.len(), 4, "{svg}");
    // x = 0.5, 1.5, 2.5, 3.5 left to right, v_x = 0.25, 2.25, 6.25, 12.25 bottom to top,
    // and (a linear axis) the pixel steps in y are in the ratio of the value steps 2 : 4 : 6,
    // up to the rounding of each pixel coordinate (±0.5 px each).
    assert!(circles
        .windows(2)
        .all(|p| p[1].0 > p[0].0 && p[1].1 < p[0].1));
    let dy: Vec<Real> = circles.windows(2).map(|p| p[0].1 - p[1].1).collect();
    assert!(dy[0] > 20.0, "{dy:?}");
    assert!((dy[1] - 2.0 * dy[0]).abs() <= 3.0, "{dy:?}");
    assert!((dy[2] - 3.0 * dy[0]).abs() <= 4.0, "{dy:?}");
    assert!(svg.contains("v_x [m/s]"));
}

#[test]
fn table_1_fields_of_three_particles_by_hand() {
    // One volume, the whole box [0, 4] × [0, 2] × [0, 1] (3D, not periodic), `center`
    // weights. Three spheres (radius a_i, mass m_i, velocity v_i, spin ω_i).
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::new(4.0, 2.0, 1.0), [false; 3]),
        ..Snapshot::default()
    };
    let parts = [
        (
            0.1,
            2.0,
            Vector::new(1.0, 0.0, -1.0),
            Vector::new(0.0, 0.0, 3.0),
        ),
        (
            0.2,
            5.0,
            Vector::new(0.5, 2.0, 0.0),
            Vector::new(1.0, 0.0, 0.0),
        ),
        (
            0.3,
            1.0,
            Vector::new(-2.0, 1.0, 4.0),
            Vector::new(0.0, -2.0, 1.0),
        ),
    ];
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    s.particles.omega.start();
    for (i, (a, m, v, w)) in parts.iter().enumerate() {
        s.particles.id.push(i as u64 + 1);
        s.particles
            .position
            .push(Vector::new(1.0 + i as Real, 1.0, 0.5));
        s.particles.radius.push(*a);
        s.particles.mass.push(*m);
        s.particles.velocity.push(*v);
        s.particles.omega.push(*w);
    }
    let mut cfg = AverageConfig::new(Dimension::Three);
    cfg.weight = WeightScheme::Center;
    let t = average(&s, GeometrySpec::cartesian(Some("1"), None).unwrap(), cfg);
    let g = |n: &str| t.get(0, n).unwrap();
    let vol = 8.0;
    let vp: Vec<Real> = parts
        .iter()
        .map(|p| 4.0 / 3.0 * PI * p.0 * p.0 * p.0)
        .collect();
    let sum_vp: Real = vp.iter().sum();
    // ν = Σ V^p / V = (4π/3)(0.001 + 0.008 + 0.027)/8 = 0.006 π.
    close(g("nu"), 0.006 * PI, 1e-15, "nu");
    close(g("nu"), sum_vp / vol, 1e-15, "nu");
    // ϱ = Σ m / V = 8/8.
    close(g("rho"), 1.0, 1e-15, "rho");
    // mom = Σ m v / V = (2 + 2.5 − 2, 0 + 10 + 1, −2 + 0 + 4)/8.
    close(g("mom_x"), 2.5 / 8.0, 1e-15, "mom_x");
    close(g("mom_y"), 11.0 / 8.0, 1e-15, "mom_y");
    close(g("mom_z"), 2.0 / 8.0, 1e-15, "mom_z");
    // flux = Σ V^p v / V and v = flux/ν = Σ V^p v / Σ V^p (volume-weighted, not mass).
    let vx = (vp[0] * 1.0 + vp[1] * 0.5 - vp[2] * 2.0) / sum_vp;
    close(g("flux_x"), vx * sum_vp / vol, 1e-15, "flux_x");
    close(g("v_x"), vx, 1e-14, "v_x");
    close(g("v_z"), (-vp[0] + 4.0 * vp[2]) / sum_vp, 1e-14, "v_z");
    // ekin = Σ ½ m |v|² / V = ½ (2·2 + 5·4.25 + 1·21)/8.
    close(g("ekin"), 0.5 * (4.0 + 21.25 + 21.0) / 8.0, 1e-15, "ekin");
    // ϱvv = Σ m v_A v_B / V: xy = (0 + 5·1 − 2)/8, zz = (2 + 0 + 16)/8, xz = (−2 + 0 − 8)/8.
    close(g("sigdyn_xy"), 3.0 / 8.0, 1e-15, "sigdyn_xy");
    close(g("sigdyn_yx"), 3.0 / 8.0, 1e-15, "sigdyn_yx");
    close(g("sigdyn_zz"), 18.0 / 8.0, 1e-15, "sigdyn_zz");
    close(g("sigdyn_xz"), -10.0 / 8.0, 1e-15, "sigdyn_xz");
    // spin density Σ V^p ω / V, mean spin ω = spin/ν.
    close(g("spin_z"), (3.0 * vp[0] + vp[2]) / vol, 1e-15, "spin_z");
    close(g("omega_y"), -2.0 * vp[2] / sum_vp, 1e-14, "omega_y");
    close(g("omega_x"), vp[1] / sum_vp, 1e-14, "omega_x");
}

/// A periodic square lattice of nx × ny disks (radius a, mass 1), centre spacings
/// 2a − δx along x and 2a − δy along y, forces −k δ n on each side of every contact.
fn square_lattice(nx: usize, ny: usize, a: Real, dx: Real, dy: Real, k: Real) -> Snapshot {
    let (sx, sy) = (2.0 * a - dx, 2.0 * a - dy);
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::new(0.0, 0.0, -0.5),
            Vector::new(nx as Real * sx, ny as Real * sy, 0.5),
            [true, true, false],
        ),
        has_contacts: true,
        ..Snapshot::default()
    };
    let id = |i: usize, j: usize| ((j % ny) * nx + i % nx) as u64 + 1;
    s.particles.radius.start();
    s.particles.mass.start();
    s.contacts.force.start();
    for j in 0..ny {
        for i in 0..nx {
            s.particles.id.push(id(i, j));
            s.particles.position.push(Vector::new(
                (i as Real + 0.5) * sx,
                (j as Real + 0.5) * sy,
                0.0,
            ));
            s.particles.radius.push(a);
            s.particles.mass.push(1.0);
            for (partner, n, d) in [
                (id(i + 1, j), Vector::x(), dx),
                (id(i, j + 1), Vector::y(), dy),
            ] {
                s.contacts.id1.push(id(i, j));
                s.contacts.partner.push(Partner::Particle(partner));
                s.contacts.force.push(-n * (k * d));
            }
        }
    }
    s
}

#[test]
fn stiffnesses_deviators_and_angles_of_an_anisotropic_lattice() {
    // Each disk has two contacts along x (overlap δx, |l| = lx = a − δx/2) and two along y.
    // Over the whole box (area A, N disks, H = 1):
    //   F = 2ν I (isotropic: no angle), ν = N π a² / A;
    //   σ = (2 N k / A) diag(δx lx, δy ly);
    //   ε = [(1/A) N π Σ_c δ |l| n n] (2ν)⁻¹ = diag(δx lx, δy ly) / a²;
    // so tr σ / tr ε = dev σ / dev ε = 2 N k a² / A. With δy > δx the major axis of σ and ε
    // is y: angle π/2 (the contract's range is (−π/2, π/2]).
    let (nx, ny, a, dx, dy, k) = (6, 4, 0.5, 0.01, 0.03, 2.0e3);
    let s = square_lattice(nx, ny, a, dx, dy, k);
    let t = average(
        &s,
        GeometrySpec::cartesian(Some("1"), None).unwrap(),
        AverageConfig::new(Dimension::Two),
    );
    let g = |n: &str| t.get(0, n).unwrap();
    let n = (nx * ny) as Real;
    let area = nx as Real * (2.0 * a - dx) * ny as Real * (2.0 * a - dy);
    let (lx, ly) = (a - dx / 2.0, a - dy / 2.0);
    let nu = n * PI * a * a / area;
    close(g("nu"), nu, 1e-14, "nu");
    close(g("fabric_xx"), 2.0 * nu, 1e-14, "fabric_xx");
    close(g("fabric_yy"), 2.0 * nu, 1e-14, "fabric_yy");
    assert!(
        g("fabric_angle").is_nan(),
        "isotropic fabric has no direction"
    );
    let (sxx, syy) = (2.0 * n * k * dx * lx / area, 2.0 * n * k * dy * ly / area);
    close(g("sigma_xx"), sxx, 1e-14, "sigma_xx");
    close(g("sigma_yy"), syy, 1e-14, "sigma_yy");
    close(g("sigma_tr"), sxx + syy, 1e-14, "sigma_tr");
    close(g("sigma_dev"), syy - sxx, 1e-12, "sigma_dev");
    close(g("sigma_angle"), PI / 2.0, 1e-14, "sigma_angle");
    let (exx, eyy) = (dx * lx / (a * a), dy * ly / (a * a));
    close(g("eps_xx"), exx, 1e-13, "eps_xx");
    close(g("eps_yy"), eyy, 1e-13, "eps_yy");
    close(g("eps_xy"), 0.0, 1e-13, "eps_xy");
    close(g("eps_tr"), exx + eyy, 1e-13, "eps_tr");
    close(g("eps_dev"), eyy - exx, 1e-12, "eps_dev");
    close(g("eps_angle"), PI / 2.0, 1e-14, "eps_angle");
    let stiff = 2.0 * n * k * a * a / area;
    close(g("bulk_stiffness") / stiff, 1.0, 1e-12, "bulk_stiffness");
    close(g("shear_stiffness") / stiff, 1.0, 1e-11, "shear_stiffness");
}

#[test]
fn ring_gradients_use_the_v_phi_over_r_forms_with_the_centroid_radius() {
    // Real rings, `center` weights: in ring i, particles at radii r_i ± 0.02 and 12 angles
    // each, all moving with v = u e_r + c e_φ (uniform in the local frame). Then ∂v/∂r = 0
    // and ∂v/∂φ = 0 exactly, and with r̄ the centroid radius of the ring (the mean particle
    // radius, r_i here):
    //   gradv_φr = −v_φ/r̄, gradv_φφ = v_r/r̄, D_rφ = −c/(2r̄), W_rφ = c/(2r̄) = ω_c,z.
    let (u, c) = (0.2, 0.9);
    let center = [0.1, 0.2];
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::new(-2.0, -2.0, -0.5),
            Vector::new(2.0, 2.0, 0.5),
            [false; 3],
        ),
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    s.particles.omega.start();
    let rings = 4;
    let (r_min, dr) = (0.5, 0.25);
    for i in 0..rings {
        let r = r_min + (i as Real + 0.5) * dr;
        for (j, rho) in [r - 0.02, r + 0.02].iter().enumerate() {
            for q in 0..12 {
                let th = 2.0 * PI * q as Real / 12.0 + 0.05 * j as Real;
                let (er, ephi) = (
                    Vector::new(th.cos(), th.sin(), 0.0),
                    Vector::new(-th.sin(), th.cos(), 0.0),
                );
                s.particles.id.push(s.particles.id.len() as u64 + 1);
                s.particles
                    .position
                    .push(Vector::new(center[0], center[1], 0.0) + er * *rho);
                s.particles.radius.push(0.01);
                s.particles.mass.push(1.0);
                s.particles.velocity.push(er * u + ephi * c);
                s.particles.omega.push(Vector::new(0.0, 0.0, 0.3));
            }
        }
    }
    let spec = GeometrySpec::Cylindrical {
        center,
        r_min,
        r_max: r_min + rings as Real * dr,
        rings,
    };
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.weight = WeightScheme::Center;
    cfg.coordinates = Coordinates::Cylindrical { center };
    let t = average(&s, spec, cfg);
    for i in 0..rings {
        let g = |n: &str| t.get(i, n).unwrap();
        let r = r_min + (i as Real + 0.5) * dr;
        close(g("r"), r, 1e-15, "ring centre");
        close(g("v_r"), u, 1e-13, "v_r");
        close(g("v_phi"), c, 1e-13, "v_phi");
        close(g("gradv_rr"), 0.0, 1e-12, "gradv_rr");
        close(g("gradv_rphi"), 0.0, 1e-12, "gradv_rphi");
        close(g("gradv_phir"), -c / r, 1e-12, "gradv_phir");
        close(g("gradv_phiphi"), u / r, 1e-12, "gradv_phiphi");
        close(g("D_rphi"), -c / (2.0 * r), 1e-12, "D_rphi");
        close(g("W_rphi"), c / (2.0 * r), 1e-12, "W_rphi");
        close(g("D_rr"), 0.0, 1e-12, "D_rr");
        close(g("D_phiphi"), u / r, 1e-12, "D_phiphi");
        close(g("omega_c_z"), c / (2.0 * r), 1e-12, "omega_c_z");
        close(
            g("omega_star_z"),
            0.3 - c / (2.0 * r),
            1e-12,
            "omega_star_z",
        );
    }
}

/// The engine computes particles in parallel work chunks and sums them chunk after chunk:
/// every volume's ν must be the serial sum Σ_p w_p V^p in particle order, to the bit, for
/// a snapshot of several such chunks and a partial one, on one thread and on three.
#[test]
fn volume_sums_run_in_particle_order_across_every_work_chunk() {
    let n = 7_001;
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::new(1.0, 1.0, 1.0), [false; 3]),
        ..Snapshot::default()
    };
    let mut seed = 12_345u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as Real / (1u64 << 53) as Real
    };
    s.particles.radius.start();
    s.particles.mass.start();
    for id in 0..n {
        let a = 0.01 + 0.03 * uniform();
        let x = Vector::new(uniform(), uniform(), uniform()).map(|c| a + (1.0 - 2.0 * a) * c);
        s.particles.id.push(id as u64 + 1);
        s.particles.position.push(x);
        s.particles.radius.push(a);
        s.particles.mass.push(1.0 + uniform());
    }
    let spec = GeometrySpec::cartesian(Some("5,4,3"), None).unwrap();
    let cfg = AverageConfig::new(Dimension::Three);
    let volumes = spec.build(&s.sim_box, s.dimension).unwrap();
    let mut want = vec![0.0; volumes.len()];
    let mut scratch = Vec::new();
    for (x, &a) in s
        .particles
        .position
        .iter()
        .zip(s.particles.radius.get().unwrap())
    {
        let vp = 4.0 / 3.0 * PI * a * a * a;
        volumes.weights(x, a, Dimension::Three, cfg.weight, &mut scratch);
        for &(v, w) in &scratch {
            want[v as usize] += w * vp;
        }
    }
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let t = pool.install(|| average(&s, spec.clone(), cfg.clone()));
        let nu = t.column("nu").unwrap();
        for (v, sum) in want.iter().enumerate() {
            let expect = sum / (volumes.measure(v) * cfg.depth());
            assert_eq!(t.rows[v][nu], expect, "volume {v}, {threads} threads");
        }
    }
}
