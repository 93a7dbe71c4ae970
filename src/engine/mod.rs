//! The averaging engine: Eq. (1) and tables 1–3 of Luding (2001) over averaging volumes
//! and a time window. See `docs/formulas.md` for every formula as implemented.

pub mod accumulator;
pub mod averager;
pub mod config;
pub mod contact_geometry;
pub mod error;
pub mod field_table;
pub mod fields;
pub mod imager;
pub mod layout;
pub mod prefetch;
pub mod tensor;
pub mod warnings;

pub use accumulator::Accumulator;
pub use averager::Averager;
pub use config::{AverageConfig, Branch, Coordinates, TimeWindow, WINDOW_EDGE};
pub use error::EngineError;
pub use field_table::{ColumnSpec, FieldTable, TableMeta};
