//! granavg's reference DEM.
//!
//! It produces ground truth for the averaging engine: built-in scenes (the paper's
//! Couette cell, analytic lattices and collisions) and TOML scene files whose named
//! effects are looked up in one registry table ([`effect_registry::EFFECTS`]). It writes
//! the engines' own file formats (LIGGGHTS `dump custom` and `pair/gran/local`), and hands
//! the same [`granavg_model::Snapshot`]s to a callback in memory, so that the file path
//! and the in-memory path can be tested the same way.
//!
//! ```no_run
//! use granavg_sim::{builtin, Simulation};
//! let scene = builtin::scene("couette-quick").unwrap();
//! let mut sim = Simulation::new(&scene).unwrap();
//! let mut snap = granavg_model::Snapshot::default();
//! let end = sim.step_of(scene.scene.t_end);
//! sim.run(end, &mut snap, |_sim, s| {
//!     println!("t = {:?}: {} contacts", s.time, s.contacts.len());
//!     true
//! });
//! ```

// Index loops over several structure-of-arrays columns at once read better than zips.
#![allow(clippy::needless_range_loop)]

pub mod builtin;
pub mod contact_law;
pub mod effect_registry;
pub mod error;
pub mod fuzz_entry;
pub mod liggghts_output;
pub mod restart;
pub mod runner;
pub mod scene;
pub mod setup;
pub mod simulation;
pub mod stepper;
pub mod team;
pub mod timestep;
pub mod validate;

pub use error::SimError;
pub use scene::Scene;
pub use simulation::{Balance, Simulation};
