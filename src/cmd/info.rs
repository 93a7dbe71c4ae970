//! `granavg info [--json] FILES...`: what each file is, snapshot by snapshot, and what
//! every column was understood as.

use crate::cli::InfoArgs;
use anyhow::Result;
use granavg_model::Snapshot;
use granavg_readers::file_set::expand;
use granavg_readers::format::{Kind, Open};
use granavg_readers::{ColumnInfo, ContactSnapshot, FileSet, ReadOptions, SnapshotStream};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

#[derive(Serialize)]
struct SnapshotInfo {
    timestep: u64,
    time: Option<f64>,
    count: usize,
}

#[derive(Serialize)]
struct FileInfo {
    path: String,
    format: &'static str,
    kind: Kind,
    snapshots: Vec<SnapshotInfo>,
    columns: Vec<ColumnInfo>,
}

#[derive(Serialize)]
struct Report<'a> {
    files: &'a [FileInfo],
}

/// Describes one file by streaming through it.
fn describe(path: PathBuf, opts: &ReadOptions) -> Result<FileInfo> {
    let set = FileSet::from_paths(vec![path.clone()], opts, None)?;
    let format = set.format;
    let mut snapshots = Vec::new();
    let (kind, columns) = match format.open {
        Open::Particles(_) => {
            let mut r = set.particles(opts)?;
            let mut snap = Snapshot::default();
            while r.next(&mut snap)? {
                snapshots.push(SnapshotInfo {
                    timestep: snap.timestep,
                    time: snap.time,
                    count: snap.particles.len(),
                });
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
    })
}

/// Files of one kind split into series that could each be one run's output: sorted by
/// their first TIMESTEP, a file joins the first series that ends before it begins. So one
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
        let ends_before = |g: &&mut Vec<&FileInfo>| {
            g.last()
                .and_then(|l| l.snapshots.last())
                .is_some_and(|s| s.timestep < first)
        };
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
/// it shares a TIMESTEP with; files that share none are unrelated and only described.
fn cross_check(files: &[FileInfo], opts: &ReadOptions) -> Result<()> {
    let particles = series(files, Kind::Particles);
    for (kind, wall) in [(Kind::Contacts, false), (Kind::Walls, true)] {
        for c in series(files, kind) {
            let c_steps: std::collections::HashSet<u64> = timesteps(&c).collect();
            for p in &particles {
                if !timesteps(p).any(|t| c_steps.contains(&t)) {
                    continue;
                }
                let ps =
                    FileSet::from_paths(paths(p), opts, Some(Kind::Particles))?.particles(opts)?;
                let cs = FileSet::from_paths(paths(&c), opts, Some(kind))?.contacts(opts, wall)?;
                let (contacts, walls) = if wall {
                    (None, Some(cs))
                } else {
                    (Some(cs), None)
                };
                let mut stream = SnapshotStream::new(ps, contacts, walls, true);
                let mut snap = Snapshot::default();
                while stream.next(&mut snap)? {}
            }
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
            match s.time {
                Some(t) => writeln!(
                    out,
                    "  TIMESTEP {:<12} time {:<14e} {} {what}",
                    s.timestep, t, s.count
                )?,
                None => writeln!(out, "  TIMESTEP {:<12} {} {what}", s.timestep, s.count)?,
            }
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
pub fn run(args: &InfoArgs) -> Result<()> {
    let opts = super::input::read_options(&args.input)?;
    let mut files = Vec::new();
    for path in expand(&args.files)? {
        files.push(describe(path, &opts)?);
    }
    // Every file is described first: a mismatch between files (ids, box) is then one error
    // line after the descriptions, not in place of them.
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &Report { files: &files })?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &files)?;
    }
    out.flush()?;
    cross_check(&files, &opts)
}
