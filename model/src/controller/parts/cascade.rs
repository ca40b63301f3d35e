//! The frame every cascaded controller shares: its gains, the settings common to
//! all cascades, the nominal model, the attitude-reference stage and the logged
//! signals, with the whole [`Controller`] plumbing (reset, gains, state
//! save/restore). A cascaded controller is then only its law: an implementation
//! of [`CascadeLaw`] on its gain table, plus whatever state the law keeps.

use std::fmt;

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use super::position_loop::AttitudeShaper;
use crate::controller::{
    CommonSettings, ControlInput, Controller, ControllerConfig, ControllerContext,
};
use crate::params::{ParamError, ParamTable, VarSpec};
use crate::quadrotor::QuadParams;

/// What a cascaded law reads and writes besides its own state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CascadeParts {
    pub common: CommonSettings,
    /// The controller's (nominal) model of the plant.
    pub nominal: QuadParams,
    pub attitude: AttitudeShaper,
    /// The signals of the last step, in the order of the controller's table.
    pub signals: Vec<f64>,
}

/// The law of a cascaded controller, implemented on its gain table.
pub trait CascadeLaw:
    ParamTable + Clone + fmt::Debug + Serialize + DeserializeOwned + Send + 'static
{
    /// What the law keeps between steps (`()` for a static law).
    type State: Clone + fmt::Debug + Serialize + DeserializeOwned + Send + 'static;

    /// Return the state to its initial value (the frame resets the parts).
    fn reset(&self, _state: &mut Self::State) {}

    /// One control step: the requested wrench [U1, U2, U3, U4]; writes `c.signals`.
    fn step(&self, state: &mut Self::State, c: &mut CascadeParts, input: &ControlInput)
        -> [f64; 4];
}

/// A cascaded controller: a [`CascadeLaw`] in the shared frame.
#[derive(Clone, Debug)]
pub struct Cascade<G: CascadeLaw> {
    name: &'static str,
    signal_vars: &'static [VarSpec],
    pub gains: G,
    pub state: G::State,
    pub parts: CascadeParts,
}

impl<G: CascadeLaw> Cascade<G> {
    /// The controller `name` with signals `signal_vars`, initialised.
    pub fn new(
        (name, signal_vars): (&'static str, &'static [VarSpec]),
        gains: G,
        state: G::State,
        cfg: &ControllerConfig,
        ctx: &ControllerContext,
    ) -> Self {
        let parts = CascadeParts {
            common: cfg.common(),
            nominal: ctx.nominal.clone(),
            attitude: AttitudeShaper::new(cfg.attitude_filter_omega),
            signals: vec![0.0; signal_vars.len()],
        };
        let mut c = Cascade {
            name,
            signal_vars,
            gains,
            state,
            parts,
        };
        c.init();
        c
    }
}

impl<G: CascadeLaw> Controller for Cascade<G> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn init(&mut self) {
        self.parts.attitude.reset();
        self.parts.signals.fill(0.0);
        self.gains.reset(&mut self.state);
    }

    fn update(&mut self, input: &ControlInput) -> [f64; 4] {
        self.gains.step(&mut self.state, &mut self.parts, input)
    }

    fn attitude_reference(&self) -> [f64; 3] {
        self.parts.attitude.last()
    }
    fn signal_vars(&self) -> &'static [VarSpec] {
        self.signal_vars
    }
    fn signals(&self) -> &[f64] {
        &self.parts.signals
    }
    fn gain_vars(&self) -> &'static [VarSpec] {
        G::VARS
    }
    fn gain(&self, index: usize) -> Option<f64> {
        self.gains.get(index)
    }
    fn set_gain(&mut self, index: usize, value: f64) -> Result<(), ParamError> {
        self.gains.set_checked(index, value, "controller")
    }
    fn boxed_clone(&self) -> Box<dyn Controller> {
        Box::new(self.clone())
    }
    /// Gains, the law's state and the parts, in that order (bincode).
    fn save_state(&self) -> Vec<u8> {
        bincode::serialize(&(&self.gains, &self.state, &self.parts))
            .expect("controller state serialises")
    }
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let (gains, state, parts): (G, G::State, CascadeParts) =
            bincode::deserialize(bytes).map_err(|e| format!("bad controller state: {e}"))?;
        if parts.signals.len() != self.signal_vars.len() {
            return Err(format!(
                "bad controller state: {} signals, {} expects {}",
                parts.signals.len(),
                self.name,
                self.signal_vars.len()
            ));
        }
        (self.gains, self.state, self.parts) = (gains, state, parts);
        Ok(())
    }
}
