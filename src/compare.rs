//! `rotorsim compare`: every chosen controller on every chosen scenario, in
//! parallel (rayon); one table (Markdown + CSV), overlay plots per scenario (HTML),
//! and optionally the results document `docs/results.md` with a verdict per
//! seed claim. The compared table holds no wall times (so the same command gives
//! the same table); wall times go to `timing.md` only.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use rotorsim_model::compare::{self, Focus, Row};
use rotorsim_model::health::RINGING_TRAVEL;

use crate::chart::{line_chart, page, Series};

#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// Scenario preset to run (repeatable); default (without --config): hover and
    /// every seed preset.
    #[arg(long = "scenario", value_name = "NAME")]
    pub scenarios: Vec<String>,
    /// Scenario TOML file to run (repeatable), next to the presets of --scenario.
    #[arg(long = "config", value_name = "FILE")]
    pub configs: Vec<PathBuf>,
    /// Comma-separated registry names; default: the whole registry.
    #[arg(long, value_delimiter = ',', value_name = "A,B,...")]
    pub controllers: Vec<String>,
    /// Directory for compare.md, compare.csv, compare.html and timing.md.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// Also write the results document (verdicts + table) to this path, e.g. docs/results.md.
    #[arg(long, value_name = "PATH")]
    pub results: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// Keep every n-th logged row for the plots (1 kHz logs → 50 Hz plots).
const PLOT_EVERY: usize = 20;

pub fn run(args: &CompareArgs) -> Result<i32> {
    crate::interrupt::on_sigint(|stop| run_until(args, stop))
}

/// [`run`], every run stopped within 1000 steps once `stop` is set: nothing is
/// written then, and the exit code is 130.
pub fn run_until(args: &CompareArgs, stop: &AtomicBool) -> Result<i32> {
    let scenarios = chosen_scenarios(args)?;
    let controllers: Vec<String> = if args.controllers.is_empty() {
        rotorsim_model::controller::names()
            .map(String::from)
            .collect()
    } else {
        args.controllers.clone()
    };
    if let Some(path) = &args.results {
        check_results_file(path)?;
    }
    for (i, c) in controllers.iter().enumerate() {
        if controllers[..i].contains(c) {
            bail!("--controllers: `{c}` is given twice (each controller is one column)");
        }
        if rotorsim_model::controller::lookup(c).is_none() {
            bail!(
                "{}",
                rotorsim_model::params::unknown_name_message(
                    "controller",
                    c,
                    rotorsim_model::controller::names()
                )
            );
        }
    }
    let jobs: Vec<(usize, usize)> = (0..scenarios.len())
        .flat_map(|i| (0..controllers.len()).map(move |j| (i, j)))
        .collect();
    let pool = Arc::new(crate::worker_pool::build("--jobs", args.jobs)?);
    // Ctrl-C stops every run within 1000 steps and writes nothing (exit 130),
    // as `sweep` does
    let stopped = || stop.load(Ordering::SeqCst);
    let start = Instant::now();
    let results: Vec<Option<(Row, f64)>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(i, j)| {
                let t0 = Instant::now();
                compare::run_one_until(&scenarios[i], &controllers[j], PLOT_EVERY, &stopped)
                    .map(|row| (row, t0.elapsed().as_secs_f64()))
            })
            .collect()
    });
    let Some(results) = results.into_iter().collect::<Option<Vec<_>>>() else {
        eprintln!("interrupted: no table written");
        return Ok(130);
    };
    let wall = start.elapsed().as_secs_f64();
    let rows: Vec<Row> = results.iter().map(|(r, _)| r.clone()).collect();
    let md = markdown_tables(&rows, &scenarios);
    // the results file's sections first, so that an interrupt still writes nothing;
    // they fly runs of their own (minutes) that do not look at `stop`: on a thread
    // of their own, in the `--jobs` pool, so that an interrupt returns at once
    let doc = if args.results.is_some() {
        eprintln!(
            "{} runs done; the results file's sections fly their own runs",
            rows.len()
        );
        let (r, sc, c) = (rows.clone(), scenarios.clone(), controllers.clone());
        let (md, full, pool) = (md.clone(), full_matrix(args), Arc::clone(&pool));
        let doc = crate::interrupt::unless_stopped(stop, move || {
            pool.install(|| results_doc(&r, &sc, &c, &md, full))
        })?;
        let Some(doc) = doc else {
            eprintln!("interrupted: no table written");
            return Ok(130);
        };
        Some(doc)
    } else {
        None
    };

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    crate::write_file(args.out.join("compare.md"), &md)?;
    crate::write_file(args.out.join("compare.csv"), csv_table(&rows))?;
    crate::write_file(
        args.out.join("compare.html"),
        html_report(&rows, &scenarios),
    )?;
    let mut timing = format!(
        "# rotorsim compare: wall time\n\n{} runs on {} threads in {wall:.2} s (not part of the compared table: it varies run to run).\n\n| scenario | controller | wall [s] |\n|---|---|---:|\n",
        rows.len(),
        pool.current_num_threads()
    );
    for (r, w) in &results {
        let _ = writeln!(timing, "| {} | {} | {w:.3} |", r.scenario, r.controller);
    }
    crate::write_file(args.out.join("timing.md"), timing)?;
    if let (Some(path), Some(doc)) = (&args.results, doc) {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).ok();
        }
        // keep the `rotorsim sweep --results` sections across regeneration
        let kept = crate::sweep::results_section_of(path);
        std::fs::write(path, doc + &kept).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    let unstable = rows.iter().filter(|r| !r.stable()).count();
    eprintln!(
        "{} runs ({} not stable) in {wall:.2} s; tables in {}",
        rows.len(),
        unstable,
        args.out.display()
    );
    Ok(0)
}

/// The first line of every results file `compare --results` writes.
const RESULTS_TITLE: &str = "# Controller comparison (generated)";

/// `--results` replaces its file: one that exists is one compare wrote (its
/// first line is [`RESULTS_TITLE`]), one of `sweep --results` sections only, or
/// empty. It is checked before any run, so that a slip of the path
/// (`--results README.md`) loses nothing.
fn check_results_file(path: &std::path::Path) -> Result<()> {
    crate::sweep::check_results_target(path)?;
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(()); // a new file (or one that cannot be read: the write will say)
    };
    let first = text.lines().next().unwrap_or("");
    // (a file of `sweep --results` sections only is one too: compare keeps them)
    let only_sweep_sections = crate::sweep::results_section_of(path).trim() == text.trim();
    if !only_sweep_sections && first != RESULTS_TITLE {
        bail!(
            "--results {}: the file exists and is not a results file compare wrote (its first \
             line is not `{RESULTS_TITLE}`), and --results replaces it; give a new path or \
             remove the file first",
            path.display()
        );
    }
    Ok(())
}

/// The presets of --scenario, then the files of --config (default: hover and every
/// seed preset). Names must differ: the tables and plots are keyed by them.
fn chosen_scenarios(args: &CompareArgs) -> Result<Vec<rotorsim_model::Scenario>> {
    let names: Vec<String> = if args.scenarios.is_empty() && args.configs.is_empty() {
        compare::default_scenarios()
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args.scenarios.clone()
    };
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let mut scenarios = compare::scenarios(&refs).map_err(|e| {
        match refs.iter().find(|n| n.ends_with(".toml")) {
            Some(f) => anyhow::anyhow!("{e}\n(a scenario file goes in --config: --config {f})"),
            None => anyhow::Error::msg(e),
        }
    })?;
    for path in &args.configs {
        scenarios.push(crate::simulate::load_scenario(
            None,
            Some(path),
            None,
            None,
        )?);
    }
    for (i, a) in scenarios.iter().enumerate() {
        if scenarios[..i].iter().any(|b| b.name == a.name) {
            bail!(
                "two scenarios are named `{}`; give each file its own top-level `name = \"...\"`",
                a.name
            );
        }
    }
    Ok(scenarios)
}

const AXES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

fn focus_axes(f: Focus) -> &'static [&'static str] {
    match f {
        Focus::Position => &AXES[0..3],
        Focus::Attitude => &AXES[3..6],
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "–".into())
}

/// Per scenario: a tracking table on its focus axes and a control table.
fn markdown_tables(rows: &[Row], scenarios: &[rotorsim_model::Scenario]) -> String {
    let mut md = String::new();
    for s in scenarios {
        let sr: Vec<&Row> = rows.iter().filter(|r| r.scenario == s.name).collect();
        let Some(first) = sr.first() else { continue };
        let f = first.focus;
        let unit = if f == Focus::Position { "m" } else { "rad" };
        let _ = writeln!(md, "### `{}`\n\n{}\n", s.name, s.description);
        let _ = writeln!(
            md,
            "Window [{:.1}, {:.1}] s. Primary = RMS of the {} error [{unit}]. Per axis: RMSE / MVTE / RMSVTE / max |e| [{unit}], settling time (2 % band) [s], overshoot [%].\n",
            s.sim.metrics_start,
            s.sim.duration,
            if f == Focus::Position { "3-D position" } else { "attitude (φ, θ, ψ)" }
        );
        let mut head = "| controller | status | primary |".to_string();
        let mut sep = "|---|---|---:|".to_string();
        for a in focus_axes(f) {
            let _ = write!(
                head,
                " {a} RMSE | {a} MVTE | {a} RMSVTE | {a} max | {a} settle | {a} OS |"
            );
            sep += "---:|---:|---:|---:|---:|---:|";
        }
        let _ = writeln!(md, "{head}\n{sep}");
        for r in &sr {
            let _ = write!(
                md,
                "| {} | {} | {} |",
                r.controller,
                r.status,
                fmt(r.primary)
            );
            for a in focus_axes(f) {
                match r
                    .metrics
                    .as_ref()
                    .and_then(|m| m.axes.iter().find(|x| x.axis == *a))
                {
                    Some(x) => {
                        let _ = write!(
                            md,
                            " {} | {} | {} | {} | {} | {} |",
                            fmt(x.rmse),
                            fmt(x.mvte),
                            fmt(x.rmsvte),
                            fmt(x.max_abs),
                            opt(x.settling_time),
                            opt(x.overshoot_pct)
                        );
                    }
                    None => md += " – | – | – | – | – | – |",
                }
            }
            md += "\n";
        }
        let _ = writeln!(
            md,
            "\n| controller | effort ∫U1² [N²s] | ∫U2² | ∫U3² | ∫U4² [N²m²s] | chattering U1 [N/s] | U2 | U3 | U4 [N m/s] | saturation [s] | rotor travel [hover speeds/s] |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        let mut ringing = Vec::new();
        for r in &sr {
            let _ = write!(md, "| {} |", r.controller);
            match &r.metrics {
                Some(m) => {
                    for c in &m.controls {
                        let _ = write!(md, " {} |", sci(c.effort));
                    }
                    for c in &m.controls {
                        let _ = write!(md, " {} |", sci(c.chattering));
                    }
                    let _ = writeln!(
                        md,
                        " {:.3} | {} |",
                        m.saturation_time,
                        travel(r.rotor_travel)
                    );
                    if r.rotor_travel.is_some_and(|x| x > RINGING_TRAVEL) {
                        ringing.push(r.controller.as_str());
                    }
                }
                None => md += " – | – | – | – | – | – | – | – | – | – |\n",
            }
        }
        if !ringing.is_empty() {
            let _ = writeln!(
                md,
                "\nRotor travel above {RINGING_TRAVEL} hover speed per second (bold): the rotor-speed commands of {} ring over the metrics window, whatever the status and the tracking say (`simulate` warns `rotor_ringing`).",
                ringing.join(", ")
            );
        }
        md += "\n";
    }
    md
}

/// The busiest rotor's travel ([`Row::rotor_travel`]), bold where it rings.
fn travel(v: Option<f64>) -> String {
    match v {
        Some(x) if x > RINGING_TRAVEL => format!("**{x:.2}**"),
        Some(x) => format!("{x:.2}"),
        None => "–".into(),
    }
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "–".into()
    }
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "–".into()
    }
}

/// Every metric of every run, one row per run.
fn csv_table(rows: &[Row]) -> String {
    let mut h =
        "scenario,controller,status,focus,primary,position_rmse,position_max,saturation_time"
            .to_string();
    for a in AXES {
        for m in [
            "rmse",
            "mvte",
            "rmsvte",
            "max_abs",
            "settling_time",
            "overshoot_pct",
        ] {
            let _ = write!(h, ",{a}_{m}");
        }
    }
    for u in ["U1", "U2", "U3", "U4"] {
        let _ = write!(h, ",{u}_effort,{u}_chattering");
    }
    h += ",rotor_travel\n";
    let o = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for r in rows {
        let _ = write!(
            h,
            "{},{},{},{},{:e}",
            r.scenario,
            r.controller,
            r.status.replace(',', ";"),
            if r.focus == Focus::Position {
                "position"
            } else {
                "attitude"
            },
            r.primary
        );
        match &r.metrics {
            Some(m) => {
                let _ = write!(
                    h,
                    ",{:e},{:e},{:e}",
                    m.position_rmse, m.position_max, m.saturation_time
                );
                for a in AXES {
                    match m.axes.iter().find(|x| x.axis == a) {
                        Some(x) => {
                            let _ = write!(
                                h,
                                ",{:e},{:e},{:e},{:e},{},{}",
                                x.rmse,
                                x.mvte,
                                x.rmsvte,
                                x.max_abs,
                                o(x.settling_time),
                                o(x.overshoot_pct)
                            );
                        }
                        None => h += ",,,,,,",
                    }
                }
                for c in &m.controls {
                    let _ = write!(h, ",{:e},{:e}", c.effort, c.chattering);
                }
                let _ = write!(h, ",{}", o(r.rotor_travel));
            }
            None => h += &",".repeat(3 + 36 + 8 + 1),
        }
        h += "\n";
    }
    h
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Overlay plots: per scenario, one chart per focus axis with every controller
/// and the reference (dashed).
fn html_report(rows: &[Row], scenarios: &[rotorsim_model::Scenario]) -> String {
    let mut body = String::new();
    for s in scenarios {
        let sr: Vec<&Row> = rows.iter().filter(|r| r.scenario == s.name).collect();
        let Some(first) = sr.first() else { continue };
        let (what, unit) = if first.focus == Focus::Position {
            ("3-D position error ‖(e_x, e_y, e_z)‖", "m")
        } else {
            ("attitude error ‖(e_φ, e_θ, e_ψ)‖", "rad")
        };
        let _ = writeln!(
            body,
            "<h2>{}</h2>\n<p>{}</p>\n<p><b>primary</b> = the figure of merit of this scenario: the RMS of the {what} over the metrics window [{:.1}, {:.1}] s, in {unit}, i.e. √(Σ RMSE²) over those axes (lower is better; an unstable run loses).</p>\n<table><tr><th>controller</th><th>status</th><th>primary [{unit}]</th></tr>",
            html_escape(&s.name),
            html_escape(&s.description),
            s.sim.metrics_start,
            s.sim.duration,
        );
        for r in &sr {
            let _ = writeln!(
                body,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                html_escape(&r.controller),
                html_escape(&r.status),
                fmt(r.primary)
            );
        }
        body += "</table>\n";
        for a in focus_axes(first.focus) {
            let rname = format!("{a}_ref");
            let cols: Vec<PlotColumn> = sr
                .iter()
                .filter_map(|r| {
                    let p = r.plot.as_ref()?;
                    Some((
                        r.controller.clone(),
                        p.column("t")?,
                        p.column(a)?,
                        p.column(&rname)?,
                    ))
                })
                .collect();
            let mut series: Vec<Series> = cols
                .iter()
                .map(|(l, t, y, _)| Series::solid(l.clone(), t, y))
                .collect();
            // the position reference is common; attitude references are each
            // controller's own (the first is drawn for orientation)
            if let Some((_, t, _, r)) = cols.first() {
                series.push(Series::reference(format!("{a} reference (dashed)"), t, r));
            }
            let unit = if first.focus == Focus::Position {
                "m"
            } else {
                "rad"
            };
            body += &line_chart(
                &format!("{} — {a}", s.name),
                "t [s]",
                &format!("{a} [{unit}]"),
                &series,
            );
            body += "\n";
        }
    }
    page("rotorsim compare", &body)
}

/// How the gains were chosen; printed into docs/results.md.
const TUNING: &str = "\
Every controller got the same tuning effort: one design pass by a shared pole rule and no \
per-scenario or per-claim adjustment. Two changes were made after looking at simulation \
results; both are stated below (the adaptation rate of the two RBF networks, and an LQR \
variant that was tried and reverted). The \
seeds' own numeric gains for seeds 001 and 002 were lost in text extraction, so the paper \
values could not be used; seed 000's Table 2 gains are used as published.\n\n\
- **Shared rule** — the linear part of every controller puts the nominal error poles at \
  about 2 rad/s horizontally, 3 rad/s in altitude and 20 rad/s in attitude (double poles): \
  `pd` kp=4, kd=4 / 400, 40; the seed-001 family `elm-smc`, `smc`, `bp-nn-smc`, `seed001-pd` \
  share the PD outer loop (4, 4), backstepping altitude c1=c2=3 and one attitude law whose \
  in-layer error dynamics are ë = −400e − 40ė (ELM-SMC and BP-NN-SMC: kᵀe = (200, 20) plus the \
  sliding term's η/Φ = 20 on s = ė + 10e; SMC: λ = 20 with η/Φ = 20; PD: 400, 40; a test \
  computes the poles from the gains); `fuzzy-dsc` and \
  `backstepping-smc` use k1=k2 from s² + (k1+k2)s + k1k2 + 1 (1.75, 2.83, 20); `lqr` uses \
  one pass of Bryson's rule (largest acceptable 0.1 m, 0.05 m, 0.1 rad, 0.5 m/s, 1 rad/s, 1 N, \
  0.02 N m). Its poles, listed below, are slower in attitude (≈ 7 rad/s) than the rule. A second \
  set of maxima that met the rule (attitude poles ≈ 20 rad/s) was tried and crashed on \
  `seed002-position` (the 15 rad/s Qball thrust lag destabilises it), so the one-pass design is \
  kept; that is the only gain change made after looking at a simulation, and it was reverted.\n\
- **Practical baselines** — `px4-cascade` takes PX4's default gains and `se3-geometric` the \
  gains of Lee et al.'s numerical example, each scaled to this airframe by one stated rule \
  (docs/model.md#practical-baselines), in one pass.\n\
- **Robust terms** — one disturbance bound for all sliding-mode terms in attitude: \
  η = 10 rad/s², Φ = 0.5 rad/s (ELM-SMC, SMC, BP-NN-SMC, backstepping-SMC).\n\
- **Learning** — ELM-SMC and BP-NN-SMC use the same network (10 Gaussian RBF nodes per \
  axis, same seed, same draw, β(0) = 0) and the same output-weight learning rate; BP-NN-SMC \
  additionally trains centres and widths by back-propagation (rate 0.5). The learning rate \
  was first 50: ELM-SMC then crashed on both seed-002 presets and BP-NN-SMC on \
  `seed001-attitude-regulation`. It is now 2 for both networks, from the rule “adaptation \
  about ten times slower than the error poles” (√(γ‖h‖²) ≈ 2 rad/s with ‖h‖² ≈ 2.5). Fuzzy \
  DSC's rates already met that rule (√(r‖ψ‖²) ≈ 1 rad/s for position, 3 rad/s for attitude): 25 \
  rules per channel, r = 5 (position) / 50 (attitude), σ = 0.01, observer ε = 0.02 s.\n\
- The full gain tables below are generated from the registry defaults.\n";

/// The default matrix (no --scenario, no --config): only then does the results
/// document carry the claim sections that fly their own campaigns and experiments.
fn full_matrix(args: &CompareArgs) -> bool {
    args.scenarios.is_empty() && args.configs.is_empty()
}

fn results_doc(
    rows: &[Row],
    scenarios: &[rotorsim_model::Scenario],
    controllers: &[String],
    tables: &str,
    full: bool,
) -> String {
    let mut d = String::new();
    d += RESULTS_TITLE;
    d += "\n\n";
    d += "Generated by `cargo run --release -- compare --results docs/results.md` — do not edit by hand. \
On the same platform the same command gives the same file (every run is deterministic for a given \
config and seed; wall times are written to `out/compare/timing.md` only).\n\n";
    let _ = writeln!(
        d,
        "Platform: {}. Runs that stay on their reference agree across math libraries to round-off, \
but a run that diverges amplifies the last-bit differences of `sin`, `cos` and `exp` between them: \
crash times and the errors of diverging runs hold for this platform (README, \"Reproducing the \
results\").\n",
        crate::platform::math_platform()
    );
    let _ = writeln!(
        d,
        "Matrix: {} scenarios × {} controllers = {} runs; {} not stable.\n",
        scenarios.len(),
        controllers.len(),
        rows.len(),
        rows.iter().filter(|r| !r.stable()).count()
    );
    d += "## Verdicts per seed claim\n\n";
    d += "A claim \"A beats B\" is judged on the primary figure of merit of each of the seed's scenarios \
(RMS of the 3-D position error for position tasks, of the attitude error for attitude tasks, over the \
metrics window); an unstable run loses. Our scenarios are readings of the seeds (their numbers were \
lost in extraction), so a verdict is about this reproduction, not about the papers' own setups.\n\n";
    for v in compare::verdicts(rows) {
        let _ = writeln!(
            d,
            "### {} — {}\n\n**Verdict: {}.**\n",
            v.seed, v.claim, v.verdict
        );
        for e in &v.evidence {
            let _ = writeln!(d, "- {e}");
        }
        d += "\n";
    }
    // the sections that fly their own runs are built side by side (rayon::join), so
    // that the long flights of one do not leave a core idle
    let has = |name: &str| full && controllers.iter().any(|c| c == name);
    let only = |on: bool, f: &(dyn Fn() -> String + Sync)| if on { f() } else { String::new() };
    let ((campaigns, elm), ((s000, abl), (s002, s003))) = rayon::join(
        || {
            rayon::join(
                || {
                    only(
                        has("elm-smc") && has("fuzzy-dsc"),
                        &crate::seed_claims::campaign_verdicts,
                    )
                },
                || only(has("elm-smc"), &|| elm_ablation_section(rows)),
            )
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || {
                            only(has("dual-nn-smc"), &|| {
                                crate::seed_claims::seed000_section(rows)
                            })
                        },
                        || {
                            only(controllers.iter().any(|c| c == "dual-nn-smc"), &|| {
                                crate::ablation::section(rows)
                            })
                        },
                    )
                },
                || {
                    rayon::join(
                        || only(has("fuzzy-dsc"), &crate::seed_claims::seed002_section),
                        || only(full, &crate::seed_claims::seed003_section),
                    )
                },
            )
        },
    );
    for sec in [campaigns, elm, s000, abl, s002, s003] {
        d += &sec;
    }
    let bad: Vec<&Row> = rows.iter().filter(|r| !r.stable()).collect();
    if !bad.is_empty() {
        d += "## Runs that were not stable\n\n";
        for r in bad {
            let _ = writeln!(
                d,
                "- `{}` on `{}`: {} at t = {:.2} s. {}",
                r.controller,
                r.scenario,
                r.status,
                r.t_end,
                diagnosis(r)
            );
        }
        d += "\n";
    }
    d += "## How the gains were chosen\n\n";
    d += TUNING;
    let poles = rotorsim_model::controller::lqr::closed_loop_poles(
        &rotorsim_model::quadrotor::QuadParams::default(),
        &Default::default(),
    );
    let list: Vec<String> = poles
        .iter()
        .filter(|(_, im)| *im >= 0.0)
        .map(|(re, im)| {
            if *im > 0.0 {
                format!("{re:.2} ± {im:.2}i")
            } else {
                format!("{re:.2}")
            }
        })
        .collect();
    let _ = writeln!(
        d,
        "\n`lqr` closed-loop poles of the nominal hover linearisation (A − BK): {}.",
        list.join(", ")
    );
    d += "\n";
    for name in controllers {
        let Some(v) = gain_table(name) else { continue };
        let _ = writeln!(d, "<details><summary><code>{name}</code> gains</summary>\n\n| gain | value | unit | description |\n|---|---:|---|---|");
        for (n, val, unit, desc) in v {
            let _ = writeln!(d, "| {n} | {val} | {unit} | {desc} |");
        }
        d += "\n</details>\n\n";
    }
    d += "## Tables\n\n";
    d += tables;
    d
}

/// Seed 001: is it the network or the gain? ELM-SMC with its learning rate set to 0
/// (β stays 0, so f̂ = 0: the same law without the network) beside the family.
fn elm_ablation_section(rows: &[Row]) -> String {
    use rotorsim_model::scenario::Claim;
    let mut d = String::from(
        "## Seed 001: the network or the gain?

",
    );
    d += "Every member of the seed-001 family has the same outer loop and the same in-layer attitude error poles (s + 20)² (docs/model.md#seed-001-controllers; `cargo test --release -p rotorsim-model --test seed001_family` computes them from the gains). `elm-smc, γ = 0` is ELM-SMC with `learning_rate = 0`: β stays 0, so it is the same law without the network. Primary figure of each scenario; on position tasks the attitude-loop figure (φ/θ RMSE against each controller's own references) in brackets.\n\n";
    let cols = [
        "elm-smc",
        "elm-smc, γ = 0",
        "bp-nn-smc",
        "smc",
        "seed001-pd",
    ];
    let _ = writeln!(
        d,
        "| scenario | {} |\n|---|{}",
        cols.join(" | "),
        "---:|".repeat(cols.len())
    );
    for sc in compare::claim_scenarios(Claim::Seed001) {
        let Some(base) = rotorsim_model::scenario::preset(sc) else {
            continue;
        };
        let mut off = base.clone();
        off.controller.elm_smc.learning_rate = 0.0;
        let ablated = compare::run_one(&off, "elm-smc", 0);
        let cell = |r: Option<&Row>| match r {
            Some(r) if r.stable() => match (r.focus, compare::attitude_loop_figure(r)) {
                (Focus::Position, Some(a)) => format!("{:.4} ({a:.4})", r.primary),
                _ => format!("{:.4}", r.primary),
            },
            Some(r) => r.status.clone(),
            None => "–".into(),
        };
        let find = |c: &str| rows.iter().find(|r| r.scenario == sc && r.controller == c);
        let _ = writeln!(
            d,
            "| `{sc}` | {} | {} | {} | {} | {} |",
            cell(find("elm-smc")),
            cell(Some(&ablated)),
            cell(find("bp-nn-smc")),
            cell(find("smc")),
            cell(find("seed001-pd"))
        );
    }
    d += "\n";
    d
}

/// One controller's columns of an overlay plot (name and its series).
type PlotColumn = (String, Vec<f64>, Vec<f64>, Vec<f64>);

/// Gain table (name, default value, unit, description) of a registry entry,
/// from the entry's own variable table.
fn gain_table(name: &str) -> Option<Vec<(String, String, String, String)>> {
    let entry = rotorsim_model::controller::lookup(name)?;
    Some(
        entry
            .gain_vars
            .iter()
            .enumerate()
            .map(|(i, v)| {
                (
                    v.name.to_string(),
                    (entry.default_gain)(i)
                        .map(|x| format!("{x}"))
                        .unwrap_or_default(),
                    v.unit.to_string(),
                    v.description.replace('|', "/"),
                )
            })
            .collect(),
    )
}

/// A measured diagnosis: when the scenario has an actuator lag, the same run
/// without it tells whether the lag is what the controller does not tolerate.
fn diagnosis(r: &Row) -> String {
    let Some(mut s) = rotorsim_model::scenario::preset(&r.scenario) else {
        return String::new();
    };
    if s.plant.thrust_lag_omega <= 0.0 && s.plant.motor_tau <= 0.0 {
        return String::new();
    }
    s.plant.thrust_lag_omega = 0.0;
    s.plant.motor_tau = 0.0;
    let again = rotorsim_model::compare::run_one(&s, &r.controller, 0);
    if again.stable() {
        format!(
            "The same run without the actuator lag is stable (figure of merit {:.4}): this controller with these gains does not tolerate the lag.",
            again.primary
        )
    } else {
        format!(
            "The same run without the actuator lag is not stable either ({}).",
            again.status
        )
    }
}
