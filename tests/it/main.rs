//! granavg's integration tests: one binary, one module per topic.

mod accuracy;
mod bench_scripts;
mod cli;
mod demo;
mod engine_fixtures;
mod engine_flow;
mod engine_lattice;
mod engine_output;
mod engine_scenes;
mod fixtures_engines;
mod fuzz_corpus;
mod readers_bad_input;
mod readers_lammps;
mod readers_liggghts_vtk;
mod readers_mercury;
mod readers_robustness;
mod readers_yade;
mod sim_analytic;
mod sim_balance;
mod sim_cli;
mod sim_collision;
mod sim_determinism;
mod sim_liggghts;
mod sim_timestep;
mod support;
mod volumes;
