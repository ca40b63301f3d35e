//! `Quadrotor`: the closed loop (plant, mixer and a registry controller) as one model.

use serde::{Deserialize, Serialize};

use super::builder::*;
use super::quad_parts::*;
use super::{CosimModel, ModelInfo, StepResult};
use crate::integrator::substeps;
use crate::quadrotor::QuadParams;
use crate::scenario::SimSettings;
use crate::stepper::{ClosedLoop, LastStep, QuadPlant};

#[derive(Clone, Debug)]
pub struct QuadLayout {
    pub(super) plant: PlantLayout,
    pub(super) ctrl: CtrlLayout,
    pub(super) reference: RefLayout,
    pub(super) states: usize,
    pub(super) rotor_speeds: usize,
    pub(super) controls: usize,
    pub(super) signals: Vec<(usize, usize)>,
}

impl ModelLayout for QuadLayout {
    fn build() -> (ModelInfo, Self) {
        let mut b = Builder::new();
        let params = plant_params_vars(&mut b);
        let ctrl = ctrl_params(&mut b);
        let reference = ref_vars(&mut b, 1.0);
        let inputs = plant_inputs(&mut b);
        let (states, rotor_speeds) = plant_outputs(&mut b);
        let controls = control_outputs(&mut b);
        let signals = ctrl_signals(&mut b);
        let sim = SimSettings::default();
        (
            ModelInfo {
                name: "Quadrotor",
                description: "Quadrotor closed loop (seed 000 plant + a registry controller, default the dual-NN adaptive SMC)",
                vars: b.vars,
                default_step: sim.control_dt,
                default_stop: 20.0,
                me: None,
            },
            QuadLayout {
                plant: PlantLayout::new(params, inputs),
                ctrl,
                reference,
                states,
                rotor_speeds,
                controls,
                signals,
            },
        )
    }
}

#[derive(Clone)]
pub struct QuadSim {
    pub(super) cl: ClosedLoop,
    pub(super) base: QuadParams,
    pub(super) prefilter: Prefilter,
}

#[derive(Serialize, Deserialize)]
pub(super) struct QuadSimSaved {
    pub(super) plant: QuadPlant,
    pub(super) mixer_params: QuadParams,
    pub(super) controller: Vec<u8>,
    pub(super) t0: f64,
    pub(super) steps: u64,
    pub(super) rest: f64,
    pub(super) saturated_steps: u64,
    pub(super) last: LastStep,
    pub(super) base: QuadParams,
    pub(super) prefilter: Prefilter,
}

/// The closed loop behind the `Quadrotor` FMU.
pub type QuadrotorModel = Model<QuadLayout, QuadSim>;

impl QuadrotorModel {
    fn write_outputs(&mut self) {
        let Some(s) = &self.sim else { return };
        let l = &self.l;
        write_plant_outputs(&mut self.values, (l.states, l.rotor_speeds), &s.cl.plant);
        let last = &s.cl.last;
        write_controls(
            &mut self.values,
            l.controls,
            &last.u_request,
            &last.mix,
            &last.attitude_ref,
        );
        let sel = l.ctrl.selected(&self.values);
        write_signals(&mut self.values, &l.signals, sel, s.cl.controller.as_ref());
    }

    fn build(&self, start_time: f64) -> Result<QuadSim, String> {
        let l = &self.l;
        let v = &self.values;
        let (params, scaled) = l.plant.params_of(v)?;
        let ctrl = build_controller(v, &l.ctrl, &params)?;
        let plant = QuadPlant::new(params.clone(), &x0(v, l.plant.x0));
        let dt = v[l.ctrl.control_dt];
        let n = substeps(dt, v[l.plant.integration_dt]);
        check_rk4_step(&scaled, dt / n as f64)?;
        let mut cl = ClosedLoop::new(plant, params.clone(), ctrl, dt, n);
        cl.t0 = start_time;
        cl.plant.params = scaled;
        // The prefilter starts where the vehicle starts.
        let prefilter = Prefilter::at_pose(v, l.plant.x0);
        Ok(QuadSim {
            cl,
            base: params,
            prefilter,
        })
    }
}

impl CosimModel for QuadrotorModel {
    fn warnings(&self) -> Vec<String> {
        hover_warnings(self.sim.as_ref().map(|s| &s.cl.plant.params))
    }
    #[inline]
    fn get(&self, index: usize) -> f64 {
        self.values[index]
    }
    fn set(&mut self, index: usize, value: f64) -> Result<(), String> {
        if !set_checked(&self.info, &mut self.values, index, value)? {
            return Ok(());
        }
        let l = &self.l;
        self.dirty |= l.plant.changes_params(index);
        if let Some(s) = &mut self.sim {
            let c = s.cl.controller.as_mut();
            l.ctrl.set_gain(&self.values, c, index, value)?;
        }
        Ok(())
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.sim = Some(self.build(start_time)?);
        self.dirty = false;
        self.write_outputs();
        Ok(())
    }
    fn step(&mut self, h: f64) -> Result<StepResult, String> {
        let l = self.l.clone();
        let s = self.sim.as_mut().ok_or_else(not_initialized)?;
        check_step(h, s.cl.control_dt, "control period")?;
        l.ctrl.check_ordered(&self.values)?;
        if self.dirty {
            let (base, scaled) = l.plant.params_of(&self.values)?;
            check_rk4_step(&scaled, s.cl.control_dt / s.cl.substeps as f64)?;
            (s.base, s.cl.plant.params) = (base, scaled);
            self.dirty = false;
        }
        let d = l.plant.disturbance_of(&self.values);
        let (values, prefilter) = (&self.values, &mut s.prefilter);
        let dt = s.cl.control_dt;
        let a =
            s.cl.advance(h, &d, || setpoint(values, &l.reference, prefilter, dt));
        let result = status_result(a.status, a.piece_start, s.cl.time()).unwrap_or(StepResult::Ok);
        self.write_outputs();
        Ok(result)
    }
    fn time(&self) -> f64 {
        self.sim.as_ref().map(|s| s.cl.time()).unwrap_or(0.0)
    }
    fn save(&self) -> Vec<u8> {
        self.save_with(self.sim.as_ref().map(|s| QuadSimSaved {
            plant: s.cl.plant.clone(),
            mixer_params: s.cl.mixer_params.clone(),
            controller: s.cl.controller.save_state(),
            t0: s.cl.t0,
            steps: s.cl.steps,
            rest: s.cl.rest,
            saturated_steps: s.cl.saturated_steps,
            last: s.cl.last.clone(),
            base: s.base.clone(),
            prefilter: s.prefilter.clone(),
        }))
    }
    fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
        let saved = self.read_saved::<QuadSimSaved>(bytes)?;
        let old = std::mem::replace(&mut self.values, saved.values);
        let restored = match saved.sim {
            None => None,
            Some(ss) => {
                let mut sim = match self.build(ss.t0) {
                    Ok(s) => s,
                    Err(e) => {
                        self.values = old;
                        return Err(e);
                    }
                };
                sim.cl.plant = ss.plant;
                sim.cl.mixer_params = ss.mixer_params;
                sim.cl.controller.load_state(&ss.controller)?;
                sim.cl.steps = ss.steps;
                sim.cl.rest = ss.rest;
                sim.cl.saturated_steps = ss.saturated_steps;
                sim.cl.last = ss.last;
                sim.base = ss.base;
                sim.prefilter = ss.prefilter;
                Some(sim)
            }
        };
        self.sim = restored;
        self.dirty = saved.dirty;
        self.write_outputs();
        Ok(())
    }
    frame_methods!();
}

pub(super) fn info() -> ModelInfo {
    QuadLayout::build().0
}
