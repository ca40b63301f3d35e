//! Gaussian RBF hidden layer (seed 001 §2 eq. 3: G(a_i, b_i, x) = exp(−‖x − a_i‖²/b_i²)),
//! drawn at random from the seed and then frozen for the ELM; the BP baseline
//! starts from the same draw and trains it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfLayer {
    pub inputs: usize,
    /// Centres a_i, row-major (hidden × inputs).
    pub centers: Vec<f64>,
    /// Impact factors (widths) b_i.
    pub widths: Vec<f64>,
}

impl RbfLayer {
    /// `hidden` nodes with centres uniform in [−c, c]^inputs and widths uniform in
    /// [w_lo, w_hi] (seed 001 §5.1: "generated in an interval"; values lost, ours).
    pub fn random(inputs: usize, hidden: usize, c: f64, w_lo: f64, w_hi: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let centers = (0..inputs * hidden)
            .map(|_| c * rng.gen_range(-1.0..=1.0))
            .collect();
        let widths = (0..hidden).map(|_| rng.gen_range(w_lo..=w_hi)).collect();
        RbfLayer {
            inputs,
            centers,
            widths,
        }
    }

    pub fn hidden(&self) -> usize {
        self.widths.len()
    }

    /// h(x) (seed 001 eq. 3); writes `out` (len hidden).
    pub fn eval(&self, x: &[f64], out: &mut [f64]) {
        let n = self.inputs;
        for (j, o) in out.iter_mut().enumerate() {
            let c = &self.centers[j * n..(j + 1) * n];
            let d2: f64 = x.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
            let w = self.widths[j];
            *o = (-d2 / (w * w)).exp();
        }
    }

    /// One back-propagation step on the hidden parameters for an output
    /// y = βᵀh and an error signal `err` (gradient of ½err² with ∂err/∂y = 1):
    /// a_j -= rate·err·β_j ∂h_j/∂a_j, b_j -= rate·err·β_j ∂h_j/∂b_j.
    pub fn backprop(
        &mut self,
        x: &[f64],
        h: &[f64],
        beta: &[f64],
        err: f64,
        rate: f64,
        w_min: f64,
    ) {
        let n = self.inputs;
        for j in 0..self.hidden() {
            let w = self.widths[j];
            let c = &mut self.centers[j * n..(j + 1) * n];
            let mut d2 = 0.0;
            let g = err * beta[j] * h[j];
            for (ci, xi) in c.iter_mut().zip(x) {
                let d = xi - *ci;
                d2 += d * d;
                // ∂h/∂a = h · 2(x − a)/b²
                *ci -= rate * g * 2.0 * d / (w * w);
            }
            // ∂h/∂b = h · 2‖x − a‖²/b³
            self.widths[j] = (w - rate * g * 2.0 * d2 / (w * w * w)).max(w_min);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_bounded() {
        let a = RbfLayer::random(4, 10, 1.0, 0.5, 2.0, 7);
        let b = RbfLayer::random(4, 10, 1.0, 0.5, 2.0, 7);
        assert_eq!(a, b);
        let mut h = vec![0.0; 10];
        a.eval(&[0.1, -0.2, 0.3, 0.0], &mut h);
        assert!(h.iter().all(|&v| v > 0.0 && v <= 1.0));
    }
}
