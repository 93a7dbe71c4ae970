//! Parse + average, end to end: a LIGGGHTS `dump custom` of ~27k spheres and its 35-column
//! `pair/gran/local` dump of ~81k contacts (written by granavg's own writers), read and
//! averaged into 10×10×10 Cartesian cells with slices weights. Reports MB/s of input.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use granavg::engine::{AverageConfig, Averager};
use granavg::model::{Dimension, Snapshot};
use granavg::volumes::CartesianGrid;
use granavg_readers::lammps::{ContactDumpWriter, DumpWriter, PAIR_GRAN_LOCAL_KEYWORDS};
use granavg_readers::{FileSet, Kind, ReadOptions, SnapshotStream};
use std::path::PathBuf;

#[path = "support/scene.rs"]
mod support;

fn files() -> (PathBuf, PathBuf, u64) {
    let dir = std::env::temp_dir().join(format!("granavg-bench-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = support::scene(30);
    let p = dir.join("dump.particles");
    let c = dir.join("dump.contacts");
    let mut w = DumpWriter::new(std::fs::File::create(&p).unwrap());
    w.write(&s).unwrap();
    w.finish().unwrap();
    let mut w = ContactDumpWriter::new(std::fs::File::create(&c).unwrap(), "cpgl", false);
    w.write(&s).unwrap();
    w.finish().unwrap();
    let bytes = std::fs::metadata(&p).unwrap().len() + std::fs::metadata(&c).unwrap().len();
    (p, c, bytes)
}

fn end_to_end(cr: &mut Criterion) {
    let (p, c, bytes) = files();
    let opts = ReadOptions {
        liggghts_keywords: Some(PAIR_GRAN_LOCAL_KEYWORDS.replace(' ', ",")),
        ..ReadOptions::default()
    };
    let mut g = cr.benchmark_group("end_to_end");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(10);
    g.bench_function(
        format!("parse + average, {:.0} MB", bytes as f64 / 1e6),
        |b| {
            b.iter(|| {
                let ps = FileSet::open(&[p.display().to_string()], &opts, Some(Kind::Particles))
                    .unwrap();
                let cs =
                    FileSet::open(&[c.display().to_string()], &opts, Some(Kind::Contacts)).unwrap();
                let mut stream = SnapshotStream::new(
                    ps.particles(&opts).unwrap(),
                    Some(cs.contacts(&opts, false).unwrap()),
                    None,
                    false,
                );
                let mut snap = Snapshot::default();
                let mut av: Option<Averager> = None;
                while stream.next(&mut snap).unwrap() {
                    let a = av.get_or_insert_with(|| {
                        let grid = CartesianGrid::new(
                            &snap.sim_box,
                            Dimension::Three,
                            &[10, 10, 10],
                            None,
                        )
                        .unwrap();
                        Averager::new(Box::new(grid), AverageConfig::new(Dimension::Three))
                    });
                    a.add_snapshot(&snap).unwrap();
                }
                let t = av.expect("one snapshot").finish();
                assert_eq!(t.rows.len(), 1000);
                assert_eq!(t.meta.snapshots_used, 1);
            });
        },
    );
    g.finish();
    let _ = std::fs::remove_dir_all(p.parent().unwrap());
}

criterion_group!(benches, end_to_end);
criterion_main!(benches);
