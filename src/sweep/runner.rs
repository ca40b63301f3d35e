//! Running a campaign: the job list, the rayon pool, the one CSV writer,
//! resume, SIGINT, and the replay of one sample.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{IsTerminal, Read, Seek, SeekFrom, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use rotorsim_model::compare::{run_one, Row};

use super::{Loaded, SweepArgs};

const AXES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];
const CONTROLS: [&str; 4] = ["U1", "U2", "U3", "U4"];

/// The metric columns of samples.csv, after sample, controller and the varied values.
pub fn metric_columns() -> Vec<String> {
    let mut c: Vec<String> = [
        "status",
        "pass",
        "t_end",
        "steps",
        "position_rmse",
        "position_max",
        "attitude_max",
        "saturation_fraction",
        "rotor_travel",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for a in AXES {
        c.push(format!("rmse_{a}"));
        c.push(format!("mvte_{a}"));
        c.push(format!("max_{a}"));
    }
    for u in CONTROLS {
        c.push(format!("effort_{u}"));
        c.push(format!("chattering_{u}"));
    }
    c
}

pub fn header(l: &Loaded) -> Vec<String> {
    let mut h = vec!["sample".to_string(), "controller".to_string()];
    h.extend(l.sampler.columns());
    h.extend(metric_columns());
    h
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => f.to_string(),
        other => other.to_string(),
    }
}

/// The record of one finished run (every f64 in its shortest round-trip form).
fn record(
    k: u64,
    controller: &str,
    values: &[(String, toml::Value)],
    row: &Row,
    pass: bool,
    control_dt: f64,
) -> (Vec<String>, u64) {
    let mut r = vec![k.to_string(), controller.to_string()];
    r.extend(values.iter().map(|(_, v)| value_text(v)));
    let steps = (row.t_end / control_dt).round() as u64;
    r.push(row.status.clone());
    r.push(pass.to_string());
    r.push(row.t_end.to_string());
    r.push(steps.to_string());
    let f = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    let m = row.metrics.as_ref();
    r.push(f(m.map(|m| m.position_rmse)));
    r.push(f(m.map(|m| m.position_max)));
    r.push(f(m.map(|m| m.attitude_max)));
    r.push(f(m.map(|m| m.saturation_fraction)));
    r.push(f(row.rotor_travel.filter(|_| m.is_some())));
    for a in AXES {
        let ax = m.and_then(|m| m.axes.iter().find(|x| x.axis == a));
        r.push(f(ax.map(|x| x.rmse)));
        r.push(f(ax.map(|x| x.mvte)));
        r.push(f(ax.map(|x| x.max_abs)));
    }
    for u in CONTROLS {
        let c = m.and_then(|m| m.controls.iter().find(|x| x.signal == u));
        r.push(f(c.map(|x| x.effort)));
        r.push(f(c.map(|x| x.chattering)));
    }
    (r, steps)
}

/// Run one (sample, controller) pair: the row and its vehicle-steps.
pub fn run_pair(l: &Loaded, k: u64, controller: &str) -> (Vec<String>, u64, bool) {
    let ncols = l.sampler.columns().len();
    match l.sampler.sample(k) {
        Ok(s) => {
            let row = run_one(&s.scenario, controller, usize::MAX);
            let focus = rotorsim_model::compare::focus(&s.scenario);
            let pass = l
                .campaign
                .pass
                .passes(&row.status, row.metrics.as_ref(), focus);
            let (r, steps) = record(
                k,
                controller,
                &s.values,
                &row,
                pass,
                s.scenario.sim.control_dt,
            );
            (r, steps, pass)
        }
        Err(e) => {
            let mut r = vec![k.to_string(), controller.to_string()];
            r.extend(std::iter::repeat_n(String::new(), ncols));
            r.push(format!("error: {e}"));
            r.push("false".into());
            r.extend(std::iter::repeat_n(
                String::new(),
                metric_columns().len() - 2,
            ));
            (r, 0, false)
        }
    }
}

/// The rows of a samples.csv.
pub struct Rows {
    pub header: Vec<String>,
    pub records: Vec<Vec<String>>,
}

impl Rows {
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Drop a partial last line (a write cut off by a kill), so appends stay aligned.
fn trim_partial_line(path: &Path) -> Result<()> {
    let mut f = OpenOptions::new().read(true).write(true).open(path)?;
    let mut text = Vec::new();
    f.read_to_end(&mut text)?;
    if text.is_empty() || text.ends_with(b"\n") {
        return Ok(());
    }
    let keep = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    f.set_len(keep as u64)?;
    f.seek(SeekFrom::End(0))?;
    Ok(())
}

pub fn read_rows(path: &Path) -> Result<Rows> {
    let mut r = csv::ReaderBuilder::new()
        .from_path(path)
        .with_context(|| format!("reading {}", path.display()))?;
    let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
    let mut records = Vec::new();
    for rec in r.records() {
        let rec = rec.with_context(|| format!("reading {}", path.display()))?;
        records.push(rec.iter().map(String::from).collect());
    }
    Ok(Rows { header, records })
}

fn write_all(path: &Path, rows: &Rows) -> Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut w = csv::Writer::from_path(&tmp)?;
        w.write_record(&rows.header)?;
        for r in &rows.records {
            w.write_record(r)?;
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// What the single writer owns.
struct Sink {
    csv: csv::Writer<File>,
    done: u64,
    /// (runs, passes) per controller, in campaign order.
    tally: Vec<(u64, u64)>,
    steps: u64,
    bar: indicatif::ProgressBar,
    controllers: Vec<String>,
}

impl Sink {
    fn message(&self) -> String {
        self.controllers
            .iter()
            .zip(&self.tally)
            .filter(|(_, t)| t.0 > 0)
            .map(|(c, t)| format!("{c} {:.0}%", 100.0 * t.1 as f64 / t.0 as f64))
            .collect::<Vec<_>>()
            .join(" | ")
    }
}

/// The (sample, controller) pairs of a campaign still to run in `out`, once
/// `out/samples.csv` exists with its header (created, or checked against this
/// campaign for `resume`), with the finished pairs and their (runs, passes) per
/// controller.
pub struct Pending {
    pub jobs: Vec<(u64, usize)>,
    pub done: HashSet<(u64, usize)>,
    pub tally: Vec<(u64, u64)>,
}

/// Create `out/samples.csv` (and `campaign.id`), or with `resume` check that
/// they hold this campaign and skip its finished pairs.
pub fn begin(l: &Loaded, out: &Path, resume: bool) -> Result<Pending> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let csv_path = out.join("samples.csv");
    let id_path = out.join("campaign.id");
    let mut id = format!("{:#?}\n", l.campaign);
    if rotorsim_model::scenario::preset(&l.campaign.base).is_none() {
        // a base file: what it holds too, so that a resume after it changed is
        // refused (its name alone let one run mix the old and the new file)
        id += &format!("base file:\n{}\n", l.sampler.base_toml());
    }
    let header = header(l);
    let nc = l.campaign.controllers.len();
    let mut done: HashSet<(u64, usize)> = HashSet::new();
    let mut tally = vec![(0u64, 0u64); nc];
    if csv_path.exists() {
        if !resume {
            bail!(
                "{} exists: pass --resume to continue that campaign, or choose another --out",
                csv_path.display()
            );
        }
        let old = std::fs::read_to_string(&id_path).unwrap_or_default();
        if old != id {
            bail!(
                "{} holds a different campaign (other file, seed, --samples or base scenario file); use another --out",
                out.display()
            );
        }
        trim_partial_line(&csv_path)?;
        let rows = read_rows(&csv_path)?;
        if rows.header != header {
            // the first column that differs: a file of another version of
            // rotorsim (a metric column added) or edited by hand
            let at = rows
                .header
                .iter()
                .zip(&header)
                .position(|(a, b)| a != b)
                .unwrap_or(rows.header.len().min(header.len()));
            let name = |h: &[String]| h.get(at).map_or("no column".into(), |c| format!("`{c}`"));
            bail!(
                "{}: the header does not match this campaign: column {} is {} there, {} here (written by another version of rotorsim?); use another --out",
                csv_path.display(),
                at + 1,
                name(&rows.header),
                name(&header)
            );
        }
        let pass_col = rows.col("pass").unwrap_or(0);
        for r in &rows.records {
            let k: u64 = r[0].parse().context("samples.csv: bad sample index")?;
            let Some(c) = l.campaign.controllers.iter().position(|c| *c == r[1]) else {
                bail!("samples.csv: unknown controller `{}`", r[1]);
            };
            if done.insert((k, c)) {
                tally[c].0 += 1;
                tally[c].1 += (r[pass_col] == "true") as u64;
            }
        }
    } else {
        crate::write_file(&id_path, &id)?;
        let mut w = csv::Writer::from_path(&csv_path)?;
        w.write_record(&header)?;
        w.flush()?;
    }
    let jobs: Vec<(u64, usize)> = (0..l.campaign.samples)
        .flat_map(|k| (0..nc).map(move |c| (k, c)))
        .filter(|j| !done.contains(j))
        .collect();
    Ok(Pending { jobs, done, tally })
}

/// Append finished records to `out/samples.csv`, written as the local run
/// writes them (for a backend whose workers return records).
pub fn append_rows(out: &Path, records: &[Vec<String>]) -> Result<()> {
    let file = OpenOptions::new()
        .append(true)
        .open(out.join("samples.csv"))
        .with_context(|| format!("opening {}/samples.csv", out.display()))?;
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(file);
    for r in records {
        w.write_record(r)?;
    }
    w.flush()?;
    Ok(())
}

/// Run (or resume) the campaign into `out/samples.csv`. 0 when complete, 130
/// when interrupted by SIGINT (the file then holds every finished row).
pub fn campaign(l: &Loaded, args: &SweepArgs, out: &Path) -> Result<i32> {
    let code = crate::interrupt::on_sigint(|stop| campaign_until(l, args, out, stop))?;
    if code == 130 {
        eprintln!("continue with the same command and --resume");
    }
    Ok(code)
}

/// [`campaign`], stopped between runs once `stop` is set (130). The caller says
/// how to continue (the command line's flag, the Python keyword).
pub fn campaign_until(l: &Loaded, args: &SweepArgs, out: &Path, stop: &AtomicBool) -> Result<i32> {
    // before samples.csv is created: a refused count leaves no file behind
    // that the next run would have to --resume
    let pool = crate::worker_pool::build("--threads", args.threads)?;
    let Pending { jobs, done, tally } = begin(l, out, args.resume)?;
    let csv_path = out.join("samples.csv");
    let nc = l.campaign.controllers.len();
    let total = l.campaign.samples * nc as u64;
    let file = OpenOptions::new().append(true).open(&csv_path)?;
    let bar = if !args.quiet && std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} runs, ETA {eta} | success {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_position(done.len() as u64);
    let sink = Mutex::new(Sink {
        csv: csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file),
        done: done.len() as u64,
        tally,
        steps: 0,
        bar,
        controllers: l.campaign.controllers.clone(),
    });
    let threads = pool.current_num_threads();
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    pool.install(|| {
        jobs.par_iter().with_max_len(1).for_each(|&(k, c)| {
            if stop.load(Ordering::SeqCst) {
                return;
            }
            let (rec, steps, pass) = run_pair(l, k, &l.campaign.controllers[c]);
            let mut s = sink.lock().unwrap_or_else(|p| p.into_inner());
            let res = s.csv.write_record(&rec).and_then(|_| Ok(s.csv.flush()?));
            if let Err(e) = res {
                stop.store(true, Ordering::SeqCst);
                failure
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(anyhow::anyhow!("writing samples.csv: {e}"));
                return;
            }
            s.done += 1;
            s.steps += steps;
            s.tally[c].0 += 1;
            s.tally[c].1 += pass as u64;
            let msg = s.message();
            s.bar.set_position(s.done);
            s.bar.set_message(msg);
        });
    });
    let wall = start.elapsed().as_secs_f64();
    let mut s = sink.into_inner().unwrap_or_else(|p| p.into_inner());
    s.csv.flush()?;
    s.bar.finish_and_clear();
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let ran = s.done - done.len() as u64;
    let cpu = cpu_seconds() - cpu0;
    eprintln!(
        "{ran} run{}, {} vehicle-steps in {wall:.2} s on {threads} thread{}: {:.2} M vehicle-steps/s ({:.2} M per CPU-second, {cpu:.2} CPU-s)",
        if ran == 1 { "" } else { "s" },
        s.steps,
        if threads == 1 { "" } else { "s" },
        s.steps as f64 / wall.max(1e-9) / 1e6,
        s.steps as f64 / cpu.max(1e-9) / 1e6
    );
    let _ = std::io::stderr().flush();
    if stop.load(Ordering::SeqCst) && s.done < total {
        eprintln!(
            "interrupted: {} of {total} runs are in {}",
            s.done,
            csv_path.display()
        );
        return Ok(130);
    }
    Ok(0)
}

/// Every run is in: put the rows in (sample, controller) order, so the file
/// is the same whatever the threads, backends, interruptions and resumes.
pub fn sort_rows(l: &Loaded, csv_path: &Path) -> Result<()> {
    let mut rows = read_rows(csv_path)?;
    let ctrl = |name: &str| {
        l.campaign
            .controllers
            .iter()
            .position(|c| c == name)
            .unwrap_or(usize::MAX)
    };
    rows.records
        .sort_by_key(|r| (r[0].parse::<u64>().unwrap_or(u64::MAX), ctrl(&r[1])));
    rows.records.dedup_by(|a, b| a[0] == b[0] && a[1] == b[1]);
    write_all(csv_path, &rows)
}

/// User + system CPU time of this process [s] (to report throughput on a shared machine).
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// `--replay K`: the sample's row (as the sweep computes it) and, per controller,
/// the trace, metrics, report and scenario files of `rotorsim simulate`.
pub fn replay(l: &Loaded, k: u64, controllers: &[String], out: &Path) -> Result<i32> {
    let sample = l
        .sampler
        .sample(k)
        .map_err(|e| anyhow::anyhow!("sample {k}: {e}"))?;
    let header = header(l);
    for c in controllers {
        let dir = out.join(format!("replay-{k}-{c}"));
        std::fs::create_dir_all(&dir)?;
        let (rec, _, _) = run_pair(l, k, c);
        let mut w = csv::Writer::from_path(dir.join("row.csv"))?;
        w.write_record(&header)?;
        w.write_record(&rec)?;
        w.flush()?;
        let mut s = sample.scenario.clone();
        s.controller.name = c.clone();
        let pass_col = header.iter().position(|h| h == "pass").unwrap_or(0);
        crate::simulate::write_run(
            &s,
            &dir,
            crate::trace_writer::TraceFormat::Csv,
            |summary, _| {
                println!(
                "sample {k} {c}: {}, pass {}, position RMSE {} m; wrote {}/{{row.csv, trace.csv, metrics.json, report.html, scenario.toml}}",
                summary.status,
                rec[pass_col],
                summary
                    .metrics
                    .map(|m| format!("{:.4}", m.position_rmse))
                    .unwrap_or_else(|| "-".into()),
                dir.display()
            );
                Ok(())
            },
        )?;
        // the sweep's own export of the sample (its seeds and overrides spelled out)
        crate::write_file(dir.join("scenario.toml"), super::export_toml(&s))?;
    }
    Ok(0)
}
