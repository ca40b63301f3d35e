//! Variable groups shared by the three quadrotor models: the reference inputs and
//! their prefilter, the controller parameters and signals of every registry
//! entry, the plant parameters and inputs, and the control outputs.

use serde::{Deserialize, Serialize};

use super::builder::{Builder, INF};
use super::{Causality, Kind};
use crate::controller::{
    self, CommonSettings, Controller, ControllerConfig, ControllerContext, Setpoint,
};
use crate::params::ParamTable;
use crate::quadrotor::{MixOutput, QuadParams, DISTURBANCE_VARS, STATE_VARS};
use crate::scenario::{SimSettings, CONTROL_DT, INTEGRATION_DT};
use crate::stepper::{
    setpoint_from_signals, QuadPlant, CONTROL_VARS, REFERENCE_VARS, SETPOINT_VARS,
};
use crate::virtual_control::CommandFilter;

/// Indices of the variable groups shared by the models.
#[derive(Clone, Debug)]
pub(super) struct RefLayout {
    pub(super) inputs: usize,
    pub(super) use_derivatives: usize,
    pub(super) prefilter_omega: usize,
}

pub(super) fn ref_vars(b: &mut Builder, default_z: f64) -> RefLayout {
    let use_derivatives = b.param(
        "use_reference_derivatives",
        "1",
        Kind::Boolean,
        1.0,
        (0.0, 1.0),
        "true: the *_ref_dot and *_ref_ddot inputs are the reference derivatives; false: a critically damped second-order prefilter of the position/yaw inputs (starting at the initial position and yaw) generates the reference and its derivatives",
    );
    let prefilter_omega = b.param(
        "prefilter_omega",
        "rad/s",
        Kind::Real,
        2.0,
        (1e-3, 1e4),
        "Bandwidth of the reference prefilter (when use_reference_derivatives is false)",
    );
    let inputs = b.vars.len();
    for (i, v) in SETPOINT_VARS.iter().enumerate() {
        // the derivative inputs (after position and yaw) matter only when asked for
        let note = if i >= 4 {
            " (used when use_reference_derivatives)"
        } else {
            ""
        };
        let start = if i == 2 { default_z } else { 0.0 };
        b.input(
            v.name,
            v.unit,
            start,
            (-INF, INF),
            &format!("{}{note}", v.description),
        );
    }
    RefLayout {
        inputs,
        use_derivatives,
        prefilter_omega,
    }
}

/// Critically damped second-order prefilter per reference channel (x, y, z, yaw):
/// one `virtual_control::CommandFilter` (exact for inputs held over the step) each.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct Prefilter(pub(super) [CommandFilter; 4]);

impl Prefilter {
    /// At rest on the position and yaw of the 12 states from `values[first]`
    /// (the vehicle's initial or measured state).
    pub(super) fn at_pose(values: &[f64], first: usize) -> Self {
        let pose = [first, first + 1, first + 2, first + 5].map(|i| values[i]);
        Prefilter(pose.map(|y| CommandFilter::at_rest(0.0, y)))
    }
}

/// The set-point the reference inputs give (prefiltered when asked to).
pub(super) fn setpoint(values: &[f64], l: &RefLayout, pf: &mut Prefilter, dt: f64) -> Setpoint {
    let r: &[f64; 12] = values[l.inputs..l.inputs + 12]
        .try_into()
        .expect("12 set-point inputs");
    if values[l.use_derivatives] != 0.0 {
        setpoint_from_signals(r)
    } else {
        let w = values[l.prefilter_omega];
        let o: [(f64, f64, f64); 4] = std::array::from_fn(|i| {
            pf.0[i].omega_n = w;
            pf.0[i].update(r[i], dt)
        });
        Setpoint {
            pos: [o[0].0, o[1].0, o[2].0],
            yaw: o[3].0,
            vel: [o[0].1, o[1].1, o[2].1],
            yaw_rate: o[3].1,
            acc: [o[0].2, o[1].2, o[2].2],
            yaw_acc: o[3].2,
            attitude: None,
        }
    }
}

/// Per-controller gain parameters and signal outputs, for every registry entry.
#[derive(Clone, Debug)]
pub(super) struct CtrlLayout {
    pub(super) controller: usize,
    pub(super) seed: usize,
    pub(super) control_dt: usize,
    pub(super) tilt_max: usize,
    pub(super) attitude_filter_omega: usize,
    /// (first index, count) of each registry controller's gains.
    pub(super) gains: Vec<(usize, usize)>,
}

impl CtrlLayout {
    /// The registry index of the selected controller.
    pub(super) fn selected(&self, values: &[f64]) -> usize {
        values[self.controller] as usize
    }

    /// The selected controller's paired bounds (`lo <= hi` of its `ordered`
    /// block) against the values: at initialisation, and before each step, since
    /// a host sets one gain at a time and may pass through a misordered pair.
    pub(super) fn check_ordered(&self, values: &[f64]) -> Result<(), String> {
        let idx = self.selected(values);
        let (Some(entry), Some(&(first, _))) = (controller::REGISTRY.get(idx), self.gains.get(idx))
        else {
            return Err(format!("no controller with index {idx}"));
        };
        entry.check_ordered(|i| values[first + i])
    }

    /// Give `value`, just set at `index`, to the running controller `c` when it is
    /// one of its gains.
    pub(super) fn set_gain(
        &self,
        values: &[f64],
        c: &mut dyn Controller,
        index: usize,
        value: f64,
    ) -> Result<(), String> {
        let (first, n) = self.gains[self.selected(values)];
        if (first..first + n).contains(&index) {
            c.set_gain(index - first, value)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

pub(super) fn prefix(name: &str) -> String {
    format!("{}.", name.replace('-', "_"))
}

pub(super) fn default_controllers() -> Vec<Box<dyn Controller>> {
    let ctx = ControllerContext {
        nominal: QuadParams::default(),
        control_dt: SimSettings::default().control_dt,
        seed: SimSettings::default().seed,
    };
    let cfg = ControllerConfig::default();
    controller::REGISTRY
        .iter()
        .map(|e| (e.build)(&cfg, &ctx))
        .collect()
}

pub(super) fn ctrl_params(b: &mut Builder) -> CtrlLayout {
    let sim = SimSettings::default();
    let cfg = ControllerConfig::default();
    let names: Vec<String> = controller::REGISTRY
        .iter()
        .enumerate()
        .map(|(i, e)| format!("{i} = {}", e.name))
        .collect();
    let controller = b.param(
        "controller",
        "1",
        Kind::Integer,
        controller::index_of(&cfg.name).unwrap_or(0) as f64,
        (0.0, (controller::REGISTRY.len() - 1) as f64),
        &format!("Controller from the registry: {}", names.join(", ")),
    );
    let seed = b.param(
        "seed",
        "1",
        Kind::Integer,
        sim.seed as f64,
        (0.0, 2147483647.0),
        "Seed of the controller's random initialisation (network weights)",
    );
    let control_dt = b.param(
        CONTROL_DT.name,
        CONTROL_DT.unit,
        Kind::Real,
        sim.control_dt,
        (CONTROL_DT.min, CONTROL_DT.max),
        &format!(
            "{}; the controller updates at start + k control_dt, whatever the communication step",
            CONTROL_DT.description
        ),
    );
    // tilt_max, attitude_filter_omega: the settings every cascaded controller shares
    let tilt_max = b.params("", CommonSettings::VARS);
    let attitude_filter_omega = tilt_max + 1;
    let mut gains = Vec::new();
    for (e, c) in controller::REGISTRY.iter().zip(default_controllers()) {
        let specs = c.gain_vars();
        let first = b.params(&prefix(e.name), specs);
        for (i, spec) in specs.iter().enumerate() {
            // start values of the tables are the defaults the controller was built with
            if let Some(g) = c.gain(i) {
                b.vars[first + i].start = g;
            }
            b.vars[first + i].description =
                format!("{} ({}): {}", e.name, e.summary, spec.description);
        }
        gains.push((first, specs.len()));
    }
    CtrlLayout {
        controller,
        seed,
        control_dt,
        tilt_max,
        attitude_filter_omega,
        gains,
    }
}

pub(super) fn ctrl_signals(b: &mut Builder) -> Vec<(usize, usize)> {
    controller::REGISTRY
        .iter()
        .zip(default_controllers())
        .map(|(e, c)| {
            let s = c.signal_vars();
            (
                b.signals(
                    Causality::Output,
                    &prefix(e.name),
                    "",
                    s,
                    &format!("{} signal (0 unless selected): ", e.name),
                ),
                s.len(),
            )
        })
        .collect()
}

/// Build the selected controller from the parameter values.
pub(super) fn build_controller(
    values: &[f64],
    l: &CtrlLayout,
    nominal: &QuadParams,
) -> Result<Box<dyn Controller>, String> {
    let idx = l.selected(values);
    let entry = controller::REGISTRY
        .get(idx)
        .ok_or_else(|| format!("no controller with index {idx}"))?;
    let mut cfg = ControllerConfig {
        name: entry.name.to_string(),
        tilt_max: values[l.tilt_max],
        attitude_filter_omega: values[l.attitude_filter_omega],
        ..ControllerConfig::default()
    };
    // every gain goes into the table the controller is built from, as the
    // scenario's `[controller.<name>]` does: a fixed gain (the LQR's Bryson
    // maxima, say) takes effect only there
    let (first, n) = l.gains[idx];
    for i in 0..n {
        cfg.set_selected_gain(i, values[first + i]);
    }
    let ctx = ControllerContext {
        nominal: nominal.clone(),
        control_dt: values[l.control_dt],
        seed: values[l.seed] as u64,
    };
    l.check_ordered(values)?;
    let mut c = controller::build(&cfg, &ctx).map_err(|e| e.to_string())?;
    c.init();
    Ok(c)
}

pub(super) fn plant_params(values: &[f64], first: usize) -> Result<QuadParams, String> {
    let mut p = QuadParams::default();
    for i in 0..QuadParams::VARS.len() {
        p.set(i, values[first + i]);
    }
    p.validate("").map_err(|e| e.to_string())?;
    Ok(p)
}

/// The plant's drag against the RK4 sub-step `h` it is integrated with (the
/// inputs' scales applied): past RK4's stability bound the error names the
/// coefficient and the longest stable step.
pub(super) fn check_rk4_step(p: &QuadParams, h: f64) -> Result<(), String> {
    p.check_rk4_step(h)
        .map_err(|e| format!("{e}: lower integration_dt, the drag or drag_scale"))
}

/// Plant side: parameters, scale inputs, initial state, integration step.
#[derive(Clone, Debug)]
pub(super) struct PlantLayout {
    pub(super) params: usize,
    pub(super) integration_dt: usize,
    pub(super) x0: usize,
    pub(super) disturbance: usize,
    pub(super) scales: usize,
}

impl PlantLayout {
    /// From the indices of [`plant_params_vars`] and of [`plant_inputs`] (the
    /// two groups are declared apart: a model puts its own variables between).
    pub(super) fn new(
        (params, integration_dt, x0): (usize, usize, usize),
        (disturbance, scales): (usize, usize),
    ) -> Self {
        PlantLayout {
            params,
            integration_dt,
            x0,
            disturbance,
            scales,
        }
    }

    /// Whether variable `index` is a plant parameter or a scale input: setting it
    /// changes the parameters the plant flies with.
    pub(super) fn changes_params(&self, index: usize) -> bool {
        (self.params..self.params + QuadParams::VARS.len()).contains(&index)
            || (self.scales..self.scales + 3).contains(&index)
    }

    /// The plant parameters of `values`, and them scaled by the scale inputs.
    pub(super) fn params_of(&self, values: &[f64]) -> Result<(QuadParams, QuadParams), String> {
        let base = plant_params(values, self.params)?;
        let scaled = scaled_params(values, &base, self.scales);
        Ok((base, scaled))
    }

    /// The disturbance inputs of `values`.
    pub(super) fn disturbance_of(&self, values: &[f64]) -> [f64; 6] {
        std::array::from_fn(|i| values[self.disturbance + i])
    }
}

pub(super) fn plant_params_vars(b: &mut Builder) -> (usize, usize, usize) {
    let params = b.params("", QuadParams::VARS);
    let integration_dt = b.param(
        INTEGRATION_DT.name,
        INTEGRATION_DT.unit,
        Kind::Real,
        SimSettings::default().integration_dt,
        (INTEGRATION_DT.min, INTEGRATION_DT.max),
        INTEGRATION_DT.description,
    );
    let x0 = b.vars.len();
    for s in STATE_VARS.iter() {
        b.param(
            &format!("{}_0", s.name),
            s.unit,
            Kind::Real,
            0.0,
            (-1e6, 1e6),
            &format!("Initial value: {}", s.description),
        );
    }
    (params, integration_dt, x0)
}

/// The plant's outputs: the 12 states, then the 4 actual rotor speeds (the
/// first index of each).
pub(super) fn plant_outputs(b: &mut Builder) -> (usize, usize) {
    let states = b.signals(Causality::Output, "", "", &STATE_VARS, "");
    let rotor_speeds = b.vars.len();
    for i in 1..=4 {
        b.output(
            &format!("rotor_speed{i}"),
            "rad/s",
            &format!("Actual speed of rotor {i}"),
        );
    }
    (states, rotor_speeds)
}

pub(super) fn plant_inputs(b: &mut Builder) -> (usize, usize) {
    let disturbance = b.vars.len();
    for s in DISTURBANCE_VARS.iter() {
        b.input(s.name, s.unit, 0.0, (-INF, INF), s.description);
    }
    let scales = b.vars.len();
    for (n, d) in [
        (
            "mass_scale",
            "Plant mass factor (parameter-change event; the controller is not told)",
        ),
        (
            "inertia_scale",
            "Plant inertia factor (parameter-change event; the controller is not told)",
        ),
        (
            "drag_scale",
            "Plant drag-coefficient factor (parameter-change event; the controller is not told)",
        ),
    ] {
        b.input(n, "1", 1.0, (1e-3, 1e3), d);
    }
    (disturbance, scales)
}

pub(super) fn scaled_params(values: &[f64], base: &QuadParams, scales: usize) -> QuadParams {
    base.scaled(values[scales], values[scales + 1], values[scales + 2])
}

pub(super) fn x0(values: &[f64], first: usize) -> [f64; 12] {
    std::array::from_fn(|i| values[first + i])
}

/// Control outputs: CONTROL_VARS then the three attitude references.
pub(super) fn control_outputs(b: &mut Builder) -> usize {
    let first = b.signals(Causality::Output, "", "", CONTROL_VARS, "");
    b.signals(Causality::Output, "", "", &REFERENCE_VARS[3..6], "");
    first
}

/// [`CosimModel::warnings`](super::CosimModel::warnings) of a model with a
/// plant (once initialised): the plant's parameters as it flies now, its rotors
/// unable to carry its weight.
pub(super) fn hover_warnings(plant: Option<&QuadParams>) -> Vec<String> {
    plant
        .and_then(|p| crate::health::hover_warning(p, []))
        .map(|w| w.message)
        .into_iter()
        .collect()
}

/// The values of [`plant_outputs`]: the plant's state and its rotor speeds.
pub(super) fn write_plant_outputs(
    values: &mut [f64],
    (states, rotor_speeds): (usize, usize),
    plant: &QuadPlant,
) {
    values[states..states + 12].copy_from_slice(&plant.state());
    values[rotor_speeds..rotor_speeds + 4].copy_from_slice(&plant.rotor_speeds());
}

pub(super) fn write_controls(
    values: &mut [f64],
    first: usize,
    u_req: &[f64; 4],
    mix: &MixOutput,
    att: &[f64; 3],
) {
    let o = &mut values[first..first + 17];
    o[0..4].copy_from_slice(&mix.wrench);
    o[4..8].copy_from_slice(u_req);
    o[8..12].copy_from_slice(&mix.omega);
    o[12] = if mix.saturated { 1.0 } else { 0.0 };
    o[13] = mix.torque_scale;
    o[14..17].copy_from_slice(att);
}

pub(super) fn write_signals(
    values: &mut [f64],
    groups: &[(usize, usize)],
    selected: usize,
    c: &dyn Controller,
) {
    let (first, n) = groups[selected];
    let s = c.signals();
    values[first..first + n.min(s.len())].copy_from_slice(&s[..n.min(s.len())]);
}
