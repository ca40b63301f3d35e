//! System identification (docs/model.md#identification, seed 003 ch. 3–5): excitation
//! signals, ARX least squares, NN-NARX trained by Levenberg–Marquardt, transfer
//! functions, free-run validation, and the four TRMS identification experiments.
//! Pure computation, no I/O.

pub mod arx;
pub mod lm;
pub mod narx;
pub mod signals;
pub mod siso;
pub mod spectrum;
pub mod tf;
pub mod trms_paths;
pub mod validate;

/// Error of an identification step (bad data or an impossible configuration).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IdentError(pub String);

impl IdentError {
    pub fn new(msg: impl Into<String>) -> Self {
        Self(msg.into())
    }
}

impl std::fmt::Display for IdentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for IdentError {}
