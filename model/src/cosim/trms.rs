//! The `Trms` co-simulation model: the Twin Rotor MIMO System plant of
//! docs/model.md#trms ([`crate::trms`]) behind the [`CosimModel`] interface, so that the generic
//! FMI 2.0 / 3.0 glue turns it into an FMU like the quadrotor models (registered in
//! [`crate::cosim::MODELS`]).
//!
//! - Parameters: every [`TrmsParams`] field (start = the manual values, docs/model.md#trms), the
//!   longest internal RK4 step `integration_dt`, the initial state `*_0`, and
//!   `start_at_operating_point` (start at the steady state of the start inputs instead,
//!   as the identification experiments do, [`TrmsPlant::at_operating_point`]). The plant
//!   parameters are tunable: a change applies at the next step.
//! - Inputs: the control voltages `u1` (main rotor) and `u2` (tail rotor), held over each
//!   step (zero-order hold) and clamped to ±`u_max` inside the plant.
//! - Outputs: `pitch` ψ, `yaw` φ, their rates, the rotor momenta `tau1`, `tau2` and the
//!   cross-reaction momentum `M_R`, all at the end of the step.
//!
//! A step of `h` is `ceil(h / integration_dt)` equal RK4 steps ([`TrmsPlant::step_n`]),
//! so any positive communication step is accepted, and the FMU reproduces the native
//! simulation with the same sub-steps bit for bit.

use super::builder::{check_step, frame_methods, not_initialized, Builder, Model, ModelLayout};
use super::{Causality, Continuous, CosimModel, EventUpdate, Kind, MeInfo, ModelInfo, StepResult};
use crate::params::{Num, ParamTable, VarSpec};
use crate::trms::{self, idx, TrmsParams, TrmsPlant, TRMS_NX};

/// The plant parameters held in `values` (in [`TrmsParams::VARS`] order).
fn params_from(values: &[f64]) -> TrmsParams {
    let mut p = TrmsParams::default();
    for (i, v) in values.iter().enumerate() {
        p.set(i, *v);
    }
    p
}

/// (name, unit, description) of the initial-state parameters, in state order
/// ([`idx`]).
const X0: [(&str, &str, &str); TRMS_NX] = [
    ("pitch_0", "rad", "Initial pitch angle psi"),
    ("pitch_rate_0", "rad/s", "Initial pitch rate"),
    ("yaw_0", "rad", "Initial yaw angle phi"),
    ("yaw_rate_0", "rad/s", "Initial yaw rate"),
    ("tau1_0", "1", "Initial main-rotor momentum tau1"),
    ("tau2_0", "1", "Initial tail-rotor momentum tau2"),
    (
        "x_R_0",
        "1",
        "Initial state of the cross-reaction lead-lag filter (tau1 at steady state)",
    ),
];

/// Index layout of the `Trms` table.
#[derive(Clone, Debug)]
pub struct Layout {
    params: usize,
    integration_dt: usize,
    x0: usize,
    at_op: usize,
    op: usize,
    u1: usize,
    u2: usize,
    outputs: usize,
    /// Model Exchange: the lead-lag state `x_R` and the 7 `der(...)` variables.
    x_r: usize,
    derivatives: usize,
}

/// Model Exchange state variables' derivative units, in state order ([`idx`]).
const DER_UNITS: [&str; TRMS_NX] = ["rad/s", "rad/s2", "rad/s", "rad/s2", "1/s", "1/s", "1/s"];

/// Outputs, in [`write_outputs`](TrmsModel::write_outputs) order.
const OUTPUTS: &[VarSpec] = &crate::signal_table![
    pitch: "rad", "Pitch angle psi (vertical plane; 0 = beam hanging)";
    pitch_rate: "rad/s", "Pitch rate d(psi)/dt";
    yaw: "rad", "Yaw angle phi (horizontal plane; no stop)";
    yaw_rate: "rad/s", "Yaw rate d(phi)/dt";
    tau1: "1", "Main-rotor momentum tau1 (M1 = a1 tau1^2 + b1 tau1)";
    tau2: "1", "Tail-rotor momentum tau2 (M2 = a2 tau2^2 + b2 tau2)";
    M_R: "N.m", "Cross-reaction momentum M_R = kc (T0 s + 1)/(Tp s + 1) tau1 acting on the yaw";
];

/// Default longest RK4 step [s] (the identification experiments: Ts = 0.1 s, 10 sub-steps).
pub const DEFAULT_INTEGRATION_DT: f64 = 0.01;

impl ModelLayout for Layout {
    fn build() -> (ModelInfo, Self) {
        let mut b = Builder::new();
        let params = b.params("", TrmsParams::VARS);
        let integration_dt = b.param(
            "integration_dt",
            "s",
            Kind::Real,
            DEFAULT_INTEGRATION_DT,
            (1e-7, 10.0),
            "Longest internal RK4 step; a communication step h is split into ceil(h/integration_dt) equal RK4 steps",
        );
        let x0 = b.vars.len();
        for (n, u, d) in X0 {
            b.param(n, u, Kind::Real, 0.0, (-1e6, 1e6), d);
        }
        let at_op = b.param(
            "start_at_operating_point",
            "1",
            Kind::Boolean,
            0.0,
            (0.0, 1.0),
            "true: start at the steady state of the constant inputs (op_u1, op_u2): rotor momenta, pitch balance and steady yaw rate, with yaw = yaw_0, the other *_0 ignored; false: start at the *_0 values",
        );
        let op = b.vars.len();
        for (n, start, d) in [
            ("op_u1", 0.5, "Main-rotor voltage [V] of the operating point (with start_at_operating_point; identification experiments: 0.5 V)"),
            ("op_u2", 0.0, "Tail-rotor voltage [V] of the operating point (with start_at_operating_point)"),
        ] {
            b.param(n, "V", Kind::Real, start, (-1e3, 1e3), d);
        }
        let u1 = b.input(
            "u1",
            "V",
            0.5,
            (-1e3, 1e3),
            "Main-rotor control voltage [V], held over the step, clamped to [-u_max, u_max]",
        );
        let u2 = b.input(
            "u2",
            "V",
            0.0,
            (-1e3, 1e3),
            "Tail-rotor control voltage [V], held over the step, clamped to [-u_max, u_max]",
        );
        let outputs = b.signals(Causality::Output, "", "", OUTPUTS, "");
        let x_r = b.local(
            "x_R",
            "1",
            "State of the cross-reaction lead-lag filter (tau1 at steady state; a continuous state of Model Exchange)",
        );
        let derivatives = b.vars.len();
        let state_var = |i: usize| if i == idx::X_R { x_r } else { outputs + i };
        let names: Vec<String> = (0..TRMS_NX)
            .map(|i| b.vars[state_var(i)].name.clone())
            .collect();
        for (n, u) in names.iter().zip(DER_UNITS) {
            b.local(
                &format!("der({n})"),
                u,
                &format!("Time derivative of {n} (Model Exchange)"),
            );
        }
        let states: Vec<usize> = (0..TRMS_NX).map(state_var).collect();
        let jacobian_inputs = vec![u1, u2];
        let p = TrmsParams::manual();
        let jacs: Vec<Vec<Vec<f64>>> = [0.1, -0.23]
            .iter()
            .map(|&a| {
                let x: [f64; TRMS_NX] = std::array::from_fn(|i| a * (1.0 + 0.37 * i as f64));
                trms::jacobian(&p, &x, 0.5 + a, a)
            })
            .collect();
        let cols: Vec<usize> = states.iter().chain(&jacobian_inputs).copied().collect();
        let me = MeInfo {
            dependencies: super::builder::dependencies(&jacs, &cols),
            states,
            derivatives: (derivatives..derivatives + TRMS_NX).collect(),
            jacobian_inputs,
            indicators: vec![],
        };
        (
            ModelInfo {
                name: "Trms",
                description: "Twin Rotor MIMO System (seed 003, docs/model.md#trms): main/tail rotor voltages u1, u2 -> pitch, yaw, rates, rotor momenta",
                vars: b.vars,
                default_step: DEFAULT_INTEGRATION_DT,
                default_stop: 20.0,
                me: Some(me),
            },
            Layout {
                params,
                integration_dt,
                x0,
                at_op,
                op,
                u1,
                u2,
                outputs,
                x_r,
                derivatives,
            },
        )
    }
}

/// The model's info (for [`crate::cosim::MODELS`]).
pub(super) fn info() -> ModelInfo {
    Layout::build().0
}

/// The TRMS plant behind the `Trms` FMU.
pub type TrmsModel = Model<Layout, TrmsPlant>;

impl TrmsModel {
    fn params(&self) -> Result<TrmsParams, String> {
        let p = params_from(&self.values[self.l.params..self.l.params + TrmsParams::VARS.len()]);
        // The divisions of the model: zero would give a non-finite state.
        for (n, v) in [
            ("I1", p.i1),
            ("I2", p.i2),
            ("T11", p.t11),
            ("T21", p.t21),
            ("Tp", p.tp),
        ] {
            if v <= 0.0 {
                return Err(format!("`{n}` must be > 0, got {}", Num(v)));
            }
        }
        Ok(p)
    }

    /// Number of RK4 sub-steps of a step of `h`.
    pub fn substeps(h: f64, integration_dt: f64) -> usize {
        ((h / integration_dt) * (1.0 - 1e-12)).ceil().max(1.0) as usize
    }

    fn write_outputs(&mut self) {
        let Some(p) = &self.sim else { return };
        let o = self.l.outputs;
        let out = [
            p.x[idx::PSI],
            p.x[idx::PSI_DOT],
            p.x[idx::PHI],
            p.x[idx::PHI_DOT],
            p.x[idx::TAU1],
            p.x[idx::TAU2],
            p.cross_reaction_momentum(),
        ];
        self.values[o..o + OUTPUTS.len()].copy_from_slice(&out);
        self.values[self.l.x_r] = p.x[idx::X_R];
    }
}

impl CosimModel for TrmsModel {
    fn get(&self, index: usize) -> f64 {
        let d = self.l.derivatives;
        match &self.sim {
            Some(p) if (d..d + TRMS_NX).contains(&index) => self.rhs(p)[index - d],
            _ => self.values[index],
        }
    }
    fn set(&mut self, index: usize, value: f64) -> Result<(), String> {
        let v = self
            .info
            .vars
            .get(index)
            .ok_or_else(|| format!("no variable with index {index}"))?;
        if matches!(v.causality, Causality::Output | Causality::Local) {
            return Err(format!("`{}` is computed and cannot be set", v.name));
        }
        v.check(value)?;
        if self.values[index].to_bits() != value.to_bits() {
            self.values[index] = value;
            if (self.l.params..self.l.params + TrmsParams::VARS.len()).contains(&index) {
                self.dirty = true;
            }
        }
        Ok(())
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let params = self.params()?;
        let l = &self.l;
        let mut plant = if self.values[l.at_op] != 0.0 {
            let (u1, u2) = (self.values[l.op], self.values[l.op + 1]);
            let mut p = TrmsPlant::at_operating_point(params, u1, u2);
            p.x[idx::PHI] = self.values[l.x0 + idx::PHI];
            p
        } else {
            let mut p = TrmsPlant::new(params);
            p.x.copy_from_slice(&self.values[l.x0..l.x0 + TRMS_NX]);
            p
        };
        plant.t = start_time;
        self.sim = Some(plant);
        self.dirty = false;
        self.write_outputs();
        Ok(())
    }
    fn step(&mut self, h: f64) -> Result<StepResult, String> {
        check_step(h, self.values[self.l.integration_dt], "integration step")?;
        let params = if self.dirty {
            Some(self.params()?)
        } else {
            None
        };
        let l = self.l.clone();
        let (u1, u2) = (self.values[l.u1], self.values[l.u2]);
        let n = Self::substeps(h, self.values[l.integration_dt]);
        let plant = self.sim.as_mut().ok_or_else(not_initialized)?;
        // checked here, not at initialisation: Model Exchange integrates with
        // the host's solver, and a step's RK4 sub-step depends on h
        params
            .as_ref()
            .unwrap_or(&plant.params)
            .check_rk4_step(h / n as f64)?;
        if let Some(p) = params {
            plant.params = p;
            self.dirty = false;
        }
        let t0 = plant.t;
        let saved = plant.clone();
        plant.step_n(u1, u2, h, n);
        if plant.x.iter().any(|v| !v.is_finite()) {
            *plant = saved;
            self.write_outputs();
            return Ok(StepResult::Terminated {
                reason: format!("non-finite TRMS state in the step [{t0}, {}] s", t0 + h),
                last_successful_time: t0,
            });
        }
        self.write_outputs();
        Ok(StepResult::Ok)
    }
    fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |p| p.t)
    }
    fn continuous(&mut self) -> Option<&mut dyn Continuous> {
        Some(self)
    }
    frame_methods!(whole);
}

impl TrmsModel {
    /// The plant parameters as set now (tunable parameters act at once in
    /// Model Exchange, where the host integrates).
    fn params_now(&self, p: &TrmsPlant) -> TrmsParams {
        if self.dirty {
            self.params().unwrap_or_else(|_| p.params.clone())
        } else {
            p.params.clone()
        }
    }
    fn rhs(&self, p: &TrmsPlant) -> [f64; TRMS_NX] {
        let (u1, u2) = (self.values[self.l.u1], self.values[self.l.u2]);
        trms::derivatives(&self.params_now(p), &p.x, u1, u2)
    }
}

/// Model Exchange of the TRMS (docs/fmu.md, "Model Exchange and Jacobians"):
/// the 7 states of [`trms::derivatives`], the right-hand side RK4 integrates
/// in `step`; no events.
impl Continuous for TrmsModel {
    fn check(&self) -> Result<(), String> {
        self.sim.as_ref().map(|_| ()).ok_or_else(not_initialized)
    }
    fn set_time(&mut self, t: f64) {
        if let Some(p) = &mut self.sim {
            p.t = t;
        }
    }
    fn states(&self) -> Vec<f64> {
        self.sim.as_ref().map(|p| p.x.to_vec()).unwrap_or_default()
    }
    fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        let p = self.sim.as_mut().ok_or_else(not_initialized)?;
        if x.len() != TRMS_NX {
            return Err(format!(
                "{} continuous states given, the model has {TRMS_NX}",
                x.len()
            ));
        }
        p.x.copy_from_slice(x);
        self.write_outputs();
        Ok(())
    }
    fn derivatives(&self) -> Vec<f64> {
        self.sim
            .as_ref()
            .map(|p| self.rhs(p).to_vec())
            .unwrap_or_default()
    }
    fn event_indicators(&self) -> Vec<f64> {
        vec![]
    }
    fn event_update(&mut self) -> EventUpdate {
        if self.dirty {
            if let (Ok(params), Some(p)) = (self.params(), self.sim.as_mut()) {
                p.params = params;
                self.dirty = false;
            }
        }
        EventUpdate::None
    }
    fn jacobian(&self) -> Vec<Vec<f64>> {
        let Some(p) = &self.sim else {
            return vec![vec![0.0; TRMS_NX + 2]; TRMS_NX];
        };
        let (u1, u2) = (self.values[self.l.u1], self.values[self.l.u2]);
        trms::jacobian(&self.params_now(p), &p.x, u1, u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ix(m: &TrmsModel, n: &str) -> usize {
        m.info().index_of(n).unwrap_or_else(|| panic!("{n}"))
    }

    /// The adapter replays the native plant bit for bit, with a varying input.
    #[test]
    fn replays_the_native_plant() {
        let mut m = TrmsModel::new();
        m.initialize(0.0).unwrap();
        let mut p = TrmsPlant::new(TrmsParams::manual());
        for k in 0..2000 {
            let t = k as f64 * 0.01;
            let (u1, u2) = (0.5 + 0.3 * (0.7 * t).sin(), 0.4 * (1.3 * t).cos());
            m.set(ix(&m, "u1"), u1).unwrap();
            m.set(ix(&m, "u2"), u2).unwrap();
            assert_eq!(m.step(0.01).unwrap(), StepResult::Ok);
            p.step_n(u1, u2, 0.01, 1);
            for (n, v) in [
                ("pitch", p.psi()),
                ("yaw", p.phi()),
                ("pitch_rate", p.psi_dot()),
                ("yaw_rate", p.phi_dot()),
                ("tau1", p.tau1()),
                ("tau2", p.tau2()),
                ("M_R", p.cross_reaction_momentum()),
            ] {
                assert_eq!(m.get(ix(&m, n)).to_bits(), v.to_bits(), "{n} at step {k}");
            }
        }
        // Then hold u1 = 0.5 V, u2 = 0 for 60 s: the pitch settles at the torque
        // balance and the yaw turns steadily (measured: pitch 0.163842 rad,
        // |pitch rate| 1.4e-15 rad/s, yaw rate 1.000000 rad/s).
        m.set(ix(&m, "u1"), 0.5).unwrap();
        m.set(ix(&m, "u2"), 0.0).unwrap();
        for _ in 0..6000 {
            assert_eq!(m.step(0.01).unwrap(), StepResult::Ok);
        }
        let pitch = m.get(ix(&m, "pitch"));
        assert!((pitch - 0.163842).abs() < 1e-5, "pitch {pitch}");
        assert!(m.get(ix(&m, "pitch_rate")).abs() < 1e-9);
        assert!((m.get(ix(&m, "yaw_rate")) - 1.0).abs() < 1e-5);
        // One step of 0.1 s = 10 sub-steps of the default integration_dt.
        assert_eq!(TrmsModel::substeps(0.1, 0.01), 10);
        assert_eq!(TrmsModel::substeps(0.01, 0.01), 1);
        assert_eq!(TrmsModel::substeps(0.015, 0.01), 2);
    }

    #[test]
    fn operating_point_start_and_tunable_parameters() {
        let mut m = TrmsModel::new();
        m.set(ix(&m, "start_at_operating_point"), 1.0).unwrap();
        m.initialize(0.0).unwrap();
        let op = TrmsPlant::at_operating_point(TrmsParams::manual(), 0.5, 0.0);
        assert_eq!(m.get(ix(&m, "pitch")), op.psi());
        assert_eq!(m.get(ix(&m, "yaw_rate")), op.phi_dot());
        let before = m.get(ix(&m, "pitch"));
        for _ in 0..10 {
            m.step(0.1).unwrap();
        }
        assert!(
            (m.get(ix(&m, "pitch")) - before).abs() < 1e-3,
            "stays at the operating point"
        );
        // A tunable parameter applies at the next step: more gravity, the beam drops.
        m.set(ix(&m, "Mg"), 0.64).unwrap();
        for _ in 0..100 {
            m.step(0.1).unwrap();
        }
        assert!(m.get(ix(&m, "pitch")) < before - 0.05);
        // Bad values are refused with the variable's name.
        let e = m.set(ix(&m, "I1"), -1.0).unwrap_err();
        assert!(e.contains("I1"), "{e}");
        assert!(m.set(ix(&m, "pitch"), 0.0).is_err());
    }

    #[test]
    fn table_units_and_ranges() {
        let info = info();
        for v in &info.vars {
            assert!(!v.description.is_empty(), "{}", v.name);
            assert!(v.min <= v.start && v.start <= v.max, "{}", v.name);
        }
        let n_in = info
            .vars
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .count();
        let n_out = info
            .vars
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .count();
        assert_eq!((n_in, n_out), (2, 7));
        let manual = TrmsParams::manual();
        let values: Vec<f64> = (0..TrmsParams::VARS.len())
            .map(|i| manual.get(i).unwrap())
            .collect();
        assert_eq!(params_from(&values), manual);
    }
}
