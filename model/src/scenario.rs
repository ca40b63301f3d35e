//! Scenario configuration (TOML), the built-in presets, and the scenario runner
//! that feeds the one stepper from a reference, disturbances and events.

use serde::{Deserialize, Serialize};

use crate::controller::{self, ControllerConfig, ControllerContext, Setpoint};
use crate::disturbance::Disturbance;
use crate::integrator::substeps;
use crate::params::{ParamError, ParamTable};
use crate::quadrotor::QuadParams;
use crate::reference::Reference;
use crate::stepper::{ClosedLoop, QuadPlant, StepStatus};

/// A parameter change at time `t`: plant mass, inertias and drag coefficients are
/// multiplied by these factors (relative to the scenario's `[plant]`). The
/// controller is not told.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamChange {
    pub t: f64,
    #[serde(default = "one")]
    pub mass: f64,
    #[serde(default = "one")]
    pub inertia: f64,
    #[serde(default = "one")]
    pub drag: f64,
}

fn one() -> f64 {
    1.0
}

/// The `[events]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Events {
    pub param_change: Vec<ParamChange>,
}

/// The `[sim]` table: rates, duration, seed, initial state, metrics window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Simulated duration [s].
    pub duration: f64,
    /// Control period [s] (controller rate = 1/control_dt).
    pub control_dt: f64,
    /// Longest RK4 step [s]; the plant is sub-stepped inside each control period.
    pub integration_dt: f64,
    /// Seed of every random choice (network initial weights).
    pub seed: u64,
    /// Metrics are computed over [metrics_start, duration] [s].
    pub metrics_start: f64,
    /// Write every n-th control step to the CSV (1 = all).
    pub log_every: u32,
    pub initial_position: [f64; 3],
    pub initial_attitude: [f64; 3],
    pub initial_velocity: [f64; 3],
    pub initial_rates: [f64; 3],
    /// Seed 002 eq. 7 hysteresis quantizer on the controller's wrench (absent = off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantizer: Option<crate::quantizer::QuantizerConfig>,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            duration: 40.0,
            control_dt: 0.001,
            integration_dt: 0.001,
            seed: 1,
            metrics_start: 5.0,
            log_every: 1,
            initial_position: [0.0; 3],
            initial_attitude: [0.0; 3],
            initial_velocity: [0.0; 3],
            initial_rates: [0.0; 3],
            quantizer: None,
        }
    }
}

impl SimSettings {
    pub fn initial_state(&self) -> [f64; 12] {
        let mut x = [0.0; 12];
        x[0..3].copy_from_slice(&self.initial_position);
        x[3..6].copy_from_slice(&self.initial_attitude);
        x[6..9].copy_from_slice(&self.initial_velocity);
        x[9..12].copy_from_slice(&self.initial_rates);
        x
    }

    pub fn total_steps(&self) -> u64 {
        (self.duration / self.control_dt).round() as u64
    }
}

/// A complete scenario. Every table is optional in a file: what is not given
/// comes from the preset the file starts from (`preset = "..."`, default `seed000`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub plant: QuadParams,
    pub controller: ControllerConfig,
    pub reference: Reference,
    pub disturbance: Disturbance,
    pub events: Events,
    pub sim: SimSettings,
}

/// A config error, naming the field (`plant.mass`) where there is one.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "config field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ConfigError {}

impl From<ParamError> for ConfigError {
    fn from(e: ParamError) -> Self {
        ConfigError {
            field: e.field,
            message: e.message,
        }
    }
}

/// One built-in preset.
pub struct Preset {
    pub name: &'static str,
    pub summary: &'static str,
    pub make: fn() -> Scenario,
}

/// Built-in presets; `seed000` is the default scenario.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "seed000",
        summary: "Seed 000 §V: take-off, 1 m / 0.5 rad/s circle, eq. 33 disturbances, +50 % mass/inertia/drag at t = 10 s",
        make: seed000,
    },
    Preset {
        name: "seed000-tuned",
        summary: "seed000 with faster corrective-gain adaptation (F_k x,y = 500, z = 1000; hand-tuned, see docs/config.md)",
        make: seed000_tuned,
    },
    Preset {
        name: "hover",
        summary: "Take off to 1 m and hold, no disturbance",
        make: hover,
    },
    Preset {
        name: "circle",
        summary: "1 m / 0.5 rad/s circle at 1 m, seed-000 disturbances, no parameter change",
        make: circle,
    },
    Preset {
        name: "figure8",
        summary: "Figure-eight, 1 m amplitude, 0.5 rad/s, at 1 m, no disturbance",
        make: figure8,
    },
    Preset {
        name: "seed001-attitude-regulation",
        summary: crate::paper_presets::SEED001_REGULATION,
        make: crate::paper_presets::seed001_attitude_regulation,
    },
    Preset {
        name: "seed001-attitude-tracking",
        summary: crate::paper_presets::SEED001_TRACKING,
        make: crate::paper_presets::seed001_attitude_tracking,
    },
    Preset {
        name: "seed001-line",
        summary: crate::paper_presets::SEED001_LINE,
        make: crate::paper_presets::seed001_line,
    },
    Preset {
        name: "seed001-circle",
        summary: crate::paper_presets::SEED001_CIRCLE,
        make: crate::paper_presets::seed001_circle,
    },
    Preset {
        name: "seed002-position",
        summary: crate::paper_presets::SEED002_POSITION,
        make: crate::paper_presets::seed002_position,
    },
    Preset {
        name: "seed002-attitude",
        summary: crate::paper_presets::SEED002_ATTITUDE,
        make: crate::paper_presets::seed002_attitude,
    },
];

/// The seed-000 reference: take-off to 1 m, then a circle of radius 1 m at
/// 0.5 rad/s (the paper shows its trajectory only in a figure; SPEC §3).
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

fn seed000() -> Scenario {
    Scenario {
        name: "seed000".into(),
        description: summary("seed000"),
        plant: QuadParams::default(),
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
fn seed000_tuned() -> Scenario {
    let mut s = seed000();
    s.name = "seed000-tuned".into();
    s.description = summary("seed000-tuned");
    let g = &mut s.controller.dual_nn_smc;
    g.fk_x = 500.0;
    g.fk_y = 500.0;
    g.fk_z = 1000.0;
    s
}

fn hover() -> Scenario {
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
        disturbance: Disturbance::None,
        events: Events::default(),
        sim: SimSettings {
            duration: 20.0,
            ..SimSettings::default()
        },
        ..seed000()
    }
}

fn circle() -> Scenario {
    Scenario {
        name: "circle".into(),
        description: summary("circle"),
        events: Events::default(),
        ..seed000()
    }
}

fn figure8() -> Scenario {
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
        disturbance: Disturbance::None,
        events: Events::default(),
        ..seed000()
    }
}

fn summary(name: &str) -> String {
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

/// Overlay `over` onto `base`, table by table. A table whose `kind` differs
/// from the base's replaces it whole (a circle's fields do not leak into a step).
fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            let kind_changes =
                matches!((b.get("kind"), o.get("kind")), (Some(x), Some(y)) if x != y);
            if kind_changes {
                *b = o;
                return;
            }
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(bv) if bv.is_table() && v.is_table() => merge(bv, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

impl Scenario {
    /// Parse a TOML scenario. The optional top-level key `preset` names the base
    /// (default `seed000`); every other key overrides it. Errors name the field.
    pub fn from_toml(text: &str) -> Result<Scenario, ConfigError> {
        let mut user: toml::Table = text.parse().map_err(|e: toml::de::Error| ConfigError {
            field: String::new(),
            message: format!("TOML syntax: {e}"),
        })?;
        let base_name = match user.remove("preset") {
            None => "seed000".to_string(),
            Some(toml::Value::String(s)) => s,
            Some(other) => {
                return Err(ConfigError {
                    field: "preset".into(),
                    message: format!("must be a string, got {other}"),
                })
            }
        };
        let base = preset(&base_name).ok_or_else(|| ConfigError {
            field: "preset".into(),
            message: format!(
                "unknown preset `{base_name}`; known: {}",
                preset_names().collect::<Vec<_>>().join(", ")
            ),
        })?;
        if !user.contains_key("name") {
            user.insert(
                "name".into(),
                toml::Value::String(format!("{base_name}+file")),
            );
        }
        let mut merged = toml::Value::try_from(&base).map_err(|e| ConfigError {
            field: String::new(),
            message: format!("internal: preset does not serialise: {e}"),
        })?;
        merge(&mut merged, toml::Value::Table(user));
        let scenario: Scenario = serde_path_to_error::deserialize(merged).map_err(|e| {
            let path = e.path().to_string();
            ConfigError {
                field: if path == "." { String::new() } else { path },
                message: e.into_inner().to_string(),
            }
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Check every number; the first problem is returned, naming its field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.plant.validate("plant")?;
        self.controller.validate()?;
        self.reference.validate()?;
        self.disturbance.validate()?;
        if let Some(q) = &self.sim.quantizer {
            q.validate()?;
        }
        let s = &self.sim;
        let positive = |field: &str, v: f64, max: f64| -> Result<(), ConfigError> {
            if v.is_finite() && v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(ConfigError {
                    field: format!("sim.{field}"),
                    message: format!("must be in (0, {max}], got {v}"),
                })
            }
        };
        positive("duration", s.duration, 1e6)?;
        positive("control_dt", s.control_dt, 1.0)?;
        positive("integration_dt", s.integration_dt, 1.0)?;
        if !(s.metrics_start.is_finite() && s.metrics_start >= 0.0 && s.metrics_start < s.duration)
        {
            return Err(ConfigError {
                field: "sim.metrics_start".into(),
                message: format!("must be in [0, duration), got {}", s.metrics_start),
            });
        }
        if s.log_every == 0 {
            return Err(ConfigError {
                field: "sim.log_every".into(),
                message: "must be >= 1".into(),
            });
        }
        for (f, v) in [
            ("initial_position", s.initial_position),
            ("initial_attitude", s.initial_attitude),
            ("initial_velocity", s.initial_velocity),
            ("initial_rates", s.initial_rates),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(ConfigError {
                    field: format!("sim.{f}"),
                    message: "must be finite".into(),
                });
            }
        }
        for (i, ev) in self.events.param_change.iter().enumerate() {
            for (f, v) in [
                ("t", ev.t),
                ("mass", ev.mass),
                ("inertia", ev.inertia),
                ("drag", ev.drag),
            ] {
                if !(v.is_finite() && v >= 0.0) || (f != "t" && f != "drag" && v == 0.0) {
                    return Err(ConfigError {
                        field: format!("events.param_change[{i}].{f}"),
                        message: format!("must be finite and positive, got {v}"),
                    });
                }
            }
        }
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Build the runner (plant, controller from the registry, stepper).
    pub fn build(&self) -> Result<ScenarioSim, ConfigError> {
        self.validate()?;
        let ctx = ControllerContext {
            nominal: self.plant.clone(),
            control_dt: self.sim.control_dt,
            seed: self.sim.seed,
        };
        let ctrl = controller::build(&self.controller, &ctx)?;
        let plant = QuadPlant::new(self.plant.clone(), &self.sim.initial_state());
        let n = substeps(self.sim.control_dt, self.sim.integration_dt);
        let mut events = self.events.param_change.clone();
        events.sort_by(|a, b| a.t.total_cmp(&b.t));
        Ok(ScenarioSim {
            closed_loop: ClosedLoop::new(plant, self.plant.clone(), ctrl, self.sim.control_dt, n)
                .with_quantizer(self.sim.quantizer.as_ref()),
            base_params: self.plant.clone(),
            reference: self.reference.clone(),
            disturbance: self.disturbance.clone(),
            disturbance_state: self.disturbance.state(&self.plant),
            events,
            next_event: 0,
            total_steps: self.sim.total_steps(),
        })
    }
}

/// Runs a scenario through the one stepper.
#[derive(Clone)]
pub struct ScenarioSim {
    pub closed_loop: ClosedLoop,
    base_params: QuadParams,
    pub reference: Reference,
    pub disturbance: Disturbance,
    disturbance_state: crate::disturbance::DisturbanceState,
    events: Vec<ParamChange>,
    next_event: usize,
    pub total_steps: u64,
}

impl ScenarioSim {
    pub fn done(&self) -> bool {
        self.closed_loop.steps >= self.total_steps
    }

    /// The set-point the reference gives at time t.
    pub fn setpoint_at(&self, t: f64) -> Setpoint {
        self.reference.sample(t)
    }

    /// One control period. Events due at or before the step's start apply first;
    /// reference and disturbance are sampled at the start and held (ZOH).
    pub fn step(&mut self) -> StepStatus {
        let t = self.closed_loop.time();
        while let Some(ev) = self.events.get(self.next_event) {
            if ev.t > t + 1e-12 {
                break;
            }
            self.closed_loop.plant.params = self.base_params.scaled(ev.mass, ev.inertia, ev.drag);
            self.next_event += 1;
        }
        let sp = self.reference.sample(t);
        let x = &self.closed_loop.plant.x;
        let v = [x[6], x[7], x[8]];
        let d = self.disturbance.sample(
            &mut self.disturbance_state,
            t,
            self.closed_loop.control_dt,
            &v,
        );
        self.closed_loop.step(&sp, &d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_through_toml() {
        for p in PRESETS {
            let s = (p.make)();
            let text = format!("preset = \"{}\"\n{}", p.name, s.to_toml());
            let back = Scenario::from_toml(&text).unwrap();
            assert_eq!(back, s, "{}", p.name);
        }
    }

    #[test]
    fn partial_file_keeps_preset_defaults() {
        let s = Scenario::from_toml("preset = \"hover\"\n[plant]\nmass = 0.6\n").unwrap();
        assert_eq!(s.plant.mass, 0.6);
        assert_eq!(s.plant.ixx, QuadParams::default().ixx);
        assert_eq!(s.sim.duration, 20.0);
    }

    #[test]
    fn kind_change_replaces_table() {
        let s = Scenario::from_toml("[reference]\nkind = \"hover\"\nposition = [1.0, 2.0, 3.0]\n")
            .unwrap();
        assert_eq!(
            s.reference,
            Reference::Hover {
                position: [1.0, 2.0, 3.0],
                yaw: 0.0
            }
        );
    }
}

/// A finished run: the logged trace, the final status and how far it got.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub trace: crate::metrics::Trace,
    pub status: StepStatus,
    /// Time at which the run stopped (duration, or the crash time).
    pub t_end: f64,
    pub steps: u64,
    pub saturated_steps: u64,
}

impl ScenarioSim {
    /// Run to the end (or the first non-Ok status), logging every `log_every`-th
    /// step. `progress` is called every 1000 steps with the step count.
    pub fn run(&mut self, log_every: u32, mut progress: impl FnMut(u64)) -> RunResult {
        let mut trace = crate::metrics::Trace::new(self.closed_loop.columns());
        let mut row = Vec::with_capacity(trace.ncols());
        let every = log_every.max(1) as u64;
        let mut status = StepStatus::Ok;
        while !self.done() {
            let k = self.closed_loop.steps;
            status = self.step();
            if k % every == 0 || !status.is_ok() {
                self.closed_loop.record(&mut row);
                trace.push(&row);
            }
            if k % 1000 == 0 {
                progress(k);
            }
            if !status.is_ok() {
                break;
            }
        }
        RunResult {
            trace,
            status,
            t_end: self.closed_loop.time(),
            steps: self.closed_loop.steps,
            saturated_steps: self.closed_loop.saturated_steps,
        }
    }
}
