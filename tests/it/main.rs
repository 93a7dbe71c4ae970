//! granavg's integration tests: one binary, one module per topic.

mod cli;
mod fixtures_engines;
mod readers_yade;
mod support;
mod volumes;
