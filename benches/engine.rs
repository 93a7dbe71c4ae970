//! The averaging engine alone: one snapshot of ~27k spheres and ~80k contacts into
//! 10×10×10 Cartesian cells with slices weights (issue 8's workload), every field.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use granavg::engine::{AverageConfig, Averager};
use granavg::model::{Dimension, Partner, Real, SimBox, Snapshot, Vector};
use granavg::volumes::CartesianGrid;
use std::hint::black_box;

/// A jittered cubic lattice of `m³` spheres (radius 0.52, spacing 1) in a periodic box,
/// with a contact to each of the three forward neighbours.
fn scene(m: usize) -> Snapshot {
    let l = m as Real;
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::repeat(l), [true; 3]),
        has_contacts: true,
        ..Snapshot::default()
    };
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h % 1_000_000) as Real / 1e6 - 0.5
    };
    let id = |i: usize, j: usize, k: usize| ((i % m) * m * m + (j % m) * m + k % m) as u64 + 1;
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    s.particles.omega.start();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                s.particles.id.push(id(i, j, k));
                let x = Vector::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5)
                    + Vector::new(rnd(), rnd(), rnd()) * 0.02;
                s.particles.position.push(x);
                s.particles.radius.push(0.52);
                s.particles.mass.push(1.0);
                s.particles.velocity.push(Vector::new(rnd(), rnd(), rnd()));
                s.particles.omega.push(Vector::new(rnd(), rnd(), rnd()));
            }
        }
    }
    s.contacts.force.start();
    s.contacts.history.start();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                for (a, b, c) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                    s.contacts.id1.push(id(i, j, k));
                    s.contacts
                        .partner
                        .push(Partner::Particle(id(i + a, j + b, k + c)));
                    let n = Vector::new(a as Real, b as Real, c as Real);
                    s.contacts
                        .force
                        .push(-n * 0.04 + Vector::new(rnd(), rnd(), rnd()) * 0.01);
                    s.contacts
                        .history
                        .push(Vector::new(rnd(), rnd(), rnd()) * 1e-3);
                }
            }
        }
    }
    s
}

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
