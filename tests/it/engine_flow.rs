//! Velocity gradient, D, W and the continuum rotation for rigid rotation and shear.

use crate::engine_scenes::*;
use granavg::engine::{Coordinates, FieldTable};
use granavg::model::{Dimension, Real, SimBox, Snapshot, Vector};

/// Random particles in the box [lo, hi] (z = 0 in 2D) with velocity `v(x)` and spin `w`.
fn cloud(
    n: usize,
    lo: Vector,
    hi: Vector,
    dim: Dimension,
    v: &dyn Fn(&Vector) -> Vector,
    w: Vector,
    keep: &dyn Fn(&Vector) -> bool,
) -> Snapshot {
    let mut s = Snapshot {
        dimension: dim,
        sim_box: SimBox::orthogonal(lo, hi, [false; 3]),
        ..Snapshot::default()
    };
    let mut rng = Lcg(7);
    s.particles.radius.start();
    s.particles.velocity.start();
    s.particles.omega.start();
    s.particles.mass.start();
    while s.particles.len() < n {
        let mut x = Vector::new(
            lo.x + rng.next() * (hi.x - lo.x),
            lo.y + rng.next() * (hi.y - lo.y),
            lo.z + rng.next() * (hi.z - lo.z),
        );
        if dim == Dimension::Two {
            x.z = 0.0;
        }
        if !keep(&x) {
            continue;
        }
        s.particles.id.push(s.particles.len() as u64 + 1);
        s.particles.position.push(x);
        s.particles.radius.push(0.001 + 0.001 * rng.next());
        s.particles.velocity.push(v(&x));
        s.particles.omega.push(w);
        s.particles.mass.push(1.0);
    }
    s
}

fn each_row(t: &FieldTable, name: &str, want: Real, tol: Real) {
    for r in 0..t.rows.len() {
        close(
            t.get(r, name).unwrap(),
            want,
            tol,
            &format!("{name} row {r}"),
        );
    }
}

#[test]
fn rigid_rotation_cartesian_2d_and_3d() {
    let om = 0.7;
    for dim in [Dimension::Two, Dimension::Three] {
        let (lo, hi) = (Vector::new(-2.0, -1.0, -1.0), Vector::new(2.0, 3.0, 1.0));
        let s = cloud(
            4000,
            lo,
            hi,
            dim,
            &|x| Vector::new(-om * x.y, om * x.x, 0.0),
            Vector::new(0.0, 0.0, om),
            &|_| true,
        );
        let n = if dim == Dimension::Two {
            [4, 5, 1]
        } else {
            [4, 5, 2]
        };
        let grid = TestGrid { lo, hi, n, dim };
        let t = average(Box::new(grid), config(dim, Coordinates::Cartesian), &[&s]);
        // gradv_AB = ∂v_B/∂x_A: ∂v_y/∂x = Ω, ∂v_x/∂y = −Ω.
        each_row(&t, "gradv_xy", om, 1e-12);
        each_row(&t, "gradv_yx", -om, 1e-12);
        each_row(&t, "gradv_xx", 0.0, 1e-12);
        each_row(&t, "gradv_yy", 0.0, 1e-12);
        each_row(&t, "W_xy", om, 1e-12);
        each_row(&t, "W_yx", -om, 1e-12);
        each_row(&t, "D_xy", 0.0, 1e-12);
        // ω_c is half the vorticity: Ω for a rigid rotation, and ω* = ω − ω_c = 0.
        each_row(&t, "omega_c_z", om, 1e-12);
        each_row(&t, "omega_star_z", 0.0, 1e-12);
        each_row(&t, "omega_z", om, 1e-12);
        if dim == Dimension::Three {
            each_row(&t, "omega_c_x", 0.0, 1e-12);
            each_row(&t, "gradv_zx", 0.0, 1e-12);
        }
    }
}

#[test]
fn rigid_rotation_in_rings_uses_the_paper_cylindrical_forms() {
    let (om, c) = (0.1, [0.3, -0.2]);
    let (r0, r1) = (0.1, 0.25);
    let keep = |x: &Vector| {
        let r = (x.x - c[0]).hypot(x.y - c[1]);
        r > r0 && r < r1
    };
    let s = cloud(
        3000,
        Vector::new(c[0] - r1, c[1] - r1, 0.0),
        Vector::new(c[0] + r1, c[1] + r1, 0.0),
        Dimension::Two,
        &|x| Vector::new(-om * (x.y - c[1]), om * (x.x - c[0]), 0.0),
        Vector::new(0.0, 0.0, om),
        &keep,
    );
    let rings = TestRings {
        center: c,
        r_min: r0,
        r_max: r1,
        n: 8,
    };
    let t = average(
        Box::new(rings),
        config(Dimension::Two, Coordinates::Cylindrical { center: c }),
        &[&s],
    );
    // v_φ = Ω r: ∂v_φ/∂r = Ω, gradv_φr = −v_φ/r = −Ω, so W_rφ = ½(∂v_φ/∂r + v_φ/r) = Ω
    // and D_rφ = ½(∂v_φ/∂r − v_φ/r) = 0.
    each_row(&t, "v_r", 0.0, 1e-12);
    each_row(&t, "gradv_rphi", om, 1e-12);
    each_row(&t, "gradv_phir", -om, 1e-12);
    each_row(&t, "gradv_rr", 0.0, 1e-12);
    each_row(&t, "gradv_phiphi", 0.0, 1e-12);
    each_row(&t, "W_rphi", om, 1e-12);
    each_row(&t, "D_rphi", 0.0, 1e-12);
    each_row(&t, "omega_c_z", om, 1e-12);
    each_row(&t, "omega_star_z", 0.0, 1e-12);
    assert!(t.column("r_lo").is_some() && t.column("sigma_rphi").is_some());
}

#[test]
fn uniform_shear_cartesian() {
    let g = 0.3;
    let (lo, hi) = (Vector::new(0.0, 0.0, 0.0), Vector::new(1.0, 2.0, 0.0));
    let s = cloud(
        3000,
        lo,
        hi,
        Dimension::Two,
        &|x| Vector::new(g * x.y, 0.0, 0.0),
        Vector::zeros(),
        &|_| true,
    );
    let grid = TestGrid {
        lo,
        hi,
        n: [3, 6, 1],
        dim: Dimension::Two,
    };
    let t = average(
        Box::new(grid),
        config(Dimension::Two, Coordinates::Cartesian),
        &[&s],
    );
    each_row(&t, "gradv_yx", g, 1e-12);
    each_row(&t, "gradv_xy", 0.0, 1e-12);
    each_row(&t, "D_xy", g / 2.0, 1e-12);
    each_row(&t, "D_yx", g / 2.0, 1e-12);
    each_row(&t, "W_xy", -g / 2.0, 1e-12);
    each_row(&t, "omega_c_z", -g / 2.0, 1e-12);
    each_row(&t, "omega_star_z", g / 2.0, 1e-12);
}
