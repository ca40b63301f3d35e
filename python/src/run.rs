//! `simulate`, `scenarios` and `controllers`: one scenario through the CLI's
//! observed run (`rotorsim::simulate::observe_run`), its trace kept as columns
//! that become numpy arrays without a copy.

use std::ops::ControlFlow;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rotorsim::simulate::{observe_run, set_controller_and_duration, Ending};
use rotorsim_model::sink::RowSink;

use crate::{guarded, value_error};

/// The most trace `simulate` keeps in memory. A longer run would grow its
/// columns until an allocation fails, which aborts the interpreter instead of
/// raising; 8 GB is about three hours of flight at 1 kHz.
const MAX_TRACE_BYTES: u64 = 8_000_000_000;

/// The trace, one growing vector per column.
struct Columns(Vec<Vec<f64>>);

impl RowSink for Columns {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        for (c, v) in self.0.iter_mut().zip(row) {
            c.push(*v);
        }
        ControlFlow::Continue(())
    }
}

/// simulate(scenario, controller, duration, overrides) ->
/// (columns, units, arrays, summary JSON, scenario TOML)
#[pyfunction]
#[pyo3(signature = (scenario=None, controller=None, duration=None, overrides=None))]
#[allow(clippy::type_complexity)]
fn simulate<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    controller: Option<&str>,
    duration: Option<f64>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<(
    Vec<String>,
    Vec<&'static str>,
    Vec<Bound<'py, PyArray1<f64>>>,
    String,
    String,
)> {
    guarded(|| {
        let (mut s, metrics_start) =
            crate::value::scenario_and_metrics_start(scenario, overrides)?.map_err(value_error)?;
        // `duration` as `--duration` applies it, which moves a preset's
        // metrics_start past the end to 0; one the caller set is kept, and the
        // validation refuses it past the end as it would without `duration`
        match duration {
            Some(d) if metrics_start => {
                s.sim.duration = d;
                set_controller_and_duration(&mut s, controller, None)
            }
            _ => set_controller_and_duration(&mut s, controller, duration),
        }
        .map_err(value_error)?;
        let mut sim = s.build().map_err(|e| value_error(anyhow::anyhow!("{e}")))?;
        let columns = sim.closed_loop.columns();
        let units = sim.closed_loop.units();
        let log_every = s.sim.log_every.max(1) as u64;
        let all_rows = sim.total_steps / log_every + 2;
        let bytes = all_rows.saturating_mul(8 * columns.len() as u64);
        if bytes > MAX_TRACE_BYTES {
            // the smallest log_every whose trace fits
            let max_rows = MAX_TRACE_BYTES / (8 * columns.len() as u64);
            let every = sim.total_steps.div_ceil(max_rows.saturating_sub(2).max(1));
            return Err(value_error(anyhow::anyhow!(
                "the trace of this run would take {:.1} GB in memory ({all_rows} rows of {} \
                 columns), more than the {} GB kept: set sim.log_every to {every} or more, \
                 shorten the duration, or run `rotorsim simulate`, which streams its trace \
                 to a file",
                bytes as f64 / 1e9,
                columns.len(),
                MAX_TRACE_BYTES / 1_000_000_000
            )));
        }
        // room for the whole trace up front (up to a million rows; it grows beyond)
        let rows = all_rows.min(1 << 20) as usize;
        let mut trace = Columns(vec![Vec::with_capacity(rows); columns.len()]);
        // The run holds no Python object: it runs with the interpreter released and
        // looks for Ctrl-C (SIGINT) every 1000 steps.
        let mut interrupt: Option<PyErr> = None;
        let outcome = py.detach(|| {
            observe_run(&s, &mut sim, &mut trace, |_| {
                match Python::attach(|py| py.check_signals()) {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        interrupt = Some(e);
                        ControlFlow::Break(())
                    }
                }
            })
        });
        if let (Ending::Stopped, Some(e)) = (&outcome.ending, interrupt) {
            return Err(e);
        }
        let (status, reason, _) = outcome.status();
        let summary = serde_json::to_string(&outcome.summary(&s, status, reason))
            .map_err(|e| value_error(e.into()))?;
        let arrays = trace
            .0
            .into_iter()
            .map(|c| PyArray1::from_vec(py, c))
            .collect();
        Ok((columns, units, arrays, summary, s.to_toml()))
    })
}

/// linearize(scenario, overrides) -> the JSON of `rotorsim linearize --json`.
#[pyfunction]
#[pyo3(signature = (scenario=None, overrides=None))]
fn linearize<'py>(
    scenario: Option<&Bound<'py, PyAny>>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<String> {
    guarded(|| {
        let (s, _) =
            crate::value::scenario_and_metrics_start(scenario, overrides)?.map_err(value_error)?;
        Ok(rotorsim::linearize::linearize(&s).to_json().to_string())
    })
}

/// The scenario presets: [{name, summary}].
#[pyfunction]
fn scenarios<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    guarded(|| {
        let out = PyList::empty(py);
        for p in rotorsim_model::scenario::PRESETS {
            let d = PyDict::new(py);
            d.set_item("name", p.name)?;
            d.set_item("summary", p.summary)?;
            out.append(d)?;
        }
        Ok(out)
    })
}

/// A preset as a complete scenario TOML (what `rotorsim scenarios --show` prints).
#[pyfunction]
fn scenario_toml(name: &str) -> PyResult<String> {
    guarded(|| match rotorsim_model::scenario::preset(name) {
        Some(s) => Ok(format!("preset = \"{name}\"\n{}", s.to_toml())),
        None => Err(value_error(anyhow::anyhow!(
            rotorsim_model::params::unknown_name_message(
                "scenario",
                name,
                rotorsim_model::scenario::preset_names()
            )
        ))),
    })
}

/// The controller registry: [{name, summary, source}], in registry order.
#[pyfunction]
fn controllers<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    guarded(|| {
        let out = PyList::empty(py);
        for e in rotorsim_model::REGISTRY.iter() {
            let d = PyDict::new(py);
            d.set_item("name", e.name)?;
            d.set_item("summary", e.summary)?;
            d.set_item("source", e.source)?;
            out.append(d)?;
        }
        Ok(out)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_toml, m)?)?;
    m.add_function(wrap_pyfunction!(controllers, m)?)?;
    Ok(())
}
