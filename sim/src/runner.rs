//! Running a scene into an output folder, with a progress bar.

use crate::liggghts_output::{
    contact_file, input_fragment, particle_file, wall_file, write_bytes, write_file, write_snapshot,
};
use crate::{SimError, Simulation};
use granavg_model::Snapshot;
use granavg_readers::lammps::DumpWriter;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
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
///
/// Before anything is written, the files of the names a run writes that an earlier run
/// left in `out` are removed ([`clear_earlier_outputs`]), so the folder never mixes two
/// runs. A run that fails (a particle's state no longer finite, a write error) removes
/// every file it wrote, so nothing left in `out` looks like a complete run.
pub fn run_to_dir(
    sim: &mut Simulation,
    end: u64,
    out: &Path,
    progress: bool,
) -> Result<RunStats, SimError> {
    std::fs::create_dir_all(out).map_err(|e| SimError::io(out, e))?;
    clear_earlier_outputs(out, sim.step())?;
    let mut written = Vec::new();
    let result = run_writing(sim, end, out, progress, &mut written);
    if result.is_err() {
        for p in written.iter().chain(&temporary_names(out)) {
            let _ = std::fs::remove_file(p);
        }
    }
    result
}

fn run_writing(
    sim: &mut Simulation,
    end: u64,
    out: &Path,
    progress: bool,
    written: &mut Vec<PathBuf>,
) -> Result<RunStats, SimError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| SimError::io(p.clone(), e)
    };
    let scene_path = out.join(SCENE_FILE);
    written.push(scene_path.clone());
    write_file(&scene_path, &sim.resolved_scene().to_toml()).map_err(io(&scene_path))?;
    let every = sim.step_of(sim.scene().output.every).max(1);
    // LIGGGHTS writes wall contacts only for its wall fixes: a scene without walls gets no
    // walls files (they would be empty) and no wall compute.
    let walls = sim
        .scene()
        .walls
        .as_ref()
        .is_some_and(|w| !w.cylinder.is_empty() || !w.plane.is_empty());
    let frag = out.join(FRAGMENT_FILE);
    let mut first = Snapshot::default();
    sim.snapshot(&mut first);
    written.push(frag.clone());
    write_file(
        &frag,
        &input_fragment(
            every,
            sim.dt(),
            &DumpWriter::<Vec<u8>>::columns(&first),
            walls,
        ),
    )
    .map_err(io(&frag))?;
    let restart_every = sim
        .scene()
        .output
        .restart_every
        .map(|t| sim.step_of(t).max(1));
    let restart_path = out.join(RESTART_FILE);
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
    let mut stepping = 0.0;
    if start_step == 0 && sim.is_output_step(0) {
        sim.snapshot(&mut snap);
        write_snapshot_noted(out, &snap, &mut buf, walls, written)?;
        snapshots += 1;
    }
    while sim.step() < end {
        let mut next = sim.next_output(end);
        if let Some(r) = restart_every {
            next = next.min((sim.step() / r + 1) * r);
        }
        // Advance in blocks so the bar moves; each block ends with the one pass over the
        // particles that stops a run gone non-finite.
        while sim.step() < next {
            let block = (next - sim.step()).min(2000);
            let t = Instant::now();
            let checked = sim.advance_checked(block);
            stepping += t.elapsed().as_secs_f64();
            if let Err(e) = checked {
                bar.finish_and_clear();
                return Err(e);
            }
            bar.inc(block);
        }
        if sim.is_output_step(sim.step()) || sim.step() == end {
            sim.snapshot(&mut snap);
            write_snapshot_noted(out, &snap, &mut buf, walls, written)?;
            snapshots += 1;
        }
        if restart_every.is_some_and(|r| sim.step() % r == 0) {
            written.push(restart_path.clone());
            write_bytes(&restart_path, &sim.save()).map_err(io(&restart_path))?;
        }
    }
    written.push(restart_path.clone());
    write_bytes(&restart_path, &sim.save()).map_err(io(&restart_path))?;
    bar.finish_and_clear();
    Ok(RunStats {
        steps: sim.step() - start_step,
        particles: sim.particle_count(),
        seconds: stepping,
        snapshots,
    })
}

/// Removes from `dir` what an earlier run of these names left: the snapshots of steps
/// after `start_step` (all of them for a new run; a run resumed at `start_step` keeps the
/// snapshots up to it, the part of the run it continues), the resolved scene, the
/// input-script fragment, the restart file and half-written temporary files. Nothing of
/// another name is touched.
pub fn clear_earlier_outputs(dir: &Path, start_step: u64) -> Result<(), SimError> {
    let entries = std::fs::read_dir(dir).map_err(|e| SimError::io(dir, e))?;
    let mut earlier = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| SimError::io(dir, e))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let ours = match snapshot_step(name) {
            Some(step) => step > start_step || (start_step == 0 && step == 0),
            None => FIXED_NAMES.contains(&name) || TEMPORARY_NAMES.contains(&name),
        };
        if ours {
            earlier.push(entry.path());
        }
    }
    earlier.sort();
    for path in earlier {
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
            return Err(SimError::io(
                &path,
                "a folder is in the way of the simulation's output",
            ));
        }
        std::fs::remove_file(&path).map_err(|e| {
            SimError::io(&path, format!("cannot remove an earlier run's output: {e}"))
        })?;
    }
    Ok(())
}

const SCENE_FILE: &str = "scene.toml";
const FRAGMENT_FILE: &str = "in.granavg";
const RESTART_FILE: &str = "restart.bin";
const FIXED_NAMES: &[&str] = &[SCENE_FILE, FRAGMENT_FILE, RESTART_FILE];
/// What [`write_bytes`] writes before it renames (`Path::with_extension("partial")` of
/// every name above).
const TEMPORARY_NAMES: &[&str] = &[
    "dump.partial",
    "contacts.partial",
    "walls.partial",
    "scene.partial",
    "in.partial",
    "restart.partial",
];

fn temporary_names(dir: &Path) -> Vec<PathBuf> {
    TEMPORARY_NAMES.iter().map(|n| dir.join(n)).collect()
}

/// The step of `dump.<step>`, `contacts.<step>` or `walls.<step>`: the names the run's
/// snapshots have, digits only (`dump.100.gz` is not one of them).
fn snapshot_step(name: &str) -> Option<u64> {
    let (stem, step) = name.split_once('.')?;
    if !matches!(stem, "dump" | "contacts" | "walls")
        || step.is_empty()
        || !step.bytes().all(|b| b.is_ascii_digit())
    {
        return None;
    }
    step.parse().ok()
}

/// Writes one snapshot's three files, noting them as this run's before they exist.
fn write_snapshot_noted(
    dir: &Path,
    snap: &Snapshot,
    buf: &mut Vec<u8>,
    walls: bool,
    written: &mut Vec<PathBuf>,
) -> Result<(), SimError> {
    let step = snap.timestep;
    written.extend([particle_file(dir, step), contact_file(dir, step)]);
    if walls {
        written.push(wall_file(dir, step));
    }
    write_snapshot(dir, snap, buf, walls).map_err(|e| SimError::io(dir, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapshot_names_are_digits_after_the_three_stems() {
        assert_eq!(snapshot_step("dump.5000"), Some(5000));
        assert_eq!(snapshot_step("contacts.0"), Some(0));
        assert_eq!(snapshot_step("walls.20000"), Some(20000));
        for other in [
            "dump.5000.gz",
            "dump.",
            "dump.x1",
            "mydump.5",
            "dump",
            "fields.csv",
        ] {
            assert_eq!(snapshot_step(other), None, "{other}");
        }
    }
}
