//! A deliberately minimal controller, compiled only with the `dummy-controller`
//! feature. It exists to prove the recipe "a controller is one file plus one
//! registry line": the test `tests/dummy_controller.rs` finds it in every front
//! end. It holds altitude with a PD on z and applies no torque.

use serde::{Deserialize, Serialize};

use super::{ControlInput, Controller, ControllerConfig, ControllerContext};
use crate::params::VarSpec;
use crate::param_table;

pub const NAME: &str = "dummy";
pub const SUMMARY: &str = "Altitude PD, no attitude control (registry test only)";
pub const SOURCE: &str = "rotorsim test";
/// This controller's `[controller.<name>]` table.
pub type Gains = DummyGains;

param_table! {
    /// Altitude PD gains of the test controller.
    pub struct DummyGains {
        kp_z: "1/s2" = 4.0, [0.0, 1e6], tunable, "Altitude proportional gain";
        kd_z: "1/s" = 4.0, [0.0, 1e6], tunable, "Altitude derivative gain";
    }
}

const SIGNALS: &[VarSpec] = &[VarSpec::signal("az_cmd", "m/s2", "Commanded acceleration z")];

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Dummy {
    gains: DummyGains,
    mass: f64,
    gravity: f64,
    signals: [f64; 1],
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Dummy {
        gains: cfg.dummy.clone(),
        mass: ctx.nominal.mass,
        gravity: ctx.nominal.g,
        signals: [0.0],
    })
}

impl Controller for Dummy {
    fn name(&self) -> &'static str {
        NAME
    }
    fn init(&mut self) {
        self.signals = [0.0];
    }
    fn update(&mut self, input: &ControlInput) -> [f64; 4] {
        let (sp, x) = (input.setpoint, input.state);
        let az = sp.acc[2] + self.gains.kp_z * (sp.pos[2] - x[2]) + self.gains.kd_z * (sp.vel[2] - x[8]);
        self.signals = [az];
        [(self.mass * (self.gravity + az)).max(0.0), 0.0, 0.0, 0.0]
    }
    fn attitude_reference(&self) -> [f64; 3] {
        [0.0; 3]
    }
    fn signal_vars(&self) -> &'static [VarSpec] {
        SIGNALS
    }
    fn signals(&self) -> &[f64] {
        &self.signals
    }
    controller_common!(DummyGains);
}
