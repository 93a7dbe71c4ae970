//! The time-step criterion: default from the stiffest contact, a warning when unsafe,
//! refusal beyond the stability limit, and a stiff dense packing that does not blow up.

use granavg_model::Snapshot;
use granavg_sim::{builtin, SimError, Simulation};
use std::f64::consts::PI;

#[test]
fn default_dt_is_a_fiftieth_of_the_stiffest_contact() {
    let mut s = builtin::scene("collision-oblique-3d").unwrap();
    s.scene.dt = None;
    let sim = Simulation::new(&s).unwrap();
    // Hand calculation: m = 2000 · 4/3 π (5 mm)³, m_eff = m/2; k_t = 2857.14 on spheres
    // (κ = 2/5): ω_t² = k_t · 3.5 / m_eff = 1e4/m_eff = ω_n² (the undamped normal mode),
    // and the damped normal mode is slower: ω_max = √(k_n/m_eff).
    let m = 2000.0 * 4.0 / 3.0 * PI * 0.005f64.powi(3);
    let w = (1e4 / (0.5 * m)).sqrt();
    let c = sim.criterion().unwrap();
    assert!(
        (c.omega_max / w - 1.0).abs() < 1e-6,
        "{} vs {w}",
        c.omega_max
    );
    assert!((sim.dt() - PI / w / 50.0).abs() < 1e-12 * sim.dt());
    assert!(sim.warnings().is_empty());
}

#[test]
fn unsafe_dt_warns_and_unstable_dt_is_refused() {
    let mut s = builtin::scene("collision-head-on-3d").unwrap();
    let c = Simulation::new(&s).unwrap().criterion().unwrap();
    s.scene.dt = Some(c.t_c / 10.0);
    let sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.warnings().len(), 1);
    assert!(
        sim.warnings()[0].contains("unsafe"),
        "{}",
        sim.warnings()[0]
    );
    s.scene.dt = Some(1.01 * c.limit);
    match Simulation::new(&s) {
        Err(SimError::UnstableDt { dt, limit, .. }) => {
            assert_eq!(dt, 1.01 * c.limit);
            assert!((limit - 2.0 / c.omega_max).abs() < 1e-18);
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let e = Simulation::new(&s).unwrap_err().to_string();
    assert!(e.starts_with("collision-head-on-3d: dt = "), "{e}");
}

#[test]
fn a_stiff_dense_packing_stays_bounded() {
    // The periodic lattice made 1e4 times stiffer, with a random kick on every disc and
    // the default dt: the kinetic + elastic energy can only go down (no damping here, so
    // it must stay put to integrator accuracy), and no overlap may run away.
    let mut s = builtin::scene("lattice-hex-2d").unwrap();
    s.normal.as_mut().unwrap().k_n = Some(1e8);
    s.scene.t_end = 1.0;
    let e = s.particles.lattice[0].clone();
    s.particles.lattice[0].velocity = vec![0.0, 0.0];
    s.particles.lattice[0].velocity_gradient = vec![vec![0.3, 0.7], vec![-0.5, 0.1]];
    let _ = e;
    let mut sim = Simulation::new(&s).unwrap();
    let b0 = sim.balance();
    let e0 = b0.kinetic + b0.elastic;
    sim.advance(20_000);
    let b1 = sim.balance();
    let e1 = b1.kinetic + b1.elastic;
    assert!(e1.is_finite());
    assert!((e1 / e0 - 1.0).abs() < 1e-3, "energy {e0} → {e1}");
    let mut snap = Snapshot::default();
    sim.snapshot(&mut snap);
    let worst = snap
        .contacts
        .overlap
        .get()
        .unwrap()
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(worst < 0.05 * 0.005, "largest overlap {worst}");
}
