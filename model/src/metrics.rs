//! Metrics of docs/model.md#metrics, computed from a recorded trace over a time window.
//! `online_metrics` computes the same numbers row by row while a run streams.

use serde::{Deserialize, Serialize};

/// A recorded time history: named columns, row-major data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    pub columns: Vec<String>,
    pub data: Vec<f64>,
}

impl Trace {
    pub fn new(columns: Vec<String>) -> Self {
        Trace {
            columns,
            data: Vec::new(),
        }
    }
    pub fn ncols(&self) -> usize {
        self.columns.len()
    }
    pub fn nrows(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }
    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.data.extend_from_slice(row);
    }
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.index(name)?;
        Some(self.data.chunks_exact(self.ncols()).map(|r| r[j]).collect())
    }
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.ncols()..(i + 1) * self.ncols()]
    }
}

/// Tracking metrics of one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisMetrics {
    pub axis: String,
    pub unit: String,
    pub rmse: f64,
    /// Mean |e| (seed 002's MVTE).
    pub mvte: f64,
    /// RMS of e (seed 002's RMSVTE; equals `rmse`, kept under the paper's name).
    pub rmsvte: f64,
    pub max_abs: f64,
    /// Time after which |e| stays within the 2 % band (whole run); `None` if never.
    pub settling_time: Option<f64>,
    /// Largest excursion beyond the final reference, in % of the reference change;
    /// `None` unless the reference is step-like (changes, then rests over the
    /// last quarter of the run).
    pub overshoot_pct: Option<f64>,
}

/// Effort and chattering of one control signal over the window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlMetrics {
    pub signal: String,
    /// ∫ u² dt.
    pub effort: f64,
    /// Total variation of u per second.
    pub chattering: f64,
}

/// Every metric of docs/model.md#metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub window_start: f64,
    pub window_end: f64,
    pub samples: usize,
    /// RMS of the 3-D position error.
    pub position_rmse: f64,
    pub position_max: f64,
    /// Largest norm of the attitude error (φ, θ, ψ) [rad], the counterpart of
    /// `position_max` for the attitude RMSE of [`crate::compare::primary_metric`]
    /// (the RMS of that norm). Absent from a file written before it: 0.
    #[serde(default)]
    pub attitude_max: f64,
    pub axes: Vec<AxisMetrics>,
    pub controls: Vec<ControlMetrics>,
    /// Seconds (in the window) in which the mixer saturated.
    pub saturation_time: f64,
    pub saturation_fraction: f64,
    /// Every logged value finite.
    pub finite: bool,
}

/// (state column, reference column, unit) per tracked axis.
pub const AXES: [(&str, &str, &str); 6] = [
    ("x", "x_ref", "m"),
    ("y", "y_ref", "m"),
    ("z", "z_ref", "m"),
    ("phi", "phi_ref", "rad"),
    ("theta", "theta_ref", "rad"),
    ("psi", "psi_ref", "rad"),
];

pub(crate) const CONTROLS: [&str; 4] = ["U1", "U2", "U3", "U4"];

/// The index of yaw in [`AXES`]: the one angle that wraps.
const YAW: usize = 5;

/// The tracking error e = y_ref − y of axis `k` of [`AXES`]. The yaw error goes
/// the short way round, wrapped to (−π, π] as every controller takes it: a yaw
/// reference of 4 rad is flown as −2.28 rad, at no error. Roll and pitch stay
/// within the tilt limit and are not wrapped.
#[inline]
pub fn axis_error(k: usize, reference: f64, y: f64) -> f64 {
    let e = reference - y;
    if k == YAW {
        crate::controller::wrap_angle(e)
    } else {
        e
    }
}

/// Settling band: 2 % of the reference's range on that axis, at least 2 % of one
/// unit (1 m or 1 rad) so that a constant reference still has a band.
pub fn settling_band(reference: &[f64]) -> f64 {
    let (lo, hi) = reference
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    0.02 * (hi - lo).max(1.0)
}

/// Compute the metrics over rows with t >= window_start.
pub fn compute(trace: &Trace, window_start: f64) -> Option<Metrics> {
    let t = trace.column("t")?;
    let n = t.len();
    if n < 2 {
        return None;
    }
    let first = t
        .iter()
        .position(|&x| x >= window_start - 1e-12)
        .unwrap_or(n - 1);
    // sample spacing: each row holds until the next one
    let dt: Vec<f64> = (0..n)
        .map(|i| {
            if i + 1 < n {
                t[i + 1] - t[i]
            } else {
                t[i] - t[i - 1]
            }
        })
        .collect();
    let span: f64 = dt[first..].iter().sum();
    let mut axes = Vec::new();
    let mut pos_sq = vec![0.0; n];
    let mut att_sq = vec![0.0; n];
    for (k, (name, rname, unit)) in AXES.iter().enumerate() {
        let (Some(y), Some(r)) = (trace.column(name), trace.column(rname)) else {
            continue;
        };
        let e: Vec<f64> = (0..n).map(|i| axis_error(k, r[i], y[i])).collect();
        let norm_sq = if k < 3 { &mut pos_sq } else { &mut att_sq };
        for i in 0..n {
            norm_sq[i] += e[i] * e[i];
        }
        let mut sq = 0.0;
        let mut abs = 0.0;
        let mut max_abs: f64 = 0.0;
        for i in first..n {
            sq += e[i] * e[i] * dt[i];
            abs += e[i].abs() * dt[i];
            max_abs = max_abs.max(e[i].abs());
        }
        let rmse = (sq / span).sqrt();
        let band = settling_band(&r);
        let settling_time = match e.iter().rposition(|x| x.abs() > band) {
            None => Some(t[0]),
            Some(i) if i + 1 < n => Some(t[i + 1]),
            Some(_) => None,
        };
        let (r0, rf) = (r[0], r[n - 1]);
        let step = rf - r0;
        // step-like only: the reference has come to rest over the last quarter
        let at_rest = r[n - n / 4 - 1..]
            .iter()
            .all(|&v| (v - rf).abs() <= 1e-9 * (1.0 + rf.abs()));
        let overshoot_pct = if at_rest && step.abs() > 1e-6 {
            let beyond = y
                .iter()
                .map(|&v| (v - rf) * step.signum())
                .fold(0.0, f64::max);
            Some(100.0 * beyond / step.abs())
        } else {
            None
        };
        axes.push(AxisMetrics {
            axis: name.to_string(),
            unit: unit.to_string(),
            rmse,
            mvte: abs / span,
            rmsvte: rmse,
            max_abs,
            settling_time,
            overshoot_pct,
        });
    }
    let mut pos = 0.0;
    let mut pos_max: f64 = 0.0;
    let mut att_max: f64 = 0.0;
    for i in first..n {
        pos += pos_sq[i] * dt[i];
        pos_max = pos_max.max(pos_sq[i].sqrt());
        att_max = att_max.max(att_sq[i].sqrt());
    }
    let mut controls = Vec::new();
    for name in CONTROLS {
        let Some(u) = trace.column(name) else {
            continue;
        };
        // `0.0 +`: the sum of no terms is -0.0, which would print as "-0"
        let effort: f64 = 0.0 + (first..n).map(|i| u[i] * u[i] * dt[i]).sum::<f64>();
        let tv: f64 = 0.0 + (first + 1..n).map(|i| (u[i] - u[i - 1]).abs()).sum::<f64>();
        controls.push(ControlMetrics {
            signal: name.to_string(),
            effort,
            chattering: tv / span,
        });
    }
    let saturation_time = 0.0
        + trace
            .column("saturated")
            .map(|s| (first..n).filter(|&i| s[i] > 0.5).map(|i| dt[i]).sum())
            .unwrap_or(0.0);
    Some(Metrics {
        window_start: t[first],
        window_end: t[n - 1] + dt[n - 1],
        samples: n - first,
        position_rmse: (pos / span).sqrt(),
        position_max: pos_max,
        attitude_max: att_max,
        axes,
        controls,
        saturation_time,
        saturation_fraction: saturation_time / span,
        finite: trace.data.iter().all(|v| v.is_finite()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_error_metrics() {
        let mut tr = Trace::new(vec!["t".into(), "x".into(), "x_ref".into(), "U1".into()]);
        for i in 0..100 {
            let u = if i % 2 == 0 { 1.0 } else { -1.0 };
            tr.push(&[i as f64 * 0.1, 0.0, 0.5, u]);
        }
        let m = compute(&tr, 0.0).unwrap();
        let x = &m.axes[0];
        assert!((x.rmse - 0.5).abs() < 1e-12);
        assert!((x.mvte - 0.5).abs() < 1e-12);
        assert_eq!(x.max_abs, 0.5);
        assert_eq!(x.settling_time, None);
        assert!((m.controls[0].effort - 10.0).abs() < 1e-9);
        // 99 jumps of 2 over 10 s
        assert!((m.controls[0].chattering - 19.8).abs() < 1e-9);
    }

    /// A window of one row has no change of a control: its chattering is 0,
    /// not the -0 of an empty sum (printed "-0.0000e0").
    #[test]
    fn a_window_of_one_row_has_no_negative_zero() {
        let mut tr = Trace::new(vec!["t".into(), "x".into(), "x_ref".into(), "U1".into()]);
        tr.push(&[0.0, 0.0, 0.5, 1.0]);
        tr.push(&[0.1, 0.0, 0.5, 1.0]);
        let m = compute(&tr, 0.1).unwrap();
        assert_eq!(m.controls[0].chattering.to_bits(), 0.0f64.to_bits());
    }

    /// The attitude's largest error is the largest norm over φ, θ, ψ, as the
    /// attitude RMSE is the RMS of that norm: with 0.1 rad on each axis both are
    /// 0.1·√3 (the largest per-axis |e|, 0.1, once stood below the RMSE).
    #[test]
    fn attitude_max_is_the_largest_norm() {
        let cols = [
            "t",
            "phi",
            "phi_ref",
            "theta",
            "theta_ref",
            "psi",
            "psi_ref",
        ];
        let mut tr = Trace::new(cols.iter().map(|c| c.to_string()).collect());
        for i in 0..50 {
            tr.push(&[i as f64 * 0.1, 0.0, 0.1, 0.0, -0.1, 0.2, 0.3]);
        }
        let m = compute(&tr, 0.0).unwrap();
        let norm = 0.1 * 3f64.sqrt();
        let (rmse, max) = crate::campaign::judged_error(&m, crate::compare::Focus::Attitude);
        assert!((rmse - norm).abs() < 1e-12, "{rmse}");
        assert!((max - norm).abs() < 1e-12, "{max}");
        assert!((m.attitude_max - norm).abs() < 1e-12);
        assert_eq!(m.position_max, 0.0);
    }
}
