//! Virtual control and attitude-reference extraction (seed 000 eq. 3–4, docs/model.md#virtual-control),
//! and the command filter that gives the attitude references their derivatives.

use crate::subnormal::flush_tiny;
use serde::{Deserialize, Serialize};

/// Result of [`attitude_from_virtual`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeCommand {
    /// Total thrust U1 [N].
    pub thrust: f64,
    pub phi_d: f64,
    pub theta_d: f64,
    /// A guard changed the request (Uz <= 0, U1 -> 0, or the tilt limit).
    pub limited: bool,
}

/// Smallest thrust treated as non-zero when forming the attitude references [N].
pub const MIN_THRUST: f64 = 1e-6;

/// From the virtual inputs (Ux, Uy, Uz) [N] and the yaw reference, the thrust and
/// the roll/pitch references (seed 000 eq. 4) with explicit guards (docs/model.md#virtual-control):
/// - Uz <= 0 (a free-fall request) is clamped to Uz = 0 before U1 = |U| (choice 1);
/// - U1 -> 0 leaves the attitude references level;
/// - phi_d, theta_d are clamped to ±tilt_max.
pub fn attitude_from_virtual(u: [f64; 3], psi_d: f64, tilt_max: f64) -> AttitudeCommand {
    let [ux, uy, uz_req] = u;
    let uz = uz_req.max(0.0);
    let mut limited = uz != uz_req;
    let thrust = (ux * ux + uy * uy + uz * uz).sqrt(); // eq. 4
    if thrust < MIN_THRUST {
        return AttitudeCommand {
            thrust,
            phi_d: 0.0,
            theta_d: 0.0,
            limited: true,
        };
    }
    let (spsi, cpsi) = psi_d.sin_cos();
    let phi_arg = ((ux * spsi - uy * cpsi) / thrust).clamp(-1.0, 1.0);
    let mut phi_d = phi_arg.asin(); // eq. 4
    let mut theta_d = (ux * cpsi + uy * spsi).atan2(uz); // eq. 4, atan with Uz >= 0
    if phi_d.abs() > tilt_max {
        phi_d = phi_d.clamp(-tilt_max, tilt_max);
        limited = true;
    }
    if theta_d.abs() > tilt_max {
        theta_d = theta_d.clamp(-tilt_max, tilt_max);
        limited = true;
    }
    AttitudeCommand {
        thrust,
        phi_d,
        theta_d,
        limited,
    }
}

/// Collective thrust that gives the vertical force `uz` at the measured attitude,
/// U1 = Uz/(cφ cθ) (seed 000 eq. 3 solved for U1), for altitude hold while the
/// attitude follows an override. Uz < 0 is clamped to 0 (docs/model.md#virtual-control, choice 1) and the
/// cosine product is bounded below by cos²(tilt_max).
pub fn thrust_for_vertical(uz: f64, phi: f64, theta: f64, tilt_max: f64) -> f64 {
    let c = (phi.cos() * theta.cos()).max(tilt_max.cos().powi(2));
    uz.max(0.0) / c
}

/// Critically damped second-order command filter, r -> (y, y', y''), discretised
/// exactly for an input held over each step (docs/model.md#command-filter, engineering choice 3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CommandFilter {
    pub omega_n: f64,
    pub y: f64,
    pub y_dot: f64,
    pub y_ddot: f64,
    initialised: bool,
}

impl CommandFilter {
    pub fn new(omega_n: f64) -> Self {
        CommandFilter {
            omega_n,
            ..Default::default()
        }
    }

    /// A filter already at rest on `y`.
    pub fn at_rest(omega_n: f64, y: f64) -> Self {
        CommandFilter {
            omega_n,
            y,
            initialised: true,
            ..Default::default()
        }
    }

    /// Output before the step (value, rate, acceleration) given input `r` now.
    /// The first call starts the filter at rest on `r`.
    #[inline]
    pub fn update(&mut self, r: f64, h: f64) -> (f64, f64, f64) {
        let w = self.omega_n;
        if !self.initialised {
            self.y = r;
            self.y_dot = 0.0;
            self.initialised = true;
        }
        let e = self.y - r;
        self.y_ddot = -w * w * e - 2.0 * w * self.y_dot;
        let out = (self.y, self.y_dot, self.y_ddot);
        // exact ZOH propagation of the critically damped pair
        let ex = (-w * h).exp();
        let e_next = ex * ((1.0 + w * h) * e + h * self.y_dot);
        let v_next = ex * (-w * w * h * e + (1.0 - w * h) * self.y_dot);
        // on a constant input the pair decays geometrically (docs/model.md#command-filter): flush so
        // that it settles on r instead of sticking in the subnormal range (crate::subnormal)
        self.y = r + flush_tiny(e_next);
        self.y_dot = flush_tiny(v_next);
        out
    }

    pub fn reset(&mut self) {
        self.initialised = false;
        self.y = 0.0;
        self.y_dot = 0.0;
        self.y_ddot = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_request_is_level() {
        let c = attitude_from_virtual([0.0, 0.0, 4.77], 0.3, 0.6);
        assert!((c.thrust - 4.77).abs() < 1e-12);
        assert_eq!(c.phi_d, 0.0);
        assert_eq!(c.theta_d, 0.0);
        assert!(!c.limited);
    }

    #[test]
    fn virtual_inputs_round_trip_through_eq3() {
        // attitude + thrust -> eq. 3 -> eq. 4 recovers them
        let (phi, theta, psi, u1): (f64, f64, f64, f64) = (0.1, -0.2, 0.7, 5.0);
        let ux = (phi.cos() * theta.sin() * psi.cos() + phi.sin() * psi.sin()) * u1;
        let uy = (phi.cos() * theta.sin() * psi.sin() - phi.sin() * psi.cos()) * u1;
        let uz = phi.cos() * theta.cos() * u1;
        let c = attitude_from_virtual([ux, uy, uz], psi, 1.0);
        assert!((c.thrust - u1).abs() < 1e-12);
        assert!((c.phi_d - phi).abs() < 1e-12);
        assert!((c.theta_d - theta).abs() < 1e-12);
    }

    #[test]
    fn guards() {
        let c = attitude_from_virtual([0.0, 0.0, -3.0], 0.0, 0.6);
        assert!(c.limited && c.thrust == 0.0 && c.phi_d == 0.0);
        let c = attitude_from_virtual([10.0, 0.0, 1.0], 0.0, 0.6);
        assert!(c.limited && c.theta_d == 0.6);
        let c = attitude_from_virtual([0.0, 0.0, 0.0], 0.0, 0.6);
        assert!(c.limited && c.thrust == 0.0);
    }

    #[test]
    fn command_filter_tracks_step_with_consistent_derivatives() {
        let mut f = CommandFilter::new(40.0);
        let h = 1e-3;
        f.update(0.0, h);
        let mut prev = (0.0, 0.0, 0.0);
        for k in 0..1000 {
            let o = f.update(1.0, h);
            if k > 0 {
                // finite-difference consistency of the rate
                let fd = (o.0 - prev.0) / h;
                assert!((fd - 0.5 * (o.1 + prev.1)).abs() < 0.05 * (1.0 + o.1.abs()));
            }
            prev = o;
        }
        assert!((prev.0 - 1.0).abs() < 1e-6);
    }
}
