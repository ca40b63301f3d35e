//! The campaign's `report.html`: the table of every controller, an ECDF of the
//! judged RMSE, a scatter of it against each varied quantity and the worst
//! samples with their replay commands. The figures come from `report`.

use std::fmt::Write as _;

use plotters::prelude::*;

use super::report::{
    cols, failures, infeasible_text, invalid_text, judged, num, pass_rule, ringing_texts, Summary,
};
use super::runner::Rows;
use super::Loaded;
use crate::chart::{line_chart, page, Series};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A small scatter: completed runs in blue, failed ones as red crosses on top.
fn scatter(
    title: &str,
    x_label: &str,
    y_label: &str,
    ok: &[(f64, f64)],
    failed: &[f64],
    cats: &[String],
) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (380, 230)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let xs = ok.iter().map(|p| p.0).chain(failed.iter().copied());
        let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        if !(x0.is_finite() && x1.is_finite()) {
            return String::new();
        }
        if x1 <= x0 {
            x0 -= 0.5;
            x1 += 0.5;
        }
        let pad = 0.03 * (x1 - x0);
        let (mut y0, mut y1) = ok
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        if !(y0.is_finite() && y1.is_finite()) {
            y0 = -3.0;
            y1 = 0.0;
        }
        if y1 - y0 < 0.2 {
            y0 -= 0.1;
            y1 += 0.1;
        }
        let fail_y = y1 + 0.1 * (y1 - y0);
        let chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 13))
            .margin(6)
            .x_label_area_size(28)
            .y_label_area_size(44)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), y0..(fail_y + 0.05 * (y1 - y0)));
        let Ok(mut chart) = chart else {
            return String::new();
        };
        let cat_fmt = |v: &f64| {
            let i = v.round();
            if cats.is_empty() {
                format!("{v:.3}")
            } else if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
                cats[i as usize].clone()
            } else {
                String::new()
            }
        };
        let _ = chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&cat_fmt)
            .x_labels(if cats.is_empty() {
                5
            } else {
                cats.len() * 2 + 1
            })
            .y_labels(5)
            .light_line_style(RGBColor(240, 240, 240))
            .label_style(("sans-serif", 10))
            .draw();
        let _ = chart.draw_series(
            ok.iter()
                .map(|&(x, y)| Circle::new((x, y), 2, RGBColor(31, 119, 180).filled())),
        );
        let _ = chart.draw_series(
            failed
                .iter()
                .map(|&x| Cross::new((x, fail_y), 3, RGBColor(214, 39, 40))),
        );
    }
    svg
}

pub fn html(l: &Loaded, rows: &Rows, s: &Summary) -> String {
    let c = cols(rows, l.sampler.focus());
    let mut b = String::new();
    let _ = writeln!(
        b,
        "<p>{}</p><p>Base <code>{}</code>, {} samples, seed {}, controllers: {}. {}</p>",
        esc(&s.description),
        esc(&s.base),
        s.samples,
        s.seed,
        esc(&l.campaign.controllers.join(", ")),
        esc(&pass_rule(s)),
    );
    let j = judged(s);
    let _ = writeln!(
        b,
        "<h2>Success and error per controller</h2>\n<table><tr><th>controller</th><th>runs</th><th>success</th><th>Wilson 95 %</th><th>failures</th><th>RMSE p50 [{}]</th><th>p90</th><th>p99</th><th>max</th><th>infeasible samples</th></tr>",
        j.unit
    );
    for cs in &s.controllers {
        let q = cs.rmse();
        let _ = writeln!(
            b,
            "<tr><td style=\"text-align:left\">{}</td><td>{}</td><td>{:.1} %</td><td>{:.1}–{:.1} %</td><td style=\"text-align:left\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&cs.controller),
            cs.runs,
            100.0 * cs.success_rate,
            100.0 * cs.wilson95[0],
            100.0 * cs.wilson95[1],
            esc(&failures(cs)),
            j.fmt(q.map(|q| q.p50)),
            j.fmt(q.map(|q| q.p90)),
            j.fmt(q.map(|q| q.p99)),
            j.fmt(q.map(|q| q.max)),
            infeasible_text(cs),
        );
    }
    b += "</table>\n<p>Runs, success and RMSE are over the feasible samples; RMSE quantiles over the completed runs (status ok) among them. An infeasible sample would need more roll or pitch than the tilt limit even with exact tracking (docs/sweep.md); it is counted apart.</p>\n";
    if let Some(t) = invalid_text(s) {
        let _ = writeln!(b, "<p><b>{}</b></p>", esc(&t));
    }
    for t in ringing_texts(s) {
        let _ = writeln!(b, "<p><b>{}</b></p>", esc(&t));
    }
    // ECDF of the RMSE, as a share of all runs: a controller that fails never reaches 1
    let mut ecdf: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    for cs in &s.controllers {
        let mut v: Vec<f64> = rows
            .records
            .iter()
            .filter(|r| r[c.controller] == cs.controller && r[c.status] == "ok")
            .filter_map(|r| c.rmse(r))
            .filter(|v| *v > 0.0)
            .map(f64::log10)
            .collect();
        v.sort_by(f64::total_cmp);
        let n = cs.runs.max(1) as f64;
        let y: Vec<f64> = (1..=v.len()).map(|i| i as f64 / n).collect();
        ecdf.push((cs.controller.clone(), v, y));
    }
    let series: Vec<Series> = ecdf
        .iter()
        .map(|(name, x, y)| Series::solid(name.clone(), x, y))
        .collect();
    let _ = writeln!(b, "<h2>ECDF of the {} RMSE</h2>", j.what);
    b += &line_chart(
        "share of all runs with RMSE below x (completed runs only)",
        &format!("log10 {} RMSE [{}]", j.what, j.si),
        "share of runs",
        &series,
    );
    let varied = l.sampler.columns();
    for cs in &s.controllers {
        let _ = writeln!(b, "<h2>{}</h2>", esc(&cs.controller));
        let what = if j.what == "position" {
            "Position"
        } else {
            "Attitude"
        };
        let y_label = format!("log10 RMSE [{}]", j.si);
        let _ = writeln!(
            b,
            "<p>{what} RMSE against each varied quantity; red crosses are runs that did not complete.</p>\n<div style=\"display:flex;flex-wrap:wrap\">"
        );
        let mine: Vec<&Vec<String>> = rows
            .records
            .iter()
            .filter(|r| r[c.controller] == cs.controller)
            .collect();
        for name in &varied {
            let Some(j) = rows.col(name) else { continue };
            // categorical columns (reference.family, string choices) get an index
            let mut cats: Vec<String> = Vec::new();
            if mine.iter().any(|r| num(&r[j]).is_none()) {
                cats = mine.iter().map(|r| r[j].clone()).collect();
                cats.sort();
                cats.dedup();
            }
            let x_of = |r: &Vec<String>| {
                if cats.is_empty() {
                    num(&r[j])
                } else {
                    cats.iter().position(|v| *v == r[j]).map(|i| i as f64)
                }
            };
            let mut ok = Vec::new();
            let mut failed = Vec::new();
            for r in &mine {
                let Some(x) = x_of(r) else { continue };
                match (r[c.status] == "ok", c.rmse(r)) {
                    (true, Some(e)) if e > 0.0 => ok.push((x, e.log10())),
                    _ => failed.push(x),
                }
            }
            b += &scatter(name, name, &y_label, &ok, &failed, &cats);
        }
        let _ = writeln!(
            b,
            "</div>\n<h3>Worst samples</h3>\n<table><tr><th>sample</th><th>status</th><th>RMSE [{}]</th><th style=\"text-align:left\">replay</th></tr>",
            j.unit
        );
        for w in &cs.worst {
            let _ = writeln!(
                b,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td style=\"text-align:left\"><code>{}</code></td></tr>",
                w.sample,
                esc(&w.status),
                j.fmt(w.rmse()),
                esc(&w.replay)
            );
        }
        b += "</table>\n";
    }
    page(&format!("rotorsim sweep: {}", s.campaign), &b)
}
