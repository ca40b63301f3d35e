//! `rotorsim identify`: system identification of the TRMS paths of seed 003 (docs/model.md#identification),
//! or of a user's own input/output CSV; writes `identify.json` (summary) and
//! `identify.html` (self-contained report with inline SVG figures).

use anyhow::{anyhow, bail, Context, Result};
use rotorsim_model::ident::arx::delay_losses;
use rotorsim_model::ident::signals::SnrReference;
use rotorsim_model::ident::siso::{
    identify_siso, NarxReport, SisoConfig, SisoData, SisoRecords, SisoReport,
};
use rotorsim_model::ident::trms_paths::{
    experiment_records, identify_all, summarize, IdentSummary, TrmsIdentConfig,
};
use rotorsim_model::ident::validate::Detrend;
use rotorsim_model::params::Num;
use rotorsim_model::trms::{TrmsParams, TrmsPreset};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct IdentifyArgs {
    /// Output directory (default: `out/identify` for the TRMS, and for `--csv FILE`
    /// one named after the file and the columns, e.g.
    /// `out/identify-circle10-trace-U2-phi_dot` for `out/circle10/trace.csv`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite the report of an earlier run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Print the JSON summary on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Seed of the excitation and noise (TRMS mode).
    #[arg(long, default_value_t = 3, conflicts_with = "csv")]
    pub seed: u64,
    /// Output noise SNR in dB (TRMS mode; seed 003: 25 dB).
    #[arg(long, default_value_t = 25.0, conflicts_with = "csv")]
    pub snr_db: f64,
    /// What the SNR is measured against (TRMS mode): `signal` (the output's variance)
    /// or `0dBW` (Matlab's `awgn(y, snr)` without 'measured': σ = 10^(−snr/20)).
    #[arg(long, default_value = "signal", value_parser = parse_snr_reference, conflicts_with = "csv")]
    pub snr_reference: SnrReference,
    /// TRMS parameter preset (TRMS mode).
    #[arg(long, value_enum, default_value = "manual", conflicts_with = "csv")]
    pub preset: PresetArg,
    /// Identify a user's CSV instead of the TRMS: path of the file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Input column of the CSV.
    #[arg(long, requires = "csv")]
    pub input: Option<String>,
    /// Output column of the CSV.
    #[arg(long, requires = "csv")]
    pub output: Option<String>,
    /// Sampling time [s] of the CSV (default: from a `t` or `time` column).
    #[arg(long, requires = "csv")]
    pub ts: Option<f64>,
    /// Fraction of the CSV (its tail) kept for validation.
    #[arg(long, default_value_t = 0.3, requires = "csv")]
    pub val_fraction: f64,
    /// The CSV output integrates (e.g. an angle driven by a rate): fit increments.
    #[arg(long, requires = "csv")]
    pub integrating: bool,
    /// Smallest input delay nk [samples] the ARX order search tries: 0 lets the
    /// output respond to the input of its own row (a log written after the input
    /// acted), 1 is a sampled plant under a zero-order hold.
    #[arg(long, default_value_t = 1, requires = "csv")]
    pub nk_min: usize,
    /// Largest input delay nk [samples] the ARX order search tries (a dead time
    /// of that many samples).
    #[arg(long, default_value_t = 3, requires = "csv")]
    pub nk_max: usize,
    /// TRMS mode: also write the noise-free experiment records (t, u1, u2, psi, phi;
    /// experiments A = u1 excited, B = u2 excited) to DIR/trms_record_{A,B}_{estimation,validation}.csv.
    #[arg(long, conflicts_with = "csv")]
    pub records: bool,
}

fn parse_snr_reference(s: &str) -> Result<SnrReference, String> {
    SnrReference::parse(s).ok_or_else(|| format!("`{s}`: expected `0dBW` or `signal`"))
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum PresetArg {
    Manual,
    PublishedTable,
}

/// The output directory: `--out`, or the default named after the input.
pub fn out_dir(args: &IdentifyArgs) -> PathBuf {
    if let Some(o) = &args.out {
        return o.clone();
    }
    let Some(csv) = &args.csv else {
        return PathBuf::from("out/identify");
    };
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "_.-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    let mut parts = vec!["identify".to_string()];
    if let Some(parent) = csv
        .parent()
        .and_then(|p| p.file_name())
        .map(|p| p.to_string_lossy().to_string())
    {
        parts.push(clean(&parent));
    }
    if let Some(stem) = csv.file_stem() {
        parts.push(clean(&stem.to_string_lossy()));
    }
    for c in [&args.input, &args.output].into_iter().flatten() {
        parts.push(clean(c));
    }
    PathBuf::from("out").join(parts.join("-"))
}

/// The identification settings of CSV mode: the defaults, with the delay range
/// of `--nk-min` and `--nk-max`.
fn csv_config(args: &IdentifyArgs) -> Result<SisoConfig> {
    if args.nk_min > args.nk_max {
        bail!("--nk-min {} is above --nk-max {}", args.nk_min, args.nk_max);
    }
    if args.nk_max > MAX_NK {
        bail!("--nk-max {} is above {MAX_NK} samples", args.nk_max);
    }
    let mut cfg = SisoConfig::default();
    cfg.order_search.nk_min = args.nk_min;
    cfg.order_search.nk_max = args.nk_max;
    Ok(cfg)
}

/// The delays a CSV's delay scan looks at beyond the search's range: 0 to this
/// or `--nk-max`, the larger.
const DELAY_SCAN: usize = 20;

/// A residual variance at the favoured delay below this share of the best in the
/// search's range makes the hint (noise alone moves it by a few per cent).
const DELAY_HINT_RATIO: f64 = 0.5;

/// The input delay the estimation record favours (an ARX(2, 2) at each delay from
/// 0 to 20), when it lies outside `--nk-min`..`--nk-max` and explains the output
/// clearly better than any delay inside: then the order search cannot find the
/// model, and the hint names the flag.
fn delay_hint(data: &SisoData, args: &IdentifyArgs) -> Result<Option<String>> {
    let r = &data.records;
    let scan = DELAY_SCAN.max(args.nk_max);
    let losses = match delay_losses(&r.u_est, &r.y_est, data.ts, scan) {
        Ok(l) => l,
        // too short a record for the scan: the order search says its own
        Err(_) => return Ok(None),
    };
    let in_range = |nk: usize| (args.nk_min..=args.nk_max).contains(&nk);
    let best = |inside: bool| {
        losses
            .iter()
            .filter(|(nk, _)| in_range(*nk) == inside)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .copied()
    };
    let (Some((nk_out, loss_out)), Some((_, loss_in))) = (best(false), best(true)) else {
        return Ok(None);
    };
    // a NaN loss gives no hint either
    let clearly_better = loss_out.partial_cmp(&(DELAY_HINT_RATIO * loss_in));
    if clearly_better != Some(std::cmp::Ordering::Less) {
        return Ok(None);
    }
    let flag = if nk_out < args.nk_min {
        "--nk-min"
    } else {
        "--nk-max"
    };
    let pct = 100.0 * loss_out / loss_in;
    let share = if pct < 1.0 {
        "under 1 %".to_string()
    } else {
        format!("{pct:.0} %")
    };
    Ok(Some(format!(
        "the output follows the input best at a delay of {nk_out} samples, outside the order \
         search's nk = {}..{}: an ARX(2, 2) there leaves {share} of the residual variance of \
         the best delay inside; pass {flag} {nk_out}",
        args.nk_min, args.nk_max,
    )))
}

/// The longest input delay the CSV order search takes (the search fits every
/// na, nb up to 10 at each delay).
pub const MAX_NK: usize = 50;

pub fn run(args: &IdentifyArgs) -> Result<()> {
    let t0 = std::time::Instant::now();
    if args.records && args.csv.is_some() {
        bail!("--records is for the TRMS mode (no --csv)");
    }
    let out = out_dir(args);
    for f in ["identify.json", "identify.html"] {
        if out.join(f).exists() && !args.force {
            bail!(
                "{} already holds {f} from an earlier run; pass --force to overwrite it, or choose another --out DIR",
                out.display()
            );
        }
    }
    let mut records = Vec::new();
    let (summary, reports) = if let Some(csv) = &args.csv {
        let data = read_csv_data(csv, args)?;
        let cfg = csv_config(args)?;
        let r = identify_siso(&data, &cfg).map_err(|e| anyhow!("identification failed: {e}"))?;
        let mut s = summarize(
            &format!("csv:{}", csv.display()),
            None,
            None,
            std::slice::from_ref(&r),
        );
        s.delay_hint = delay_hint(&data, args)?;
        (s, vec![r])
    } else {
        let preset = match args.preset {
            PresetArg::Manual => TrmsPreset::Manual,
            PresetArg::PublishedTable => TrmsPreset::PublishedTable,
        };
        if !args.snr_db.is_finite() {
            bail!("--snr-db must be a finite number");
        }
        let cfg = TrmsIdentConfig {
            params: TrmsParams::preset(preset),
            seed: args.seed,
            snr_db: args.snr_db,
            snr_reference: args.snr_reference,
            ..TrmsIdentConfig::default()
        };
        let reports = identify_all(&cfg).map_err(|e| anyhow!("identification failed: {e}"))?;
        let mut s = summarize("trms", Some(cfg.snr_db), Some(cfg.seed), &reports);
        s.snr_reference = Some(cfg.snr_reference);
        if args.records {
            records = experiment_records(&cfg);
        }
        (s, reports)
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let json = serde_json::to_string_pretty(&summary)?;
    let jpath = out.join("identify.json");
    std::fs::write(&jpath, &json).with_context(|| format!("writing {}", jpath.display()))?;
    let hpath = out.join("identify.html");
    std::fs::write(&hpath, html_report(&summary, &reports))
        .with_context(|| format!("writing {}", hpath.display()))?;
    for (name, rec) in &records {
        // Full precision (Rust's shortest round-trip formatting), t = k Ts.
        let mut text = String::from("t,u1,u2,psi,phi\n");
        for k in 0..rec.u1.len() {
            text.push_str(&format!(
                "{},{},{},{},{}\n",
                k as f64 * summary.ts,
                rec.u1[k],
                rec.u2[k],
                rec.psi[k],
                rec.phi[k]
            ));
        }
        let p = out.join(format!("trms_record_{name}.csv"));
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
    }
    if args.json {
        println!("{json}");
    } else {
        print_table(&summary);
        println!(
            "wrote {} and {} in {:.2} s",
            jpath.display(),
            hpath.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn print_table(s: &IdentSummary) {
    println!(
        "{:<12} {:<18} {:>10} {:>10}  {:<9} structure",
        "path", "method", "fit val %", "fit est %", "status"
    );
    let fit = |f: Option<f64>| f.map_or("diverged".to_string(), |v| format!("{v:.2}"));
    for p in &s.paths {
        for m in &p.methods {
            let status = match m.status {
                ModelStatus::Ok => "ok",
                ModelStatus::Unstable => "UNSTABLE",
                ModelStatus::Diverged => "DIVERGED",
            };
            println!(
                "{:<12} {:<18} {:>10} {:>10}  {:<9} {}",
                p.path,
                m.method,
                fit(m.fit_val_pct),
                fit(m.fit_est_pct),
                status,
                m.structure
            );
            if m.status != ModelStatus::Ok {
                println!(
                    "{:<12} {:<18} warning: {} (not ranked)",
                    "",
                    "",
                    status_text(m.status, m.max_pole_modulus)
                );
            }
            if let Some(w) = gain_warning(m.gain_above_band_db) {
                println!("{:<12} {:<18} warning: {w}", "", "");
            }
        }
        println!("  {}", p.verdict);
    }
    if let Some(h) = &s.delay_hint {
        println!("  warning: {h}");
    }
}

// ---------------------------------------------------------------- CSV input

fn read_csv_data(path: &Path, args: &IdentifyArgs) -> Result<SisoData> {
    let input = args
        .input
        .as_deref()
        .ok_or_else(|| anyhow!("--csv needs --input COLUMN"))?;
    let output = args
        .output
        .as_deref()
        .ok_or_else(|| anyhow!("--csv needs --output COLUMN"))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("opening {}", path.display()))?;
    let headers = rdr
        .headers()
        .with_context(|| format!("reading the header of {}", path.display()))?
        .clone();
    let col = |name: &str| -> Result<usize> {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            anyhow!(
                "column '{name}' not found in {} (columns: {})",
                path.display(),
                headers.iter().collect::<Vec<_>>().join(", ")
            )
        })
    };
    let ci = col(input)?;
    let co = col(output)?;
    let ct = headers.iter().position(|h| h == "t" || h == "time");
    let (mut u, mut y, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for (i, rec) in rdr.records().enumerate() {
        let row = i + 2; // 1-based, after the header line
        let rec = rec.with_context(|| format!("{}: row {row} is malformed", path.display()))?;
        let get = |c: usize, name: &str| -> Result<f64> {
            let s = rec
                .get(c)
                .ok_or_else(|| anyhow!("{}: row {row} has no column '{name}'", path.display()))?;
            let v: f64 = s.parse().map_err(|_| {
                anyhow!(
                    "{}: row {row}, column '{name}': '{s}' is not a number",
                    path.display()
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}: row {row}, column '{name}' is not finite",
                    path.display()
                );
            }
            Ok(v)
        };
        u.push(get(ci, input)?);
        y.push(get(co, output)?);
        if let Some(c) = ct {
            t.push(get(c, headers.get(c).unwrap_or("t"))?);
        }
    }
    let n = u.len();
    if n < 40 {
        bail!(
            "{}: {n} data rows are too few (need at least 40)",
            path.display()
        );
    }
    let ts = match args.ts {
        Some(ts) if ts > 0.0 && ts.is_finite() => {
            // --ts may stand in for an uneven time column, but one that is off its
            // mean step scales every fitted time constant and frequency
            let mean_step = (t.len() > 1).then(|| (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64);
            if let Some(m) = mean_step.filter(|m| (ts - m).abs() > 0.01 * m.abs()) {
                eprintln!(
                    "warning: --ts {} s is not the time column's mean step, {} s; the fitted \
                     time constants and frequencies follow --ts",
                    Num(ts),
                    Num(m)
                );
            }
            ts
        }
        Some(ts) => bail!("--ts must be > 0, got {}", Num(ts)),
        None if ct.is_none() => {
            bail!("no --ts given and no 't'/'time' column to infer the sampling time from")
        }
        None => sampling_time(&t).map_err(|e| anyhow!("{}: {e}", path.display()))?,
    };
    if !(0.05..=0.9).contains(&args.val_fraction) {
        bail!("--val-fraction must be within [0.05, 0.9]");
    }
    let n_val = ((n as f64) * args.val_fraction).round() as usize;
    let n_est = n - n_val;
    let std_of = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt()
    };
    // A constant column carries no information (e.g. U2 of a hover log: no roll
    // command at all); say so instead of reporting NaN fits.
    for (name, x) in [(input, &u), (output, &y)] {
        for (part, seg) in [("estimation", &x[..n_est]), ("validation", &x[n_est..])] {
            if std_of(seg) == 0.0 {
                bail!(
                    "{}: column '{name}' is constant over the {part} part (rows {}), nothing to identify; choose an excited column",
                    path.display(),
                    if part == "estimation" {
                        format!("2..{}", n_est + 1)
                    } else {
                        format!("{}..{}", n_est + 2, n + 1)
                    }
                );
            }
        }
    }
    let std_u = std_of(&u);
    Ok(SisoData {
        name: format!("{input}->{output}"),
        input_name: input.to_string(),
        output_name: output.to_string(),
        ts,
        records: SisoRecords {
            u_est: u[..n_est].to_vec(),
            y_est: y[..n_est].to_vec(),
            y_est_true: None,
            u_val: u[n_est..].to_vec(),
            y_val: y[n_est..].to_vec(),
            y_val_true: None,
        },
        detrend_u: Detrend::Mean,
        detrend_y: if args.integrating {
            Detrend::Initial
        } else {
            Detrend::Mean
        },
        true_step: None,
        step_amplitude: if std_u > 0.0 { std_u } else { 1.0 },
        integrating: args.integrating,
    })
}

// ---------------------------------------------------------------- HTML report

use crate::chart::{escape as esc, page, render, Chart, Series, Style, REFERENCE};
use rotorsim_model::ident::siso::status_text;
use rotorsim_model::ident::validate::ModelStatus;

fn tvec(n: usize, ts: f64) -> Vec<f64> {
    (0..n).map(|k| k as f64 * ts).collect()
}

/// A fit in a table cell: the number, or "diverged" (a diverged free run has no fit).
fn fit_cell(status: ModelStatus, fit: f64) -> String {
    if status == ModelStatus::Diverged || !fit.is_finite() {
        "diverged".into()
    } else {
        format!("{fit:.2}")
    }
}

/// The status cell: "ok", or the warning.
fn status_cell(status: ModelStatus, pole: Option<f64>) -> String {
    match status {
        ModelStatus::Ok => "ok".into(),
        _ => format!("<b>&#9888; {}</b>", esc(&status_text(status, pole))),
    }
}

/// The warning for a model whose gain rises far above the excitation band.
fn gain_warning(db: Option<f64>) -> Option<String> {
    use rotorsim_model::ident::siso::GAIN_ABOVE_BAND_WARN_DB;
    let db = db.filter(|d| *d > GAIN_ABOVE_BAND_WARN_DB)?;
    Some(format!(
        "its gain above the excitation band rises {db:.0} dB over its in-band peak; the data do not constrain it there, so its step response is not trustworthy"
    ))
}

fn chart(title: &str, xl: &str, yl: &str, series: &[Series]) -> String {
    render(&Chart::new(title, xl, yl, series))
}

fn pz_map(r: &SisoReport) -> String {
    let circle: (Vec<f64>, Vec<f64>) = (0..=200)
        .map(|i| {
            let a = i as f64 / 200.0 * std::f64::consts::TAU;
            (a.cos(), a.sin())
        })
        .unzip();
    let (pr, pi): (Vec<f64>, Vec<f64>) = r.arx.poles.iter().map(|c| (c.re, c.im)).unzip();
    let (zr, zi): (Vec<f64>, Vec<f64>) = r.arx.zeros.iter().map(|c| (c.re, c.im)).unzip();
    let series = [
        Series::solid("unit circle", &circle.0, &circle.1).color(REFERENCE),
        Series {
            style: Style::Crosses,
            ..Series::solid("poles", &pr, &pi)
        },
        Series::markers("zeros", &zr, &zi),
    ];
    let title = if r.arx.status == ModelStatus::Ok {
        "Poles (x) & zeros (o), ARX".to_string()
    } else {
        format!(
            "Poles (x) & zeros (o), ARX: largest |pole| = {:.4}, unstable",
            r.arx.max_pole_modulus
        )
    };
    render(&Chart::new(&title, "Re z", "Im z", &series).equal_aspect((620, 520)))
}

/// One "<method> (free run)" line per NARX model of `r`, its output picked by `y`.
fn narx_free_runs<'a>(
    r: &'a SisoReport,
    t: &'a [f64],
    y: fn(&NarxReport) -> &[f64],
) -> Vec<Series<'a>> {
    r.narx
        .iter()
        .map(|n| {
            Series::solid(format!("{} (free run)", n.method), t, y(n))
                .clipped(n.status == ModelStatus::Diverged)
        })
        .collect()
}

fn path_section(r: &SisoReport) -> String {
    let ts = r.ts;
    let s = &r.signals;
    let mut h = format!(
        "<h2>{} ({} &rarr; {})</h2><p>{}</p>",
        esc(&r.name),
        esc(&r.input_name),
        esc(&r.output_name),
        esc(&r.verdict)
    );
    // Fit table.
    h.push_str("<table><tr><th>method</th><th>status</th><th>structure</th><th>params</th><th>fit val (free run) %</th><th>fit val (1-step) %</th><th>fit est (free run) %</th></tr>");
    let o = r.arx.model.order;
    let mut arx_status = status_cell(r.arx.status, Some(r.arx.max_pole_modulus));
    if let Some(w) = gain_warning(r.arx.gain_above_band_db) {
        arx_status += &format!("<br><b>&#9888; {}</b>", esc(&w));
    }
    h.push_str(&format!(
        "<tr><td>arx</td><td>{}</td><td>na={} nb={} nk={} ({}){}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td></tr>",
        arx_status,
        o.na,
        o.nb,
        o.nk,
        r.arx.criterion,
        if r.arx.model.with_offset { " + drift term" } else { "" },
        o.n_params(),
        fit_cell(r.arx.status, r.arx.fit_val_pct),
        r.arx.fit_val_one_step_pct,
        fit_cell(r.arx.status, r.arx.fit_est_pct)
    ));
    for n in &r.narx {
        let lags = format!(
            "ny={} nu={} nk={}",
            n.structure.ny, n.structure.nu, n.structure.nk
        );
        let st = status_cell(n.status, None);
        match &n.ensemble {
            None => h.push_str(&format!(
                "<tr><td>{}</td><td>{st}</td><td>{lags} hidden={} (kept: {:?})</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td></tr>",
                n.method, n.hidden, n.chosen_phase, n.n_params,
                fit_cell(n.status, n.fit_val_pct), n.fit_val_one_step_pct, fit_cell(n.status, n.fit_est_pct)
            )),
            Some(e) => {
                let members: Vec<String> = e
                    .members
                    .iter()
                    .map(|m| format!("hidden={} restart={} ({:?})", m.hidden, m.restart, m.chosen_phase))
                    .collect();
                h.push_str(&format!(
                    "<tr><td>{}</td><td>{st}</td><td>{lags} ensemble of {}: {}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td></tr>",
                    n.method, members.len(), esc(&members.join(", ")), n.n_params,
                    fit_cell(n.status, n.fit_val_pct), n.fit_val_one_step_pct, fit_cell(n.status, n.fit_est_pct)
                ));
                h.push_str(&format!(
                    "<tr><td>{} single network (for comparison)</td><td></td><td>{lags} hidden={} (kept: {:?})</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
                    n.method, e.single.hidden, e.single.chosen_phase, e.single.n_params,
                    e.single.fit_val_pct, e.single.fit_val_one_step_pct, e.single.fit_est_pct
                ));
            }
        }
    }
    h.push_str("</table><p>A model that is not <i>ok</i> is not ranked in the verdict: <i>unstable</i> = an ARX pole on or outside the unit circle, or a network whose free run does not come to rest under a constant input (its step response grows without bound, whatever its fit on these records); <i>diverged</i> = a free run left the data (more than 100 times its largest deviation), so it has no fit.</p>");
    for n in &r.narx {
        if let Some(e) = &n.ensemble {
            h.push_str(&format!(
                "<p><b>{}</b> is an ensemble ({}): each member is simulated on its own outputs and the outputs are averaged, and so are the one-step predictions and the step responses. The members are chosen on the held-out tail of the estimation record only. The single network is the one the one-standard-error rule keeps, and its training curve is the one shown.</p>",
                esc(&n.method),
                esc(&e.description)
            ));
        }
    }
    // NARX selection (hidden size × initialisation), judged on the held-out tail of the
    // estimation record only.
    for n in r.narx.iter().filter(|n| n.selection.len() > 1) {
        h.push_str(&format!(
            "<p><b>{} selection</b> ({} candidates; measure = free-run MSE on the held-out tail of the estimation record, scaled units; restart 0 = linear start):</p>\
             <table><tr><th>hidden</th><th>restart</th><th>phase</th><th>measure</th><th>std. error</th><th>settles</th><th>kept (single)</th><th>ensemble member</th></tr>",
            esc(&n.method),
            n.selection.len()
        ));
        for c in &n.selection {
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{:?}</td><td>{:.4e}</td><td>{:.2e}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                c.score.hidden,
                c.score.restart,
                c.score.chosen_phase,
                c.score.val_mse,
                c.score.val_se,
                if c.score.settles { "yes" } else { "no" },
                if c.kept { "&#10003;" } else { "" },
                if c.ensemble_member { "&#10003;" } else { "" }
            ));
        }
        h.push_str("</table>");
    }
    use rotorsim_model::ident::tf::poly_to_string;
    h.push_str(&format!(
        "<p><b>Discrete TF</b> (Ts = {ts} s): H(z) = ({}) / ({})<br><b>Continuous TF</b> (Tustin inverse): H(s) = ({}) / ({})<br>DC gain {:.4e}{}</p>",
        esc(&poly_to_string(&r.arx.discrete.num, "z")),
        esc(&poly_to_string(&r.arx.discrete.den, "z")),
        esc(&poly_to_string(&r.arx.continuous_tustin.num, "s")),
        esc(&poly_to_string(&r.arx.continuous_tustin.den, "s")),
        r.arx.dc_gain,
        if r.integrating { " (integrating: fixed pole at z = 1; fits on the detrended output)" } else { "" }
    ));
    let yl = format!("{} (detrended)", r.output_name);
    let te = tvec(s.y_est.len(), ts);
    if let Some(yt) = &s.y_est_true {
        h.push_str(&chart(
            "Actual vs corrupted signal (estimation record)",
            "t [s]",
            &yl,
            &[
                Series::solid("corrupted", &te, &s.y_est),
                Series::reference("actual (dashed)", &te, yt),
            ],
        ));
    }
    let mut ls = vec![Series::reference("measured (dashed)", &te, &s.y_est)];
    ls.extend(narx_free_runs(r, &te, |n| &n.y_sim_est));
    h.push_str(&chart(
        "System output vs NN output (estimation record)",
        "t [s]",
        &yl,
        &ls,
    ));
    let tv = tvec(s.y_val.len(), ts);
    let mut ls = vec![
        Series::reference("measured (dashed)", &tv, &s.y_val),
        Series::solid("arx (free run)", &tv, &r.arx.y_sim_val)
            .clipped(r.arx.status == ModelStatus::Diverged),
    ];
    ls.extend(narx_free_runs(r, &tv, |n| &n.y_sim_val));
    for n in &r.narx {
        if let Some(e) = &n.ensemble {
            ls.push(Series::solid(
                format!("{} single network (free run)", n.method),
                &tv,
                &e.single.y_sim_val,
            ));
        }
    }
    h.push_str(&chart(
        "Measured & simulated model output (validation record)",
        "t [s]",
        &yl,
        &ls,
    ));
    // Training performance.
    // (method, epochs, log10 training MSE, log10 validation MSE)
    type Curve = (String, Vec<f64>, Vec<f64>, Vec<f64>);
    let curves: Vec<Curve> = r
        .narx
        .iter()
        .map(|n| {
            let ep: Vec<f64> = n.curve.iter().map(|c| c.epoch as f64).collect();
            let tr: Vec<f64> = n
                .curve
                .iter()
                .map(|c| c.train_mse.max(1e-300).log10())
                .collect();
            let va: Vec<f64> = n
                .curve
                .iter()
                .map(|c| c.val_mse.map_or(f64::NAN, |v| v.max(1e-300).log10()))
                .collect();
            (n.method.clone(), ep, tr, va)
        })
        .collect();
    let mut ls = Vec::new();
    for (m, ep, tr, va) in &curves {
        ls.push(Series::solid(format!("{m} train"), ep, tr));
        ls.push(Series::solid(format!("{m} validation"), ep, va).dashed());
    }
    h.push_str(&chart(
        "Training performance (LM; series-parallel then parallel)",
        "epoch",
        "log10 MSE (scaled)",
        &ls,
    ));
    // Step response: a model that is not ok, or whose step peaks above ten times the
    // plant's, is drawn clipped to the range of the others, so the plant stays visible.
    let ns = r.arx.step.len();
    let tsx = tvec(ns, ts);
    let mut ls = Vec::new();
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let plant_peak = r.true_step.as_deref().map(peak);
    if let Some(ts_true) = &r.true_step {
        ls.push(Series::reference("plant (dashed)", &tsx, ts_true));
    }
    let step_series = |name: &str, status: ModelStatus, pole: Option<f64>, step: &'_ [f64]| {
        let p = peak(step);
        let huge = plant_peak.is_some_and(|q| p > 10.0 * q) || !p.is_finite();
        let label = if status != ModelStatus::Ok {
            format!("{name} ({}, clipped)", status_text(status, pole))
        } else if huge {
            format!("{name} (peak {p:.3e}, clipped)")
        } else {
            name.to_string()
        };
        (label, status != ModelStatus::Ok || huge)
    };
    let (label, clip) = step_series(
        "arx",
        r.arx.status,
        Some(r.arx.max_pole_modulus),
        &r.arx.step,
    );
    ls.push(Series::solid(label, &tsx, &r.arx.step).clipped(clip));
    for n in &r.narx {
        let (label, clip) = step_series(&n.method, n.status, None, &n.step);
        ls.push(Series::solid(label, &tsx, &n.step).clipped(clip));
    }
    h.push_str(&chart(
        &format!(
            "Step response (step of {:.3} on {})",
            r.step_amplitude, r.input_name
        ),
        "t [s]",
        &r.output_name,
        &ls,
    ));
    h.push_str(&bode_section(r));
    h.push_str(&pz_map(r));
    // Residual autocorrelation.
    let ra = &r.arx.resid;
    let lags: Vec<f64> = ra.lags.iter().map(|&l| l as f64).collect();
    let band = ra.band99;
    let (hi, lo) = (vec![band; lags.len()], vec![-band; lags.len()]);
    h.push_str(&chart(
        &format!(
            "Autocorrelation of ARX residuals ({} lags outside 99 % band)",
            ra.n_outside
        ),
        "lag",
        "r(τ)",
        &[
            Series::solid("r(τ)", &lags, &ra.r),
            Series::reference("±2.58/√N (dashed)", &lags, &hi),
            Series::reference("", &lags, &lo),
        ],
    ));
    h
}

/// Bode diagrams limited to the excitation band (where the input carries at least
/// 1 % of its peak power): the ARX model against the data's own Welch estimate.
fn bode_section(r: &SisoReport) -> String {
    let sp = &r.spectral;
    let Some((lo, hi)) = sp.band else {
        return "<p>Frequency response: the estimation input carries no power at any frequency; nothing to compare.</p>".into();
    };
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (0.8 * lo, 1.25 * hi)
    };
    let bode = r.arx.discrete.bode_between(lo, hi, 200);
    let w: Vec<f64> = bode.iter().map(|b| b.w.log10()).collect();
    let mag: Vec<f64> = bode.iter().map(|b| b.mag_db).collect();
    let ph: Vec<f64> = bode.iter().map(|b| b.phase_deg).collect();
    let pts: Vec<_> = sp.excited().collect();
    let ew: Vec<f64> = pts.iter().map(|p| p.w.log10()).collect();
    let em: Vec<f64> = pts.iter().map(|p| p.mag_db).collect();
    // the data's phase is known modulo 360°: shown on the turn nearest the model's
    let ep: Vec<f64> = pts
        .iter()
        .map(|p| {
            let model = r.arx.discrete.response_at(p.w).arg().to_degrees();
            let near = bode
                .iter()
                .min_by(|a, b| (a.w - p.w).abs().total_cmp(&(b.w - p.w).abs()))
                .map_or(model, |b| b.phase_deg);
            p.phase_deg - 360.0 * ((p.phase_deg - near) / 360.0).round()
        })
        .collect();
    let arx_label = if r.arx.status == ModelStatus::Ok {
        "arx".to_string()
    } else {
        format!(
            "arx ({})",
            status_text(r.arx.status, Some(r.arx.max_pole_modulus))
        )
    };
    let data_label = format!(
        "data: Welch Φyu/Φuu ({} × {} samples)",
        sp.segments, sp.segment
    );
    let mut h = format!(
        "<p>Frequency response within the excitation band {:.3}–{:.3} rad/s (the input's power ≥ 1 % of its peak there; outside it the data say nothing about the system). Points: the data's own estimate (Welch, Hann window, estimation record{}); line: the ARX model.</p>",
        lo,
        hi,
        if r.integrating { ", increments times the fixed integrator" } else { "" }
    );
    h.push_str(&chart(
        "Frequency response: magnitude (ARX and data, excitation band)",
        "log10 ω [rad/s]",
        "|H| [dB]",
        &[
            Series::markers(data_label.clone(), &ew, &em).color(REFERENCE),
            Series::solid(arx_label.clone(), &w, &mag),
        ],
    ));
    h.push_str(&chart(
        "Frequency response: phase (ARX and data, excitation band)",
        "log10 ω [rad/s]",
        "phase [deg]",
        &[
            Series::markers(data_label, &ew, &ep).color(REFERENCE),
            Series::solid(arx_label, &w, &ph),
        ],
    ));
    h
}

fn html_report(s: &IdentSummary, reports: &[SisoReport]) -> String {
    let mut body = format!(
        "<p>Source: {}. Estimation record {} samples, validation record {} samples, Ts = {} s{}.</p>",
        esc(&s.source),
        s.n_est,
        s.n_val,
        s.ts,
        s.snr_db.map_or(String::new(), |v| format!(
            ", output noise {v} dB SNR against {}",
            match s.snr_reference {
                Some(SnrReference::ZeroDbw) => "0 dBW (Matlab awgn without 'measured')",
                _ => "the output's variance",
            }
        ))
    );
    if let Some(h) = &s.delay_hint {
        body.push_str(&format!("<p><b>&#9888; Input delay:</b> {}.</p>", esc(h)));
    }
    body.push_str(
        "<table><tr><th>path</th><th>method</th><th>status</th><th>fit val (free run) %</th></tr>",
    );
    for p in &s.paths {
        for m in &p.methods {
            body.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&p.path),
                esc(&m.method),
                status_cell(m.status, m.max_pole_modulus),
                m.fit_val_pct
                    .map_or("diverged".into(), |f| format!("{f:.2}"))
            ));
        }
    }
    body.push_str("</table><p>fit = 100 (1 − ‖y − ŷ‖/‖y − mean(y)‖) on data not used for training, by free-run simulation (Matlab <code>compare</code>).</p>");
    for r in reports {
        body.push_str(&path_section(r));
    }
    page("rotorsim identify", &body)
}

/// The sampling time of a time column: its mean step, when the steps differ by
/// at most 1 % of it. Identification assumes one sampling time (the regressors
/// of every model here are lagged samples), so an uneven or decreasing column is
/// refused rather than averaged; `--ts` overrides the column. Rows are counted
/// as in the file (the header is row 1).
fn sampling_time(t: &[f64]) -> Result<f64, String> {
    // six significant digits: the step between two printed times is not exact
    let short = |x: f64| {
        let scale = 10f64.powi(5 - x.abs().log10().floor() as i32);
        Num((x * scale).round() / scale)
    };
    let steps = t.windows(2).map(|w| w[1] - w[0]);
    let (mut lo, mut hi) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
    for (k, step) in steps.enumerate() {
        let row = k + 3;
        // the times are finite: a row with another value is refused when read
        if step <= 0.0 {
            return Err(format!(
                "the time column is not increasing at row {row} ({} after {}); give --ts",
                Num(t[k + 1]),
                Num(t[k])
            ));
        }
        lo = if step < lo.0 { (step, row) } else { lo };
        hi = if step > hi.0 { (step, row) } else { hi };
    }
    let ts = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if hi.0 - lo.0 > 0.01 * ts {
        return Err(format!(
            "the time column is not evenly sampled: its steps range from {} s (to row {}) \
             to {} s (to row {}); resample the file, or give --ts to take its rows as \
             evenly spaced",
            short(lo.0),
            lo.1,
            short(hi.0),
            hi.1
        ));
    }
    Ok(ts)
}
