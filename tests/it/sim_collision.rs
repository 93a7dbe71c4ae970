//! Two-particle collisions against the analytic linear spring–dashpot solution and the
//! known sticking / sliding regimes of oblique impacts with a Cundall–Strack spring.

use granavg_model::{Snapshot, Vector};
use granavg_sim::builtin;
use granavg_sim::timestep::linear_collision;
use granavg_sim::{Scene, Simulation};
use std::f64::consts::PI;

/// A two-particle scene: equal particles of radius a just apart, relative velocity
/// (v_n, u_t) split evenly, both at rest otherwise.
fn pair_scene(dim: u8, oblique: bool, vn: f64, ut: f64, dt: f64) -> Scene {
    let name = if oblique {
        "collision-oblique"
    } else {
        "collision-head-on"
    };
    let mut s = builtin::scene(&format!("{name}-{dim}d")).unwrap();
    let a = s.species[0].radius;
    let e = s.particles.explicit.as_mut().unwrap();
    let gap = 1e-8;
    let z = |v: [f64; 2]| {
        if dim == 3 {
            vec![v[0], v[1], 0.0]
        } else {
            v.to_vec()
        }
    };
    e.x = vec![z([-(a + gap), 0.0]), z([a + gap, 0.0])];
    e.v = vec![z([0.5 * vn, 0.5 * ut]), z([-0.5 * vn, -0.5 * ut])];
    s.scene.dt = Some(dt);
    s
}

/// Steps until the contact has opened again; returns (first and last step in contact).
fn collide(sim: &mut Simulation) -> (u64, u64) {
    let mut snap = Snapshot::default();
    let mut first = None;
    loop {
        sim.advance(1);
        sim.snapshot(&mut snap);
        let touching = !snap.contacts.is_empty();
        match (first, touching) {
            (None, true) => first = Some(sim.step()),
            (Some(f), false) => return (f, sim.step() - 1),
            _ => {}
        }
        assert!(sim.step() < 10_000_000, "no collision");
    }
}

fn state(sim: &Simulation) -> Snapshot {
    let mut s = Snapshot::default();
    sim.snapshot(&mut s);
    s
}

#[test]
fn head_on_restitution_and_duration_match_the_analytic_solution() {
    for dim in [2u8, 3] {
        let s = pair_scene(dim, false, 0.2, 0.0, 1e-7);
        let mut sim = Simulation::new(&s).unwrap();
        let snap = state(&sim);
        let m = snap.particles.mass.get().unwrap()[0];
        let meff = 0.5 * m;
        let nc = s.normal.as_ref().unwrap();
        let (tc, e) = linear_collision(nc.k_n.unwrap(), meff, nc.gamma_n);
        let (a, b) = collide(&mut sim);
        let dt = sim.dt();
        let measured_tc = (b - a + 1) as f64 * dt;
        // The contact starts and ends between steps: ±1 step.
        assert!(
            (measured_tc - tc).abs() <= 1.01 * dt,
            "{dim}D: t_c {measured_tc} vs {tc}"
        );
        let v = state(&sim);
        let vel = v.particles.velocity.get().unwrap();
        let e_measured = (vel[1].x - vel[0].x) / 0.2;
        // Velocity Verlet is second order: (ω dt)² ≈ 1e-7 here; onset between steps
        // costs ~η dt ≈ 1e-6.
        assert!(
            (e_measured - e).abs() < 1e-5,
            "{dim}D: e = {e_measured}, analytic {e}"
        );
        // Momentum is exchanged exactly.
        assert!((vel[0].x + vel[1].x).abs() < 1e-15);
    }
}

/// The relative tangential velocity at the contact point, along the tangent t̂ = ẑ × n̂
/// (n̂ from 2 to 1), counting rotation with lever arms a.
fn contact_slip(s: &Snapshot) -> (f64, f64) {
    let p = &s.particles;
    let (x, v, w, r) = (
        &p.position,
        p.velocity.get().unwrap(),
        p.omega.get().unwrap(),
        p.radius.get().unwrap(),
    );
    let n = (x[0] - x[1]).normalize();
    let t = Vector::z().cross(&n);
    let u = v[0] - v[1] + n.cross(&(w[0] * r[0] + w[1] * r[1]));
    ((v[0] - v[1]).dot(&n), u.dot(&t))
}

#[test]
fn oblique_impact_sticks_for_small_and_slides_for_large_tangential_velocity() {
    for dim in [2u8, 3] {
        // κ = I/(m a²); with k_t = k_n κ/(1+κ) the tangential oscillation of the contact
        // has the normal one's frequency.
        let kappa = if dim == 2 { 0.5 } else { 0.4 };
        // Stiff and slow, so that the contact is short against the tangential motion: the
        // line of centres turns by θ ≈ u_t t_c/(2a) during it, which tips ~θ u_t of the
        // tangential velocity into the normal (relative error ψ² v_n t_c/(2a)); the analytic
        // results neglect it. Here ψ² v_n t_c/(2a) ≈ 6e-5.
        let k_n = 1e8;
        let k_t = k_n * kappa / (1.0 + kappa);
        let mu = 0.3;
        let vn = 0.005;
        let build = |ut: f64| {
            let mut s = pair_scene(dim, true, vn, ut, 1e-8);
            let nc = s.normal.as_mut().unwrap();
            nc.gamma_n = 0.0;
            nc.k_n = Some(k_n);
            let t = s.tangential.as_mut().unwrap();
            t.k_t = k_t;
            t.gamma_t = 0.0;
            t.mu = mu;
            s
        };
        // Sticking throughout needs k_t |ξ| ≤ μ k_n δ at every instant, i.e.
        // ψ = u_t/v_n ≤ μ k_n/k_t; the spring then turns the slip round: u_t' = −u_t.
        let psi_stick = mu * k_n / k_t;
        let ut = 0.4 * psi_stick * vn;
        let mut sim = Simulation::new(&build(ut)).unwrap();
        let (_, u0) = contact_slip(&state(&sim));
        assert!(
            (u0 + ut).abs() < 1e-12,
            "slip of 2 relative to 1 along t̂ = ẑ × n̂"
        );
        collide(&mut sim);
        let (vn1, u1) = contact_slip(&state(&sim));
        // e = 1 without damping; the lever arm a − δ/2 and the turning of n̂ during the
        // contact (δ/a ~ 1 %) make the tangential mode slightly off-tune.
        assert!(
            (vn1 - vn).abs() < 1e-3 * vn,
            "{dim}D normal restitution {}",
            vn1 / vn
        );
        assert!(
            (u1 / u0 + 1.0).abs() < 2e-3,
            "{dim}D sticking: u_t'/u_t = {}",
            u1 / u0
        );
        // Sliding throughout when the Coulomb impulse μ (1+e) m_eff v_n cannot stop the
        // slip: ψ > μ (1+e)(1 + 1/κ). Then Δu_t = μ (1+e) v_n (1 + 1/κ) exactly.
        let psi_slide = mu * 2.0 * (1.0 + 1.0 / kappa);
        let ut = 2.0 * psi_slide * vn;
        let mut sim = Simulation::new(&build(ut)).unwrap();
        let (_, u0) = contact_slip(&state(&sim));
        collide(&mut sim);
        let (_, u1) = contact_slip(&state(&sim));
        let expected = mu * 2.0 * vn * (1.0 + 1.0 / kappa);
        // u is negative (2 slips past 1 along −t̂): the slip shrinks in magnitude.
        let du = u1 - u0;
        assert!(
            (du / expected - 1.0).abs() < 2e-3,
            "{dim}D sliding: Δu_t = {du}, analytic {expected}"
        );
        let _ = PI;
    }
}

/// Hertz, undamped, head-on: F = (4/3) E* √(R* δ) δ with E* = E/(2(1 − ν²)) for two equal
/// materials. Energy, ½ m* v² = (8/15) E* √R* δ_max^{5/2}, gives the largest overlap
/// δ_max = (15 m* v²/(16 E* √R*))^{2/5}; the duration is t_c = 2 (δ_max/v) ∫₀¹ dx/√(1 − x^{5/2})
/// with the integral (2/5) B(2/5, 1/2) = (2/5) Γ(2/5) Γ(1/2)/Γ(9/10) = 1.471 63, i.e.
/// t_c = 2.9433 δ_max/v = 2.868 (m*²/(R* E*² v))^{1/5}; no damping: restitution 1.
#[test]
fn hertz_head_on_duration_overlap_and_restitution_match_the_analytic_solution() {
    let (e_mod, nu, v) = (1.0e7, 0.3, 0.2);
    let mut s = pair_scene(3, false, v, 0.0, 1e-6);
    s.normal = Some(granavg_sim::scene::NormalContact {
        model: "hertz".into(),
        k_n: None,
        youngs_modulus: Some(e_mod),
        poisson_ratio: Some(nu),
        gamma_n: 0.0,
    });
    let mut sim = Simulation::new(&s).unwrap();
    let snap = state(&sim);
    let m = snap.particles.mass.get().unwrap()[0];
    let a = snap.particles.radius.get().unwrap()[0];
    let (m_eff, r_eff, e_star) = (0.5 * m, 0.5 * a, e_mod / (2.0 * (1.0 - nu * nu)));
    let delta_max = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    let integral = 1.471_63;
    let tc = 2.0 * integral * delta_max / v;
    let tc_formula = 2.868 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2);
    assert!((tc / tc_formula - 1.0).abs() < 1e-3, "{tc} vs {tc_formula}");
    // Step through the collision, keeping the largest overlap.
    let mut snap = Snapshot::default();
    let (mut first, mut last, mut deepest) = (None, 0, 0.0f64);
    while first.is_none() || !snap.contacts.is_empty() {
        sim.advance(1);
        sim.snapshot(&mut snap);
        if let Some(d) = snap.contacts.overlap.get().and_then(|o| o.first()) {
            first.get_or_insert(sim.step());
            last = sim.step();
            deepest = deepest.max(*d);
        }
        assert!(sim.step() < 100_000, "no collision");
    }
    let dt = sim.dt();
    let measured_tc = (last - first.unwrap() + 1) as f64 * dt;
    // ±1 step for the onset and the end between steps (dt/t_c ≈ 8e-4).
    assert!(
        (measured_tc - tc).abs() <= 1.01 * dt,
        "t_c {measured_tc} vs analytic {tc} (dt {dt})"
    );
    // The deepest step lies within v dt²-order of the turning point.
    assert!(
        (deepest / delta_max - 1.0).abs() < 1e-4,
        "δ_max {deepest} vs analytic {delta_max}"
    );
    let vel = snap.particles.velocity.get().unwrap();
    let e = (vel[1].x - vel[0].x) / v;
    assert!((e - 1.0).abs() < 1e-5, "restitution {e} (elastic: 1)");
}

/// A particle against a tilted plane wall (linear spring–dashpot, no friction), in 2D and
/// 3D: the wall is infinitely heavy, so m_eff = m and the normal motion follows the
/// linear solution (duration, restitution), the tangential velocity is untouched.
#[test]
fn plane_wall_bounce_matches_the_linear_solution() {
    for dim in [2usize, 3] {
        let (a, k_n, gamma_n, v_n, v_t) = (0.005, 1.0e4, 20.0, 0.1, 0.05);
        let n = [0.6, 0.8, 0.0];
        let t = [-0.8, 0.6, 0.0];
        let p = [0.1, -0.2, 0.0];
        let gap = 1e-8;
        let x: Vec<f64> = (0..dim).map(|k| p[k] + n[k] * (a + gap)).collect();
        let vel: Vec<f64> = (0..dim).map(|k| -v_n * n[k] + v_t * t[k]).collect();
        let cut = |v: [f64; 3]| v[..dim].to_vec();
        let omega = if dim == 2 { "[0.0]" } else { "[0.0, 0.0, 0.0]" };
        let text = format!(
            r#"[scene]
name = "plane-bounce-{dim}d"
dimension = {dim}
dt = 1.0e-7
t_end = 1.0
height = 0.01

[[species]]
name = "a"
radius = {a:?}
density = 2000.0

[normal]
k_n = {k_n:?}
gamma_n = {gamma_n:?}

[[walls.plane]]
name = "floor"
point = {:?}
normal = {:?}

[particles.explicit]
species = ["a"]
x = [{x:?}]
v = [{vel:?}]
omega = [{omega}]
"#,
            cut(p),
            cut(n)
        );
        let scene = Scene::from_toml(&text, "plane").unwrap();
        let mut sim = Simulation::new(&scene).unwrap();
        let m = state(&sim).particles.mass.get().unwrap()[0];
        let (tc, e) = linear_collision(k_n, m, gamma_n);
        let mut snap = Snapshot::default();
        let (mut first, mut last) = (None, 0);
        while first.is_none() || !snap.walls.is_empty() {
            sim.advance(1);
            sim.snapshot(&mut snap);
            if !snap.walls.is_empty() {
                first.get_or_insert(sim.step());
                last = sim.step();
                // The wall's contact force is the particle's force, along the normal.
                let f = snap.walls.force.get().unwrap()[0];
                assert!((f - snap.particles.force.get().unwrap()[0]).norm() < 1e-15);
                assert!((f.x * t[0] + f.y * t[1]).abs() < 1e-12 * f.norm().max(1e-30));
            }
            assert!(sim.step() < 10_000_000, "no bounce");
        }
        let dt = sim.dt();
        let measured = (last - first.unwrap() + 1) as f64 * dt;
        assert!(
            (measured - tc).abs() <= 1.01 * dt,
            "{dim}D: t_c {measured} vs {tc}"
        );
        let u = snap.particles.velocity.get().unwrap()[0];
        let un = u.x * n[0] + u.y * n[1];
        let ut = u.x * t[0] + u.y * t[1];
        assert!(
            (un / v_n - e).abs() < 1e-5,
            "{dim}D: e = {}, analytic {e}",
            un / v_n
        );
        assert!((ut - v_t).abs() < 1e-15, "{dim}D: tangential velocity {ut}");
    }
}
