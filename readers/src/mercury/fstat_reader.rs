//! MercuryDPM `.fstat` files: contact snapshots.
//!
//! Each snapshot starts with three comment lines:
//! `# t marker` (marker 1: columns 4–6 are the contact point; 0: older files, the "centre"),
//! `# xmin ymin zmin xmax ymax zmax`, `# rmin rmax` and four moments (may be `nan`), then one
//! row per contact side, 16 values:
//! `t i j cx cy cz δ δt fn ft nx ny nz tx ty tz` — time, particle index `i`, partner `j`
//! (a wall is `−index − 1`), contact point, overlap, tangential overlap, `force·n` (signed),
//! `|tangential force|`, unit normal, unit tangential-force direction.
//!
//! A particle–particle contact is written twice, `(i, j, n, t)` and `(j, i, −n, −t)`, with the
//! same contact point; the normal points from `j` to `i`, and the force on `i` is
//! `fn n + ft t`. For walls MercuryDPM writes the normal flipped (pointing from the particle
//! into the wall; its source calls this "an old bug"), so the force on the particle is
//! `−(fn n + ft t)`. Verified against the particles of the matching `.data` snapshot in the
//! tests: δ = r_i + r_j − |x_i − x_j|, n = (x_i − x_j)/|x_i − x_j| and c = x_i − (r_i − δ/2) n.

use super::line_source::{numbers, LineSource};
use crate::error::ReadError;
use granavg_model::{Contacts, Partner, Snapshot, Vector};
use std::collections::HashSet;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// One `.fstat` snapshot: particle–particle contacts (each once) and particle–wall contacts.
#[derive(Debug, Clone, Default)]
pub struct FstatSnapshot {
    pub time: f64,
    /// [`super::time_key`] of `time`, to pair with `.data` snapshots.
    pub timestep: u64,
    /// 1 when columns 4–6 are the contact point, 0 in older files.
    pub marker: u32,
    pub lo: Vector,
    pub hi: Vector,
    /// Particle–particle contacts, the mirrored second row of each dropped.
    pub contacts: Contacts,
    /// Particle–wall contacts (partner `Wall(index)`).
    pub walls: Contacts,
    /// Line of each kept particle–particle row, for errors found when pairing.
    pub contact_lines: Vec<u64>,
    /// Rows read (both sides of particle–particle contacts, and walls).
    pub rows: usize,
    /// Particle–particle rows whose mirror was not in the snapshot (a fixed partner).
    pub unmirrored: usize,
    pub path: PathBuf,
    /// Line of the snapshot's first header line.
    pub header_line: u64,
}

/// Streams the snapshots of one `.fstat` file.
pub struct MercuryFstatReader<R> {
    src: LineSource<R>,
    values: Vec<f64>,
    seen: HashSet<(u64, u64, [u64; 3])>,
}

impl MercuryFstatReader<std::io::BufReader<std::fs::File>> {
    /// Opens a `.fstat` file.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let f = std::fs::File::open(path)
            .map_err(|e| ReadError::in_file(path, format!("cannot open: {e}")))?;
        Ok(Self::new(path, std::io::BufReader::new(f)))
    }
}

fn start(c: &mut Contacts, with_cp: bool) {
    c.clear();
    c.set_all_absent();
    c.force.start();
    c.force_normal.start();
    c.force_tangential.start();
    c.overlap.start();
    if with_cp {
        c.contact_point.start();
    }
}

impl<R: BufRead> MercuryFstatReader<R> {
    /// Reads `.fstat` text from `src`, naming it `path` in errors.
    pub fn new(path: &Path, src: R) -> Self {
        MercuryFstatReader {
            src: LineSource::new(path, src),
            values: Vec::new(),
            seen: HashSet::new(),
        }
    }

    fn header(&mut self, k: usize) -> Result<(), ReadError> {
        if !self.src.advance()? {
            return Err(self.src.err(format!(
                "file ends inside a snapshot header (expected header line {k} of 3)"
            )));
        }
        let t = self.src.buf.trim_start();
        let Some(rest) = t.strip_prefix('#') else {
            return Err(self
                .src
                .err(format!("expected header line {k} of 3, starting with '#'")));
        };
        if k == 3 {
            // Radii and moments: informative, may be nan.
            return Ok(());
        }
        numbers(rest, &mut self.values).map_err(|m| self.src.err(format!("header: {m}")))?;
        let want = if k == 1 { 2 } else { 6 };
        if self.values.len() != want {
            return Err(self.src.err(format!(
                "header line {k} has {} values, expected {}",
                self.values.len(),
                if k == 1 {
                    "2 (# t marker)"
                } else {
                    "6 (# xmin ymin zmin xmax ymax zmax)"
                }
            )));
        }
        Ok(())
    }

    /// Refills `frame` with the next snapshot; `Ok(false)` at the end of the file.
    pub fn next(&mut self, frame: &mut FstatSnapshot) -> Result<bool, ReadError> {
        loop {
            if !self.src.advance()? {
                return Ok(false);
            }
            if !self.src.buf.trim().is_empty() {
                break;
            }
        }
        self.src.push_back();
        frame.path.clone_from(&self.src.path);
        self.header(1)?;
        frame.header_line = self.src.line;
        frame.time = self.values[0];
        frame.timestep = super::time_key(frame.time).ok_or_else(|| {
            self.src
                .err(format!("header: time {} is negative", frame.time))
        })?;
        let m = self.values[1];
        if m != 0.0 && m != 1.0 {
            return Err(self
                .src
                .err(format!("header marker is {m}, expected 0 or 1")));
        }
        frame.marker = m as u32;
        self.header(2)?;
        let v = &self.values;
        frame.lo = Vector::new(v[0], v[1], v[2]);
        frame.hi = Vector::new(v[3], v[4], v[5]);
        self.header(3)?;
        let with_cp = frame.marker == 1;
        start(&mut frame.contacts, with_cp);
        start(&mut frame.walls, with_cp);
        frame.contact_lines.clear();
        frame.rows = 0;
        frame.unmirrored = 0;
        self.seen.clear();
        let mut mirrors = 0usize;
        loop {
            if !self.src.advance()? {
                break;
            }
            let t = self.src.buf.trim();
            if t.is_empty() {
                continue;
            }
            if t.starts_with('#') {
                self.src.push_back();
                break;
            }
            numbers(t, &mut self.values).map_err(|m| self.src.err(m))?;
            let v = &self.values;
            if v.len() != 16 {
                return Err(self.src.err(format!(
                    "contact row has {} values, expected 16 (t i j cx cy cz delta deltat fn ft nx ny nz tx ty tz)",
                    v.len()
                )));
            }
            let int = |x: f64, what: &str| -> Result<i64, ReadError> {
                if x.fract() != 0.0 || x.abs() > 9.0e15 {
                    Err(self
                        .src
                        .err(format!("{what} is {x}, expected an integer index")))
                } else {
                    Ok(x as i64)
                }
            };
            let i = int(v[1], "column 2 (particle index)")?;
            let j = int(v[2], "column 3 (partner index)")?;
            if i < 0 {
                return Err(self.src.err(format!(
                    "column 2 (particle index) is {i}, expected a particle (non-negative)"
                )));
            }
            frame.rows += 1;
            let cp = Vector::new(v[3], v[4], v[5]);
            let n = Vector::new(v[10], v[11], v[12]);
            let tdir = Vector::new(v[13], v[14], v[15]);
            let (fnv, ftv) = (v[8] * n, v[9] * tdir);
            let (c, fnv, ftv) = if j < 0 {
                let wall = u32::try_from(-j - 1)
                    .map_err(|_| self.src.err(format!("wall index {j} is out of range")))?;
                frame.walls.id1.push(i as u64);
                frame.walls.partner.push(Partner::Wall(wall));
                (&mut frame.walls, -fnv, -ftv)
            } else {
                let key = (
                    i.min(j) as u64,
                    i.max(j) as u64,
                    [cp.x.to_bits(), cp.y.to_bits(), cp.z.to_bits()],
                );
                if !self.seen.insert(key) {
                    // The mirrored row of a contact already kept.
                    mirrors += 1;
                    continue;
                }
                frame.contacts.id1.push(i as u64);
                frame.contacts.partner.push(Partner::Particle(j as u64));
                frame.contact_lines.push(self.src.line);
                (&mut frame.contacts, fnv, ftv)
            };
            c.force.push(fnv + ftv);
            c.force_normal.push(fnv);
            c.force_tangential.push(ftv);
            c.overlap.push(v[6]);
            if with_cp {
                c.contact_point.push(cp);
            }
        }
        frame.unmirrored = frame.contacts.len() - mirrors;
        Ok(true)
    }
}

/// Completes `frame` with the particles of the `.data` snapshot at the same time: checks that
/// every index names a particle and fills `branch = x_i − x_j` (minimum image along periodic
/// axes of `particles.sim_box`), `pos1`, `pos2`.
pub fn attach_fstat(particles: &Snapshot, frame: &mut FstatSnapshot) -> Result<(), ReadError> {
    let p = &particles.particles;
    let index = |id: u64| -> Option<usize> {
        // .data ids are the row numbers 0..N.
        let r = id as usize;
        (r < p.len() && p.id[r] == id).then_some(r)
    };
    let c = &mut frame.contacts;
    c.branch.start();
    c.pos1.start();
    c.pos2.start();
    for k in 0..c.len() {
        let line = frame.contact_lines.get(k).copied().unwrap_or(0);
        let Partner::Particle(j) = c.partner[k] else {
            continue;
        };
        let i = c.id1[k];
        let unknown = |id: u64| {
            ReadError::at_line(
                &frame.path,
                line,
                format!("contact names particle {id}, but the .data snapshot at t = {} has {} particles", frame.time, p.len()),
            )
        };
        let ri = index(i).ok_or_else(|| unknown(i))?;
        let rj = index(j).ok_or_else(|| unknown(j))?;
        let d = particles
            .sim_box
            .minimum_image(&(p.position[ri] - p.position[rj]));
        c.branch.push(d);
        c.pos1.push(p.position[ri]);
        c.pos2.push(p.position[rj]);
    }
    for k in 0..frame.walls.len() {
        let i = frame.walls.id1[k];
        if index(i).is_none() {
            return Err(ReadError::at_timestep(
                &frame.path,
                particles.timestep,
                format!("wall contact {k} names particle {i}, but the .data snapshot at t = {} has {} particles", frame.time, p.len()),
            ));
        }
    }
    Ok(())
}
