//! The NARX network (docs/model.md#identification; seed 003 §5.2): structure, scaling, the forward pass
//! with its derivatives, free-run simulation and the settling test.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NarxStructure {
    pub ny: usize,
    pub nu: usize,
    pub nk: usize,
}

impl NarxStructure {
    /// Seed 003 §5.2: y(k+2) = f(y(k+1), y(k), u(k+1), u(k)).
    pub const SEED: Self = Self {
        ny: 2,
        nu: 2,
        nk: 1,
    };
    pub fn n_inputs(&self) -> usize {
        self.ny + self.nu
    }
    /// First index with a complete regressor.
    pub fn start(&self) -> usize {
        self.ny.max(self.nk + self.nu.max(1) - 1)
    }
}

/// Affine scaling of input and output to zero mean, unit standard deviation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    pub u_mean: f64,
    pub u_std: f64,
    pub y_mean: f64,
    pub y_std: f64,
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len().max(1) as f64;
    let m = x.iter().sum::<f64>() / n;
    let s = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt();
    (m, if s > 1e-12 { s } else { 1.0 })
}

/// A NARX network. `hidden = 0` is the seed's single linear neuron.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxNet {
    pub structure: NarxStructure,
    pub hidden: usize,
    /// Parameters: linear neuron `[w_1..w_n, b]`; tanh layer
    /// `[W (hidden × n, row-major), b1 (hidden), w2 (hidden), b2]`.
    pub theta: Vec<f64>,
    pub scaling: Scaling,
}

/// Number of parameters of a network with `n_in` inputs and `hidden` tanh neurons.
pub fn n_params(n_in: usize, hidden: usize) -> usize {
    if hidden == 0 {
        n_in + 1
    } else {
        hidden * n_in + 2 * hidden + 1
    }
}

/// The hidden layer's tanh outputs for one regressor: computed, computed and kept, or
/// reused from a pass with the same θ and regressor (the same values bit for bit:
/// the Jacobian pass of Levenberg–Marquardt follows a residual pass at its θ).
pub(super) enum Hidden<'a> {
    Compute,
    Keep(&'a mut [f64]),
    Reuse(&'a [f64]),
}

/// Network output for regressor `x`; optionally fills ∂f/∂θ and ∂f/∂x.
pub(super) fn forward(
    theta: &[f64],
    hidden: usize,
    x: &[f64],
    mut act: Hidden,
    mut d_theta: Option<&mut [f64]>,
    mut d_x: Option<&mut [f64]>,
) -> f64 {
    let n = x.len();
    if hidden == 0 {
        let mut out = theta[n];
        for i in 0..n {
            out += theta[i] * x[i];
        }
        if let Some(g) = d_theta.as_deref_mut() {
            g[..n].copy_from_slice(x);
            g[n] = 1.0;
        }
        if let Some(g) = d_x.as_deref_mut() {
            g.copy_from_slice(&theta[..n]);
        }
        return out;
    }
    let (w, rest) = theta.split_at(hidden * n);
    let (b1, rest) = rest.split_at(hidden);
    let (w2, b2) = rest.split_at(hidden);
    let mut out = b2[0];
    if let Some(g) = d_x.as_deref_mut() {
        g.iter_mut().for_each(|v| *v = 0.0);
    }
    for j in 0..hidden {
        let row = &w[j * n..(j + 1) * n];
        let h = match &mut act {
            Hidden::Reuse(kept) => kept[j],
            _ => (b1[j] + row.iter().zip(x).map(|(p, q)| p * q).sum::<f64>()).tanh(),
        };
        if let Hidden::Keep(kept) = &mut act {
            kept[j] = h;
        }
        out += w2[j] * h;
        let dh = w2[j] * (1.0 - h * h);
        if let Some(g) = d_theta.as_deref_mut() {
            for i in 0..n {
                g[j * n + i] = dh * x[i];
            }
            g[hidden * n + j] = dh;
            g[hidden * n + hidden + j] = h;
        }
        if let Some(g) = d_x.as_deref_mut() {
            for i in 0..n {
                g[i] += dh * row[i];
            }
        }
    }
    if let Some(g) = d_theta {
        g[hidden * n + 2 * hidden] = 1.0;
    }
    out
}

/// Regressor at time k from (scaled) output history `y` and input `u`.
pub(super) fn regressor(s: &NarxStructure, k: usize, y: &[f64], u: &[f64], x: &mut [f64]) {
    for i in 0..s.ny {
        x[i] = y[k - 1 - i];
    }
    for j in 0..s.nu {
        x[s.ny + j] = u[k - s.nk - j];
    }
}

/// Divergence guard for free-run simulation in scaled units.
pub(super) const DIVERGED: f64 = 1e6;

/// Free run in scaled units: ŷ(k) for k ∈ [k0, yh.len()) from the outputs already in
/// `yh` before k0. Stops at the first sample that leaves the divergence guard and
/// returns its index. With `keep`, the hidden outputs of sample k0 + i go to
/// `keep[i·hidden..]`.
pub(super) fn free_run(
    theta: &[f64],
    hidden: usize,
    s: &NarxStructure,
    u: &[f64],
    yh: &mut [f64],
    k0: usize,
    mut keep: Option<&mut [f64]>,
) -> Result<(), usize> {
    let mut x = vec![0.0; s.n_inputs()];
    for k in k0..yh.len() {
        regressor(s, k, yh, u, &mut x);
        let act = match keep.as_deref_mut() {
            Some(kept) => Hidden::Keep(&mut kept[(k - k0) * hidden..]),
            None => Hidden::Compute,
        };
        let v = forward(theta, hidden, &x, act, None, None);
        if !v.is_finite() || v.abs() > DIVERGED {
            return Err(k);
        }
        yh[k] = v;
    }
    Ok(())
}

/// Free-run simulation in scaled units over k ∈ [k0, k1): outputs for k < k0 are taken
/// from `y_init`. Returns ŷ for k ∈ [0, k1) (copies of `y_init` before k0), or `None` if
/// it diverges.
pub(super) fn simulate_scaled(
    theta: &[f64],
    hidden: usize,
    s: &NarxStructure,
    u: &[f64],
    y_init: &[f64],
    k0: usize,
    k1: usize,
) -> Option<Vec<f64>> {
    let mut yh = vec![0.0; k1];
    yh[..k0].copy_from_slice(&y_init[..k0]);
    free_run(theta, hidden, s, u, &mut yh, k0, None).ok()?;
    Some(yh)
}

/// Settling test (option `NarxConfig::require_settling`, on by default; the plant is
/// asymptotically stable at the operating point, and for an integrating output its
/// increments are): a trained network passes if its free run settles to an equilibrium
/// for constant inputs at the mean and at ±1 standard deviation of the training input. It is run `SETTLE_STEPS` samples from the mean
/// output and must stay within `SETTLE_TOL` (scaled units, i.e. relative to the output
/// standard deviation) over the last `SETTLE_WINDOW` samples. This uses no measured
/// data: it flags networks with a self-sustained oscillation or a diverging free run,
/// which a lightly damped plant never shows. The result is recorded for every candidate
/// (`NarxCandidate::settles`). (The pitch's own decay time is ≈ 23 s,
/// 230 samples at Ts = 0.1 s, hence the long run.)
pub const SETTLE_STEPS: usize = 3000;
pub const SETTLE_WINDOW: usize = 300;
pub const SETTLE_TOL: f64 = 1e-3;

pub(super) fn settles(theta: &[f64], hidden: usize, s: &NarxStructure) -> bool {
    let k0 = s.start();
    let init = vec![0.0; k0];
    [-1.0, 0.0, 1.0].iter().all(|&c| {
        let u = vec![c; SETTLE_STEPS];
        match simulate_scaled(theta, hidden, s, &u, &init, k0, SETTLE_STEPS) {
            None => false,
            Some(y) => {
                let w = &y[SETTLE_STEPS - SETTLE_WINDOW..];
                let lo = w.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = w.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                hi - lo < SETTLE_TOL
            }
        }
    })
}

impl Scaling {
    /// Training statistics of an estimation record: mean and standard deviation of each
    /// signal (a constant signal keeps unit scale).
    pub(super) fn of(u: &[f64], y: &[f64]) -> Self {
        let (u_mean, u_std) = mean_std(u);
        let (y_mean, y_std) = mean_std(y);
        Self {
            u_mean,
            u_std,
            y_mean,
            y_std,
        }
    }
    pub(super) fn scale_u(&self, u: &[f64]) -> Vec<f64> {
        u.iter().map(|v| (v - self.u_mean) / self.u_std).collect()
    }
    pub(super) fn scale_y(&self, y: &[f64]) -> Vec<f64> {
        y.iter().map(|v| (v - self.y_mean) / self.y_std).collect()
    }
    fn unscale_y(&self, y: &[f64]) -> Vec<f64> {
        y.iter().map(|v| v * self.y_std + self.y_mean).collect()
    }
}

impl NarxNet {
    /// Free-run simulation in original units; the first `structure.start()` outputs
    /// are initial conditions from `y0`. A diverging simulation is returned as NaN from
    /// the point of divergence on.
    pub fn simulate(&self, u: &[f64], y0: &[f64]) -> Vec<f64> {
        let s = self.structure;
        let k0 = s.start().min(u.len());
        let un = self.scaling.scale_u(u);
        let mut yh = vec![0.0; u.len()];
        for (k, v) in yh[..k0].iter_mut().enumerate() {
            *v = (y0.get(k).copied().unwrap_or(self.scaling.y_mean) - self.scaling.y_mean)
                / self.scaling.y_std;
        }
        if let Err(k) = free_run(&self.theta, self.hidden, &s, &un, &mut yh, k0, None) {
            yh[k..].iter_mut().for_each(|v| *v = f64::NAN);
        }
        self.scaling.unscale_y(&yh)
    }

    /// One-step-ahead prediction with measured past outputs (series-parallel); the
    /// first `structure.start()` samples are copied from y.
    pub fn predict(&self, u: &[f64], y: &[f64]) -> Vec<f64> {
        let s = self.structure;
        let un = self.scaling.scale_u(u);
        let yn = self.scaling.scale_y(y);
        let mut out = yn.clone();
        let mut x = vec![0.0; s.n_inputs()];
        for (k, o) in out.iter_mut().enumerate().skip(s.start()) {
            regressor(&s, k, &yn, &un, &mut x);
            *o = forward(&self.theta, self.hidden, &x, Hidden::Compute, None, None);
        }
        self.scaling.unscale_y(&out)
    }
}
