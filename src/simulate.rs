//! `rotorsim simulate`: one scenario through the stepper, with CSV, metrics JSON,
//! an HTML report and a printed summary. Rows stream to the CSV writer, the
//! online metrics and the report's decimator as they are produced, so memory
//! does not grow with the duration; Ctrl-C, a crash or a panic stops the loop
//! and still leaves a flushed trace and a metrics.json saying why.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use rotorsim_model::compare::{self, Focus};
use rotorsim_model::health::{self, HealthMonitor, HealthWarning};
use rotorsim_model::metrics::Metrics;
use rotorsim_model::online_metrics::OnlineMetrics;
use rotorsim_model::scenario::{self, Scenario, ScenarioSim};
use rotorsim_model::sink::RowSink;
use rotorsim_model::{Plant, StepStatus};
use serde::Serialize;

use crate::decimate::Decimator;
use crate::report;
use crate::trace_writer::{TraceFormat, TraceSink};

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub source: ScenarioSource,
    /// Controller from the registry (see `rotorsim controllers`).
    #[arg(long)]
    pub controller: Option<String>,
    /// Simulated duration [s]. One at or before the scenario's `metrics_start`
    /// (the take-off transient it leaves out) measures the whole run: the
    /// metrics then start at 0. `[sim] duration` in a file is not adjusted.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output directory (default `out/<scenario>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the metrics as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Log every N-th control step to the trace (overrides `[sim] log_every`; the
    /// default 1 logs every step: 40,000 rows, 64 MB of CSV for seed000).
    #[arg(long, value_name = "N")]
    pub log_every: Option<u32>,
    /// Trace file format: csv (trace.csv) or parquet (trace.parquet, float64 columns,
    /// Snappy-compressed; pandas and polars read it).
    #[arg(long, value_enum, default_value_t = TraceFormat::Csv)]
    pub format: TraceFormat,
    /// Fly a co-simulation plant FMU (FMI 2.0) instead of the native plant; needs
    /// `--map` (docs/plant-fmu.md).
    #[arg(long, value_name = "FILE.fmu", requires = "map")]
    pub plant_fmu: Option<PathBuf>,
    /// Map TOML of `--plant-fmu`: its variables for our commands, disturbances,
    /// scale inputs and 12 states, with unit/frame conversions, and its parameters.
    #[arg(long, value_name = "FILE.toml", requires = "plant_fmu")]
    pub map: Option<PathBuf>,
}

/// `--scenario NAME` or `--config FILE`: the scenario a command runs.
#[derive(Args, Debug, Clone, Default)]
pub struct ScenarioSource {
    /// Built-in preset (see `rotorsim scenarios`); default `seed000`.
    #[arg(long, conflicts_with = "config")]
    pub scenario: Option<String>,
    /// Scenario TOML file (may start from a preset with `preset = "..."`).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

impl ScenarioSource {
    /// The scenario file or preset (`seed000` when neither is given), with the
    /// command-line `--controller` and `--duration`.
    pub fn load(&self, controller: Option<&str>, duration: Option<f64>) -> Result<Scenario> {
        load_scenario(
            self.scenario.as_deref(),
            self.config.as_deref(),
            controller,
            duration,
        )
    }
}

/// Load the scenario named by the arguments, with the command-line overrides.
pub fn load_scenario(
    scenario: Option<&str>,
    config: Option<&Path>,
    controller: Option<&str>,
    duration: Option<f64>,
) -> Result<Scenario> {
    let mut s = match (scenario, config) {
        (_, Some(path)) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Scenario::from_toml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?
        }
        (Some(name), None) => scenario::preset(name).ok_or_else(|| {
            anyhow::anyhow!(rotorsim_model::params::unknown_name_message(
                "scenario",
                name,
                scenario::preset_names()
            ))
        })?,
        (None, None) => scenario::preset("seed000").expect("seed000 preset exists"),
    };
    set_controller_and_duration(&mut s, controller, duration)?;
    Ok(s)
}

/// `--controller` and `--duration` on a loaded scenario (a run shorter than the
/// metrics transient is measured whole), then the scenario's validation.
pub fn set_controller_and_duration(
    s: &mut Scenario,
    controller: Option<&str>,
    duration: Option<f64>,
) -> Result<()> {
    if let Some(c) = controller {
        s.controller.name = c.to_string();
    }
    if let Some(d) = duration {
        s.sim.duration = d;
        if s.sim.metrics_start >= d {
            // a run shorter than the preset's transient: measure all of it
            s.sim.metrics_start = 0.0;
        }
    }
    s.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// What `simulate --json` prints and `metrics.json` holds.
#[derive(Serialize)]
pub struct Summary<'a> {
    pub scenario: &'a str,
    pub controller: &'a str,
    pub status: String,
    /// Why the run ended before its duration (absent for a completed run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped_reason: Option<String>,
    /// Time of the last row in trace.csv (absent for a completed run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_row_t: Option<f64>,
    pub t_end: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    pub sim_seconds_per_wall_second: f64,
    pub metrics: Option<&'a Metrics>,
    /// What the run is judged on (the headline of the table and the report).
    #[serde(skip)]
    pub focus: Focus,
    /// Run-health warnings over the metrics window (model/src/health.rs): high
    /// saturation share, attitude near the tilt limit, adapted estimates at their
    /// bound or growing without limit. Empty for a healthy run.
    pub warnings: Vec<HealthWarning>,
}

pub fn status_text(s: &StepStatus, t: f64) -> String {
    match s {
        StepStatus::Ok => "ok".into(),
        StepStatus::Crashed { impact_speed } => {
            format!("crashed at t = {t:.3} s (impact {impact_speed:.2} m/s)")
        }
        StepStatus::NonFinite => format!("diverged (non-finite state) at t = {t:.3} s"),
        StepStatus::PlantFault => format!("plant fault at t = {t:.3} s"),
    }
}

/// `out/<name>`, the default output folder of a run named `name`, always one
/// folder inside `out/`: a name is text from a scenario file, so path
/// separators and other characters a file name should not hold become `_`, and
/// a name of dots only or none at all is `unnamed`.
pub fn default_out(name: &str) -> PathBuf {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || "_.-+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let clean = if clean.chars().all(|c| c == '.') {
        "unnamed".to_string()
    } else {
        clean
    };
    PathBuf::from("out").join(clean)
}

/// Exit code of a run stopped by SIGINT (Ctrl-C): 128 + 2, the shell convention.
pub const EXIT_INTERRUPTED: i32 = 130;
/// Exit code of a run stopped by SIGTERM: 128 + 15.
pub const EXIT_TERMINATED: i32 = 143;
/// Exit code of a run that panicked (Rust's own panic code); the files are written.
pub const EXIT_PANICKED: i32 = 101;

/// How a streamed run ended.
#[derive(Debug)]
pub enum Ending {
    /// The whole duration ran.
    Completed,
    /// The vehicle crashed or the state diverged.
    Vehicle(StepStatus),
    /// The progress callback or a sink asked to stop.
    Stopped,
    /// The run panicked; the panic message.
    Panicked(String),
}

/// The run loop with a panic guard: a panic inside it (controller, plant or a
/// sink) ends the run like a crash, leaving the sinks with every row pushed so far.
pub fn run_guarded<S: RowSink, P: Plant>(
    sim: &mut ScenarioSim<P>,
    log_every: u32,
    sink: &mut S,
    progress: impl FnMut(u64) -> ControlFlow<()>,
) -> Ending {
    let run =
        std::panic::catch_unwind(AssertUnwindSafe(|| sim.run_with(log_every, sink, progress)));
    match run {
        Ok(end) if !end.status.is_ok() => Ending::Vehicle(end.status),
        Ok(end) if end.stopped => Ending::Stopped,
        Ok(_) => Ending::Completed,
        Err(payload) => Ending::Panicked(
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic payload".into()),
        ),
    }
}

/// SIGINT and SIGTERM set `stop` (and `which` to the signal number); a second
/// signal while `stop` is set exits at once with 128 + the signal.
pub fn install_signal_flags(stop: &Arc<AtomicBool>, which: &Arc<AtomicUsize>) -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::flag;
    for sig in [SIGINT, SIGTERM] {
        flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(stop))
            .context("installing the signal handler")?;
        flag::register(sig, Arc::clone(stop)).context("installing the signal handler")?;
        flag::register_usize(sig, Arc::clone(which), sig as usize)
            .context("installing the signal handler")?;
    }
    Ok(())
}

pub fn run(args: &SimulateArgs) -> Result<i32> {
    let mut s = args
        .source
        .load(args.controller.as_deref(), args.duration)?;
    if let Some(n) = args.log_every {
        s.sim.log_every = n;
        s.validate()
            .map_err(|e| anyhow::anyhow!("--log-every: {e}"))?;
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(&s.name));
    let trace = args.format.file_name();
    let done = |summary: &Summary, rows: u64| -> Result<()> {
        if args.json {
            println!("{}", serde_json::to_string_pretty(summary)?);
        } else {
            print_table(summary);
            println!(
                "wrote {}/{{{trace} ({rows} rows), metrics.json, report.html, scenario.toml}}",
                out.display()
            );
        }
        Ok(())
    };
    match (&args.plant_fmu, &args.map) {
        (Some(fmu), Some(map)) => write_run_with(
            &s,
            |s| {
                let plant = crate::plant_fmu::FmuPlant::load(fmu, map, s)?;
                s.build_with(plant).map_err(|e| anyhow::anyhow!("{e}"))
            },
            &out,
            args.format,
            done,
        ),
        _ => write_run(&s, &out, args.format, done),
    }
}

/// What one observed run gives: how it ended, the online metrics and the
/// run-health warnings over the metrics window, and where the trace stopped.
pub struct Outcome {
    pub ending: Ending,
    pub wall_seconds: f64,
    pub t_end: f64,
    pub steps: u64,
    pub metrics: Option<Metrics>,
    pub warnings: Vec<HealthWarning>,
    /// Time of the last logged row (None when no row was logged).
    pub last_row_t: Option<f64>,
    /// Why the plant failed ([`StepStatus::PlantFault`]: an imported plant FMU's
    /// error or discard).
    pub fault: Option<String>,
}

/// Known before the flight: whether the rotors can carry the plant's weight, at
/// the start and after each parameter change that comes within the run. A
/// plant FMU keeps its parameters behind its interface, so it is not checked.
pub fn hover_check<P: Plant>(s: &Scenario, sim: &ScenarioSim<P>) -> Option<HealthWarning> {
    let plant = sim.closed_loop.plant.params()?;
    let within = s
        .events
        .param_change
        .iter()
        .filter(|e| e.t < s.sim.duration);
    health::hover_warning(plant, within.map(|e| (e.t, e.mass)))
}

/// Run `sim` (built from `s`) to its end through [`run_guarded`], with the online
/// metrics and the health monitor beside `sink`. Every front end that runs one
/// scenario (the CLI's files, the Python module's columns) goes through here.
pub fn observe_run<S: RowSink, P: Plant>(
    s: &Scenario,
    sim: &mut ScenarioSim<P>,
    sink: &mut S,
    progress: impl FnMut(u64) -> ControlFlow<()>,
) -> Outcome {
    let columns = sim.closed_loop.columns();
    let mut online = OnlineMetrics::new(&columns, s.sim.metrics_start);
    let t_col = columns.iter().position(|c| c == "t");
    let ctrl = &sim.closed_loop.controller;
    let gain = |name: &str| {
        let i = ctrl.gain_vars().iter().position(|v| v.name == name)?;
        ctrl.gain(i)
    };
    let mut health = HealthMonitor::new(
        &columns,
        ctrl.signal_vars(),
        gain,
        (s.controller.tilt_max, s.plant.hover_omega()),
        (s.sim.metrics_start, s.sim.duration),
    );
    let mut last_t = LastTime {
        col: t_col,
        t: None,
    };
    let cannot_hover = hover_check(s, sim);
    let start = Instant::now();
    let ending = run_guarded(
        sim,
        s.sim.log_every,
        &mut ((sink, &mut online), (&mut last_t, &mut health)),
        progress,
    );
    let metrics = online.finish();
    let diverged = match (&ending, &metrics) {
        (Ending::Completed, Some(m)) => diverged_warning(s, m),
        _ => None,
    };
    let outside = match (&ending, &metrics) {
        (_, Some(m)) => window_warning(s, m),
        (Ending::Completed, None) => Some(no_metrics_warning(s, sim.closed_loop.steps)),
        _ => None,
    };
    Outcome {
        ending,
        wall_seconds: start.elapsed().as_secs_f64(),
        t_end: sim.closed_loop.time(),
        steps: sim.closed_loop.steps,
        metrics,
        warnings: cannot_hover
            .into_iter()
            .chain(health.warnings())
            .chain(diverged)
            .chain(outside)
            .collect(),
        last_row_t: last_t.t,
        fault: sim.closed_loop.plant.fault(),
    }
}

/// A completed flight that `compare` and `sweep` count as diverged (an error
/// past their bound, or metrics that are not finite): simulate's status says
/// the flight ran to its end, and this warning says how it would be counted.
fn diverged_warning(s: &Scenario, m: &Metrics) -> Option<HealthWarning> {
    use rotorsim_model::compare::{completed_status, divergence, focus};
    let f = focus(s);
    let status = completed_status(f, m);
    (status != "ok").then(|| HealthWarning {
        kind: "diverged".into(),
        signal: None,
        message: match divergence(f, m) {
            Some(what) if m.finite => {
                format!("{what}: compare and sweep count this run as diverged")
            }
            _ => {
                "the metrics are not finite: compare and sweep count this run as non-finite".into()
            }
        },
    })
}

/// Metrics taken from a row before `metrics_start`: no logged row falls in the
/// window (a `log_every` coarser than the window is long), so they are the last
/// row's.
fn window_warning(s: &Scenario, m: &Metrics) -> Option<HealthWarning> {
    (m.window_start < s.sim.metrics_start - 1e-9).then(|| HealthWarning {
        kind: "metrics_window".into(),
        signal: None,
        message: format!(
            "no logged row falls in the metrics window [{}, {}] s (log_every = {}): the \
             metrics are those of the last row, at t = {} s",
            s.sim.metrics_start, s.sim.duration, s.sim.log_every, m.window_start
        ),
    })
}

/// A completed run that logged fewer than the two rows the metrics need (a
/// `log_every` above the run's steps, or a run of one step): no metrics.
fn no_metrics_warning(s: &Scenario, steps: u64) -> HealthWarning {
    HealthWarning {
        kind: "metrics_window".into(),
        signal: None,
        message: format!(
            "the run logged fewer than the two rows the metrics need ({steps} control steps, \
             log_every = {}): there are no metrics; lower log_every or fly longer",
            s.sim.log_every
        ),
    }
}

impl Outcome {
    /// Status text, the reason of an early end and the exit code, for every
    /// ending but `Stopped` (whose reason only the caller knows).
    pub fn status(&self) -> (String, Option<String>, i32) {
        match &self.ending {
            Ending::Completed => ("ok".to_string(), None, 0),
            Ending::Vehicle(st) => {
                let why = match st {
                    StepStatus::Crashed { .. } => "vehicle crashed".to_string(),
                    StepStatus::PlantFault => format!(
                        "plant FMU failed: {}",
                        self.fault.as_deref().unwrap_or("no reason given")
                    ),
                    _ => "state diverged".to_string(),
                };
                (status_text(st, self.t_end), Some(why), 2)
            }
            Ending::Stopped => ("failed".to_string(), Some("stopped".to_string()), 1),
            Ending::Panicked(msg) => (
                "panicked".to_string(),
                Some(format!("panic: {msg}")),
                EXIT_PANICKED,
            ),
        }
    }

    /// The summary that `metrics.json` holds, with the given status.
    pub fn summary<'a>(
        &'a self,
        s: &'a Scenario,
        status: String,
        stopped_reason: Option<String>,
    ) -> Summary<'a> {
        let completed = matches!(self.ending, Ending::Completed);
        Summary {
            scenario: &s.name,
            controller: &s.controller.name,
            status,
            stopped_reason,
            last_row_t: if completed { None } else { self.last_row_t },
            t_end: self.t_end,
            steps: self.steps,
            wall_seconds: self.wall_seconds,
            sim_seconds_per_wall_second: self.t_end / self.wall_seconds.max(1e-9),
            metrics: self.metrics.as_ref(),
            focus: compare::focus(s),
            warnings: self.warnings.clone(),
        }
    }
}

/// Run `s` and write its files into `out` as they are produced: scenario.toml,
/// the trace (trace.csv or trace.parquet, streamed), metrics.json and report.html,
/// also when the run stops early (crash, signal, panic, write error). `done` sees the
/// summary and the number of trace rows; the result is the exit code.
pub fn write_run(
    s: &Scenario,
    out: &Path,
    format: TraceFormat,
    done: impl FnOnce(&Summary, u64) -> Result<()>,
) -> Result<i32> {
    write_run_with(
        s,
        |s| s.build().map_err(|e| anyhow::anyhow!("{e}")),
        out,
        format,
        done,
    )
}

/// A trace this large [bytes] is announced before the run.
const LARGE_TRACE: f64 = 1e9;

/// Before a run whose trace may pass [`LARGE_TRACE`]: how large it may get, and
/// the `--log-every` that keeps it under. Measured on the presets, a CSV value
/// takes 6 (mostly zeros, as in `hover`) to 18 bytes (seed000, seed002); the
/// parquet trace holds at most its 8-byte doubles.
fn large_trace_note(
    steps: u64,
    log_every: u32,
    columns: usize,
    format: TraceFormat,
) -> Option<String> {
    let per_value = match format {
        TraceFormat::Csv => 18.0,
        TraceFormat::Parquet => 8.0,
    };
    let rows = steps / log_every.max(1) as u64 + 1;
    let bytes = rows as f64 * columns as f64 * per_value;
    (bytes > LARGE_TRACE).then(|| {
        let every = (steps as f64 * columns as f64 * per_value / LARGE_TRACE).ceil() as u64;
        format!(
            "note: this run logs {rows} rows of {columns} columns, up to about {:.1} GB of {}; \
             --log-every {every} keeps it under 1 GB",
            bytes / 1e9,
            format.file_name()
        )
    })
}

/// A directory holds one run. An earlier run's trace in the other format
/// would stay beside this run's files as if it were theirs (`trace.csv` of a
/// CSV run next to the `trace.parquet` of a later run), so it is removed, and
/// stderr says so.
fn remove_other_traces(out: &Path, format: TraceFormat) -> Result<()> {
    use clap::ValueEnum;
    for other in TraceFormat::value_variants() {
        let path = out.join(other.file_name());
        if *other != format && path.exists() {
            std::fs::remove_file(&path)
                .with_context(|| format!("removing {} of an earlier run", path.display()))?;
            eprintln!(
                "note: removed {} of an earlier run (this run writes {})",
                path.display(),
                format.file_name()
            );
        }
    }
    Ok(())
}

/// [`write_run`] with the runner built by `build` (around an imported plant FMU
/// for `simulate --plant-fmu`).
pub fn write_run_with<P: Plant>(
    s: &Scenario,
    build: impl FnOnce(&Scenario) -> Result<ScenarioSim<P>>,
    out: &Path,
    format: TraceFormat,
    done: impl FnOnce(&Summary, u64) -> Result<()>,
) -> Result<i32> {
    // Built before anything is written: a run that cannot start leaves the
    // directory of an earlier run as it was, not with this scenario.toml beside
    // that run's trace and metrics.
    let mut sim = build(s)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    remove_other_traces(out, format)?;
    crate::write_file(out.join("scenario.toml"), s.to_toml())?;
    let columns = sim.closed_loop.columns();
    let units = sim.closed_loop.units();
    if let Some(note) = large_trace_note(sim.total_steps, s.sim.log_every, columns.len(), format) {
        eprintln!("{note}");
    }
    if let Some(w) = hover_check(s, &sim) {
        eprintln!("warning: {}", w.message);
    }
    let mut csv = TraceSink::create(format, out, &columns, &units)?;
    let mut plots = Decimator::new(
        &columns,
        report::PLOT_BUCKETS,
        &report::PLOT_PATHS,
        &report::ERRORS,
    );

    let stop = Arc::new(AtomicBool::new(false));
    let which = Arc::new(AtomicUsize::new(0));
    install_signal_flags(&stop, &which)?;

    let total = sim.total_steps;
    let bar = if std::io::stderr().is_terminal() && total >= 20_000 {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% sim {msg} [{elapsed_precise}]",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let outcome = observe_run(s, &mut sim, &mut (&mut csv, &mut plots), |k| {
        if let Some(b) = &bar {
            b.set_position(k);
            b.set_message(format!("{:.1} s", k as f64 * s.sim.control_dt));
        }
        if stop.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let steps = outcome.steps;
    let rows = csv.rows();
    let csv_result = csv.finish();
    let (status, reason, code) = match &outcome.ending {
        Ending::Stopped => match which.load(Ordering::Relaxed) as i32 {
            signal_hook::consts::SIGINT => (
                "interrupted".to_string(),
                Some("SIGINT (Ctrl-C)".to_string()),
                EXIT_INTERRUPTED,
            ),
            signal_hook::consts::SIGTERM => (
                "interrupted".to_string(),
                Some("SIGTERM".to_string()),
                EXIT_TERMINATED,
            ),
            _ => (
                "failed".to_string(),
                Some(match &csv_result {
                    Err(e) => format!("{e:#}"),
                    Ok(_) => "stopped".to_string(),
                }),
                1,
            ),
        },
        _ => outcome.status(),
    };
    let summary = outcome.summary(s, status, reason);
    crate::write_file(
        out.join("metrics.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    let html = report::simulation_report(
        s,
        steps,
        &plots,
        outcome.metrics.as_ref(),
        &summary.status,
        sim.closed_loop.controller.signal_vars(),
        &summary
            .warnings
            .iter()
            .map(|w| w.message.clone())
            .collect::<Vec<_>>(),
    );
    crate::write_file(out.join("report.html"), html)?;
    csv_result?;
    done(&summary, rows)?;
    Ok(code)
}

/// Remembers the time of the last row pushed (the last row of trace.csv).
struct LastTime {
    col: Option<usize>,
    t: Option<f64>,
}

impl RowSink for LastTime {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        self.t = self.col.map(|c| row[c]);
        ControlFlow::Continue(())
    }
}

fn print_table(s: &Summary) {
    println!(
        "scenario {}  controller {}  status {}",
        s.scenario, s.controller, s.status
    );
    if let Some(why) = &s.stopped_reason {
        println!(
            "stopped at t = {:.3} s: {why}; trace.csv ends at t = {}",
            s.t_end,
            s.last_row_t
                .map(|t| format!("{t} s"))
                .unwrap_or_else(|| "- (no rows)".into())
        );
    }
    println!(
        "{} steps, {:.2} s wall, {:.0} simulated s per wall s",
        s.steps, s.wall_seconds, s.sim_seconds_per_wall_second
    );
    for w in &s.warnings {
        println!("warning: {}", w.message);
    }
    let Some(m) = s.metrics else { return };
    let h = compare::headline(m, s.focus);
    println!(
        "window [{:.1}, {:.1}] s: {} {:.4} {}{}, saturation {:.2} % of the time",
        m.window_start,
        m.window_end,
        h.what,
        h.value,
        h.unit,
        h.rest,
        (100.0 * m.saturation_fraction).abs()
    );
    println!(
        "{:<6} {:<4} {:>11} {:>11} {:>11} {:>10} {:>13}",
        "axis", "unit", "RMSE", "MVTE", "max|e|", "settle [s]", "overshoot [%]"
    );
    for a in &m.axes {
        let opt = |o: Option<f64>| o.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into());
        println!(
            "{:<6} {:<4} {:>11.3e} {:>11.3e} {:>11.3e} {:>10} {:>13}",
            a.axis,
            report::display_unit(&a.unit),
            a.rmse,
            a.mvte,
            a.max_abs,
            opt(a.settling_time),
            opt(a.overshoot_pct)
        );
    }
    println!(
        "{:<6} {:<4} {:<22} {:<19}",
        "input", "unit", "effort ∫u² dt", "chattering (TV/s)"
    );
    for c in &m.controls {
        let (unit, effort, chat) = report::control_units(&c.signal);
        println!(
            "{:<6} {:<4} {:>11.4e} {:<10} {:>11.4e} {:<7}",
            c.signal, unit, c.effort, effort, c.chattering, chat
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorsim_model::metrics::Trace;

    /// A scenario's `name` picks the default output folder: never one outside
    /// `out/` (a name of `../../x` or `/tmp/x` wrote there), never `out/` itself.
    #[test]
    fn the_default_output_folder_is_one_folder_inside_out() {
        for (name, dir) in [
            ("seed000", "seed000"),
            ("hover+file", "hover+file"),
            ("../../escaped", ".._.._escaped"),
            ("/tmp/abs", "_tmp_abs"),
            ("a\\b", "a_b"),
            ("", "unnamed"),
            ("..", "unnamed"),
        ] {
            let p = default_out(name);
            assert_eq!(p, PathBuf::from("out").join(dir), "{name:?}");
            assert_eq!(p.components().count(), 2, "{name:?}");
        }
    }

    #[test]
    fn a_panic_in_the_run_keeps_the_rows_and_its_message() {
        let s = scenario::preset("hover").unwrap();
        let mut sim = s.build().unwrap();
        let mut trace = Trace::new(sim.closed_loop.columns());
        let ending = run_guarded(&mut sim, 1, &mut trace, |k| {
            if k == 3000 {
                panic!("injected at step {k}");
            }
            ControlFlow::Continue(())
        });
        match ending {
            Ending::Panicked(msg) => assert_eq!(msg, "injected at step 3000"),
            e => panic!("expected a panic, got {e:?}"),
        }
        // steps 0..=3000 were logged before the panic
        assert_eq!(trace.nrows(), 3001);
        assert_eq!(sim.closed_loop.steps, 3001);
    }

    /// The note before a large trace: none for seed000 (64 MB), one for ten
    /// hours at 1 kHz, and its --log-every brings the estimate under 1 GB.
    #[test]
    fn a_large_trace_is_announced_with_the_log_every_that_fits() {
        assert_eq!(large_trace_note(40_000, 1, 91, TraceFormat::Csv), None);
        let steps = 36_000_000;
        let note = large_trace_note(steps, 1, 91, TraceFormat::Csv).unwrap();
        assert!(
            note.contains("36000001 rows of 91 columns, up to about 59.0 GB of trace.csv"),
            "{note}"
        );
        let every: u32 = note
            .rsplit("--log-every ")
            .next()
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            large_trace_note(steps, every, 91, TraceFormat::Csv),
            None,
            "{every}"
        );
        assert!(large_trace_note(steps, every - 1, 91, TraceFormat::Csv).is_some());
        assert!(large_trace_note(steps, 1, 91, TraceFormat::Parquet)
            .unwrap()
            .contains("26.2 GB of trace.parquet"));
    }
}
