//! Transfer functions: discrete (from ARX), continuous (Tustin inverse), poles and
//! zeros, step and frequency response (seed 003 ch. 4: "Discrete/Continuous transfer
//! function thus obtained", Fig. 4.1 step response, Fig. 4.2 frequency response,
//! Fig. 4.4 poles & zeroes).
//!
//! Polynomials are `Vec<f64>` of coefficients in DESCENDING powers (z or s).

use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

/// A complex number for serialisation (poles, zeros).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cplx {
    pub re: f64,
    pub im: f64,
}

impl From<Complex<f64>> for Cplx {
    fn from(c: Complex<f64>) -> Self {
        Self { re: c.re, im: c.im }
    }
}

/// Evaluate a descending-power polynomial at a complex point (Horner).
pub fn polyval(p: &[f64], z: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| {
        acc * z + Complex::new(c, 0.0)
    })
}

/// Multiply two descending-power polynomials.
pub fn polymul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return vec![];
    }
    let mut r = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

/// Strip leading coefficients that are zero relative to the largest one.
pub fn strip_leading(p: &[f64], rel_tol: f64) -> Vec<f64> {
    let m = p.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let first = p.iter().position(|v| v.abs() > rel_tol * m);
    match first {
        Some(i) => p[i..].to_vec(),
        None => vec![],
    }
}

/// Roots of a descending-power polynomial: eigenvalues of its companion matrix
/// (nalgebra real Schur form). Exact zeros at the origin (trailing zero coefficients)
/// are returned exactly.
pub fn roots(p: &[f64]) -> Vec<Complex<f64>> {
    let p = strip_leading(p, 1e-14);
    if p.len() < 2 {
        return vec![];
    }
    let mut out = Vec::new();
    let mut end = p.len();
    while end > 1 && p[end - 1] == 0.0 {
        out.push(Complex::new(0.0, 0.0));
        end -= 1;
    }
    let q = &p[..end];
    let n = q.len() - 1;
    if n == 0 {
        return out;
    }
    if n == 1 {
        out.push(Complex::new(-q[1] / q[0], 0.0));
        return out;
    }
    let mut c = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        c[(0, j)] = -q[j + 1] / q[0];
    }
    for i in 1..n {
        c[(i, i - 1)] = 1.0;
    }
    let ev = c.complex_eigenvalues();
    out.extend(ev.iter().copied());
    out.sort_by(|a, b| {
        b.norm()
            .partial_cmp(&a.norm())
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(b.im.partial_cmp(&a.im).unwrap_or(std::cmp::Ordering::Equal))
    });
    out
}

/// Phase unwrapping along a frequency axis: `ph` [deg] moved by whole turns to within
/// 180° of the previous finite phase, which it then becomes (a non-finite phase is
/// returned as it is and not remembered).
pub fn unwrap_deg(prev: &mut Option<f64>, mut ph: f64) -> f64 {
    if !ph.is_finite() {
        return ph;
    }
    if let Some(p) = *prev {
        while ph - p > 180.0 {
            ph -= 360.0;
        }
        while ph - p < -180.0 {
            ph += 360.0;
        }
    }
    *prev = Some(ph);
    ph
}

/// Discrete-time transfer function H(z) = num(z)/den(z), descending powers of z,
/// `den[0] = 1`, sampling time `ts`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscreteTf {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    pub ts: f64,
}

/// Continuous-time transfer function H(s) = num(s)/den(s), descending powers of s,
/// denominator monic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContinuousTf {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
}

/// One point of a Bode diagram.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodePoint {
    /// Angular frequency [rad/s].
    pub w: f64,
    pub mag_db: f64,
    /// Unwrapped phase [deg].
    pub phase_deg: f64,
}

impl DiscreteTf {
    /// From the ARX polynomials of seed 003 §5.1 (docs/model.md#identification) in Matlab's convention
    /// A(q) y = B(q) u, A = 1 + a1 q⁻¹ + … + a_na q⁻ⁿᵃ,
    /// B = q⁻ⁿᵏ (b1 + b2 q⁻¹ + … + b_nb q⁻⁽ⁿᵇ⁻¹⁾). Multiplying by zⁿ, n = max(na, nk+nb−1),
    /// gives the positive-power form.
    pub fn from_arx(a: &[f64], b: &[f64], nk: usize, ts: f64) -> Self {
        let na = a.len();
        let nb = b.len();
        let n = na.max(nk + nb.max(1) - 1);
        let mut den = vec![0.0; n + 1];
        den[0] = 1.0;
        for (i, &ai) in a.iter().enumerate() {
            den[i + 1] = ai;
        }
        let mut num = vec![0.0; n + 1];
        for (j, &bj) in b.iter().enumerate() {
            num[nk + j] = bj;
        }
        Self { num, den, ts }
    }

    pub fn poles(&self) -> Vec<Complex<f64>> {
        roots(&self.den)
    }

    pub fn zeros(&self) -> Vec<Complex<f64>> {
        roots(&self.num)
    }

    /// Static gain H(1).
    pub fn dc_gain(&self) -> f64 {
        let n: f64 = self.num.iter().sum();
        let d: f64 = self.den.iter().sum();
        n / d
    }

    /// Unit step response, `n` samples (the system at rest before k = 0).
    pub fn step_response(&self, n: usize) -> Vec<f64> {
        let u = vec![1.0; n];
        self.simulate(&u)
    }

    /// Simulate from rest: y(k) = Σ num[i] u(k−i+d) − Σ den[i] y(k−i) with both
    /// polynomials read in powers of z⁻¹ after dividing by zⁿ.
    pub fn simulate(&self, u: &[f64]) -> Vec<f64> {
        let n = self.den.len() - 1;
        let mut y = vec![0.0; u.len()];
        for k in 0..u.len() {
            let mut acc = 0.0;
            for i in 0..=n {
                if k >= i {
                    acc += self.num[i] * u[k - i];
                    if i > 0 {
                        acc -= self.den[i] * y[k - i];
                    }
                }
            }
            y[k] = acc / self.den[0];
        }
        y
    }

    /// Frequency response H(e^{jωTs}) on `n` log-spaced ω from `w_min` to the Nyquist
    /// frequency π/Ts; phase unwrapped.
    pub fn bode(&self, w_min: f64, n: usize) -> Vec<BodePoint> {
        self.bode_between(w_min, std::f64::consts::PI / self.ts, n)
    }

    /// H(e^{jωTs}) at the angular frequency `w` [rad/s].
    pub fn response_at(&self, w: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, w * self.ts);
        polyval(&self.num, z) / polyval(&self.den, z)
    }

    /// Frequency response on `n` log-spaced ω from `w_min` to `w_max`; phase unwrapped.
    pub fn bode_between(&self, w_min: f64, w_max: f64, n: usize) -> Vec<BodePoint> {
        let n = n.max(2);
        let mut out: Vec<BodePoint> = Vec::with_capacity(n);
        let mut prev_phase: Option<f64> = None;
        for i in 0..n {
            let w = w_min * (w_max / w_min).powf(i as f64 / (n - 1) as f64);
            let h = self.response_at(w);
            let ph = unwrap_deg(&mut prev_phase, h.arg().to_degrees());
            out.push(BodePoint {
                w,
                mag_db: 20.0 * h.norm().max(1e-300).log10(),
                phase_deg: ph,
            });
        }
        out
    }

    /// Continuous-time equivalent by the inverse Tustin (bilinear) map
    /// z = (1 + s Ts/2)/(1 − s Ts/2), i.e. Matlab `d2c(sys, 'tustin')`.
    ///
    /// Named choice (docs/model.md#identification, continuous model): Tustin rather than the
    /// matrix-logarithm ZOH inverse, because it is defined for every discrete model
    /// (poles at z = 0 from the input delay map to s = −2/Ts; a ZOH inverse has no
    /// finite image for them, and negative real poles have no real logarithm). The
    /// exact ZOH images of the poles, s = ln(z)/Ts, are given by [`Self::zoh_poles`].
    pub fn to_continuous_tustin(&self) -> ContinuousTf {
        let n = self.den.len() - 1;
        let h = self.ts / 2.0;
        let plus = [h, 1.0]; // 1 + s Ts/2
        let minus = [-h, 1.0]; // 1 − s Ts/2
        let map = |p: &[f64]| -> Vec<f64> {
            let mut acc = vec![0.0; n + 1];
            for (k, &c) in p.iter().enumerate() {
                if c == 0.0 {
                    continue;
                }
                // term c z^{n−k} → c (1+sT/2)^{n−k} (1−sT/2)^k
                let mut t = vec![c];
                for _ in 0..(n - k) {
                    t = polymul(&t, &plus);
                }
                for _ in 0..k {
                    t = polymul(&t, &minus);
                }
                let off = acc.len() - t.len();
                for (i, v) in t.iter().enumerate() {
                    acc[off + i] += v;
                }
            }
            acc
        };
        let num = map(&self.num);
        let den = strip_leading(&map(&self.den), 1e-12);
        let lead = den.first().copied().unwrap_or(1.0);
        let num = strip_leading(&num, 1e-12)
            .iter()
            .map(|v| v / lead)
            .collect::<Vec<_>>();
        let den = den.iter().map(|v| v / lead).collect();
        ContinuousTf { num, den }
    }

    /// Exact ZOH images of the discrete poles, s = ln(z)/Ts (poles at z = 0 omitted).
    pub fn zoh_poles(&self) -> Vec<Complex<f64>> {
        self.poles()
            .into_iter()
            .filter(|z| z.norm() > 1e-12)
            .map(|z| z.ln() / self.ts)
            .collect()
    }
}

impl ContinuousTf {
    pub fn poles(&self) -> Vec<Complex<f64>> {
        roots(&self.den)
    }
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        roots(&self.num)
    }
    /// Static gain H(0).
    pub fn dc_gain(&self) -> f64 {
        let n = self.num.last().copied().unwrap_or(0.0);
        let d = self.den.last().copied().unwrap_or(0.0);
        n / d
    }
    /// Frequency response H(jω).
    pub fn eval(&self, w: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w);
        polyval(&self.num, s) / polyval(&self.den, s)
    }
}

/// Format a descending-power polynomial for display, e.g. "0.1 z^2 - 0.3 z + 1".
pub fn poly_to_string(p: &[f64], var: &str) -> String {
    let n = p.len();
    let mut s = String::new();
    for (i, &c) in p.iter().enumerate() {
        if c == 0.0 {
            continue;
        }
        let pow = n - 1 - i;
        let mag = c.abs();
        if s.is_empty() {
            if c < 0.0 {
                s.push('-');
            }
        } else {
            s.push_str(if c < 0.0 { " - " } else { " + " });
        }
        s.push_str(&format!("{mag:.4e}"));
        match pow {
            0 => {}
            1 => s.push_str(&format!(" {var}")),
            _ => s.push_str(&format!(" {var}^{pow}")),
        }
    }
    if s.is_empty() {
        s.push('0');
    }
    s
}
