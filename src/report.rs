//! Self-contained HTML reports with inline SVG plots (plotters).

use plotters::prelude::*;
use rotorsim_model::metrics::Metrics;
use rotorsim_model::scenario::Scenario;

use crate::decimate::Decimator;

/// Most points drawn per series; longer series are decimated evenly.
const MAX_POINTS: usize = 2500;

/// Buckets per plotted series of the `simulate` report (at most two points
/// each: a bucket's minimum and maximum).
pub const PLOT_BUCKETS: usize = 1000;

/// The (x, y) paths that the `simulate` report draws against each other.
pub const PLOT_PATHS: [(&str, &str); 2] = [("x", "y"), ("x_ref", "y_ref")];

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One line of a chart: label, x values, y values, dashed?
pub struct Series<'a> {
    pub label: String,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub dashed: bool,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Render one line chart to an SVG string.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 300)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let finite = |v: &&f64| v.is_finite();
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in series {
            for x in s.x.iter().filter(finite) {
                x0 = x0.min(*x);
                x1 = x1.max(*x);
            }
            for y in s.y.iter().filter(finite) {
                y0 = y0.min(*y);
                y1 = y1.max(*y);
            }
        }
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
            return format!("<p>{}: no finite data</p>", escape(title));
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let pad = ((y1 - y0) * 0.05).max(1e-9 * y1.abs().max(1.0));
        let (y0, y1) = (y0 - pad, y1 + pad);
        let chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1);
        let Ok(mut chart) = chart else {
            return format!("<p>{}: could not draw</p>", escape(title));
        };
        let _ = chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw();
        for (k, s) in series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let step = (s.x.len() / MAX_POINTS).max(1);
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(s.y)
                    .step_by(step)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(a, b)| (*a, *b))
                    .collect();
            let style = ShapeStyle::from(&color).stroke_width(if s.dashed { 1 } else { 2 });
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, style))
            } else {
                chart.draw_series(LineSeries::new(pts, style))
            };
            if let Ok(d) = drawn {
                d.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        let _ = chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw();
        let _ = root.present();
    }
    svg
}

/// A chart of the given columns against time; absent columns are skipped.
fn trace_chart(
    plots: &Decimator,
    title: &str,
    y_label: &str,
    cols: &[(&str, bool)],
) -> Option<String> {
    type Line = (String, (Vec<f64>, Vec<f64>), bool);
    let data: Vec<Line> = cols
        .iter()
        .filter_map(|(c, dashed)| plots.series(c).map(|v| (c.to_string(), v, *dashed)))
        .collect();
    if data.is_empty() {
        return None;
    }
    let series: Vec<Series> = data
        .iter()
        .map(|(l, (t, y), d)| Series {
            label: l.clone(),
            x: t,
            y,
            dashed: *d,
        })
        .collect();
    Some(line_chart(title, "t [s]", y_label, &series))
}

fn matching<'a>(plots: &'a Decimator, prefix: &str) -> Vec<&'a str> {
    plots
        .columns()
        .iter()
        .filter(|c| c.starts_with(prefix))
        .map(|c| c.as_str())
        .collect()
}

pub fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>body{{font-family:sans-serif;max-width:820px;margin:2em auto;color:#222}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}}th{{background:#f4f4f4}}svg{{display:block;margin:1em 0}}code{{background:#f4f4f4}}</style></head><body>\n<h1>{t}</h1>\n{body}\n</body></html>\n",
        t = escape(title)
    )
}

/// A unit of the variable tables (FMI notation, `N.m`, `m/s2`) as it is printed:
/// `N m`, `m/s²`.
pub fn display_unit(unit: &str) -> String {
    let mut out = String::new();
    let mut prev_letter = false;
    for c in unit.chars() {
        match c {
            '.' => out.push(' '),
            '2' if prev_letter => out.push('²'),
            '3' if prev_letter => out.push('³'),
            c => out.push(c),
        }
        prev_letter = c.is_ascii_alphabetic();
    }
    out
}

/// Units of a control signal's metrics: (the signal, its effort ∫u² dt, its
/// chattering, total variation per second), from the control variable table.
pub fn control_units(signal: &str) -> (String, String, String) {
    let u = rotorsim_model::stepper::CONTROL_VARS
        .iter()
        .find(|v| v.name == signal)
        .map(|v| display_unit(v.unit))
        .unwrap_or_else(|| "1".into());
    let squared = if u.contains(' ') {
        format!("({u})² s")
    } else {
        format!("{u}² s")
    };
    (u.clone(), squared, format!("{u}/s"))
}

pub fn metrics_table(m: &Metrics) -> String {
    let opt = |o: Option<f64>| o.map(|v| format!("{v:.2}")).unwrap_or_else(|| "–".into());
    let mut h = format!(
        "<p>Window [{:.1}, {:.1}] s: position RMSE <b>{:.4} m</b> (max {:.4} m); mixer saturated {:.2} % of the window.</p>\n<table><tr><th>axis</th><th>RMSE</th><th>MVTE</th><th>max |e|</th><th>settling [s]</th><th>overshoot [%]</th></tr>\n",
        m.window_start, m.window_end, m.position_rmse, m.position_max, 100.0 * m.saturation_fraction
    );
    for a in &m.axes {
        h += &format!(
            "<tr><td>{} [{}]</td><td>{:.3e}</td><td>{:.3e}</td><td>{:.3e}</td><td>{}</td><td>{}</td></tr>\n",
            a.axis,
            a.unit,
            a.rmse,
            a.mvte,
            a.max_abs,
            opt(a.settling_time),
            opt(a.overshoot_pct)
        );
    }
    h += "</table>\n<table><tr><th>input</th><th>effort ∫u² dt</th><th>chattering (total variation per s)</th></tr>\n";
    for c in &m.controls {
        let (u, effort, chat) = control_units(&c.signal);
        h += &format!(
            "<tr><td>{} [{u}]</td><td>{:.4e} {effort}</td><td>{:.4e} {chat}</td></tr>\n",
            c.signal, c.effort, c.chattering
        );
    }
    h + "</table>\n"
}

/// The `simulate` report, in the spirit of seed 000 Fig. 5, drawn from the
/// run's decimated series (`steps` control steps ran).
pub fn simulation_report(
    s: &Scenario,
    steps: u64,
    tr: &Decimator,
    m: Option<&Metrics>,
    status: &str,
) -> String {
    let mut body = format!(
        "<p>Scenario <code>{}</code>: {}<br>Controller <code>{}</code>. Status: <b>{}</b>. {} control steps at {} s, RK4 sub-step ≤ {} s.</p>\n",
        escape(&s.name),
        escape(&s.description),
        escape(&s.controller.name),
        escape(status),
        steps,
        s.sim.control_dt,
        s.sim.integration_dt
    );
    if let Some(m) = m {
        body += &metrics_table(m);
    }
    let mut charts: Vec<(String, Option<String>)> = Vec::new();
    for (ax, unit) in [
        ("x", "m"),
        ("y", "m"),
        ("z", "m"),
        ("phi", "rad"),
        ("theta", "rad"),
        ("psi", "rad"),
    ] {
        let r = format!("{ax}_ref");
        charts.push((
            format!("{ax} and its reference"),
            trace_chart(
                tr,
                &format!("{ax} vs {r}"),
                unit,
                &[(ax, false), (&r, true)],
            ),
        ));
    }
    if let (Some((x, y)), Some((xr, yr))) = (tr.path("x", "y"), tr.path("x_ref", "y_ref")) {
        let series = [
            Series {
                label: "path".into(),
                x: &x,
                y: &y,
                dashed: false,
            },
            Series {
                label: "reference".into(),
                x: &xr,
                y: &yr,
                dashed: true,
            },
        ];
        charts.push((
            "Horizontal path".into(),
            Some(line_chart("y vs x (top view)", "x [m]", "y [m]", &series)),
        ));
    }
    charts.push((
        "Total thrust".into(),
        trace_chart(
            tr,
            "U1 applied and requested",
            "N",
            &[("U1", false), ("U1_req", true)],
        ),
    ));
    charts.push((
        "Torques".into(),
        trace_chart(
            tr,
            "U2, U3, U4 applied",
            "N m",
            &[("U2", false), ("U3", false), ("U4", false)],
        ),
    ));
    charts.push((
        "Rotor speeds".into(),
        trace_chart(
            tr,
            "rotor speed commands",
            "rad/s",
            &[
                ("omega1", false),
                ("omega2", false),
                ("omega3", false),
                ("omega4", false),
            ],
        ),
    ));
    for (title, prefix, unit) in [
        ("Corrective terms", "u_cor_", "N, N m"),
        ("Equivalent control (NN)", "u_eq_", "N, N m"),
        ("Corrective gains k̂", "corrective_gain_", "N, N m"),
        ("Sliding surfaces", "sliding_surface_", "m/s, rad/s"),
        ("Surface slopes", "slope_lambda", "1, 1/s"),
        ("NN weight norms", "norm_", "1"),
    ] {
        let cols: Vec<(&str, bool)> = matching(tr, prefix)
            .into_iter()
            .map(|c| (c, false))
            .collect();
        if !cols.is_empty() {
            charts.push((title.into(), trace_chart(tr, title, unit, &cols)));
        }
    }
    charts.push((
        "Disturbances".into(),
        trace_chart(
            tr,
            "disturbance accelerations",
            "m/s², rad/s²",
            &[("d_x", false), ("d_z", false), ("d_phi", false)],
        ),
    ));
    for (title, svg) in charts {
        if let Some(svg) = svg {
            body += &format!("<h2>{}</h2>\n{svg}\n", escape(&title));
        }
    }
    body += &format!("<p>Reading the report: solid lines are the vehicle, dashed lines the references. The metrics window excludes the take-off transient. Signals are logged at the start of each control period (ZOH). Each plot shows {} logged rows reduced to at most {} buckets per line, keeping each bucket's minimum and maximum, so spikes stay visible; trace.csv has every row.</p>\n", tr.rows(), PLOT_BUCKETS);
    page(
        &format!("rotorsim — {} with {}", s.name, s.controller.name),
        &body,
    )
}
