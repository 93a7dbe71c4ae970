//! Errors of model consistency checks.

use thiserror::Error;

/// A snapshot that is inconsistent in itself.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("particle column {column} has {got} values for {expected} particles")]
    ParticleColumnLength {
        column: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("contact column {column} has {got} values for {expected} contacts")]
    ContactColumnLength {
        column: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("duplicate particle id {0}")]
    DuplicateId(u64),
    #[error("contact {index} names unknown particle id {id}")]
    UnknownParticle { index: usize, id: u64 },
}
