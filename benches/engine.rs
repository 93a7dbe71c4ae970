//! The averaging engine alone: one snapshot of ~27k spheres and ~80k contacts into
//! 10×10×10 Cartesian cells with slices weights (issue 8's workload), every field.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use granavg::engine::{AverageConfig, Averager};
use granavg::model::Dimension;

#[path = "support/scene.rs"]
mod support;
use granavg::volumes::CartesianGrid;
use std::hint::black_box;
use support::scene;

fn engine(c: &mut Criterion) {
    let s = scene(30);
    let mut g = c.benchmark_group("engine");
    g.throughput(Throughput::Elements(s.particles.len() as u64));
    g.sample_size(10);
    g.bench_function("27k spheres 81k contacts, 10x10x10 slices", |b| {
        let grid = CartesianGrid::new(&s.sim_box, Dimension::Three, &[10, 10, 10], None).unwrap();
        let mut av = Averager::new(Box::new(grid), AverageConfig::new(Dimension::Three));
        b.iter(|| {
            assert!(av.add_snapshot(black_box(&s)).unwrap());
        });
        assert_eq!(av.snapshots_used() as usize, av.snapshots_seen() as usize);
    });
    g.finish();
}

criterion_group!(benches, engine);
criterion_main!(benches);
