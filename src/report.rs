//! The `simulate` report: one self-contained HTML page of inline SVG charts
//! (drawn by [`crate::chart`]).

use rotorsim_model::compare::{self, Focus};
use rotorsim_model::metrics::Metrics;
use rotorsim_model::scenario::Scenario;
use rotorsim_model::VarSpec;

use crate::chart::{escape, line_chart, page, render, Chart, Series};
use crate::decimate::Decimator;

/// Buckets per plotted series of the `simulate` report (at most two points
/// each: a bucket's minimum and maximum).
pub const PLOT_BUCKETS: usize = 1000;

/// The (x, y) paths that the `simulate` report draws against each other.
pub const PLOT_PATHS: [(&str, &str); 2] = [("x", "y"), ("x_ref", "y_ref")];

/// A decimated series: (t, values).
type Points = (Vec<f64>, Vec<f64>);

use rotorsim_model::metrics::AXES;

/// The tracking errors e = reference − state that the report plots, as
/// (name, reference, state) for the decimator.
pub const ERRORS: [(&str, &str, &str); 6] = [
    ("e_x", "x_ref", "x"),
    ("e_y", "y_ref", "y"),
    ("e_z", "z_ref", "z"),
    ("e_phi", "phi_ref", "phi"),
    ("e_theta", "theta_ref", "theta"),
    ("e_psi", "psi_ref", "psi"),
];

/// A chart of the given columns against time, in one unit; absent columns are
/// skipped. Reference columns (`*_ref`, `*_req`) are drawn dashed in black.
fn trace_chart(plots: &Decimator, title: &str, unit: &str, cols: &[&str]) -> Option<String> {
    trace_chart_as(plots, title, &axis_label(unit), cols)
}

/// [`trace_chart`] with the y axis labelled `y_label`.
fn trace_chart_as(plots: &Decimator, title: &str, y_label: &str, cols: &[&str]) -> Option<String> {
    let data: Vec<(String, Points)> = cols
        .iter()
        .filter_map(|c| plots.series(c).map(|v| (c.to_string(), v)))
        .collect();
    if data.is_empty() {
        return None;
    }
    let series: Vec<Series> = data
        .iter()
        .map(|(l, (t, y))| {
            if l.ends_with("_ref") || l.ends_with("_req") {
                Series::reference(format!("{l} (dashed)"), t, y)
            } else {
                Series::solid(l.clone(), t, y)
            }
        })
        .collect();
    Some(line_chart(title, "t [s]", y_label, &series))
}

/// "[m/s²]" for a y axis.
fn axis_label(unit: &str) -> String {
    format!("[{}]", display_unit(unit))
}

/// A controller's signals grouped into charts of one family and one unit each:
/// `u_cor_x, u_cor_y, u_cor_z` [N] and `u_cor_phi, …` [N m] are two charts. The
/// family is the name without its axis or subsystem suffix; signals alone in their
/// family share a chart with the others of their unit. Names, units and titles come
/// from the controller's variable table.
pub fn signal_groups(vars: &[VarSpec]) -> Vec<(String, &'static str, Vec<&'static str>)> {
    const SUFFIXES: [&str; 8] = ["_x", "_y", "_z", "_phi", "_theta", "_psi", "_trans", "_rot"];
    let family = |n: &str| -> String {
        SUFFIXES
            .iter()
            .find_map(|s| n.strip_suffix(s))
            .unwrap_or(n)
            .to_string()
    };
    let mut groups: Vec<(String, &'static str, Vec<&'static str>, &'static str)> = Vec::new();
    for v in vars {
        let f = family(v.name);
        match groups.iter_mut().find(|g| g.0 == f && g.1 == v.unit) {
            Some(g) => g.2.push(v.name),
            None => groups.push((f, v.unit, vec![v.name], v.description)),
        }
    }
    let mut out: Vec<(String, &'static str, Vec<&'static str>)> = Vec::new();
    let mut singles: Vec<(&'static str, Vec<&'static str>)> = Vec::new();
    for (f, unit, names, desc) in groups {
        if names.len() == 1 && f == names[0] {
            match singles.iter_mut().find(|s| s.0 == unit) {
                Some(s) => s.1.push(names[0]),
                None => singles.push((unit, names)),
            }
        } else {
            // "Scheduled slope lambda2 = c/(eps + |e|), x (seed 000 eq. 26)" -> the part
            // before the source and before the axis
            let mut what = desc.split(" (seed").next().unwrap_or(desc);
            if let Some(i) = what.rfind(", ") {
                what = &what[..i];
            }
            out.push((
                format!("{} ({f}_*) [{}]", what.trim(), display_unit(unit)),
                unit,
                names,
            ));
        }
    }
    for (unit, names) in singles {
        let title = format!("{} [{}]", names.join(", "), display_unit(unit));
        out.push((title, unit, names));
    }
    out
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

pub fn metrics_table(m: &Metrics, focus: Focus) -> String {
    let opt = |o: Option<f64>| o.map(|v| format!("{v:.2}")).unwrap_or_else(|| "–".into());
    let head = compare::headline(m, focus);
    let mut h = format!(
        "<p>Window [{:.1}, {:.1}] s: {} <b>{:.4} {}</b>{}; mixer saturated {:.2} % of the window.</p>\n<table><tr><th>axis</th><th>RMSE</th><th>MVTE</th><th>max |e|</th><th>settling [s]</th><th>overshoot [%]</th></tr>\n",
        m.window_start,
        m.window_end,
        head.what,
        head.value,
        head.unit,
        escape(&head.rest),
        100.0 * m.saturation_fraction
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
/// run's decimated series (`steps` control steps ran). `signals` is the controller's
/// signal table; `warnings` the run's health warnings.
pub fn simulation_report(
    s: &Scenario,
    steps: u64,
    tr: &Decimator,
    m: Option<&Metrics>,
    status: &str,
    signals: &[VarSpec],
    warnings: &[String],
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
    if !warnings.is_empty() {
        body += "<h2>Run health</h2>\n<ul class=\"warnings\">\n";
        for w in warnings {
            body += &format!("<li>&#9888; {}</li>\n", escape(w));
        }
        body += "</ul>\n";
    }
    if let Some(m) = m {
        body += &metrics_table(m, compare::focus(s));
    }
    body += "<p>Solid lines are the vehicle, dashed black lines the references (the legend draws them the same way). Each chart has one unit.</p>\n";
    let mut charts: Vec<(String, Option<String>)> = Vec::new();
    for (ax, r, unit) in AXES {
        charts.push((
            format!("{ax} and its reference"),
            trace_chart_as(
                tr,
                &format!("{ax} and {r}"),
                &format!("{ax} [{unit}]"),
                &[ax, r],
            ),
        ));
        if ax == "z" || ax == "psi" {
            // the tracking errors, on their own scale: a 1 cm error is invisible
            // next to a 1 m signal
            let (names, unit, what) = if ax == "z" {
                (&ERRORS[0..3], "m", "position")
            } else {
                (&ERRORS[3..6], "rad", "attitude")
            };
            let data: Vec<(&str, Points)> = names
                .iter()
                .filter_map(|(n, _, _)| tr.diff(n).map(|v| (*n, v)))
                .collect();
            let series: Vec<Series> = data
                .iter()
                .map(|(n, (t, e))| Series::solid(*n, t, e))
                .collect();
            if !series.is_empty() {
                charts.push((
                    format!("Tracking errors, {what} (e = reference − vehicle)"),
                    Some(line_chart(
                        &format!("{what} tracking errors"),
                        "t [s]",
                        &format!("e [{unit}]"),
                        &series,
                    )),
                ));
            }
        }
    }
    if let (Some((x, y)), Some((xr, yr))) = (tr.path("x", "y"), tr.path("x_ref", "y_ref")) {
        let series = [
            Series::solid("path", &x, &y),
            Series::reference("reference (dashed)", &xr, &yr),
        ];
        charts.push((
            "Horizontal path (top view, equal scale)".into(),
            Some(render(
                &Chart::new("y against x (top view)", "x [m]", "y [m]", &series)
                    .equal_aspect((760, 640)),
            )),
        ));
    }
    charts.push((
        "Total thrust".into(),
        trace_chart(tr, "U1 applied and requested", "N", &["U1", "U1_req"]),
    ));
    charts.push((
        "Torques".into(),
        trace_chart(tr, "U2, U3, U4 applied", "N.m", &["U2", "U3", "U4"]),
    ));
    charts.push((
        "Rotor speeds".into(),
        trace_chart(
            tr,
            "rotor speed commands",
            "rad/s",
            &["omega1", "omega2", "omega3", "omega4"],
        ),
    ));
    for (title, unit, names) in signal_groups(signals) {
        charts.push((title.clone(), trace_chart(tr, &title, unit, &names)));
    }
    charts.push((
        "Disturbances, translation".into(),
        trace_chart(
            tr,
            "disturbance accelerations",
            "m/s2",
            &["d_x", "d_y", "d_z"],
        ),
    ));
    charts.push((
        "Disturbances, rotation".into(),
        trace_chart(
            tr,
            "disturbance angular accelerations",
            "rad/s2",
            &["d_phi", "d_theta", "d_psi"],
        ),
    ));
    for (title, svg) in charts {
        if let Some(svg) = svg {
            body += &format!("<h2>{}</h2>\n{svg}\n", escape(&title));
        }
    }
    body += &format!("<p>Reading the report: the metrics window excludes the take-off transient. Signals are logged at the start of each control period (ZOH). Each plot shows {} logged rows reduced to at most {} buckets per line, keeping each bucket's minimum and maximum, so spikes stay visible; trace.csv has every row.</p>\n", tr.rows(), PLOT_BUCKETS);
    page(
        &format!("rotorsim — {} with {}", s.name, s.controller.name),
        &body,
    )
}
