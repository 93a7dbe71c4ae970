//! MercuryDPM output: `.data` particle snapshots (2D and 3D) and `.fstat` contact snapshots.
//! Column layouts are in [`data_reader`] and [`fstat_reader`] and in
//! docs/formats-yade-mercury.md.

pub mod data_reader;
pub mod fstat_reader;
pub(crate) mod line_source;

pub use data_reader::MercuryDataReader;
pub use fstat_reader::{attach_fstat, FstatSnapshot, MercuryFstatReader};

/// The TIMESTEP granavg gives a MercuryDPM snapshot of time `t`, whose files carry none: the
/// bit pattern of `t`, which orders like `t` for `t ≥ 0` and is equal exactly when the two
/// files print the same time. `None` for negative or non-finite times.
pub fn time_key(t: f64) -> Option<u64> {
    (t.is_finite() && t >= 0.0).then(|| (t + 0.0).to_bits())
}
