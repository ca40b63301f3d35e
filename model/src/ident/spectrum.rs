//! The data's own frequency response, for comparison with a model's Bode diagram:
//! Welch's averaged cross-spectral estimate Ĥ(ω) = Φ̂_yu(ω)/Φ̂_uu(ω) (Ljung,
//! *System Identification*, 2nd ed., §6.4, the spectral-analysis estimate; Matlab
//! `tfestimate`), and the excitation band, the frequencies at which the input
//! carries power. Outside that band the data says nothing about the system, so a
//! model's Bode diagram is only shown within it.

use nalgebra::Complex;

use super::tf::unwrap_deg;
use serde::{Deserialize, Serialize};

/// Longest Welch segment [samples].
pub const MAX_SEGMENT: usize = 1024;
/// A frequency belongs to the excitation band when the input's power there is at
/// least this share of its peak (−20 dB).
pub const BAND_THRESHOLD: f64 = 0.01;

/// One frequency of the estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpectralPoint {
    /// Angular frequency [rad/s].
    pub w: f64,
    pub mag_db: f64,
    pub phase_deg: f64,
    /// Input power Φ̂_uu relative to its peak (1 = the peak).
    pub input_power: f64,
    /// Magnitude-squared coherence |Φ̂_yu|²/(Φ̂_uu Φ̂_yy) in [0, 1].
    pub coherence: f64,
}

/// Welch estimate of the frequency response from u to y.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpectralEstimate {
    pub segment: usize,
    pub segments: usize,
    /// Bins 1..=segment/2 (DC left out).
    pub points: Vec<SpectralPoint>,
    /// [lowest, highest] frequency [rad/s] with input power ≥ BAND_THRESHOLD of its peak.
    pub band: Option<(f64, f64)>,
}

impl SpectralEstimate {
    /// The points inside the excitation band with input power above the threshold.
    pub fn excited(&self) -> impl Iterator<Item = &SpectralPoint> {
        self.points
            .iter()
            .filter(|p| p.input_power >= BAND_THRESHOLD)
    }
}

/// Welch's method: Hann-windowed segments of `min(n, MAX_SEGMENT)` samples with half
/// overlap, each detrended to zero mean; Ĥ = Σ Y U* / Σ |U|².
pub fn welch_frf(u: &[f64], y: &[f64], ts: f64) -> SpectralEstimate {
    let n = u.len().min(y.len());
    let l = n.min(MAX_SEGMENT);
    if l < 4 || ts.is_nan() || ts <= 0.0 {
        return SpectralEstimate {
            segment: l,
            segments: 0,
            points: Vec::new(),
            band: None,
        };
    }
    let hop = (l / 2).max(1);
    let window: Vec<f64> = (0..l)
        .map(|k| 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / l as f64).cos())
        .collect();
    let bins = l / 2;
    let twiddle: Vec<Complex<f64>> = (0..l)
        .map(|k| Complex::from_polar(1.0, -std::f64::consts::TAU * k as f64 / l as f64))
        .collect();
    let mut suu = vec![0.0; bins + 1];
    let mut syy = vec![0.0; bins + 1];
    let mut syu = vec![Complex::new(0.0, 0.0); bins + 1];
    let mut segments = 0;
    let mut start = 0;
    while start + l <= n {
        let seg = |x: &[f64]| -> Vec<f64> {
            let s = &x[start..start + l];
            let m = s.iter().sum::<f64>() / l as f64;
            s.iter().zip(&window).map(|(v, w)| (v - m) * w).collect()
        };
        let (us, ys) = (seg(u), seg(y));
        for k in 1..=bins {
            let (mut uk, mut yk) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
            for (i, (a, b)) in us.iter().zip(&ys).enumerate() {
                let t = twiddle[(i * k) % l];
                uk += t * *a;
                yk += t * *b;
            }
            suu[k] += uk.norm_sqr();
            syy[k] += yk.norm_sqr();
            syu[k] += yk * uk.conj();
        }
        segments += 1;
        start += hop;
    }
    let peak = suu[1..].iter().cloned().fold(0.0, f64::max);
    let mut points = Vec::with_capacity(bins);
    let mut prev_phase: Option<f64> = None;
    for k in 1..=bins {
        let w = std::f64::consts::TAU * k as f64 / (l as f64 * ts);
        let h = if suu[k] > 0.0 {
            syu[k] / suu[k]
        } else {
            Complex::new(f64::NAN, f64::NAN)
        };
        let ph = unwrap_deg(&mut prev_phase, h.arg().to_degrees());
        let coh = if suu[k] > 0.0 && syy[k] > 0.0 {
            (syu[k].norm_sqr() / (suu[k] * syy[k])).clamp(0.0, 1.0)
        } else {
            0.0
        };
        points.push(SpectralPoint {
            w,
            mag_db: 20.0 * h.norm().max(1e-300).log10(),
            phase_deg: ph,
            input_power: if peak > 0.0 { suu[k] / peak } else { 0.0 },
            coherence: coh,
        });
    }
    let mut est = SpectralEstimate {
        segment: l,
        segments,
        points,
        band: None,
    };
    let (lo, hi) = est
        .excited()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.w), b.max(p.w))
        });
    if lo.is_finite() {
        est.band = Some((lo, hi));
    }
    est
}

/// Multiply the estimate by the frequency response of a fixed factor `f(ω)` (for an
/// integrating output: the estimate of the increments times z/(z − 1)).
pub fn scale_by(est: &mut SpectralEstimate, f: impl Fn(f64) -> Complex<f64>) {
    let mut prev_phase: Option<f64> = None;
    for p in &mut est.points {
        let h = Complex::from_polar(10f64.powf(p.mag_db / 20.0), p.phase_deg.to_radians()) * f(p.w);
        p.mag_db = 20.0 * h.norm().max(1e-300).log10();
        p.phase_deg = unwrap_deg(&mut prev_phase, h.arg().to_degrees());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::signals::multisine;
    use crate::ident::tf::DiscreteTf;

    #[test]
    fn recovers_a_known_filter_within_the_excited_band() {
        // y(k) = 0.5 y(k−1) + u(k−1): H(z) = 1/(z − 0.5)
        let ts = 0.1;
        let u = multisine(2000, ts, 12, 0.05, 2.0, 1.0, 0.0, 7);
        let mut y = vec![0.0; u.len()];
        for k in 1..u.len() {
            y[k] = 0.5 * y[k - 1] + u[k - 1];
        }
        let tf = DiscreteTf {
            num: vec![0.0, 1.0],
            den: vec![1.0, -0.5],
            ts,
        };
        let est = welch_frf(&u, &y, ts);
        let (lo, hi) = est.band.expect("excited");
        let tau = std::f64::consts::TAU;
        // the Hann window leaks the edge lines about one bin (0.06 rad/s) outwards
        assert!(
            lo >= 0.7 * tau * 0.05 && hi <= 1.1 * tau * 2.0,
            "band {lo}..{hi}"
        );
        let mut n = 0;
        for p in est.excited() {
            let h = tf.response_at(p.w);
            let db = 20.0 * h.norm().log10();
            assert!(
                (p.mag_db - db).abs() < 0.5,
                "{} rad/s: {} vs {db}",
                p.w,
                p.mag_db
            );
            n += 1;
        }
        assert!(n >= 10, "{n} excited bins");
    }
}
