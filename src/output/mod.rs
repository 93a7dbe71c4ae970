//! Writers of a [`crate::engine::FieldTable`]: CSV, JSON, VTK and SVG plots, each written
//! to a temporary file and renamed into place, so a failed run never leaves a
//! complete-looking output.

pub mod atomic_file;
pub mod csv_writer;
pub mod error;
pub mod figure;
pub mod json_writer;
mod parallel_rows;
pub mod plots;
pub mod series_writer;
pub mod stale_outputs;
pub mod vtk_writer;

pub use atomic_file::AtomicFile;
pub use error::OutputError;
pub use stale_outputs::StaleOutputs;
