//! The scenario runner: feeds the one stepper from the scenario's reference,
//! disturbances and parameter-change events.

use std::ops::ControlFlow;

use crate::controller::{self, ControllerContext, Setpoint};
use crate::disturbance::Disturbance;
use crate::integrator::substeps;
use crate::quadrotor::QuadParams;
use crate::reference::Reference;
use crate::sink::RowSink;
use crate::stepper::{ClosedLoop, Command, Plant, QuadPlant, StepStatus};

use super::{ConfigError, ParamChange, Scenario};

impl Scenario {
    /// Build the runner (plant, controller from the registry, stepper).
    pub fn build(&self) -> Result<ScenarioSim, ConfigError> {
        let plant = QuadPlant::new(self.plant.clone(), &self.sim.initial_state());
        self.build_with(plant)
    }

    /// The runner around a given plant (the native one for [`Scenario::build`];
    /// an imported plant FMU in the CLI), started in this scenario's initial state.
    pub fn build_with<P: Plant>(&self, plant: P) -> Result<ScenarioSim<P>, ConfigError> {
        self.validate()?;
        let ctx = ControllerContext {
            nominal: self.nominal().clone(),
            control_dt: self.sim.control_dt,
            seed: self.sim.seed,
        };
        let ctrl = controller::build(&self.controller, &ctx)?;
        let n = substeps(self.sim.control_dt, self.sim.integration_dt);
        let mut events = self.events.param_change.clone();
        events.sort_by(|a, b| a.t.total_cmp(&b.t));
        Ok(ScenarioSim {
            // the mixer is the controller's: it allocates with the nominal model
            closed_loop: ClosedLoop::new(
                plant,
                self.nominal().clone(),
                ctrl,
                self.sim.control_dt,
                n,
            )
            .with_quantizer(self.sim.quantizer.as_ref()),
            base_params: self.plant.clone(),
            reference: self.reference.from_initial_pose(self.sim.initial_pose()),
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
pub struct ScenarioSim<P: Plant = QuadPlant> {
    pub closed_loop: ClosedLoop<P>,
    base_params: QuadParams,
    pub reference: Reference,
    pub disturbance: Disturbance,
    disturbance_state: crate::disturbance::DisturbanceState,
    events: Vec<ParamChange>,
    next_event: usize,
    pub total_steps: u64,
}

impl<P: Plant> ScenarioSim<P> {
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
        let (sp, d) = self.inputs();
        self.closed_loop.step(&sp, &d)
    }

    /// One control period with the command given from outside (the controller is
    /// not called); events, reference and disturbance as in [`ScenarioSim::step`].
    pub fn step_command(&mut self, command: &Command) -> StepStatus {
        let (sp, d) = self.inputs();
        self.closed_loop.step_command(command, &sp, &d)
    }

    /// At the start of a control period: apply the events due, and sample the
    /// set-point and the disturbance (held over the period).
    fn inputs(&mut self) -> (Setpoint, [f64; 6]) {
        let t = self.closed_loop.time();
        while let Some(ev) = self.events.get(self.next_event) {
            if ev.t > t + 1e-12 {
                break;
            }
            self.closed_loop
                .plant
                .scale_params(&self.base_params, ev.mass, ev.inertia, ev.drag);
            self.next_event += 1;
        }
        let sp = self.reference.sample(t);
        let x = self.closed_loop.plant.state();
        let v = [x[6], x[7], x[8]];
        let d = self.disturbance.sample(
            &mut self.disturbance_state,
            t,
            self.closed_loop.control_dt,
            &v,
        );
        (sp, d)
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

impl<P: Plant> ScenarioSim<P> {
    /// Run to the end (or the first non-Ok status), logging every `log_every`-th
    /// step into an in-memory trace. `progress` is called every 1000 steps with
    /// the step count.
    pub fn run(&mut self, log_every: u32, mut progress: impl FnMut(u64)) -> RunResult {
        let mut trace = crate::metrics::Trace::new(self.closed_loop.columns());
        let end = self.run_with(log_every, &mut trace, |k| {
            progress(k);
            ControlFlow::Continue(())
        });
        RunResult {
            trace,
            status: end.status,
            t_end: end.t_end,
            steps: end.steps,
            saturated_steps: end.saturated_steps,
        }
    }

    /// The run loop: every `log_every`-th step (and the step that ends the run
    /// with a non-Ok status) is handed to `sink` as it is produced, and every
    /// step to [`RowSink::control_step`]. `progress`
    /// is called every 1000 steps with the step count; a `Break` from it or
    /// from the sink stops the run after the current step (`RunEnd::stopped`).
    pub fn run_with<S: RowSink + ?Sized>(
        &mut self,
        log_every: u32,
        sink: &mut S,
        mut progress: impl FnMut(u64) -> ControlFlow<()>,
    ) -> RunEnd {
        let mut row = Vec::with_capacity(self.closed_loop.columns().len());
        let every = log_every.max(1) as u64;
        let mut status = StepStatus::Ok;
        let mut stopped = false;
        while !self.done() {
            let k = self.closed_loop.steps;
            status = self.step();
            let last = &self.closed_loop.last;
            sink.control_step(last.t, &last.mix.wrench, &last.mix.omega);
            if k.is_multiple_of(every) || !status.is_ok() {
                self.closed_loop.record(&mut row);
                stopped |= sink.push(&row).is_break();
            }
            if k.is_multiple_of(1000) {
                stopped |= progress(k).is_break();
            }
            if !status.is_ok() || stopped {
                break;
            }
        }
        RunEnd {
            status,
            stopped: stopped && !self.done(),
            t_end: self.closed_loop.time(),
            steps: self.closed_loop.steps,
            saturated_steps: self.closed_loop.saturated_steps,
        }
    }
}

/// How a streamed run ended (the rows went to the sink).
#[derive(Clone, Debug)]
pub struct RunEnd {
    pub status: StepStatus,
    /// The sink or the progress callback stopped the run before its end.
    pub stopped: bool,
    /// Time at which the run stopped (duration, crash time or stop time).
    pub t_end: f64,
    pub steps: u64,
    pub saturated_steps: u64,
}
