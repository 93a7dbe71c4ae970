//! MercuryDPM output: `.data` particle snapshots (2D and 3D) and `.fstat` contact snapshots.
//! Column layouts are in [`data_reader`] and [`fstat_reader`] and in
//! docs/formats-yade-mercury.md.

pub mod data_reader;
pub mod formats;
pub mod fstat_reader;
pub(crate) mod line_source;
pub mod restart;

pub use data_reader::MercuryDataReader;
pub use formats::{DATA, FSTAT};
pub use fstat_reader::{attach_fstat, FstatSnapshot, MercuryFstatReader};
pub use restart::MercuryRestart;

/// The TIMESTEP granavg gives a MercuryDPM snapshot of time `t`, whose files carry none:
/// `round(t · 1e9)`, the time in units of 1e-9, which orders like `t` and is equal for the
/// `.data` and `.fstat` snapshots of one output time (both print t alike). `None` for
/// negative, non-finite or too large (≥ 9e6) times, where it would stop being exact.
pub fn time_key(t: f64) -> Option<u64> {
    (0.0..9.0e6).contains(&t).then(|| (t * 1e9).round() as u64)
}
