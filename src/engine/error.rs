//! Errors of the averaging engine: bad snapshots, named by their timestep.

use granavg_model::ModelError;
use thiserror::Error;

/// Why a snapshot could not be averaged.
#[derive(Debug, Error)]
pub enum EngineError {
    #[error("snapshot at TIMESTEP {timestep}: {source}")]
    Model {
        timestep: u64,
        #[source]
        source: ModelError,
    },
    #[error("snapshot at TIMESTEP {timestep}: particles have no radius (need a radius column or --radius)")]
    NoRadius { timestep: u64 },
    #[error("snapshot at TIMESTEP {timestep}: particle id {id} has radius {radius} (need a positive, finite radius)")]
    BadRadius { timestep: u64, id: u64, radius: f64 },
    #[error("snapshot at TIMESTEP {timestep}: particle id {id} has mass {mass} (need a mass of zero or more)")]
    BadMass { timestep: u64, id: u64, mass: f64 },
    #[error(
        "snapshot at TIMESTEP {timestep}: no time in the file (need --dt, or --input-script with the run's timestep line, for --t-min/--t-max)"
    )]
    NoTime { timestep: u64 },
    #[error("the box changed the number of volumes from {was} to {now}")]
    VolumeCount { was: usize, now: usize },
    #[error("snapshot at TIMESTEP {timestep}: it is {got}D, but the average is {expected}D")]
    Dimension {
        timestep: u64,
        got: usize,
        expected: usize,
    },
}
