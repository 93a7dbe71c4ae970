//! File formats of DEM engines, to and from the granavg model.
//!
//! Every format is registered by name in one table (see the `format` module once it
//! lands), LAMMPS-style, so that `--format` and `info` list exactly what is known.
//! Readers stream: each call refills one [`granavg_model::Snapshot`] in place.

pub mod error;

pub use error::{Position, ReadError};
