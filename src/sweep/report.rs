//! summary.json, report.html and the campaign's section of docs/results.md.

use rotorsim_model::health::RINGING_TRAVEL;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use rotorsim_model::campaign::{quantile, wilson};
use rotorsim_model::compare::Focus;
use serde::Serialize;

use super::runner::Rows;
use super::Loaded;

#[derive(Serialize)]
pub struct Quantiles {
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub max: f64,
}

#[derive(Serialize)]
pub struct Worst {
    pub sample: u64,
    pub status: String,
    /// The judged RMSE (`Summary::judged`): `position_rmse` [m] of a position
    /// task, `attitude_rmse` [rad] of an attitude task (its `position_rmse` null).
    pub position_rmse: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attitude_rmse: Option<f64>,
    pub replay: String,
}

impl Worst {
    pub(super) fn rmse(&self) -> Option<f64> {
        self.position_rmse.or(self.attitude_rmse)
    }
}

#[derive(Serialize)]
pub struct ControllerSummary {
    pub controller: String,
    pub runs: u64,
    pub passes: u64,
    pub success_rate: f64,
    /// Wilson score 95 % interval of the success rate.
    pub wilson95: [f64; 2],
    /// Runs per status ("ok", "crashed", "diverged", "non-finite", "error: …").
    pub statuses: BTreeMap<String, u64>,
    /// The judged RMSE and largest error over the runs that completed (status
    /// "ok"): `position_*` [m] for a position task, `attitude_*` [rad] over φ, θ, ψ
    /// for an attitude task (`Summary::judged`).
    pub completed: u64,
    /// null for an attitude task, whose figures are `attitude_*`.
    pub position_rmse: Option<Quantiles>,
    pub position_max: Option<Quantiles>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attitude_rmse: Option<Quantiles>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attitude_max: Option<Quantiles>,
    pub worst: Vec<Worst>,
    /// Runs on infeasible samples (exact tracking needs more lean than the tilt
    /// limit, see `campaign::feasibility`): left out of every figure above.
    pub infeasible: u64,
    /// How many of those still passed.
    pub infeasible_passes: u64,
    /// Runs on invalid samples (the draw left a field outside its range, or a
    /// scenario that does not build: status "error: …"): not flown, left out
    /// of every figure above, as the infeasible ones.
    pub invalid: u64,
    /// The first invalid sample's error, for the report.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub invalid_example: Option<String>,
    /// Passing runs whose rotor-speed commands ring: their `rotor_travel` is above
    /// `health::RINGING_TRAVEL` (hover speeds per second), as `simulate` warns.
    pub ringing: u64,
    /// The largest `rotor_travel` of the passing runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotor_travel_max: Option<f64>,
}

#[derive(Serialize)]
pub struct PassSummary {
    pub max_rmse: Option<f64>,
    pub max_error: Option<f64>,
    pub max_saturation: f64,
}

#[derive(Serialize)]
pub struct Summary {
    pub campaign: String,
    pub description: String,
    pub base: String,
    /// What the flights are judged on: "position", or "attitude" for an attitude
    /// task (x and y not controlled): the pass rule's limits and the RMSE figures.
    pub judged: &'static str,
    pub samples: u64,
    pub seed: u64,
    pub pass: PassSummary,
    pub varied: Vec<String>,
    pub controllers: Vec<ControllerSummary>,
}

pub(super) fn num(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn quantiles(mut v: Vec<f64>) -> Option<Quantiles> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(Quantiles {
        p50: quantile(&v, 0.5),
        p90: quantile(&v, 0.9),
        p99: quantile(&v, 0.99),
        max: v[v.len() - 1],
    })
}

/// The command that replays sample `k` with controller `c`.
pub fn replay_command(l: &Loaded, k: u64, c: &str) -> String {
    format!(
        "rotorsim sweep --campaign {} --samples {} --replay {k} --controller {c}",
        l.source, l.campaign.samples
    )
}

pub(super) struct Cols {
    sample: usize,
    pub(super) controller: usize,
    pub(super) status: usize,
    pass: usize,
    focus: Focus,
    /// position_rmse, or the attitude's per-axis rmse.
    rmse: Vec<usize>,
    /// position_max or attitude_max.
    max: usize,
    feasible: Option<usize>,
    travel: Option<usize>,
}

impl Cols {
    /// The judged RMSE of a row (`campaign::judged_error`, from its columns).
    pub(super) fn rmse(&self, r: &[String]) -> Option<f64> {
        match self.focus {
            Focus::Position => num(&r[self.rmse[0]]),
            Focus::Attitude => {
                let sq: Option<Vec<f64>> = self.rmse.iter().map(|&i| num(&r[i])).collect();
                sq.map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt())
            }
        }
    }

    /// The judged error's largest value in a row.
    fn max(&self, r: &[String]) -> Option<f64> {
        num(&r[self.max])
    }
}

pub(super) fn cols(rows: &Rows, focus: Focus) -> Cols {
    let c = |n: &str| rows.col(n).unwrap_or(0);
    let (rmse, max) = match focus {
        Focus::Position => (vec![c("position_rmse")], c("position_max")),
        Focus::Attitude => (
            ["rmse_phi", "rmse_theta", "rmse_psi"].map(c).to_vec(),
            c("attitude_max"),
        ),
    };
    Cols {
        sample: c("sample"),
        controller: c("controller"),
        status: c("status"),
        pass: c("pass"),
        focus,
        rmse,
        max,
        feasible: rows.col("feasible"),
        travel: rows.col("rotor_travel"),
    }
}

/// How the judged error is printed: its name, unit and scale from SI.
pub(super) struct Judged {
    pub(super) what: &'static str,
    pub(super) unit: &'static str,
    pub(super) scale: f64,
    pub(super) si: &'static str,
}

pub(super) fn judged(s: &Summary) -> Judged {
    if s.judged == "attitude" {
        Judged {
            what: "attitude",
            unit: "mrad",
            scale: 1000.0,
            si: "rad",
        }
    } else {
        Judged {
            what: "position",
            unit: "cm",
            scale: 100.0,
            si: "m",
        }
    }
}

impl Judged {
    pub(super) fn fmt(&self, v: Option<f64>) -> String {
        v.map(|v| format!("{:.1}", self.scale * v))
            .unwrap_or_else(|| "–".into())
    }
}

impl ControllerSummary {
    pub(super) fn rmse(&self) -> Option<&Quantiles> {
        self.position_rmse.as_ref().or(self.attitude_rmse.as_ref())
    }
}

pub fn summarize(l: &Loaded, rows: &Rows) -> Summary {
    let focus = l.sampler.focus();
    let c = cols(rows, focus);
    let p = &l.campaign.pass;
    let fin = |v: f64| v.is_finite().then_some(v);
    let controllers = l
        .campaign
        .controllers
        .iter()
        .map(|name| {
            let infeasible = |r: &Vec<String>| c.feasible.is_some_and(|i| r[i] == "false");
            let (invalid, flown): (Vec<&Vec<String>>, Vec<&Vec<String>>) = rows
                .records
                .iter()
                .filter(|r| r[c.controller] == *name)
                .partition(|r| r[c.status].starts_with("error: "));
            let (excluded, mine): (Vec<&Vec<String>>, Vec<&Vec<String>>) =
                flown.into_iter().partition(|r| infeasible(r));
            let runs = mine.len() as u64;
            let passes = mine.iter().filter(|r| r[c.pass] == "true").count() as u64;
            let mut statuses = BTreeMap::new();
            for r in &mine {
                *statuses.entry(r[c.status].clone()).or_insert(0) += 1;
            }
            let ok: Vec<&&Vec<String>> = mine.iter().filter(|r| r[c.status] == "ok").collect();
            let rmse: Vec<f64> = ok.iter().filter_map(|r| c.rmse(r)).collect();
            let pmax: Vec<f64> = ok.iter().filter_map(|r| c.max(r)).collect();
            // worst: failed runs first (earliest failure), then the largest RMSE
            let mut order: Vec<&&Vec<String>> = mine.iter().collect();
            order.sort_by(|a, b| {
                let key =
                    |r: &Vec<String>| (r[c.pass] == "true", -c.rmse(r).unwrap_or(f64::INFINITY));
                let (ka, kb) = (key(a), key(b));
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            });
            let worst = order
                .iter()
                .take(10)
                .map(|r| {
                    let k: u64 = r[c.sample].parse().unwrap_or(0);
                    let rmse = c.rmse(r);
                    let at = focus == Focus::Attitude;
                    Worst {
                        sample: k,
                        status: r[c.status].clone(),
                        position_rmse: rmse.filter(|_| !at),
                        attitude_rmse: rmse.filter(|_| at),
                        replay: replay_command(l, k, name),
                    }
                })
                .collect();
            let (lo, hi) = wilson(passes, runs);
            let travel: Vec<f64> = mine
                .iter()
                .filter(|r| r[c.pass] == "true")
                .filter_map(|r| c.travel.and_then(|i| num(&r[i])))
                .collect();
            ControllerSummary {
                controller: name.clone(),
                runs,
                passes,
                success_rate: if runs > 0 {
                    passes as f64 / runs as f64
                } else {
                    0.0
                },
                wilson95: [lo, hi],
                statuses,
                completed: ok.len() as u64,
                position_rmse: quantiles(rmse.clone()).filter(|_| focus == Focus::Position),
                position_max: quantiles(pmax.clone()).filter(|_| focus == Focus::Position),
                attitude_rmse: quantiles(rmse).filter(|_| focus == Focus::Attitude),
                attitude_max: quantiles(pmax).filter(|_| focus == Focus::Attitude),
                worst,
                infeasible: excluded.len() as u64,
                infeasible_passes: excluded.iter().filter(|r| r[c.pass] == "true").count() as u64,
                ringing: travel.iter().filter(|&&x| x > RINGING_TRAVEL).count() as u64,
                rotor_travel_max: travel.iter().copied().reduce(f64::max),
                invalid: invalid.len() as u64,
                invalid_example: invalid.first().map(|r| {
                    format!(
                        "sample {}: {}",
                        r[c.sample],
                        &r[c.status]["error: ".len()..]
                    )
                }),
            }
        })
        .collect();
    Summary {
        campaign: l.campaign.name.clone(),
        description: l.campaign.description.clone(),
        base: l.campaign.base.clone(),
        judged: match focus {
            Focus::Position => "position",
            Focus::Attitude => "attitude",
        },
        samples: l.campaign.samples,
        seed: l.campaign.seed,
        pass: PassSummary {
            max_rmse: fin(p.max_rmse),
            max_error: fin(p.max_error),
            max_saturation: p.max_saturation,
        },
        varied: l.sampler.columns(),
        controllers,
    }
}

/// The pass criteria of a campaign, as a sentence (no bound is ∞).
pub(super) fn pass_rule(s: &Summary) -> String {
    let p = &s.pass;
    let bound = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_else(|| "∞".into());
    if s.judged == "attitude" {
        return format!(
            "An attitude task (x and y are not controlled): a flight passes when it completes \
(no crash, no divergence) with attitude RMSE over φ, θ, ψ ≤ {} rad, maximum attitude error ≤ {} rad \
and the mixer saturated at most {:.0} % of the metrics window.",
            bound(p.max_rmse),
            bound(p.max_error),
            100.0 * p.max_saturation
        );
    }
    format!(
        "A flight passes when it completes (no crash, no divergence) with position RMSE ≤ {} m, \
maximum error ≤ {} m and the mixer saturated at most {:.0} % of the metrics window.",
        bound(p.max_rmse),
        bound(p.max_error),
        100.0 * p.max_saturation
    )
}

pub(super) fn failures(c: &ControllerSummary) -> String {
    let bad: Vec<String> = c
        .statuses
        .iter()
        .filter(|(s, _)| s.as_str() != "ok")
        .map(|(s, n)| format!("{n} {s}"))
        .chain(
            (c.completed > c.passes)
                .then(|| format!("{} completed outside the limits", c.completed - c.passes)),
        )
        .collect();
    if bad.is_empty() {
        "none".into()
    } else {
        bad.join(", ")
    }
}

/// "N (M passed)" for the infeasible samples a controller flew.
pub(super) fn infeasible_text(c: &ControllerSummary) -> String {
    format!("{} ({} passed)", c.infeasible, c.infeasible_passes)
}

/// The figures of a controller's row, as printed and as written to the results
/// page: success and its Wilson interval [%], the RMSE quantiles p50, p90, p99
/// and max [cm], the infeasible samples and the failures.
struct RowCells {
    success: String,
    wilson: [String; 2],
    rmse: [String; 4],
    infeasible: String,
    failures: String,
}

impl RowCells {
    fn of(c: &ControllerSummary, j: &Judged) -> Self {
        let q = c.rmse();
        RowCells {
            success: format!("{:.1}", 100.0 * c.success_rate),
            wilson: c.wilson95.map(|w| format!("{:.1}", 100.0 * w)),
            rmse: [
                j.fmt(q.map(|q| q.p50)),
                j.fmt(q.map(|q| q.p90)),
                j.fmt(q.map(|q| q.p99)),
                j.fmt(q.map(|q| q.max)),
            ],
            infeasible: infeasible_text(c),
            failures: failures(c),
        }
    }
}

pub fn print(s: &Summary) {
    println!(
        "campaign {}: {} samples, seed {}",
        s.campaign, s.samples, s.seed
    );
    let j = judged(s);
    if s.judged == "attitude" {
        println!("{}", pass_rule(s));
    }
    println!(
        "{:<18} {:>7} {:>17} {:>9} {:>9} {:>9} {:>9}  {:<16} failures",
        "controller",
        "success",
        "Wilson 95 %",
        format!("p50 {}", j.unit),
        format!("p90 {}", j.unit),
        format!("p99 {}", j.unit),
        format!("max {}", j.unit),
        "infeasible"
    );
    for c in &s.controllers {
        let r = RowCells::of(c, &j);
        let [p50, p90, p99, max] = &r.rmse;
        println!(
            "{:<18} {:>6}% {:>7}–{:<5} % {p50:>9} {p90:>9} {p99:>9} {max:>9}  {:<16} {}",
            c.controller, r.success, r.wilson[0], r.wilson[1], r.infeasible, r.failures
        );
    }
    if s.controllers.iter().any(|c| c.infeasible > 0) {
        println!("success and RMSE over the feasible samples; infeasible = exact tracking needs more lean than tilt_max (docs/sweep.md)");
    }
    if let Some(t) = invalid_text(s) {
        println!("{t}");
    }
    for t in ringing_texts(s) {
        println!("{t}");
    }
}

/// A line per controller some of whose passing flights ring.
pub(super) fn ringing_texts(s: &Summary) -> Vec<String> {
    s.controllers
        .iter()
        .filter(|c| c.ringing > 0)
        .map(|c| {
            format!(
                "{}: {} of its {} passing flights ring (rotor travel above {RINGING_TRAVEL} hover speed per second, at most {:.2}; `simulate` warns `rotor_ringing`)",
                c.controller,
                c.ringing,
                c.passes,
                c.rotor_travel_max.unwrap_or(f64::NAN)
            )
        })
        .collect()
}

/// What the invalid samples were, once for the campaign (every controller has
/// the same samples), or None when every draw was valid.
pub(super) fn invalid_text(s: &Summary) -> Option<String> {
    let c = s.controllers.iter().find(|c| c.invalid > 0)?;
    Some(format!(
        "{} of {} samples are invalid and were not flown (left out of every figure; e.g. {})",
        c.invalid,
        c.invalid + c.runs + c.infeasible,
        c.invalid_example.as_deref().unwrap_or("?")
    ))
}

fn markers(campaign: &str) -> (String, String) {
    (
        format!("<!-- sweep:{campaign}:begin -->"),
        format!("<!-- sweep:{campaign}:end -->"),
    )
}

/// Every sweep section of an existing results file (markers included), so that
/// `rotorsim compare --results` keeps them when it regenerates the file.
pub fn results_section_of(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("<!-- sweep:") {
        let tail = &rest[i..];
        let Some(name_end) = tail.find(":begin -->") else {
            break;
        };
        let name = &tail["<!-- sweep:".len()..name_end];
        let (_, end) = markers(name);
        let Some(j) = tail.find(&end) else { break };
        if !out.is_empty() {
            out += "\n"; // one blank line between sections, as `write_results_section` appends them
        }
        out += &tail[..j + end.len()];
        out += "\n";
        rest = &tail[j + end.len()..];
    }
    out
}

/// Write (or replace) this campaign's section of the results file.
pub fn write_results_section(path: &Path, l: &Loaded, s: &Summary) -> Result<()> {
    let mut sec = String::new();
    let _ = writeln!(
        sec,
        "## Monte Carlo campaign `{}` (generated)\n",
        s.campaign
    );
    let _ = writeln!(
        sec,
        "Generated by `cargo run --release -- sweep --campaign {} --samples {} --results {}`; \
`rotorsim compare --results` keeps this section. {} Base `{}`, seed {}, {} samples per controller. \
{} Success rates and RMSE quantiles are over the feasible samples \
(RMSE over the completed flights among them); a sample is infeasible when following its reference exactly under its deterministic \
disturbances would need more roll or pitch than the controllers' tilt limit at some instant, which no controller can do: those \
are counted apart, with how many still passed (docs/sweep.md).\n",
        l.source,
        s.samples,
        path.display(),
        s.description,
        s.base,
        s.seed,
        s.samples,
        pass_rule(s),
    );
    let j = judged(s);
    sec += "| controller | success | Wilson 95 % | RMSE p50 | RMSE p90 | failures | infeasible samples |\n|---|---:|---:|---:|---:|---|---|\n";
    for c in &s.controllers {
        let r = RowCells::of(c, &j);
        let _ = writeln!(
            sec,
            "| {} | {} % | {}–{} % | {} {u} | {} {u} | {} | {} |",
            c.controller,
            r.success,
            r.wilson[0],
            r.wilson[1],
            r.rmse[0],
            r.rmse[1],
            r.failures,
            r.infeasible,
            u = j.unit
        );
    }
    if let Some(t) = invalid_text(s) {
        let _ = writeln!(sec, "\n{t}.");
    }
    for t in ringing_texts(s) {
        let _ = writeln!(sec, "\n{t}.");
    }
    if let (Some(rule), Some(c)) = (&l.campaign.claim, s.controllers.first()) {
        let median = c.rmse().map(|q| q.p50);
        let _ = writeln!(
            sec,
            "\n{}. Rule: supported when the Wilson 95 % lower bound of `{}`'s success rate is at least {:.0} %, \
else partly supported when its median RMSE is at most {} {u}, else not supported. \
Here the lower bound is {:.1} % and the median {} {u}: **{}**.",
            rule.text,
            c.controller,
            100.0 * rule.supported_min_success,
            j.scale * rule.partly_max_median_rmse,
            100.0 * c.wilson95[0],
            j.fmt(median),
            rule.verdict(c.wilson95[0], median),
            u = j.unit
        );
    }
    replace_results_section(path, &s.campaign, &sec)
}

/// A results file to be written when the runs are done, checked before they
/// start: not a folder, its folder there (created as compare creates it), and
/// the file, if it exists, readable as text and writable. A campaign that ran
/// for an hour then failed on the last write.
pub fn check_results_target(path: &Path) -> Result<()> {
    use anyhow::Context;
    if path.is_dir() {
        anyhow::bail!("--results {}: is a folder, not a file", path.display());
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--results {}: creating its folder", path.display()))?;
    }
    if path.exists() {
        std::fs::read_to_string(path)
            .with_context(|| format!("--results {}: reading it", path.display()))?;
        std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("--results {}: it cannot be written", path.display()))?;
    }
    Ok(())
}

/// The commands that write sections of a results file, each by the start of its
/// sections' heading. `sweep` and `claims` share the markers of a name (the
/// built-in campaign `seed000-uncertainty` is a claim campaign too).
const SECTION_WRITERS: [(&str, &str); 2] = [
    ("## Monte Carlo campaign", "rotorsim sweep"),
    ("## Claim campaign", "rotorsim claims"),
];

/// Refuse, before any run, a `--results` file whose section `name` another
/// command wrote (`writer`, one of [`SECTION_WRITERS`]): replacing it would lose
/// that command's figures.
pub fn check_section_writer(path: &Path, name: &str, writer: &str) -> Result<()> {
    let (begin, _) = markers(name);
    let Some(i) = std::fs::read_to_string(path).ok().and_then(|t| {
        let i = t.find(&begin)?;
        Some(
            t[i + begin.len()..]
                .trim_start()
                .lines()
                .next()
                .unwrap_or("")
                .to_string(),
        )
    }) else {
        return Ok(());
    };
    match SECTION_WRITERS.iter().find(|(head, _)| i.starts_with(head)) {
        Some((_, other)) if *other != writer => anyhow::bail!(
            "--results {}: its section `{name}` was written by `{other}`, and `{writer}` would \
             replace it; give another --results file",
            path.display()
        ),
        _ => Ok(()),
    }
}

/// Write (or replace) the generated section `name` of the results file: `body`
/// between its markers, where the markers stood, else appended. The rest of
/// the file is kept as it is.
pub fn replace_results_section(path: &Path, name: &str, body: &str) -> Result<()> {
    let (begin, end) = markers(name);
    let sec = format!("{begin}\n{}\n{end}\n", body.trim_end());
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let new = match (text.find(&begin), text.find(&end)) {
        (Some(i), Some(j)) if j > i => {
            let mut t = text[..i].to_string();
            t += sec.trim_end();
            t += &text[j + end.len()..];
            t
        }
        _ => {
            let mut t = text;
            if !t.is_empty() && !t.ends_with("\n\n") {
                t += if t.ends_with('\n') { "\n" } else { "\n\n" };
            }
            t + &sec
        }
    };
    crate::write_file(path, new)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_survive_regeneration() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("r.md");
        assert_eq!(results_section_of(&p), "");
        let sec = "<!-- sweep:a:begin -->\n## A\n| x |\n<!-- sweep:a:end -->";
        std::fs::write(&p, format!("# old\n\ntext\n\n{sec}\n")).unwrap();
        let kept = results_section_of(&p);
        assert_eq!(kept, format!("{sec}\n"));
        // what `compare --results` writes: a new document plus the kept sections
        std::fs::write(&p, format!("# new\n{kept}")).unwrap();
        assert_eq!(results_section_of(&p), kept);
    }
}
