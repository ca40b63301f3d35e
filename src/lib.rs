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
pub mod interrupt;
pub mod linearize;
pub mod plant_fmu;
pub mod platform;
pub mod report;
pub mod seed_claims;
pub mod simulate;
pub mod sweep;
pub mod trace_writer;
pub mod worker_pool;

/// `std::fs::write` whose error names the file (a full disk or a folder
/// without write permission says which output it could not write).
pub fn write_file(
    path: impl AsRef<std::path::Path>,
    contents: impl AsRef<[u8]>,
) -> anyhow::Result<()> {
    let path = path.as_ref();
    std::fs::write(path, contents).map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}
