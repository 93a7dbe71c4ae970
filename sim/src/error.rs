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
    /// A number of a scene file outside its physical range; `line` is that of its key where
    /// the file spells it.
    #[error("{file}{}: {message}", line_suffix(.line))]
    BadValue {
        file: String,
        line: Option<usize>,
        message: String,
    },
    /// A SCENE argument that names no built-in scene and no file that can be read.
    #[error("{name}: neither a built-in scene (see `granavg simulate --list`) nor a readable scene file ({reason})")]
    NoScene { name: String, reason: String },
    /// A particle whose position or velocity stopped being finite: the run is unstable.
    #[error("{scene}: step {step} (t = {time} s): particle {id} has a non-finite {what}{}; the run is stopped (an unstable contact law or time step: check k_n, k_t, the damping and dt)", others_suffix(*.others))]
    NonFinite {
        scene: String,
        step: u64,
        time: f64,
        id: u64,
        what: &'static str,
        /// Other particles non-finite at the same step.
        others: usize,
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

fn line_suffix(line: &Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

fn others_suffix(others: usize) -> String {
    match others {
        0 => String::new(),
        n => format!(" (and {n} more particles)"),
    }
}

impl SimError {
    /// The error with `source` (the scene file the user named) in place of the scene's
    /// own name, which a file may share with a built-in scene.
    pub fn in_file(self, source: &str) -> SimError {
        match self {
            SimError::Invalid { message, .. } => SimError::Invalid {
                scene: source.to_string(),
                message,
            },
            SimError::UnstableDt {
                dt, limit, safe, ..
            } => SimError::UnstableDt {
                scene: source.to_string(),
                dt,
                limit,
                safe,
            },
            SimError::NonFinite {
                step,
                time,
                id,
                what,
                others,
                ..
            } => SimError::NonFinite {
                scene: source.to_string(),
                step,
                time,
                id,
                what,
                others,
            },
            e => e,
        }
    }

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
