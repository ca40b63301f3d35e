//! Presets that belong to no paper: hover, circle and figure-eight checks, built
//! on the seed-000 airframe and controller.

use super::seed000::seed000;
use super::summary;
use crate::disturbance::Disturbance;
use crate::reference::Reference;
use crate::scenario::{Events, Scenario, SimSettings};

pub fn hover() -> Scenario {
    Scenario {
        name: "hover".into(),
        description: summary("hover"),
        reference: Reference::Step {
            from: [0.0; 3],
            to: [0.0, 0.0, 1.0],
            t0: 0.0,
            rise_time: 3.0,
            yaw: 0.0,
        },
        disturbance: Disturbance::None {},
        events: Events::default(),
        sim: SimSettings {
            duration: 20.0,
            ..SimSettings::default()
        },
        ..seed000()
    }
}

pub fn circle() -> Scenario {
    Scenario {
        name: "circle".into(),
        description: summary("circle"),
        events: Events::default(),
        ..seed000()
    }
}

pub fn figure8() -> Scenario {
    Scenario {
        name: "figure8".into(),
        description: summary("figure8"),
        reference: Reference::Figure8 {
            center: [0.0, 0.0, 1.0],
            amplitude: 1.0,
            omega: 0.5,
            ramp_time: 5.0,
            circle_start: 3.0,
            start_altitude: 0.0,
            yaw: 0.0,
        },
        disturbance: Disturbance::None {},
        events: Events::default(),
        ..seed000()
    }
}
