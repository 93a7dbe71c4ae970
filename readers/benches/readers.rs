//! Parsing throughput of the LAMMPS-family readers on a large, real-shaped snapshot:
//! 27k particles (`dump custom`, 19 columns) and 85k contacts (`pair/gran/local`, 35
//! columns), numbers in `%g`-like 6-digit form as LIGGGHTS writes them, and the contacts also
//! with 17 significant digits (`%.17g`, as `bench/make_big_snapshot.sh` writes them).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use granavg_model::Snapshot;
use granavg_readers::lammps::{DumpCustomReader, DumpLocalReader, PAIR_GRAN_LOCAL_KEYWORDS};
use granavg_readers::{ContactReader, ContactSnapshot, ParticleReader, ReadOptions, Source};
use std::fmt::Write;

const PARTICLES: usize = 27_000;
const CONTACTS: usize = 85_000;
const SNAPSHOTS: usize = 2;

/// A deterministic pseudo-random number in [0, 1).
fn rnd(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn particle_dump() -> Vec<u8> {
    let mut s = String::new();
    let mut st = 1u64;
    for t in 0..SNAPSHOTS {
        let _ = write!(s, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{PARTICLES}\nITEM: BOX BOUNDS pp pp pp\n0 0.1\n0 0.1\n0 0.1\nITEM: ATOMS id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius mass \n", t * 1000);
        for i in 0..PARTICLES {
            let _ = write!(s, "{} 1", PARTICLES - i);
            for _ in 0..3 {
                let _ = write!(s, " {:.5e}", 0.1 * rnd(&mut st));
            }
            s.push_str(" 0 -1 0");
            for _ in 0..9 {
                let _ = write!(s, " {:.5e}", rnd(&mut st) - 0.5);
            }
            s.push_str(" 0.001 1.0472e-05\n");
        }
    }
    s.into_bytes()
}

/// `prec` digits after the point: 5 as `%g` writes, 16 for the 17 significant digits of `%.17g`.
fn contact_dump(prec: usize) -> Vec<u8> {
    let mut s = String::new();
    let mut st = 7u64;
    for t in 0..SNAPSHOTS {
        let _ = write!(s, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ENTRIES\n{CONTACTS}\nITEM: BOX BOUNDS pp pp pp\n0 0.1\n0 0.1\n0 0.1\nITEM: ENTRIES", t * 1000);
        for k in 1..=35 {
            let _ = write!(s, " c_cpgl[{k}]");
        }
        s.push('\n');
        for i in 0..CONTACTS {
            for _ in 0..12 {
                let _ = write!(s, "{:.*e} ", prec, rnd(&mut st));
            }
            let _ = write!(s, "{} {} 0 ", i % PARTICLES + 1, (i * 7) % PARTICLES + 1);
            for _ in 0..20 {
                let _ = write!(s, "{:.*e} ", prec, rnd(&mut st) - 0.5);
            }
            s.push('\n');
        }
    }
    s.into_bytes()
}

fn bench(c: &mut Criterion) {
    let p = particle_dump();
    let k = contact_dump(5);
    let k17 = contact_dump(16);
    let mut g = c.benchmark_group("readers");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(p.len() as u64));
    g.bench_function("dump_custom", |b| {
        let mut snap = Snapshot::default();
        b.iter(|| {
            let mut r = DumpCustomReader::new(
                Source::from_bytes("bench", p.clone()),
                &ReadOptions::default(),
            );
            let mut n = 0;
            while r.next(&mut snap).unwrap() {
                n += snap.particles.len();
            }
            assert_eq!(n, PARTICLES * SNAPSHOTS, "every particle read");
        })
    });
    g.throughput(Throughput::Bytes(k.len() as u64));
    let opts = ReadOptions {
        liggghts_keywords: Some(PAIR_GRAN_LOCAL_KEYWORDS.into()),
        ..Default::default()
    };
    g.bench_function("dump_local", |b| {
        let mut frame = ContactSnapshot::default();
        b.iter(|| {
            let mut r = DumpLocalReader::new(Source::from_bytes("bench", k.clone()), &opts, false);
            let mut n = 0;
            while r.next(&mut frame).unwrap() {
                n += frame.contacts.len();
            }
            assert_eq!(n, CONTACTS * SNAPSHOTS, "every contact read");
        })
    });
    g.throughput(Throughput::Bytes(k17.len() as u64));
    g.bench_function("dump_local_17_digits", |b| {
        let mut frame = ContactSnapshot::default();
        b.iter(|| {
            let mut r =
                DumpLocalReader::new(Source::from_bytes("bench", k17.clone()), &opts, false);
            let mut n = 0;
            while r.next(&mut frame).unwrap() {
                n += frame.contacts.len();
            }
            assert_eq!(n, CONTACTS * SNAPSHOTS, "every contact read");
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
