//! A deliberately minimal controller, compiled only with the `dummy-controller`
//! feature. It exists to prove the recipe "a controller is one file plus one
//! registry line": the test `tests/dummy_controller.rs` finds it in every front
//! end. It holds altitude with a PD on z and applies no torque.

use super::prelude::*;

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

const SIGNALS: &[VarSpec] = &signal_table![
    az_cmd: "m/s2", "Commanded acceleration z";
];

impl CascadeLaw for DummyGains {
    type State = ();

    fn step(&self, _: &mut (), c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, p) = (input.setpoint, input.state, &c.nominal);
        let az = sp.acc[2] + self.kp_z * (sp.pos[2] - x[2]) + self.kd_z * (sp.vel[2] - x[8]);
        c.signals[0] = az;
        [(p.mass * (p.g + az)).max(0.0), 0.0, 0.0, 0.0]
    }
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Cascade::new((NAME, SIGNALS), cfg.dummy.clone(), (), cfg, ctx))
}
