//! The `rotorsim` front-end library: what the command-line program does, as
//! functions that other front ends (the Python module in `python/`) call too.
//! Each command's arguments are its clap struct; the pure simulation is in
//! `rotorsim_model`.

pub mod ablation;
pub mod autopilot_cmd;
pub mod bridge_cmd;
pub mod chart;
pub mod claims;
pub mod compare;
pub mod decimate;
pub mod identify;
pub mod linearize;
pub mod plant_fmu;
pub mod platform;
pub mod report;
pub mod seed_claims;
pub mod simulate;
pub mod sweep;
pub mod trace_writer;
pub mod worker_pool;
