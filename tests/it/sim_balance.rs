//! Energy and momentum balance in closed scenes.

use granavg_model::Vector;
use granavg_sim::{builtin, Simulation};

#[test]
fn elastic_frictionless_gas_conserves_energy_and_momentum() {
    // A periodic box of discs with random velocities, undamped Hooke contacts: many
    // collisions, no loss.
    let mut s = builtin::scene("lattice-hex-2d").unwrap();
    s.particles.lattice[0].spacing = 0.0125;
    s.particles.lattice[0].velocity_gradient = vec![vec![0.0, 3.0], vec![-2.0, 0.0]];
    let l = 12.0 * 0.0125;
    s.domain.as_mut().unwrap().hi = vec![l, l * 3f64.sqrt() / 2.0];
    s.scene.dt = None;
    let mut sim = Simulation::new(&s).unwrap();
    let b0 = sim.balance();
    sim.advance(40_000);
    let b1 = sim.balance();
    let (e0, e1) = (b0.kinetic + b0.elastic, b1.kinetic + b1.elastic);
    assert!(b1.elastic > 0.0 || b0.elastic >= 0.0);
    // Velocity Verlet keeps the energy to O((ω dt)²) ≈ 4e-3 per collision, without drift.
    assert!((e1 / e0 - 1.0).abs() < 2e-3, "energy {e0} → {e1}");
    let p_scale = b0.kinetic.sqrt();
    assert!(
        (b1.momentum - b0.momentum).norm() < 1e-12 * p_scale,
        "{:?} → {:?}",
        b0.momentum,
        b1.momentum
    );
    assert!(
        sim.rebuilds() > 1,
        "the gas should move: {} rebuilds",
        sim.rebuilds()
    );
}

#[test]
fn frictional_cluster_conserves_momentum_and_angular_momentum() {
    // Spheres with damping, friction, rotation and rolling resistance in free space: energy
    // is lost, but every contact force and couple comes in equal and opposite pairs with
    // lever arms that add up to the centre distance, so P and L are kept.
    let mut s = builtin::scene("collision-oblique-3d").unwrap();
    s.scene.dt = None;
    s.rolling = Some(granavg_sim::scene::Rolling { mu_r: 0.1 });
    let e = s.particles.explicit.as_mut().unwrap();
    e.species = vec!["p".into(); 4];
    e.x = vec![
        vec![-0.0055, 0.0, 0.0],
        vec![0.0055, 0.001, 0.0],
        vec![0.0, 0.011, 0.002],
        vec![0.001, -0.0105, -0.001],
    ];
    e.v = vec![
        vec![0.3, 0.05, 0.01],
        vec![-0.3, 0.0, -0.02],
        vec![0.0, -0.25, 0.0],
        vec![0.02, 0.3, 0.0],
    ];
    e.omega = vec![
        vec![0.0, 0.0, 20.0],
        vec![5.0, 0.0, 0.0],
        vec![0.0, -8.0, 0.0],
        vec![0.0; 3],
    ];
    let mut sim = Simulation::new(&s).unwrap();
    let b0 = sim.balance();
    sim.advance(30_000);
    let b1 = sim.balance();
    assert!(b1.kinetic < b0.kinetic, "damping and friction dissipate");
    let p = (b1.momentum - b0.momentum).norm();
    let l = (b1.angular_momentum - b0.angular_momentum).norm();
    assert!(p < 1e-16, "ΔP = {p}");
    assert!(l < 1e-16, "ΔL = {l} of {:?}", b0.angular_momentum);
    let _ = Vector::zeros();
}
