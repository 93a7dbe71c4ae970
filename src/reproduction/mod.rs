//! Reproductions of published results with nothing but granavg's own `simulate` and
//! `average`: the fits, figures and findings made from the fields those verbs write.
//!
//! Each stage is a named step of `granavg reproduce`:
//! 1. simulate the paper's runs (the binary, through `granavg-sim`);
//! 2. average each run's dumps into rings (the binary's `average`, unchanged);
//! 3. [`profile::Profile`] reads the `fields.csv` files back;
//! 4. [`luding2001::Reproduction`] fits the velocity profiles ([`exp_fit::ExpFit`]), judges
//!    the paper's findings ([`finding::Finding`]), draws the figures ([`crate::output::figure`],
//!    [`cell_picture`]) and writes `summary.json` and the README's tables.

pub mod cell_picture;
pub mod exp_fit;
pub mod finding;
pub mod luding2001;
pub mod profile;
pub mod readme;
