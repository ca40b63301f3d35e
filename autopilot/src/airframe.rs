//! The airframe map: from an autopilot's motor outputs to the plant's rotor speeds.
//!
//! PX4 and ArduPilot fly a quadrotor **X** with the same motor order (PX4
//! `quad_x`, ArduPilot `QUAD/X`): motor 1 front-right, 2 rear-left (both turning
//! counter-clockwise seen from above), 3 front-left, 4 rear-right (clockwise).
//! The plant of seed 000 eq. 1–2 is a **plus** frame. The map turns the X rotors'
//! speeds into the wrench an X frame with the rotor positions of
//! [`AirframeMap`] produces (thrust `kp ω²` per rotor, reaction torque `kd ω²`),
//! rewrites it in the plant's body frame ([`frames::frd_to_flu`]) and realises it
//! on the plus frame with the plant's inverse mixer (docs/model.md#mixer). The
//! rigid-body response is the X frame's wherever the plus frame can give that
//! wrench within its rotor limits; the rotor gyroscopic term (tiny) and the
//! motor lag act on the plus rotors. The Iris plant's plus arm (0.42 m) gives
//! it the X frame's full roll and pitch torque, so a full roll or pitch command
//! is realised exactly; only commands near the corners of the X's range (one
//! rotor at the limit, the others stopped) are scaled down by the mixer.
//!
//! Motor outputs: PX4's HIL_ACTUATOR_CONTROLS `u` in 0..1 gives
//! `ω = omega_idle + omega_scale·u` when armed and 0 when disarmed (Gazebo
//! Classic's iris: `zero_position_armed` 100, `input_scaling` 1000); ArduPilot's
//! PWM gives `u = (pwm − 1000)/1000` and `ω = (omega_idle + omega_scale)·u`
//! (ArduPilot applies its own spin-when-armed).

use rotorsim_bridge::frames;
use rotorsim_model::param_table;
use rotorsim_model::quadrotor::{inverse_mixer, QuadParams};

param_table! {
    /// Geometry and output scaling of the X airframe the autopilot flies
    /// (defaults: the Iris of PX4-SITL_gazebo-classic `models/iris`).
    pub struct AirframeMap {
        front_x: "m" = 0.13, [0.0, 10.0], fixed, "Forward offset of the front rotors (Iris rotor_0/rotor_2 at x = 0.13 m)";
        front_y: "m" = 0.22, [0.0, 10.0], fixed, "Sideways offset of the front rotors (Iris: 0.22 m)";
        rear_x: "m" = 0.13, [0.0, 10.0], fixed, "Rearward offset of the rear rotors (Iris: 0.13 m)";
        rear_y: "m" = 0.20, [0.0, 10.0], fixed, "Sideways offset of the rear rotors (Iris: 0.20 m)";
        omega_idle: "rad/s" = 100.0, [0.0, 1e5], fixed, "Rotor speed at output 0 when armed (Gazebo Classic iris zero_position_armed)";
        omega_scale: "rad/s" = 1000.0, [1.0, 1e5], fixed, "Rotor speed per unit output (Gazebo Classic iris input_scaling)";
    }
}

/// Turning direction of motors 1..4: +1 counter-clockwise seen from above, whose
/// reaction torque on the body is clockwise, i.e. positive yaw in FRD.
pub const SPIN: [f64; 4] = [1.0, 1.0, -1.0, -1.0];

impl AirframeMap {
    /// The map for airframe `name` (`quadrotor::AIRFRAMES`) with plant `p`: the
    /// Iris's for `iris`. Any other plant gets an X of its own arm length (each
    /// rotor at l/√2 forward or back and sideways) whose outputs span its rotor
    /// speeds as the Iris's span its own: idle at 1/11 of `omega_max` (100 of
    /// 1100 rad/s) and the full output at `omega_max`. The Iris map on the
    /// seed-000 plant (400 rad/s) hovered at 18 % of the PWM range and saturated
    /// from 36 %, and its armed idle gave a quarter of the hover thrust.
    pub fn for_plant(name: &str, p: &QuadParams) -> AirframeMap {
        if name == "iris" {
            return AirframeMap::default();
        }
        let d = p.arm_length / std::f64::consts::SQRT_2;
        let idle = p.omega_max / 11.0;
        AirframeMap {
            front_x: d,
            front_y: d,
            rear_x: d,
            rear_y: d,
            omega_idle: idle,
            omega_scale: p.omega_max - idle,
        }
    }

    /// Rotor positions (x forward, y right) in body FRD [m], motors 1..4.
    pub fn positions(&self) -> [[f64; 2]; 4] {
        [
            [self.front_x, self.front_y],
            [-self.rear_x, -self.rear_y],
            [self.front_x, -self.front_y],
            [-self.rear_x, self.rear_y],
        ]
    }

    /// Total thrust [N] and body FRD torque [N m] of the X rotors at `omega`.
    pub fn wrench_frd(&self, p: &QuadParams, omega: &[f64; 4]) -> (f64, [f64; 3]) {
        let pos = self.positions();
        let mut t = 0.0;
        let mut tau = [0.0; 3];
        for i in 0..4 {
            let w2 = omega[i] * omega[i];
            let f = p.kp * w2;
            t += f;
            // r × (0, 0, −f) in FRD
            tau[0] -= pos[i][1] * f;
            tau[1] += pos[i][0] * f;
            tau[2] += SPIN[i] * p.kd * w2;
        }
        (t, tau)
    }

    /// The plant (plus-frame) rotor speeds that produce the X rotors' wrench.
    pub fn plant_rotor_speeds(&self, p: &QuadParams, omega_x: &[f64; 4]) -> [f64; 4] {
        let (t, tau) = self.wrench_frd(p, omega_x);
        let [u2, u3, u4] = frames::frd_to_flu(tau);
        inverse_mixer(p, &[t, u2, u3, u4]).omega
    }

    /// PX4's motor outputs `u` (0..1) → X rotor speeds [rad/s].
    pub fn px4_rotor_speeds(&self, u: &[f64; 4], armed: bool) -> [f64; 4] {
        if !armed {
            return [0.0; 4];
        }
        u.map(|u| self.omega_idle + self.omega_scale * u.clamp(0.0, 1.0))
    }

    /// ArduPilot's PWM [µs] → X rotor speeds [rad/s].
    pub fn ardupilot_rotor_speeds(&self, pwm: &[u16; 4]) -> [f64; 4] {
        pwm.map(|p| {
            let u = ((p as f64 - 1000.0) / 1000.0).clamp(0.0, 1.0);
            (self.omega_idle + self.omega_scale) * u
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_rotors_give_pure_thrust_and_the_plus_frame_carries_it() {
        let p = QuadParams::iris();
        let m = AirframeMap::default();
        let w = p.hover_omega();
        let (t, tau) = m.wrench_frd(&p, &[w; 4]);
        assert!((t - p.mass * p.g).abs() < 1e-9, "{t}");
        assert!(tau.iter().all(|x| x.abs() < 1e-12), "{tau:?}");
        let plant = m.plant_rotor_speeds(&p, &[w; 4]);
        assert!(plant.iter().all(|x| (x - w).abs() < 1e-6), "{plant:?}");
        // hover at 0..1 output of PX4's map: about 0.69
        let u = (w - m.omega_idle) / m.omega_scale;
        assert!((0.6..0.75).contains(&u), "{u}");
    }

    #[test]
    fn differential_outputs_give_the_torque_signs_of_an_x_frame() {
        let p = QuadParams::iris();
        let m = AirframeMap::default();
        let w = p.hover_omega();
        // left motors (2 rear-left, 3 front-left) faster: roll right (positive FRD roll)
        let (_, tau) = m.wrench_frd(&p, &[w, w + 10.0, w + 10.0, w]);
        assert!(tau[0] > 0.0);
        // front motors (1, 3) faster: nose up (positive FRD pitch)
        let (_, tau) = m.wrench_frd(&p, &[w + 10.0, w, w + 10.0, w]);
        assert!(tau[1] > 0.0 && tau[0].abs() < 1e-3);
        // counter-clockwise motors (1, 2) faster: yaw right (positive FRD yaw)
        let (_, tau) = m.wrench_frd(&p, &[w + 10.0, w + 10.0, w, w]);
        assert!(tau[2] > 0.0);
        // the plus-frame speeds reproduce the wrench exactly (no saturation here)
        let wx = [w + 20.0, w - 5.0, w + 3.0, w - 11.0];
        let plant = m.plant_rotor_speeds(&p, &wx);
        let (t, tau) = m.wrench_frd(&p, &wx);
        let want = [t, tau[0], -tau[1], -tau[2]];
        let got = rotorsim_model::quadrotor::mixer(&p, &plant.map(|x| x * x));
        for i in 0..4 {
            assert!((got[i] - want[i]).abs() < 1e-9, "{got:?} {want:?}");
        }
    }

    /// The Iris's plus arm realises the X frame's full roll and full pitch
    /// torque, and nearly every command of its flight range, exactly (the
    /// torque scale stays 1); at the 0.22 m it had, a full roll command was
    /// scaled to 0.52.
    #[test]
    fn the_iris_plus_frame_realises_full_roll_and_pitch_commands() {
        let p = QuadParams::iris();
        let m = AirframeMap::default();
        let w = |u: [f64; 4]| m.px4_rotor_speeds(&u, true);
        let scale = |u: [f64; 4]| {
            let (t, tau) = m.wrench_frd(&p, &w(u));
            let [u2, u3, u4] = frames::frd_to_flu(tau);
            inverse_mixer(&p, &[t, u2, u3, u4]).torque_scale
        };
        for u in [
            [0.0, 1.0, 1.0, 0.0],
            [1.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0, 0.0],
        ] {
            assert_eq!(scale(u), 1.0, "{u:?}");
        }
        // the commands with every output in {0.3, 0.4, ..., 0.8} (hover is at
        // 0.69): the share realised exactly, and the smallest torque scale
        let grid = |p: &QuadParams| {
            let mut exact = 0;
            let mut least: f64 = 1.0;
            for k in 0..6u32.pow(4) {
                let u: [f64; 4] =
                    std::array::from_fn(|i| 0.3 + 0.1 * ((k / 6u32.pow(i as u32)) % 6) as f64);
                let (t, tau) = m.wrench_frd(p, &w(u));
                let [u2, u3, u4] = frames::frd_to_flu(tau);
                let s = inverse_mixer(p, &[t, u2, u3, u4]).torque_scale;
                exact += (s == 1.0) as u32;
                least = least.min(s);
            }
            (exact as f64 / 6f64.powi(4), least)
        };
        let (exact, least) = grid(&p);
        // 1295 of the 1296 exactly; [0.3, 0.3, 0.8, 0.3] at 0.97
        assert!(exact > 0.999 && least > 0.96, "{exact} {least}");
        let mut narrow = p.clone();
        narrow.arm_length = 0.22;
        let (t, tau) = m.wrench_frd(&narrow, &w([0.0, 1.0, 1.0, 0.0]));
        let [u2, u3, u4] = frames::frd_to_flu(tau);
        let s = inverse_mixer(&narrow, &[t, u2, u3, u4]).torque_scale;
        assert!((s - 0.52).abs() < 0.01, "{s}");
        let (exact_narrow, least_narrow) = grid(&narrow);
        // at 0.22 m: 92.7 % exactly, the least at 0.66
        assert!(
            exact_narrow < 0.93 && least_narrow < 0.67,
            "{exact_narrow} {least_narrow}"
        );
    }

    /// The seed-000 map: full output at the plant's rotor speed limit, hover
    /// near the middle of the range (PX4 u, ArduPilot PWM), the X's arm the plant's.
    #[test]
    fn a_plant_other_than_the_iris_gets_its_own_output_range() {
        let p = QuadParams::default();
        let m = AirframeMap::for_plant("seed000", &p);
        assert_eq!(m.px4_rotor_speeds(&[1.0; 4], true), [p.omega_max; 4]);
        assert_eq!(m.ardupilot_rotor_speeds(&[2000; 4]), [p.omega_max; 4]);
        let u_hover = (p.hover_omega() - m.omega_idle) / m.omega_scale;
        assert!((0.3..0.7).contains(&u_hover), "hover at u = {u_hover}");
        let r = m.positions()[0];
        assert!((r[0].hypot(r[1]) - p.arm_length).abs() < 1e-12);
        assert_eq!(
            AirframeMap::for_plant("iris", &QuadParams::iris()),
            AirframeMap::default()
        );
    }

    #[test]
    fn output_scaling() {
        let m = AirframeMap::default();
        assert_eq!(
            m.px4_rotor_speeds(&[0.0, 1.0, 0.5, 2.0], true),
            [100.0, 1100.0, 600.0, 1100.0]
        );
        assert_eq!(m.px4_rotor_speeds(&[1.0; 4], false), [0.0; 4]);
        assert_eq!(
            m.ardupilot_rotor_speeds(&[1000, 2000, 1500, 900]),
            [0.0, 1100.0, 550.0, 0.0]
        );
    }
}
