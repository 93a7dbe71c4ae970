//! The reader of a file that holds one snapshot: read whole when opened, handed out once.

use crate::error::ReadError;
use crate::reader::{ColumnInfo, ParticleReader};
use granavg_model::Snapshot;
use std::path::{Path, PathBuf};

/// A particle file already read into `snap` by its format's `open` (VTK, YADE's text
/// export: formats whose files carry one state each and are small next to a dump series).
pub(crate) struct OneSnapshot {
    pub snap: Option<Snapshot>,
    pub path: PathBuf,
    pub columns: Vec<ColumnInfo>,
    /// The name of the format in `format::FORMATS`.
    pub format: &'static str,
}

impl ParticleReader for OneSnapshot {
    fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        match self.snap.take() {
            Some(s) => {
                *snap = s;
                Ok(true)
            }
            None => Ok(false),
        }
    }
    fn path(&self) -> &Path {
        &self.path
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }
    fn format(&self) -> &'static str {
        self.format
    }
}
