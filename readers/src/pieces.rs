//! Snapshots written in pieces, one file per MPI rank (LAMMPS/LIGGGHTS `dump ... %`,
//! `dump_modify nfile N`): the files of one TIMESTEP read side by side and merged into one
//! snapshot.
//!
//! LAMMPS writes a header into every per-rank `dump custom` file, but the header of a
//! per-rank `dump local` only into the file of rank 0 (`DumpLocal::write_header` runs on
//! rank 0 alone): the other ranks' files are bare rows. A bare file takes the header of the
//! file whose name differs from its own in one run of digits (the rank), the file that
//! starts its group.

use crate::error::{ErrorKind, Position, ReadError};
use crate::format::{ContactOpener, ParticleOpener};
use crate::read_options::ReadOptions;
use crate::reader::{ColumnInfo, ContactReader, ContactSnapshot, ParticleReader};
use crate::source::Source;
use granavg_model::{SimBox, Snapshot};
use std::io::Read;
use std::path::{Path, PathBuf};

/// How a file of a [`crate::FileSet`] joins the files before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Piece {
    /// Starts a snapshot (or, for a file of many snapshots, a series of them).
    Start,
    /// Another rank's piece of the same snapshots, with its own header.
    Next,
    /// Another rank's rows of a `dump local` snapshot, without a header.
    Bare,
}

/// Whether `head` (the first bytes of a file) is rows without a header: empty (a rank with
/// no rows), or a first line that starts like a number.
pub fn is_bare_rows(head: &[u8]) -> bool {
    match head.iter().find(|b| !b.is_ascii_whitespace()) {
        None => true,
        Some(b) => b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'),
    }
}

/// Whether the names of `a` and `b` differ in exactly one run of digits (`cdump.500.0` and
/// `cdump.500.3`; not `cdump.500.0` and `cdump.1500.3`).
pub fn one_digit_run_apart(a: &Path, b: &Path) -> bool {
    let (a, b) = (a.to_string_lossy(), b.to_string_lossy());
    let (ra, rb) = (runs(&a), runs(&b));
    ra.len() == rb.len()
        && ra
            .iter()
            .zip(&rb)
            .all(|(x, y)| x.0 == y.0 && (x.0 || x.1 == y.1))
        && ra.iter().zip(&rb).filter(|(x, y)| x.1 != y.1).count() == 1
}

/// The runs of a name: (is digits, text).
fn runs(s: &str) -> Vec<(bool, &str)> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(c) = rest.chars().next() {
        let digit = c.is_ascii_digit();
        let n = rest
            .find(|c: char| c.is_ascii_digit() != digit)
            .unwrap_or(rest.len());
        out.push((digit, &rest[..n]));
        rest = &rest[n..];
    }
    out
}

fn exact_box(a: &SimBox, b: &SimBox) -> bool {
    a.lo == b.lo && a.hi == b.hi && a.tilt == b.tilt && a.boundary == b.boundary
}

fn disagree(path: &Path, t: u64, what: &str, first: &Path) -> ReadError {
    ReadError::at_timestep(
        path,
        t,
        format!(
            "{what} than {} of the same TIMESTEP: files of one TIMESTEP are read as the pieces of one snapshot (one file per MPI rank), which must agree",
            first.display()
        ),
    )
    .with_kind(ErrorKind::Inconsistent)
}

/// Two files of one TIMESTEP whose columns differ in `field`: rank files of one dump have
/// the same columns, so these are more likely two dumps of one run (an acceptance probe
/// gave `dump.x dump.xu`, whose error read "has image where it lacks it ... more than").
fn unlike_columns(path: &Path, t: u64, field: &str, first: &Path) -> ReadError {
    ReadError::at_timestep(
        path,
        t,
        format!(
            "has {field} where {} of the same TIMESTEP has none, or the other way round: files of one TIMESTEP are read as the pieces of one snapshot (one file per MPI rank), which have the same columns; two files with the same particles are two dumps of one run: give one of them",
            first.display()
        ),
    )
    .with_kind(ErrorKind::Inconsistent)
}

/// The pieces of one group of particle files, read side by side.
pub struct ParticlePieces {
    readers: Vec<Box<dyn ParticleReader>>,
    scratch: Snapshot,
    perm: Vec<usize>,
    starts: Vec<usize>,
}

impl ParticlePieces {
    /// Opens `paths`, recycling `old`'s readers.
    pub fn open(
        paths: &[PathBuf],
        open: ParticleOpener,
        opts: &ReadOptions,
        old: Vec<Box<dyn ParticleReader>>,
    ) -> Result<ParticlePieces, ReadError> {
        let mut old: Vec<Option<_>> = old.into_iter().map(Some).collect();
        let mut readers = Vec::with_capacity(paths.len());
        for (k, path) in paths.iter().enumerate() {
            let source = Source::open_with(path, opts.map_files_from)?;
            match old.get_mut(k).and_then(Option::take) {
                Some(mut r) => match r.recycle(source) {
                    None => readers.push(r),
                    Some(s) => readers.push(open(s, opts)?),
                },
                None => readers.push(open(source, opts)?),
            }
        }
        Ok(ParticlePieces {
            readers,
            scratch: Snapshot::default(),
            perm: Vec::new(),
            starts: Vec::new(),
        })
    }

    /// The readers, for the next group to recycle.
    pub fn into_readers(self) -> Vec<Box<dyn ParticleReader>> {
        self.readers
    }

    pub fn first(&self) -> &dyn ParticleReader {
        self.readers[0].as_ref()
    }

    /// The next snapshot of every piece, merged into `snap` and sorted by id.
    pub fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        let single = self.readers.len() == 1;
        let (first, rest) = self.readers.split_at_mut(1);
        let more = first[0].next(snap)?;
        if single {
            return Ok(more);
        }
        let p0 = first[0].path().to_path_buf();
        if !more {
            for r in rest.iter_mut() {
                if r.next(&mut self.scratch)? {
                    return Err(disagree(
                        r.path(),
                        self.scratch.timestep,
                        "has more snapshots",
                        &p0,
                    ));
                }
            }
            return Ok(false);
        }
        self.starts.clear();
        self.starts.push(0);
        for r in rest.iter_mut() {
            self.scratch.clear();
            if !r.next(&mut self.scratch)? || self.scratch.timestep != snap.timestep {
                return Err(disagree(
                    r.path(),
                    snap.timestep,
                    "has other snapshots",
                    &p0,
                ));
            }
            if !exact_box(&self.scratch.sim_box, &snap.sim_box) {
                return Err(disagree(r.path(), snap.timestep, "states another box", &p0));
            }
            if self.scratch.dimension != snap.dimension {
                // `--dimension auto` decides per piece; one piece with depth makes it 3D.
                snap.dimension = granavg_model::Dimension::Three;
            }
            self.starts.push(snap.particles.len());
            snap.particles
                .append(&self.scratch.particles)
                .map_err(|field| unlike_columns(r.path(), snap.timestep, field, &p0))?;
        }
        if snap.particles.sort_by_id(&mut self.perm) {
            let ids = &snap.particles.id;
            if let Some(k) = (1..ids.len()).find(|&k| ids[k] == ids[k - 1]) {
                let piece = |row: usize| self.starts.partition_point(|&s| s <= row) - 1;
                let (a, b) = (piece(self.perm[k - 1]), piece(self.perm[k]));
                let (a, b) = (a.min(b), a.max(b));
                return Err(ReadError::at_timestep(
                    self.readers[b].path(),
                    snap.timestep,
                    format!(
                        "this TIMESTEP appears twice (also in {}, particle id {} in both): files of one TIMESTEP are merged as the pieces of one snapshot (one file per MPI rank) only where their particles are disjoint; these are two copies of the snapshot (a restart written again, or one dump given twice): remove one of them",
                        self.readers[a].path().display(),
                        ids[k]
                    ),
                )
                .with_kind(ErrorKind::Pairing));
            }
        }
        Ok(true)
    }
}

/// The pieces of one group of contact files, read side by side.
pub struct ContactPieces {
    readers: Vec<Box<dyn ContactReader>>,
    /// Per reader: the lines of the header put in front of a bare file (0 for the others).
    header_lines: Vec<u64>,
    scratch: ContactSnapshot,
    /// Whether the group has bare pieces (whose rows hold one snapshot only).
    bare: bool,
    read: usize,
}

impl ContactPieces {
    /// Opens `paths` (their [`Piece`]s in `pieces`), recycling `old`'s readers.
    pub fn open(
        paths: &[PathBuf],
        pieces: &[Piece],
        open: ContactOpener,
        opts: &ReadOptions,
        wall: bool,
        old: Vec<Box<dyn ContactReader>>,
    ) -> Result<ContactPieces, ReadError> {
        let mut old: Vec<Option<_>> = old.into_iter().map(Some).collect();
        let mut readers = Vec::with_capacity(paths.len());
        let mut header_lines = Vec::with_capacity(paths.len());
        for (k, (path, piece)) in paths.iter().zip(pieces).enumerate() {
            let (source, lines) = if *piece == Piece::Bare {
                bare_source(&paths[0], path)?
            } else {
                (Source::open_with(path, opts.map_files_from)?, 0)
            };
            match old.get_mut(k).and_then(Option::take) {
                Some(mut r) => match r.recycle(source, wall) {
                    None => readers.push(r),
                    Some(s) => readers.push(open(s, opts, wall)?),
                },
                None => readers.push(open(source, opts, wall)?),
            }
            header_lines.push(lines);
        }
        Ok(ContactPieces {
            readers,
            bare: header_lines.iter().any(|&l| l > 0),
            header_lines,
            scratch: ContactSnapshot::default(),
            read: 0,
        })
    }

    /// The readers, for the next group to recycle.
    pub fn into_readers(self) -> Vec<Box<dyn ContactReader>> {
        self.readers
    }

    pub fn first_mut(&mut self) -> &mut dyn ContactReader {
        self.readers[0].as_mut()
    }

    pub fn first(&self) -> &dyn ContactReader {
        self.readers[0].as_ref()
    }

    pub fn path(&self) -> &Path {
        self.readers[0].path()
    }

    pub fn columns(&self) -> &[ColumnInfo] {
        self.readers[0].columns()
    }

    /// The next snapshot of every piece, merged into `frame`.
    pub fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        let single = self.readers.len() == 1;
        let (first, rest) = self.readers.split_at_mut(1);
        let more = first[0].next(frame)?;
        if single {
            return Ok(more);
        }
        let p0 = first[0].path().to_path_buf();
        if more && self.bare && self.read > 0 {
            return Err(ReadError::at_timestep(
                &p0,
                frame.timestep,
                "holds more than one snapshot, beside files of rows without a header: LAMMPS writes the header of a per-processor dump local (`%` in the file name) only into rank 0's file, so the other files' rows cannot be split into snapshots; put `*` in the dump file name too (one file per snapshot and rank)",
            )
            .with_kind(ErrorKind::Pairing));
        }
        self.read += 1;
        let header_lines = &self.header_lines;
        for (k, r) in rest.iter_mut().enumerate() {
            self.scratch.clear();
            let got = r.next(&mut self.scratch).map_err(|e| {
                let h = header_lines[k + 1];
                match e.position {
                    Position::Line(l) if h > 0 && l > h && e.path == r.path() => ReadError {
                        position: Position::Line(l - h),
                        ..e
                    },
                    _ => e,
                }
            })?;
            if !more {
                if got {
                    return Err(disagree(
                        r.path(),
                        self.scratch.timestep,
                        "has more snapshots",
                        &p0,
                    ));
                }
                continue;
            }
            if header_lines[k + 1] == 0 {
                // Two files with a header of one TIMESTEP are not the ranks of one dump
                // local, which has a header in rank 0's file only.
                return Err(ReadError::at_timestep(
                    r.path(),
                    frame.timestep,
                    format!(
                        "this TIMESTEP appears twice (also in {}): LAMMPS and LIGGGHTS write the header of a per-processor dump local only into the file of rank 0, so two files with a header are two copies of the snapshot (a restart written again, or one dump given twice): remove one of them",
                        p0.display()
                    ),
                )
                .with_kind(ErrorKind::Pairing));
            }
            if !got {
                return Err(disagree(
                    r.path(),
                    frame.timestep,
                    "has other snapshots",
                    &p0,
                ));
            }
            frame
                .contacts
                .append(&self.scratch.contacts)
                .map_err(|field| unlike_columns(r.path(), frame.timestep, field, &p0))?;
            frame.left_out += self.scratch.left_out;
            frame.warnings.append(&mut self.scratch.warnings);
            // The rows now come from several files: errors name the snapshot, not a line.
            frame.first_row_line = 0;
        }
        Ok(more)
    }
}

/// A bare file of rows read as if it had `header`'s header (that of its group's first
/// file, with the row count of the bare one): the source and the header's line count.
fn bare_source(header: &Path, bare: &Path) -> Result<(Source, u64), ReadError> {
    let head = Source::head(header, crate::format::HEAD_BYTES)?;
    let mut text = Vec::new();
    let mut lines = 0;
    let mut count_next = false;
    let mut rows = Vec::new();
    Source::open(bare)?
        .into_reader()
        .read_to_end(&mut rows)
        .map_err(|e| ReadError::io(bare, &e))?;
    let n = rows
        .split(|&b| b == b'\n')
        .filter(|l| !l.trim_ascii().is_empty())
        .count();
    let mut ended = false;
    for line in head.split_inclusive(|&b| b == b'\n') {
        lines += 1;
        if count_next {
            text.extend_from_slice(format!("{n}\n").as_bytes());
            count_next = false;
            continue;
        }
        text.extend_from_slice(line);
        let l = line.trim_ascii();
        count_next = l.starts_with(b"ITEM: NUMBER OF");
        if l.starts_with(b"ITEM: ENTRIES") {
            ended = true;
            break;
        }
    }
    if !ended {
        return Err(ReadError::in_file(
            bare,
            format!(
                "holds rows without a header, and {} (the file of the same name with another rank number, whose header it would take) has no `ITEM: ENTRIES` line at its start",
                header.display()
            ),
        )
        .with_kind(ErrorKind::UnknownFormat));
    }
    text.extend_from_slice(&rows);
    Ok((Source::from_text(bare, text), lines))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rank_numbers_are_one_digit_run() {
        let p = |s: &str| PathBuf::from(s);
        assert!(one_digit_run_apart(
            &p("d/cdump.500.0"),
            &p("d/cdump.500.3")
        ));
        assert!(one_digit_run_apart(
            &p("d/cdump.500.n0"),
            &p("d/cdump.500.n1")
        ));
        assert!(!one_digit_run_apart(
            &p("d/cdump.500.0"),
            &p("d/cdump.1500.3")
        ));
        assert!(!one_digit_run_apart(
            &p("d/cdump.500.0"),
            &p("d/cdump.500.0")
        ));
        assert!(!one_digit_run_apart(
            &p("d/cdump.500.0"),
            &p("d/cdump.500.n1")
        ));
        assert!(is_bare_rows(b""));
        assert!(is_bare_rows(b"\n3 70 0.002\n"));
        assert!(is_bare_rows(b"-1 2\n"));
        assert!(!is_bare_rows(b"ITEM: TIMESTEP\n"));
    }
}
