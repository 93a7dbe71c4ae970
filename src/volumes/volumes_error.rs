//! Errors in the description of averaging volumes (command-line values and boxes).

use granavg_model::Real;

/// A volume description that cannot be used; each message names the flag or the box
/// and what was expected.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VolumesError {
    /// A comma-separated list that does not parse or has the wrong length.
    #[error("{flag} {value:?}: expected {expected}")]
    BadList {
        flag: &'static str,
        value: String,
        expected: &'static str,
    },
    /// A flag that the geometry needs and did not get.
    #[error("{flag} is required with --geometry {geometry}")]
    Missing {
        flag: &'static str,
        geometry: &'static str,
    },
    /// A region whose extent along an axis is empty or not finite.
    #[error("{what}: the extent along {axis} is [{lo}, {hi}], expected lo < hi (finite)")]
    EmptyRange {
        what: &'static str,
        axis: &'static str,
        lo: Real,
        hi: Real,
    },
    /// More volumes than the 32-bit volume indices hold.
    #[error("--bins {bins}: {count} volumes, more than the {max} supported")]
    TooManyVolumes { bins: String, count: u128, max: u32 },
    /// More bins than the data has dimensions.
    #[error("--bins {bins}: 2D data has no z binning (give at most 2 counts)")]
    TooManyAxes { bins: String },
}
