//! granavg's reference DEM.
//!
//! It produces ground truth for the averaging engine: built-in scenes (the paper's
//! Couette cell, analytic lattices and collisions) and TOML scene files whose named
//! effects are looked up in one registry table. It writes the engines' own file formats
//! through `granavg-readers`, so that the file path and the in-memory path are tested the
//! same way.
