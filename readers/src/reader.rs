//! The streaming reader traits every format implements.

use crate::error::ReadError;
use crate::source::Source;
use granavg_model::{Contacts, Real, SimBox, Snapshot};
use std::path::{Path, PathBuf};

/// What one column of a file was understood as (for `granavg info`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ColumnInfo {
    /// 1-based column index (or array index for formats without columns).
    pub index: usize,
    /// The name the file gives it (`x`, `c_cpgl[13]`, `radius`, ...).
    pub name: String,
    /// What granavg took it to mean (`position x`, `id1`, `ignored`, ...).
    pub meaning: String,
}

impl ColumnInfo {
    pub fn new(index: usize, name: impl Into<String>, meaning: impl Into<String>) -> Self {
        ColumnInfo {
            index,
            name: name.into(),
            meaning: meaning.into(),
        }
    }
}

/// The mass of a sphere of radius `r` and density `rho`, as LIGGGHTS' `set density` makes
/// it (`4π/3 r³ ρ`, for spheres in 2D runs too), for files that carry densities instead of
/// masses (LIGGGHTS' `dump custom` and `custom/vtk` `density`).
pub fn sphere_mass(r: Real, rho: Real) -> Real {
    4.0 * std::f64::consts::PI / 3.0 * r * r * r * rho
}

/// A stream of particle snapshots.
///
/// Each call of [`ParticleReader::next`] refills the caller's snapshot in place (its
/// buffers are kept), so memory does not grow with the number of snapshots. Particles are
/// handed out sorted by id.
pub trait ParticleReader: Send {
    /// Refills `snap` with the next snapshot; `Ok(false)` at the end of the stream.
    /// Fills `timestep`, `time`, `sim_box`, `dimension` and `particles`; leaves the
    /// contacts alone.
    fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError>;
    /// The file the last snapshot came from.
    fn path(&self) -> &Path;
    /// The line where the last snapshot began (0 for formats without lines).
    fn snapshot_line(&self) -> u64 {
        0
    }
    /// The columns of the last snapshot, as understood.
    fn columns(&self) -> &[ColumnInfo];
    /// The registered format name (see [`crate::format::FORMATS`]).
    fn format(&self) -> &'static str;
    /// What the reader could not take from the files and left out, each said once
    /// (MercuryDPM: a periodic boundary it cannot image); [`crate::SnapshotStream`] adds
    /// them to its warnings.
    fn notes(&self) -> &[String] {
        &[]
    }
    /// Goes on with `source`, the next file of a series in the same format, as a reader
    /// freshly opened on it would, but keeping this reader's buffers: a series of
    /// one-snapshot files then reuses them instead of faulting in fresh memory per file.
    /// Gives `source` back where the format does not support it (the caller opens anew).
    fn recycle(&mut self, source: Source) -> Option<Source> {
        Some(source)
    }
}

/// One snapshot of contacts, as a contact file gives it.
#[derive(Debug, Clone, Default)]
pub struct ContactSnapshot {
    pub timestep: u64,
    pub time: Option<Real>,
    /// The box the contact file states, where it states one.
    pub sim_box: Option<SimBox>,
    pub contacts: Contacts,
    /// The file this snapshot came from.
    pub path: PathBuf,
    /// Line of the box header (0 where the format has none), for box disagreements.
    pub box_line: u64,
    /// Line of the first contact row where contact `i` is on line `first_row_line + i`
    /// (0 where rows are not lines).
    pub first_row_line: u64,
    /// Whether `contacts.branch` holds x1 − x2 as the file's positions give it, not yet
    /// minimum-imaged: [`crate::snapshot_stream::complete`] images it against the particle
    /// snapshot's box (a reader asked for the branch vector but not the positions).
    pub branch_unimaged: bool,
    /// Rows of the file that [`ContactReader::attach`] left out (each kind named once in
    /// `warnings`): `info` reports them next to the contacts read.
    pub left_out: usize,
    /// What `attach` found worth telling the user (why rows were left out, forces it could
    /// not read): the stream hands them on to fields.json and the summary.
    pub warnings: Vec<String>,
}

impl ContactSnapshot {
    /// Empties for refilling, keeping buffers.
    pub fn clear(&mut self) {
        self.timestep = 0;
        self.time = None;
        self.sim_box = None;
        self.contacts.clear();
        self.box_line = 0;
        self.first_row_line = 0;
        self.branch_unimaged = false;
        self.left_out = 0;
        self.warnings.clear();
    }

    /// An error about contact `row`, at its line where rows are lines.
    pub fn row_error(&self, row: usize, message: impl Into<String>) -> ReadError {
        if self.first_row_line > 0 {
            ReadError::at_line(&self.path, self.first_row_line + row as u64, message)
        } else {
            ReadError::at_timestep(&self.path, self.timestep, message)
        }
    }
}

/// A stream of contact snapshots (particle–particle, or particle–wall).
pub trait ContactReader: Send {
    /// Refills `frame` with the next snapshot; `Ok(false)` at the end of the stream.
    fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError>;
    /// Completes `frame` once the particle snapshot of the same TIMESTEP is known: formats
    /// whose contacts carry no ids match them to particles here, and inferred column
    /// layouts are confirmed numerically. The default does nothing.
    fn attach(
        &mut self,
        _particles: &Snapshot,
        _frame: &mut ContactSnapshot,
    ) -> Result<(), ReadError> {
        Ok(())
    }
    /// The file the last snapshot came from.
    fn path(&self) -> &Path;
    /// The columns of the last snapshot, as understood.
    fn columns(&self) -> &[ColumnInfo];
    /// The registered format name.
    fn format(&self) -> &'static str;
    /// Whether the contacts are particle–wall contacts (partner is a wall).
    fn is_wall(&self) -> bool {
        false
    }
    /// As [`ParticleReader::recycle`]; `wall` as given to the format's opener.
    fn recycle(&mut self, source: Source, _wall: bool) -> Option<Source> {
        Some(source)
    }
}
