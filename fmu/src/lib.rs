//! rotorsim FMUs: one cdylib exporting the complete FMI 2.0 and FMI 3.0
//! co-simulation function sets (the two name sets do not collide). The glue
//! ([`glue`]) is generic over [`rotorsim_model::cosim::CosimModel`]; the model
//! is chosen at instantiation by its GUID / instantiationToken, so the same
//! binary serves every model of [`rotorsim_model::cosim::MODELS`]
//! (`fmu-tool list` prints them).
//!
//! [`fmi2`] and [`fmi3`] are thin `extern "C"` wrappers: each function names
//! its arguments and calls the glue, which holds everything the two versions
//! share. The model descriptions are generated from the same variable tables
//! by the workspace root's `build.rs` (see `docs/fmu.md`); [`ssp`] writes the
//! SSP 1.0 system files of `rotorsim_model::cosim::SYSTEMS`.

pub mod fmi2;
pub mod fmi3;
pub mod glue;
pub mod ssp;
