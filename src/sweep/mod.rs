//! `rotorsim sweep`: Monte Carlo campaigns (docs/sweep.md).
//!
//! The campaign file and the sampling are in `rotorsim_model::campaign` (pure);
//! this front end resolves the base, runs samples × controllers on a rayon pool,
//! appends `samples.csv` row by row, resumes, replays and exports one sample,
//! and writes `summary.json` and `report.html`.

mod html;
mod report;
mod runner;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use rotorsim_model::campaign::{Campaign, Sampler};
use rotorsim_model::scenario::{self, Scenario};

pub use report::{
    check_results_target, check_section_writer, replace_results_section, results_section_of,
    Summary,
};
pub use runner::{
    append_rows, begin, campaign as run_campaign, campaign_until as run_campaign_until, run_pair,
    Pending,
};

/// Built-in campaigns: (name, file text).
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "robustness",
        include_str!("../../campaigns/robustness.toml"),
    ),
    (
        "seed000-uncertainty",
        include_str!("../../campaigns/seed000-uncertainty.toml"),
    ),
    (
        "seed000-gains",
        include_str!("../../campaigns/seed000-gains.toml"),
    ),
    (
        "seed001-uncertainty",
        include_str!("../../campaigns/seed001-uncertainty.toml"),
    ),
    (
        "seed002-uncertainty",
        include_str!("../../campaigns/seed002-uncertainty.toml"),
    ),
];

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// A built-in campaign (see --list) or a campaign TOML file.
    #[arg(long, required_unless_present = "list")]
    pub campaign: Option<String>,
    /// List the built-in campaigns.
    #[arg(long, conflicts_with = "campaign")]
    pub list: bool,
    /// Number of samples (overrides the campaign's `samples`).
    #[arg(long)]
    pub samples: Option<i64>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default `out/sweep-<campaign name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue an interrupted campaign in --out: completed (sample, controller)
    /// pairs of samples.csv are kept and skipped.
    #[arg(long)]
    pub resume: bool,
    /// Re-run sample K with its full trace and report (into <out>/replay-K-<controller>).
    #[arg(long, value_name = "K", conflicts_with = "export")]
    pub replay: Option<u64>,
    /// Print sample K as a scenario TOML (for `simulate --config`).
    #[arg(long, value_name = "K")]
    pub export: Option<u64>,
    /// With --replay / --export: only this controller (default: every campaign controller
    /// for --replay, the first for --export).
    #[arg(long)]
    pub controller: Option<String>,
    /// Also write (or replace) the campaign's section of this results file (e.g. docs/results.md).
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// A campaign with its resolved base and the text that defines it.
pub struct Loaded {
    pub campaign: Campaign,
    pub sampler: Sampler,
    /// What `--campaign` was (a built-in name or a path), for the replay commands.
    pub source: String,
}

fn load(args: &SweepArgs) -> Result<Loaded> {
    load_source(&args.campaign.clone().unwrap_or_default(), args.samples)
}

/// A built-in campaign or a campaign file, with its base scenario resolved
/// (relative to the file) and `samples` overriding the file's.
pub fn load_source(src: &str, samples: Option<i64>) -> Result<Loaded> {
    let (text, dir) = campaign_text(src)?;
    let c = parse(src, &text, samples)?;
    let base = resolve_base(&c.base, dir.as_deref())
        .map_err(|e| anyhow::anyhow!("{src}: campaign field `base`: {e}"))?;
    prepared(c, &base, src)
}

/// The text of a built-in campaign or campaign file, and the file's folder.
pub fn campaign_text(src: &str) -> Result<(String, Option<PathBuf>)> {
    match BUILTIN.iter().find(|(n, _)| *n == src) {
        Some((_, t)) => Ok((t.to_string(), None)),
        None => {
            let p = Path::new(src);
            if !p.exists() {
                bail!(
                    "unknown campaign `{src}`: not a built-in ({}) and no such file",
                    BUILTIN.iter().map(|b| b.0).collect::<Vec<_>>().join(", ")
                );
            }
            let t = std::fs::read_to_string(p).with_context(|| format!("reading {src}"))?;
            Ok((t, p.parent().map(Path::to_path_buf)))
        }
    }
}

/// The campaign self-contained, for workers that may not see its files: its
/// text, and the text of its base scenario when the base is a file (None for a
/// preset). [`load_parts`] gives back the same [`Loaded`].
pub fn portable(src: &str) -> Result<(String, Option<String>)> {
    let (text, dir) = campaign_text(src)?;
    let c = parse(src, &text, None)?;
    if scenario::preset(&c.base).is_some() {
        return Ok((text, None));
    }
    let p = base_path(&c.base, dir.as_deref());
    let base = std::fs::read_to_string(&p)
        .with_context(|| format!("{src}: campaign field `base`: reading {}", p.display()))?;
    Ok((text, Some(base)))
}

/// The [`Loaded`] campaign of [`portable`]'s parts.
pub fn load_parts(
    src: &str,
    text: &str,
    base_text: Option<&str>,
    samples: Option<i64>,
) -> Result<Loaded> {
    let c = parse(src, text, samples)?;
    let base = match base_text {
        None => resolve_base(&c.base, None),
        Some(t) => Scenario::from_toml(t).map_err(|e| anyhow::anyhow!("{}: {e}", c.base)),
    }
    .map_err(|e| anyhow::anyhow!("{src}: campaign field `base`: {e}"))?;
    prepared(c, &base, src)
}

fn parse(src: &str, text: &str, samples: Option<i64>) -> Result<Campaign> {
    let mut c = Campaign::from_toml(text).map_err(|e| anyhow::anyhow!("{src}: {e}"))?;
    if let Some(n) = samples {
        c = c
            .with_samples(n)
            .map_err(|e| anyhow::anyhow!("--samples: {e}"))?;
    }
    Ok(c)
}

fn prepared(c: Campaign, base: &Scenario, src: &str) -> Result<Loaded> {
    let sampler = c.prepare(base).map_err(|e| anyhow::anyhow!("{src}: {e}"))?;
    Ok(Loaded {
        campaign: c,
        sampler,
        source: src.to_string(),
    })
}

/// A base that is a file: relative to the campaign file's folder.
fn base_path(base: &str, dir: Option<&Path>) -> PathBuf {
    match dir {
        Some(d) if Path::new(base).is_relative() => d.join(base),
        _ => PathBuf::from(base),
    }
}

/// A preset name, or a scenario file (relative to the campaign file).
fn resolve_base(base: &str, dir: Option<&Path>) -> Result<Scenario> {
    if let Some(s) = scenario::preset(base) {
        return Ok(s);
    }
    let p = base_path(base, dir);
    if !p.exists() {
        bail!(
            "`{base}` is neither a preset ({}) nor a file",
            scenario::preset_names().collect::<Vec<_>>().join(", ")
        );
    }
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    Scenario::from_toml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
}

pub fn run(args: &SweepArgs) -> Result<i32> {
    if args.list {
        for (name, text) in BUILTIN {
            let c = Campaign::from_toml(text).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let n = c.controllers.len();
            println!(
                "{name:<20} {} samples × {n} controller{}: {}",
                c.samples,
                if n == 1 { "" } else { "s" },
                c.description
            );
        }
        return Ok(0);
    }
    if let (Some(c), None, None) = (&args.controller, args.replay, args.export) {
        // it flew every controller of the campaign without a word
        bail!(
            "--controller `{c}` selects the controller of --replay or --export; a campaign \
             flies the controllers of its `controllers` list (for fewer, write a campaign \
             file that names them)"
        );
    }
    let l = load(args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::simulate::default_out(&format!("sweep-{}", l.campaign.name)));
    let controllers = match &args.controller {
        Some(c) if !l.campaign.controllers.contains(c) => bail!(
            "--controller `{c}` is not in the campaign's controllers ({})",
            l.campaign.controllers.join(", ")
        ),
        Some(c) => vec![c.clone()],
        None => l.campaign.controllers.clone(),
    };
    if let Some(k) = args.export {
        check_index(k, &l.campaign)?;
        let mut s = l
            .sampler
            .sample(k)
            .map_err(|e| anyhow::anyhow!("sample {k}: {e}"))?
            .scenario;
        s.controller.name = controllers[0].clone();
        print!("{}", export_toml(&s));
        return Ok(0);
    }
    if let Some(k) = args.replay {
        check_index(k, &l.campaign)?;
        return runner::replay(&l, k, &controllers, &out);
    }
    if let Some(path) = &args.results {
        report::check_results_target(path)?;
        report::check_section_writer(path, &l.campaign.name, "rotorsim sweep")?;
    }
    let code = runner::campaign(&l, args, &out)?;
    if code != 0 {
        return Ok(code);
    }
    finish(&l, &out, args.results.as_deref(), true)?;
    Ok(0)
}

/// A finished campaign in `out`: samples.csv in (sample, controller) order,
/// summary.json and report.html written (and the campaign's section of
/// `results`, when given); the summary, printed when `print`.
pub fn finish(l: &Loaded, out: &Path, results: Option<&Path>, print: bool) -> Result<Summary> {
    let csv_path = out.join("samples.csv");
    runner::sort_rows(l, &csv_path)?;
    let rows = runner::read_rows(&csv_path)?;
    let summary = report::summarize(l, &rows);
    crate::write_file(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    crate::write_file(out.join("report.html"), html::html(l, &rows, &summary))?;
    if print {
        report::print(&summary);
    }
    if let Some(path) = results {
        report::write_results_section(path, l, &summary)?;
        eprintln!(
            "wrote the `{}` campaign section of {}",
            l.campaign.name,
            path.display()
        );
    }
    if print {
        eprintln!(
            "wrote {}/{{samples.csv, summary.json, report.html}}",
            out.display()
        );
    }
    Ok(summary)
}

fn check_index(k: u64, c: &Campaign) -> Result<()> {
    if k >= c.samples {
        bail!(
            "sample {k} is out of range: the campaign has {} samples (0..{})",
            c.samples,
            c.samples
        );
    }
    Ok(())
}

/// A complete scenario file: every table given, so nothing comes from the preset.
pub fn export_toml(s: &Scenario) -> String {
    // every table of the scenario is written, so nothing of the preset a file
    // starts from (`seed000` without a `preset` key) is left: no `preset` line,
    // which read as the campaign's base whatever that was
    format!(
        "# one drawn sample, every table set (`rotorsim simulate --config FILE`)\n{}",
        s.to_toml()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse_and_sample() {
        for (name, text) in BUILTIN {
            let c = Campaign::from_toml(text).unwrap();
            let base = resolve_base(&c.base, None).unwrap();
            let s = c.prepare(&base).unwrap();
            for k in 0..20 {
                let x = s.sample(k).unwrap().scenario;
                let back = Scenario::from_toml(&export_toml(&x)).unwrap();
                assert_eq!(back.plant, x.plant, "{name} {k}");
                assert_eq!(back.disturbance, x.disturbance, "{name} {k}");
                assert_eq!(back.reference, x.reference, "{name} {k}");
                assert_eq!(back.sim, x.sim, "{name} {k}");
            }
        }
    }
}
