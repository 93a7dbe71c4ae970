//! Errors of scene loading and running.

use std::path::PathBuf;
use thiserror::Error;

/// Everything that can go wrong in the simulator, each naming where.
#[derive(Debug, Error)]
pub enum SimError {
    /// A scene file that does not parse or names something unknown.
    #[error("{file}:{line}: {message}")]
    Scene {
        file: String,
        line: usize,
        message: String,
    },
    /// A scene that parses but cannot be simulated as given.
    #[error("{scene}: {message}")]
    Invalid { scene: String, message: String },
    /// A time step beyond the stability limit of the stiffest contact.
    #[error("{scene}: dt = {dt:e} s exceeds the stability limit {limit:e} s of the stiffest contact (2/ω_max); the safe default is {safe:e} s")]
    UnstableDt {
        scene: String,
        dt: f64,
        limit: f64,
        safe: f64,
    },
    /// An output or restart file that cannot be written or read.
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    /// A restart file that does not belong to this scene or is damaged.
    #[error("{path}: {message}")]
    Restart { path: PathBuf, message: String },
}

impl SimError {
    pub(crate) fn invalid(scene: &str, message: impl Into<String>) -> Self {
        SimError::Invalid {
            scene: scene.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        SimError::Io {
            path: path.into(),
            message: e.to_string(),
        }
    }
}
