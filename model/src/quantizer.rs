//! Hysteresis quantizer of seed 002 eq. 7 (docs/model.md#hysteresis-quantizer), a reusable block that any
//! controller's output can pass through (`[sim.quantizer]`, applied in
//! `ClosedLoop::step` between the controller and the mixer).
//!
//! Levels p_j = a ρ^(1−j), j = 1, 2, … and (1+δ) p_j, δ = (1−ρ)/(1+ρ); dead zone
//! |u| ≤ p_1/(1+δ); Q(−u) = −Q(u); the last output Q⁻ selects between the two
//! candidate levels of each band, so a slowly varying input does not chatter.

use serde::{Deserialize, Serialize};

/// The `[sim.quantizer]` table: one quantizer per wrench channel (U1..U4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuantizerConfig {
    /// Quantisation density ρ, 0 < ρ < 1; smaller = coarser (seed 002 eq. 7).
    pub rho: f64,
    /// Dead-zone parameter a per channel [N, N m, N m, N m]: the smallest level p_1 = a.
    pub a: [f64; 4],
}

/// The finest density: levels 1e-6 apart. With it every band index of a finite
/// input from any `a` > 0 fits an `i32` (ln(f64::MAX / f64::MIN_POSITIVE) / 1e-6
/// ≈ 1.4e9), so [`HysteresisQuantizer`] finds it directly.
pub const RHO_MAX: f64 = 0.999_999;

impl Default for QuantizerConfig {
    /// Our choice (seed 002's values were lost in extraction): ρ = 0.95
    /// (δ ≈ 2.6 %), a = 0.05 N for the thrust and 1e-4 N m for the torques.
    fn default() -> Self {
        QuantizerConfig {
            rho: 0.95,
            a: [0.05, 1e-4, 1e-4, 1e-4],
        }
    }
}

impl QuantizerConfig {
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        if !(self.rho.is_finite() && self.rho > 0.0 && self.rho <= RHO_MAX) {
            return Err(crate::params::ParamError {
                field: "sim.quantizer.rho".into(),
                message: format!(
                    "must be in (0, {RHO_MAX}] (levels at most 1e-6 apart), got {}",
                    crate::params::Num(self.rho)
                ),
            });
        }
        if self.a.iter().any(|a| !(a.is_finite() && *a > 0.0)) {
            return Err(crate::params::ParamError {
                field: "sim.quantizer.a".into(),
                message: format!("every entry must be > 0, got {:?}", self.a),
            });
        }
        Ok(())
    }
}

/// One scalar hysteresis quantizer with its memory Q⁻ (seed 002 eq. 7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HysteresisQuantizer {
    pub a: f64,
    pub rho: f64,
    /// Q⁻: the latest output (Q⁻(0) = 0).
    pub last: f64,
}

impl HysteresisQuantizer {
    pub fn new(a: f64, rho: f64) -> Self {
        HysteresisQuantizer { a, rho, last: 0.0 }
    }

    /// δ = (1 − ρ)/(1 + ρ) (seed 002 eq. 7).
    pub fn delta(&self) -> f64 {
        (1.0 - self.rho) / (1.0 + self.rho)
    }

    /// p_j = a ρ^(1−j), j >= 1 (seed 002 eq. 7).
    pub fn level(&self, j: i32) -> f64 {
        let f = self.rho.powi(1 - j);
        if f.is_finite() {
            self.a * f
        } else {
            // ρ^(1−j) past f64::MAX while a·ρ^(1−j) is not (a tiny `a`): in logs
            ((1 - j) as f64).mul_add(self.rho.ln(), self.a.ln()).exp()
        }
    }

    /// Q(u) for u >= 0 given the previous output magnitude `prev` (>= 0) — the
    /// cases of seed 002 eq. 7. The band (p_j/(1+δ), p_{j+1}/(1+δ)] splits into
    /// (p_j/(1+δ), p_j) and [p_j, p_j/(1−δ)]; note p_{j+1}/(1+δ) = p_j/(1−δ).
    fn positive(&self, u: f64, prev: f64) -> f64 {
        let d = self.delta();
        if u <= self.a / (1.0 + d) {
            return 0.0; // dead zone, eq. 7 third case
        }
        // band index j with p_j/(1+δ) < u <= p_{j+1}/(1+δ): from the logarithm,
        // then one band or two either way for its rounding (a clamp of j to 2000
        // once made a fine ρ walk hundreds of thousands of bands per call)
        // (in logs: u / a overflows for a tiny `a`)
        let r = (u.ln() + d.ln_1p() - self.a.ln()) / -self.rho.ln();
        let mut j = (r.ceil() as i32).clamp(1, i32::MAX - 1);
        while j > 1 && u <= self.level(j) / (1.0 + d) {
            j -= 1;
        }
        while u > self.level(j + 1) / (1.0 + d) {
            j += 1;
        }
        let p = self.level(j);
        if u < p {
            // eq. 7: p_j if Q⁻ >= p_j, else the level below: (1+δ)p_{j−1}, or 0 for j = 1
            if prev >= p * (1.0 - 1e-12) {
                p
            } else if j == 1 {
                0.0
            } else {
                (1.0 + d) * self.level(j - 1)
            }
        } else if prev >= (1.0 + d) * p * (1.0 - 1e-12) {
            // eq. 7: (1+δ)p_j if Q⁻ >= (1+δ)p_j
            (1.0 + d) * p
        } else {
            p
        }
    }

    /// Quantize `u`, updating Q⁻. Odd: Q(−u) = −Q(u) (eq. 7 last case).
    pub fn apply(&mut self, u: f64) -> f64 {
        if !u.is_finite() {
            self.last = u;
            return u;
        }
        let s = if u < 0.0 { -1.0 } else { 1.0 };
        // memory of the same sign only; an opposite-sign Q⁻ counts as 0
        let prev = if self.last * s > 0.0 {
            self.last.abs()
        } else {
            0.0
        };
        let q = s * self.positive(u.abs(), prev);
        self.last = q;
        q
    }
}

/// The four-channel block used by the stepper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WrenchQuantizer {
    pub channels: [HysteresisQuantizer; 4],
}

impl WrenchQuantizer {
    pub fn new(cfg: &QuantizerConfig) -> Self {
        WrenchQuantizer {
            channels: std::array::from_fn(|i| HysteresisQuantizer::new(cfg.a[i], cfg.rho)),
        }
    }

    #[inline]
    pub fn apply(&mut self, u: &[f64; 4]) -> [f64; 4] {
        std::array::from_fn(|i| self.channels[i].apply(u[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q() -> HysteresisQuantizer {
        HysteresisQuantizer::new(0.1, 0.8)
    }

    #[test]
    fn outputs_are_levels() {
        let mut qz = q();
        let d = qz.delta();
        for k in 0..4000 {
            let u = 5.0 * (k as f64 * 0.01).sin();
            let y = qz.apply(u).abs();
            if y == 0.0 {
                continue;
            }
            let ok = (1..60).any(|j| {
                let p = qz.level(j);
                (y - p).abs() < 1e-12 * p || (y - (1.0 + d) * p).abs() < 1e-12 * p
            });
            assert!(ok, "{y} is not a level");
            // quantisation error is bounded by δ|u| outside the dead zone
            assert!((y - u.abs()).abs() <= d * u.abs() + 1e-12 || u.abs() < qz.a);
        }
    }

    /// The finest density and the widest range of inputs: each output is
    /// within δ of its input, found at once (the band search once walked up to
    /// hundreds of thousands of bands per call, so a run took hours).
    #[test]
    fn the_finest_density_finds_its_band_at_once() {
        for a in [1e-300, 1e-4, 0.05] {
            let mut qz = HysteresisQuantizer::new(a, RHO_MAX);
            let d = qz.delta();
            for k in 0..2000 {
                let u = 10f64.powf(-200.0 + 0.25 * k as f64);
                if u <= a || !u.is_finite() {
                    continue;
                }
                let y = qz.apply(u);
                assert!((y - u).abs() <= d * u * (1.0 + 1e-9), "a {a}: Q({u}) = {y}");
            }
        }
        let too_fine = QuantizerConfig {
            rho: 0.9999999,
            ..QuantizerConfig::default()
        };
        let e = too_fine.validate().unwrap_err();
        assert!(
            e.field == "sim.quantizer.rho" && e.message.contains("0.999999"),
            "{e:?}"
        );
    }

    #[test]
    fn dead_zone() {
        let mut qz = q();
        let edge = qz.a / (1.0 + qz.delta());
        assert_eq!(qz.apply(0.999 * edge), 0.0);
        assert_eq!(qz.apply(-0.999 * edge), 0.0);
        // inside (p1/(1+δ), p1) from zero: still 0; from above: p1
        let mid = 0.5 * (edge + qz.a);
        assert_eq!(qz.apply(mid), 0.0);
        qz.apply(2.0 * qz.a);
        qz.apply(1.001 * qz.a);
        assert_eq!(qz.apply(mid), qz.a);
    }

    #[test]
    fn hysteresis_depends_on_direction() {
        let (mut up, mut down) = (q(), q());
        let p = up.level(3);
        let u = 0.5 * (p + p / (1.0 - up.delta())); // inside [p_j, p_j/(1−δ)]
        for k in 0..=100 {
            up.apply(u * k as f64 / 100.0); // rising
            down.apply(u * (3.0 - 2.0 * k as f64 / 100.0)); // falling
        }
        assert!((up.last - p).abs() < 1e-12);
        assert!((down.last - (1.0 + up.delta()) * p).abs() < 1e-12);
    }

    #[test]
    fn odd_symmetry() {
        let (mut a, mut b) = (q(), q());
        for k in 0..2000 {
            let u = 3.0 * (k as f64 * 0.013).sin() + 0.5 * (k as f64 * 0.07).cos();
            assert_eq!(a.apply(u), -b.apply(-u));
        }
    }

    #[test]
    fn no_chattering_on_a_slow_ramp_with_dither() {
        // a slow ramp plus a dither smaller than the hysteresis width: the output
        // must be monotone (each level entered once), unlike a memoryless quantizer
        let mut qz = q();
        let d = qz.delta();
        let mut prev = 0.0;
        let mut transitions = 0;
        for k in 0..20000 {
            let u0 = 0.05 + 2.0 * k as f64 / 20000.0;
            let u = u0 * (1.0 + 0.4 * d * (k as f64 * 0.9).sin());
            let y = qz.apply(u);
            assert!(y >= prev, "chatter at k = {k}: {prev} -> {y}");
            if y != prev {
                transitions += 1;
            }
            prev = y;
        }
        // levels between 0.05 and 2.05 with a = 0.1, ρ = 0.8: 2 per band, ~14 bands
        assert!(transitions > 10 && transitions < 40, "{transitions}");
    }
}
