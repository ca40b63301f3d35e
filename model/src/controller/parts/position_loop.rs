//! Pieces shared by the cascaded controllers of seeds 001/002: the seed-001 outer
//! loop (PD position control with small-angle inversion, backstepping altitude)
//! and the attitude-target selection (position-loop references through the
//! command filter, or the set-point's attitude override).

use crate::controller::{ControlInput, Setpoint};
use serde::{Deserialize, Serialize};

use crate::quadrotor::QuadParams;
use crate::virtual_control::{AttitudeCommand, CommandFilter};

/// Output of the seed-001 outer loop.
#[derive(Clone, Copy, Debug, Default)]
pub struct OuterCommand {
    pub thrust: f64,
    pub phi_d: f64,
    pub theta_d: f64,
    /// Commanded horizontal accelerations [m/s²] (seed 001 eq. 17).
    pub acc: [f64; 2],
}

/// Seed 001 §4.1. Horizontal: ẍ_c = ẍ_d + kp (x_d − x) + kd (ẋ_d − ẋ) (eq. 17,
/// gains by pole placement); small-angle inversion of eq. 18–19 with yaw ψ:
/// θ_d = (ẍ_c cψ + ÿ_c sψ)/g, φ_d = (ẍ_c sψ − ÿ_c cψ)/g (eq. 20), clamped to
/// ±tilt_max. Altitude by backstepping (eq. 21): z1 = z_d − z, z2 = ż_d + c1 z1 − ż,
/// U1 = m (g + z̈_d + c1 ż1 + z1 + c2 z2)/(cφ cθ) (V = ½z1² + ½z2², V̇ = −c1 z1² − c2 z2²).
#[allow(clippy::too_many_arguments)]
pub fn seed001_outer(
    sp: &Setpoint,
    x: &[f64; 12],
    kp_xy: f64,
    kd_xy: f64,
    c1_z: f64,
    c2_z: f64,
    tilt_max: f64,
    p: &QuadParams,
) -> OuterCommand {
    let ax = sp.acc[0] + kp_xy * (sp.pos[0] - x[0]) + kd_xy * (sp.vel[0] - x[6]);
    let ay = sp.acc[1] + kp_xy * (sp.pos[1] - x[1]) + kd_xy * (sp.vel[1] - x[7]);
    let (spsi, cpsi) = x[5].sin_cos();
    let theta_d = ((ax * cpsi + ay * spsi) / p.g).clamp(-tilt_max, tilt_max);
    let phi_d = ((ax * spsi - ay * cpsi) / p.g).clamp(-tilt_max, tilt_max);
    let z1 = sp.pos[2] - x[2];
    let z1_dot = sp.vel[2] - x[8];
    let z2 = sp.vel[2] + c1_z * z1 - x[8];
    let v = p.g + sp.acc[2] + c1_z * z1_dot + z1 + c2_z * z2;
    let tilt = (x[3].cos() * x[4].cos()).max(0.5); // guard: never divide by a near-zero cos
    let thrust = (p.mass * v / tilt).max(0.0);
    OuterCommand {
        thrust,
        phi_d,
        theta_d,
        acc: [ax, ay],
    }
}

/// The attitude-reference stage every cascaded controller shares: the position
/// loop's φ_d, θ_d through critically damped command filters (docs/model.md#command-filter)
/// and the yaw set-point, or the set-point's attitude override (seed 001 attitude
/// tasks). Remembers the last reference for logs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AttitudeShaper {
    filters: [CommandFilter; 2],
    last: [f64; 3],
}

impl AttitudeShaper {
    pub fn new(filter_omega: f64) -> Self {
        AttitudeShaper {
            filters: [CommandFilter::new(filter_omega); 2],
            last: [0.0; 3],
        }
    }

    /// Set the bandwidth of the roll and pitch command filters [rad/s].
    pub fn set_bandwidth(&mut self, omega: f64) {
        self.filters.iter_mut().for_each(|f| f.omega_n = omega);
    }

    pub fn reset(&mut self) {
        self.filters.iter_mut().for_each(CommandFilter::reset);
        self.last = [0.0; 3];
    }

    /// Targets (value, rate, acceleration) for roll, pitch and yaw, and the
    /// set-point's thrust override, if any.
    pub fn targets(
        &mut self,
        sp: &Setpoint,
        phi_d: f64,
        theta_d: f64,
        dt: f64,
    ) -> ([(f64, f64, f64); 3], Option<f64>) {
        let phi = self.filters[0].update(phi_d, dt);
        let th = self.filters[1].update(theta_d, dt);
        let mut eta = [phi, th, (sp.yaw, sp.yaw_rate, sp.yaw_acc)];
        let mut thrust = None;
        if let Some(att) = sp.attitude {
            for (i, r) in eta.iter_mut().enumerate() {
                *r = (att.angles[i], att.rates[i], att.accels[i]);
            }
            thrust = att.thrust;
        }
        self.last = [eta[0].0, eta[1].0, eta[2].0];
        (eta, thrust)
    }

    /// The stage after seed 000 eq. 4: the targets for `cmd` and the thrust,
    /// `cmd`'s or, under an attitude override, the altitude hold of
    /// [`select_thrust`] with the vertical force `uz` (`tilt_max` bounds its lean).
    pub fn targets_and_thrust(
        &mut self,
        input: &ControlInput,
        cmd: &AttitudeCommand,
        uz: f64,
        tilt_max: f64,
    ) -> ([(f64, f64, f64); 3], f64) {
        let (sp, x) = (input.setpoint, input.state);
        let (eta, thrust_override) = self.targets(sp, cmd.phi_d, cmd.theta_d, input.dt);
        (
            eta,
            select_thrust(sp, thrust_override, cmd.thrust, uz, x, tilt_max),
        )
    }

    /// (φ_d, θ_d, ψ_d) of the last [`AttitudeShaper::targets`].
    pub fn last(&self) -> [f64; 3] {
        self.last
    }
}

/// Thrust for a controller whose position loop forms (Ux, Uy, Uz): the set-point's
/// thrust if it gives one; under an attitude override without thrust, altitude hold
/// at the measured attitude, U1 = Uz/(cφ cθ) (not |U|, which grows with the
/// horizontal drift the override causes); otherwise eq. 4's U1 = |U|.
pub fn select_thrust(
    sp: &Setpoint,
    thrust_override: Option<f64>,
    eq4_thrust: f64,
    uz: f64,
    x: &[f64; 12],
    tilt_max: f64,
) -> f64 {
    match (sp.attitude, thrust_override) {
        (_, Some(t)) => t,
        (Some(_), None) => crate::virtual_control::thrust_for_vertical(uz, x[3], x[4], tilt_max),
        (None, None) => eq4_thrust,
    }
}

/// Boundary-layer saturation sat(s/Φ) (seed 001 §4.3: replaces sign to avoid chattering).
#[inline]
pub fn sat(s: f64, phi: f64) -> f64 {
    (s / phi).clamp(-1.0, 1.0)
}
