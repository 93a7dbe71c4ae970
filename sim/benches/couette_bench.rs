//! `cargo bench -p granavg-sim`: particle-steps per second on the contract's
//! `couette-bench` scene at 1 and 2 threads (the numbers issue 8 compares with LIGGGHTS:
//! ~4.2e6 on 1 rank, ~6.4e6 on 2).

use granavg_sim::{builtin, Simulation};
use std::time::Instant;

/// CPU seconds of this process (user + system, from /proc/self/stat): on a shared
/// machine the wall clock counts other people's work, the CPU clock only ours.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn main() {
    let steps: u64 = std::env::var("BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5000);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let scene = builtin::scene("couette-bench").unwrap();
            let mut sim = Simulation::new(&scene).unwrap();
            // Let the initial overlaps relax first: the benchmark is the sheared packing.
            sim.advance(2000);
            let start = sim.step();
            let t = Instant::now();
            let c0 = cpu_seconds();
            sim.advance(steps);
            let secs = t.elapsed().as_secs_f64();
            let cpu = cpu_seconds() - c0;
            assert_eq!(sim.step() - start, steps, "step count");
            let rate = steps as f64 * sim.particle_count() as f64 / secs;
            let [i, r, p, g] = sim.phase_seconds();
            println!(
                "couette-bench, {threads} thread(s): {steps} steps of {} particles in {secs:.3} s ({} pairs, {} rebuilds; integrate {i:.3} s, rebuild {r:.3} s, pairs {p:.3} s, gather {g:.3} s)",
                sim.particle_count(),
                sim.pair_count(),
                sim.rebuilds()
            );
            // Per CPU-second of each thread: what the rate would be on otherwise idle cores.
            let per_cpu = steps as f64 * sim.particle_count() as f64 / (cpu / threads as f64).max(1e-9);
            println!("particle-steps per CPU-second per thread x threads: {per_cpu:.4e}");
            println!("particle-steps/s: {rate:.4e}");
        });
    }
}
