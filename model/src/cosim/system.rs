//! Systems of co-simulation models, exchanged as SSP 1.0 packages (docs/fmu.md,
//! "SSP package"): which models of [`super::MODELS`] are instantiated, how
//! they connect (every output of one feeds the input of the same name of
//! another), and the parameter set, taken from a built-in scenario. The SSP
//! files are written from this by `fmu-tool ssp`; nothing here knows SSP.

use super::{model, Causality, Kind, ModelInfo};
use crate::controller::{self, ControllerConfig};
use crate::params::ParamTable;
use crate::quadrotor::{QuadParams, STATE_VARS};
use crate::scenario;

/// One system of connected co-simulation models.
pub struct SystemEntry {
    pub name: &'static str,
    pub description: &'static str,
    /// (instance name, model name in [`super::MODELS`]).
    pub components: &'static [(&'static str, &'static str)],
    /// The built-in scenario whose plant, controller, timing and initial state
    /// the parameter set carries.
    pub scenario: &'static str,
    /// Inputs and parameters set to other values than the scenario's: the
    /// set-point the system holds (it has no trajectory source).
    pub setpoint: &'static [(&'static str, f64)],
    /// Default experiment [s].
    pub stop_time: f64,
}

/// Every system (each becomes `target/fmu/<name>.ssp`).
pub const SYSTEMS: &[SystemEntry] = &[SystemEntry {
    name: "QuadrotorPair",
    description: "QuadrotorPlant and the DualNnSmc controller (FMI 2.0 co-simulation): the 12 states to the controller, the 4 rotor-speed commands to the plant",
    components: &[("plant", "QuadrotorPlant"), ("controller", "DualNnSmc")],
    scenario: "seed000",
    setpoint: &[
        ("x_ref", 0.5),
        ("y_ref", -0.3),
        ("z_ref", 1.2),
        ("yaw_ref", 0.2),
        ("use_reference_derivatives", 0.0),
    ],
    stop_time: 10.0,
}];

pub fn system(name: &str) -> Option<&'static SystemEntry> {
    SYSTEMS.iter().find(|s| s.name == name)
}

/// One connection: (start component, output) → (end component, input).
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    pub from: &'static str,
    pub output: String,
    pub to: &'static str,
    pub input: String,
}

impl SystemEntry {
    /// The components' variable tables, in component order.
    pub fn infos(&self) -> Result<Vec<ModelInfo>, String> {
        self.components
            .iter()
            .map(|(inst, m)| {
                model(m).map(|e| (e.info)()).ok_or_else(|| {
                    format!("{}: component `{inst}`: unknown model `{m}`", self.name)
                })
            })
            .collect()
    }

    /// Every output of a component that has an input of the same name in
    /// another component.
    pub fn connections(&self) -> Result<Vec<Connection>, String> {
        let infos = self.infos()?;
        let mut out = Vec::new();
        for (a, ia) in self.components.iter().zip(&infos) {
            for (b, ib) in self.components.iter().zip(&infos) {
                if a.0 == b.0 {
                    continue;
                }
                for v in ia.vars.iter().filter(|v| v.causality == Causality::Output) {
                    if ib
                        .vars
                        .iter()
                        .any(|w| w.causality == Causality::Input && w.name == v.name)
                    {
                        out.push(Connection {
                            from: a.0,
                            output: v.name.clone(),
                            to: b.0,
                            input: v.name.clone(),
                        });
                    }
                }
            }
        }
        Ok(out)
    }

    /// The parameter set of component `k`: every parameter (the scenario's
    /// value where the scenario defines it, else the model's start value) and
    /// the set-point inputs. (name, kind, value).
    pub fn parameters(&self, k: usize) -> Result<Vec<(String, Kind, f64)>, String> {
        let s = scenario::preset(self.scenario)
            .ok_or_else(|| format!("{}: unknown scenario `{}`", self.name, self.scenario))?;
        // The models' gains are the registry defaults: the scenario must use them.
        if s.controller != ControllerConfig::default() {
            return Err(format!(
                "{}: scenario `{}` sets controller gains the FMUs do not take from it",
                self.name, self.scenario
            ));
        }
        let initial: Vec<f64> = [
            s.sim.initial_position,
            s.sim.initial_attitude,
            s.sim.initial_velocity,
            s.sim.initial_rates,
        ]
        .concat();
        let from_scenario = |name: &str| -> Option<f64> {
            if let Some(i) = QuadParams::VARS.iter().position(|v| v.name == name) {
                return s.plant.get(i);
            }
            if let Some(i) = STATE_VARS
                .iter()
                .position(|v| format!("{}_0", v.name) == name)
            {
                return Some(initial[i]);
            }
            match name {
                "integration_dt" => Some(s.sim.integration_dt),
                "control_dt" => Some(s.sim.control_dt),
                "seed" => Some(s.sim.seed as f64),
                "controller" => controller::index_of(&s.controller.name).map(|i| i as f64),
                _ => None,
            }
        };
        let info = &self.infos()?[k];
        let mut out = Vec::new();
        for v in &info.vars {
            let set = self
                .setpoint
                .iter()
                .find(|(n, _)| *n == v.name)
                .map(|p| p.1);
            let value = match v.causality {
                Causality::Parameter => set.or_else(|| from_scenario(&v.name)).unwrap_or(v.start),
                Causality::Input => match set {
                    Some(x) => x,
                    None => continue,
                },
                _ => continue,
            };
            v.check(value)?;
            out.push((v.name.clone(), v.kind, value));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pair_connects_states_and_rotor_commands() {
        let sys = system("QuadrotorPair").unwrap();
        let c = sys.connections().unwrap();
        let to_ctrl: Vec<&str> = c
            .iter()
            .filter(|c| c.to == "controller")
            .map(|c| c.input.as_str())
            .collect();
        let to_plant: Vec<&str> = c
            .iter()
            .filter(|c| c.to == "plant")
            .map(|c| c.input.as_str())
            .collect();
        let states: Vec<&str> = STATE_VARS.iter().map(|v| v.name).collect();
        assert_eq!(to_ctrl, states);
        assert_eq!(to_plant, ["omega1", "omega2", "omega3", "omega4"]);
        let ctrl = sys.parameters(1).unwrap();
        let get = |n: &str| ctrl.iter().find(|p| p.0 == n).map(|p| p.2);
        assert_eq!(get("z_ref"), Some(1.2));
        assert_eq!(get("use_reference_derivatives"), Some(0.0));
        assert_eq!(get("mass"), Some(QuadParams::default().mass));
        assert_eq!(get("x_dot"), None, "measured states are connected, not set");
    }
}
