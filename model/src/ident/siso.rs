//! Identification of one SISO path from an estimation record and a separate validation
//! record: ARX (order by information criterion) and NN-NARX (seed's linear neuron and a
//! tanh hidden layer), with every result of seed 003 ch. 4–5 (transfer functions,
//! poles/zeros, step and frequency response, residual autocorrelation, training
//! performance) and the free-run validation fit (docs/model.md#identification).

use super::arx::{arx_order_search, ArxModel, OrderCandidate, OrderSearch};
use super::narx::{
    train_narx, EnsembleRule, NarxConfig, NarxNet, NarxScore, NarxStructure, TrainPhase, TrainPoint,
};
use super::spectrum::{scale_by, welch_frf, SpectralEstimate};
use super::tf::{BodePoint, ContinuousTf, Cplx, DiscreteTf};
use super::validate::{
    detrend, diverged, fit_percent, fit_percent_detrended, residual_autocorr, Detrend, ModelStatus,
    ResidualAutocorr,
};
use super::IdentError;
use serde::{Deserialize, Serialize};

/// One SISO data set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SisoData {
    pub name: String,
    pub input_name: String,
    pub output_name: String,
    pub ts: f64,
    /// The estimation and validation records, as measured.
    #[serde(flatten)]
    pub records: SisoRecords,
    pub detrend_u: Detrend,
    pub detrend_y: Detrend,
    /// Response of the true system (deviation from its operating point) to a step of
    /// `step_amplitude` on the input, when known.
    pub true_step: Option<Vec<f64>>,
    /// Step amplitude used for the step-response test (input units).
    pub step_amplitude: f64,
    /// Named choice for integrating outputs (the TRMS yaw has no spring, docs/model.md#trms yaw
    /// equation): the models are fitted to the increments Δy(k) = y(k) − y(k−1) and
    /// their outputs summed, i.e. the model contains a fixed integrator 1/(1 − z⁻¹);
    /// the ARX increment model gets a constant term (the steady drift at the operating
    /// point), and fits are computed on the fluctuating part
    /// ([`fit_percent_detrended`]).
    #[serde(default)]
    pub integrating: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SisoConfig {
    pub order_search: OrderSearch,
    /// The seed's network (single linear neuron, lags 2/2); `None` to skip.
    pub narx_linear: Option<NarxConfig>,
    /// The tanh hidden-layer network.
    pub narx_tanh: NarxConfig,
    /// Named choice: the tanh NARX takes its lags (ny, nu, nk) = (na, nb, nk) from the
    /// ARX order selected by the information criterion, instead of
    /// `narx_tanh.structure`.
    pub narx_lags_from_arx: bool,
    pub step_len: usize,
    pub bode_points: usize,
    pub resid_lags: usize,
}

impl Default for SisoConfig {
    fn default() -> Self {
        Self {
            order_search: OrderSearch::default(),
            narx_linear: Some(NarxConfig::seed_linear_neuron()),
            narx_tanh: NarxConfig::default(),
            narx_lags_from_arx: true,
            step_len: 200,
            bode_points: 200,
            resid_lags: 25,
        }
    }
}

/// The input and output of the estimation and the validation record: as measured
/// ([`SisoData::records`]) or as identified, after detrending
/// ([`SisoReport::signals`], for plots).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SisoRecords {
    pub u_est: Vec<f64>,
    /// Measured (possibly noisy) output.
    pub y_est: Vec<f64>,
    /// Noise-free output, when known (simulation).
    pub y_est_true: Option<Vec<f64>>,
    pub u_val: Vec<f64>,
    pub y_val: Vec<f64>,
    pub y_val_true: Option<Vec<f64>>,
}

impl SisoRecords {
    /// The records with the input's and the output's trend removed; a noise-free
    /// output loses the trend of the measured one.
    pub fn detrended(&self, detrend_u: Detrend, detrend_y: Detrend) -> SisoRecords {
        let (u_est, _) = detrend(&self.u_est, detrend_u);
        let (y_est, tr_est) = detrend(&self.y_est, detrend_y);
        let (u_val, _) = detrend(&self.u_val, detrend_u);
        let (y_val, tr_val) = detrend(&self.y_val, detrend_y);
        let sub = |y: &Option<Vec<f64>>, tr: &[f64]| {
            y.as_ref()
                .map(|y| y.iter().zip(tr).map(|(a, b)| a - b).collect::<Vec<_>>())
        };
        SisoRecords {
            y_est_true: sub(&self.y_est_true, &tr_est),
            y_val_true: sub(&self.y_val_true, &tr_val),
            u_est,
            y_est,
            u_val,
            y_val,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArxReport {
    pub model: ArxModel,
    pub criterion: String,
    /// The five best candidates of the order search.
    pub best_candidates: Vec<OrderCandidate>,
    pub discrete: DiscreteTf,
    pub continuous_tustin: ContinuousTf,
    pub poles: Vec<Cplx>,
    pub zeros: Vec<Cplx>,
    /// Exact ZOH images s = ln(z)/Ts of the discrete poles.
    pub zoh_poles: Vec<Cplx>,
    pub dc_gain: f64,
    /// Response to a step of `step_amplitude`.
    pub step: Vec<f64>,
    pub bode: Vec<BodePoint>,
    pub resid: ResidualAutocorr,
    /// Free-run simulation on the validation record.
    pub y_sim_val: Vec<f64>,
    pub fit_val_pct: f64,
    /// One-step-ahead prediction fit on the validation record (for reference only).
    pub fit_val_one_step_pct: f64,
    /// Free-run fit on the estimation record.
    pub fit_est_pct: f64,
    /// Largest pole modulus of the identified model (for an integrating path, of the
    /// increment model: the fixed integrator is not counted). ≥ 1 = unstable.
    pub max_pole_modulus: f64,
    pub status: ModelStatus,
    /// How far the model's gain above the excitation band rises over its largest gain
    /// within the band [dB] (the data do not constrain it there; > 20 dB and a step
    /// response, which has every frequency, is dominated by it). `None` without a band
    /// below the Nyquist frequency.
    pub gain_above_band_db: Option<f64>,
}

/// Above this rise of the gain above the excitation band [dB], a model's response to
/// inputs outside the band (a step) is flagged as untrustworthy.
pub const GAIN_ABOVE_BAND_WARN_DB: f64 = 20.0;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxReport {
    pub method: String,
    pub structure: NarxStructure,
    pub hidden: usize,
    pub n_params: usize,
    pub chosen_phase: TrainPhase,
    pub curve: Vec<TrainPoint>,
    pub best_epoch_series_parallel: usize,
    pub best_epoch_parallel: Option<usize>,
    /// Free-run simulation on the estimation record (the seed's "system vs NN output").
    pub y_sim_est: Vec<f64>,
    pub y_sim_val: Vec<f64>,
    pub fit_val_pct: f64,
    pub fit_val_one_step_pct: f64,
    pub fit_est_pct: f64,
    /// Response to a step of `step_amplitude` (free run with the step minus free run
    /// with zero input, both from rest).
    pub step: Vec<f64>,
    /// Every trained candidate of the hidden-size / initialisation selection, in
    /// training order, with its early-stopping measure (held-out tail of the estimation
    /// record, never the validation record).
    #[serde(default)]
    pub selection: Vec<NarxSelectionEntry>,
    /// Set if the reported model is an ensemble (`NarxConfig::ensemble`): then the
    /// fits, free runs and step response above are the ensemble's, `hidden`,
    /// `chosen_phase`, the curve and the best epochs are those of the single kept
    /// network, `n_params` is the members' total, and `single` has the single kept
    /// network's fits for comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<NarxEnsembleReport>,
    /// `Unstable` when a network of the reported model does not come to rest under a
    /// constant input (the settling test), `Diverged` when a free run left the data.
    pub status: ModelStatus,
}

/// The ensemble behind a NARX report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxEnsembleReport {
    pub rule: EnsembleRule,
    /// Which networks and how they are combined, in words.
    pub description: String,
    /// Members, lowest early-stopping measure first.
    pub members: Vec<NarxMember>,
    /// The single network of the one-SE selection, for comparison.
    pub single: NarxSingleFit,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxMember {
    pub hidden: usize,
    pub restart: usize,
    pub chosen_phase: TrainPhase,
    pub val_mse: f64,
}

/// Fits of the single kept network when the reported model is an ensemble.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxSingleFit {
    pub hidden: usize,
    pub chosen_phase: TrainPhase,
    pub n_params: usize,
    pub fit_val_pct: f64,
    pub fit_val_one_step_pct: f64,
    pub fit_est_pct: f64,
    pub y_sim_val: Vec<f64>,
}

/// One candidate of the NARX selection (see [`super::narx::NarxConfig::hidden_candidates`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxSelectionEntry {
    #[serde(flatten)]
    pub score: NarxScore,
    /// This candidate is the kept network.
    pub kept: bool,
    /// This candidate is a member of the ensemble (if the model is one).
    #[serde(default)]
    pub ensemble_member: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SisoReport {
    pub name: String,
    pub input_name: String,
    pub output_name: String,
    pub ts: f64,
    pub n_est: usize,
    pub n_val: usize,
    pub detrend_u: Detrend,
    pub detrend_y: Detrend,
    pub integrating: bool,
    pub step_amplitude: f64,
    pub signals: SisoRecords,
    pub true_step: Option<Vec<f64>>,
    pub arx: ArxReport,
    pub narx: Vec<NarxReport>,
    /// The data's own frequency response (Welch, estimation record), and the
    /// excitation band within which a Bode diagram can be checked.
    pub spectral: SpectralEstimate,
    /// Method with the highest validation fit among the models with status `Ok`
    /// ("none" if there is none).
    pub best_method: String,
    /// Whether the tanh NARX has a higher validation fit than ARX; a model that is not
    /// `Ok` (unstable or diverged) never wins.
    pub narx_beats_arx: bool,
    pub verdict: String,
}

/// How a model's status reads in a verdict.
pub fn status_text(status: ModelStatus, max_pole_modulus: Option<f64>) -> String {
    match (status, max_pole_modulus) {
        (ModelStatus::Ok, _) => "ok".into(),
        (ModelStatus::Unstable, Some(m)) => format!("unstable (a pole at |z| = {m:.4})"),
        (ModelStatus::Unstable, None) => {
            "unstable (does not come to rest under a constant input)".into()
        }
        (ModelStatus::Diverged, _) => "diverged (its free run leaves the data)".into(),
    }
}

fn cplx(v: Vec<nalgebra::Complex<f64>>) -> Vec<Cplx> {
    v.into_iter().map(Cplx::from).collect()
}

fn check_finite(name: &str, col: &str, x: &[f64]) -> Result<(), IdentError> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::new(format!(
            "{name}: {col} sample {i} is not a finite number"
        )));
    }
    Ok(())
}

/// Identify one SISO path.
pub fn identify_siso(data: &SisoData, cfg: &SisoConfig) -> Result<SisoReport, IdentError> {
    let nm = &data.name;
    let raw = &data.records;
    if raw.u_est.len() != raw.y_est.len() || raw.u_val.len() != raw.y_val.len() {
        return Err(IdentError::new(format!(
            "{nm}: input and output records have different lengths"
        )));
    }
    if !(data.ts > 0.0 && data.ts.is_finite()) {
        return Err(IdentError::new(format!("{nm}: sampling time must be > 0")));
    }
    for (c, x) in [
        ("estimation input", &raw.u_est),
        ("estimation output", &raw.y_est),
        ("validation input", &raw.u_val),
        ("validation output", &raw.y_val),
    ] {
        check_finite(nm, c, x)?;
    }
    let signals = raw.detrended(data.detrend_u, data.detrend_y);
    let SisoRecords {
        u_est,
        y_est,
        u_val,
        y_val,
        ..
    } = &signals;
    let ts = data.ts;
    let a_step = data.step_amplitude;

    // Working signals: the outputs themselves, or their increments for an
    // integrating path (see `SisoData::integrating`).
    let integ = data.integrating;
    let work = |u: &[f64], y: &[f64]| -> (Vec<f64>, Vec<f64>) {
        if integ {
            (u[1..].to_vec(), y.windows(2).map(|w| w[1] - w[0]).collect())
        } else {
            (u.to_vec(), y.to_vec())
        }
    };
    // Back from working-signal simulation to the output: ŷ(0) = y(0), ŷ(k) = ŷ(k−1) + Δŷ.
    let to_output = |w: &[f64], y0: f64| -> Vec<f64> {
        if integ {
            let mut out = Vec::with_capacity(w.len() + 1);
            out.push(y0);
            let mut acc = y0;
            for v in w {
                acc += v;
                out.push(acc);
            }
            out
        } else {
            w.to_vec()
        }
    };
    if u_est.len() < 3 || u_val.len() < 3 {
        return Err(IdentError::new(format!("{nm}: records are too short")));
    }
    let (wu_est, wy_est) = work(u_est, y_est);
    let (wu_val, wy_val) = work(u_val, y_val);
    // One-step prediction of the output from a working-signal prediction.
    let one_step = |wp: &[f64], y: &[f64]| -> Vec<f64> {
        if integ {
            let mut out = vec![y[0]];
            out.extend(wp.iter().enumerate().map(|(k, d)| y[k] + d));
            out
        } else {
            wp.to_vec()
        }
    };

    // --- ARX (seed 003 ch. 4) ---
    let fit = |y: &[f64], yh: &[f64]| {
        if integ {
            fit_percent_detrended(y, yh)
        } else {
            fit_percent(y, yh)
        }
    };
    let mut search = cfg.order_search.clone();
    search.offset = search.offset || integ;
    let (arx, table) = arx_order_search(&wu_est, &wy_est, ts, &search)?;
    let mut best = table.clone();
    best.sort_by(|a, b| {
        a.criterion
            .partial_cmp(&b.criterion)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    best.truncate(5);
    let mut dtf = arx.to_tf();
    if integ {
        // H(z) = H_Δ(z) · z/(z − 1).
        dtf.num = super::tf::polymul(&dtf.num, &[1.0, 0.0]);
        dtf.den = super::tf::polymul(&dtf.den, &[1.0, -1.0]);
    }
    let ctf = dtf.to_continuous_tustin();
    let s0 = arx.order.start();
    let y_sim_val = to_output(
        &arx.simulate(&wu_val, &wy_val[..s0.min(wy_val.len())]),
        y_val[0],
    );
    let y_pred_val = one_step(&arx.predict(&wu_val, &wy_val), y_val);
    let y_sim_est = to_output(
        &arx.simulate(&wu_est, &wy_est[..s0.min(wy_est.len())]),
        y_est[0],
    );
    let resid = residual_autocorr(&arx.residuals(&wu_est, &wy_est), cfg.resid_lags);
    let w_min = 1e-3 * std::f64::consts::PI / ts;
    // stability of the identified dynamics (an integrating path's fixed integrator aside)
    let max_pole_modulus = arx
        .to_tf()
        .poles()
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max);
    let arx_status = if diverged(y_val, &y_sim_val) || diverged(y_est, &y_sim_est) {
        ModelStatus::Diverged
    } else if max_pole_modulus.is_nan() || max_pole_modulus >= 1.0 {
        ModelStatus::Unstable
    } else {
        ModelStatus::Ok
    };
    let arx_report = ArxReport {
        criterion: format!("{:?}", cfg.order_search.criterion).to_lowercase(),
        best_candidates: best,
        poles: cplx(dtf.poles()),
        zeros: cplx(dtf.zeros()),
        zoh_poles: cplx(dtf.zoh_poles()),
        dc_gain: dtf.dc_gain(),
        step: dtf
            .step_response(cfg.step_len)
            .iter()
            .map(|v| v * a_step)
            .collect(),
        bode: dtf.bode(w_min, cfg.bode_points),
        resid,
        fit_val_pct: fit(y_val, &y_sim_val),
        fit_val_one_step_pct: fit(y_val, &y_pred_val),
        fit_est_pct: fit(y_est, &y_sim_est),
        max_pole_modulus,
        status: arx_status,
        gain_above_band_db: None,
        y_sim_val,
        discrete: dtf,
        continuous_tustin: ctf,
        model: arx,
    };

    // --- NN-NARX (seed 003 ch. 5) ---
    let mut narx = Vec::new();
    let mut nets: Vec<(&str, &NarxConfig)> = Vec::new();
    let mut tanh_cfg = cfg.narx_tanh.clone();
    if cfg.narx_lags_from_arx {
        let o = arx_report.model.order;
        tanh_cfg.structure = NarxStructure {
            ny: o.na,
            nu: o.nb,
            nk: o.nk,
        };
    }
    tanh_cfg.integrating_output = integ;
    let mut lin_cfg = cfg.narx_linear.clone();
    if let Some(c) = lin_cfg.as_mut() {
        c.integrating_output = integ;
    }
    if let Some(c) = &lin_cfg {
        nets.push(("narx_linear_seed", c));
    }
    nets.push(("narx_tanh", &tanh_cfg));
    // Free runs (validation, estimation), one-step prediction and step response of a
    // set of networks: the mean over the set of each network's own outputs.
    let responses = |nets: &[NarxNet]| {
        let st = nets[0].structure.start();
        let n = cfg.step_len;
        let zeros = vec![0.0; n];
        let steps = vec![a_step; n];
        let mean = |f: &dyn Fn(&NarxNet) -> Vec<f64>| -> Vec<f64> {
            let mut acc: Vec<f64> = Vec::new();
            for net in nets {
                let v = f(net);
                if acc.is_empty() {
                    acc = v;
                } else {
                    acc.iter_mut().zip(&v).for_each(|(a, b)| *a += b);
                }
            }
            let m = nets.len() as f64;
            acc.iter_mut().for_each(|a| *a /= m);
            acc
        };
        let sv = mean(&|net| net.simulate(&wu_val, &wy_val[..st.min(wy_val.len())]));
        let se = mean(&|net| net.simulate(&wu_est, &wy_est[..st.min(wy_est.len())]));
        let pv = mean(&|net| net.predict(&wu_val, &wy_val));
        let ws = mean(&|net| {
            let base = net.simulate(&zeros, &zeros);
            let stepped = net.simulate(&steps, &zeros);
            stepped.iter().zip(&base).map(|(a, b)| a - b).collect()
        });
        let y_sim_val = to_output(&sv, y_val[0]);
        let y_sim_est = to_output(&se, y_est[0]);
        let y_pred_val = one_step(&pv, y_val);
        let mut step = to_output(&ws, 0.0);
        step.truncate(n);
        (y_sim_val, y_sim_est, y_pred_val, step)
    };
    for (method, c) in nets {
        let tr = train_narx(&wu_est, &wy_est, c)?;
        let (y_sim_val, y_sim_est, y_pred_val, step) = responses(std::slice::from_ref(&tr.net));
        let single_fit_val = fit(y_val, &y_sim_val);
        let single_fit_one = fit(y_val, &y_pred_val);
        let single_fit_est = fit(y_est, &y_sim_est);
        let members = tr.ensemble_nets();
        let (ensemble, y_sim_val, y_sim_est, y_pred_val, step) = if members.is_empty() {
            (None, y_sim_val, y_sim_est, y_pred_val, step)
        } else {
            let (ev, ee, ep, es) = responses(&members);
            let info = NarxEnsembleReport {
                rule: c.ensemble,
                description: c.ensemble.describe(),
                members: tr
                    .ensemble
                    .iter()
                    .map(|&i| NarxMember {
                        hidden: tr.candidates[i].score.hidden,
                        restart: tr.candidates[i].score.restart,
                        chosen_phase: tr.candidates[i].score.chosen_phase,
                        val_mse: tr.candidates[i].score.val_mse,
                    })
                    .collect(),
                single: NarxSingleFit {
                    hidden: tr.net.hidden,
                    chosen_phase: tr.chosen,
                    n_params: tr.net.theta.len(),
                    fit_val_pct: single_fit_val,
                    fit_val_one_step_pct: single_fit_one,
                    fit_est_pct: single_fit_est,
                    y_sim_val,
                },
            };
            (Some(info), ev, ee, ep, es)
        };
        let n_params = if members.is_empty() {
            tr.net.theta.len()
        } else {
            members.iter().map(|m| m.theta.len()).sum()
        };
        let all_settle = if tr.ensemble.is_empty() {
            tr.settles
        } else {
            tr.ensemble.iter().all(|&i| tr.candidates[i].score.settles)
        };
        let status = if diverged(y_val, &y_sim_val) || diverged(y_est, &y_sim_est) {
            ModelStatus::Diverged
        } else if !all_settle {
            ModelStatus::Unstable
        } else {
            ModelStatus::Ok
        };
        narx.push(NarxReport {
            method: method.to_string(),
            structure: tr.net.structure,
            hidden: tr.net.hidden,
            n_params,
            chosen_phase: tr.chosen,
            curve: tr.curve.clone(),
            best_epoch_series_parallel: tr.series_parallel.best_epoch,
            best_epoch_parallel: tr.parallel.as_ref().map(|p| p.best_epoch),
            fit_val_pct: fit(y_val, &y_sim_val),
            fit_val_one_step_pct: fit(y_val, &y_pred_val),
            fit_est_pct: fit(y_est, &y_sim_est),
            y_sim_est,
            y_sim_val,
            step,
            selection: tr
                .candidates
                .iter()
                .enumerate()
                .map(|(i, c)| NarxSelectionEntry {
                    score: c.score,
                    kept: c.theta == tr.net.theta,
                    ensemble_member: tr.ensemble.contains(&i),
                })
                .collect(),
            ensemble,
            status,
        });
    }
    let arx_fit = arx_report.fit_val_pct;
    let arx_ok = arx_report.status.comparable() && arx_fit.is_finite();
    let tanh = narx.iter().find(|r| r.method == "narx_tanh");
    let tanh_fit = tanh.map_or(f64::NAN, |r| r.fit_val_pct);
    let tanh_ok = tanh.is_some_and(|r| r.status.comparable()) && tanh_fit.is_finite();
    // only models with status Ok are ranked: an unstable or diverged one never wins
    let narx_beats_arx = tanh_ok && (!arx_ok || tanh_fit > arx_fit);
    let mut best_method: (String, f64) = ("none".into(), f64::NAN);
    let ranked = std::iter::once(("arx", arx_ok, arx_fit)).chain(narx.iter().map(|r| {
        (
            r.method.as_str(),
            r.status.comparable() && r.fit_val_pct.is_finite(),
            r.fit_val_pct,
        )
    }));
    for (m, ok, f) in ranked {
        if ok && (!best_method.1.is_finite() || f > best_method.1) {
            best_method = (m.to_string(), f);
        }
    }
    let arx_text = status_text(arx_report.status, Some(arx_report.max_pole_modulus));
    let tanh_text = tanh.map_or("missing".to_string(), |r| status_text(r.status, None));
    let verdict = match (arx_ok, tanh_ok) {
        // a fit below 0 % is worse than the validation record's mean: a "better"
        // one among two such models is no model of the path
        (true, true) if tanh_fit <= 0.0 && arx_fit <= 0.0 => format!(
            "{nm}: neither model fits: both are worse than the record's mean on free-run validation (tanh NARX {tanh_fit:.1} %, ARX {arx_fit:.1} %)"
        ),
        (true, true) if narx_beats_arx => format!(
            "{nm}: the tanh NARX beats ARX on free-run validation ({tanh_fit:.1} % vs {arx_fit:.1} %)"
        ),
        (true, true) => format!(
            "{nm}: the tanh NARX does NOT beat ARX on free-run validation ({tanh_fit:.1} % vs {arx_fit:.1} %)"
        ),
        (false, true) => format!(
            "{nm}: only the tanh NARX is ranked ({tanh_fit:.1} % on free-run validation): ARX is {arx_text}"
        ),
        (true, false) => format!(
            "{nm}: the tanh NARX does NOT beat ARX: only ARX is ranked ({arx_fit:.1} % on free-run validation), the tanh NARX is {tanh_text}"
        ),
        (false, false) => format!(
            "{nm}: no model to rank: ARX is {arx_text}, the tanh NARX is {tanh_text}"
        ),
    };
    // the data's own frequency response (of the increments for an integrating path,
    // times the fixed integrator z/(z − 1))
    let mut spectral = welch_frf(&wu_est, &wy_est, ts);
    if integ {
        scale_by(&mut spectral, |w| {
            let z = nalgebra::Complex::from_polar(1.0, w * ts);
            z / (z - 1.0)
        });
    }
    let mut arx_report = arx_report;
    let nyquist = std::f64::consts::PI / ts;
    if let Some((lo, hi)) = spectral.band.filter(|b| b.1 < 0.999 * nyquist) {
        let peak = |a: f64, b: f64| {
            arx_report
                .discrete
                .bode_between(a.max(1e-12), b, 200)
                .iter()
                .map(|p| p.mag_db)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let inside = peak(lo, hi.max(lo * 1.0001));
        let above = peak(hi, nyquist);
        if inside.is_finite() && above.is_finite() {
            arx_report.gain_above_band_db = Some(above - inside);
        }
    }
    Ok(SisoReport {
        name: data.name.clone(),
        input_name: data.input_name.clone(),
        output_name: data.output_name.clone(),
        ts,
        n_est: raw.u_est.len(),
        n_val: raw.u_val.len(),
        detrend_u: data.detrend_u,
        detrend_y: data.detrend_y,
        integrating: data.integrating,
        step_amplitude: a_step,
        signals,
        true_step: data.true_step.clone(),
        arx: arx_report,
        narx,
        spectral,
        best_method: best_method.0,
        narx_beats_arx,
        verdict,
    })
}
