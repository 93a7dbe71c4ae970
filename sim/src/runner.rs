//! Running a scene into an output folder, with a progress bar.

use crate::liggghts_output::{input_fragment, write_bytes, write_file, write_snapshot};
use crate::{SimError, Simulation};
use granavg_model::Snapshot;
use granavg_readers::lammps::DumpWriter;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::time::Instant;

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStats {
    pub steps: u64,
    pub particles: usize,
    pub seconds: f64,
    pub snapshots: usize,
}

impl RunStats {
    /// Particle-steps per second of wall time.
    pub fn particle_steps_per_second(&self) -> f64 {
        self.steps as f64 * self.particles as f64 / self.seconds.max(1e-12)
    }
}

/// Runs `sim` to step `end`, writing snapshots, the resolved scene, the input-script
/// fragment and restart files (at `output.restart_every` and at the end) into `out`.
pub fn run_to_dir(
    sim: &mut Simulation,
    end: u64,
    out: &Path,
    progress: bool,
) -> Result<RunStats, SimError> {
    std::fs::create_dir_all(out).map_err(|e| SimError::io(out, e))?;
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| SimError::io(p.clone(), e)
    };
    let scene_path = out.join("scene.toml");
    write_file(&scene_path, &sim.resolved_scene().to_toml()).map_err(io(&scene_path))?;
    let every = sim.step_of(sim.scene().output.every).max(1);
    let frag = out.join("in.granavg");
    let mut first = Snapshot::default();
    sim.snapshot(&mut first);
    write_file(
        &frag,
        &input_fragment(every, &DumpWriter::<Vec<u8>>::columns(&first)),
    )
    .map_err(io(&frag))?;
    let restart_every = sim
        .scene()
        .output
        .restart_every
        .map(|t| sim.step_of(t).max(1));
    let restart_path = out.join("restart.bin");
    let bar = if progress {
        let b = ProgressBar::new(end.saturating_sub(sim.step()));
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps, {elapsed} (eta {eta}) {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let start_step = sim.step();
    let mut snap = Snapshot::default();
    let mut buf = Vec::new();
    let mut snapshots = 0;
    let t0 = Instant::now();
    let mut stepping = 0.0;
    if start_step == 0 && sim.is_output_step(0) {
        sim.snapshot(&mut snap);
        write_snapshot(out, &snap, &mut buf).map_err(io(out))?;
        snapshots += 1;
    }
    while sim.step() < end {
        let mut next = sim.next_output(end);
        if let Some(r) = restart_every {
            next = next.min((sim.step() / r + 1) * r);
        }
        // Advance in blocks so the bar moves.
        while sim.step() < next {
            let block = (next - sim.step()).min(2000);
            let t = Instant::now();
            sim.advance(block);
            stepping += t.elapsed().as_secs_f64();
            bar.inc(block);
        }
        if sim.is_output_step(sim.step()) || sim.step() == end {
            sim.snapshot(&mut snap);
            write_snapshot(out, &snap, &mut buf).map_err(io(out))?;
            snapshots += 1;
        }
        if restart_every.is_some_and(|r| sim.step() % r == 0) {
            write_bytes(&restart_path, &sim.save()).map_err(io(&restart_path))?;
        }
    }
    write_bytes(&restart_path, &sim.save()).map_err(io(&restart_path))?;
    bar.finish_and_clear();
    let _ = t0;
    Ok(RunStats {
        steps: sim.step() - start_step,
        particles: sim.particle_count(),
        seconds: stepping,
        snapshots,
    })
}
