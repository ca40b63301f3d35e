//! The seed-000 presets (dual-NN SMC, §V): the paper's scenario and a tuned variant.

use super::summary;
use crate::controller::ControllerConfig;
use crate::disturbance::Disturbance;
use crate::quadrotor::QuadParams;
use crate::reference::Reference;
use crate::scenario::{Events, ParamChange, Scenario, SimSettings};

/// The seed-000 reference: take-off to 1 m, then a circle of radius 1 m at
/// 0.5 rad/s (the paper shows its trajectory only in a figure; docs/model.md#the-seed000-scenario).
pub fn seed000_reference() -> Reference {
    Reference::Circle {
        center: [0.0, 0.0, 1.0],
        radius: 1.0,
        omega: 0.5,
        ramp_time: 5.0,
        circle_start: 3.0,
        start_altitude: 0.0,
        yaw: 0.0,
    }
}

pub fn seed000() -> Scenario {
    Scenario {
        name: "seed000".into(),
        description: summary("seed000"),
        plant: QuadParams::default(),
        nominal: None,
        controller: ControllerConfig::default(),
        reference: seed000_reference(),
        disturbance: Disturbance::Seed000 { scale: 1.0 },
        events: Events {
            param_change: vec![ParamChange {
                t: 10.0,
                mass: 1.5,
                inertia: 1.5,
                drag: 1.5,
            }],
        },
        sim: SimSettings::default(),
    }
}

/// seed000 with the corrective-gain adaptation rates raised 5x (x, y) and 5x (z).
/// Chosen by a small sweep of F_k and c on this scenario (docs/config.md); the
/// paper's Table 2 stays the `seed000` default.
pub fn seed000_tuned() -> Scenario {
    let mut s = seed000();
    s.name = "seed000-tuned".into();
    s.description = summary("seed000-tuned");
    let g = &mut s.controller.dual_nn_smc;
    g.fk_x = 500.0;
    g.fk_y = 500.0;
    g.fk_z = 1000.0;
    s
}
