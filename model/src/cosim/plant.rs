//! `QuadrotorPlant`: the plant alone; rotor-speed commands in, state out.

use serde::{Deserialize, Serialize};

use super::builder::*;
use super::quad_parts::*;
use super::{Continuous, CosimModel, EventUpdate, MeInfo, ModelInfo, StepResult};
use crate::integrator::substeps;
use crate::quadrotor::{self, ground_contact, ix, Actuator, Contact, QuadParams, NX, STATE_VARS};
use crate::scenario::SimSettings;
use crate::stepper::QuadPlant;

#[derive(Clone, Debug)]
pub struct PlantOnlyLayout {
    pub(super) plant: PlantLayout,
    pub(super) omega: usize,
    pub(super) states: usize,
    pub(super) rotor_speeds: usize,
    /// Model Exchange: the 12 `der(...)` variables and the ground indicator.
    pub(super) derivatives: usize,
    pub(super) indicator: usize,
}

/// Unit of the time derivative of a state of [`STATE_VARS`].
fn der_unit(unit: &str) -> &'static str {
    match unit {
        "m" => "m/s",
        "rad" => "rad/s",
        "m/s" => "m/s2",
        "rad/s" => "rad/s2",
        other => panic!("no derivative unit for `{other}`"),
    }
}

/// Within this height [m] of the ground a descending vehicle is in contact
/// (the host's root finder stops the integration at the event indicator's zero
/// to within its tolerance, on either side).
pub const TOUCH_HEIGHT: f64 = 1e-6;

impl ModelLayout for PlantOnlyLayout {
    fn build() -> (ModelInfo, Self) {
        let mut b = Builder::new();
        let params = plant_params_vars(&mut b);
        let hover = QuadParams::default().hover_omega();
        let omega = b.vars.len();
        for i in 1..=4 {
            b.input(&format!("omega{i}"), "rad/s", hover, (0.0, 1e5), &format!("Rotor {i} speed command (held over the step; clamped to [0, omega_max] by the actuator)"));
        }
        let inputs = plant_inputs(&mut b);
        let (disturbance, scales) = inputs;
        let (states, rotor_speeds) = plant_outputs(&mut b);
        let derivatives = b.vars.len();
        for s in STATE_VARS.iter() {
            b.local(
                &format!("der({})", s.name),
                der_unit(s.unit),
                &format!("Time derivative of {} (Model Exchange)", s.name),
            );
        }
        let indicator = b.local(
            "ground_indicator",
            "1",
            "Event indicator of ground contact (Model Exchange): airborne, the altitude z [m]; resting on the ground, the upward acceleration the rotors give [m/s2] (lift-off where it turns positive)",
        );
        let jacobian_inputs: Vec<usize> = (omega..omega + 4)
            .chain(disturbance..disturbance + 6)
            .collect();
        let me = {
            // Dependencies from the exact Jacobian at two generic points.
            let p = QuadParams::default();
            let jacs: Vec<Vec<Vec<f64>>> = [0.1, -0.23]
                .iter()
                .map(|&a| {
                    let x: [f64; 12] = std::array::from_fn(|i| a * (1.0 + 0.37 * i as f64));
                    let w: [f64; 4] =
                        std::array::from_fn(|i| hover * (1.0 + a * (i as f64 + 1.0) / 7.0));
                    let d: [f64; 6] = std::array::from_fn(|i| a * (i as f64 + 1.0));
                    quadrotor::jacobian(&p, &x, &w, &d)
                })
                .collect();
            let cols: Vec<usize> = (states..states + 12)
                .chain(jacobian_inputs.iter().copied())
                .collect();
            let mut dependencies = dependencies(&jacs, &cols);
            // The scale inputs enter through the parameters (not in the Jacobian):
            // mass and drag scale the linear accelerations, inertia and drag the
            // angular ones.
            for (i, d) in dependencies.iter_mut().enumerate().skip(6) {
                d.push(if i < 9 { scales } else { scales + 1 });
                d.push(scales + 2);
                d.sort_unstable();
            }
            MeInfo {
                states: (states..states + 12).collect(),
                derivatives: (derivatives..derivatives + 12).collect(),
                jacobian_inputs,
                dependencies,
                indicators: vec![indicator],
            }
        };
        (
            ModelInfo {
                name: "QuadrotorPlant",
                description:
                    "Quadrotor plant of seed 000 (docs/model.md#quadrotor-plant): rotor-speed inputs, 12 rigid-body states",
                vars: b.vars,
                default_step: SimSettings::default().control_dt,
                default_stop: 5.0,
                me: Some(me),
            },
            PlantOnlyLayout {
                plant: PlantLayout::new(params, inputs),
                omega,
                states,
                rotor_speeds,
                derivatives,
                indicator,
            },
        )
    }
}

#[derive(Clone, Serialize, Deserialize)]
pub struct PlantSim {
    pub(super) plant: QuadPlant,
    pub(super) base: QuadParams,
    pub(super) time: f64,
}

/// The plant behind the `QuadrotorPlant` FMU.
pub type PlantModel = Model<PlantOnlyLayout, PlantSim>;

impl PlantModel {
    fn write_outputs(&mut self) {
        let Some(s) = &self.sim else { return };
        let l = &self.l;
        write_plant_outputs(&mut self.values, (l.states, l.rotor_speeds), &s.plant);
    }
}

impl CosimModel for PlantModel {
    fn warnings(&self) -> Vec<String> {
        // with the scale inputs as set now: Model Exchange applies them at once
        hover_warnings(self.sim.as_ref().map(|s| self.params_now(s)).as_ref())
    }
    fn get(&self, index: usize) -> f64 {
        let l = &self.l;
        match &self.sim {
            Some(s) if (l.derivatives..l.derivatives + 12).contains(&index) => {
                self.me_rhs(s)[index - l.derivatives]
            }
            Some(s) if index == l.indicator => self.indicator(s),
            _ => self.values[index],
        }
    }
    fn set(&mut self, index: usize, value: f64) -> Result<(), String> {
        if set_checked(&self.info, &mut self.values, index, value)? {
            self.dirty |= self.l.plant.changes_params(index);
        }
        Ok(())
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let p = &self.l.plant;
        let (base, scaled) = p.params_of(&self.values)?;
        let mut plant = QuadPlant::new(base.clone(), &x0(&self.values, p.x0));
        plant.params = scaled;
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
        check_step(h, self.values[l.plant.integration_dt], "integration step")?;
        if self.dirty {
            (s.base, s.plant.params) = l.plant.params_of(&self.values)?;
            self.dirty = false;
        }
        let n = substeps(h, self.values[l.plant.integration_dt]);
        // checked here, not at initialisation: Model Exchange integrates with
        // the host's solver, and a step's RK4 sub-step depends on h
        check_rk4_step(&s.plant.params, h / n as f64)?;
        let omega: [f64; 4] =
            std::array::from_fn(|i| self.values[l.omega + i].min(s.plant.params.omega_max));
        let d = l.plant.disturbance_of(&self.values);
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
    fn continuous(&mut self) -> Option<&mut dyn Continuous> {
        Some(self)
    }
    frame_methods!(whole);
}

/// Model Exchange of the plant (docs/fmu.md, "Model Exchange and Jacobians"):
/// the 12 rigid-body states with the ideal actuator (rotor speed = the command,
/// clamped to omega_max), the right-hand side of [`quadrotor::derivatives`] that
/// RK4 integrates in `step`, and the ground as a state event: an event
/// indicator (the altitude; on the ground, the upward acceleration) and
/// [`ground_contact`] applied in event mode.
impl PlantModel {
    /// The plant parameters with the inputs as set now (the scale inputs act
    /// at once in Model Exchange).
    fn params_now(&self, s: &PlantSim) -> QuadParams {
        if self.dirty {
            match self.l.plant.params_of(&self.values) {
                Ok((_, scaled)) => scaled,
                Err(_) => s.plant.params.clone(),
            }
        } else {
            s.plant.params.clone()
        }
    }
    fn omega_now(&self, p: &QuadParams) -> [f64; 4] {
        std::array::from_fn(|i| self.values[self.l.omega + i].min(p.omega_max))
    }
    fn d_now(&self) -> [f64; 6] {
        self.l.plant.disturbance_of(&self.values)
    }
    /// Resting on the ground: held there while the rotors cannot lift it.
    fn resting(&self, s: &PlantSim, raw: &[f64; 12]) -> bool {
        s.plant.on_ground && raw[ix::VZ] <= 0.0
    }
    fn raw_rhs(&self, s: &PlantSim) -> [f64; 12] {
        let p = self.params_now(s);
        let x: [f64; 12] = std::array::from_fn(|i| s.plant.x[i]);
        quadrotor::rigid_body_rhs(&p, &x, &self.omega_now(&p), &self.d_now())
    }
    fn me_rhs(&self, s: &PlantSim) -> [f64; 12] {
        let raw = self.raw_rhs(s);
        if self.resting(s, &raw) {
            [0.0; 12]
        } else {
            raw
        }
    }
    fn indicator(&self, s: &PlantSim) -> f64 {
        if s.plant.on_ground {
            self.raw_rhs(s)[ix::VZ]
        } else {
            s.plant.x[ix::Z]
        }
    }
}

impl Continuous for PlantModel {
    fn check(&self) -> Result<(), String> {
        let s = self.sim.as_ref().ok_or_else(not_initialized)?;
        match s.plant.params.actuator() {
            Actuator::Ideal => Ok(()),
            _ => Err(
                "`motor_tau` / `thrust_lag_omega`: Model Exchange has the ideal actuator only (both must be 0)"
                    .into(),
            ),
        }
    }
    fn set_time(&mut self, t: f64) {
        if let Some(s) = &mut self.sim {
            s.time = t;
        }
    }
    fn states(&self) -> Vec<f64> {
        self.sim
            .as_ref()
            .map(|s| s.plant.x[..12].to_vec())
            .unwrap_or_default()
    }
    fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        let s = self.sim.as_mut().ok_or_else(not_initialized)?;
        if x.len() != 12 {
            return Err(format!(
                "{} continuous states given, the model has 12",
                x.len()
            ));
        }
        s.plant.x[..12].copy_from_slice(x);
        self.write_outputs();
        Ok(())
    }
    fn derivatives(&self) -> Vec<f64> {
        self.sim
            .as_ref()
            .map(|s| self.me_rhs(s).to_vec())
            .unwrap_or_default()
    }
    fn event_indicators(&self) -> Vec<f64> {
        self.sim
            .as_ref()
            .map(|s| vec![self.indicator(s)])
            .unwrap_or_default()
    }
    fn event_update(&mut self) -> EventUpdate {
        let Some(s) = &self.sim else {
            return EventUpdate::None;
        };
        let p = self.params_now(s);
        let lift = self.raw_rhs(s)[ix::VZ] > 0.0;
        let l = self.l.clone();
        let omega = self.omega_now(&p);
        let Some(s) = &mut self.sim else {
            return EventUpdate::None;
        };
        // Tunable parameters and scales set in event mode apply from here on.
        if self.dirty {
            if let Ok((base, scaled)) = l.plant.params_of(&self.values) {
                (s.base, s.plant.params) = (base, scaled);
                self.dirty = false;
            }
        }
        s.plant.x[ix::ACT..].copy_from_slice(&omega);
        let mut r = EventUpdate::None;
        if s.plant.on_ground {
            if lift {
                s.plant.on_ground = false;
            }
        } else if s.plant.x[ix::Z] <= TOUCH_HEIGHT && s.plant.x[ix::VZ] <= 0.0 {
            let mut x: [f64; NX] = s.plant.x;
            x[ix::Z] = x[ix::Z].min(0.0);
            r = match ground_contact(&p, &mut x) {
                Contact::Crashed { impact_speed } => EventUpdate::Terminate(format!(
                    "ground impact at {impact_speed:.3} m/s at t = {} s",
                    s.time
                )),
                _ => {
                    s.plant.on_ground = true;
                    EventUpdate::StatesChanged
                }
            };
            s.plant.x = x;
        }
        self.write_outputs();
        r
    }
    fn jacobian(&self) -> Vec<Vec<f64>> {
        let Some(s) = &self.sim else {
            return vec![vec![0.0; 22]; 12];
        };
        if self.resting(s, &self.raw_rhs(s)) {
            return vec![vec![0.0; 22]; 12];
        }
        let p = self.params_now(s);
        let x: [f64; 12] = std::array::from_fn(|i| s.plant.x[i]);
        let mut jac = quadrotor::jacobian(&p, &x, &self.omega_now(&p), &self.d_now());
        // A command beyond omega_max is clamped: no sensitivity to it.
        for i in 0..4 {
            if self.values[self.l.omega + i] > p.omega_max {
                jac.iter_mut().for_each(|row| row[12 + i] = 0.0);
            }
        }
        jac
    }
}

pub(super) fn info() -> ModelInfo {
    PlantOnlyLayout::build().0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::rk4_step;

    fn ix(m: &PlantModel, n: &str) -> usize {
        m.info().index_of(n).unwrap_or_else(|| panic!("{n}"))
    }

    fn model(z0: f64, omega: f64) -> PlantModel {
        let mut m = PlantModel::new();
        m.set(ix(&m, "z_0"), z0).unwrap();
        for i in 1..=4 {
            m.set(ix(&m, &format!("omega{i}")), omega).unwrap();
        }
        m.initialize(0.0).unwrap();
        m.check().unwrap();
        m
    }

    /// Integrate the Model Exchange right-hand side (RK4, 1 ms) until the
    /// ground indicator changes sign, then run event mode; at most `t_max`.
    fn fly_to_event(m: &mut PlantModel, t_max: f64) -> Option<EventUpdate> {
        let h = 1e-3;
        let mut g0 = m.event_indicators()[0];
        for _ in 0..(t_max / h) as usize {
            let x: [f64; 12] = m.states().try_into().unwrap();
            let next = rk4_step(
                |_, s: &[f64; 12]| {
                    m.set_states(s).unwrap();
                    m.derivatives().try_into().unwrap()
                },
                0.0,
                &x,
                h,
            );
            m.set_states(&next).unwrap();
            let g = m.event_indicators()[0];
            if g.signum() != g0.signum() {
                return Some(m.event_update());
            }
            g0 = g;
        }
        None
    }

    /// The derivative variables are the RK4 right-hand side, bit for bit.
    #[test]
    fn derivative_variables_are_the_rk4_right_hand_side() {
        let mut m = model(2.0, 210.0);
        let x = [
            0.1, -0.2, 2.0, 0.05, -0.03, 0.4, 0.3, 0.1, -0.2, 0.5, -0.4, 0.2,
        ];
        m.set_states(&x).unwrap();
        let p = QuadParams::default();
        let mut full = [0.0; NX];
        full[..12].copy_from_slice(&x);
        full[ix::ACT..].copy_from_slice(&[210.0; 4]);
        let want = quadrotor::derivatives(&p, &full, &[210.0; 4], &[0.0; 6]);
        for (k, s) in STATE_VARS.iter().enumerate() {
            let got = m.get(ix(&m, &format!("der({})", s.name)));
            assert_eq!(got.to_bits(), want[k].to_bits(), "der({})", s.name);
        }
    }

    /// Ground contact as a state event: a soft landing rests (derivatives 0)
    /// until the rotors lift it; a hard one terminates the run.
    #[test]
    fn ground_contact_is_a_state_event() {
        // free fall from 0.2 m: 1.98 m/s at impact, below crash_speed = 3 m/s
        let mut m = model(0.2, 0.0);
        assert_eq!(fly_to_event(&mut m, 1.0), Some(EventUpdate::StatesChanged));
        assert_eq!(m.states()[ix::Z], 0.0);
        assert_eq!(m.states()[ix::VZ], 0.0);
        assert!(m.derivatives().iter().all(|&d| d == 0.0));
        assert!(
            m.event_indicators()[0] < 0.0,
            "resting: upward acceleration < 0"
        );
        assert!(m.jacobian().iter().flatten().all(|&j| j == 0.0));
        // more thrust than weight: the indicator turns positive, lift-off
        let lift = 1.2 * QuadParams::default().hover_omega();
        for i in 1..=4 {
            m.set(ix(&m, &format!("omega{i}")), lift).unwrap();
        }
        assert!(m.event_indicators()[0] > 0.0);
        assert_eq!(m.event_update(), EventUpdate::None);
        assert_eq!(fly_to_event(&mut m, 0.5), None, "climbs away");
        assert!(m.states()[ix::Z] > 0.1);
        // free fall from 1 m: 4.4 m/s at impact, a crash
        let mut m = model(1.0, 0.0);
        match fly_to_event(&mut m, 1.0) {
            Some(EventUpdate::Terminate(reason)) => {
                assert!(reason.contains("ground impact"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
        // Model Exchange needs the ideal actuator, and says which parameter
        let mut m = PlantModel::new();
        m.set(ix(&m, "motor_tau"), 0.02).unwrap();
        m.initialize(0.0).unwrap();
        assert!(m.check().unwrap_err().contains("motor_tau"));
    }
}
