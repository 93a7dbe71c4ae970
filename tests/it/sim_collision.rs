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
