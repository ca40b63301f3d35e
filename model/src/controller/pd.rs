//! Cascaded PD baseline: position PD with feed-forward → virtual control (eq. 3–4)
//! → attitude PD with inertia scaling. Uses the controller's nominal model.

use super::prelude::*;

use crate::virtual_control::attitude_from_virtual;

pub const NAME: &str = "pd";
pub const SUMMARY: &str = "Cascaded PD with model-based feed-forward (sanity baseline)";
pub const SOURCE: &str = "rotorsim baseline; PD of seed 001";
/// This controller's `[controller.<name>]` table.
pub type Gains = PdGains;

param_table! {
    /// Cascaded PD gains (poles at about 2 rad/s for position, 20 rad/s for attitude).
    pub struct PdGains {
        kp_xy: "1/s2" = 4.0, [0.0, 1e6], tunable, "Horizontal position proportional gain";
        kd_xy: "1/s" = 4.0, [0.0, 1e6], tunable, "Horizontal position derivative gain";
        kp_z: "1/s2" = 9.0, [0.0, 1e6], tunable, "Altitude proportional gain";
        kd_z: "1/s" = 6.0, [0.0, 1e6], tunable, "Altitude derivative gain";
        kp_att: "1/s2" = 400.0, [0.0, 1e7], tunable, "Roll/pitch proportional gain";
        kd_att: "1/s" = 40.0, [0.0, 1e5], tunable, "Roll/pitch derivative gain";
        kp_yaw: "1/s2" = 100.0, [0.0, 1e7], tunable, "Yaw proportional gain";
        kd_yaw: "1/s" = 20.0, [0.0, 1e5], tunable, "Yaw derivative gain";
    }
}

const SIGNALS: &[VarSpec] = &signal_table![
    ax_cmd: "m/s2", "Commanded acceleration x";
    ay_cmd: "m/s2", "Commanded acceleration y";
    az_cmd: "m/s2", "Commanded acceleration z";
    Ux: "N", "Virtual control Ux (seed 000 eq. 3)";
    Uy: "N", "Virtual control Uy (seed 000 eq. 3)";
    Uz: "N", "Virtual control Uz (seed 000 eq. 3)";
];

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Cascade::new((NAME, SIGNALS), cfg.pd.clone(), (), cfg, ctx))
}

impl CascadeLaw for PdGains {
    type State = ();

    fn step(&self, _: &mut (), c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x) = (input.setpoint, input.state);
        let (g, p) = (self, &c.nominal);
        let (kp, kd) = ([g.kp_xy, g.kp_xy, g.kp_z], [g.kd_xy, g.kd_xy, g.kd_z]);
        let mut a = [0.0; 3];
        for i in 0..3 {
            a[i] = sp.acc[i] + kp[i] * (sp.pos[i] - x[i]) + kd[i] * (sp.vel[i] - x[6 + i]);
        }
        // virtual control with gravity and drag feed-forward (eq. 1, 3)
        let u = [
            p.mass * a[0] + p.kftx * x[6],
            p.mass * a[1] + p.kfty * x[7],
            p.mass * (a[2] + p.g) + p.kftz * x[8],
        ];
        let cmd = attitude_from_virtual(u, sp.yaw, c.common.tilt_max);
        let (eta, thrust) = c.attitude.targets_and_thrust(input, &cmd, u[2], c.common.tilt_max);
        let inertia = [p.ixx, p.iyy, p.izz];
        let (kpa, kda) = (
            [g.kp_att, g.kp_att, g.kp_yaw],
            [g.kd_att, g.kd_att, g.kd_yaw],
        );
        let drag = [p.kfrx, p.kfry, p.kfrz];
        let mut tau = [0.0; 3];
        for i in 0..3 {
            let (e, ed) = axis_errors(eta[i], x, i);
            tau[i] = inertia[i] * (eta[i].2 + kpa[i] * e + kda[i] * ed) + drag[i] * x[9 + i];
        }
        c.signals.copy_from_slice(&[a[0], a[1], a[2], u[0], u[1], u[2]]);
        [thrust, tau[0], tau[1], tau[2]]
    }
}
