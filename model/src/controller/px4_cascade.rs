//! PX4's multicopter cascade (a practical baseline; docs/model.md#practical-baselines).
//!
//! The structure of PX4's `mc_pos_control` → `mc_att_control` → `mc_rate_control`:
//!   v_sp   = v_ff + P_pos (p_d − p)                                  position P
//!   a_sp   = a_ff + P_vel (v_sp − v) + I_vel ∫(v_sp − v) − D_vel v̇   velocity PID
//!   F      = m (a_sp + g e3), tilt-limited keeping F_z, then eq. 4 of seed 000
//!   ω_sp   = P_att (η_d − η) + η̇_d                                   attitude P
//!   u      = P_rate (ω_sp − ω) + I_rate ∫(ω_sp − ω) − D_rate ω̇       rate PID [normalised]
//!   τ      = u · τ_max                                               airframe scaling
//! with PX4's default gains. PX4's rate loop outputs a torque normalised to the
//! airframe's authority; here 1 is the largest torque the mixer gives at hover thrust
//! (τ_max = l m g/2 in roll and pitch, k_d m g/k_p in yaw), which is this airframe's
//! scaling of PX4's defaults. The D terms act on the measured derivatives, low-pass
//! filtered as PX4 does (MPC_VELD_LP = 5 Hz, IMU_DGYRO_CUTOFF = 30 Hz).

use super::prelude::*;

use super::parts::robust_adaptive::tilt_limited_vector;
use crate::virtual_control::attitude_from_virtual;

pub const NAME: &str = "px4-cascade";
pub const SUMMARY: &str = "PX4's cascade: position P, velocity PID, attitude P, rate PID (PX4 default gains, scaled to this airframe)";
pub const SOURCE: &str = "PX4 mc_pos_control / mc_att_control / mc_rate_control defaults (docs/model.md#practical-baselines)";
/// This controller's `[controller.<name>]` table.
pub type Gains = Px4CascadeGains;

param_table! {
    /// PX4's default parameters (names in the descriptions); one pass, no tuning.
    pub struct Px4CascadeGains {
        xy_p: "1/s" = 0.95, [0.0, 1e3], tunable, "MPC_XY_P: horizontal position P";
        z_p: "1/s" = 1.0, [0.0, 1e3], tunable, "MPC_Z_P: vertical position P";
        xy_vel_p: "1/s" = 1.8, [0.0, 1e3], tunable, "MPC_XY_VEL_P_ACC: horizontal velocity P";
        xy_vel_i: "1/s2" = 0.4, [0.0, 1e3], tunable, "MPC_XY_VEL_I_ACC: horizontal velocity I";
        xy_vel_d: "1" = 0.2, [0.0, 1e3], tunable, "MPC_XY_VEL_D_ACC: horizontal velocity D (on the measured acceleration)";
        z_vel_p: "1/s" = 4.0, [0.0, 1e3], tunable, "MPC_Z_VEL_P_ACC: vertical velocity P";
        z_vel_i: "1/s2" = 2.0, [0.0, 1e3], tunable, "MPC_Z_VEL_I_ACC: vertical velocity I";
        z_vel_d: "1" = 0.0, [0.0, 1e3], tunable, "MPC_Z_VEL_D_ACC: vertical velocity D";
        xy_vel_max: "m/s" = 12.0, [0.0, 1e3], tunable, "MPC_XY_VEL_MAX: horizontal velocity set-point limit";
        z_vel_max_up: "m/s" = 3.0, [0.0, 1e3], tunable, "MPC_Z_VEL_MAX_UP: climb rate limit";
        z_vel_max_dn: "m/s" = 1.5, [0.0, 1e3], tunable, "MPC_Z_VEL_MAX_DN: descent rate limit";
        vel_d_cutoff: "1/s" = 5.0, [0.01, 1e3], fixed, "MPC_VELD_LP: low-pass cut-off of the velocity derivative [Hz]";
        roll_p: "1/s" = 6.5, [0.0, 1e3], tunable, "MC_ROLL_P (and MC_PITCH_P): attitude P";
        yaw_p: "1/s" = 2.8, [0.0, 1e3], tunable, "MC_YAW_P: yaw P";
        rate_max: "rad/s" = 3.84, [0.0, 1e3], tunable, "MC_ROLLRATE_MAX = MC_PITCHRATE_MAX = 220 deg/s";
        yaw_rate_max: "rad/s" = 3.49, [0.0, 1e3], tunable, "MC_YAWRATE_MAX = 200 deg/s";
        rollrate_p: "s/rad" = 0.15, [0.0, 1e3], tunable, "MC_ROLLRATE_P (and PITCHRATE): rate P, normalised torque per rad/s";
        rollrate_i: "1/rad" = 0.2, [0.0, 1e3], tunable, "MC_ROLLRATE_I (and PITCHRATE): rate I";
        rollrate_d: "s2/rad" = 0.003, [0.0, 1e3], tunable, "MC_ROLLRATE_D (and PITCHRATE): rate D (on the measured angular acceleration)";
        yawrate_p: "s/rad" = 0.2, [0.0, 1e3], tunable, "MC_YAWRATE_P: yaw rate P";
        yawrate_i: "1/rad" = 0.1, [0.0, 1e3], tunable, "MC_YAWRATE_I: yaw rate I";
        yawrate_d: "s2/rad" = 0.0, [0.0, 1e3], tunable, "MC_YAWRATE_D: yaw rate D";
        rate_int_lim: "1" = 0.3, [0.0, 1e3], tunable, "MC_RR_INT_LIM = MC_PR_INT_LIM = MC_YR_INT_LIM: rate integrator limit (normalised torque)";
        d_cutoff: "1/s" = 30.0, [0.01, 1e4], fixed, "IMU_DGYRO_CUTOFF: low-pass cut-off of the angular-acceleration estimate [Hz]";
    }
}

/// Largest torques [N m] the nominal mixer gives at hover thrust: PX4's normalised
/// torque 1 on this airframe (roll/pitch: one rotor at 0 and its opposite at 2ω_h²,
/// l k_p 2ω_h² = l m g/2; yaw: one pair at 2ω_h², k_d 4ω_h² = k_d m g/k_p).
pub fn torque_authority(p: &QuadParams) -> [f64; 3] {
    let w = p.mass * p.g;
    [p.arm_length * w / 2.0, p.arm_length * w / 2.0, p.kd * w / p.kp]
}

const SIGNALS: &[VarSpec] = &signal_table![
    vel_sp_x: "m/s", "Velocity set-point x (position P)";
    vel_sp_y: "m/s", "Velocity set-point y";
    vel_sp_z: "m/s", "Velocity set-point z";
    vel_int_x: "m/s2", "Velocity integrator x (I term)";
    vel_int_y: "m/s2", "Velocity integrator y";
    vel_int_z: "m/s2", "Velocity integrator z";
    rate_sp_roll: "rad/s", "Rate set-point roll (attitude P)";
    rate_sp_pitch: "rad/s", "Rate set-point pitch";
    rate_sp_yaw: "rad/s", "Rate set-point yaw";
    rate_int_roll: "1", "Rate integrator roll (normalised torque)";
    rate_int_pitch: "1", "Rate integrator pitch";
    rate_int_yaw: "1", "Rate integrator yaw";
];

/// Derivative of a measured signal through a first-order low-pass (PX4's D terms).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct FilteredDerivative {
    last: Option<f64>,
    value: f64,
}

impl FilteredDerivative {
    fn update(&mut self, x: f64, dt: f64, cutoff_hz: f64) -> f64 {
        if let Some(prev) = self.last {
            let raw = (x - prev) / dt;
            let a = 1.0 - (-2.0 * std::f64::consts::PI * cutoff_hz * dt).exp();
            self.value += a * (raw - self.value);
        }
        self.last = Some(x);
        self.value
    }
}

/// What the PX4 cascade integrates and filters between steps.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Px4State {
    vel_int: [f64; 3],
    rate_int: [f64; 3],
    vel_dot: [FilteredDerivative; 3],
    rate_dot: [FilteredDerivative; 3],
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    let state = Px4State::default();
    Box::new(Cascade::new((NAME, SIGNALS), cfg.px4_cascade.clone(), state, cfg, ctx))
}

impl CascadeLaw for Px4CascadeGains {
    type State = Px4State;

    fn reset(&self, state: &mut Px4State) {
        *state = Px4State::default();
    }

    fn step(&self, st: &mut Px4State, c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let (g, p) = (self, &c.nominal);
        let tilt = c.common.tilt_max;
        // position P → velocity set-point (with the reference velocity fed forward)
        let mut v_sp = [0.0; 3];
        for i in 0..3 {
            let kp = if i == 2 { g.z_p } else { g.xy_p };
            v_sp[i] = sp.vel[i] + kp * (sp.pos[i] - x[i]);
        }
        let h = v_sp[0].hypot(v_sp[1]);
        if h > g.xy_vel_max {
            v_sp[0] *= g.xy_vel_max / h;
            v_sp[1] *= g.xy_vel_max / h;
        }
        v_sp[2] = v_sp[2].clamp(-g.z_vel_max_dn, g.z_vel_max_up);
        // velocity PID → acceleration set-point (reference acceleration fed forward)
        let mut a_sp = [0.0; 3];
        let mut e_v = [0.0; 3];
        for i in 0..3 {
            let (kp, _, kd) = if i == 2 {
                (g.z_vel_p, g.z_vel_i, g.z_vel_d)
            } else {
                (g.xy_vel_p, g.xy_vel_i, g.xy_vel_d)
            };
            e_v[i] = v_sp[i] - x[6 + i];
            let v_dot = st.vel_dot[i].update(x[6 + i], dt, g.vel_d_cutoff);
            a_sp[i] = sp.acc[i] + kp * e_v[i] + st.vel_int[i] - kd * v_dot;
        }
        // thrust vector, tilt-limited keeping the vertical part (PX4's limitTilt)
        let f = [
            p.mass * a_sp[0],
            p.mass * a_sp[1],
            p.mass * (a_sp[2] + p.g),
        ];
        let (f, tilt_limited) = tilt_limited_vector(f, tilt);
        // integrate (anti-windup: horizontal I frozen while the tilt limit acts,
        // each integrator bounded by g as PX4 bounds the vertical one)
        for (i, (int, e)) in st.vel_int.iter_mut().zip(e_v).enumerate() {
            let ki = if i == 2 { g.z_vel_i } else { g.xy_vel_i };
            if i == 2 || !tilt_limited {
                *int = (*int + ki * e * dt).clamp(-p.g, p.g);
            }
        }
        let cmd = attitude_from_virtual(f, sp.yaw, tilt);
        let (eta, thrust) = c.attitude.targets_and_thrust(input, &cmd, f[2], tilt);
        // attitude P → rate set-point (reference rates fed forward), then rate PID
        let tau_max = torque_authority(p);
        let mut tau = [0.0; 3];
        let mut w_sp = [0.0; 3];
        for i in 0..3 {
            let (e, _) = axis_errors(eta[i], x, i);
            let yd1 = eta[i].1;
            let (kp_att, w_max, kp, ki, kd) = if i == 2 {
                (g.yaw_p, g.yaw_rate_max, g.yawrate_p, g.yawrate_i, g.yawrate_d)
            } else {
                (g.roll_p, g.rate_max, g.rollrate_p, g.rollrate_i, g.rollrate_d)
            };
            w_sp[i] = (kp_att * e + yd1).clamp(-w_max, w_max);
            let e_w = w_sp[i] - x[9 + i];
            let w_dot = st.rate_dot[i].update(x[9 + i], dt, g.d_cutoff);
            let u = kp * e_w + st.rate_int[i] - kd * w_dot;
            st.rate_int[i] =
                (st.rate_int[i] + ki * e_w * dt).clamp(-g.rate_int_lim, g.rate_int_lim);
            tau[i] = u * tau_max[i];
        }
        c.signals.copy_from_slice(&[
            v_sp[0],
            v_sp[1],
            v_sp[2],
            st.vel_int[0],
            st.vel_int[1],
            st.vel_int[2],
            w_sp[0],
            w_sp[1],
            w_sp[2],
            st.rate_int[0],
            st.rate_int[1],
            st.rate_int[2],
        ]);
        [thrust, tau[0], tau[1], tau[2]]
    }
}
