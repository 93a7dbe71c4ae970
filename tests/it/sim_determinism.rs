//! Bit-identical results for every thread count, on repeated runs, and across a restart.

use granavg_model::Snapshot;
use granavg_sim::{builtin, Simulation};

fn run(threads: usize, steps: u64) -> Snapshot {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let scene = builtin::scene("couette-quick").unwrap();
        let mut sim = Simulation::new(&scene).unwrap();
        sim.advance(steps);
        let mut s = Snapshot::default();
        sim.snapshot(&mut s);
        s
    })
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
