//! Presets of seed 002 (adaptive fuzzy quantized DSC, §V).
//!
//! Both seeds lost their numbers in extraction (initial/target attitudes, the
//! sinusoid, the line, the uncertainty of seed 001 eq. 22; the trajectories,
//! disturbances and quantizer density of seed 002). Every value below is our
//! choice, made once here and named; change it here only.

use super::{airborne, airborne_circle, base};
use crate::disturbance::Disturbance;
use crate::quadrotor::QuadParams;
use crate::quantizer::QuantizerConfig;
use crate::reference::Reference;
use crate::scenario::{Events, ParamChange, Scenario};

pub const SEED002_POSITION: &str = "Seed 002 §V: 0.5 m / 0.5 rad/s circle at 1 m, Qball-X4 thrust lag (15 rad/s), hysteresis quantizer on, seed-002 uncertainty";
pub const SEED002_ATTITUDE: &str = "Seed 002 §V: attitude tracking (0.1 sin t, 0.1 cos t, 0.2 sin 0.5t) rad at 1 m, Qball-X4 thrust lag, quantizer on, seed-002 uncertainty";

/// Qball-X4 thrust of seed 002 §V: F = K u ω_a/(s + ω_a), K = 120 N, ω_a = 15 rad/s.
/// On our plant the lag is `thrust_lag_omega` = 15 rad/s, and K (the thrust at
/// full command u = 1) maps to the rotor-speed limit through kp:
/// ω_max = sqrt(K/kp) = sqrt(120/2.98e-5) ≈ 2007 rad/s. That limit is ~25× the
/// hover thrust per rotor for the seed-000 airframe, so saturation is rare here;
/// the lag is what seed 002's conditions add.
pub const QBALL_K: f64 = 120.0;
pub const QBALL_OMEGA_A: f64 = 15.0;

pub fn qball_plant() -> QuadParams {
    let mut p = QuadParams::default();
    p.thrust_lag_omega = QBALL_OMEGA_A;
    p.omega_max = (QBALL_K / p.kp).sqrt();
    p
}

/// Seed 002's uncertainty (a1..a11 unknown to the controller), our choice: mass
/// +10 %, inertias +20 %, drag ×2 from t = 0; d = 0.2 sin(0.5 t) m/s² and
/// 0.2 sin(t) rad/s². Quantizer: [`QuantizerConfig::default`] (ρ = 0.95).
fn seed002_conditions(mut s: Scenario) -> Scenario {
    s.plant = qball_plant();
    s.events = Events {
        param_change: vec![ParamChange {
            t: 0.0,
            mass: 1.1,
            inertia: 1.2,
            drag: 2.0,
        }],
    };
    s.disturbance = Disturbance::Sinusoid {
        offset: [0.0; 6],
        amplitude: [0.2; 6],
        frequency: [0.5, 0.5, 0.5, 1.0, 1.0, 1.0],
        phase: [0.0; 6],
    };
    s.sim.quantizer = Some(QuantizerConfig::default());
    s.controller.name = "fuzzy-dsc".into();
    s
}

pub fn seed002_position() -> Scenario {
    let mut s = base("seed002-position", SEED002_POSITION);
    s.reference = airborne_circle(0.5, 0.5);
    s.sim = airborne(30.0, 5.0);
    seed002_conditions(s)
}

pub fn seed002_attitude() -> Scenario {
    let mut s = base("seed002-attitude", SEED002_ATTITUDE);
    s.reference = Reference::Attitude {
        position: [0.0, 0.0, 1.0],
        offset: [0.0; 3],
        amplitude: [0.1, 0.1, 0.2],
        omega: [1.0, 1.0, 0.5],
        phase: [0.0, std::f64::consts::FRAC_PI_2, 0.0],
    };
    s.sim = airborne(20.0, 2.0);
    seed002_conditions(s)
}
