//! The four TRMS identification experiments of seed 003 (ch. 4 and 5; docs/model.md#identification):
//! main pitch u1→ψ, main yaw u2→φ, cross pitch u1→φ, cross yaw u2→ψ
//! (seed 003 §4.3 "CrossPitch … excites the TRMS with U1 and records … φ yaw angle",
//! §4.4 "CrossYaw … excites … with U2 and records … ψ pitch angle").
//!
//! Operating point (named choice, docs/model.md#identification: a multisine around u1 = 0.5 V):
//! u1 = 0.5 V, u2 = 0 V, the plant started at the steady state of that constant input
//! ([`TrmsPlant::at_operating_point`]). Two experiments: (A) u1 = 0.5 V + multisine,
//! u2 = 0 V held, gives the main pitch and cross pitch records; (B) u2 = 0 V + multisine,
//! u1 = 0.5 V held, gives the main yaw and cross yaw records. The simulated beam has no
//! yaw stop, and at this operating point the cross-reaction momentum M_R = kc τ1 turns
//! the beam at a steady yaw rate (≈ 1 rad/s with the manual parameters), so yaw outputs
//! are linearly detrended and pitch outputs mean-detrended (Matlab `detrend`), inputs
//! mean-detrended. The output noise (seed 003 §5.2 `awgn(y, 25)`) is white Gaussian at
//! `snr_db`, against the power of the detrended noise-free output (`snr_reference =
//! "signal"`, the default) or against 0 dBW as Matlab's `awgn` without `'measured'`
//! (`"0dBW"`, σ = 10^(−snr/20) rad).
//!
//! Each record has `n` samples at `ts`; the validation record is a fresh experiment
//! with a new multisine (new random phases) and new noise.

use super::signals::{multisine, noise_sigma, white_noise, SnrReference, DEFAULT_SNR_DB};
use super::siso::{identify_siso, SisoConfig, SisoData, SisoRecords, SisoReport};
use super::validate::{detrend, Detrend, ModelStatus};
use super::IdentError;
use crate::trms::{TrmsParams, TrmsPlant};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrmsPath {
    /// u1 → ψ (seed 003 §4.1, §5.2).
    MainPitch,
    /// u2 → φ (seed 003 §4.2, §5.3).
    MainYaw,
    /// u1 → φ (seed 003 §4.3, §5.4).
    CrossPitch,
    /// u2 → ψ (seed 003 §4.4, §5.5).
    CrossYaw,
}

impl TrmsPath {
    pub const ALL: [TrmsPath; 4] = [
        TrmsPath::MainPitch,
        TrmsPath::MainYaw,
        TrmsPath::CrossPitch,
        TrmsPath::CrossYaw,
    ];
    pub fn name(&self) -> &'static str {
        match self {
            Self::MainPitch => "main_pitch",
            Self::MainYaw => "main_yaw",
            Self::CrossPitch => "cross_pitch",
            Self::CrossYaw => "cross_yaw",
        }
    }
    /// Excited input: 1 = u1 (main rotor), 2 = u2 (tail rotor).
    pub fn input(&self) -> usize {
        match self {
            Self::MainPitch | Self::CrossPitch => 1,
            Self::MainYaw | Self::CrossYaw => 2,
        }
    }
    /// Output is the pitch ψ (else the yaw φ).
    pub fn output_is_pitch(&self) -> bool {
        matches!(self, Self::MainPitch | Self::CrossYaw)
    }
    pub fn is_main(&self) -> bool {
        matches!(self, Self::MainPitch | Self::MainYaw)
    }
    pub fn description(&self) -> String {
        format!(
            "u{} -> {}",
            self.input(),
            if self.output_is_pitch() { "psi" } else { "phi" }
        )
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrmsIdentConfig {
    pub params: TrmsParams,
    /// Samples per record (seed 003 §5.1: 500 input/output pairs).
    pub n: usize,
    /// Sampling time (seed 003 §4.1: Ts = 0.1 s).
    pub ts: f64,
    /// RK4 steps per sample.
    pub substeps: usize,
    /// Output noise SNR in dB (seed 003 §5.2: 25 dB).
    pub snr_db: f64,
    /// What the SNR is measured against: "0dBW" (Matlab `awgn(y, snr)`) or
    /// "signal" (the output's variance, the default).
    pub snr_reference: SnrReference,
    pub seed: u64,
    /// Operating point (named choice, see module doc).
    pub u1_op: f64,
    pub u2_op: f64,
    /// Multisine peak deviation on u1 and u2 [V].
    pub u1_peak: f64,
    pub u2_peak: f64,
    pub n_sines: usize,
    pub f_min: f64,
    pub f_max: f64,
    pub siso: SisoConfig,
}

impl Default for TrmsIdentConfig {
    fn default() -> Self {
        Self {
            params: TrmsParams::manual(),
            n: 500,
            ts: 0.1,
            substeps: 10,
            snr_db: DEFAULT_SNR_DB,
            snr_reference: SnrReference::Signal,
            seed: 3,
            u1_op: 0.5,
            u2_op: 0.0,
            u1_peak: 0.4,
            u2_peak: 0.5,
            n_sines: 12,
            f_min: 0.02,
            f_max: 1.0,
            siso: SisoConfig::default(),
        }
    }
}

/// One simulated experiment: inputs and noise-free outputs at the sample instants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrmsRecord {
    pub u1: Vec<f64>,
    pub u2: Vec<f64>,
    pub psi: Vec<f64>,
    pub phi: Vec<f64>,
}

/// Simulate the plant from the operating point of (u1[0]'s offset, u2[0]'s offset):
/// y(k) is sampled at t = k Ts, then u(k) is held over [k Ts, (k+1) Ts).
pub fn simulate_record(
    params: &TrmsParams,
    u1: &[f64],
    u2: &[f64],
    op: (f64, f64),
    ts: f64,
    substeps: usize,
) -> TrmsRecord {
    let mut plant = TrmsPlant::at_operating_point(params.clone(), op.0, op.1);
    let n = u1.len().min(u2.len());
    let mut rec = TrmsRecord {
        u1: u1[..n].to_vec(),
        u2: u2[..n].to_vec(),
        psi: Vec::with_capacity(n),
        phi: Vec::with_capacity(n),
    };
    for k in 0..n {
        rec.psi.push(plant.psi());
        rec.phi.push(plant.phi());
        plant.step_n(u1[k], u2[k], ts, substeps);
    }
    rec
}

fn seed_of(base: u64, path: usize, which: u64) -> u64 {
    base.wrapping_mul(1_000_003)
        .wrapping_add(path as u64 * 101)
        .wrapping_add(which)
}

/// Inputs (u1, u2) of experiment A (`input` = 1: u1 excited) or B (`input` = 2: u2
/// excited); `which` = 1 is the estimation record, 2 the validation record.
pub fn experiment_inputs(cfg: &TrmsIdentConfig, input: usize, which: u64) -> (Vec<f64>, Vec<f64>) {
    let n = cfg.n;
    let s = seed_of(cfg.seed, input, which);
    if input == 1 {
        (
            multisine(
                n,
                cfg.ts,
                cfg.n_sines,
                cfg.f_min,
                cfg.f_max,
                cfg.u1_peak,
                cfg.u1_op,
                s,
            ),
            vec![cfg.u2_op; n],
        )
    } else {
        (
            vec![cfg.u1_op; n],
            multisine(
                n,
                cfg.ts,
                cfg.n_sines,
                cfg.f_min,
                cfg.f_max,
                cfg.u2_peak,
                cfg.u2_op,
                s,
            ),
        )
    }
}

/// The four noise-free experiment records (A/B × estimation/validation), named
/// `A_estimation`, …: the plant simulated from the operating point, y(k) sampled at
/// t = k Ts before u(k) acts (the data the paths are cut from, before noise).
pub fn experiment_records(cfg: &TrmsIdentConfig) -> Vec<(String, TrmsRecord)> {
    let mut out = Vec::new();
    for (input, exp) in [(1, "A"), (2, "B")] {
        for (which, part) in [(1, "estimation"), (2, "validation")] {
            let (u1, u2) = experiment_inputs(cfg, input, which);
            let rec = simulate_record(
                &cfg.params,
                &u1,
                &u2,
                (cfg.u1_op, cfg.u2_op),
                cfg.ts,
                cfg.substeps,
            );
            out.push((format!("{exp}_{part}"), rec));
        }
    }
    out
}

/// Build the estimation and validation records of one path.
pub fn path_data(cfg: &TrmsIdentConfig, path: TrmsPath) -> SisoData {
    let n = cfg.n;
    let input = path.input();
    let exp_id = input; // experiments A (u1) and B (u2)
    let excite = |which: u64| experiment_inputs(cfg, exp_id, which);
    let op = (cfg.u1_op, cfg.u2_op);
    let detrend_y = if path.output_is_pitch() {
        Detrend::Mean
    } else {
        Detrend::Initial
    };
    let record = |which: u64| {
        let (u1, u2) = excite(which);
        let rec = simulate_record(&cfg.params, &u1, &u2, op, cfg.ts, cfg.substeps);
        let u = if input == 1 {
            rec.u1.clone()
        } else {
            rec.u2.clone()
        };
        let y = if path.output_is_pitch() {
            rec.psi.clone()
        } else {
            rec.phi.clone()
        };
        // Noise at snr_db under the chosen reference; "signal" measures the
        // fluctuating part of the noise-free output (module doc): mean removed for
        // pitch, straight line removed for yaw.
        let how = if path.output_is_pitch() {
            Detrend::Mean
        } else {
            Detrend::Linear
        };
        let (yd, _) = detrend(&y, how);
        let sigma = noise_sigma(&yd, cfg.snr_db, cfg.snr_reference);
        let noise_seed = seed_of(
            cfg.seed,
            10 + TrmsPath::ALL.iter().position(|p| *p == path).unwrap_or(0),
            which,
        );
        let e = white_noise(n, sigma, 0.0, noise_seed);
        let yn: Vec<f64> = y.iter().zip(&e).map(|(a, b)| a + b).collect();
        (u, y, yn)
    };
    let (u_est, y_est_true, y_est) = record(1);
    let (u_val, y_val_true, y_val) = record(2);
    // True step response at the operating point: step of the multisine's RMS-like size.
    let step_amp = if input == 1 { cfg.u1_peak } else { cfg.u2_peak } * 0.5;
    let steps = cfg.siso.step_len;
    let (s1, s2, b1, b2) = if input == 1 {
        (
            vec![cfg.u1_op + step_amp; steps],
            vec![cfg.u2_op; steps],
            vec![cfg.u1_op; steps],
            vec![cfg.u2_op; steps],
        )
    } else {
        (
            vec![cfg.u1_op; steps],
            vec![cfg.u2_op + step_amp; steps],
            vec![cfg.u1_op; steps],
            vec![cfg.u2_op; steps],
        )
    };
    let rs = simulate_record(&cfg.params, &s1, &s2, op, cfg.ts, cfg.substeps);
    let rb = simulate_record(&cfg.params, &b1, &b2, op, cfg.ts, cfg.substeps);
    let (ys, yb) = if path.output_is_pitch() {
        (rs.psi, rb.psi)
    } else {
        (rs.phi, rb.phi)
    };
    // Shift by one sample: y(k) is sampled before u(k) acts, the ARX step response
    // starts at k = 0 with the step applied from k = 0.
    let true_step: Vec<f64> = ys.iter().zip(&yb).map(|(a, b)| a - b).collect();
    SisoData {
        name: path.name().to_string(),
        input_name: format!("u{input}"),
        output_name: if path.output_is_pitch() { "psi" } else { "phi" }.to_string(),
        ts: cfg.ts,
        records: SisoRecords {
            u_est,
            y_est,
            y_est_true: Some(y_est_true),
            u_val,
            y_val,
            y_val_true: Some(y_val_true),
        },
        detrend_u: Detrend::Mean,
        detrend_y,
        true_step: Some(true_step),
        step_amplitude: step_amp,
        integrating: !path.output_is_pitch(),
    }
}

/// Identify one TRMS path.
pub fn identify_path(cfg: &TrmsIdentConfig, path: TrmsPath) -> Result<SisoReport, IdentError> {
    identify_siso(&path_data(cfg, path), &cfg.siso)
}

/// Identify all four TRMS paths.
pub fn identify_all(cfg: &TrmsIdentConfig) -> Result<Vec<SisoReport>, IdentError> {
    TrmsPath::ALL
        .iter()
        .map(|p| identify_path(cfg, *p))
        .collect()
}

/// The JSON summary of an identification run (`identify.json`): validation fit per
/// path and method. Deterministic for a given configuration (no timings).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdentSummary {
    pub source: String,
    pub n_est: usize,
    pub n_val: usize,
    pub ts: f64,
    pub snr_db: Option<f64>,
    /// What the SNR is measured against (TRMS mode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snr_reference: Option<SnrReference>,
    pub seed: Option<u64>,
    pub paths: Vec<PathSummary>,
    /// CSV mode: the input delay the data favour, when it lies outside the
    /// order search's nk range (the flag that takes it in).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_hint: Option<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    pub method: String,
    /// `ok`, `unstable` (flagged: its fits are measured but it is not ranked) or
    /// `diverged` (no free-run fit).
    pub status: ModelStatus,
    /// ARX: the largest pole modulus of the identified dynamics (≥ 1 = unstable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pole_modulus: Option<f64>,
    /// ARX: how far its gain above the excitation band rises over its in-band peak
    /// [dB]; above 20 dB its step response is not trustworthy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_above_band_db: Option<f64>,
    /// Free-run NRMSE fit on the validation record [%] (Matlab `compare`); absent
    /// (null) when the free run diverged.
    pub fit_val_pct: Option<f64>,
    pub fit_val_one_step_pct: f64,
    /// Free-run fit on the estimation record [%]; null when diverged.
    pub fit_est_pct: Option<f64>,
    pub structure: String,
    pub n_params: usize,
    /// Set if the method's model is an ensemble of networks: which networks, how they
    /// are combined, and the single kept network's fit for comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<EnsembleSummary>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleSummary {
    /// Which networks and how they are combined.
    pub description: String,
    /// The members, lowest early-stopping measure first, e.g. "hidden=2 restart=0 (Parallel)".
    pub members: Vec<String>,
    /// The single network of the one-standard-error selection (the model without the
    /// ensemble), for comparison.
    pub single_network_structure: String,
    pub single_network_fit_val_pct: f64,
    pub single_network_fit_val_one_step_pct: f64,
    pub single_network_fit_est_pct: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathSummary {
    pub path: String,
    pub input: String,
    pub output: String,
    pub methods: Vec<MethodSummary>,
    pub best_method: String,
    pub narx_beats_arx: bool,
    pub verdict: String,
    pub arx_discrete_num: Vec<f64>,
    pub arx_discrete_den: Vec<f64>,
    pub arx_continuous_num: Vec<f64>,
    pub arx_continuous_den: Vec<f64>,
}

pub fn summarize(
    source: &str,
    snr_db: Option<f64>,
    seed: Option<u64>,
    reports: &[SisoReport],
) -> IdentSummary {
    let paths = reports
        .iter()
        .map(|r| {
            let o = r.arx.model.order;
            let free_run = |status: ModelStatus, fit: f64| {
                (status != ModelStatus::Diverged && fit.is_finite()).then_some(fit)
            };
            let mut methods = vec![MethodSummary {
                method: "arx".into(),
                status: r.arx.status,
                max_pole_modulus: Some(r.arx.max_pole_modulus),
                gain_above_band_db: r.arx.gain_above_band_db,
                fit_val_pct: free_run(r.arx.status, r.arx.fit_val_pct),
                fit_val_one_step_pct: r.arx.fit_val_one_step_pct,
                fit_est_pct: free_run(r.arx.status, r.arx.fit_est_pct),
                structure: format!("na={} nb={} nk={} ({})", o.na, o.nb, o.nk, r.arx.criterion),
                n_params: o.n_params(),
                ensemble: None,
            }];
            for nr in &r.narx {
                let lags = format!(
                    "ny={} nu={} nk={}",
                    nr.structure.ny, nr.structure.nu, nr.structure.nk
                );
                let single = format!("{lags} hidden={} ({:?})", nr.hidden, nr.chosen_phase);
                let (structure, ensemble) = match &nr.ensemble {
                    None => (single, None),
                    Some(e) => {
                        let members: Vec<String> = e
                            .members
                            .iter()
                            .map(|m| {
                                format!(
                                    "hidden={} restart={} ({:?})",
                                    m.hidden, m.restart, m.chosen_phase
                                )
                            })
                            .collect();
                        let hidden: Vec<String> =
                            e.members.iter().map(|m| m.hidden.to_string()).collect();
                        (
                            format!(
                                "{lags} ensemble of {} (hidden={})",
                                e.members.len(),
                                hidden.join("+")
                            ),
                            Some(EnsembleSummary {
                                description: e.description.clone(),
                                members,
                                single_network_structure: format!(
                                    "{lags} hidden={} ({:?})",
                                    e.single.hidden, e.single.chosen_phase
                                ),
                                single_network_fit_val_pct: e.single.fit_val_pct,
                                single_network_fit_val_one_step_pct: e.single.fit_val_one_step_pct,
                                single_network_fit_est_pct: e.single.fit_est_pct,
                            }),
                        )
                    }
                };
                methods.push(MethodSummary {
                    method: nr.method.clone(),
                    status: nr.status,
                    max_pole_modulus: None,
                    gain_above_band_db: None,
                    fit_val_pct: free_run(nr.status, nr.fit_val_pct),
                    fit_val_one_step_pct: nr.fit_val_one_step_pct,
                    fit_est_pct: free_run(nr.status, nr.fit_est_pct),
                    structure,
                    n_params: nr.n_params,
                    ensemble,
                });
            }
            PathSummary {
                path: r.name.clone(),
                input: r.input_name.clone(),
                output: r.output_name.clone(),
                methods,
                best_method: r.best_method.clone(),
                narx_beats_arx: r.narx_beats_arx,
                verdict: r.verdict.clone(),
                arx_discrete_num: r.arx.discrete.num.clone(),
                arx_discrete_den: r.arx.discrete.den.clone(),
                arx_continuous_num: r.arx.continuous_tustin.num.clone(),
                arx_continuous_den: r.arx.continuous_tustin.den.clone(),
            }
        })
        .collect();
    IdentSummary {
        source: source.to_string(),
        n_est: reports.first().map_or(0, |r| r.n_est),
        n_val: reports.first().map_or(0, |r| r.n_val),
        ts: reports.first().map_or(0.0, |r| r.ts),
        snr_db,
        snr_reference: None,
        seed,
        paths,
        delay_hint: None,
    }
}

/// Whether the tail rotor can hold the yaw still at a main-rotor voltage `u1`
/// (docs/model.md#identification, operating point): the steady cross-reaction
/// momentum M_R = kc τ1ss against the range of M2 = a2 τ2² + b2 τ2 over the admissible
/// u2, and the yaw rate the beam settles at with u2 = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YawBalance {
    pub u1: f64,
    /// Steady cross-reaction momentum M_R [N m].
    pub m_r: f64,
    /// Smallest M2 of the parabola, −b2²/(4 a2) [N m], and the u2 that gives it [V].
    pub m2_min: f64,
    pub u2_at_min: f64,
    /// Range of M2 over u2 ∈ [−u_max, u_max] [N m].
    pub m2_range: (f64, f64),
    /// Some u2 within ±u_max gives M2 = M_R (the yaw can be held still).
    pub holdable: bool,
    /// Yaw rate after 60 s at (u1, u2 = 0) from the operating point [rad/s].
    pub yaw_rate_u2_zero: f64,
}

pub fn yaw_balance(params: &TrmsParams, u1: f64) -> YawBalance {
    let p = params;
    let m_r = p.kc * p.tau1_steady(u1);
    let tau_min = -p.b2 / (2.0 * p.a2);
    let m2_min = p.m2(tau_min);
    let u2_at_min = tau_min * p.t20 / p.k2;
    let (lo, hi) = (p.tau2_steady(-p.u_max), p.tau2_steady(p.u_max));
    let (end_lo, end_hi) = (p.m2(lo), p.m2(hi));
    let low = if (lo..=hi).contains(&tau_min) {
        m2_min
    } else {
        end_lo.min(end_hi)
    };
    let m2_range = (low, end_lo.max(end_hi));
    let mut plant = TrmsPlant::at_operating_point(p.clone(), u1, 0.0);
    plant.step_n(u1, 0.0, 60.0, 60_000);
    YawBalance {
        u1,
        m_r,
        m2_min,
        u2_at_min,
        m2_range,
        holdable: m_r >= m2_range.0 && m_r <= m2_range.1,
        yaw_rate_u2_zero: plant.phi_dot(),
    }
}
