//! Dryden turbulence, low-altitude form of MIL-F-8785C / MIL-HDBK-1797, with an
//! exact discretization.
//!
//! Scale lengths and intensities from the altitude h (in feet, h < 1000 ft):
//! L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
//! σ_w = 0.1 W20, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4,
//! where W20 is the mean wind at 20 ft (6.1 m): 15 kt light, 30 kt moderate,
//! 45 kt severe. (MIL-HDBK-1797 writes the lateral and vertical filters with
//! 2 L_v = L_u and 2 L_w = h; with its 2L form this is the same spectrum.)
//!
//! Shaping filters (T = L / V, V the airspeed):
//! H_u(s) ∝ 1 / (1 + T_u s), H_v(s), H_w(s) ∝ (1 + √3 T s) / (1 + T s)².
//!
//! Discretization. Each filter is written as a Gauss–Markov state whose
//! stationary covariance P does not depend on T (u: unit variance; v, w: the
//! cascade z1' = −z1/T + √(2/T) n, z2' = (z1 − z2)/T, P = [[1, ½], [½, ½]],
//! output (√3 z1 + (1 − √3) z2)/√2 of unit variance, which is exactly
//! (1 + √3 T s)/(1 + T s)² times a constant). Over a step h the transition is
//! Φ = e^{Ah} in closed form and the discrete noise covariance is
//! Q_d = P − Φ P Φᵀ, which is exactly what Van Loan's integral gives for a
//! stationary process. So the sampled process has exactly the continuous
//! spectrum's autocorrelation at the sample times and exactly the variance σ²,
//! whatever the step. A changing airspeed changes T step by step; the marginal
//! variance stays σ² because P does not depend on T.
//!
//! The model assumes turbulence that is small against the airspeed; a hovering
//! rotorcraft breaks that, so the airspeed is floored (`min_airspeed`, 1 m/s by
//! default).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const FT: f64 = 0.3048;
/// One knot in m/s.
pub const KNOT: f64 = 0.514_444_444_444_444_4;

/// Scale lengths [m] and intensities [m/s] at altitude `altitude_m` for the
/// wind at 20 ft `w20` [m/s]: (L_u = L_v, L_w, σ_u = σ_v, σ_w).
pub fn low_altitude(altitude_m: f64, w20: f64) -> (f64, f64, f64, f64) {
    let h = altitude_m / FT;
    let k = 0.177 + 0.000823 * h;
    let l_w = h * FT;
    let l_u = h / k.powf(1.2) * FT;
    let sigma_w = 0.1 * w20;
    let sigma_u = sigma_w / k.powf(0.4);
    (l_u, l_w, sigma_u, sigma_w)
}

/// Unit-variance first-order (u) filter state.
#[derive(Clone, Debug)]
struct FirstOrder {
    x: f64,
}

impl FirstOrder {
    /// x ← a x + √(1 − a²) n, a = e^{−h/T}.
    #[inline]
    fn step(&mut self, mu: f64, n: f64) {
        let a = (-mu).exp();
        let q = -(-2.0 * mu).exp_m1(); // 1 − a², accurate for small mu
        self.x = a * self.x + q.sqrt() * n;
    }
}

/// Second-order (v, w) filter: the cascade state z = (z1, z2).
#[derive(Clone, Debug)]
struct SecondOrder {
    z: [f64; 2],
}

const SQRT3: f64 = 1.732_050_807_568_877_2;

impl SecondOrder {
    #[inline]
    fn output(&self) -> f64 {
        (SQRT3 * self.z[0] + (1.0 - SQRT3) * self.z[1]) * std::f64::consts::FRAC_1_SQRT_2
    }

    /// z ← Φ z + η, Φ = e^{−μ} [[1, 0], [μ, 1]], η ~ N(0, P − Φ P Φᵀ), μ = h/T.
    #[inline]
    fn step(&mut self, mu: f64, n1: f64, n2: f64) {
        let e = (-mu).exp();
        let one_m_e2 = -(-2.0 * mu).exp_m1();
        let e2 = 1.0 - one_m_e2;
        // Q_d = P − e² [[1, μ + ½], [μ + ½, μ² + μ + ½]]
        let q11 = one_m_e2;
        let q12 = 0.5 * one_m_e2 - e2 * mu;
        let q22 = 0.5 * one_m_e2 - e2 * mu * (1.0 + mu);
        // Cholesky of the 2×2 covariance
        let l11 = q11.sqrt();
        let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        let z1 = e * self.z[0];
        let z2 = e * (mu * self.z[0] + self.z[1]);
        self.z = [z1 + l11 * n1, z2 + l21 * n1 + l22 * n2];
    }
}

/// The running turbulence of one `dryden` disturbance.
#[derive(Clone, Debug)]
pub struct DrydenState {
    rng: ChaCha8Rng,
    l_u: f64,
    l_w: f64,
    sigma_u: f64,
    sigma_w: f64,
    min_airspeed: f64,
    u: FirstOrder,
    v: SecondOrder,
    w: SecondOrder,
}

impl DrydenState {
    /// Start in the stationary distribution (the gusts are stationary from t = 0).
    pub fn new(altitude_m: f64, w20: f64, min_airspeed: f64, seed: u64) -> Self {
        let (l_u, l_w, sigma_u, sigma_w) = low_altitude(altitude_m, w20);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
        let u = FirstOrder { x: n() };
        // z ~ N(0, P): z1 = n1, z2 = ½ n1 + ½ n2
        let (a, b) = (n(), n());
        let v = SecondOrder {
            z: [a, 0.5 * a + 0.5 * b],
        };
        let (a, b) = (n(), n());
        let w = SecondOrder {
            z: [a, 0.5 * a + 0.5 * b],
        };
        DrydenState {
            rng,
            l_u,
            l_w,
            sigma_u,
            sigma_w,
            min_airspeed,
            u,
            v,
            w,
        }
    }

    /// The gust velocity now, in the turbulence axes (u along the mean wind,
    /// v horizontal to its left, w up) [m/s].
    #[inline]
    pub fn gust(&self) -> [f64; 3] {
        [
            self.sigma_u * self.u.x,
            self.sigma_u * self.v.output(),
            self.sigma_w * self.w.output(),
        ]
    }

    /// Advance by `dt` at airspeed `airspeed` (floored at `min_airspeed`).
    #[inline]
    pub fn advance(&mut self, dt: f64, airspeed: f64) {
        let v = airspeed.max(self.min_airspeed);
        let mu_u = v * dt / self.l_u;
        let mu_w = v * dt / self.l_w;
        let mut n = [0.0; 5];
        for x in n.iter_mut() {
            *x = StandardNormal.sample(&mut self.rng);
        }
        self.u.step(mu_u, n[0]);
        self.v.step(mu_u, n[1], n[2]);
        self.w.step(mu_w, n[3], n[4]);
    }

    /// (L_u = L_v, L_w) [m] and (σ_u = σ_v, σ_w) [m/s].
    pub fn scales(&self) -> ([f64; 2], [f64; 2]) {
        ([self.l_u, self.l_w], [self.sigma_u, self.sigma_w])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_scale_lengths() {
        // 2 m: L_u = 15.4 m, σ_u/σ_w = 1.98; 10 m: 67.4 m, 1.89; 50 m: 202 m, 1.59
        for (h, lu, ratio) in [(2.0, 15.4, 1.98), (10.0, 67.4, 1.89), (50.0, 202.0, 1.59)] {
            let (l_u, l_w, su, sw) = low_altitude(h, 10.0);
            assert!((l_u - lu).abs() / lu < 0.005, "{h}: {l_u}");
            assert!((l_w - h).abs() < 1e-12);
            assert!((su / sw - ratio).abs() < 0.006, "{h}: {}", su / sw);
            assert!((sw - 1.0).abs() < 1e-12);
        }
    }

    /// Sample standard deviation of each gust component over `seconds`.
    fn measured_sigma(dt: f64, airspeed: f64, seconds: f64, seed: u64) -> [f64; 3] {
        let mut s = DrydenState::new(2.0, 15.0 * KNOT, 1.0, seed);
        let n = (seconds / dt).round() as usize;
        let mut sum = [0.0; 3];
        let mut sq = [0.0; 3];
        for _ in 0..n {
            let g = s.gust();
            for i in 0..3 {
                sum[i] += g[i];
                sq[i] += g[i] * g[i];
            }
            s.advance(dt, airspeed);
        }
        std::array::from_fn(|i| {
            let m = sum[i] / n as f64;
            (sq[i] / n as f64 - m * m).sqrt()
        })
    }

    /// The measured σ is the target at 1, 4 and 20 ms (RotorPy's is not).
    #[test]
    fn gust_sigma_is_independent_of_the_step() {
        let (_, _, su, sw) = low_altitude(2.0, 15.0 * KNOT);
        for dt in [0.001, 0.004, 0.020] {
            // 10 m/s: T_u = 1.5 s, T_w = 0.2 s; 20 000 s are ~13 000 T_u
            let got = measured_sigma(dt, 10.0, 20_000.0, 7);
            for (i, target) in [su, su, sw].into_iter().enumerate() {
                let rel = (got[i] - target).abs() / target;
                assert!(rel < 0.05, "dt {dt} axis {i}: {} vs {target}", got[i]);
            }
        }
    }

    /// The u autocorrelation at lag T_u is e^{-1} (exact AR(1) with a = e^{-V dt/L}).
    #[test]
    fn u_autocorrelation_matches_the_spectrum() {
        let dt = 0.02;
        let v = 10.0;
        let mut s = DrydenState::new(2.0, 10.0, 1.0, 3);
        let (l, _) = s.scales();
        let lag = (l[0] / v / dt).round() as usize;
        let n = 1_000_000;
        let mut xs = Vec::with_capacity(n);
        for _ in 0..n {
            xs.push(s.gust()[0]);
            s.advance(dt, v);
        }
        let var: f64 = xs.iter().map(|x| x * x).sum::<f64>() / n as f64;
        let cov: f64 = (0..n - lag).map(|i| xs[i] * xs[i + lag]).sum::<f64>() / (n - lag) as f64;
        let rho = cov / var;
        let expect = (-(lag as f64) * dt * v / l[0]).exp();
        assert!((rho - expect).abs() < 0.03, "{rho} vs {expect}");
    }

    #[test]
    fn airspeed_is_floored() {
        let mut a = DrydenState::new(2.0, 10.0, 1.0, 5);
        let mut b = a.clone();
        for _ in 0..1000 {
            a.advance(0.01, 0.0);
            b.advance(0.01, 1.0);
        }
        assert_eq!(a.gust(), b.gust());
    }
}
