//! Weighting alone: ~27k particles into 10×10×10 Cartesian cells (issue 8's workload)
//! and into 50 cylindrical rings, per scheme.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use granavg::model::{Dimension, Real, SimBox, Vector};
use granavg::volumes::{CartesianGrid, CylindricalRings, Volumes, WeightScheme};
use std::hint::black_box;

/// A jittered cubic lattice of `m³` centres at spacing 1 in a periodic box (jitter ±0.3,
/// so that with radius 0.45 about a third of the particles straddle a cell face).
fn packing(m: usize) -> (SimBox, Vec<Vector>) {
    let l = m as Real;
    let b = SimBox::orthogonal(Vector::zeros(), Vector::new(l, l, l), [true; 3]);
    let mut x = Vec::with_capacity(m * m * m);
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h % 1_000_000) as Real / 1e6 - 0.5
    };
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                x.push(Vector::new(
                    i as Real + 0.5 + 0.6 * rnd(),
                    j as Real + 0.5 + 0.6 * rnd(),
                    k as Real + 0.5 + 0.6 * rnd(),
                ));
            }
        }
    }
    (b, x)
}

/// Weights every particle; returns how many got weights and the total weight.
fn weigh(
    v: &dyn Volumes,
    x: &[Vector],
    a: Real,
    s: WeightScheme,
    out: &mut Vec<(u32, Real)>,
) -> (usize, Real) {
    let mut n = 0;
    let mut t = 0.0;
    for p in x {
        v.weights(p, a, Dimension::Three, s, out);
        n += !out.is_empty() as usize;
        t += out.iter().map(|e| e.1).sum::<Real>();
    }
    (n, t)
}

fn bench(c: &mut Criterion) {
    let (b, x) = packing(30); // 27 000 particles
    let n = x.len();
    assert_eq!(n, 27_000);
    let a = 0.45;
    let grid = CartesianGrid::new(&b, Dimension::Three, &[10, 10, 10], None).unwrap();
    let rings = CylindricalRings::new(&b, Dimension::Three, [15.0, 15.0], 0.0, 22.0, 50).unwrap();
    let mut out = Vec::with_capacity(64);
    let mut g = c.benchmark_group("weights");
    g.throughput(Throughput::Elements(n as u64));
    let schemes = [
        ("center", WeightScheme::Center),
        ("slices", WeightScheme::Slices),
        ("exact", WeightScheme::Exact),
    ];
    for (name, s) in schemes {
        g.bench_function(format!("cartesian-10x10x10/{name}"), |bch| {
            // Every particle lies in the periodic box: all are weighted, each to a total
            // of 1 (checked here, so only the benchmarks selected pay for it).
            let (count, total) = weigh(&grid, &x, a, s, &mut out);
            assert_eq!(count, n, "{name}: particles weighted");
            assert!(
                (total - n as Real).abs() < 1e-9 * n as Real,
                "{name}: total weight {total}"
            );
            bch.iter(|| black_box(weigh(&grid, black_box(&x), a, s, &mut out)))
        });
    }
    for (name, s) in schemes {
        g.bench_function(format!("rings-50/{name}"), |bch| {
            // The rings reach r = 22 > the box's half diagonal: every particle inside.
            let (count, total) = weigh(&rings, &x, a, s, &mut out);
            assert_eq!(count, n, "{name}: particles weighted in rings");
            assert!(
                (total - n as Real).abs() < 1e-9 * n as Real,
                "{name}: total weight {total}"
            );
            bch.iter(|| black_box(weigh(&rings, black_box(&x), a, s, &mut out)))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
