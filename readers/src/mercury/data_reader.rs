//! MercuryDPM `.data` files: particle snapshots, 2D or 3D.
//!
//! Each snapshot is a header line and then one line per particle:
//! - 3D: header `N t xmin ymin zmin xmax ymax zmax`, rows `x y z vx vy vz r α β γ ωx ωy ωz info`
//!   (14 values);
//! - 2D: header `N t xmin ymin xmax ymax`, rows `x y vx vy r α ω info` (8 values).
//!
//! The dimension is decided by the first header (6 or 8 values). `info` is the species index
//! by default (MercuryDPM's `getInfo()`). Particle ids are the row number within the snapshot,
//! which is the index `.fstat` rows use. The files carry no TIMESTEP: `timestep` is
//! [`super::time_key`] of the header's t (so `.data` and `.fstat` snapshots pair when their
//! times are equal), `time` the t itself.

use super::line_source::{numbers, LineSource};
use crate::error::ReadError;
use granavg_model::{Dimension, SimBox, Snapshot, Vector};
use std::io::BufRead;
use std::path::Path;

/// Streams the snapshots of one `.data` file.
pub struct MercuryDataReader<R> {
    src: LineSource<R>,
    dim: Option<Dimension>,
    index: u64,
    values: Vec<f64>,
    header_line: u64,
}

impl MercuryDataReader<std::io::BufReader<std::fs::File>> {
    /// Opens a `.data` file.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let f = std::fs::File::open(path)
            .map_err(|e| ReadError::in_file(path, format!("cannot open: {e}")))?;
        Ok(Self::new(path, std::io::BufReader::new(f)))
    }
}

impl<R: BufRead> MercuryDataReader<R> {
    /// Reads `.data` text from `src`, naming it `path` in errors.
    pub fn new(path: &Path, src: R) -> Self {
        MercuryDataReader {
            src: LineSource::new(path, src),
            dim: None,
            index: 0,
            values: Vec::new(),
            header_line: 0,
        }
    }

    /// The dimension, once the first header is read.
    pub fn dimension(&self) -> Option<Dimension> {
        self.dim
    }

    /// The line of the last snapshot's header.
    pub fn snapshot_line(&self) -> u64 {
        self.header_line
    }

    /// Refills `snap` with the next snapshot; `Ok(false)` at the end of the file.
    pub fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        // Skip blank lines between snapshots and at the end.
        loop {
            if !self.src.advance()? {
                return Ok(false);
            }
            if !self.src.buf.trim().is_empty() {
                break;
            }
        }
        self.header_line = self.src.line;
        numbers(&self.src.buf, &mut self.values)
            .map_err(|m| self.src.err(format!("header: {m}")))?;
        let nv = self.values.len();
        let dim = match (self.dim, nv) {
            (None, 6) => Dimension::Two,
            (None, 8) => Dimension::Three,
            (Some(Dimension::Two), 6) => Dimension::Two,
            (Some(Dimension::Three), 8) => Dimension::Three,
            (None, _) => {
                return Err(self.src.err(format!(
                    "header has {nv} values, expected 8 (3D: N t xmin ymin zmin xmax ymax zmax) or 6 (2D: N t xmin ymin xmax ymax)"
                )))
            }
            (Some(d), _) => {
                return Err(self.src.err(format!(
                    "header has {nv} values, expected {} as in the first header ({}D)",
                    if d == Dimension::Two { 6 } else { 8 },
                    d.count()
                )))
            }
        };
        self.dim = Some(dim);
        let v = &self.values;
        let n = v[0];
        if n < 0.0 || n.fract() != 0.0 || n > 1e15 {
            return Err(self.src.err(format!(
                "header: particle count {n} is not a non-negative integer"
            )));
        }
        let n = n as u64;
        let (lo, hi) = match dim {
            Dimension::Two => (Vector::new(v[2], v[3], 0.0), Vector::new(v[4], v[5], 0.0)),
            Dimension::Three => (Vector::new(v[2], v[3], v[4]), Vector::new(v[5], v[6], v[7])),
        };
        let key = super::time_key(v[1])
            .ok_or_else(|| self.src.err(format!("header: time {} is negative", v[1])))?;
        snap.clear();
        snap.timestep = key;
        snap.time = Some(v[1]);
        snap.dimension = dim;
        snap.sim_box = SimBox::orthogonal(lo, hi, [false; 3]);
        let p = &mut snap.particles;
        p.set_all_absent();
        p.radius.start();
        p.velocity.start();
        p.omega.start();
        p.kind.start();
        let want = if dim == Dimension::Two { 8 } else { 14 };
        let t = snap.time.unwrap_or(0.0);
        let mut kinds_ok = true;
        // Rows arrive one by one: nothing is sized from the header's N.
        for i in 0..n {
            if !self.src.advance()? {
                return Err(ReadError::at_line(
                    &self.src.path,
                    self.src.line,
                    format!("file ends after {i} of the {n} particles of the snapshot at t = {t} (header line {})", self.header_line),
                ));
            }
            numbers(&self.src.buf, &mut self.values).map_err(|m| self.src.err(m))?;
            let v = &self.values;
            if v.len() != want {
                let what = if dim == Dimension::Two {
                    "8 (2D: x y vx vy r alpha omega info)"
                } else {
                    "14 (3D: x y z vx vy vz r alpha beta gamma omegax omegay omegaz info)"
                };
                return Err(self.src.err(format!(
                    "particle row has {} values, expected {what}",
                    v.len()
                )));
            }
            let (x, vel, r, w, info) = match dim {
                Dimension::Two => (
                    Vector::new(v[0], v[1], 0.0),
                    Vector::new(v[2], v[3], 0.0),
                    v[4],
                    // MercuryDPM writes −ω_z in 2D (xballs plots (x, y) on its xz plane;
                    // `outputXBallsDataParticle`, format 8) and negates it back when it reads
                    // its own files (`DPMBase::readNextDataFile`): so do we.
                    Vector::new(0.0, 0.0, -v[6]),
                    v[7],
                ),
                Dimension::Three => (
                    Vector::new(v[0], v[1], v[2]),
                    Vector::new(v[3], v[4], v[5]),
                    v[6],
                    Vector::new(v[10], v[11], v[12]),
                    v[13],
                ),
            };
            if r <= 0.0 {
                return Err(self.src.err(format!("radius {r} is not positive")));
            }
            p.id.push(i);
            p.position.push(x);
            p.velocity.push(vel);
            p.radius.push(r);
            p.omega.push(w);
            if info >= 0.0 && info.fract() == 0.0 && info <= u32::MAX as f64 {
                p.kind.push(info as u32);
            } else {
                kinds_ok = false;
                p.kind.push(0);
            }
        }
        if !kinds_ok {
            p.kind.set_absent();
        }
        self.index += 1;
        Ok(true)
    }
}
