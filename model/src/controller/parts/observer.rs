//! High-gain observer (seed 002 §III, output feedback for the position loop; ref.
//! [47] Esfandiari–Khalil): from a measured position y and the known commanded
//! acceleration u it estimates (y, ẏ):
//!   x̂̇1 = x̂2 + (α1/ε)(y − x̂1),   x̂̇2 = u + (α2/ε²)(y − x̂1).

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HighGainObserver {
    pub alpha1: f64,
    pub alpha2: f64,
    pub eps: f64,
    pub x1: f64,
    pub x2: f64,
    initialised: bool,
}

impl HighGainObserver {
    /// α1 = 2, α2 = 1 put both observer poles at −1/ε.
    pub fn new(eps: f64) -> Self {
        HighGainObserver {
            alpha1: 2.0,
            alpha2: 1.0,
            eps,
            x1: 0.0,
            x2: 0.0,
            initialised: false,
        }
    }

    /// Advance by `dt` with measurement `y` and known input `u` (held); the
    /// linear error dynamics are integrated in `n` explicit substeps so that
    /// dt/ε may exceed the Euler limit. Returns (ŷ, ẏ̂) before the step.
    pub fn update(&mut self, y: f64, u: f64, dt: f64) -> (f64, f64) {
        if !self.initialised {
            self.x1 = y;
            self.x2 = 0.0;
            self.initialised = true;
        }
        let out = (self.x1, self.x2);
        let n = ((dt / self.eps) * 10.0).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let (l1, l2) = (self.alpha1 / self.eps, self.alpha2 / (self.eps * self.eps));
        for _ in 0..n {
            let e = y - self.x1;
            let d1 = self.x2 + l1 * e;
            let d2 = u + l2 * e;
            self.x1 += h * d1;
            self.x2 += h * d2;
        }
        out
    }

    pub fn reset(&mut self) {
        self.initialised = false;
        self.x1 = 0.0;
        self.x2 = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_on_a_sinusoid() {
        // y = sin t + 0.5, ẏ = cos t; start with a wrong velocity estimate (0 vs 1)
        let mut o = HighGainObserver::new(0.02);
        let dt = 1e-3;
        let mut worst_late: f64 = 0.0;
        for k in 0..5000 {
            let t = k as f64 * dt;
            let (_, v) = o.update(t.sin() + 0.5, -t.sin(), dt);
            if t > 0.5 {
                worst_late = worst_late.max((v - t.cos()).abs());
            }
        }
        assert!(worst_late < 1e-2, "{worst_late}");
        // without the model input the error is O(ε²·|ÿ|)
        let mut o = HighGainObserver::new(0.02);
        let mut worst: f64 = 0.0;
        for k in 0..5000 {
            let t = k as f64 * dt;
            let (_, v) = o.update(t.sin(), 0.0, dt);
            if t > 0.5 {
                worst = worst.max((v - t.cos()).abs());
            }
        }
        assert!(worst < 0.05, "{worst}");
    }
}
