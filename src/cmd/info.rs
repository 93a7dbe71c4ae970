//! `granavg info [--json] FILES...`: what each file is, snapshot by snapshot, and what
//! every column was understood as.

use crate::cli::InfoArgs;
use anyhow::Result;
use granavg_model::{Partner, SimBox, Snapshot};
use granavg_readers::file_set::expand;
use granavg_readers::format::{Kind, Open};
use granavg_readers::pieces;
use granavg_readers::{ColumnInfo, ContactSnapshot, FileSet, ReadOptions, SnapshotStream};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Serialize)]
struct SnapshotInfo {
    timestep: u64,
    time: Option<f64>,
    count: usize,
    /// Of a contact file, once matched to the particles of the same TIMESTEP: how many of
    /// `count` join two particles, how many a particle and a wall, and how many rows of the
    /// file the reader left out (YADE interactions with a body it cannot place).
    #[serde(skip_serializing_if = "Option::is_none")]
    particle_particle: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    particle_wall: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    left_out: Option<usize>,
}

#[derive(Serialize)]
struct FileInfo {
    path: String,
    format: &'static str,
    kind: Kind,
    snapshots: Vec<SnapshotInfo>,
    columns: Vec<ColumnInfo>,
    /// Of a particle file: the axes its last snapshot's box is periodic along (`xz`).
    #[serde(skip_serializing_if = "Option::is_none")]
    periodic: Option<String>,
}

#[derive(Serialize)]
struct Report<'a> {
    files: &'a [FileInfo],
    /// Where the times of snapshots without one of their own come from (the input script's
    /// `timestep`), where they come from anywhere.
    #[serde(skip_serializing_if = "Option::is_none")]
    times_from: Option<String>,
}

/// Gives the snapshots without a time of their own the input script's, as `average` does
/// (probe 15: `info --input-script` promised it and gave none); what gave them, where any.
fn script_times(files: &mut [FileInfo], opts: &ReadOptions) -> Option<String> {
    let script = opts.input_script.as_ref()?;
    let t = match script.dt() {
        Ok(Some(t)) => t,
        Ok(None) => return None,
        Err(why) => {
            if files
                .iter()
                .any(|f| f.snapshots.iter().any(|s| s.time.is_none()))
            {
                eprintln!("warning: {why}");
            }
            return None;
        }
    };
    let mut any = false;
    for s in files.iter_mut().flat_map(|f| f.snapshots.iter_mut()) {
        if s.time.is_none() {
            s.time = Some(t.time_of(s.timestep));
            any = true;
        }
    }
    any.then(|| t.describe())
}

/// Describes one file by streaming through it.
fn describe(path: PathBuf, opts: &ReadOptions) -> Result<FileInfo> {
    let set = FileSet::from_paths(vec![path.clone()], opts, None)?;
    let format = set.format;
    let mut snapshots = Vec::new();
    let mut periodic = None;
    let (kind, columns) = match format.open {
        Open::Particles(_) => {
            let mut r = set.particles(opts)?;
            let mut snap = Snapshot::default();
            while r.next(&mut snap)? {
                let axes = SimBox::axis_letters(snap.sim_box.periodic());
                periodic = Some(axes);
                snapshots.push(SnapshotInfo {
                    timestep: snap.timestep,
                    time: snap.time,
                    count: snap.particles.len(),
                    particle_particle: None,
                    particle_wall: None,
                    left_out: None,
                });
            }
            for w in r.notes() {
                eprintln!("warning: {w}");
            }
            (Kind::Particles, r.columns().to_vec())
        }
        Open::Contacts(_) => {
            let mut r = set.contacts(opts, false)?;
            let mut frame = ContactSnapshot::default();
            while r.next(&mut frame)? {
                snapshots.push(SnapshotInfo {
                    timestep: frame.timestep,
                    time: frame.time,
                    count: frame.contacts.len(),
                    particle_particle: None,
                    particle_wall: None,
                    left_out: None,
                });
            }
            let kind = if r.is_wall() {
                Kind::Walls
            } else {
                Kind::Contacts
            };
            (kind, r.columns().to_vec())
        }
    };
    Ok(FileInfo {
        path: path.to_string_lossy().into_owned(),
        format: format.name,
        kind,
        snapshots,
        columns,
        periodic: periodic.filter(|a| !a.is_empty()),
    })
}

/// [`describe`], or for a file of bare rows (another rank's piece of a per-processor dump
/// local, whose header LAMMPS writes into rank 0's file only) its rows under the header of
/// the file among `all` that carries it.
fn describe_piece(path: &Path, all: &[PathBuf], opts: &ReadOptions) -> Result<FileInfo> {
    let described = describe(path.to_path_buf(), opts);
    if described.is_ok() {
        return described;
    }
    let head = granavg_readers::Source::head(path, granavg_readers::format::HEAD_BYTES)?;
    let header = all.iter().find(|h| {
        pieces::is_bare_rows(&head)
            && pieces::one_digit_run_apart(h, path)
            && granavg_readers::Source::head(h, 64).is_ok_and(|b| !pieces::is_bare_rows(&b))
    });
    let Some(header) = header else {
        return described;
    };
    let alone = describe(header.clone(), opts)?;
    let both = FileSet::from_paths(vec![header.clone(), path.to_path_buf()], opts, None)?;
    let mut r = both.contacts(opts, false)?;
    let mut frame = ContactSnapshot::default();
    let mut snapshots = Vec::new();
    while r.next(&mut frame)? {
        let before = alone
            .snapshots
            .get(snapshots.len())
            .map_or(0, |s: &SnapshotInfo| s.count);
        snapshots.push(SnapshotInfo {
            timestep: frame.timestep,
            time: frame.time,
            count: frame.contacts.len() - before,
            particle_particle: None,
            particle_wall: None,
            left_out: None,
        });
    }
    Ok(FileInfo {
        path: path.to_string_lossy().into_owned(),
        snapshots,
        ..alone
    })
}

/// Files of one kind split into series that could each be one run's output: sorted by
/// their first TIMESTEP, a file joins the first series of its format that ends before it
/// begins. So one
/// run's one-snapshot files given in any order form one series, and several files that
/// each hold the same snapshots (one run dumped twice) stay apart.
fn series(files: &[FileInfo], kind: Kind) -> Vec<Vec<&FileInfo>> {
    let mut of_kind: Vec<&FileInfo> = files
        .iter()
        .filter(|f| f.kind == kind && !f.snapshots.is_empty())
        .collect();
    of_kind.sort_by_key(|f| f.snapshots[0].timestep);
    let mut groups: Vec<Vec<&FileInfo>> = Vec::new();
    for f in of_kind {
        let first = f.snapshots[0].timestep;
        // Files of other formats are other runs' (or other writers'): never one series.
        let ends_before = |g: &&mut Vec<&FileInfo>| {
            g.last().is_some_and(|l| {
                l.format == f.format && l.snapshots.last().is_some_and(|s| s.timestep < first)
            })
        };
        // Other MPI ranks' pieces of the same snapshots (`dump ... %`): one series.
        let piece_of = |g: &&mut Vec<&FileInfo>| {
            g.last().is_some_and(|l| {
                l.format == f.format
                    && pieces::one_digit_run_apart(Path::new(&l.path), Path::new(&f.path))
                    && l.snapshots
                        .iter()
                        .map(|s| s.timestep)
                        .eq(f.snapshots.iter().map(|s| s.timestep))
            })
        };
        if let Some(g) = groups.iter_mut().find(piece_of) {
            g.push(f);
            continue;
        }
        match groups.iter_mut().find(ends_before) {
            Some(g) => g.push(f),
            None => groups.push(vec![f]),
        }
    }
    groups
}

fn timesteps<'a>(g: &'a [&FileInfo]) -> impl Iterator<Item = u64> + 'a {
    g.iter()
        .flat_map(|f| f.snapshots.iter().map(|s| s.timestep))
}

fn paths(g: &[&FileInfo]) -> Vec<PathBuf> {
    g.iter().map(|f| PathBuf::from(&f.path)).collect()
}

/// Checks contact and wall files against the particle files of the same TIMESTEPs: known
/// ids and the same box. Each particle series is checked against each contact (wall) series
/// it shares a TIMESTEP with; files that share none are unrelated and only described. A
/// matched contact snapshot then counts what `average` reads of it: its contacts with
/// particles and with walls, and the rows left out (a YADE interaction file counts its
/// rows before matching, and only the spheres say which endpoints are spheres).
fn cross_check(files: &mut [FileInfo], opts: &ReadOptions) -> Result<()> {
    let mut pairs = Vec::new();
    let particles = series(files, Kind::Particles);
    for (kind, wall) in [(Kind::Contacts, false), (Kind::Walls, true)] {
        for c in series(files, kind) {
            let c_steps: std::collections::HashSet<u64> = timesteps(&c).collect();
            for p in &particles {
                if timesteps(p).any(|t| c_steps.contains(&t)) {
                    pairs.push((paths(p), paths(&c), kind, wall));
                }
            }
        }
    }
    for (p, c, kind, wall) in pairs {
        let ps = FileSet::from_paths(p, opts, Some(Kind::Particles))?.particles(opts)?;
        let cs = FileSet::from_paths(c.clone(), opts, Some(kind))?.contacts(opts, wall)?;
        let (contacts, walls) = if wall {
            (None, Some(cs))
        } else {
            (Some(cs), None)
        };
        let firsts: std::collections::HashSet<_> = c.iter().map(|p| p.as_path()).collect();
        let pieced = firsts.len() < c.len()
            || c.iter().any(|p| c.iter().any(|q| pieces::one_digit_run_apart(p, q) && {
                let (a, b) = (files.iter().find(|f| Path::new(&f.path) == p), files.iter().find(|f| Path::new(&f.path) == q));
                matches!((a, b), (Some(a), Some(b)) if a.snapshots.first().map(|s| s.timestep) == b.snapshots.first().map(|s| s.timestep))
            }));
        let mut stream = SnapshotStream::new(ps, contacts, walls, true);
        let mut snap = Snapshot::default();
        while stream.next(&mut snap)? {
            let left = stream.left_out()[wall as usize];
            let list = if wall { &snap.walls } else { &snap.contacts };
            // The counts of a snapshot merged from several ranks' files belong to none of
            // them: each file keeps its own.
            let found = files
                .iter_mut()
                .filter(|_| !pieced)
                .filter(|f| {
                    f.kind == kind
                        && c.iter()
                            .any(|p| p.as_path() == std::path::Path::new(&f.path))
                })
                .flat_map(|f| f.snapshots.iter_mut())
                .find(|s| s.timestep == snap.timestep && s.particle_particle.is_none());
            if let Some(s) = found {
                let walls = list
                    .partner
                    .iter()
                    .filter(|p| matches!(p, Partner::Wall(_)))
                    .count();
                s.count = list.len();
                s.particle_particle = Some(list.len() - walls);
                s.particle_wall = Some(walls);
                s.left_out = Some(left);
            }
        }
        for w in stream.warnings() {
            eprintln!("warning: {w}");
        }
    }
    Ok(())
}

fn print_text(out: &mut impl Write, files: &[FileInfo]) -> std::io::Result<()> {
    for f in files {
        writeln!(
            out,
            "{}: {} ({}), {} snapshot{}",
            f.path,
            f.format,
            f.kind,
            f.snapshots.len(),
            if f.snapshots.len() == 1 { "" } else { "s" }
        )?;
        let what = match f.kind {
            Kind::Particles => "particles",
            Kind::Contacts | Kind::Walls => "contacts",
        };
        for s in &f.snapshots {
            let split = match (s.particle_particle, s.particle_wall, s.left_out) {
                (Some(pp), Some(pw), Some(0)) => {
                    format!(" ({pp} particle–particle, {pw} particle–wall)")
                }
                (Some(pp), Some(pw), Some(l)) => {
                    format!(" ({pp} particle–particle, {pw} particle–wall; {l} rows left out)")
                }
                _ => String::new(),
            };
            match s.time {
                Some(t) => writeln!(
                    out,
                    "  TIMESTEP {:<12} time {:<14e} {} {what}{split}",
                    s.timestep, t, s.count
                )?,
                None => writeln!(
                    out,
                    "  TIMESTEP {:<12} {} {what}{split}",
                    s.timestep, s.count
                )?,
            }
        }
        if let Some(axes) = &f.periodic {
            writeln!(out, "  periodic along {axes}")?;
        }
        writeln!(out, "  columns:")?;
        let w = f.columns.iter().map(|c| c.name.len()).max().unwrap_or(0);
        for c in &f.columns {
            writeln!(out, "  {:>4} {:<w$}  {}", c.index, c.name, c.meaning)?;
        }
    }
    Ok(())
}

/// Runs `granavg info`.
/// The files of `patterns` as `average` would take them: each glob's files of one format
/// in TIMESTEP order (`dump.2500` before `dump.10000`), not in the order of their names;
/// a glob whose files `average` could not take as one input keeps the order of the names,
/// so that each is still described.
fn in_timestep_order(patterns: &[String], opts: &ReadOptions) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in patterns {
        let matched = expand(std::slice::from_ref(p))?;
        if matched.len() < 2 {
            out.extend(matched);
            continue;
        }
        match FileSet::from_paths(matched.clone(), opts, None) {
            Ok(set) if set.files.len() == matched.len() => {
                out.extend(set.files.into_iter().map(|(path, _)| path));
            }
            _ => out.extend(matched),
        }
    }
    Ok(out)
}

pub fn run(args: &InfoArgs) -> Result<()> {
    let opts = super::input::read_options(&args.input)?;
    let mut files = Vec::new();
    let paths = in_timestep_order(&args.files, &opts)?;
    // A file that cannot be described (a contact file whose columns nothing says) is the one
    // error line; in text the other files are still described, as that is what `info` is
    // for. `--json` stays all or nothing: a report without one of the files asked for would
    // read as complete.
    let mut failed = None;
    for path in &paths {
        match describe_piece(path, &paths, &opts) {
            Ok(f) => files.push(f),
            Err(e) if !args.json => {
                failed.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    // The counts of what `average` reads come from the cross-check; a mismatch between
    // files (ids, box) is one error line after every file's description, not in place of
    // them.
    let checked = match failed {
        Some(e) => Err(e),
        None => cross_check(&mut files, &opts),
    };
    for f in &files {
        // A run continued from a restart into the same dump writes its first step again;
        // `average` refuses that (it would count the step twice), so `info` says it too.
        for (i, w) in f.snapshots.windows(2).enumerate() {
            if w[0].timestep == w[1].timestep {
                eprintln!(
                    "warning: {}: TIMESTEP {} appears twice (snapshots {} and {}): `average` refuses this; remove one of the two snapshots",
                    f.path,
                    w[0].timestep,
                    i + 1,
                    i + 2
                );
            }
        }
    }
    let times_from = script_times(&mut files, &opts);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        let report = Report {
            files: &files,
            times_from,
        };
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &files)?;
        if let Some(from) = times_from {
            writeln!(out, "times of snapshots without their own: {from}")?;
        }
    }
    out.flush()?;
    checked
}
