//! Hard cases of the simulator (issue 7, part 2): very stiff and very soft contacts, and a
//! time step next to the stability limit. Each test states the expected behaviour first.

use granavg_model::Snapshot;
use granavg_sim::timestep::linear_collision;
use granavg_sim::{builtin, Scene, SimError, Simulation};

/// The 2D head-on pair (radius 5 mm, 0.1 m/s each way, γ_n = 20) with stiffness `k_n`,
/// the time step left to the simulator (t_c/50 of the stiffest contact).
fn head_on(k_n: f64) -> Scene {
    let mut s = builtin::scene("collision-head-on-2d").unwrap();
    s.normal.as_mut().unwrap().k_n = Some(k_n);
    s.scene.dt = None;
    let a = s.species[0].radius;
    s.particles.explicit.as_mut().unwrap().x = vec![vec![-(a + 1e-9), 0.0], vec![a + 1e-9, 0.0]];
    s
}

/// Runs until the pair has touched and separated; the relative velocity after over
/// before, and the largest overlap seen.
fn collide(sim: &mut Simulation) -> (f64, f64) {
    let mut snap = Snapshot::default();
    let (mut touched, mut worst) = (false, 0.0f64);
    loop {
        sim.advance(1);
        sim.snapshot(&mut snap);
        let touching = !snap.contacts.is_empty();
        if let Some(o) = snap.contacts.overlap.get() {
            worst = o.iter().copied().fold(worst, f64::max);
        }
        if touched && !touching {
            break;
        }
        touched |= touching;
        assert!(sim.step() < 2_000_000, "no collision");
    }
    let v = snap.particles.velocity.get().unwrap();
    ((v[1].x - v[0].x) / 0.2, worst)
}

fn meff(sim: &Simulation) -> f64 {
    let mut s = Snapshot::default();
    sim.snapshot(&mut s);
    0.5 * s.particles.mass.get().unwrap()[0]
}

/// Very stiff contacts (k_n = 1e9, 1e5 times the built-in): the default dt follows the
/// stiffness (t_c/50), no warning, and the restitution matches the analytic e to the
/// accuracy the `timestep` study gives t_c/50 (a few 1e-4).
#[test]
fn very_stiff_contacts_get_a_matching_dt_and_the_analytic_restitution() {
    let s = head_on(1e9);
    let mut sim = Simulation::new(&s).unwrap();
    assert!(sim.warnings().is_empty(), "{:?}", sim.warnings());
    let (t_c, e) = linear_collision(1e9, meff(&sim), 20.0);
    // The criterion uses the undamped π/ω₀; γ_n = 20 is negligible at this stiffness.
    assert!(
        (sim.dt() - t_c / 50.0).abs() < 1e-6 * sim.dt(),
        "dt {} vs t_c/50 {}",
        sim.dt(),
        t_c / 50.0
    );
    let (e_sim, _) = collide(&mut sim);
    assert!((e_sim - e).abs() < 1e-3, "e = {e_sim}, analytic {e}");
}

/// Soft but still sensible contacts (k_n = 10): no warning, and the largest overlap is the
/// damped oscillator's, δ_max = (v/ω_d) e^{−η t*} sin(ω_d t*) with t* = atan(ω_d/η)/ω_d
/// (v = 0.2 m/s relative, η = γ_n/2), to 1 %.
/// Very soft contacts (k_n = 1e-2: δ_max ≈ 11 radii): refused they are not (it is a
/// choice of the scene), but a warning says the particles may pass through each other.
#[test]
fn soft_contacts_overlap_as_the_analytic_oscillator_and_very_soft_ones_warn() {
    let s = head_on(10.0);
    let mut sim = Simulation::new(&s).unwrap();
    assert!(sim.warnings().is_empty(), "{:?}", sim.warnings());
    let m = meff(&sim);
    let eta = 10.0;
    let wd = (10.0 / m - eta * eta).sqrt();
    let t_star = (wd / eta).atan() / wd;
    let want = 0.2 / wd * (-eta * t_star).exp() * (wd * t_star).sin();
    let (_, worst) = collide(&mut sim);
    assert!((worst / want - 1.0).abs() < 1e-2, "δ_max {worst} vs {want}");
    assert!(worst < 0.5 * 5e-3);
    let sim = Simulation::new(&head_on(1e-2)).unwrap();
    assert!(
        sim.warnings()
            .iter()
            .any(|w| w.contains("very soft") && w.contains("pass through")),
        "{:?}",
        sim.warnings()
    );
}

/// dt next to the stability limit 2/ω_max: just below it the scene runs, with the
/// "unsafe" warning, and the warning is deserved: the contact then lasts about 1.5 steps
/// and begins mid-step, so the pair penetrates about twice as deep as it should and is
/// thrown apart faster than it came (e ≈ 2.9 instead of the analytic 0.99) — finite, but
/// wrong. Just above the limit (1 + 1e-9) the scene is refused with the limit in the error.
#[test]
fn dt_at_the_stability_limit_is_warned_below_and_refused_above() {
    let mut s = head_on(1e4);
    let c = Simulation::new(&s).unwrap().criterion().unwrap();
    s.scene.dt = Some(0.99 * c.limit);
    let mut sim = Simulation::new(&s).unwrap();
    assert!(
        sim.warnings().iter().any(|w| w.contains("unsafe")),
        "{:?}",
        sim.warnings()
    );
    let (e, _) = collide(&mut sim);
    let (_, e_exact) = linear_collision(1e4, meff(&sim), 20.0);
    assert!(
        e.is_finite() && (e - e_exact).abs() > 0.1,
        "e = {e} at 0.99 of the limit, analytic {e_exact}"
    );
    s.scene.dt = Some(c.limit * (1.0 + 1e-9));
    match Simulation::new(&s) {
        Err(SimError::UnstableDt { limit, .. }) => assert_eq!(limit, c.limit),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// Particles far apart (two disks 2e5 diameters apart in x and y): the neighbour grid is
/// capped at a few cells per particle instead of asking for ~8e9 empty cells (found by the
/// mutated scene files of `tests/it/fuzz_corpus.rs`: an allocation of 3.6e17 bytes aborted
/// the test binary); the pair flies freely and its energy is kept.
#[test]
fn particles_far_apart_do_not_blow_up_the_neighbour_grid() {
    let mut s = head_on(1e4);
    s.particles.explicit.as_mut().unwrap().x = vec![vec![-1000.0, -1000.0], vec![1000.0, 1000.0]];
    let mut sim = Simulation::new(&s).unwrap();
    let e0 = sim.balance().kinetic;
    sim.advance(100);
    let e1 = sim.balance().kinetic;
    assert!((e1 / e0 - 1.0).abs() < 1e-12, "{e0} → {e1}");
}
