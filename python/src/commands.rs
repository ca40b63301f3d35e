//! `compare`, `identify` and `sweep`: the CLI's commands, their arguments parsed
//! by the CLI's own clap definitions (so defaults and checks are the CLI's), and
//! the pieces of a sweep that another backend (Ray) schedules itself.

use clap::{Args, Parser};
use pyo3::prelude::*;
use rotorsim::sweep;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::{guarded, value_error};

#[derive(Parser)]
#[command(no_binary_name = true)]
struct Argv<A: Args> {
    #[command(flatten)]
    args: A,
}

/// The arguments, or clap's message as a ValueError: its first line, without
/// the `error: ` prefix and the "try '--help'" advice that suit a terminal.
fn parse<A: Args>(argv: Vec<String>) -> PyResult<A> {
    Argv::<A>::try_parse_from(argv)
        .map(|a| a.args)
        .map_err(|e| {
            let text = e.render().to_string();
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            let first = first.trim().strip_prefix("error: ").unwrap_or(first.trim());
            value_error(anyhow::anyhow!("{first}"))
        })
}

/// `f` on a worker thread with a stop flag that this thread sets once the
/// interpreter sees a signal (Ctrl-C). Python runs its signal handlers on the
/// main thread only, between instructions; the work goes on elsewhere so that
/// this thread can look every 20 ms. The signal's exception, if one came and
/// the work did not stop for it (`stopped` false), is returned instead.
fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&AtomicBool) -> anyhow::Result<T> + Send,
    stopped: impl Fn(&T) -> bool,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let mut signal: Option<PyErr> = None;
    let r = py.detach(|| {
        std::thread::scope(|s| {
            let work = s.spawn(|| f(&stop));
            while !work.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(20));
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        signal = Some(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            }
            work.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
        })
    });
    let r = r.map_err(value_error)?;
    match signal {
        Some(e) if !stopped(&r) => Err(e),
        _ => Ok(r),
    }
}

/// `rotorsim compare` with these arguments; its exit code (the files are in
/// --out; 130 when Ctrl-C stopped it, with nothing written).
#[pyfunction]
fn compare(py: Python<'_>, argv: Vec<String>) -> PyResult<i32> {
    guarded(|| {
        let args: rotorsim::compare::CompareArgs = parse(argv)?;
        interruptible(
            py,
            |stop| rotorsim::compare::run_until(&args, stop),
            |code| *code == 130,
        )
    })
}

/// `rotorsim identify` with these arguments (--out given); identify.json's text.
#[pyfunction]
fn identify(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    guarded(|| {
        let args: rotorsim::identify::IdentifyArgs = parse(argv)?;
        let out = args
            .out
            .clone()
            .ok_or_else(|| value_error(anyhow::anyhow!("identify: --out is required here")))?;
        py.detach(|| rotorsim::identify::run(&args))
            .map_err(value_error)?;
        std::fs::read_to_string(out.join("identify.json"))
            .map_err(|e| value_error(anyhow::anyhow!("reading identify.json: {e}")))
    })
}

/// The local sweep backend: `rotorsim sweep` with these arguments (--out given)
/// on a rayon pool; (exit code, summary.json's text or "" when interrupted).
#[pyfunction]
fn sweep_local(py: Python<'_>, argv: Vec<String>) -> PyResult<(i32, String)> {
    guarded(|| {
        let args: sweep::SweepArgs = parse(argv)?;
        let out = args
            .out
            .clone()
            .ok_or_else(|| value_error(anyhow::anyhow!("sweep: --out is required here")))?;
        let src = args.campaign.clone().unwrap_or_default();
        interruptible(
            py,
            |stop| -> anyhow::Result<(i32, String)> {
                let l = sweep::load_source(&src, args.samples)?;
                let code = sweep::run_campaign_until(&l, &args, &out, stop)?;
                if code != 0 {
                    return Ok((code, String::new()));
                }
                let s = sweep::finish(&l, &out, args.results.as_deref(), false)?;
                Ok((0, serde_json::to_string(&s)?))
            },
            |(code, _)| *code == 130,
        )
    })
}

/// Plan a sweep for a backend that schedules its own workers: create or resume
/// `out/samples.csv`; (campaign text, base scenario text or None, controllers,
/// pending (sample, controller index) pairs).
#[pyfunction]
#[pyo3(signature = (campaign, out, samples=None, resume=false))]
#[allow(clippy::type_complexity)]
fn sweep_plan(
    campaign: &str,
    out: &str,
    samples: Option<i64>,
    resume: bool,
) -> PyResult<(String, Option<String>, Vec<String>, Vec<(u64, usize)>)> {
    guarded(|| {
        let l = sweep::load_source(campaign, samples).map_err(value_error)?;
        let (text, base) = sweep::portable(campaign).map_err(value_error)?;
        let p = sweep::begin(&l, std::path::Path::new(out), resume).map_err(value_error)?;
        Ok((text, base, l.campaign.controllers.clone(), p.jobs))
    })
}

/// Run these (sample, controller index) pairs of a portable campaign in this
/// worker; their samples.csv records, in the given order.
#[pyfunction]
#[pyo3(signature = (source, text, base, samples, jobs))]
fn sweep_run_pairs(
    py: Python<'_>,
    source: &str,
    text: &str,
    base: Option<&str>,
    samples: Option<i64>,
    jobs: Vec<(u64, usize)>,
) -> PyResult<Vec<Vec<String>>> {
    guarded(|| {
        let l = sweep::load_parts(source, text, base, samples).map_err(value_error)?;
        let nc = l.campaign.controllers.len();
        if let Some((k, c)) = jobs
            .iter()
            .find(|(k, c)| *c >= nc || *k >= l.campaign.samples)
        {
            return Err(value_error(anyhow::anyhow!(
                "pair (sample {k}, controller {c}) is outside the campaign ({} samples, {nc} controllers)",
                l.campaign.samples
            )));
        }
        Ok(py.detach(|| {
            jobs.iter()
                .map(|&(k, c)| sweep::run_pair(&l, k, &l.campaign.controllers[c]).0)
                .collect()
        }))
    })
}

/// Append records returned by [`sweep_run_pairs`] to `out/samples.csv`.
#[pyfunction]
fn sweep_append(out: &str, records: Vec<Vec<String>>) -> PyResult<()> {
    guarded(|| sweep::append_rows(std::path::Path::new(out), &records).map_err(value_error))
}

/// Finish a campaign whose pairs are all in `out/samples.csv`: sort it, write
/// `--results PATH` checked as `sweep`, `claims` and `compare` check it before
/// their runs (not a folder, its folder created, an existing file writable).
#[pyfunction]
fn check_results_path(path: &str) -> PyResult<()> {
    guarded(|| sweep::check_results_target(std::path::Path::new(path)).map_err(value_error))
}

/// summary.json and report.html; summary.json's text.
#[pyfunction]
#[pyo3(signature = (campaign, out, samples=None, results=None))]
fn sweep_finish(
    campaign: &str,
    out: &str,
    samples: Option<i64>,
    results: Option<&str>,
) -> PyResult<String> {
    guarded(|| {
        let l = sweep::load_source(campaign, samples).map_err(value_error)?;
        let pending = sweep::begin(&l, std::path::Path::new(out), true).map_err(value_error)?;
        if !pending.jobs.is_empty() {
            return Err(value_error(anyhow::anyhow!(
                "{out}/samples.csv lacks {} of the campaign's runs",
                pending.jobs.len()
            )));
        }
        let s = sweep::finish(
            &l,
            std::path::Path::new(out),
            results.map(std::path::Path::new),
            false,
        )
        .map_err(value_error)?;
        serde_json::to_string(&s).map_err(|e| value_error(e.into()))
    })
}

/// The built-in campaigns: [(name, samples, controllers, description)].
#[pyfunction]
#[allow(clippy::type_complexity)]
fn campaigns() -> PyResult<Vec<(String, u64, Vec<String>, String)>> {
    guarded(|| {
        sweep::BUILTIN
            .iter()
            .map(|(name, text)| {
                let c = rotorsim_model::campaign::Campaign::from_toml(text)
                    .map_err(|e| value_error(anyhow::anyhow!("{name}: {e}")))?;
                Ok((name.to_string(), c.samples, c.controllers, c.description))
            })
            .collect()
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_run_pairs, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_append, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_finish, m)?)?;
    m.add_function(wrap_pyfunction!(check_results_path, m)?)?;
    m.add_function(wrap_pyfunction!(campaigns, m)?)?;
    Ok(())
}
