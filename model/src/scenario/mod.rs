//! Scenario configuration (TOML): the tables of a scenario file, parsing on top
//! of a preset, and validation that names the field. The presets are in
//! `presets/`, the runner in `runner.rs`.

mod config_error;
pub mod presets;
mod runner;

pub use presets::seed000::seed000_reference;
pub use presets::{preset, preset_names, Claim, Preset, PRESETS};
pub use runner::{RunEnd, RunResult, ScenarioSim};

use serde::{Deserialize, Serialize};

use crate::controller::ControllerConfig;
use crate::disturbance::Disturbance;
use crate::params::{Num, ParamError, ParamTable, VarSpec};
use crate::quadrotor::QuadParams;
use crate::reference::Reference;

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
            control_dt: CONTROL_DT.start,
            integration_dt: INTEGRATION_DT.start,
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
    /// The initial pose [x, y, z, yaw] a waypoint route starts from.
    pub fn initial_pose(&self) -> [f64; 4] {
        let p = self.initial_position;
        [p[0], p[1], p[2], self.initial_attitude[2]]
    }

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
    /// `[nominal]`: the vehicle as the controller and its mixer know it, where
    /// it differs from the `[plant]` that flies; a key it does not give is the
    /// plant's. Without it the controller knows the plant exactly. A campaign
    /// that varies `plant.*` sets it to the base's plant, so that its draws are
    /// uncertainty the controllers are not told of.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<QuadParams>,
    pub controller: ControllerConfig,
    pub reference: Reference,
    pub disturbance: Disturbance,
    pub events: Events,
    pub sim: SimSettings,
}

/// A config error, naming the field (`plant.mass`) where there is one: the one
/// field-naming error type of the model ([`ParamError`]).
pub type ConfigError = ParamError;

/// The control period's declaration, shared by the scenario's `[sim]` table and
/// the FMU's `control_dt` parameter.
pub const CONTROL_DT: VarSpec = VarSpec {
    name: "control_dt",
    unit: "s",
    start: 0.001,
    min: 1e-6,
    max: 1.0,
    tunable: false,
    description: "Control period (controller rate = 1/control_dt)",
    adapted: None,
};

/// The longest RK4 step's declaration, shared by the scenario's `[sim]` table,
/// the quadrotor FMUs' `integration_dt` parameter and the bridge's
/// `--integration-dt`. The plant takes ceil(period / integration_dt) equal
/// steps per period, so the lower bound keeps that count finite: at 1e-7 s a
/// 1 ms control period is 10,000 steps. (A bound of 0 let 1e-300 through, and
/// the run never finished its first period.)
pub const INTEGRATION_DT: VarSpec = VarSpec {
    name: "integration_dt",
    unit: "s",
    start: 0.001,
    min: 1e-7,
    max: 1.0,
    tunable: false,
    description: "Longest internal RK4 step; the plant is sub-stepped inside each step",
    adapted: None,
};

/// Overlay `over` onto `base`, table by table. A table whose `kind` differs
/// from the base's replaces it whole (a circle's fields do not leak into a step).
/// Every front end that layers scenario values (a file on its preset, Python
/// overrides on a file) merges with this.
pub fn merge(base: &mut toml::Value, over: toml::Value) {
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
    /// The vehicle as the controller knows it: `[nominal]`, else the plant.
    pub fn nominal(&self) -> &QuadParams {
        self.nominal.as_ref().unwrap_or(&self.plant)
    }

    /// Parse a TOML scenario. The optional top-level key `preset` names the base
    /// (default `seed000`); every other key overrides it. Errors name the field.
    pub fn from_toml(text: &str) -> Result<Scenario, ConfigError> {
        let mut user: toml::Table = text.parse().map_err(|e: toml::de::Error| ConfigError {
            field: String::new(),
            message: if e.message().contains("number too large") {
                format!("TOML syntax: {e}(a TOML integer is at most {})", i64::MAX)
            } else {
                format!("TOML syntax: {e}")
            },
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
            message: crate::params::unknown_name_message("preset", &base_name, preset_names()),
        })?;
        // the preset's description would describe what the file may have changed
        // ("no disturbance" under the file's [disturbance]): it says which tables
        let changed: Vec<String> = user
            .keys()
            .filter(|k| !matches!(k.as_str(), "name" | "description"))
            .map(|k| format!("[{k}]"))
            .collect();
        if !user.contains_key("description") && !changed.is_empty() {
            user.insert(
                "description".into(),
                toml::Value::String(format!(
                    "{} (preset {base_name}; the file sets {})",
                    base.description,
                    changed.join(", ")
                )),
            );
        }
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
        tables_stay_tables(&merged, &user, "")?;
        merge(&mut merged, toml::Value::Table(user));
        let scenario = Scenario::from_document(merged)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Read a whole scenario document (every table present, as a preset
    /// serialises), without [`Scenario::validate`]. A value of the wrong type or
    /// an unknown key is an error that names its full path.
    pub fn from_document(mut doc: toml::Value) -> Result<Scenario, ConfigError> {
        // `[nominal]` gives what differs from `[plant]`: the rest is the plant's
        if let Some(t) = doc.as_table_mut() {
            if let Some(nominal) = t.remove("nominal") {
                let mut full = t
                    .get("plant")
                    .cloned()
                    .unwrap_or_else(|| toml::Value::Table(Default::default()));
                merge(&mut full, nominal);
                t.insert("nominal".into(), full);
            }
        }
        serde_path_to_error::deserialize(doc.clone())
            .map_err(|e| config_error::explain(&e.path().to_string(), &e.inner().to_string(), &doc))
    }

    /// Check every number; the first problem is returned, naming its field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.plant.validate("plant")?;
        if let Some(n) = &self.nominal {
            n.validate("nominal")?;
        }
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
                    message: format!("must be in (0, {}], got {}", Num(max), Num(v)),
                })
            }
        };
        positive("duration", s.duration, 1e6)?;
        crate::params::check(&CONTROL_DT, "sim", s.control_dt)?;
        crate::params::check(&INTEGRATION_DT, "sim", s.integration_dt)?;
        if s.total_steps() == 0 {
            return Err(ConfigError {
                field: "sim.duration".into(),
                message: format!(
                    "{} s is less than half a control step (control_dt = {} s): the run would have no step",
                    Num(s.duration),
                    Num(s.control_dt)
                ),
            });
        }
        if !(s.metrics_start.is_finite() && s.metrics_start >= 0.0 && s.metrics_start < s.duration)
        {
            return Err(ConfigError {
                field: "sim.metrics_start".into(),
                message: format!(
                    "must be in [0, sim.duration) = [0, {}), got {}",
                    Num(s.duration),
                    Num(s.metrics_start)
                ),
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
        if s.initial_position[2] < 0.0 {
            // the ground contact would lift it to z = 0 in the first step
            return Err(ConfigError {
                field: "sim.initial_position".into(),
                message: format!(
                    "z = {} m is below the ground (z = 0, up positive)",
                    Num(s.initial_position[2])
                ),
            });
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
                        message: format!("must be finite and positive, got {}", Num(v)),
                    });
                }
            }
            // the plant it makes is within the `[plant]` ranges too
            let scaled = self.plant.scaled(ev.mass, ev.inertia, ev.drag);
            if let Err(e) = scaled.validate("plant") {
                return Err(ConfigError {
                    field: format!("events.param_change[{i}]"),
                    message: format!("the plant it makes has {}: {}", e.field, e.message),
                });
            }
        }
        self.check_rk4_step()
    }

    /// The plant's drag against the RK4 step the run takes (its integration
    /// step fitted into the control period), as configured and after each
    /// parameter change that comes within the run.
    fn check_rk4_step(&self) -> Result<(), ConfigError> {
        let s = &self.sim;
        let h = s.control_dt / crate::integrator::substeps(s.control_dt, s.integration_dt) as f64;
        if let Err(e) = self.plant.check_rk4_step(h) {
            let (_, drag, _) = self.plant.fastest_drag_rate();
            return Err(ConfigError {
                field: format!("plant.{drag}"),
                message: format!("{e}: lower sim.integration_dt or the drag"),
            });
        }
        for (i, ev) in self.events.param_change.iter().enumerate() {
            if ev.t >= s.duration {
                continue;
            }
            let p = self.plant.scaled(ev.mass, ev.inertia, ev.drag);
            if let Err(e) = p.check_rk4_step(h) {
                return Err(ConfigError {
                    field: format!("events.param_change[{i}]"),
                    message: format!(
                        "the plant it makes (mass × {}, inertia × {}, drag × {}): {e}",
                        Num(ev.mass),
                        Num(ev.inertia),
                        Num(ev.drag)
                    ),
                });
            }
        }
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Where the document has a table (`[plant]`, `[controller.pd]`), the user's
/// value is a table too: serde would read `plant = [5.0]` by position, as the
/// mass, and keep the preset's other fields without a word.
fn tables_stay_tables(
    base: &toml::Value,
    user: &toml::Table,
    path: &str,
) -> Result<(), ConfigError> {
    for (key, value) in user {
        let Some(b) = base.get(key.as_str()) else {
            continue;
        };
        let field = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        match (b, value) {
            (toml::Value::Table(_), toml::Value::Table(u)) => tables_stay_tables(b, u, &field)?,
            (toml::Value::Table(_), other) => {
                return Err(ConfigError {
                    message: format!(
                        "expected a table ([{field}] with its keys, or {key} = {{ … }}), got {} {other}",
                        if other.is_array() { "the array" } else { "the value" }
                    ),
                    field,
                })
            }
            _ => {}
        }
    }
    Ok(())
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
