//! `rotorsim identify`: system identification of the TRMS paths of seed 003 (docs/model.md#identification),
//! or of a user's own input/output CSV; writes `identify.json` (summary) and
//! `identify.html` (self-contained report with inline SVG figures).
//!
//! The files: this one (the arguments, the run, the table), `csv.rs` (a user's
//! CSV: its columns, sampling time and the input-delay hint) and `report.rs`
//! (the HTML report).

mod csv;
mod report;

use anyhow::{anyhow, bail, Context, Result};
use rotorsim_model::ident::signals::SnrReference;
use rotorsim_model::ident::siso::identify_siso;
use rotorsim_model::ident::siso::status_text;
use rotorsim_model::ident::trms_paths::{
    experiment_records, identify_all, summarize, IdentSummary, TrmsIdentConfig,
};
use rotorsim_model::ident::validate::ModelStatus;
use rotorsim_model::trms::{TrmsParams, TrmsPreset};
use std::path::PathBuf;

pub use csv::MAX_NK;
use csv::{csv_config, delay_hint, read_csv_data};
use report::{gain_warning, html_report};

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
    /// Print nothing on success (the files are written as usual).
    #[arg(long, conflicts_with = "json")]
    pub quiet: bool,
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
        let r = identify_siso(&data, &cfg).map_err(|e| {
            let e = e.to_string();
            // the NARX takes the lags of the ARX order the search chose, and trains
            // on the estimation part alone: a record can hold the one and not the other
            let hint = if e.starts_with("NARX:") && e.contains("too few") {
                format!(
                    " ({} estimation samples of the record's rows; the NARX's lags are those \
                     of the ARX order chosen, so the comparison needs a longer record)",
                    data.records.y_est.len()
                )
            } else {
                String::new()
            };
            anyhow!("identification failed: {e}{hint}")
        })?;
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
    } else if !args.quiet {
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
