//! The self-contained HTML report of `rotorsim identify` (inline SVG figures).

use crate::chart::{escape as esc, page, render, Chart, Series, Style, REFERENCE};
use rotorsim_model::ident::signals::SnrReference;
use rotorsim_model::ident::siso::{status_text, NarxReport, SisoReport};
use rotorsim_model::ident::trms_paths::IdentSummary;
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
pub(super) fn gain_warning(db: Option<f64>) -> Option<String> {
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

pub(super) fn html_report(s: &IdentSummary, reports: &[SisoReport]) -> String {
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
