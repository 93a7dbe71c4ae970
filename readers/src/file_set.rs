//! A series of files read as one stream: glob expansion, one format for all, and files
//! ordered by the TIMESTEP their content gives (never by the spelling of their names).

use crate::error::{ErrorKind, ReadError};
use crate::format::{self, Format, Head, Kind, Open, HEAD_BYTES};
use crate::pieces::{is_bare_rows, one_digit_run_apart, ContactPieces, ParticlePieces, Piece};
use crate::read_options::ReadOptions;
use crate::reader::{ColumnInfo, ContactReader, ContactSnapshot, ParticleReader};
use crate::source::Source;
use granavg_model::Snapshot;
use std::path::{Path, PathBuf};

/// The files of one input, in reading order, with their format.
#[derive(Debug, Clone)]
pub struct FileSet {
    pub format: &'static Format,
    /// Files with the TIMESTEP of their first snapshot where the format gives it.
    pub files: Vec<(PathBuf, Option<u64>)>,
    /// Per file: whether it starts a snapshot or is another MPI rank's piece of the
    /// snapshots of the file before it (LAMMPS-format files of one first TIMESTEP).
    pub pieces: Vec<Piece>,
}

/// The formats whose files of one TIMESTEP are pieces of one snapshot: LAMMPS' and
/// LIGGGHTS' text dumps, which MPI runs write one file per rank with `%` in the name.
fn written_in_pieces(f: &Format) -> bool {
    matches!(f.name, "lammps-dump-custom" | "lammps-dump-local")
}

/// Expands the patterns of a command line: a pattern naming an existing file is that
/// file; otherwise one with `*`, `?` or `[` is a glob (for quoted `'dump.*'`).
pub fn expand(patterns: &[String]) -> Result<Vec<PathBuf>, ReadError> {
    let mut out = Vec::new();
    for p in patterns {
        let path = Path::new(p);
        if path.exists() || !p.contains(['*', '?', '[']) {
            out.push(path.to_path_buf());
            continue;
        }
        let paths = glob::glob(p)
            .map_err(|e| ReadError::in_file(p, format!("not a valid glob pattern: {e}")))?;
        let mut n = 0;
        for entry in paths {
            let path = entry.map_err(|e| ReadError::io(e.path(), e.error()))?;
            // Not only regular files: a FIFO the pattern matches is refused by name when it
            // is opened, rather than dropped without a word (acceptance probe 14b).
            if !path.is_dir() {
                out.push(path);
                n += 1;
            }
        }
        if n == 0 {
            return Err(
                ReadError::in_file(p, "no file matches this pattern").with_kind(ErrorKind::Io)
            );
        }
    }
    Ok(out)
}

/// The particle stream of `patterns` (globs expanded, files ordered by TIMESTEP).
pub fn open_particles(
    patterns: &[String],
    opts: &ReadOptions,
) -> Result<Box<dyn ParticleReader>, ReadError> {
    FileSet::open(patterns, opts, Some(Kind::Particles))?.particles(opts)
}

/// The contact stream of `patterns`; `wall` for particle–wall files (`--walls`).
pub fn open_contacts(
    patterns: &[String],
    opts: &ReadOptions,
    wall: bool,
) -> Result<Box<dyn ContactReader>, ReadError> {
    let kind = if wall { Kind::Walls } else { Kind::Contacts };
    FileSet::open(patterns, opts, Some(kind))?.contacts(opts, wall)
}

/// Compares names by their digit runs as numbers, for formats whose files carry no
/// TIMESTEP (`a.200` before `a.1000`).
fn natural_key(p: &Path) -> Vec<(u8, u128, String)> {
    let s = p.to_string_lossy();
    let mut key = Vec::new();
    let mut rest = s.as_ref();
    while !rest.is_empty() {
        let digits = rest.len() - rest.trim_start_matches(|c: char| c.is_ascii_digit()).len();
        if digits > 0 {
            let (d, r) = rest.split_at(digits);
            key.push((1, d.parse::<u128>().unwrap_or(u128::MAX), String::new()));
            rest = r;
        } else {
            let n = rest
                .find(|c: char| c.is_ascii_digit())
                .unwrap_or(rest.len());
            let (t, r) = rest.split_at(n);
            key.push((0, 0, t.to_string()));
            rest = r;
        }
    }
    key
}

impl FileSet {
    /// Expands `patterns`, decides the format from the first file's content (all files
    /// must share it) and orders the files by their first TIMESTEP.
    pub fn open(
        patterns: &[String],
        opts: &ReadOptions,
        kind: Option<Kind>,
    ) -> Result<FileSet, ReadError> {
        let paths = expand(patterns)?;
        Self::from_paths(paths, opts, kind)
    }

    /// As [`FileSet::open`], on paths already expanded.
    pub fn from_paths(
        paths: Vec<PathBuf>,
        opts: &ReadOptions,
        kind: Option<Kind>,
    ) -> Result<FileSet, ReadError> {
        let mut format: Option<&'static Format> = None;
        let mut files = Vec::with_capacity(paths.len());
        let mut bare = Vec::new();
        for path in paths {
            let bytes = Source::head(&path, HEAD_BYTES)?;
            let head = Head {
                path: &path,
                bytes: &bytes,
            };
            // Rows without a header, which no format claims (MercuryDPM's `.data` starts
            // with numbers too). Each head is sniffed once.
            let claimed = match format {
                None => format::detect_head(&head, opts, kind).map_err(Unclaimed::Unknown),
                Some(f) if (f.sniff)(&head) => Ok(f),
                Some(f) => Err(Unclaimed::Unlike(f)),
            };
            if claimed.is_err() && is_bare_rows(&bytes) {
                bare.push(path);
                continue;
            }
            let f = match claimed {
                Ok(f) => f,
                Err(Unclaimed::Unknown(e)) => return Err(e),
                Err(Unclaimed::Unlike(f)) => {
                    if let Some(err) = kind.and_then(|k| format::misplaced(&head, opts, k)) {
                        return Err(err);
                    }
                    return Err(ReadError::in_file(
                        &path,
                        format!("is not {} like the files before it", f.name),
                    )
                    .with_kind(ErrorKind::UnknownFormat));
                }
            };
            format = Some(f);
            let t = (f.first_timestep)(&head);
            files.push((path, t));
        }
        let Some(format) = format else {
            return match bare.first() {
                Some(p) => Err(no_header(p)),
                None => Err(ReadError::in_file("(no files)", "no input files given")),
            };
        };
        // A rank's rows of a per-processor dump local join the file of rank 0 (its name with
        // another rank number), which carries their header.
        let mut is_bare = vec![false; files.len()];
        for path in bare {
            let header = files.iter().find(|(h, t)| {
                format.name == "lammps-dump-local" && t.is_some() && one_digit_run_apart(h, &path)
            });
            let Some(&(_, t)) = header else {
                return Err(no_header(&path));
            };
            files.push((path, t));
            is_bare.push(true);
        }
        // YADE's files carry no TIMESTEP inside; it is read from the digits of the name, and
        // several files without them cannot be put in order.
        if files.len() > 1 && format.engines == [crate::format::Engine::Yade] {
            if let Some((p, _)) = files.iter().find(|(_, t)| t.is_none()) {
                return Err(ReadError::in_file(
                    p,
                    format!(
                        "no TIMESTEP in the file name, and {} files were given: YADE's files carry none inside, granavg takes it from the last digits of the name (write them as e.g. 'text.%d.txt' % O.iter)",
                        files.len()
                    ),
                )
                .with_kind(ErrorKind::Pairing));
            }
        }
        // Stable: files without a TIMESTEP (or with equal ones) keep a natural name order,
        // the bare pieces of a TIMESTEP after the file with their header.
        let mut order: Vec<usize> = (0..files.len()).collect();
        order.sort_by_cached_key(|&i| (files[i].1, is_bare[i], natural_key(&files[i].0)));
        let files: Vec<_> = order.iter().map(|&i| files[i].clone()).collect();
        let pieces = order
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                if is_bare[i] {
                    Piece::Bare
                } else if k > 0
                    && written_in_pieces(format)
                    && files[k].1.is_some()
                    && files[k].1 == files[k - 1].1
                {
                    Piece::Next
                } else {
                    Piece::Start
                }
            })
            .collect();
        Ok(FileSet {
            format,
            files,
            pieces,
        })
    }

    /// The files in groups read side by side: each group's first file starts it, the
    /// others are other ranks' pieces of its snapshots.
    fn groups(&self) -> Vec<Vec<(PathBuf, Piece)>> {
        let mut groups: Vec<Vec<(PathBuf, Piece)>> = Vec::new();
        for ((path, _), &piece) in self.files.iter().zip(&self.pieces) {
            match groups.last_mut() {
                Some(g) if piece != Piece::Start => g.push((path.clone(), piece)),
                _ => groups.push(vec![(path.clone(), piece)]),
            }
        }
        groups
    }

    /// The particle stream over every file in order.
    pub fn particles(self, opts: &ReadOptions) -> Result<Box<dyn ParticleReader>, ReadError> {
        let Open::Particles(open) = self.format.open else {
            return Err(ReadError::in_file(
                &self.files[0].0,
                format!(
                    "is a {} file ({}), not a particle file",
                    self.format.kind, self.format.name
                ),
            )
            .with_kind(ErrorKind::UnknownFormat));
        };
        Ok(Box::new(MultiParticles {
            first: self.files[0].0.clone(),
            groups: self.groups(),
            next_group: 0,
            open,
            opts: opts.clone(),
            current: None,
            format: self.format.name,
        }))
    }

    /// The contact stream over every file in order (`wall` for wall files).
    pub fn contacts(
        self,
        opts: &ReadOptions,
        wall: bool,
    ) -> Result<Box<dyn ContactReader>, ReadError> {
        let Open::Contacts(open) = self.format.open else {
            return Err(ReadError::in_file(
                &self.files[0].0,
                format!(
                    "is a {} file ({}), not a contact file",
                    self.format.kind, self.format.name
                ),
            )
            .with_kind(ErrorKind::UnknownFormat));
        };
        Ok(Box::new(MultiContacts {
            first: self.files[0].0.clone(),
            groups: self.groups(),
            next_group: 0,
            open,
            opts: opts.clone(),
            wall,
            current: None,
            format: self.format.name,
        }))
    }
}

/// Why a file of a series is not read as the series' format.
enum Unclaimed {
    /// The first file: no format takes it.
    Unknown(ReadError),
    /// A later file: not of the format of the files before it.
    Unlike(&'static Format),
}

/// A file of rows without a header that no file with a header claims. The rank hint is for
/// names with a number in them; LAMMPS' `dump xyz` and `dump yaml` (which start with a
/// count and with `---`) and a dump without headers get their own words (an acceptance
/// probe found all of them told to give rank 0's file).
fn no_header(path: &Path) -> ReadError {
    let head = Source::head(path, HEAD_BYTES).unwrap_or_default();
    let text = String::from_utf8_lossy(&head);
    let mut lines = text.lines().map(str::trim);
    let (first, second) = (lines.next().unwrap_or(""), lines.next().unwrap_or(""));
    let ranked = path
        .file_name()
        .is_some_and(|n| n.to_string_lossy().bytes().any(|b| b.is_ascii_digit()));
    let msg = if first.starts_with("---") {
        "is a YAML document (LAMMPS `dump yaml`?), not a file of a known format: granavg reads `dump custom` and `dump local` text".to_string()
    } else if first.parse::<u64>().is_ok() && second.starts_with("Atoms.") {
        "is a LAMMPS `dump xyz` file (types and positions only, no radius, velocity or box), not a file of a known format: write the particles with `dump custom`".to_string()
    } else if text.trim().is_empty() {
        "is empty: no header and no rows (a rank of a per-processor dump local with no rows has its header in the file of rank 0: give that file too)".to_string()
    } else {
        format!(
            "holds rows without a header: granavg needs the ITEM: lines (TIMESTEP, BOX BOUNDS, the column names), which `dump_modify header no` leaves out{}",
            if ranked {
                "; if this is one rank's rows of a per-processor dump local (`%` in the file name), LAMMPS writes the header only into the file of rank 0: give that file too (the same name with another rank number)"
            } else {
                ""
            }
        )
    };
    ReadError::in_file(path, msg).with_kind(ErrorKind::UnknownFormat)
}

/// Particle snapshots of several files, one group of pieces after the other.
struct MultiParticles {
    first: PathBuf,
    groups: Vec<Vec<(PathBuf, Piece)>>,
    next_group: usize,
    open: crate::format::ParticleOpener,
    opts: ReadOptions,
    current: Option<ParticlePieces>,
    format: &'static str,
}

impl ParticleReader for MultiParticles {
    fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        loop {
            if let Some(r) = &mut self.current {
                if r.next(snap)? {
                    return Ok(true);
                }
            }
            let Some(group) = self.groups.get(self.next_group) else {
                return Ok(false);
            };
            self.next_group += 1;
            let paths: Vec<PathBuf> = group.iter().map(|g| g.0.clone()).collect();
            let old = self.current.take().map_or(Vec::new(), |r| r.into_readers());
            self.current = Some(ParticlePieces::open(&paths, self.open, &self.opts, old)?);
        }
    }
    fn path(&self) -> &Path {
        match &self.current {
            Some(r) => r.first().path(),
            None => &self.first,
        }
    }
    fn snapshot_line(&self) -> u64 {
        self.current
            .as_ref()
            .map_or(0, |r| r.first().snapshot_line())
    }
    fn columns(&self) -> &[ColumnInfo] {
        self.current.as_ref().map_or(&[], |r| r.first().columns())
    }
    fn format(&self) -> &'static str {
        self.format
    }
    fn notes(&self) -> &[String] {
        self.current.as_ref().map_or(&[], |r| r.first().notes())
    }
}

/// Contact snapshots of several files, one group of pieces after the other.
struct MultiContacts {
    first: PathBuf,
    groups: Vec<Vec<(PathBuf, Piece)>>,
    next_group: usize,
    open: crate::format::ContactOpener,
    opts: ReadOptions,
    wall: bool,
    current: Option<ContactPieces>,
    format: &'static str,
}

impl MultiContacts {
    /// A group of fewer (or more) per-processor files than the first: nothing in a rank's
    /// file says how many ranks wrote, so a rank file left out would take its contacts out
    /// of the fields without an error (a particle piece left out is caught by its contacts'
    /// unknown ids). A restart on another number of ranks changes the count too: a warning.
    fn piece_count_note(&self, k: usize) -> Option<String> {
        let (first, group) = (self.groups.first()?, self.groups.get(k)?);
        (k > 0 && group.len() != first.len()).then(|| {
            format!(
                "{}: {} per-processor file{} for this snapshot where {} has {}: if a rank's file is missing, its contacts are missing from every field",
                group[0].0.display(),
                group.len(),
                if group.len() == 1 { "" } else { "s" },
                first[0].0.display(),
                first.len()
            )
        })
    }
}

impl ContactReader for MultiContacts {
    fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        loop {
            if let Some(r) = &mut self.current {
                if r.next(frame)? {
                    if let Some(w) = self.piece_count_note(self.next_group - 1) {
                        frame.warnings.push(w);
                    }
                    return Ok(true);
                }
            }
            let Some(group) = self.groups.get(self.next_group) else {
                return Ok(false);
            };
            self.next_group += 1;
            let paths: Vec<PathBuf> = group.iter().map(|g| g.0.clone()).collect();
            let pieces: Vec<Piece> = group.iter().map(|g| g.1).collect();
            let old = self.current.take().map_or(Vec::new(), |r| r.into_readers());
            self.current = Some(ContactPieces::open(
                &paths, &pieces, self.open, &self.opts, self.wall, old,
            )?);
        }
    }
    fn attach(
        &mut self,
        particles: &Snapshot,
        frame: &mut ContactSnapshot,
    ) -> Result<(), ReadError> {
        match &mut self.current {
            Some(r) => r.first_mut().attach(particles, frame),
            None => Ok(()),
        }
    }
    fn path(&self) -> &Path {
        match &self.current {
            Some(r) => r.path(),
            None => &self.first,
        }
    }
    fn columns(&self) -> &[ColumnInfo] {
        self.current.as_ref().map_or(&[], |r| r.columns())
    }
    fn format(&self) -> &'static str {
        self.format
    }
    fn is_wall(&self) -> bool {
        self.current
            .as_ref()
            .map_or(self.wall, |r| r.first().is_wall())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A series of one-snapshot files read by one recycled reader gives what a fresh reader
    /// per file gives: the column plan is redone per file (the second file orders its columns
    /// differently), and errors name the file and line they are in.
    #[test]
    fn recycled_readers_read_each_file_afresh() {
        let dir = std::env::temp_dir().join(format!("granavg-recycle-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let head = |t: u32, n: u32, cols: &str| {
            format!("ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS {cols}\n")
        };
        let files = [
            head(10, 2, "id x y z radius") + "2 0.5 0.5 0.5 0.1\n1 0.25 0.5 0.5 0.1\n",
            head(20, 2, "x y z id radius") + "0.125 0.5 0.5 1 0.1\n0.75 0.5 0.5 2 0.2\n",
            head(30, 3, "id x y z radius") + "1 0.5 0.5 0.5 0.1\n2 0.5 0.5 oops 0.1\n3 0 0 0 0.1\n",
        ];
        for (k, text) in files.iter().enumerate() {
            std::fs::write(dir.join(format!("dump.{}", k + 1)), text).unwrap();
        }
        let opts = ReadOptions::default();
        let pattern = dir.join("dump.*").display().to_string();
        let mut series = open_particles(&[pattern], &opts).unwrap();
        let mut snap = Snapshot::default();
        for (t, x1, r2) in [(10, 0.25, 0.1), (20, 0.125, 0.2)] {
            assert!(series.next(&mut snap).unwrap());
            assert_eq!(snap.timestep, t);
            assert_eq!(snap.particles.id, [1, 2]);
            assert_eq!(snap.particles.position[0].x, x1);
            assert_eq!(snap.particles.radius.get().unwrap()[1], r2);
        }
        let e = series.next(&mut snap).unwrap_err().to_string();
        assert!(e.contains("dump.3:11:"), "{e}");
        assert!(e.contains("`oops`"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn natural_order_compares_numbers() {
        let mut v = vec![
            PathBuf::from("a.1000"),
            PathBuf::from("a.200"),
            PathBuf::from("a.30"),
        ];
        v.sort_by_cached_key(|p| natural_key(p));
        assert_eq!(
            v,
            [
                PathBuf::from("a.30"),
                PathBuf::from("a.200"),
                PathBuf::from("a.1000")
            ]
        );
    }
}
