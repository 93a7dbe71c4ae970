//! File formats of DEM engines, to and from the granavg model.
//!
//! Every format is registered by name in one table, [`format::FORMATS`], LAMMPS-style,
//! so that `--format` and `info` list exactly what is known. Readers stream: each call
//! refills one [`granavg_model::Snapshot`] in place. [`SnapshotStream`] pairs particle
//! and contact snapshots by TIMESTEP.

pub mod chunk_pipeline;
pub mod contact_layout;
pub mod error;
pub mod file_set;
pub mod format;
pub mod fuzz_entries;
pub mod fuzzing;
pub mod input_script;
pub mod lammps;
pub mod mapped_file;
pub mod mercury;
mod newlines;
mod one_snapshot;
pub mod pieces;
pub mod placed_file;
pub mod read_options;
pub mod reader;
pub mod snapshot_stream;
pub mod source;
pub mod vtk;
pub mod yade;

pub use contact_layout::{ContactField, ContactFields, ContactLayout, SpecError};
pub use error::{ErrorKind, Position, ReadError};
pub use file_set::{open_contacts, open_particles, FileSet};
pub use format::{Engine, Format, Kind, FORMATS};
pub use input_script::{InputScript, ScriptTime};
pub use read_options::ReadOptions;
pub use reader::{ColumnInfo, ContactReader, ContactSnapshot, ParticleReader};
pub use snapshot_stream::SnapshotStream;
pub use source::{LineReader, Source};
