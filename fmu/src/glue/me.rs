//! Model Exchange (FMI 2.0 §3, FMI 3.0 §3) for both versions: the event and
//! continuous-time modes, time, continuous states, derivatives, event
//! indicators, and the directional and adjoint derivatives of the derivatives
//! and states with respect to the states and inputs. The model side is
//! [`rotorsim_model::cosim::Continuous`]; nothing here knows the physics.

use rotorsim_model::cosim::{EventUpdate, MeInfo};
use rotorsim_model::params::Num;

use super::{Instance, Mode, Status};

/// What event mode reports back (fmi2EventInfo / fmi3UpdateDiscreteStates).
#[derive(Clone, Copy, Debug, Default)]
pub struct EventInfo {
    pub terminate: bool,
    pub states_changed: bool,
}

/// Modes in which the model's continuous quantities can be read.
const READ: &[Mode] = &[Mode::Event, Mode::Continuous, Mode::Terminated, Mode::Error];

impl Instance {
    fn me_info(&self, func: &str) -> Result<MeInfo, Status> {
        match (&self.model.info().me, self.me) {
            (Some(m), true) => Ok(m.clone()),
            _ => Err(self.error(&format!(
                "{func}: Model Exchange function called on a co-simulation instance"
            ))),
        }
    }

    fn me_check(&self, func: &str, modes: &[Mode]) -> Result<MeInfo, Status> {
        let info = self.me_info(func)?;
        self.allowed(func, modes)?;
        Ok(info)
    }

    pub fn enter_event_mode(&mut self, func: &str) -> Status {
        match self.me_check(func, &[Mode::Event, Mode::Continuous]) {
            Ok(_) => {
                self.mode = Mode::Event;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn enter_continuous_time_mode(&mut self, func: &str) -> Status {
        match self.me_check(func, &[Mode::Event]) {
            Ok(_) => {
                self.mode = Mode::Continuous;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    /// fmi2NewDiscreteStates / fmi3UpdateDiscreteStates: one event iteration.
    /// A crash ends the run: `terminate`, and the reason logged as a warning.
    pub fn update_discrete_states(&mut self, func: &str) -> (Status, EventInfo) {
        if let Err(s) = self.me_check(func, &[Mode::Event]) {
            return (s, EventInfo::default());
        }
        let Some(c) = self.model.continuous() else {
            return (self.error(func), EventInfo::default());
        };
        match c.event_update() {
            EventUpdate::None => (Status::Ok, EventInfo::default()),
            EventUpdate::StatesChanged => (
                Status::Ok,
                EventInfo {
                    terminate: false,
                    states_changed: true,
                },
            ),
            EventUpdate::Terminate(reason) => {
                self.terminated_by_model = true;
                self.last_successful_time = self.model.time();
                self.log(
                    Status::Warning,
                    "logStatusWarning",
                    &format!("{func}: simulation terminated: {reason}"),
                );
                (
                    Status::Warning,
                    EventInfo {
                        terminate: true,
                        states_changed: true,
                    },
                )
            }
        }
    }

    /// fmi2CompletedIntegratorStep / fmi3CompletedIntegratorStep: the events
    /// are state events, so there is none to ask for; a warning the inputs set
    /// since the last accepted step brought (a plant its rotors cannot lift) is
    /// reported here, as `doStep` reports it. Returns (enterEventMode, terminate).
    pub fn completed_integrator_step(&mut self, func: &str) -> (Status, bool, bool) {
        match self.me_check(func, &[Mode::Continuous]) {
            Ok(_) => {
                let t = self.model.time();
                let status = self.report_new_warnings(|| format!("{func} at t = {t}"));
                (status, false, self.terminated_by_model)
            }
            Err(s) => (s, false, false),
        }
    }

    pub fn set_time(&mut self, func: &str, t: f64) -> Status {
        if let Err(s) = self.me_check(func, &[Mode::Event, Mode::Continuous]) {
            return s;
        }
        if !t.is_finite() {
            return self.error(&format!("{func}: time must be finite, got {}", Num(t)));
        }
        if let Some(c) = self.model.continuous() {
            c.set_time(t);
        }
        Status::Ok
    }

    pub fn set_continuous_states(&mut self, func: &str, x: &[f64]) -> Status {
        if let Err(s) = self.me_check(func, &[Mode::Event, Mode::Continuous]) {
            return s;
        }
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return self.error(&format!("{func}: non-finite state {v}"));
        }
        let r = match self.model.continuous() {
            Some(c) => c.set_states(x),
            None => Err("no Model Exchange interface".into()),
        };
        match r {
            Ok(()) => Status::Ok,
            Err(e) => self.error(&format!("{func}: {e}")),
        }
    }

    /// Copy one of the model's vectors (states, derivatives, indicators,
    /// nominals) into `out`, whose length must be the model's.
    pub fn get_vector(
        &mut self,
        func: &str,
        out: &mut [f64],
        what: impl FnOnce(&MeInfo, &mut dyn rotorsim_model::cosim::Continuous) -> Vec<f64>,
    ) -> Status {
        let info = match self.me_check(func, READ) {
            Ok(i) => i,
            Err(s) => return s,
        };
        let v = match self.model.continuous() {
            Some(c) => what(&info, c),
            None => return self.error(func),
        };
        if v.len() != out.len() {
            return self.error(&format!(
                "{func}: the model has {} values, {} asked for",
                v.len(),
                out.len()
            ));
        }
        out.copy_from_slice(&v);
        Status::Ok
    }

    /// Number of continuous states and of event indicators.
    pub fn me_sizes(&self, func: &str) -> Result<(usize, usize), Status> {
        let info = self.me_info(func)?;
        Ok((info.states.len(), info.indicators.len()))
    }

    /// The Jacobian restricted to `unknowns` (rows) × `knowns` (columns), by
    /// value reference. An unknown is a state derivative or a state; a known
    /// is a state or an input of [`MeInfo::jacobian_inputs`].
    fn sub_jacobian(
        &mut self,
        func: &str,
        unknowns: &[u32],
        knowns: &[u32],
    ) -> Result<Vec<Vec<f64>>, Status> {
        let info = self.me_check(func, READ)?;
        let n = info.states.len();
        let name = |inst: &Instance, vr: u32| {
            inst.model
                .info()
                .vars
                .get((vr as usize).wrapping_sub(1))
                .map_or(format!("value reference {vr}"), |v| {
                    format!("`{}` (vr {vr})", v.name)
                })
        };
        let mut cols = Vec::with_capacity(knowns.len());
        for &vr in knowns {
            let i = (vr as usize).wrapping_sub(1);
            let col = info.states.iter().position(|&s| s == i).or_else(|| {
                info.jacobian_inputs
                    .iter()
                    .position(|&u| u == i)
                    .map(|k| n + k)
            });
            match col {
                Some(c) => cols.push(c),
                None => {
                    let inputs: Vec<&str> = info
                        .jacobian_inputs
                        .iter()
                        .map(|&u| self.model.info().vars[u].name.as_str())
                        .collect();
                    return Err(self.error(&format!(
                        "{func}: known {} is not a continuous state nor one of the inputs with derivatives ({})",
                        name(self, vr),
                        inputs.join(", ")
                    )));
                }
            }
        }
        // Row of each unknown: Some(k) = derivative k, Err(k) = state k.
        let mut rows = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            let i = (vr as usize).wrapping_sub(1);
            if let Some(k) = info.derivatives.iter().position(|&d| d == i) {
                rows.push(Ok(k));
            } else if let Some(k) = info.states.iter().position(|&s| s == i) {
                rows.push(Err(k));
            } else {
                return Err(self.error(&format!(
                    "{func}: unknown {} is not a state derivative nor a continuous state",
                    name(self, vr)
                )));
            }
        }
        let Some(c) = self.model.continuous() else {
            return Err(self.error(func));
        };
        let jac = c.jacobian();
        Ok(rows
            .iter()
            .map(|r| {
                cols.iter()
                    .map(|&j| match *r {
                        Ok(k) => jac[k][j],
                        Err(k) => (j == k) as u8 as f64,
                    })
                    .collect()
            })
            .collect())
    }

    /// fmi2GetDirectionalDerivative / fmi3GetDirectionalDerivative:
    /// `sensitivity = J · seed`; fmi3GetAdjointDerivative (`adjoint`):
    /// `sensitivity = Jᵀ · seed`.
    pub fn jacobian_product(
        &mut self,
        func: &str,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
        adjoint: bool,
    ) -> Status {
        let (ns, no) = if adjoint {
            (unknowns.len(), knowns.len())
        } else {
            (knowns.len(), unknowns.len())
        };
        if seed.len() != ns || out.len() != no {
            return self.error(&format!(
                "{func}: {} seeds and {} sensitivities for {} unknowns and {} knowns",
                seed.len(),
                out.len(),
                unknowns.len(),
                knowns.len()
            ));
        }
        match self.sub_jacobian(func, unknowns, knowns) {
            Ok(j) => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = if adjoint {
                        j.iter().zip(seed).map(|(row, s)| row[i] * s).sum()
                    } else {
                        j[i].iter().zip(seed).map(|(a, b)| a * b).sum()
                    };
                }
                Status::Ok
            }
            Err(s) => s,
        }
    }
}
