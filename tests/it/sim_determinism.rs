//! Bit-identical results for every thread count, on repeated runs, and across a restart.

use granavg_model::Snapshot;
use granavg_sim::scene::Scene;
use granavg_sim::{builtin, Simulation};

/// `scene` on a pool of `threads`: `prepare` applied to the new simulation, then one
/// `advance` per entry of `steps`; the last snapshot and the number of list builds.
fn on_pool(
    threads: usize,
    scene: &Scene,
    prepare: impl FnOnce(&mut Simulation) + Send,
    steps: &[u64],
) -> (Snapshot, u64) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            let mut sim = Simulation::new(scene).unwrap();
            prepare(&mut sim);
            for &n in steps {
                sim.advance(n);
            }
            let mut s = Snapshot::default();
            sim.snapshot(&mut s);
            (s, sim.rebuilds())
        })
}

fn run(threads: usize, steps: u64) -> Snapshot {
    let scene = builtin::scene("couette-quick").unwrap();
    on_pool(threads, &scene, |_| {}, &[steps]).0
}

fn assert_bits_equal(a: &Snapshot, b: &Snapshot) {
    // PartialEq on f64 would let 0.0 == −0.0 pass: compare the bits of the text form too.
    assert_eq!(a, b);
    use granavg_sim::liggghts_output::{contacts_text, particles_text, walls_text};
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for f in [contacts_text, particles_text, walls_text] {
        f(a, &mut ta).unwrap();
        f(b, &mut tb).unwrap();
        assert!(ta == tb, "text output differs");
    }
}

#[test]
fn threads_and_repeats_give_identical_bits() {
    // 6000 steps cover the shrinking of the ring, neighbour-list rebuilds and thousands
    // of contacts.
    let one = run(1, 6000);
    assert!(one.contacts.len() > 300, "{} contacts", one.contacts.len());
    assert!(!one.walls.is_empty());
    for threads in [2, 3, 1] {
        assert_bits_equal(&one, &run(threads, 6000));
    }
}

#[test]
fn a_restart_continues_bit_identically() {
    let scene = builtin::scene("couette-quick").unwrap();
    let mut whole = Simulation::new(&scene).unwrap();
    whole.advance(5000);
    let mut first = Simulation::new(&scene).unwrap();
    first.advance(2345);
    let bytes = first.save();
    drop(first);
    let path = std::path::Path::new("restart.bin");
    let mut resumed = Simulation::resume(&scene, &bytes, path).unwrap();
    assert_eq!(resumed.step(), 2345);
    resumed.advance(5000 - 2345);
    let (mut a, mut b) = (Snapshot::default(), Snapshot::default());
    whole.snapshot(&mut a);
    resumed.snapshot(&mut b);
    assert_bits_equal(&a, &b);
    // A restart of another scene, or a damaged one, is refused with the file named.
    let other = builtin::scene("collision-head-on-2d").unwrap();
    let e = Simulation::resume(&other, &bytes, path)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("restart.bin: "), "{e}");
    let mut bad = bytes.clone();
    bad[100] ^= 0x10;
    let e = Simulation::resume(&scene, &bad, path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("checksum"), "{e}");
}

#[test]
fn the_bench_packing_is_identical_for_every_thread_count_and_across_a_restart() {
    // couette-bench has 12 blocks of particles (pairs across blocks go through slots) and
    // sorts its particles again at the 9th list build (about step 600).
    let scene = builtin::scene("couette-bench").unwrap();
    let at = |threads: usize, f: &(dyn Fn() -> Snapshot + Sync)| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    };
    let whole = |steps: u64| {
        move || {
            let mut sim = Simulation::new(&builtin::scene("couette-bench").unwrap()).unwrap();
            sim.advance(steps);
            assert!(sim.rebuilds() > 9, "{} list builds", sim.rebuilds());
            let mut s = Snapshot::default();
            sim.snapshot(&mut s);
            s
        }
    };
    let one = at(1, &whole(800));
    assert!(one.contacts.len() > 4000, "{} contacts", one.contacts.len());
    assert_bits_equal(&one, &at(2, &whole(800)));
    let resumed = at(2, &|| {
        let mut first = Simulation::new(&scene).unwrap();
        first.advance(450);
        let bytes = first.save();
        let mut sim =
            Simulation::resume(&scene, &bytes, std::path::Path::new("restart.bin")).unwrap();
        sim.advance(350);
        let mut s = Snapshot::default();
        sim.snapshot(&mut s);
        s
    });
    assert_bits_equal(&one, &resumed);
}

/// A sheared periodic FCC packing in 3D with friction, rotation and a plane wall: 2048
/// spheres, 8 blocks, image shifts on the pairs (the periodic kernel) and slots reaching
/// across the runs of up to four threads of the stepper's team.
fn sheared_fcc(threads: usize) -> Snapshot {
    let a = 5e-3;
    let s = (2.0 * a - 1e-4) * 2f64.sqrt();
    let l = 8.0 * s;
    let text = format!(
        r#"[scene]
name = "sheared-fcc"
description = "test"
dimension = 3
t_end = 1.0

[output]
every = 1.0

[domain]
lo = [0.0, 0.0, 0.0]
hi = [{l:?}, {l:?}, {l:?}]
periodic = [true, true, false]

[[species]]
name = "sphere"
radius = {a:?}
density = 1000.0

[[particles.lattice]]
kind = "fcc"
spacing = {s:?}
cells = [8, 8, 8]
origin = [{o:?}, {o:?}, {o:?}]
species = "sphere"
velocity_gradient = [[0.0, 0.0, 3.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
spin = [0.0, 5.0, 0.0]

[normal]
k_n = 1.0e4
gamma_n = 50.0

[tangential]
k_t = 5.0e3
gamma_t = 20.0
mu = 0.5

[rotation]

[[walls.plane]]
name = "floor"
point = [0.0, 0.0, {floor:?}]
normal = [0.0, 0.0, 1.0]
"#,
        o = 0.25 * s,
        floor = 0.25 * s - a + 2e-4,
    );
    let scene = Scene::from_toml(&text, "sheared-fcc").unwrap();
    // Uneven blocks of steps: a team ends at list builds and at the end of each.
    let (s, rebuilds) = on_pool(threads, &scene, |_| {}, &[1, 150, 7, 250]);
    assert!(rebuilds > 3, "{rebuilds} list builds");
    s
}

#[test]
fn a_periodic_3d_packing_is_identical_on_teams_of_every_size() {
    let one = sheared_fcc(1);
    assert!(one.contacts.len() > 2000, "{} contacts", one.contacts.len());
    assert!(!one.walls.is_empty(), "no wall contacts");
    for threads in [2, 3, 4] {
        assert_bits_equal(&one, &sheared_fcc(threads));
    }
}

#[test]
fn the_bench_packing_is_identical_on_a_team_of_three() {
    let scene = builtin::scene("couette-bench").unwrap();
    let run = |threads: usize| on_pool(threads, &scene, |_| {}, &[300]).0;
    assert_bits_equal(&run(1), &run(3));
}

#[test]
fn a_team_that_hands_over_to_the_rayon_passes_and_back_keeps_the_bits() {
    // No patience: every wait for a late member counts as slow, so teams alternate with
    // runs of rayon passes (`team_backoff`) across the 10+ list builds.
    let scene = builtin::scene("couette-bench").unwrap();
    let run = |threads: usize, impatient: bool| {
        let prepare = |sim: &mut Simulation| {
            if impatient {
                sim.set_team_patience(std::time::Duration::ZERO, std::time::Duration::ZERO);
            }
        };
        on_pool(threads, &scene, prepare, &[200; 4]).0
    };
    let one = run(1, false);
    assert_bits_equal(&one, &run(2, true));
    assert_bits_equal(&one, &run(3, true));
}
