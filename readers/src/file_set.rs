//! A series of files read as one stream: glob expansion, one format for all, and files
//! ordered by the TIMESTEP their content gives (never by the spelling of their names).

use crate::error::{ErrorKind, ReadError};
use crate::format::{self, Format, Head, Kind, Open, HEAD_BYTES};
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
            if path.is_file() {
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
        for path in paths {
            let bytes = Source::head(&path, HEAD_BYTES)?;
            let head = Head {
                path: &path,
                bytes: &bytes,
            };
            let f = match format {
                None => format::detect_head(&head, opts, kind)?,
                Some(f) if (f.sniff)(&head) => f,
                Some(f) => {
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
            return Err(ReadError::in_file("(no files)", "no input files given"));
        };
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
        // Stable: files without a TIMESTEP (or with equal ones) keep a natural name order.
        files.sort_by_cached_key(|(p, t)| (*t, natural_key(p)));
        Ok(FileSet { format, files })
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
            files: self.files.into_iter().map(|f| f.0).collect(),
            next_file: 0,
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
            files: self.files.into_iter().map(|f| f.0).collect(),
            next_file: 0,
            open,
            opts: opts.clone(),
            wall,
            current: None,
            format: self.format.name,
        }))
    }
}

/// Particle snapshots of several files, one file after the other.
struct MultiParticles {
    files: Vec<PathBuf>,
    next_file: usize,
    open: crate::format::ParticleOpener,
    opts: ReadOptions,
    current: Option<Box<dyn ParticleReader>>,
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
            let Some(path) = self.files.get(self.next_file) else {
                return Ok(false);
            };
            self.next_file += 1;
            let source = Source::open_with(path, self.opts.map_files_from)?;
            let source = match &mut self.current {
                Some(r) => r.recycle(source),
                None => Some(source),
            };
            if let Some(source) = source {
                self.current = Some((self.open)(source, &self.opts)?);
            }
        }
    }
    fn path(&self) -> &Path {
        match &self.current {
            Some(r) => r.path(),
            None => self.files.first().map_or(Path::new(""), |p| p.as_path()),
        }
    }
    fn snapshot_line(&self) -> u64 {
        self.current.as_ref().map_or(0, |r| r.snapshot_line())
    }
    fn columns(&self) -> &[ColumnInfo] {
        self.current.as_ref().map_or(&[], |r| r.columns())
    }
    fn format(&self) -> &'static str {
        self.format
    }
    fn notes(&self) -> &[String] {
        self.current.as_ref().map_or(&[], |r| r.notes())
    }
}

/// Contact snapshots of several files, one file after the other.
struct MultiContacts {
    files: Vec<PathBuf>,
    next_file: usize,
    open: crate::format::ContactOpener,
    opts: ReadOptions,
    wall: bool,
    current: Option<Box<dyn ContactReader>>,
    format: &'static str,
}

impl ContactReader for MultiContacts {
    fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        loop {
            if let Some(r) = &mut self.current {
                if r.next(frame)? {
                    return Ok(true);
                }
            }
            let Some(path) = self.files.get(self.next_file) else {
                return Ok(false);
            };
            self.next_file += 1;
            let source = Source::open_with(path, self.opts.map_files_from)?;
            let source = match &mut self.current {
                Some(r) => r.recycle(source, self.wall),
                None => Some(source),
            };
            if let Some(source) = source {
                self.current = Some((self.open)(source, &self.opts, self.wall)?);
            }
        }
    }
    fn attach(
        &mut self,
        particles: &Snapshot,
        frame: &mut ContactSnapshot,
    ) -> Result<(), ReadError> {
        match &mut self.current {
            Some(r) => r.attach(particles, frame),
            None => Ok(()),
        }
    }
    fn path(&self) -> &Path {
        match &self.current {
            Some(r) => r.path(),
            None => self.files.first().map_or(Path::new(""), |p| p.as_path()),
        }
    }
    fn columns(&self) -> &[ColumnInfo] {
        self.current.as_ref().map_or(&[], |r| r.columns())
    }
    fn format(&self) -> &'static str {
        self.format
    }
    fn is_wall(&self) -> bool {
        self.current.as_ref().map_or(self.wall, |r| r.is_wall())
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
