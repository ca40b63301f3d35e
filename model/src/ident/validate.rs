//! Validation measures (docs/model.md#identification: validation on data not used for training, by free-run
//! simulation; seed 003 Fig. 4.3 residual autocorrelation, Fig. 4.5 measured vs
//! simulated output).

use serde::{Deserialize, Serialize};

/// NRMSE fit in percent, as Matlab `compare`:
/// fit = 100 (1 − ‖y − ŷ‖ / ‖y − mean(y)‖). 100 % is a perfect fit; it can be negative.
pub fn fit_percent(y: &[f64], yhat: &[f64]) -> f64 {
    let n = y.len().min(yhat.len());
    if n == 0 {
        return f64::NAN;
    }
    let mean = y[..n].iter().sum::<f64>() / n as f64;
    let num: f64 = y[..n]
        .iter()
        .zip(&yhat[..n])
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = y[..n]
        .iter()
        .map(|a| (a - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    if den == 0.0 || !num.is_finite() {
        // Constant data or a diverged simulation: no meaningful fit.
        return f64::NAN;
    }
    100.0 * (1.0 - num / den)
}

/// How far a model can be trusted, beyond its fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelStatus {
    /// Stable, and its free runs stay with the data.
    Ok,
    /// Its free runs stay with the data over the records, but the model is unstable
    /// (an ARX pole on or outside the unit circle; a network that does not come to rest
    /// under a constant input): its step response grows without bound.
    Unstable,
    /// A free run left the data (non-finite, or more than [`DIVERGED_FACTOR`] times the
    /// data's largest deviation from its mean): it has no meaningful fit.
    Diverged,
}

impl ModelStatus {
    /// Only a model with status `Ok` is ranked in a verdict.
    pub fn comparable(&self) -> bool {
        *self == ModelStatus::Ok
    }
}

/// A free run whose deviation from the data's mean exceeds this many times the data's
/// own largest deviation has diverged.
pub const DIVERGED_FACTOR: f64 = 100.0;

/// Has the free run `yhat` of data `y` diverged (see [`ModelStatus::Diverged`])?
pub fn diverged(y: &[f64], yhat: &[f64]) -> bool {
    let n = y.len().min(yhat.len());
    if n == 0 {
        return false;
    }
    let mean = y[..n].iter().sum::<f64>() / n as f64;
    let dev = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
    let (dy, dh) = (dev(&y[..n]), dev(&yhat[..n]));
    !dh.is_finite() || yhat[..n].iter().any(|v| !v.is_finite()) || dh > DIVERGED_FACTOR * dy
}

/// Mean squared error.
pub fn mse(y: &[f64], yhat: &[f64]) -> f64 {
    let n = y.len().min(yhat.len()).max(1);
    y.iter()
        .zip(yhat)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n as f64
}

/// Normalised autocorrelation of residuals r(τ) = Σ e(k) e(k+τ) / Σ e(k)², τ = 0..=max_lag,
/// with the 99 % confidence band ±2.58/√N of a white sequence (seed 003 Fig. 4.3,
/// Matlab `resid`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResidualAutocorr {
    pub lags: Vec<usize>,
    pub r: Vec<f64>,
    /// Half-width of the 99 % band.
    pub band99: f64,
    /// Number of lags τ ≥ 1 outside the band.
    pub n_outside: usize,
}

pub fn residual_autocorr(e: &[f64], max_lag: usize) -> ResidualAutocorr {
    let n = e.len();
    let mean = e.iter().sum::<f64>() / n.max(1) as f64;
    let e: Vec<f64> = e.iter().map(|v| v - mean).collect();
    let r0: f64 = e.iter().map(|v| v * v).sum();
    let max_lag = max_lag.min(n.saturating_sub(1));
    let r: Vec<f64> = (0..=max_lag)
        .map(|tau| {
            if r0 == 0.0 {
                return 0.0;
            }
            (0..n - tau).map(|k| e[k] * e[k + tau]).sum::<f64>() / r0
        })
        .collect();
    let band99 = 2.58 / (n.max(1) as f64).sqrt();
    let n_outside = r.iter().skip(1).filter(|v| v.abs() > band99).count();
    ResidualAutocorr {
        lags: (0..=max_lag).collect(),
        r,
        band99,
        n_outside,
    }
}

/// Removal of offsets and trends before identification (Matlab `detrend`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Detrend {
    None,
    /// Subtract the mean.
    Mean,
    /// Subtract the least-squares straight line.
    Linear,
    /// Subtract the first sample (the record starts at the operating point).
    Initial,
}

/// Detrend `x` in place; returns the removed trend (one value per sample).
pub fn detrend(x: &[f64], how: Detrend) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let trend: Vec<f64> = match how {
        Detrend::None => vec![0.0; n],
        Detrend::Initial => vec![x.first().copied().unwrap_or(0.0); n],
        Detrend::Mean => {
            let m = x.iter().sum::<f64>() / n.max(1) as f64;
            vec![m; n]
        }
        Detrend::Linear => {
            if n < 2 {
                vec![x.first().copied().unwrap_or(0.0); n]
            } else {
                let tm = (n - 1) as f64 / 2.0;
                let xm = x.iter().sum::<f64>() / n as f64;
                let (mut sxy, mut sxx) = (0.0, 0.0);
                for (k, v) in x.iter().enumerate() {
                    let dt = k as f64 - tm;
                    sxy += dt * (v - xm);
                    sxx += dt * dt;
                }
                let slope = sxy / sxx;
                (0..n).map(|k| xm + slope * (k as f64 - tm)).collect()
            }
        }
    };
    let d = x.iter().zip(&trend).map(|(a, b)| a - b).collect();
    (d, trend)
}

/// Fit of the fluctuating part: the least-squares straight line of `y` is removed from
/// both `y` and `yhat` before [`fit_percent`]. Used for integrating outputs whose
/// records contain a steady drift (TRMS yaw), so that the drift does not inflate the fit.
pub fn fit_percent_detrended(y: &[f64], yhat: &[f64]) -> f64 {
    let (yd, line) = detrend(y, Detrend::Linear);
    let yhd: Vec<f64> = yhat.iter().zip(&line).map(|(a, b)| a - b).collect();
    fit_percent(&yd, &yhd)
}
