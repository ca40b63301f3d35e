//! Twin Rotor MIMO System (TRMS) plant — docs/model.md#trms, seed 003 ch. 2 (Feedback Instruments
//! manual model, seed 003 ref. [4]).
//!
//! State vector `x = [ψ, ψ̇, φ, φ̇, τ1, τ2, x_R]`:
//! pitch angle ψ (vertical plane) and rate, yaw angle φ (horizontal plane) and rate,
//! main and tail rotor momenta τ1, τ2, and the internal state x_R of the cross-reaction
//! momentum filter M_R = kc (T0 s + 1)/(Tp s + 1) τ1.
//!
//! Equations (docs/model.md#trms):
//! ```text
//! T11 τ̇1 = k1 u1 − T10 τ1                     (motor momentum, τ1 = k1/(T11 s + T10) u1)
//! T21 τ̇2 = k2 u2 − T20 τ2                     (τ2 = k2/(T21 s + T20) u2)
//! M1 = a1 τ1² + b1 τ1,  M2 = a2 τ2² + b2 τ2    (propeller torques)
//! I1 ψ̈ = M1 − Mg sin ψ − (B1ψ ψ̇ + B2ψ sign ψ̇) − Kgy M1 φ̇ cos ψ
//! I2 φ̈ = M2 − (B1φ φ̇ + B2φ sign φ̇) − M_R
//! ```
//! The lead–lag `(T0 s + 1)/(Tp s + 1)` is realised as
//! `M_R = kc [ (T0/Tp) τ1 + (1 − T0/Tp) x_R ]`, `Tp ẋ_R = τ1 − x_R`
//! (partial fraction: `(T0 s+1)/(Tp s+1) = T0/Tp + (1 − T0/Tp)/(Tp s + 1)`).

use serde::{Deserialize, Serialize};

use crate::dual::{Dual, Scalar};
use crate::integrator::rk4_step;

/// Number of states of [`TrmsPlant`].
pub const TRMS_NX: usize = 7;

/// Index of each state in the state vector.
pub mod idx {
    pub const PSI: usize = 0;
    pub const PSI_DOT: usize = 1;
    pub const PHI: usize = 2;
    pub const PHI_DOT: usize = 3;
    pub const TAU1: usize = 4;
    pub const TAU2: usize = 5;
    pub const X_R: usize = 6;
}

/// Named choice (docs/model.md#trms): the manual prints the Coulomb friction of both axes as
/// "− B2 sign"; friction opposes motion, so the torque balance is written
/// `… − (B1 v + B2 sign v)`. Set to `false` to reproduce the literal print
/// `… − (B1 v − B2 sign v)`.
pub const COULOMB_OPPOSES_MOTION: bool = true;

/// Named choice (docs/model.md#trms, smooth sign: the sign-friction terms make the ODE discontinuous):
/// `sign(v)` in the friction of seed 003 ref. [4] is replaced by the smooth
/// `tanh(v / v_eps)` so that a fixed-step RK4 does not chatter around v = 0. With
/// `v_eps → 0` this tends to the discontinuous sign. `v_eps` is
/// [`TrmsParams::friction_v_eps`]. This function is the ONE place where it is done.
#[inline]
pub fn smooth_sign<S: Scalar>(v: S, v_eps: f64) -> S {
    if v_eps <= 0.0 {
        S::c(if v.re() > 0.0 {
            1.0
        } else if v.re() < 0.0 {
            -1.0
        } else {
            0.0
        })
    } else {
        (v / S::c(v_eps)).tanh()
    }
}

crate::param_table! {
    /// TRMS parameters, docs/model.md#trms; the defaults are the Feedback Instruments manual
    /// values. The variables (FMU) carry the manual's symbols.
    pub struct TrmsParams {
        i1 as "I1": "kg.m2" = 6.8e-2, [1e-6, 1e3], tunable, "Moment of inertia of the vertical (pitch) motion";
        i2 as "I2": "kg.m2" = 2e-2, [1e-6, 1e3], tunable, "Moment of inertia of the horizontal (yaw) motion";
        a1: "N.m" = 0.0135, [-1e3, 1e3], tunable, "Main propeller torque M1 = a1 tau1^2 + b1 tau1: quadratic coefficient";
        b1: "N.m" = 0.0924, [-1e3, 1e3], tunable, "Main propeller torque M1 = a1 tau1^2 + b1 tau1: linear coefficient";
        a2: "N.m" = 0.02, [-1e3, 1e3], tunable, "Tail propeller torque M2 = a2 tau2^2 + b2 tau2: quadratic coefficient";
        b2: "N.m" = 0.09, [-1e3, 1e3], tunable, "Tail propeller torque M2 = a2 tau2^2 + b2 tau2: linear coefficient (published table: 0.9)";
        mg as "Mg": "N.m" = 0.32, [0.0, 1e3], tunable, "Gravity momentum of the beam (pitch restoring torque Mg sin psi)";
        b1_psi as "B1_psi": "N.m.s/rad" = 6e-3, [0.0, 1e3], tunable, "Pitch viscous friction coefficient";
        b2_psi as "B2_psi": "N.m" = 1e-3, [0.0, 1e3], tunable, "Pitch Coulomb friction torque (sign smoothed, see friction_v_eps)";
        b1_phi as "B1_phi": "N.m.s/rad" = 1e-1, [0.0, 1e3], tunable, "Yaw viscous friction coefficient";
        b2_phi as "B2_phi": "N.m" = 1e-2, [0.0, 1e3], tunable, "Yaw Coulomb friction torque (sign smoothed, see friction_v_eps)";
        kgy as "Kgy": "s/rad" = 0.05, [-1e3, 1e3], tunable, "Gyroscopic constant (pitch torque -Kgy M1 yaw_rate cos psi)";
        k1: "1" = 1.1, [-1e3, 1e3], tunable, "Main motor gain: tau1 = k1/(T11 s + T10) u1";
        t11 as "T11": "s" = 1.1, [1e-6, 1e3], tunable, "Main motor time constant T11";
        t10 as "T10": "1" = 1.0, [1e-6, 1e3], tunable, "Main motor denominator constant T10";
        k2: "1" = 0.8, [-1e3, 1e3], tunable, "Tail motor gain: tau2 = k2/(T21 s + T20) u2";
        t21 as "T21": "s" = 1.0, [1e-6, 1e3], tunable, "Tail motor time constant T21";
        t20 as "T20": "1" = 1.0, [1e-6, 1e3], tunable, "Tail motor denominator constant T20";
        tp as "Tp": "s" = 2.0, [1e-6, 1e3], tunable, "Cross-reaction momentum M_R = kc (T0 s + 1)/(Tp s + 1) tau1: lag time constant";
        t0 as "T0": "s" = 3.5, [0.0, 1e3], tunable, "Cross-reaction momentum: lead time constant T0";
        kc: "N.m" = -0.2, [-1e3, 1e3], tunable, "Cross-reaction momentum gain kc (published table: 2)";
        u_max: "V" = 2.5, [0.0, 1e3], tunable, "Control voltage limit [V]: u1, u2 are clamped to [-u_max, u_max] (seed 003: 2.5 V)";
        friction_v_eps: "rad/s" = 0.01, [0.0, 1e3], tunable, "Velocity scale of the smoothed sign tanh(v/v_eps) in the Coulomb friction (0 = discontinuous sign)";
    }
}

/// Named parameter presets (docs/model.md#trms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrmsPreset {
    /// Feedback Instruments manual values (docs/model.md#trms; the default).
    Manual,
    /// The widely reprinted table that differs from the manual on b2 and kc
    /// (b2 = 0.9, kc = 2), docs/model.md#trms.
    PublishedTable,
}

impl TrmsParams {
    /// Manual parameter values, docs/model.md#trms (the table's defaults).
    pub fn manual() -> Self {
        Self::default()
    }

    /// Alternative published table (docs/model.md#trms): same as the manual except b2 and kc.
    pub fn published_table() -> Self {
        Self {
            b2: 0.9,
            kc: 2.0,
            ..Self::manual()
        }
    }

    pub fn preset(p: TrmsPreset) -> Self {
        match p {
            TrmsPreset::Manual => Self::manual(),
            TrmsPreset::PublishedTable => Self::published_table(),
        }
    }

    /// Main propeller torque M1(τ1) = a1 τ1² + b1 τ1 (docs/model.md#trms).
    #[inline]
    pub fn m1<S: Scalar>(&self, tau1: S) -> S {
        S::c(self.a1) * tau1 * tau1 + S::c(self.b1) * tau1
    }

    /// Tail propeller torque M2(τ2) = a2 τ2² + b2 τ2 (docs/model.md#trms).
    #[inline]
    pub fn m2<S: Scalar>(&self, tau2: S) -> S {
        S::c(self.a2) * tau2 * tau2 + S::c(self.b2) * tau2
    }

    /// Clamp a control voltage to ±u_max (seed 003 §2.2).
    #[inline]
    pub fn clamp_u<S: Scalar>(&self, u: S) -> S {
        u.clamp(-self.u_max, self.u_max)
    }

    /// The fastest linear rate of the model [1/s], with what gives it: the motor
    /// lags T10/T11 and T20/T21, the cross-reaction filter 1/Tp, the viscous
    /// frictions B1ψ/I1 and B1φ/I2, and the beam's pendulum frequency √(Mg/I1)
    /// (docs/model.md#trms). The smoothed Coulomb friction is left out: its
    /// slope B2/(I v_eps) acts only within v_eps of rest and stays bounded.
    pub fn fastest_rate(&self) -> (f64, &'static str) {
        [
            (self.t10 / self.t11, "T10 / T11 (main motor)"),
            (self.t20 / self.t21, "T20 / T21 (tail motor)"),
            (1.0 / self.tp, "1 / Tp (cross-reaction lag)"),
            (self.b1_psi / self.i1, "B1_psi / I1 (pitch friction)"),
            (self.b1_phi / self.i2, "B1_phi / I2 (yaw friction)"),
            ((self.mg / self.i1).sqrt(), "sqrt(Mg / I1) (pitch pendulum)"),
        ]
        .into_iter()
        .fold((0.0, "T10 / T11 (main motor)"), |a, b| {
            if b.0 > a.0 {
                b
            } else {
                a
            }
        })
    }

    /// Whether RK4 steps of `h` [s] are stable on the model's fastest rate
    /// ([`TrmsParams::fastest_rate`]), which RK4 amplifies once `h` times it
    /// passes [`crate::quadrotor::RK4_STABILITY`]: the state then grows without
    /// bound while each step still succeeds (T11 = 0.003 s at the default 0.01 s
    /// step reached 1e302 rad before a value overflowed). The error names the
    /// parameters and the longest stable step.
    pub fn check_rk4_step(&self, h: f64) -> Result<(), String> {
        use crate::quadrotor::RK4_STABILITY;
        let (rate, what) = self.fastest_rate();
        if h * rate <= RK4_STABILITY {
            return Ok(());
        }
        Err(format!(
            "{what} = {rate:.4e} 1/s is too fast for RK4 steps of {h} s (unstable past \
             {RK4_STABILITY} / rate = {:.4e} s): lower integration_dt",
            RK4_STABILITY / rate
        ))
    }

    /// Steady main-rotor momentum for a constant u1: τ1ss = k1 u1 / T10 (docs/model.md#trms).
    pub fn tau1_steady(&self, u1: f64) -> f64 {
        self.k1 * self.clamp_u(u1) / self.t10
    }

    /// Steady tail-rotor momentum for a constant u2: τ2ss = k2 u2 / T20 (docs/model.md#trms).
    pub fn tau2_steady(&self, u2: f64) -> f64 {
        self.k2 * self.clamp_u(u2) / self.t20
    }

    /// Equilibrium pitch for a constant u1 with the beam not turning in yaw, from the
    /// torque balance M1(τ1ss) = Mg sin ψ (docs/model.md#trms pitch equation with ψ̇ = φ̇ = 0).
    /// `None` if M1 exceeds Mg (no equilibrium below the vertical).
    pub fn pitch_equilibrium(&self, u1: f64) -> Option<f64> {
        let s = self.m1(self.tau1_steady(u1)) / self.mg;
        (s.abs() <= 1.0).then(|| s.asin())
    }
}

/// The TRMS plant: parameters, state and time.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrmsPlant {
    pub params: TrmsParams,
    /// `[ψ, ψ̇, φ, φ̇, τ1, τ2, x_R]`, see [`idx`].
    pub x: [f64; TRMS_NX],
    pub t: f64,
}

impl TrmsPlant {
    /// Plant at rest: beam hanging (ψ = 0), rotors stopped.
    pub fn new(params: TrmsParams) -> Self {
        Self {
            params,
            x: [0.0; TRMS_NX],
            t: 0.0,
        }
    }

    /// Plant at the steady operating point of constant inputs (u1, u2): rotor momenta
    /// and the cross-reaction filter at steady state, pitch at its torque-balance
    /// equilibrium, and the yaw rate at its steady value (the yaw axis has no spring,
    /// so a net torque M2 − M_R gives a constant yaw rate, docs/model.md#trms yaw equation).
    /// The gyroscopic term then shifts the pitch balance slightly; it is solved for by
    /// a few fixed-point iterations.
    pub fn at_operating_point(params: TrmsParams, u1: f64, u2: f64) -> Self {
        let p = &params;
        let tau1 = p.tau1_steady(u1);
        let tau2 = p.tau2_steady(u2);
        let m1 = p.m1(tau1);
        let m2 = p.m2(tau2);
        let m_r = p.kc * tau1;
        // Yaw rate: B1φ φ̇ + B2φ sgn(φ̇) = M2 − M_R, solved by bisection (monotone in φ̇).
        let net = m2 - m_r;
        let g = |w: f64| p.b1_phi * w + coulomb(p.b2_phi, w, p.friction_v_eps) - net;
        let (mut lo, mut hi) = (-100.0, 100.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let phi_dot = 0.5 * (lo + hi);
        // Pitch: M1 − Mg sin ψ − Kgy M1 φ̇ cos ψ = 0.
        let mut psi = (m1 / p.mg).clamp(-1.0, 1.0).asin();
        for _ in 0..50 {
            let s = ((m1 - p.kgy * m1 * phi_dot * psi.cos()) / p.mg).clamp(-1.0, 1.0);
            psi = s.asin();
        }
        let mut x = [0.0; TRMS_NX];
        x[idx::PSI] = psi;
        x[idx::PHI_DOT] = phi_dot;
        x[idx::TAU1] = tau1;
        x[idx::TAU2] = tau2;
        x[idx::X_R] = tau1;
        Self { params, x, t: 0.0 }
    }

    /// Cross-reaction momentum M_R = kc [(T0/Tp) τ1 + (1 − T0/Tp) x_R] (docs/model.md#trms).
    pub fn cross_reaction_momentum(&self) -> f64 {
        cross_reaction(&self.params, &self.x)
    }

    /// State derivative for inputs (u1, u2) (clamped to ±u_max), docs/model.md#trms.
    pub fn derivatives(&self, x: &[f64; TRMS_NX], u1: f64, u2: f64) -> [f64; TRMS_NX] {
        derivatives(&self.params, x, u1, u2)
    }

    /// Advance by `h` seconds with inputs held constant (zero-order hold), one RK4 step.
    pub fn step(&mut self, u1: f64, u2: f64, h: f64) {
        let p = &self.params;
        self.x = rk4_step(|_, x| derivatives(p, x, u1, u2), self.t, &self.x, h);
        self.t += h;
    }

    /// Advance by `ts` seconds with `substeps` RK4 steps, inputs held constant.
    pub fn step_n(&mut self, u1: f64, u2: f64, ts: f64, substeps: usize) {
        let n = substeps.max(1);
        let h = ts / n as f64;
        for _ in 0..n {
            self.step(u1, u2, h);
        }
    }

    pub fn psi(&self) -> f64 {
        self.x[idx::PSI]
    }
    pub fn psi_dot(&self) -> f64 {
        self.x[idx::PSI_DOT]
    }
    pub fn phi(&self) -> f64 {
        self.x[idx::PHI]
    }
    pub fn phi_dot(&self) -> f64 {
        self.x[idx::PHI_DOT]
    }
    pub fn tau1(&self) -> f64 {
        self.x[idx::TAU1]
    }
    pub fn tau2(&self) -> f64 {
        self.x[idx::TAU2]
    }
}

/// Coulomb friction torque B2 sgn(v) with the named sign and smoothing choices.
#[inline]
fn coulomb<S: Scalar>(b2: f64, v: S, v_eps: f64) -> S {
    let s = if COULOMB_OPPOSES_MOTION { 1.0 } else { -1.0 };
    S::c(s) * S::c(b2) * smooth_sign(v, v_eps)
}

#[inline]
fn cross_reaction<S: Scalar>(p: &TrmsParams, x: &[S; TRMS_NX]) -> S {
    let r = p.t0 / p.tp;
    S::c(p.kc) * (S::c(r) * x[idx::TAU1] + S::c(1.0 - r) * x[idx::X_R])
}

/// TRMS state derivative, docs/model.md#trms (seed 003 ch. 2.2, manual model).
pub fn derivatives<S: Scalar>(p: &TrmsParams, x: &[S; TRMS_NX], u1: S, u2: S) -> [S; TRMS_NX] {
    let c = S::c;
    let u1 = p.clamp_u(u1);
    let u2 = p.clamp_u(u2);
    let psi = x[idx::PSI];
    let psi_dot = x[idx::PSI_DOT];
    let phi_dot = x[idx::PHI_DOT];
    let tau1 = x[idx::TAU1];
    let tau2 = x[idx::TAU2];
    let x_r = x[idx::X_R];
    // Propeller torques M1, M2 (docs/model.md#trms).
    let m1 = p.m1(tau1);
    let m2 = p.m2(tau2);
    // I1 ψ̈ = M1 − Mg sin ψ − (B1ψ ψ̇ + B2ψ sign ψ̇) − Kgy M1 φ̇ cos ψ (docs/model.md#trms).
    let psi_ddot = (m1
        - c(p.mg) * psi.sin()
        - (c(p.b1_psi) * psi_dot + coulomb(p.b2_psi, psi_dot, p.friction_v_eps))
        - c(p.kgy) * m1 * phi_dot * psi.cos())
        / c(p.i1);
    // I2 φ̈ = M2 − (B1φ φ̇ + B2φ sign φ̇) − M_R (docs/model.md#trms).
    let m_r = cross_reaction(p, x);
    let phi_ddot =
        (m2 - (c(p.b1_phi) * phi_dot + coulomb(p.b2_phi, phi_dot, p.friction_v_eps)) - m_r)
            / c(p.i2);
    [
        psi_dot,
        psi_ddot,
        phi_dot,
        phi_ddot,
        // T11 τ̇1 = k1 u1 − T10 τ1 (seed 003 ref. [4] motor momentum).
        (c(p.k1) * u1 - c(p.t10) * tau1) / c(p.t11),
        // T21 τ̇2 = k2 u2 − T20 τ2.
        (c(p.k2) * u2 - c(p.t20) * tau2) / c(p.t21),
        // Tp ẋ_R = τ1 − x_R (cross-reaction lead–lag state).
        (tau1 - x_r) / c(p.tp),
    ]
}

/// Exact Jacobian of [`derivatives`] (forward-mode AD): 7 rows, columns the 7
/// states, then u1, u2.
pub fn jacobian(p: &TrmsParams, x: &[f64; TRMS_NX], u1: f64, u2: f64) -> Vec<Vec<f64>> {
    let z: Vec<f64> = x.iter().copied().chain([u1, u2]).collect();
    crate::dual::jacobian(&z, TRMS_NX, |v| {
        let xs: [Dual; TRMS_NX] = std::array::from_fn(|i| v[i]);
        derivatives(p, &xs, v[TRMS_NX], v[TRMS_NX + 1]).to_vec()
    })
}
