//! Can any controller fly a sample? The lean and thrust a perfect tracker would
//! need, from the known parts of the sample alone.
//!
//! Following the reference exactly under the deterministic disturbances (the
//! seed-000 and constant-wind accelerations; the Dryden gusts and the drag are
//! left out, so this is a lower bound) needs the specific force
//! f = a_ref − d + g e_z. Eq. 4 (seed 000) turns it into φ_d, θ_d at the reference
//! yaw, and every controller of the registry clamps those to `tilt_max`. A sample
//! whose f needs |φ_d| or |θ_d| above `tilt_max`, a downward force, or more thrust
//! than the rotors give, at any time of the flight, cannot be tracked by any
//! controller; a campaign reports it apart from the success rate.

use crate::scenario::Scenario;

/// Time step of the check [s].
const CHECK_DT: f64 = 0.01;

/// The largest lean max(|φ_d|, |θ_d|) [rad] that tracking `s` exactly needs over its
/// flight: π/2 where it would need a downward force or more than the rotors' thrust.
pub fn required_tilt(s: &Scenario) -> f64 {
    let p = &s.plant;
    let reference = s.reference.from_initial_pose(s.sim.initial_pose());
    let thrust_max = 4.0 * p.kp * p.omega_max * p.omega_max;
    let n = (s.sim.duration / CHECK_DT).ceil() as u64;
    let mut worst: f64 = 0.0;
    for k in 0..=n {
        let t = (k as f64 * CHECK_DT).min(s.sim.duration);
        let sp = reference.sample(t);
        let d = s.disturbance.at(t);
        let f = [sp.acc[0] - d[0], sp.acc[1] - d[1], sp.acc[2] - d[2] + p.g];
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if f[2] <= 0.0 || p.mass * norm > thrust_max {
            return std::f64::consts::FRAC_PI_2;
        }
        let (spsi, cpsi) = sp.yaw.sin_cos();
        let phi = ((f[0] * spsi - f[1] * cpsi) / norm).clamp(-1.0, 1.0).asin();
        let theta = (f[0] * cpsi + f[1] * spsi).atan2(f[2]);
        worst = worst.max(phi.abs()).max(theta.abs());
    }
    worst
}
