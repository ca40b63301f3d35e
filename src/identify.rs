//! `rotorsim identify`: system identification of the TRMS paths of seed 003 (docs/model.md#identification),
//! or of a user's own input/output CSV; writes `identify.json` (summary) and
//! `identify.html` (self-contained report with inline SVG figures).

use anyhow::{anyhow, bail, Context, Result};
use plotters::prelude::*;
use rotorsim_model::ident::siso::{identify_siso, NarxReport, SisoConfig, SisoData, SisoReport};
use rotorsim_model::ident::trms_paths::{
    experiment_records, identify_all, summarize, IdentSummary, TrmsIdentConfig,
};
use rotorsim_model::ident::validate::Detrend;
use rotorsim_model::trms::{TrmsParams, TrmsPreset};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct IdentifyArgs {
    /// Output directory.
    #[arg(long, default_value = "out/identify")]
    pub out: PathBuf,
    /// Print the JSON summary on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Seed of the excitation and noise (TRMS mode).
    #[arg(long, default_value_t = 3)]
    pub seed: u64,
    /// Output noise SNR in dB (TRMS mode; seed 003: 25 dB).
    #[arg(long, default_value_t = 25.0)]
    pub snr_db: f64,
    /// TRMS parameter preset (TRMS mode).
    #[arg(long, value_enum, default_value = "manual")]
    pub preset: PresetArg,
    /// Identify a user's CSV instead of the TRMS: path of the file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Input column of the CSV.
    #[arg(long)]
    pub input: Option<String>,
    /// Output column of the CSV.
    #[arg(long)]
    pub output: Option<String>,
    /// Sampling time [s] of the CSV (default: from a `t` or `time` column).
    #[arg(long)]
    pub ts: Option<f64>,
    /// Fraction of the CSV (its tail) kept for validation.
    #[arg(long, default_value_t = 0.3)]
    pub val_fraction: f64,
    /// The CSV output integrates (e.g. an angle driven by a rate): fit increments.
    #[arg(long)]
    pub integrating: bool,
    /// TRMS mode: also write the noise-free experiment records (t, u1, u2, psi, phi;
    /// experiments A = u1 excited, B = u2 excited) to DIR/trms_record_{A,B}_{estimation,validation}.csv.
    #[arg(long)]
    pub records: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum PresetArg {
    Manual,
    PublishedTable,
}

pub fn run(args: &IdentifyArgs) -> Result<()> {
    let t0 = std::time::Instant::now();
    if args.records && args.csv.is_some() {
        bail!("--records is for the TRMS mode (no --csv)");
    }
    let mut records = Vec::new();
    let (summary, reports) = if let Some(csv) = &args.csv {
        let data = read_csv_data(csv, args)?;
        let r = identify_siso(&data, &SisoConfig::default())
            .map_err(|e| anyhow!("identification failed: {e}"))?;
        let reports = vec![r];
        let s = summarize(&format!("csv:{}", csv.display()), None, None, &reports);
        (s, reports)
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
            ..TrmsIdentConfig::default()
        };
        let reports = identify_all(&cfg).map_err(|e| anyhow!("identification failed: {e}"))?;
        let s = summarize("trms", Some(cfg.snr_db), Some(cfg.seed), &reports);
        if args.records {
            records = experiment_records(&cfg);
        }
        (s, reports)
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let json = serde_json::to_string_pretty(&summary)?;
    let jpath = args.out.join("identify.json");
    std::fs::write(&jpath, &json).with_context(|| format!("writing {}", jpath.display()))?;
    let hpath = args.out.join("identify.html");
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
        let p = args.out.join(format!("trms_record_{name}.csv"));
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
        "{:<12} {:<18} {:>10} {:>10}  structure",
        "path", "method", "fit val %", "fit est %"
    );
    for p in &s.paths {
        for m in &p.methods {
            println!(
                "{:<12} {:<18} {:>10.2} {:>10.2}  {}",
                p.path, m.method, m.fit_val_pct, m.fit_est_pct, m.structure
            );
        }
        println!("  {}", p.verdict);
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
    let ts = match args.ts {
        Some(ts) if ts > 0.0 && ts.is_finite() => ts,
        Some(ts) => bail!("--ts must be > 0, got {ts}"),
        None => {
            if t.len() < 2 {
                bail!("no --ts given and no 't'/'time' column to infer the sampling time from");
            }
            let ts = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
            if ts.is_nan() || ts <= 0.0 {
                bail!("the time column is not increasing; give --ts");
            }
            ts
        }
    };
    let n = u.len();
    if n < 40 {
        bail!(
            "{}: {n} data rows are too few (need at least 40)",
            path.display()
        );
    }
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
        u_est: u[..n_est].to_vec(),
        y_est: y[..n_est].to_vec(),
        y_est_true: None,
        u_val: u[n_est..].to_vec(),
        y_val: y[n_est..].to_vec(),
        y_val_true: None,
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

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

struct Line {
    label: String,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
}

const COLORS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

fn line(label: &str, x: &[f64], y: &[f64], i: usize) -> Line {
    Line {
        label: label.to_string(),
        pts: x
            .iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (*a, *b))
            .collect(),
        color: COLORS[i % COLORS.len()],
    }
}

fn bounds(lines: &[Line]) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, -f64::INFINITY, f64::INFINITY, -f64::INFINITY);
    for l in lines {
        for &(x, y) in &l.pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-12);
    (x0, x1, y0 - pad, y1 + pad)
}

/// A line chart as an SVG string.
fn chart(title: &str, xl: &str, yl: &str, lines: &[Line]) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 300)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let (x0, x1, y0, y1) = bounds(lines);
        let mut c = match ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
        {
            Ok(c) => c,
            Err(_) => return String::new(),
        };
        let _ = c.configure_mesh().x_desc(xl).y_desc(yl).draw();
        for l in lines {
            let col = l.color;
            if let Ok(d) =
                c.draw_series(LineSeries::new(l.pts.iter().copied(), col.stroke_width(2)))
            {
                d.label(l.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2))
                });
            }
        }
        let _ = c
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw();
        let _ = root.present();
    }
    svg
}

fn pz_map(r: &SisoReport) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (420, 400)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let m = r
            .arx
            .poles
            .iter()
            .chain(&r.arx.zeros)
            .map(|c| c.re.abs().max(c.im.abs()))
            .filter(|v| v.is_finite())
            .fold(1.1f64, f64::max)
            * 1.05;
        let Ok(mut c) = ChartBuilder::on(&root)
            .caption("Poles (x) & zeros (o), ARX", ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(-m..m, -m..m)
        else {
            return String::new();
        };
        let _ = c.configure_mesh().x_desc("Re z").y_desc("Im z").draw();
        let circle: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let a = i as f64 / 200.0 * std::f64::consts::TAU;
                (a.cos(), a.sin())
            })
            .collect();
        let _ = c.draw_series(LineSeries::new(circle, BLACK.mix(0.4)));
        let _ = c.draw_series(
            r.arx
                .poles
                .iter()
                .map(|p| Cross::new((p.re, p.im), 5, COLORS[1].stroke_width(2))),
        );
        let _ = c.draw_series(
            r.arx
                .zeros
                .iter()
                .map(|z| Circle::new((z.re, z.im), 5, COLORS[0].stroke_width(2))),
        );
        let _ = root.present();
    }
    svg
}

fn tvec(n: usize, ts: f64) -> Vec<f64> {
    (0..n).map(|k| k as f64 * ts).collect()
}

/// One "<method> (free run)" line per NARX model of `r`, its output picked by `y`, the
/// colours counted from `first`.
fn narx_free_runs(
    r: &SisoReport,
    t: &[f64],
    y: fn(&NarxReport) -> &[f64],
    first: usize,
) -> Vec<Line> {
    r.narx
        .iter()
        .enumerate()
        .map(|(i, n)| line(&format!("{} (free run)", n.method), t, y(n), first + i))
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
    h.push_str("<table><tr><th>method</th><th>structure</th><th>params</th><th>fit val (free run) %</th><th>fit val (1-step) %</th><th>fit est (free run) %</th></tr>");
    let o = r.arx.model.order;
    h.push_str(&format!(
        "<tr><td>arx</td><td>na={} nb={} nk={} ({}){}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
        o.na,
        o.nb,
        o.nk,
        r.arx.criterion,
        if r.arx.model.with_offset { " + drift term" } else { "" },
        o.n_params(),
        r.arx.fit_val_pct,
        r.arx.fit_val_one_step_pct,
        r.arx.fit_est_pct
    ));
    for n in &r.narx {
        let lags = format!(
            "ny={} nu={} nk={}",
            n.structure.ny, n.structure.nu, n.structure.nk
        );
        match &n.ensemble {
            None => h.push_str(&format!(
                "<tr><td>{}</td><td>{lags} hidden={} (kept: {:?})</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
                n.method, n.hidden, n.chosen_phase, n.n_params,
                n.fit_val_pct, n.fit_val_one_step_pct, n.fit_est_pct
            )),
            Some(e) => {
                let members: Vec<String> = e
                    .members
                    .iter()
                    .map(|m| format!("hidden={} restart={} ({:?})", m.hidden, m.restart, m.chosen_phase))
                    .collect();
                h.push_str(&format!(
                    "<tr><td>{}</td><td>{lags} ensemble of {}: {}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
                    n.method, members.len(), esc(&members.join(", ")), n.n_params,
                    n.fit_val_pct, n.fit_val_one_step_pct, n.fit_est_pct
                ));
                h.push_str(&format!(
                    "<tr><td>{} single network (for comparison)</td><td>{lags} hidden={} (kept: {:?})</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
                    n.method, e.single.hidden, e.single.chosen_phase, e.single.n_params,
                    e.single.fit_val_pct, e.single.fit_val_one_step_pct, e.single.fit_est_pct
                ));
            }
        }
    }
    h.push_str("</table>");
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
                c.hidden,
                c.restart,
                c.chosen_phase,
                c.val_mse,
                c.val_se,
                if c.settles { "yes" } else { "no" },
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
    let te = tvec(s.y_est.len(), ts);
    if let Some(yt) = &s.y_est_true {
        h.push_str(&chart(
            "Actual vs corrupted signal (estimation record)",
            "t [s]",
            &r.output_name,
            &[
                line("actual", &te, yt, 0),
                line("corrupted", &te, &s.y_est, 1),
            ],
        ));
    }
    let mut ls = vec![line("measured", &te, &s.y_est, 0)];
    ls.extend(narx_free_runs(r, &te, |n| &n.y_sim_est, 1));
    h.push_str(&chart(
        "System output vs NN output (estimation record)",
        "t [s]",
        &r.output_name,
        &ls,
    ));
    let tv = tvec(s.y_val.len(), ts);
    let mut ls = vec![
        line("measured", &tv, &s.y_val, 0),
        line("arx (free run)", &tv, &r.arx.y_sim_val, 1),
    ];
    ls.extend(narx_free_runs(r, &tv, |n| &n.y_sim_val, 2));
    for n in &r.narx {
        if let Some(e) = &n.ensemble {
            let k = ls.len();
            ls.push(line(
                &format!("{} single network (free run)", n.method),
                &tv,
                &e.single.y_sim_val,
                k,
            ));
        }
    }
    h.push_str(&chart(
        "Measured & simulated model output (validation record)",
        "t [s]",
        &r.output_name,
        &ls,
    ));
    // Training performance.
    let mut ls = Vec::new();
    for (i, n) in r.narx.iter().enumerate() {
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
        ls.push(line(&format!("{} train", n.method), &ep, &tr, 2 * i));
        ls.push(line(
            &format!("{} validation", n.method),
            &ep,
            &va,
            2 * i + 1,
        ));
    }
    h.push_str(&chart(
        "Training performance (LM; series-parallel then parallel)",
        "epoch",
        "log10 MSE (scaled)",
        &ls,
    ));
    // Step response.
    let ns = r.arx.step.len();
    let tsx = tvec(ns, ts);
    let mut ls = vec![line("arx", &tsx, &r.arx.step, 1)];
    for (i, n) in r.narx.iter().enumerate() {
        ls.push(line(&n.method, &tsx, &n.step, i + 2));
    }
    if let Some(ts_true) = &r.true_step {
        ls.insert(0, line("plant", &tsx, ts_true, 0));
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
    // Bode.
    let w: Vec<f64> = r.arx.bode.iter().map(|b| b.w.log10()).collect();
    let mag: Vec<f64> = r.arx.bode.iter().map(|b| b.mag_db).collect();
    let ph: Vec<f64> = r.arx.bode.iter().map(|b| b.phase_deg).collect();
    h.push_str(&chart(
        "Frequency response: magnitude (ARX)",
        "log10 ω [rad/s]",
        "|H| [dB]",
        &[line("arx", &w, &mag, 0)],
    ));
    h.push_str(&chart(
        "Frequency response: phase (ARX)",
        "log10 ω [rad/s]",
        "phase [deg]",
        &[line("arx", &w, &ph, 0)],
    ));
    h.push_str(&pz_map(r));
    // Residual autocorrelation.
    let ra = &r.arx.resid;
    let lags: Vec<f64> = ra.lags.iter().map(|&l| l as f64).collect();
    let band = ra.band99;
    h.push_str(&chart(
        &format!(
            "Autocorrelation of ARX residuals ({} lags outside 99 % band)",
            ra.n_outside
        ),
        "lag",
        "r(τ)",
        &[
            line("r(τ)", &lags, &ra.r, 0),
            line("+2.58/√N", &lags, &vec![band; lags.len()], 1),
            line("−2.58/√N", &lags, &vec![-band; lags.len()], 1),
        ],
    ));
    h
}

fn html_report(s: &IdentSummary, reports: &[SisoReport]) -> String {
    let mut body = format!(
        "<h1>rotorsim identify</h1><p>Source: {}. Estimation record {} samples, validation record {} samples, Ts = {} s{}.</p>",
        esc(&s.source),
        s.n_est,
        s.n_val,
        s.ts,
        s.snr_db.map_or(String::new(), |v| format!(", output noise {v} dB SNR"))
    );
    body.push_str("<table><tr><th>path</th><th>method</th><th>fit val (free run) %</th></tr>");
    for p in &s.paths {
        for m in &p.methods {
            body.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{:.2}</td></tr>",
                esc(&p.path),
                esc(&m.method),
                m.fit_val_pct
            ));
        }
    }
    body.push_str("</table><p>fit = 100 (1 − ‖y − ŷ‖/‖y − mean(y)‖) on data not used for training, by free-run simulation (Matlab <code>compare</code>).</p>");
    for r in reports {
        body.push_str(&path_section(r));
    }
    format!(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>rotorsim identify</title><style>body{{font-family:sans-serif;max-width:800px;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px}}svg{{display:block;margin:8px 0}}</style></head><body>{body}</body></html>"
    )
}
