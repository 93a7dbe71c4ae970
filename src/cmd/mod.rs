//! One file per verb of the command line.

pub mod average;
pub mod info;
pub mod input;
