//! `DualNnSmc`: a registry controller alone (default the dual-NN SMC); state and
//! reference in, rotor-speed commands out.

use super::builder::*;
use super::quad_parts::*;
use super::{Causality, CosimModel, ModelInfo, StepResult, Variability};
use crate::controller::{ControlInput, Controller};
use crate::params::ParamTable;
use crate::quadrotor::{inverse_mixer, MixOutput, QuadParams, STATE_VARS};
use crate::scenario::SimSettings;
use crate::stepper::{clock_time, Piece, Split};

#[derive(Clone, Debug)]
pub struct CtrlOnlyLayout {
    pub(super) nominal: usize,
    pub(super) ctrl: CtrlLayout,
    pub(super) reference: RefLayout,
    pub(super) states: usize,
    pub(super) controls: usize,
    pub(super) signals: Vec<(usize, usize)>,
}

impl ModelLayout for CtrlOnlyLayout {
    fn build() -> (ModelInfo, Self) {
        let mut b = Builder::new();
        let nominal = b.params("", QuadParams::VARS);
        for v in &mut b.vars[nominal..] {
            v.variability = Variability::Fixed;
            v.description = format!(
                "Controller's vehicle model (allocation, feed-forward): {}",
                v.description
            );
        }
        let ctrl = ctrl_params(&mut b);
        let reference = ref_vars(&mut b, 1.0);
        let states = b.signals(Causality::Input, "", "", &STATE_VARS, "Measured ");
        let controls = control_outputs(&mut b);
        let signals = ctrl_signals(&mut b);
        (
            ModelInfo {
                name: "DualNnSmc",
                description: "Quadrotor controller alone: dual-NN adaptive sliding-mode control (seed 000) or another registry controller, with the thrust-priority mixer",
                vars: b.vars,
                default_step: SimSettings::default().control_dt,
                default_stop: 5.0,
                me: None,
            },
            CtrlOnlyLayout {
                nominal,
                ctrl,
                reference,
                states,
                controls,
                signals,
            },
        )
    }
}

#[derive(Clone)]
pub struct CtrlSim {
    pub(super) nominal: QuadParams,
    pub(super) controller: Box<dyn Controller>,
    pub(super) t0: f64,
    /// Updates done; the next one is at `t0 + steps·dt`.
    pub(super) steps: u64,
    /// Time to the next update instant (0 at an update instant), see [`Split`].
    pub(super) rest: f64,
    pub(super) prefilter: Prefilter,
    pub(super) u: [f64; 4],
    pub(super) mix: MixOutput,
}

/// A saved controller run: controller bytes, time, steps, rest of the period,
/// prefilter, last request and mixer output.
type CtrlSimSaved = (Vec<u8>, f64, u64, f64, Prefilter, [f64; 4], MixOutput);

/// The controller behind the `DualNnSmc` FMU.
pub type ControllerModel = Model<CtrlOnlyLayout, CtrlSim>;

impl ControllerModel {
    fn write_outputs(&mut self) {
        let Some(s) = &self.sim else { return };
        let l = &self.l;
        let att = s.controller.attitude_reference();
        write_controls(&mut self.values, l.controls, &s.u, &s.mix, &att);
        let sel = l.ctrl.selected(&self.values);
        write_signals(&mut self.values, &l.signals, sel, s.controller.as_ref());
    }
    fn build(&self, start_time: f64) -> Result<CtrlSim, String> {
        let l = &self.l;
        let nominal = plant_params(&self.values, l.nominal)?;
        let controller = build_controller(&self.values, &l.ctrl, &nominal)?;
        // Until the first step the command is the hover thrust.
        let u = [nominal.mass * nominal.g, 0.0, 0.0, 0.0];
        let mix = inverse_mixer(&nominal, &u);
        // The prefilter starts at the measured state given at initialisation.
        let prefilter = Prefilter::at_pose(&self.values, l.states);
        Ok(CtrlSim {
            nominal,
            controller,
            t0: start_time,
            steps: 0,
            rest: 0.0,
            prefilter,
            u,
            mix,
        })
    }
}

impl CosimModel for ControllerModel {
    fn get(&self, index: usize) -> f64 {
        self.values[index]
    }
    fn set(&mut self, index: usize, value: f64) -> Result<(), String> {
        if set_checked(&self.info, &mut self.values, index, value)? {
            if let Some(s) = &mut self.sim {
                let c = s.controller.as_mut();
                self.l.ctrl.set_gain(&self.values, c, index, value)?;
            }
        }
        Ok(())
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.sim = Some(self.build(start_time)?);
        self.write_outputs();
        Ok(())
    }
    fn step(&mut self, h: f64) -> Result<StepResult, String> {
        let l = self.l.clone();
        let s = self.sim.as_mut().ok_or_else(not_initialized)?;
        let dt = self.values[l.ctrl.control_dt];
        check_step(h, dt, "control period")?;
        l.ctrl.check_ordered(&self.values)?;
        let state: [f64; 12] = std::array::from_fn(|i| self.values[l.states + i]);
        // The controller's own clock: an update at every instant t0 + k·dt in
        // [t, t + h), the measured state held over the step (docs/fmu.md, "Timing").
        let mut split = Split::new(h, dt, clock_time(s.t0, s.steps, dt, s.rest));
        while let Some(piece) = split.next(&mut s.rest) {
            if piece != Piece::Update {
                continue;
            }
            let t = s.t0 + s.steps as f64 * dt;
            let sp = setpoint(&self.values, &l.reference, &mut s.prefilter, dt);
            let u = s.controller.update(&ControlInput {
                t,
                dt,
                setpoint: &sp,
                state: &state,
            });
            s.steps += 1;
            if u.iter().any(|u| !u.is_finite()) {
                // a measured state far beyond what the law can act on; an
                // adaptive law keeps the non-finite weights, so it cannot go on.
                // The outputs keep the last finite command: a host that reads
                // them after this step (libcosim does) gets no NaN.
                return Ok(StepResult::Terminated {
                    reason: format!("the controller's command at t = {t} s is not finite"),
                    last_successful_time: t,
                });
            }
            s.u = u;
            s.mix = inverse_mixer(&s.nominal, &s.u);
        }
        self.write_outputs();
        Ok(StepResult::Ok)
    }
    fn time(&self) -> f64 {
        self.sim
            .as_ref()
            .map(|s| clock_time(s.t0, s.steps, self.values[self.l.ctrl.control_dt], s.rest))
            .unwrap_or(0.0)
    }
    fn save(&self) -> Vec<u8> {
        self.save_with(self.sim.as_ref().map(|s| {
            (
                s.controller.save_state(),
                s.t0,
                s.steps,
                s.rest,
                s.prefilter.clone(),
                s.u,
                s.mix,
            )
        }))
    }
    fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
        let saved = self.read_saved::<CtrlSimSaved>(bytes)?;
        let old = std::mem::replace(&mut self.values, saved.values);
        match saved.sim {
            None => self.sim = None,
            Some((bytes, t0, steps, rest, prefilter, u, mix)) => {
                let mut sim = match self.build(t0) {
                    Ok(s) => s,
                    Err(e) => {
                        self.values = old;
                        return Err(e);
                    }
                };
                sim.controller.load_state(&bytes)?;
                sim.steps = steps;
                sim.rest = rest;
                sim.prefilter = prefilter;
                sim.u = u;
                sim.mix = mix;
                self.sim = Some(sim);
            }
        }
        self.write_outputs();
        Ok(())
    }
    frame_methods!();
}

pub(super) fn info() -> ModelInfo {
    CtrlOnlyLayout::build().0
}
