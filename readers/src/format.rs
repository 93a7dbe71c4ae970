//! The one table of every file format granavg knows, LAMMPS-style: each format is
//! registered by name with its engine, its kind, a content sniffer and the constructor of
//! its streaming reader.

use crate::error::{ErrorKind, ReadError};
use crate::read_options::ReadOptions;
use crate::reader::{ContactReader, ParticleReader};
use crate::source::Source;
use std::fmt;
use std::path::Path;

/// The engine a format comes from (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    Liggghts,
    Lammps,
    Yade,
    Mercury,
}

impl Engine {
    pub fn name(self) -> &'static str {
        match self {
            Engine::Liggghts => "liggghts",
            Engine::Lammps => "lammps",
            Engine::Yade => "yade",
            Engine::Mercury => "mercury",
        }
    }
}

/// What a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Particles,
    Contacts,
    Walls,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Particles => "particles",
            Kind::Contacts => "contacts",
            Kind::Walls => "walls",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The start of a file, decompressed, for sniffing.
pub struct Head<'a> {
    pub path: &'a Path,
    /// Up to [`HEAD_BYTES`] bytes.
    pub bytes: &'a [u8],
}

/// How many bytes sniffers see.
pub const HEAD_BYTES: usize = 64 * 1024;

/// Opens a particle stream on one file.
pub type ParticleOpener = fn(Source, &ReadOptions) -> Result<Box<dyn ParticleReader>, ReadError>;
/// Opens a contact stream on one file; `wall` where the user gave it as a wall file.
pub type ContactOpener =
    fn(Source, &ReadOptions, bool) -> Result<Box<dyn ContactReader>, ReadError>;

/// The reader constructor of a format.
#[derive(Clone, Copy)]
pub enum Open {
    Particles(ParticleOpener),
    Contacts(ContactOpener),
}

/// One registered format.
pub struct Format {
    /// The registered name (`lammps-dump-custom`, ...), shown by `info`.
    pub name: &'static str,
    /// Engines that write it (`--format` selects among them).
    pub engines: &'static [Engine],
    /// What it holds. Contact formats also serve as wall files.
    pub kind: Kind,
    pub description: &'static str,
    /// Whether the content looks like this format (never decided by the extension alone).
    pub sniff: fn(&Head) -> bool,
    /// The TIMESTEP of a file's first snapshot, to order one-snapshot-per-file series;
    /// `None` where the format does not carry it.
    pub first_timestep: fn(&Head) -> Option<u64>,
    pub open: Open,
}

impl fmt::Debug for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Format")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .finish()
    }
}

/// Every format, most specific first: `detect` takes the first whose sniffer accepts.
pub static FORMATS: &[Format] = &[
    crate::lammps::DUMP_CUSTOM,
    crate::lammps::DUMP_LOCAL,
    crate::vtk::liggghts::DUMP_CUSTOM_VTK,
    crate::vtk::liggghts_contacts::DUMP_LOCAL_GRAN_VTK,
    crate::yade::VTK_SPHERES,
    crate::yade::VTK_INTRS,
    crate::yade::TEXT,
    crate::mercury::FSTAT,
    crate::mercury::DATA,
];

/// The format registered as `name`.
pub fn by_name(name: &str) -> Option<&'static Format> {
    FORMATS.iter().find(|f| f.name == name)
}

/// Decides the format of `path` from its content (limited to `opts.engine` and, where
/// given, to formats of `kind`).
pub fn detect(
    path: &Path,
    opts: &ReadOptions,
    kind: Option<Kind>,
) -> Result<&'static Format, ReadError> {
    let bytes = Source::head(path, HEAD_BYTES)?;
    detect_head(
        &Head {
            path,
            bytes: &bytes,
        },
        opts,
        kind,
    )
}

/// [`detect`] on a head already read.
pub fn detect_head(
    head: &Head,
    opts: &ReadOptions,
    kind: Option<Kind>,
) -> Result<&'static Format, ReadError> {
    let wanted = |f: &Format| {
        opts.engine.map_or(true, |e| f.engines.contains(&e))
            && kind.map_or(true, |k| {
                f.kind == k || (k == Kind::Walls && f.kind == Kind::Contacts)
            })
    };
    // Before the formats: an ave/euler file has points with a `radius` array and would pass
    // for YADE spheres.
    if let Some(what) = companion(head) {
        return Err(ReadError::in_file(head.path, what).with_kind(ErrorKind::UnknownFormat));
    }
    if let Some(f) = FORMATS.iter().find(|f| wanted(f) && (f.sniff)(head)) {
        return Ok(f);
    }
    if let Some(err) = kind.and_then(|k| misplaced(head, opts, k)) {
        return Err(err);
    }
    let what = match (opts.engine, kind) {
        (Some(e), Some(k)) => format!("a {} {k} file", e.name()),
        (Some(e), None) => format!("a {} file", e.name()),
        (None, Some(k)) => format!("a {k} file of a known format"),
        (None, None) => "a file of a known format".to_string(),
    };
    let names: Vec<&str> = FORMATS.iter().map(|f| f.name).collect();
    // An editor's byte order mark before the engine's first line hides the format.
    let bom = if head.bytes.starts_with(b"\xEF\xBB\xBF") {
        "; the file starts with a UTF-8 byte order mark (bytes EF BB BF), which no engine writes: remove it"
    } else if head.bytes.starts_with(&[0x28, 0xb5, 0x2f, 0xfd]) {
        // gzip is read transparently; zstd (LAMMPS `dump custom/zstd`, `local/zstd`) is not.
        "; it is zstd-compressed (LAMMPS `dump custom/zstd` or `local/zstd`; granavg reads gzip, not zstd): decompress it first (`zstd -d`)"
    } else if head.bytes.len() >= 4
        && head.bytes.starts_with(b"BZh")
        && (b'1'..=b'9').contains(&head.bytes[3])
    {
        "; it is bzip2-compressed (granavg reads gzip, not bzip2): decompress it first (`bunzip2`), or compress with gzip"
    } else if head
        .bytes
        .starts_with(&[0xfd, b'7', b'z', b'X', b'Z', 0x00])
    {
        "; it is xz-compressed (granavg reads gzip, not xz): decompress it first (`unxz`), or compress with gzip"
    } else if lammps_binary(head.bytes) {
        "; it looks like a LAMMPS binary dump (a dump file named *.bin; granavg reads text dumps): convert it with LAMMPS' tools/binary2txt, or dump to a name without .bin"
    } else {
        ""
    };
    Err(ReadError::in_file(
        head.path,
        format!("not {what} (known formats: {}){bom}", names.join(", ")),
    )
    .with_kind(ErrorKind::UnknownFormat))
}

/// Whether `bytes` begin as a LAMMPS binary dump: since 2021 a negative int64 (minus the
/// magic string's length) and the magic string `DUMPCUSTOM`, `DUMPATOM`, ...; before, the
/// int64 TIMESTEP and the int64 atom count, whose high bytes are zeros, which no text has.
fn lammps_binary(bytes: &[u8]) -> bool {
    let Some(first) = bytes.get(..8) else {
        return false;
    };
    let n = i64::from_le_bytes(first.try_into().unwrap_or_default());
    if (-32..0).contains(&n) {
        return bytes.get(8..12) == Some(b"DUMP");
    }
    let high_zero = |w: &[u8]| w[4..8] == [0, 0, 0, 0];
    bytes.len() >= 16 && high_zero(&bytes[..8]) && high_zero(&bytes[8..16])
}

/// Files the engines write beside their data, which granavg knows but does not average: what
/// such a file is and what to give instead.
fn companion(head: &Head) -> Option<&'static str> {
    if ave_euler(head.bytes) {
        return Some(
            "a LIGGGHTS fix ave/euler cell file (cell averages at the cell centres: v_avg, \
             volumefraction, radius, pressure), not particles or contacts: give the particle \
             dumps (dump custom) and the contact dumps (pair/gran/local) instead",
        );
    }
    let name = head.path.file_name()?.to_str()?;
    let vtk = head.bytes.starts_with(b"# vtk DataFile")
        || head.bytes.trim_ascii_start().starts_with(b"<");
    if vtk && (name.contains("periCell") || name.contains("pericell")) {
        return Some(
            "a YADE periodic cell file: granavg reads it by itself beside the spheres file of the \
             same number (give the spheres file)",
        );
    }
    if vtk && name.contains("_boundingBox_") {
        return Some(
            "a LIGGGHTS bounding box file: granavg reads it by itself beside the custom/vtk \
             particle file of the same number (give the particle file)",
        );
    }
    let b = head.bytes.trim_ascii_start();
    if b.starts_with(b"MercuryDPM ") && b.windows(18).any(|w| w == b"particleDimensions") {
        return Some(
            "a MercuryDPM restart file: granavg reads its species' densities and periodic \
             boundaries by itself beside the .data file of the same name (give the .data file)",
        );
    }
    if b.starts_with(b"solid") && b.windows(12).any(|w| w == b"facet normal") {
        return Some("an STL mesh (a wall), not particles or contacts: give the wall contacts (wall/gran/local) with --walls");
    }
    None
}

/// LIGGGHTS `fix ave/euler` output (`LIGGGHTS mesh/VTK export`, POLYDATA of cell centres with
/// the arrays `v_avg`, `volumefraction`, `radius`, `pressure`).
fn ave_euler(h: &[u8]) -> bool {
    let has = |s: &[u8]| h.windows(s.len()).any(|w| w == s);
    h.starts_with(b"# vtk DataFile")
        && has(b"DATASET POLYDATA")
        && has(b"SCALARS volumefraction")
        && has(b"VECTORS v_avg")
}

/// A file of a known format in the wrong place (a contact dump among the particle files,
/// say): the error that names what it is and says where it goes, rather than calling it
/// unknown. `None` where no format of another kind than `kind` takes it.
pub fn misplaced(head: &Head, opts: &ReadOptions, kind: Kind) -> Option<ReadError> {
    let other_kind = |f: &Format| match kind {
        Kind::Particles => f.kind != Kind::Particles,
        Kind::Contacts | Kind::Walls => f.kind == Kind::Particles,
    };
    let f = FORMATS.iter().find(|f| {
        opts.engine.map_or(true, |e| f.engines.contains(&e)) && other_kind(f) && (f.sniff)(head)
    })?;
    let goes = match f.kind {
        Kind::Particles => "particle files are the positional arguments",
        Kind::Contacts | Kind::Walls => {
            "give contact files with --contacts (particle-wall contacts with --walls)"
        }
    };
    Some(
        ReadError::in_file(
            head.path,
            format!("a {} file ({}), not a {kind} file: {goes}", f.kind, f.name),
        )
        .with_kind(ErrorKind::UnknownFormat),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for (i, f) in FORMATS.iter().enumerate() {
            assert!(FORMATS[..i].iter().all(|g| g.name != f.name), "{}", f.name);
            assert_eq!(by_name(f.name).unwrap().name, f.name);
        }
    }

    #[test]
    fn content_decides_not_the_extension() {
        let opts = ReadOptions::default();
        let custom = b"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z\n1 0 0 0\n";
        let local = b"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ENTRIES c_a[1] c_a[2]\n";
        let p = Path::new("contacts.vtk");
        assert_eq!(
            detect_head(
                &Head {
                    path: p,
                    bytes: custom
                },
                &opts,
                None
            )
            .unwrap()
            .name,
            "lammps-dump-custom"
        );
        assert_eq!(
            detect_head(
                &Head {
                    path: p,
                    bytes: local
                },
                &opts,
                None
            )
            .unwrap()
            .name,
            "lammps-dump-local"
        );
        let e = detect_head(
            &Head {
                path: p,
                bytes: b"hello",
            },
            &opts,
            None,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("contacts.vtk: not a file of a known format"),
            "{e}"
        );
    }
}
