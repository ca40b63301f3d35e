//! Presets of seed 001 (ELM-SMC, §5.1).
//!
//! Both seeds lost their numbers in extraction (initial/target attitudes, the
//! sinusoid, the line, the uncertainty of seed 001 eq. 22; the trajectories,
//! disturbances and quantizer density of seed 002). Every value below is our
//! choice, made once here and named; change it here only.

use super::{airborne, airborne_circle, base};
use crate::disturbance::Disturbance;
use crate::reference::Reference;
use crate::scenario::{Events, ParamChange, Scenario, SimSettings};

pub const SEED001_REGULATION: &str = "Seed 001 §5.1 case 1: attitude regulation from (0.3, -0.3, 0) rad to (0, 0, 0.2) rad at 1 m, with the seed-001 model uncertainty";
pub const SEED001_TRACKING: &str = "Seed 001 §5.1 case 2: roll and pitch track 0.2 sin(t) rad, yaw fixed, at 1 m, with the seed-001 model uncertainty";
pub const SEED001_LINE: &str = "Seed 001 §5.1: straight line from (0, 0, 1) m at (0.5, 0.3, 0.1) m/s, with the seed-001 model uncertainty";
pub const SEED001_CIRCLE: &str =
    "Seed 001 §5.1: 1 m / 0.5 rad/s circle at 1 m, with the seed-001 model uncertainty";

/// Seed 001 eq. 22 model uncertainty, our reading: from t = 0 the plant's mass is
/// +20 %, inertias +30 % and drag ×2 relative to the controller's nominal model,
/// and d_φ,θ,ψ = 0.2 + 0.5 sin(t) rad/s², d_x,y,z = 0.1 + 0.2 sin(0.5 t) m/s².
fn seed001_uncertainty(mut s: Scenario) -> Scenario {
    s.events = Events {
        param_change: vec![ParamChange {
            t: 0.0,
            mass: 1.2,
            inertia: 1.3,
            drag: 2.0,
        }],
    };
    s.disturbance = Disturbance::Sinusoid {
        offset: [0.1, 0.1, 0.1, 0.2, 0.2, 0.2],
        amplitude: [0.2, 0.2, 0.2, 0.5, 0.5, 0.5],
        frequency: [0.5, 0.5, 0.5, 1.0, 1.0, 1.0],
        phase: [0.0; 6],
    };
    s.controller.name = "elm-smc".into();
    s
}

pub fn seed001_attitude_regulation() -> Scenario {
    let mut s = base("seed001-attitude-regulation", SEED001_REGULATION);
    s.reference = Reference::Attitude {
        position: [0.0, 0.0, 1.0],
        offset: [0.0, 0.0, 0.2],
        amplitude: [0.0; 3],
        omega: [0.0; 3],
        phase: [0.0; 3],
    };
    s.sim = SimSettings {
        initial_attitude: [0.3, -0.3, 0.0],
        ..airborne(10.0, 0.0)
    };
    seed001_uncertainty(s)
}

pub fn seed001_attitude_tracking() -> Scenario {
    let mut s = base("seed001-attitude-tracking", SEED001_TRACKING);
    s.reference = Reference::Attitude {
        position: [0.0, 0.0, 1.0],
        offset: [0.0; 3],
        amplitude: [0.2, 0.2, 0.0],
        omega: [1.0, 1.0, 0.0],
        phase: [0.0; 3],
    };
    s.sim = airborne(20.0, 2.0);
    seed001_uncertainty(s)
}

pub fn seed001_line() -> Scenario {
    let mut s = base("seed001-line", SEED001_LINE);
    s.reference = Reference::Line {
        start: [0.0, 0.0, 1.0],
        velocity: [0.5, 0.3, 0.1],
        t0: 0.0,
        accel_time: 2.0,
        yaw: 0.0,
    };
    s.sim = airborne(20.0, 2.0);
    seed001_uncertainty(s)
}

pub fn seed001_circle() -> Scenario {
    let mut s = base("seed001-circle", SEED001_CIRCLE);
    s.reference = airborne_circle(1.0, 0.5);
    s.sim = airborne(30.0, 5.0);
    seed001_uncertainty(s)
}
