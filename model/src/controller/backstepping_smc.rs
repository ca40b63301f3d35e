//! Backstepping sliding-mode control (baseline of seed 002; its ref. [36], Bouadi et al.).
//!
//! Per axis, ÿ = f_nom + b u + (uncertainty), with e1 = y − y_d:
//!   α = ẏ_d − c1 e1,  e2 = ẏ − α                          (backstepping, V1 = ½e1²)
//!   u = (1/b)(ÿ_d − c1 ė1 − e1 − c2 e2 − η sat(e2/Φ) − f_nom)   (V = V1 + ½e2²)
//! giving ė1 = e2 − c1 e1, ė2 = −e1 − c2 e2 − η sat(e2/Φ) + Δ. The sliding
//! surface is e2. Translation: u is the acceleration, turned into (U1, φ_d, θ_d)
//! by seed 000 eq. 3–4; f_nom is the nominal drag. Rotation: b = 1/I and f_nom the
//! nominal gyroscopic coupling and drag of seed 000 eq. 1 (rotor term omitted).

use super::prelude::*;

use super::parts::position_loop::sat;
use crate::virtual_control::attitude_from_virtual;

pub const NAME: &str = "backstepping-smc";
pub const SUMMARY: &str = "Backstepping sliding-mode control with nominal-model compensation";
pub const SOURCE: &str = "seed 002 baseline (its ref. [36])";
/// This controller's `[controller.<name>]` table.
pub type Gains = BacksteppingSmcGains;

param_table! {
    /// c1 = c2 put the linear error poles of s² + (c1+c2)s + c1c2 + 1 (shared rule).
    pub struct BacksteppingSmcGains {
        c1_xy: "1/s" = 1.75, [0.0, 1e4], tunable, "Backstepping gain c1, x/y (poles ~2 rad/s)";
        c2_xy: "1/s" = 1.75, [0.0, 1e4], tunable, "Backstepping gain c2, x/y";
        c1_z: "1/s" = 2.83, [0.0, 1e4], tunable, "Backstepping gain c1, z (poles ~3 rad/s)";
        c2_z: "1/s" = 2.83, [0.0, 1e4], tunable, "Backstepping gain c2, z";
        c1_att: "1/s" = 20.0, [0.0, 1e4], tunable, "Backstepping gain c1, attitude (poles ~20 rad/s)";
        c2_att: "1/s" = 20.0, [0.0, 1e4], tunable, "Backstepping gain c2, attitude";
        eta_pos: "m/s2" = 0.5, [0.0, 1e4], tunable, "Sliding gain, translation";
        phi_pos: "m/s" = 0.25, [1e-9, 1e4], tunable, "Boundary layer, translation";
        eta_att: "rad/s2" = 10.0, [0.0, 1e5], tunable, "Sliding gain, rotation (same as seed-001 SMC)";
        phi_att: "rad/s" = 0.5, [1e-9, 1e4], tunable, "Boundary layer, rotation";
    }
}

/// One backstepping-SMC axis: returns (u, e2).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn bs_smc_axis(
    e1: f64,
    e1_dot: f64,
    rate: f64,
    ref_rate: f64,
    ref_acc: f64,
    c1: f64,
    c2: f64,
    eta: f64,
    phi: f64,
) -> (f64, f64) {
    let alpha = ref_rate - c1 * e1;
    let e2 = rate - alpha;
    (
        ref_acc - c1 * e1_dot - e1 - c2 * e2 - eta * sat(e2, phi),
        e2,
    )
}

const SIGNALS: &[VarSpec] = &signal_table![
    sliding_surface_x: "m/s", "Sliding surface e2 = v - alpha, x";
    sliding_surface_y: "m/s", "Sliding surface, y";
    sliding_surface_z: "m/s", "Sliding surface, z";
    sliding_surface_phi: "rad/s", "Sliding surface, roll";
    sliding_surface_theta: "rad/s", "Sliding surface, pitch";
    sliding_surface_psi: "rad/s", "Sliding surface, yaw";
];

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Cascade::new((NAME, SIGNALS), cfg.backstepping_smc.clone(), (), cfg, ctx))
}

impl CascadeLaw for BacksteppingSmcGains {
    type State = ();

    fn step(&self, _: &mut (), c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let (g, p) = (self, &c.nominal);
        let drag = [p.kftx, p.kfty, p.kftz];
        let mut u = [0.0; 3];
        for i in 0..3 {
            let (c1, c2) = if i < 2 {
                (g.c1_xy, g.c2_xy)
            } else {
                (g.c1_z, g.c2_z)
            };
            let e1 = x[i] - sp.pos[i];
            let e1_dot = x[6 + i] - sp.vel[i];
            let (a, e2) = bs_smc_axis(
                e1,
                e1_dot,
                x[6 + i],
                sp.vel[i],
                sp.acc[i],
                c1,
                c2,
                g.eta_pos,
                g.phi_pos,
            );
            // virtual control (seed 000 eq. 3) with nominal drag and gravity
            u[i] = p.mass * a + drag[i] * x[6 + i] + if i == 2 { p.mass * p.g } else { 0.0 };
            c.signals[i] = e2;
        }
        let cmd = attitude_from_virtual(u, sp.yaw, c.common.tilt_max);
        let (eta, thrust_override) = c.attitude.targets(sp, cmd.phi_d, cmd.theta_d, dt);
        let inertia = [p.ixx, p.iyy, p.izz];
        let rdrag = [p.kfrx, p.kfry, p.kfrz];
        let (pd, qd, rd) = (x[9], x[10], x[11]);
        // nominal couplings of seed 000 eq. 1 (gyroscopic rotor term omitted)
        let f_nom = [
            (p.iyy - p.izz) / p.ixx * qd * rd - rdrag[0] / p.ixx * pd,
            (p.izz - p.ixx) / p.iyy * pd * rd - rdrag[1] / p.iyy * qd,
            (p.ixx - p.iyy) / p.izz * pd * qd - rdrag[2] / p.izz * rd,
        ];
        let mut tau = [0.0; 3];
        for j in 0..3 {
            let (r, r1, r2) = eta[j];
            let e = x[3 + j] - r;
            let e1 = if j == 2 { wrap_angle(e) } else { e };
            let e1_dot = x[9 + j] - r1;
            let (a, e2) = bs_smc_axis(
                e1,
                e1_dot,
                x[9 + j],
                r1,
                r2,
                g.c1_att,
                g.c2_att,
                g.eta_att,
                g.phi_att,
            );
            tau[j] = inertia[j] * (a - f_nom[j]);
            c.signals[3 + j] = e2;
        }
        // attitude tasks: the altitude loop alone sets the thrust, U1 = Uz/(cφ cθ)
        let thrust = if sp.attitude.is_some() {
            u[2].max(0.0) / (x[3].cos() * x[4].cos()).max(0.5)
        } else {
            cmd.thrust
        };
        [thrust_override.unwrap_or(thrust), tau[0], tau[1], tau[2]]
    }
}
