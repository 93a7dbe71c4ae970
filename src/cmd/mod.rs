//! One file per verb of the command line.

pub mod accuracy;
pub mod average;
pub mod demo;
pub mod info;
pub mod input;
pub mod reproduce;
pub mod simulate;
