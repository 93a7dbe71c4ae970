//! granavg's averaging engine: the micro–macro formalism of Luding (2001), from the
//! common particle + contact model to continuum fields.
//!
//! The binary (`src/main.rs`) parses the command line and drives the readers, the
//! simulator and this engine.

pub use granavg_model as model;

pub mod engine;
pub mod output;
pub mod reproduction;
pub mod volumes;
