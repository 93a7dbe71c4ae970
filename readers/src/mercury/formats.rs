//! MercuryDPM's formats in the format table: streaming adapters of the `.data` and `.fstat`
//! readers.

use super::{
    attach_fstat, time_key, FstatSnapshot, MercuryDataReader, MercuryFstatReader, MercuryRestart,
};
use crate::error::ReadError;
use crate::format::{Engine, Format, Head, Kind, Open};
use crate::read_options::ReadOptions;
use crate::reader::{ColumnInfo, ContactReader, ContactSnapshot, ParticleReader};
use crate::source::Source;
use granavg_model::{Dimension, SimBox, Snapshot};
use std::io::BufReader;
use std::path::{Path, PathBuf};

type Stream = BufReader<Box<dyn std::io::Read + Send>>;

fn numeric_fields(line: &[u8]) -> Option<Vec<f64>> {
    let s = std::str::from_utf8(line).ok()?;
    s.split_ascii_whitespace()
        .map(|t| fast_float2::parse::<f64, _>(t).ok())
        .collect()
}

fn lines(bytes: &[u8]) -> impl Iterator<Item = &[u8]> {
    bytes
        .split(|&b| b == b'\n')
        .filter(|l| !l.iter().all(|b| b.is_ascii_whitespace()))
}

/// A header of 6 (2D) or 8 (3D) numbers with an integer count first, then (if any) a row
/// of 8 or 14 numbers.
fn sniff_data(h: &Head) -> bool {
    let mut it = lines(h.bytes);
    let Some(head) = it.next().and_then(numeric_fields) else {
        return false;
    };
    let row_len = match head.len() {
        6 => 8,
        8 => 14,
        _ => return false,
    };
    if head[0] < 0.0 || head[0].fract() != 0.0 {
        return false;
    }
    match it.next() {
        None => true,
        Some(l) => numeric_fields(l)
            .is_some_and(|r| r.len() == row_len || (head[0] == 0.0 && r.len() == head.len())),
    }
}

fn data_time(h: &Head) -> Option<u64> {
    let head = numeric_fields(lines(h.bytes).next()?)?;
    time_key(*head.get(1)?)
}

/// `# t 0|1` then `# xmin ymin zmin xmax ymax zmax`.
fn sniff_fstat(h: &Head) -> bool {
    let mut it = lines(h.bytes);
    let first = it
        .next()
        .and_then(|l| l.strip_prefix(b"#"))
        .and_then(numeric_fields);
    let second = it
        .next()
        .and_then(|l| l.strip_prefix(b"#"))
        .and_then(numeric_fields);
    matches!((first, second), (Some(a), Some(b)) if a.len() == 2 && (a[1] == 0.0 || a[1] == 1.0) && b.len() == 6)
}

fn fstat_time(h: &Head) -> Option<u64> {
    let first = numeric_fields(lines(h.bytes).next()?.strip_prefix(b"#")?)?;
    time_key(*first.first()?)
}

/// MercuryDPM `.data` particle snapshots (2D or 3D).
pub const DATA: Format = Format {
    name: "mercury-data",
    engines: &[Engine::Mercury],
    kind: Kind::Particles,
    description: "MercuryDPM .data (2D: N t xmin ymin xmax ymax; 3D: N t xmin ymin zmin xmax ymax zmax; then one row per particle)",
    sniff: sniff_data,
    first_timestep: data_time,
    open: Open::Particles(open_data),
};

/// MercuryDPM `.fstat` contact snapshots.
pub const FSTAT: Format = Format {
    name: "mercury-fstat",
    engines: &[Engine::Mercury],
    kind: Kind::Contacts,
    description: "MercuryDPM .fstat (3 '#' header lines, then t i j c δ δt fn ft n t per contact side; walls are j < 0)",
    sniff: sniff_fstat,
    first_timestep: fstat_time,
    open: Open::Contacts(open_fstat),
};

struct DataAdapter {
    inner: MercuryDataReader<Stream>,
    path: PathBuf,
    periodic: Option<[bool; 3]>,
    /// The `.restart` beside the file: the species' densities and the periodic axes.
    restart: Option<MercuryRestart>,
    notes: Vec<String>,
    columns: Vec<ColumnInfo>,
}

fn open_data(src: Source, opts: &ReadOptions) -> Result<Box<dyn ParticleReader>, ReadError> {
    let (path, r) = src.into_parts();
    let restart = match MercuryRestart::beside(&path) {
        Some(p) => Some(MercuryRestart::open(&p)?),
        None => None,
    };
    let mut notes = Vec::new();
    if let Some(rs) = &restart {
        for b in &rs.unused {
            notes.push(format!(
                "{}:{}: {} is a periodic boundary granavg cannot image (its images are shifted or turned): its axis is not periodic; contacts across it have wrong branch vectors",
                rs.path.display(),
                b.line,
                b.kind
            ));
        }
    }
    Ok(Box::new(DataAdapter {
        inner: MercuryDataReader::new(&path, BufReader::with_capacity(1 << 16, r)),
        path,
        periodic: opts.periodic,
        restart,
        notes,
        columns: Vec::new(),
    }))
}

impl DataAdapter {
    /// The periodic axes of the restart file, their periods its boundaries' distances.
    fn restart_periodic(rs: &MercuryRestart, snap: &mut Snapshot) {
        if rs.periodic.iter().all(Option::is_none) {
            return;
        }
        let (mut lo, mut hi) = snap.sim_box.bounding_box();
        let mut axes = [false; 3];
        for (a, p) in rs.periodic.iter().enumerate() {
            if let Some((l, h)) = *p {
                axes[a] = true;
                lo[a] = l;
                hi[a] = h;
            }
        }
        snap.sim_box = SimBox::orthogonal(lo, hi, axes);
    }

    /// Each particle's mass: its species' density (the `info` column) times the volume
    /// of its ball, as MercuryDPM gives it.
    fn restart_masses(&self, rs: &MercuryRestart, snap: &mut Snapshot) -> Result<(), ReadError> {
        let line = self.inner.snapshot_line();
        let p = &mut snap.particles;
        let Some(kinds) = p.kind.get() else {
            return Err(ReadError::at_line(&self.path, line, format!(
                "the info column of this snapshot is not a species index, so the densities of {} cannot be given to the particles: give --density",
                rs.path.display()
            )));
        };
        let radii = p.radius.get().unwrap_or(&[]);
        let mut masses = std::mem::take(p.mass.start());
        for (i, (&k, &r)) in kinds.iter().zip(radii).enumerate() {
            let m = rs.mass(k, r).ok_or_else(|| {
                ReadError::at_line(
                    &self.path,
                    line + 1 + i as u64,
                    format!(
                    "info (species) is {k}, which {} does not define (species {}): give --density",
                    rs.path.display(),
                    rs.species_list()
                ),
                )
            })?;
            masses.push(m);
        }
        *p.mass.start() = masses;
        Ok(())
    }
}

impl ParticleReader for DataAdapter {
    fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        let more = self.inner.next(snap)?;
        if more {
            if let Some(rs) = self.restart.take() {
                let done = self.restart_masses(&rs, snap);
                if self.periodic.is_none() {
                    Self::restart_periodic(&rs, snap);
                }
                self.restart = Some(rs);
                done?;
            }
            if let Some(p) = self.periodic {
                snap.sim_box.set_periodic(p);
            }
            if self.columns.is_empty() {
                let names: &[(&str, &str)] = if snap.dimension == Dimension::Two {
                    &[
                        ("x", "position x"),
                        ("y", "position y"),
                        ("vx", "velocity x"),
                        ("vy", "velocity y"),
                        ("r", "radius"),
                        ("alpha", "ignored (orientation)"),
                        ("omega", "angular velocity z"),
                        ("info", "type (species index)"),
                    ]
                } else {
                    &[
                        ("x", "position x"),
                        ("y", "position y"),
                        ("z", "position z"),
                        ("vx", "velocity x"),
                        ("vy", "velocity y"),
                        ("vz", "velocity z"),
                        ("r", "radius"),
                        ("alpha", "ignored (orientation)"),
                        ("beta", "ignored (orientation)"),
                        ("gamma", "ignored (orientation)"),
                        ("omegax", "angular velocity x"),
                        ("omegay", "angular velocity y"),
                        ("omegaz", "angular velocity z"),
                        ("info", "type (species index)"),
                    ]
                };
                self.columns = names
                    .iter()
                    .enumerate()
                    .map(|(i, (n, m))| ColumnInfo::new(i + 1, *n, *m))
                    .collect();
                if let Some(rs) = &self.restart {
                    let info = self.columns.last_mut().expect("info is the last column");
                    info.meaning = format!(
                        "type (species index); mass = the species' density in {} × {}",
                        rs.path.display(),
                        match rs.particle_dimensions {
                            1 => "2r",
                            2 => "π r²",
                            _ => "4/3 π r³",
                        }
                    );
                }
            }
        }
        Ok(more)
    }
    fn path(&self) -> &Path {
        &self.path
    }
    fn snapshot_line(&self) -> u64 {
        self.inner.snapshot_line()
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }
    fn format(&self) -> &'static str {
        DATA.name
    }
    fn notes(&self) -> &[String] {
        &self.notes
    }
}

struct FstatAdapter {
    inner: MercuryFstatReader<Stream>,
    frame: FstatSnapshot,
    path: PathBuf,
    columns: Vec<ColumnInfo>,
}

fn open_fstat(
    src: Source,
    _opts: &ReadOptions,
    _wall: bool,
) -> Result<Box<dyn ContactReader>, ReadError> {
    let (path, r) = src.into_parts();
    let names = [
        ("t", "time"),
        ("i", "id1"),
        ("j", "id2 (a wall where negative: wall −j−1)"),
        (
            "cx",
            "contact point x (marker 1; centre in older files, ignored)",
        ),
        ("cy", "contact point y"),
        ("cz", "contact point z"),
        ("delta", "overlap"),
        (
            "deltat",
            "ignored (tangential overlap, a length without direction)",
        ),
        ("fn", "normal force on id1 = fn n (walls: −fn n)"),
        ("ft", "tangential force on id1 = ft t (walls: −ft t)"),
        ("nx", "normal x (from j to i; walls: into the wall)"),
        ("ny", "normal y"),
        ("nz", "normal z"),
        ("tx", "tangential force direction x"),
        ("ty", "tangential force direction y"),
        ("tz", "tangential force direction z"),
    ];
    Ok(Box::new(FstatAdapter {
        inner: MercuryFstatReader::new(&path, BufReader::with_capacity(1 << 16, r)),
        frame: FstatSnapshot::default(),
        path,
        columns: names
            .iter()
            .enumerate()
            .map(|(i, (n, m))| ColumnInfo::new(i + 1, *n, *m))
            .collect(),
    }))
}

impl ContactReader for FstatAdapter {
    fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        if !self.inner.next(&mut self.frame)? {
            return Ok(false);
        }
        frame.clear();
        frame.path.clone_from(&self.path);
        frame.timestep = self.frame.timestep;
        frame.time = Some(self.frame.time);
        // The .fstat box is the walls' box (z 0..1 even in 2D): not the particles' box.
        frame.sim_box = None;
        let c = &mut frame.contacts;
        let (pp, w) = (&self.frame.contacts, &self.frame.walls);
        c.clone_from(pp);
        c.id1.extend_from_slice(&w.id1);
        c.partner.extend_from_slice(&w.partner);
        for (dst, src) in [
            (&mut c.force, &w.force),
            (&mut c.force_normal, &w.force_normal),
            (&mut c.force_tangential, &w.force_tangential),
            (&mut c.contact_point, &w.contact_point),
        ] {
            if let (Some(s), true) = (src.get(), dst.is_present()) {
                dst.buffer_mut().extend_from_slice(s);
            }
        }
        if let Some(s) = w.overlap.get() {
            c.overlap.buffer_mut().extend_from_slice(s);
        }
        Ok(true)
    }
    fn attach(
        &mut self,
        particles: &Snapshot,
        _frame: &mut ContactSnapshot,
    ) -> Result<(), ReadError> {
        // Ids checked with the line of the row that names them.
        attach_fstat(particles, &mut self.frame)
    }
    fn path(&self) -> &Path {
        &self.path
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }
    fn format(&self) -> &'static str {
        FSTAT.name
    }
}
