//! The built-in scenario presets, one list. Each preset names the paper claim it
//! belongs to, and `compare` builds its matrix and its verdicts from that tag.

pub mod basic;
pub mod seed000;
pub mod seed001;
pub mod seed002;

use crate::scenario::{Scenario, SimSettings};

/// Which claim of `docs/results.md` a preset is judged under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Claim {
    /// A sanity check every controller should pass (in the default comparison).
    Check,
    /// Seed 000: the dual-NN SMC.
    Seed000,
    /// Seed 001: ELM-SMC against PD, SMC and BP-NN-SMC.
    Seed001,
    /// Seed 002: fuzzy DSC against LQR and backstepping SMC.
    Seed002,
}

/// One built-in preset.
pub struct Preset {
    pub name: &'static str,
    pub summary: &'static str,
    pub make: fn() -> Scenario,
    /// `None`: not part of the default comparison.
    pub claim: Option<Claim>,
}

/// Built-in presets; `seed000` is the default scenario.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "seed000",
        summary: "Seed 000 §V: take-off, 1 m / 0.5 rad/s circle, eq. 33 disturbances, +50 % mass/inertia/drag at t = 10 s",
        make: seed000::seed000,
        claim: Some(Claim::Seed000),
    },
    Preset {
        name: "seed000-tuned",
        summary: "seed000 with faster corrective-gain adaptation (F_k x,y = 500, z = 1000; hand-tuned, see docs/config.md)",
        make: seed000::seed000_tuned,
        claim: None,
    },
    Preset {
        name: "hover",
        summary: "Take off to 1 m and hold, no disturbance",
        make: basic::hover,
        claim: Some(Claim::Check),
    },
    Preset {
        name: "circle",
        summary: "1 m / 0.5 rad/s circle at 1 m, seed-000 disturbances, no parameter change",
        make: basic::circle,
        claim: None,
    },
    Preset {
        name: "figure8",
        summary: "Figure-eight, 1 m amplitude, 0.5 rad/s, at 1 m, no disturbance",
        make: basic::figure8,
        claim: None,
    },
    Preset {
        name: "seed001-attitude-regulation",
        summary: seed001::SEED001_REGULATION,
        make: seed001::seed001_attitude_regulation,
        claim: Some(Claim::Seed001),
    },
    Preset {
        name: "seed001-attitude-tracking",
        summary: seed001::SEED001_TRACKING,
        make: seed001::seed001_attitude_tracking,
        claim: Some(Claim::Seed001),
    },
    Preset {
        name: "seed001-line",
        summary: seed001::SEED001_LINE,
        make: seed001::seed001_line,
        claim: Some(Claim::Seed001),
    },
    Preset {
        name: "seed001-circle",
        summary: seed001::SEED001_CIRCLE,
        make: seed001::seed001_circle,
        claim: Some(Claim::Seed001),
    },
    Preset {
        name: "seed002-position",
        summary: seed002::SEED002_POSITION,
        make: seed002::seed002_position,
        claim: Some(Claim::Seed002),
    },
    Preset {
        name: "seed002-attitude",
        summary: seed002::SEED002_ATTITUDE,
        make: seed002::seed002_attitude,
        claim: Some(Claim::Seed002),
    },
];

pub(super) fn summary(name: &str) -> String {
    PRESETS
        .iter()
        .find(|p| p.name == name)
        .map(|p| p.summary.to_string())
        .unwrap_or_default()
}

pub fn preset(name: &str) -> Option<Scenario> {
    PRESETS.iter().find(|p| p.name == name).map(|p| (p.make)())
}

pub fn preset_names() -> impl Iterator<Item = &'static str> {
    PRESETS.iter().map(|p| p.name)
}

/// The presets judged under `claim`, in list order.
pub fn with_claim(claim: Claim) -> impl Iterator<Item = &'static str> {
    PRESETS
        .iter()
        .filter(move |p| p.claim == Some(claim))
        .map(|p| p.name)
}

/// Sim settings of a preset that starts in the air at 1 m.
fn airborne(duration: f64, metrics_start: f64) -> SimSettings {
    SimSettings {
        duration,
        metrics_start,
        initial_position: [0.0, 0.0, 1.0],
        ..SimSettings::default()
    }
}

/// A circle at 1 m flown from the air at 1 m: its radius ramps in over the first
/// 3 s (the circles of seeds 001 and 002).
fn airborne_circle(radius: f64, omega: f64) -> crate::reference::Reference {
    crate::reference::Reference::Circle {
        center: [0.0, 0.0, 1.0],
        radius,
        omega,
        ramp_time: 3.0,
        circle_start: 0.0,
        start_altitude: 1.0,
        yaw: 0.0,
    }
}

/// The hover preset renamed: the base of the seed-001 and seed-002 presets.
fn base(name: &str, description: &str) -> Scenario {
    let mut s = basic::hover();
    s.name = name.into();
    s.description = description.into();
    s
}
