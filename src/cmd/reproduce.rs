//! `granavg reproduce luding2001`: the paper's simulations A, B and C and all of its
//! figures, from nothing but granavg's own `simulate` and `average`.
//!
//! Stages, each a named step below:
//! 1. `simulate_run`: couette-A/B/C to 240 s, concurrently, one worker each (a run is a
//!    long serial chain of steps; three runs on two cores keep both busy);
//! 2. `average_run`: the `average` verb itself, from its command line, on each run's
//!    dumps, in 150 rings (and 50 and 300 for run B's fabric figure);
//! 3. `count_particles`: counts and ν̄ from the last averaged snapshot, read back by the
//!    readers;
//! 4. the library's `Reproduction`: fits, findings, figures, `summary.json`, README.

use crate::cli::{Cli, Command, ReproduceArgs};
use anyhow::{anyhow, bail, Context, Result};
use clap::Parser;
use granavg::model::Snapshot;
use granavg::reproduction::cell_picture;
use granavg::reproduction::luding2001::{self, PackingState, Reproduction, RunData, Setup};
use granavg::reproduction::profile::Profile;
use granavg_readers::{FileSet, InputScript, Kind, ReadOptions, SnapshotStream};
use granavg_sim::runner::run_to_dir;
use granavg_sim::{builtin, Scene, Simulation};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The paper's averaging and fitting choices.
const RINGS: usize = 150;
const OTHER_RINGS: [usize; 2] = [50, 300];
const D_TILDE: f64 = 8e-3;
const FIT_RANGE: (f64, f64) = (0.25, 8.1);
/// The marker that says a run folder is complete, and for which scene.
const COMPLETE: &str = "reproduce-complete.toml";
/// How long the run took when it was simulated, kept for reuse.
const TIMING: &str = "reproduce-timing.json";

struct Job {
    name: String,
    scene: Scene,
    dir: PathBuf,
}

struct SimOutcome {
    seconds: f64,
    rate: f64,
    reused: bool,
}

pub fn run(args: &ReproduceArgs) -> Result<()> {
    if args.paper != "luding2001" {
        crate::cli::usage!(
            "reproduce {}: unknown paper (known: luding2001)",
            args.paper
        );
    }
    let start = Instant::now();
    let mut names: Vec<String> = args
        .runs
        .split(',')
        .map(|s| s.trim().to_uppercase())
        .collect();
    for n in &names {
        if !["A", "B", "C"].contains(&n.as_str()) {
            crate::cli::usage!("--runs {}: `{n}` is not one of A, B, C", args.runs);
        }
    }
    // In the paper's order, of rising density, whatever the order given: the findings'
    // trends compare the runs from A to C (probe 15: `--runs C,B,A` reversed them). A run
    // named twice would simulate twice into one folder.
    names.sort();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        crate::cli::usage!("--runs {}: run {} is named twice", args.runs, w[0]);
    }
    if !(args.dump_every.is_finite() && args.dump_every > 0.0) {
        crate::cli::usage!("--dump-every {}: expected a positive time", args.dump_every);
    }
    let say = |s: String| {
        if !args.quiet {
            eprintln!("{s}");
        }
    };

    let mut jobs = Vec::new();
    for n in &names {
        let scene_name = format!("couette-{n}");
        let mut scene = builtin::scene(&scene_name)
            .with_context(|| format!("{scene_name}: not a built-in scene"))?;
        if let Some(t) = args.t_end {
            scene.scene.t_end = t;
        }
        jobs.push(Job {
            name: n.clone(),
            scene,
            dir: args.work.join(&scene_name),
        });
    }
    let t_end = jobs[0].scene.scene.t_end;
    let t_min = args.t_min.unwrap_or(180.0);
    let t_max = args.t_max.unwrap_or(239.0);
    if !(0.0 <= t_min && t_min <= t_max && t_max <= t_end) {
        crate::cli::usage!("averaging window {t_min}..{t_max} s: expected 0 <= t-min <= t-max <= t-end = {t_end} s");
    }
    for j in &mut jobs {
        // Only the window is written: the dumps before it are never averaged.
        j.scene.output.start = t_min;
        j.scene.output.every = args.dump_every;
    }
    let setup = setup(&jobs[0].scene, t_end, (t_min, t_max))?;

    // 1. simulate.
    let cores = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if cores == 0 {
        crate::cli::usage!("--threads 0: expected a positive integer");
    }
    let per_run = (cores / jobs.len()).max(1);
    say(format!(
        "reproduce luding2001: 1/4 simulate {} to t = {t_end} s into {} ({} worker thread(s) each)",
        names.join(", "),
        args.work.display(),
        per_run
    ));
    let outcomes: Vec<Result<SimOutcome>> = std::thread::scope(|s| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|j| s.spawn(move || simulate_run(j, per_run, args.reuse)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow!("a simulation thread panicked")))
            })
            .collect()
    });
    let mut sims = Vec::new();
    for (j, o) in jobs.iter().zip(outcomes) {
        let o = o.with_context(|| format!("simulating couette-{}", j.name))?;
        say(format!(
            "  couette-{}: {} in {:.0} s ({:.3e} particle-steps/s)",
            j.name,
            if o.reused { "reused" } else { "simulated" },
            o.seconds,
            o.rate
        ));
        sims.push(o);
    }

    // 2. average, 3. count, read back.
    say(format!(
        "reproduce luding2001: 2/4 average t = {t_min}..{t_max} s in {RINGS} rings"
    ));
    let mut runs = Vec::new();
    let mut commands = Vec::new();
    for (j, o) in jobs.iter().zip(&sims) {
        let mut ring_sets = vec![RINGS];
        if j.name == "B" || names.len() == 1 {
            ring_sets.extend(OTHER_RINGS);
        }
        let mut profiles = Vec::new();
        for n in ring_sets {
            let (dir, argv) = average_run(j, &setup, n)?;
            commands.push(argv);
            profiles.push((
                n,
                Profile::read(&dir.join("fields.csv")).map_err(|e| anyhow!(e))?,
            ));
        }
        let snapshots = snapshots_used(&j.dir.join(format!("rings{RINGS}")).join("fields.json"))?;
        let first = last_snapshot(j, t_min)?;
        let last = last_snapshot(j, t_max)?;
        let (n_small, n_large, nu_global) = count_particles(&last, &setup, &j.scene)?;
        let packing = [&first, &last]
            .iter()
            .map(|s| packing_state(s, setup.dt, setup.d_tilde))
            .collect();
        let profile = profiles.remove(0).1;
        runs.push(RunData {
            name: j.name.clone(),
            scene: j.scene.scene.name.clone(),
            n_small,
            n_large,
            nu_global,
            snapshots,
            profile,
            other_rings: profiles,
            packing,
            sim_seconds: o.seconds,
            particle_steps_per_second: o.rate,
            reused: o.reused,
        });
    }

    // 4. the report.
    say(format!(
        "reproduce luding2001: 3/4 fits, findings and figures into {}",
        args.out.display()
    ));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create it", args.out.display()))?;
    let rep = Reproduction::new(setup.clone(), runs).map_err(|e| anyhow!(e))?;
    let mut figures = rep.figures(&args.out).map_err(|e| anyhow!(e))?;
    let pic = jobs.iter().find(|j| j.name == "B").unwrap_or(&jobs[0]);
    let snap = last_snapshot(pic, t_max)?;
    let energy = cell_picture::contact_energy(&snap, setup.k_n, setup.k_t)
        .map_err(|e| anyhow!("{}: {e}", pic.dir.display()))?;
    let fig1 = "fig1_snapshot.svg";
    cell_picture::write(
        &args.out.join(fig1),
        &snap,
        &energy,
        &format!(
            "couette-{} at t = {} s: contact potential energy (light: large)",
            pic.name,
            snapshot_time(&snap, setup.dt)
        ),
        760,
    )
    .map_err(|e| anyhow!(e))?;
    figures.insert(
        0,
        (
            fig1.into(),
            "a snapshot of the cell, disks shaded by contact potential energy (paper Fig. 1)"
                .into(),
        ),
    );

    say("reproduce luding2001: 4/4 summary.json, reproduction.json, README.md".into());
    luding2001::write_json(&args.out.join("summary.json"), &rep.summary_json())
        .map_err(|e| anyhow!(e))?;
    let wall = start.elapsed().as_secs_f64();
    let all_reused = sims.iter().all(|s| s.reused);
    let meta = json!({
        "granavg": env!("CARGO_PKG_VERSION"),
        "command": std::env::args().collect::<Vec<_>>(),
        "wall_time_s": wall,
        "simulations_reused": all_reused,
        "threads": cores,
        "setup": {
            "r_inner": setup.r_inner, "r_outer": setup.r_outer, "omega": setup.omega,
            "d_tilde": setup.d_tilde, "k_n": setup.k_n, "k_n_prime": setup.k_n_prime,
            "k_t": setup.k_t, "mu": setup.mu, "dt": setup.dt, "t_end": setup.t_end,
            "window": [setup.window.0, setup.window.1], "rings": setup.rings,
            "fit_range": [setup.fit_range.0, setup.fit_range.1],
        },
        "runs": rep.runs.iter().zip(&sims).map(|(r, o)| json!({
            "run": r.name, "scene": r.scene, "snapshots_averaged": r.snapshots,
            "packing": r.packing.iter().map(|p| json!({"time": p.time, "contacts_per_particle": p.coordination,
                "mean_overlap_over_d": p.mean_overlap, "max_overlap_over_d": p.max_overlap})).collect::<Vec<_>>(),
            "simulation_seconds": o.seconds, "particle_steps_per_second": o.rate, "reused": o.reused,
        })).collect::<Vec<_>>(),
        "average_commands": commands,
        "findings": rep.findings.iter().map(|f| json!({
            "claim": f.claim, "holds": f.holds, "measured": f.measured, "criterion": f.criterion,
        })).collect::<Vec<_>>(),
    });
    luding2001::write_json(&args.out.join("reproduction.json"), &meta).map_err(|e| anyhow!(e))?;
    let readme = granavg::reproduction::readme::render(&rep, &figures, wall, &commands);
    granavg::output::AtomicFile::write_all(&args.out.join("README.md"), readme.as_bytes())?;
    say(format!(
        "reproduce luding2001: done in {wall:.0} s; {}",
        args.out.join("README.md").display()
    ));
    Ok(())
}

/// The constants of the cell, from the scene itself.
fn setup(scene: &Scene, t_end: f64, window: (f64, f64)) -> Result<Setup> {
    let ring = scene
        .shrinking_ring
        .as_ref()
        .context("the Couette scene has no shrinking ring")?;
    let inner = scene
        .inner_cylinder()
        .context("the Couette scene has no inner wall")?;
    let k_n = scene
        .normal
        .as_ref()
        .and_then(|n| n.k_n)
        .context("the Couette scene has no k_n")?;
    let tang = scene
        .tangential
        .as_ref()
        .context("the Couette scene has no tangential spring")?;
    Ok(Setup {
        r_inner: inner.radius,
        r_outer: ring.to,
        omega: inner.omega,
        d_tilde: D_TILDE,
        k_n_prime: k_n / scene.scene.height,
        k_n,
        k_t: tang.k_t,
        mu: tang.mu,
        dt: scene.scene.dt.context("the Couette scene has no dt")?,
        t_end,
        window,
        rings: RINGS,
        fit_range: FIT_RANGE,
    })
}

/// Step 1: one run, unless `reuse` and its folder is complete for this very scene.
fn simulate_run(job: &Job, threads: usize, reuse: bool) -> Result<SimOutcome> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let mut sim = Simulation::new(&job.scene)?;
        let end = sim.step_of(job.scene.scene.t_end);
        let marker = format!("{}\n# end step {end}\n", sim.resolved_scene().to_toml());
        let marker_path = job.dir.join(COMPLETE);
        if reuse && std::fs::read_to_string(&marker_path).is_ok_and(|m| m == marker) {
            let timing: serde_json::Value = std::fs::read_to_string(job.dir.join(TIMING))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or_default();
            return Ok(SimOutcome {
                seconds: timing["seconds"].as_f64().unwrap_or(f64::NAN),
                rate: timing["particle_steps_per_second"].as_f64().unwrap_or(f64::NAN),
                reused: true,
            });
        }
        // Stale dumps of an earlier, different run would be picked up by the globs.
        if job.dir.exists() {
            for e in std::fs::read_dir(&job.dir)? {
                let e = e?;
                let n = e.file_name().to_string_lossy().to_string();
                if ["dump.", "contacts.", "walls.", "restart", COMPLETE, TIMING]
                    .iter()
                    .any(|p| n.starts_with(p))
                {
                    std::fs::remove_file(e.path())?;
                }
            }
        }
        let stats = run_to_dir(&mut sim, end, &job.dir, false)?;
        // Through a temporary name, as the run's own files (and synced with them under
        // `--sync`): the marker says the run is complete.
        granavg_sim::liggghts_output::write_file(
            &job.dir.join(TIMING),
            &json!({"seconds": stats.seconds, "particle_steps_per_second": stats.particle_steps_per_second()})
                .to_string(),
        )?;
        granavg_sim::liggghts_output::write_file(&marker_path, &marker)?;
        Ok(SimOutcome {
            seconds: stats.seconds,
            rate: stats.particle_steps_per_second(),
            reused: false,
        })
    })
}

/// Step 2: `granavg average` on one run, `rings` rings; returns the output folder and
/// the command line (as a user would type it).
fn average_run(job: &Job, s: &Setup, rings: usize) -> Result<(PathBuf, String)> {
    let d = job.dir.display().to_string();
    let out = job.dir.join(format!("rings{rings}"));
    let mut argv: Vec<String> = vec![
        "granavg".into(),
        "average".into(),
        format!("{d}/dump.*"),
        "--contacts".into(),
        format!("{d}/contacts.*"),
    ];
    if has_files(&job.dir, "walls.")? {
        argv.extend(["--walls".into(), format!("{d}/walls.*")]);
    }
    argv.extend(
        [
            "--input-script",
            &format!("{d}/in.granavg"),
            "--geometry",
            "cylindrical",
            "--center",
            "0,0",
            "--r-min",
            &format!("{}", s.r_inner),
            "--r-max",
            &format!("{}", s.r_outer),
            "--bins",
            &rings.to_string(),
            "--t-min",
            &format!("{}", s.window.0),
            "--t-max",
            &format!("{}", s.window.1),
            "--out",
            &out.display().to_string(),
            "--quiet",
        ]
        .map(String::from),
    );
    let cli = Cli::try_parse_from(&argv).context("the reproduction's own average command line")?;
    let Command::Average(avg) = cli.command else {
        bail!("the reproduction's average command line did not parse as `average`");
    };
    super::average::run(&avg)?;
    let shown = argv
        .iter()
        .map(|a| {
            if a.contains('*') {
                format!("'{a}'")
            } else {
                a.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ");
    Ok((out, shown))
}

fn has_files(dir: &Path, prefix: &str) -> Result<bool> {
    Ok(std::fs::read_dir(dir)?
        .filter_map(|e| e.ok())
        .any(|e| e.file_name().to_string_lossy().starts_with(prefix)))
}

fn snapshots_used(json_path: &Path) -> Result<usize> {
    let text = std::fs::read_to_string(json_path)
        .with_context(|| format!("{}: cannot read it", json_path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not JSON", json_path.display()))?;
    v["snapshots_used"]
        .as_u64()
        .map(|n| n as usize)
        .with_context(|| format!("{}: no snapshots_used", json_path.display()))
}

/// The last snapshot of the averaging window, with its contacts, read back by the readers.
fn last_snapshot(job: &Job, t_max: f64) -> Result<Snapshot> {
    let dt = job.scene.scene.dt.context("no dt")?;
    let every = (job.scene.output.every / dt).round() as u64;
    let start = (job.scene.output.start / dt).round() as u64;
    let max = (t_max / dt + 1e-6).floor() as u64;
    let step = start + (max.saturating_sub(start) / every.max(1)) * every.max(1);
    let file = |p: &str| vec![job.dir.join(format!("{p}.{step}")).display().to_string()];
    let opts = ReadOptions {
        input_script: Some(InputScript::read(job.dir.join("in.granavg"))?),
        ..ReadOptions::default()
    };
    let particles = FileSet::open(&file("dump"), &opts, Some(Kind::Particles))?;
    let contacts =
        FileSet::open(&file("contacts"), &opts, Some(Kind::Contacts))?.contacts(&opts, false)?;
    let walls = if job.dir.join(format!("walls.{step}")).exists() {
        Some(FileSet::open(&file("walls"), &opts, Some(Kind::Walls))?.contacts(&opts, true)?)
    } else {
        None
    };
    let mut stream = SnapshotStream::new(particles.particles(&opts)?, Some(contacts), walls, false);
    let mut snap = Snapshot::default();
    if !stream.next(&mut snap)? {
        bail!("{}/dump.{step}: no snapshot in it", job.dir.display());
    }
    Ok(snap)
}

fn snapshot_time(snap: &Snapshot, dt: f64) -> String {
    format!("{}", snap.time.unwrap_or(snap.timestep as f64 * dt))
}

/// How jammed the packing is: (time, contacts per particle 2·pairs/N, mean and largest
/// overlap in units of d̃), from the pair contacts of one snapshot.
fn packing_state(snap: &Snapshot, dt: f64, d_tilde: f64) -> PackingState {
    let n = snap.particles.len().max(1) as f64;
    let overlaps = snap.contacts.overlap.get().unwrap_or(&[]);
    let mean = overlaps.iter().sum::<f64>() / overlaps.len().max(1) as f64;
    let max = overlaps.iter().fold(0.0f64, |m, d| m.max(*d));
    PackingState {
        time: snap.time.unwrap_or(snap.timestep as f64 * dt),
        coordination: 2.0 * snap.contacts.len() as f64 / n,
        mean_overlap: mean / d_tilde,
        max_overlap: max / d_tilde,
    }
}

/// Step 3: the free small and large disks, and ν̄ with glued disks counted half. Glued
/// disks are the ones centred on a wall circle (free disks cannot get within a radius of
/// it); small and large are told apart by radius.
fn count_particles(snap: &Snapshot, s: &Setup, scene: &Scene) -> Result<(usize, usize, f64)> {
    let radius = snap
        .particles
        .radius
        .get()
        .context("the snapshot has no radii")?;
    let radius_of = |name: &str| {
        scene
            .species
            .iter()
            .find(|sp| sp.name == name)
            .map(|sp| sp.radius)
    };
    let (Some(small), Some(large)) = (radius_of("small"), radius_of("large")) else {
        bail!("the Couette scene has no `small` and `large` species");
    };
    let split = 0.5 * (small + large);
    let (mut n_small, mut n_large, mut area) = (0, 0, 0.0);
    for (x, a) in snap.particles.position.iter().zip(radius) {
        let r = x.x.hypot(x.y);
        let glued = (r - s.r_inner).abs() < 1e-6 || (r - s.r_outer).abs() < 1e-6;
        let disk = std::f64::consts::PI * a * a;
        if glued {
            area += 0.5 * disk;
        } else {
            area += disk;
            if *a < split {
                n_small += 1;
            } else {
                n_large += 1;
            }
        }
    }
    let annulus = std::f64::consts::PI * (s.r_outer.powi(2) - s.r_inner.powi(2));
    Ok((n_small, n_large, area / annulus))
}
