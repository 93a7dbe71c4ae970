//! The simulator's file path and its in-memory path average to the same bits.
//!
//! `granavg simulate` writes LIGGGHTS files that the readers read back; the same run can hand
//! its snapshots to the averager directly. Both must give bit-identical fields, or either the
//! writer loses digits or the readers add something of their own.

use crate::support::tempdir;
use granavg::engine::{AverageConfig, Averager, Coordinates, FieldTable};
use granavg::model::Snapshot;
use granavg::volumes::GeometrySpec;
use granavg_readers::lammps::PAIR_GRAN_LOCAL_KEYWORDS;
use granavg_readers::{FileSet, Kind, ReadOptions, SnapshotStream};
use granavg_sim::runner::run_to_dir;
use granavg_sim::{builtin, Simulation};

fn averager(snap: &Snapshot) -> Averager {
    let spec =
        GeometrySpec::cylindrical(Some("8"), Some("0,0"), Some(0.05), Some(0.09405)).unwrap();
    let volumes = spec.build(&snap.sim_box, snap.dimension).unwrap();
    let mut c = AverageConfig::new(snap.dimension);
    c.coordinates = Coordinates::Cylindrical { center: [0.0, 0.0] };
    Averager::new(volumes, c)
}

fn same_bits(a: &FieldTable, b: &FieldTable) {
    assert_eq!(a.rows.len(), b.rows.len());
    let names = a.names();
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{}: in memory {x:e}, from files {y:e}",
                names[k]
            );
        }
    }
}

#[test]
fn files_and_memory_average_to_identical_fields() {
    let mut scene = builtin::scene("couette-quick").unwrap();
    scene.scene.t_end = 0.75;

    // In memory.
    let mut sim = Simulation::new(&scene).unwrap();
    let end = sim.step_of(scene.scene.t_end);
    let mut snap = Snapshot::default();
    let mut mem: Option<Averager> = None;
    let mut n_mem = 0;
    let mut steps_mem = Vec::new();
    // The first call yields the initial state (the scene's output starts at t = 0, and
    // the files hold dump.0).
    while sim.next_snapshot(end, &mut snap) {
        steps_mem.push(snap.timestep);
        let av = mem.get_or_insert_with(|| averager(&snap));
        assert!(av.add_snapshot(&snap).unwrap());
        n_mem += 1;
    }
    assert!(n_mem >= 3, "only {n_mem} snapshots");
    assert_eq!(steps_mem[0], 0, "the first snapshot is the initial state");

    // Through LIGGGHTS files and granavg's readers.
    let dir = tempdir("sim-paths");
    let mut sim = Simulation::new(&scene).unwrap();
    let stats = run_to_dir(&mut sim, end, &dir, false).unwrap();
    let mut steps_file: Vec<u64> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().to_string();
            name.strip_prefix("dump.").and_then(|t| t.parse().ok())
        })
        .collect();
    steps_file.sort_unstable();
    assert_eq!(steps_file, steps_mem, "snapshot timesteps: files vs memory");
    assert_eq!(stats.snapshots, n_mem);
    let opts = ReadOptions {
        liggghts_keywords: Some(PAIR_GRAN_LOCAL_KEYWORDS.replace(' ', ",")),
        ..ReadOptions::default()
    };
    let d = dir.display();
    let particles = FileSet::open(&[format!("{d}/dump.*")], &opts, Some(Kind::Particles)).unwrap();
    let contacts = FileSet::open(&[format!("{d}/contacts.*")], &opts, Some(Kind::Contacts))
        .unwrap()
        .contacts(&opts, false)
        .unwrap();
    let walls = FileSet::open(&[format!("{d}/walls.*")], &opts, Some(Kind::Walls))
        .unwrap()
        .contacts(&opts, true)
        .unwrap();
    let mut stream = SnapshotStream::new(
        particles.particles(&opts).unwrap(),
        Some(contacts),
        Some(walls),
        false,
    );
    let mut file: Option<Averager> = None;
    let mut n_file = 0;
    while stream.next(&mut snap).unwrap() {
        let av = file.get_or_insert_with(|| averager(&snap));
        assert!(av.add_snapshot(&snap).unwrap());
        n_file += 1;
    }
    assert_eq!(n_file, n_mem);
    same_bits(&mem.unwrap().finish(), &file.unwrap().finish());
}
