//! `QuadrotorPlant`: the plant alone; rotor-speed commands in, state out.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::builder::*;
use super::quad_parts::*;
use super::{Causality, CosimModel, ModelInfo, StepResult};
use crate::integrator::substeps;
use crate::params::ParamTable;
use crate::quadrotor::{QuadParams, STATE_VARS};
use crate::scenario::SimSettings;
use crate::stepper::QuadPlant;

#[derive(Clone, Debug)]
pub(super) struct PlantOnlyLayout {
    pub(super) plant: PlantLayout,
    pub(super) omega: usize,
    pub(super) states: usize,
    pub(super) rotor_speeds: usize,
}

pub(super) fn plant_layout() -> (ModelInfo, PlantOnlyLayout) {
    let mut b = Builder::new();
    let (params, integration_dt, x0) = plant_params_vars(&mut b);
    let hover = QuadParams::default().hover_omega();
    let omega = b.vars.len();
    for i in 1..=4 {
        b.input(&format!("omega{i}"), "rad/s", hover, (0.0, 1e5), &format!("Rotor {i} speed command (held over the step; clamped to [0, omega_max] by the actuator)"));
    }
    let (disturbance, scales) = plant_inputs(&mut b);
    let states = b.signals(Causality::Output, "", "", &STATE_VARS, "");
    let rotor_speeds = b.vars.len();
    for i in 1..=4 {
        b.output(
            &format!("rotor_speed{i}"),
            "rad/s",
            &format!("Actual speed of rotor {i}"),
        );
    }
    (
        ModelInfo {
            name: "QuadrotorPlant",
            description:
                "Quadrotor plant of seed 000 (docs/model.md#quadrotor-plant): rotor-speed inputs, 12 rigid-body states",
            vars: b.vars,
            default_step: SimSettings::default().control_dt,
            default_stop: 5.0,
        },
        PlantOnlyLayout {
            plant: PlantLayout {
                params,
                integration_dt,
                x0,
                disturbance,
                scales,
            },
            omega,
            states,
            rotor_speeds,
        },
    )
}

#[derive(Clone, Serialize, Deserialize)]
pub(super) struct PlantSim {
    pub(super) plant: QuadPlant,
    pub(super) base: QuadParams,
    pub(super) time: f64,
}

#[derive(Serialize, Deserialize)]
pub(super) struct PlantSaved {
    pub(super) values: Vec<f64>,
    pub(super) dirty: bool,
    pub(super) sim: Option<PlantSim>,
}

/// The plant behind the `QuadrotorPlant` FMU.
#[derive(Clone)]
pub struct PlantModel {
    info: Arc<ModelInfo>,
    l: Arc<PlantOnlyLayout>,
    values: Vec<f64>,
    dirty: bool,
    sim: Option<PlantSim>,
}

impl PlantModel {
    pub fn new() -> Self {
        let (info, l) = plant_layout();
        PlantModel {
            values: starts(&info.vars),
            info: Arc::new(info),
            l: Arc::new(l),
            dirty: false,
            sim: None,
        }
    }
    fn write_outputs(&mut self) {
        let Some(s) = &self.sim else { return };
        let l = &self.l;
        self.values[l.states..l.states + 12].copy_from_slice(&s.plant.state());
        self.values[l.rotor_speeds..l.rotor_speeds + 4].copy_from_slice(&s.plant.rotor_speeds());
    }
}

impl Default for PlantModel {
    fn default() -> Self {
        Self::new()
    }
}

impl CosimModel for PlantModel {
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn get(&self, index: usize) -> f64 {
        self.values[index]
    }
    fn set(&mut self, index: usize, value: f64) -> Result<(), String> {
        if set_checked(&self.info, &mut self.values, index, value)? {
            let p = &self.l.plant;
            if (p.params..p.params + QuadParams::VARS.len()).contains(&index)
                || (p.scales..p.scales + 3).contains(&index)
            {
                self.dirty = true;
            }
        }
        Ok(())
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let p = &self.l.plant;
        let base = plant_params(&self.values, p.params)?;
        let mut plant = QuadPlant::new(base.clone(), &x0(&self.values, p.x0));
        plant.params = scaled_params(&self.values, &base, p.scales);
        self.sim = Some(PlantSim {
            plant,
            base,
            time: start_time,
        });
        self.dirty = false;
        self.write_outputs();
        Ok(())
    }
    fn step(&mut self, h: f64) -> Result<StepResult, String> {
        let l = self.l.clone();
        let s = self.sim.as_mut().ok_or_else(not_initialized)?;
        check_step(h)?;
        if self.dirty {
            s.base = plant_params(&self.values, l.plant.params)?;
            s.plant.params = scaled_params(&self.values, &s.base, l.plant.scales);
            self.dirty = false;
        }
        let omega: [f64; 4] =
            std::array::from_fn(|i| self.values[l.omega + i].min(s.plant.params.omega_max));
        let d: [f64; 6] = std::array::from_fn(|i| self.values[l.plant.disturbance + i]);
        let n = substeps(h, self.values[l.plant.integration_dt]);
        let t = s.time;
        let status = s.plant.advance(&omega, &d, h, n);
        s.time = t + h;
        let r = status_result(status, t, s.time).unwrap_or(StepResult::Ok);
        self.write_outputs();
        Ok(r)
    }
    fn time(&self) -> f64 {
        self.sim.as_ref().map(|s| s.time).unwrap_or(0.0)
    }
    fn reset(&mut self) {
        self.values = starts(&self.info.vars);
        self.sim = None;
        self.dirty = false;
    }
    fn save(&self) -> Vec<u8> {
        bincode::serialize(&PlantSaved {
            values: self.values.clone(),
            dirty: self.dirty,
            sim: self.sim.clone(),
        })
        .expect("state serialises")
    }
    fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
        let s: PlantSaved =
            bincode::deserialize(bytes).map_err(|e| format!("bad FMU state: {e}"))?;
        if s.values.len() != self.values.len() {
            return Err("FMU state belongs to another model".into());
        }
        self.values = s.values;
        self.dirty = s.dirty;
        self.sim = s.sim;
        self.write_outputs();
        Ok(())
    }
    fn boxed_clone(&self) -> Box<dyn CosimModel> {
        Box::new(self.clone())
    }
}

pub(super) fn info() -> ModelInfo {
    plant_layout().0
}
