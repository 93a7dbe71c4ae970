//! `granavg simulate`: run a built-in scene or a scene file into an output folder.

use crate::cli::SimulateArgs;
use anyhow::{Context, Result};
use granavg_sim::builtin::{self, SCENES};
use granavg_sim::runner::run_to_dir;
use granavg_sim::Simulation;
use std::io::Write;

pub fn run(args: SimulateArgs) -> Result<()> {
    if args.list {
        let mut out = std::io::stdout().lock();
        for (name, description) in SCENES {
            writeln!(out, "{name}  {description}")?;
        }
        return Ok(());
    }
    let (Some(name), Some(out)) = (args.scene.as_deref(), args.out.as_deref()) else {
        crate::cli::usage!("granavg simulate needs a SCENE and --out DIR (or --list)");
    };
    if let Some(t) = args.t_end {
        if !(t.is_finite() && t >= 0.0) {
            crate::cli::usage!("--t-end {t}: expected a finite time >= 0");
        }
    }
    // 0 would be rayon's "all cores", which is what leaving the flag out means.
    if args.threads == Some(0) {
        crate::cli::usage!("--threads 0: expected a positive integer");
    }
    let mut scene = builtin::load(name)?;
    // A scene file's errors name the file, not the scene's own name (which may well be a
    // built-in's, copied from `scene.toml`).
    let from_file = builtin::scene(name).is_none();
    let named = |e: granavg_sim::SimError| {
        if from_file {
            e.in_file(name)
        } else {
            e
        }
    };
    if let Some(t) = args.t_end {
        scene.scene.t_end = t;
    }
    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    pool.install(|| -> Result<()> {
        let mut sim = match &args.restart {
            Some(path) => {
                let bytes = std::fs::read(path)
                    .with_context(|| format!("{}: cannot read the restart file", path.display()))?;
                Simulation::resume(&scene, &bytes, path).map_err(named)?
            }
            None => Simulation::new(&scene).map_err(named)?,
        };
        for w in sim.warnings() {
            eprintln!("warning: {w}");
        }
        let mut end = sim.step_of(scene.scene.t_end);
        if let Some(n) = args.steps {
            end = end.min(sim.step() + n);
            if args.t_end.is_none() {
                end = sim.step() + n;
            }
        }
        let stats = run_to_dir(&mut sim, end, out, !args.quiet).map_err(named)?;
        let mut o = std::io::stdout().lock();
        if !args.quiet {
            writeln!(
                o,
                "{}: {} particles, {} steps of {:e} s to t = {} s, {} snapshots in {}",
                scene.scene.name,
                stats.particles,
                stats.steps,
                sim.dt(),
                sim.time(),
                stats.snapshots,
                out.display()
            )?;
        }
        if std::env::var_os("GRANAVG_SIM_PROFILE").is_some() {
            let [i, r, p, g] = sim.phase_seconds();
            writeln!(
                o,
                "phases: integrate {i:.3} s, rebuild {r:.3} s ({} rebuilds), pairs {p:.3} s ({} pairs), gather {g:.3} s",
                sim.rebuilds(),
                sim.pair_count()
            )?;
        }
        writeln!(o, "particle-steps/s: {:.4e}", stats.particle_steps_per_second())?;
        Ok(())
    })
}
