//! The analytic scenes hold their analytic state.

use granavg_model::{Snapshot, Vector};
use granavg_sim::{builtin, Simulation};

fn last(name: &str) -> (Simulation, Snapshot) {
    let scene = builtin::scene(name).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let end = sim.step_of(scene.scene.t_end);
    sim.advance(end);
    let mut s = Snapshot::default();
    sim.snapshot(&mut s);
    (sim, s)
}

#[test]
fn lattices_carry_the_known_overlap_and_force() {
    // Hexagonal: 3 contacts per disc (6 neighbours, each pair once); FCC: 6 per sphere.
    for (name, per) in [("lattice-hex-2d", 3), ("lattice-fcc-3d", 6)] {
        let (_, s) = last(name);
        let n = s.particles.len();
        assert_eq!(s.contacts.len(), per * n, "{name}");
        for (k, d) in s.contacts.overlap.get().unwrap().iter().enumerate() {
            assert!((d - 1e-4).abs() < 1e-12, "{name}: δ = {d}");
            let f = s.contacts.force.get().unwrap()[k].norm();
            assert!((f - 1e4 * 1e-4).abs() < 1e-8, "{name}: |f| = {f}");
        }
        // At rest and in balance: every particle's net force vanishes.
        for f in s.particles.force.get().unwrap() {
            assert!(f.norm() < 1e-12, "{name}: net force {f:?}");
        }
    }
}

#[test]
fn rigid_rotation_and_uniform_shear_hold_exactly() {
    for dim in [2, 3] {
        let (sim, s) = last(&format!("rigid-rotation-{dim}d"));
        assert!(sim.time() > 0.99);
        for (i, x) in s.particles.position.iter().enumerate() {
            let v = s.particles.velocity.get().unwrap()[i];
            let want = Vector::new(0.0, 0.0, 0.5).cross(x);
            assert!(
                (v - want).norm() < 1e-14,
                "{dim}D rotation: v = {v:?}, Ω×x = {want:?}"
            );
            assert_eq!(
                s.particles.omega.get().unwrap()[i],
                Vector::new(0.0, 0.0, 0.5)
            );
            assert!(s.particles.fixed.get().unwrap()[i]);
        }
        let (_, s) = last(&format!("uniform-shear-{dim}d"));
        for (i, x) in s.particles.position.iter().enumerate() {
            let v = s.particles.velocity.get().unwrap()[i];
            assert!(
                (v.x - 0.2 * x.y).abs() < 1e-15 && v.y == 0.0,
                "{dim}D shear: {v:?} at {x:?}"
            );
        }
    }
}
