//! `rotorsim._native`: the Rust side of the Python package `rotorsim`.
//!
//! Every function here is a thin front end over the `rotorsim` library (the
//! CLI's commands) and `rotorsim_model` (the stepper): no physics and no second
//! simulation loop. The Python layer (`rotorsim/__init__.py`) gives them their
//! documented signatures.
//!
//! Errors: bad input raises `ValueError` naming the field (a wrong Python type,
//! `TypeError`); a crash or divergence of the vehicle is a status, not an
//! exception; a Rust panic becomes `RuntimeError` and never unwinds into the
//! interpreter.

mod commands;
mod env;
mod run;
mod value;

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Run `f`, turning a panic into `RuntimeError` (no panic crosses into Python).
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic payload".into());
            Err(PyRuntimeError::new_err(format!(
                "rotorsim internal error (a Rust panic, caught): {msg}"
            )))
        }
    }
}

/// A rotorsim error (bad input of any kind) as `ValueError`, with its context chain.
pub(crate) fn value_error(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// Raise a Rust panic inside the guard: the self-test of the panic guard
/// (`tests/python/test_python_api.py`). It returns only by raising `RuntimeError`.
#[pyfunction]
fn _panic_guard_selftest(message: &str) -> PyResult<()> {
    guarded(|| panic!("{message}"))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(_panic_guard_selftest, m)?)?;
    run::register(m)?;
    commands::register(m)?;
    env::register(m)?;
    Ok(())
}
