//! Geometric tracking control on SE(3) (Lee, Leok & McClamroch, "Geometric tracking
//! control of a quadrotor UAV on SE(3)", CDC 2010; a practical baseline,
//! docs/model.md#practical-baselines). With z up (e3 = (0, 0, 1)):
//!   e_x = x − x_d,  e_v = v − v_d
//!   F   = m (−k̄_x e_x − k̄_v e_v + g e3 + ẍ_d),   f = F · R e3         (§III)
//!   b3d = F/‖F‖,  b2d = b3d × b1d/‖b3d × b1d‖,  R_d = [b2d × b3d, b2d, b3d]
//!   e_R = ½ (R_dᵀ R − Rᵀ R_d)^∨,  e_Ω = Ω − Rᵀ R_d Ω_d                  (§III)
//!   M   = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J (Ω̂ Rᵀ R_d Ω_d − Rᵀ R_d Ω̇_d)  (§III)
//! with b1d = (cos ψ_d, sin ψ_d, 0). The paper's numerical-example gains scaled to
//! this airframe: k̄_x = 16, k̄_v = 5.6 per unit mass (the paper's k_x = 16 m,
//! k_v = 5.6 m), and k_R = 8.81·Ix/0.0820, k_Ω = 2.54·Ix/0.0820 (its roll inertia
//! 0.0820 kg m² replaced by ours). Choices: the roll and pitch of R_d pass through
//! the command filter every cascaded controller shares, which also gives Ω_d and
//! Ω̇_d (the references carry no jerk); the plant's near-hover form (seed 000 eq. 1)
//! takes the Euler rates as the body rates, so Ω = (φ̇, θ̇, ψ̇).

use super::prelude::*;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::parts::position_loop::select_thrust;
use super::parts::robust_adaptive::tilt_limited_vector;

pub const NAME: &str = "se3-geometric";
pub const SUMMARY: &str =
    "Geometric tracking control on SE(3) (Lee, Leok & McClamroch 2010), the paper's gains scaled to this airframe";
pub const SOURCE: &str =
    "Lee, Leok & McClamroch, CDC 2010 (docs/model.md#practical-baselines)";
/// This controller's `[controller.<name>]` table.
pub type Gains = Se3GeometricGains;

param_table! {
    /// Lee et al. 2010 §IV gains, per unit mass and per unit roll inertia.
    pub struct Se3GeometricGains {
        kx: "1/s2" = 16.0, [0.0, 1e4], tunable, "Position gain k_x/m (Lee et al. 2010 §IV: k_x = 16 m)";
        kv: "1/s" = 5.6, [0.0, 1e4], tunable, "Velocity gain k_v/m (Lee et al. 2010 §IV: k_v = 5.6 m)";
        kr: "1/s2" = 107.439, [0.0, 1e6], tunable, "Attitude gain k_R/Ix (Lee et al. 2010 §IV: k_R = 8.81 with Ix = 0.0820 kg m2)";
        komega: "1/s" = 30.976, [0.0, 1e5], tunable, "Angular-rate gain k_Omega/Ix (Lee et al. 2010 §IV: k_Omega = 2.54 with Ix = 0.0820 kg m2)";
    }
}

const SIGNALS: &[VarSpec] = &signal_table![
    e_R_x: "1", "Attitude error e_R, body x (Lee et al. §III)";
    e_R_y: "1", "Attitude error e_R, body y";
    e_R_z: "1", "Attitude error e_R, body z";
    e_Omega_x: "rad/s", "Angular-rate error e_Omega, body x (Lee et al. §III)";
    e_Omega_y: "rad/s", "Angular-rate error e_Omega, body y";
    e_Omega_z: "rad/s", "Angular-rate error e_Omega, body z";
];

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Cascade::new((NAME, SIGNALS), cfg.se3_geometric.clone(), (), cfg, ctx))
}

/// The vee map of a skew-symmetric matrix.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// Roll and pitch of the ZYX rotation R = Rz(ψ) Ry(θ) Rx(φ).
fn roll_pitch(r: &Matrix3<f64>) -> (f64, f64) {
    let theta = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let phi = r[(2, 1)].atan2(r[(2, 2)]);
    (phi, theta)
}

fn euler(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    Rotation3::from_euler_angles(phi, theta, psi).into_inner()
}

impl CascadeLaw for Se3GeometricGains {
    type State = ();

    fn step(&self, _: &mut (), c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let (g, p) = (self, &c.nominal);
        let tilt = c.common.tilt_max;
        // the desired force (x and y left free under an attitude override)
        let mut a = [0.0; 3];
        for i in 0..3 {
            a[i] = sp.acc[i] - g.kx * (x[i] - sp.pos[i]) - g.kv * (x[6 + i] - sp.vel[i]);
        }
        a[2] += p.g;
        if sp.attitude.is_some() {
            a[0] = 0.0;
            a[1] = 0.0;
        }
        let (f, _) = tilt_limited_vector(a.map(|v| p.mass * v), tilt);
        let fv = Vector3::from(f);
        // R_d from b3d and the heading b1d
        let (phi_d, theta_d) = if fv.norm() > crate::virtual_control::MIN_THRUST {
            let b3 = fv.normalize();
            let b1d = Vector3::new(sp.yaw.cos(), sp.yaw.sin(), 0.0);
            let b2 = b3.cross(&b1d).normalize();
            let rd = Matrix3::from_columns(&[b2.cross(&b3), b2, b3]);
            roll_pitch(&rd)
        } else {
            (0.0, 0.0)
        };
        let (eta, thrust_override) = c.attitude.targets(sp, phi_d, theta_d, dt);
        let r = euler(x[3], x[4], x[5]);
        let rd = euler(eta[0].0, eta[1].0, eta[2].0);
        // f = F · R e3 (altitude hold at the measured attitude under an override)
        let f_along = fv.dot(&r.column(2).into_owned());
        let thrust = select_thrust(sp, thrust_override, f_along.max(0.0), f[2], x, tilt);
        // attitude errors and moment (§III)
        let omega = Vector3::new(x[9], x[10], x[11]);
        let omega_d = Vector3::new(eta[0].1, eta[1].1, eta[2].1);
        let omega_d_dot = Vector3::new(eta[0].2, eta[1].2, eta[2].2);
        let rt_rd = r.transpose() * rd;
        let e_r = 0.5 * vee(&(rd.transpose() * r - rt_rd));
        let e_w = omega - rt_rd * omega_d;
        let j = Matrix3::from_diagonal(&Vector3::new(p.ixx, p.iyy, p.izz));
        let (k_r, k_w) = (g.kr * p.ixx, g.komega * p.ixx);
        let m = -k_r * e_r - k_w * e_w + omega.cross(&(j * omega))
            - j * (omega.cross(&(rt_rd * omega_d)) - rt_rd * omega_d_dot);
        c.signals.copy_from_slice(&[e_r[0], e_r[1], e_r[2], e_w[0], e_w[1], e_w[2]]);
        [thrust, m[0], m[1], m[2]]
    }
}
