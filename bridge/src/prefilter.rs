//! Smoothing prefilter between discontinuous MAVLink targets and the controller.
//!
//! The dual-NN SMC uses y_d, y_d' and y_d''; offboard and mission targets jump.
//! Each axis is a critically damped second-order system
//! `a = wn^2 (p_target - p) + 2 wn (v_target - v)` with the reference velocity
//! and acceleration clamped (horizontal and vertical limits), integrated at the
//! control rate. Position targets carry an optional velocity feed-forward;
//! velocity targets drop the position term and integrate the position.

use rotorsim_model::controller::{wrap_angle, Setpoint};

/// Per-axis target of the prefilter (internal ENU frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisTarget {
    /// Go to and hold this position, with a velocity feed-forward.
    Position { pos: f64, vel: f64 },
    /// Track this velocity (position integrates).
    Velocity(f64),
    /// Follow a trajectory point: position, velocity and acceleration
    /// feed-forward (an orbit: the centripetal acceleration is fed forward, so
    /// the reference stays on the circle once it has joined it).
    Track { pos: f64, vel: f64, acc: f64 },
}

#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub wn: f64,
    pub v_max_xy: f64,
    pub v_max_up: f64,
    pub v_max_down: f64,
    pub a_max: f64,
    /// Yaw slew-rate limit [rad/s] and yaw acceleration limit [rad/s2].
    pub yaw_rate_max: f64,
    pub yaw_acc_max: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            wn: 1.6,
            v_max_xy: 3.0,
            v_max_up: 1.5,
            v_max_down: 1.0,
            a_max: 3.0,
            yaw_rate_max: 0.5,
            yaw_acc_max: 1.0,
        }
    }
}

/// The shaped reference: a set-point (position, velocity, acceleration of three
/// axes, yaw with its rate and acceleration; no attitude override) that the
/// filter moves towards its targets within `limits`.
#[derive(Clone, Debug)]
pub struct Prefilter {
    pub sp: Setpoint,
    pub limits: Limits,
}

impl Prefilter {
    pub fn new(pos: [f64; 3], yaw: f64) -> Self {
        Prefilter {
            sp: Setpoint::hover(pos, yaw),
            limits: Limits::default(),
        }
    }

    /// Restart at rest at `pos` (arming, mode changes that snap the reference).
    pub fn reset(&mut self, pos: [f64; 3], yaw: f64) {
        self.sp = Setpoint::hover(pos, yaw);
    }

    /// Advance by `dt` towards the targets; yaw slews at most `yaw_rate_max`.
    pub fn step(&mut self, target: &[AxisTarget; 3], yaw_target: f64, dt: f64) {
        self.step_yaw_rate(target, yaw_target, 0.0, dt)
    }

    /// [`Prefilter::step`] with a yaw-rate feed-forward (a yaw that turns
    /// steadily, e.g. facing the centre of an orbit, is followed without lag).
    ///
    /// The horizontal speed and acceleration limits bound the norm of the
    /// horizontal vector (PX4's MPC_XY_VEL_MAX is a speed, not a per-axis limit);
    /// the vertical ones bound the climb and sink rates.
    pub fn step_yaw_rate(
        &mut self,
        target: &[AxisTarget; 3],
        yaw_target: f64,
        yaw_rate_ff: f64,
        dt: f64,
    ) {
        let l = self.limits;
        // the velocity each axis' second-order law wants, and its feed-forward acceleration
        let mut v_des = [0.0; 3];
        let mut a_ff = [0.0; 3];
        for (i, target) in target.iter().enumerate() {
            // a = wn^2 e + 2 wn (vel - v): critically damped while unclamped
            (v_des[i], a_ff[i]) = match *target {
                AxisTarget::Position { pos, vel } => {
                    (vel + l.wn / 2.0 * (pos - self.sp.pos[i]), 0.0)
                }
                AxisTarget::Velocity(v) => (v, 0.0),
                AxisTarget::Track { pos, vel, acc } => {
                    (vel + l.wn / 2.0 * (pos - self.sp.pos[i]), acc)
                }
            };
        }
        let scale_xy = |v: [f64; 2], max: f64| {
            let n = v[0].hypot(v[1]);
            if n > max {
                [v[0] * max / n, v[1] * max / n]
            } else {
                v
            }
        };
        let [vx, vy] = scale_xy([v_des[0], v_des[1]], l.v_max_xy);
        v_des = [vx, vy, v_des[2].clamp(-l.v_max_down, l.v_max_up)];
        let a_cmd: [f64; 3] =
            std::array::from_fn(|i| a_ff[i] + 2.0 * l.wn * (v_des[i] - self.sp.vel[i]));
        let [ax, ay] = scale_xy([a_cmd[0], a_cmd[1]], l.a_max);
        let a = [ax, ay, a_cmd[2].clamp(-l.a_max, l.a_max)];
        self.sp.acc = a;
        for ((p, v), a) in self.sp.pos.iter_mut().zip(self.sp.vel.iter_mut()).zip(a) {
            *p += *v * dt + 0.5 * a * dt * dt;
            *v += a * dt;
        }
        // yaw: the same critically damped law on the wrapped error, rate and
        // acceleration limited
        let err = wrap_angle(yaw_target - self.sp.yaw);
        let r_des = (yaw_rate_ff + l.wn / 2.0 * err).clamp(-l.yaw_rate_max, l.yaw_rate_max);
        let a = (2.0 * l.wn * (r_des - self.sp.yaw_rate)).clamp(-l.yaw_acc_max, l.yaw_acc_max);
        self.sp.yaw_acc = a;
        self.sp.yaw = wrap_angle(self.sp.yaw + self.sp.yaw_rate * dt + 0.5 * a * dt * dt);
        self.sp.yaw_rate += a * dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_smoothly_to_a_step() {
        let mut f = Prefilter::new([0.0; 3], 0.0);
        let t = [AxisTarget::Position { pos: 5.0, vel: 0.0 }; 3];
        let dt = 0.002;
        let mut last_v = [0.0; 3];
        for _ in 0..(15.0 / dt) as usize {
            f.step(&t, 0.0, dt);
            for (i, last) in last_v.iter_mut().enumerate() {
                // velocity is continuous: bounded change per step
                assert!((f.sp.vel[i] - *last).abs() <= f.limits.a_max * dt + 1e-12);
                *last = f.sp.vel[i];
            }
            assert!(f.sp.vel[0].hypot(f.sp.vel[1]) <= 3.0 + 1e-9 && f.sp.vel[2] <= 1.5 + 1e-9);
        }
        for i in 0..3 {
            assert!(
                (f.sp.pos[i] - 5.0).abs() < 1e-3,
                "axis {i}: {}",
                f.sp.pos[i]
            );
            assert!(f.sp.vel[i].abs() < 1e-3);
        }
    }

    #[test]
    fn tracks_a_velocity() {
        let mut f = Prefilter::new([0.0; 3], 0.0);
        let t = [
            AxisTarget::Velocity(1.0),
            AxisTarget::Velocity(0.0),
            AxisTarget::Velocity(0.0),
        ];
        for _ in 0..5000 {
            f.step(&t, 0.0, 0.002);
        }
        assert!((f.sp.vel[0] - 1.0).abs() < 1e-6);
        assert!(f.sp.pos[0] > 8.0);
    }
}
