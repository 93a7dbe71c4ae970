//! granavg's integration tests: one binary, one module per topic.

mod cli;
mod fixtures_engines;
mod support;
mod volumes;
