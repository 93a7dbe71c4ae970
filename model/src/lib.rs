//! The common particle + contact model of granavg.
//!
//! This crate sits at the bottom of the dependency graph: the readers fill it, the
//! simulator produces it, and the averaging engine consumes it. It knows nothing about
//! files or physics beyond the geometry of the simulation box, so that none of those
//! crates has to depend on another to share a snapshot.
//!
//! Storage is column-wise (one `Vec` per field) so that a reader can refill the same
//! [`Snapshot`] snapshot after snapshot without reallocating, and so that the engine can
//! stream over one field at a time.

pub mod column;
pub mod contacts;
pub mod error;
pub mod id_index;
pub mod math;
pub mod particles;
pub mod sim_box;
pub mod snapshot;

pub use column::Column;
pub use contacts::{Contacts, Partner};
pub use error::ModelError;
pub use id_index::IdIndex;
pub use math::{Arith, Dimension, Matrix, Real, Vector};
pub use particles::Particles;
pub use sim_box::{Boundary, SimBox};
pub use snapshot::{step_time, Snapshot};
