//! Quadrotor plant of seed 000 (docs/model.md#quadrotor-plant): 12 rigid-body states, rotor gyroscopic
//! term, linear drag, rotor-speed inputs, optional actuator dynamics and a ground.

use crate::dual::{Dual, Scalar};
use crate::param_table;
use crate::params::{Num, ParamTable, VarSpec};

param_table! {
    /// Physical parameters (seed 000 Table 1 defaults; docs/model.md#quadrotor-plant).
    pub struct QuadParams {
        mass: "kg" = 0.486, [1e-3, 1e3], tunable, "Vehicle mass m (seed 000 Table 1)";
        arm_length: "m" = 0.25, [1e-3, 10.0], tunable, "Rotor arm length l (seed 000 Table 1)";
        kp: "N.s2" = 2.98e-5, [1e-9, 1.0], tunable, "Thrust factor: rotor thrust = kp w^2 (seed 000 Table 1)";
        kd: "N.m.s2" = 3.23e-7, [1e-12, 1.0], tunable, "Drag-torque factor: rotor torque = kd w^2 (seed 000 Table 1)";
        jr: "kg.m2" = 2.83e-5, [0.0, 1.0], tunable, "Rotor inertia Jr (seed 000 Table 1)";
        ixx: "kg.m2" = 3.82e-3, [1e-7, 1e3], tunable, "Roll inertia Ix (seed 000 Table 1)";
        iyy: "kg.m2" = 3.82e-3, [1e-7, 1e3], tunable, "Pitch inertia Iy (seed 000 Table 1)";
        izz: "kg.m2" = 7.65e-3, [1e-7, 1e3], tunable, "Yaw inertia Iz (seed 000 Table 1)";
        g: "m/s2" = 9.81, [0.1, 100.0], tunable, "Gravitational acceleration (at least 0.1: the controllers are designed about the hover, where tilting redirects the hover thrust m g; at g = 0 it is zero and the hover linearisation cannot be steered)";
        kftx: "N.s/m" = 5.56e-4, [0.0, 100.0], tunable, "Translational drag coefficient along x (seed 000 Table 1)";
        kfty: "N.s/m" = 5.56e-4, [0.0, 100.0], tunable, "Translational drag coefficient along y (seed 000 Table 1)";
        kftz: "N.s/m" = 6.35e-4, [0.0, 100.0], tunable, "Translational drag coefficient along z (seed 000 Table 1)";
        kfrx: "N.m.s/rad" = 5.56e-4, [0.0, 100.0], tunable, "Rotational drag coefficient about x (seed 000 Table 1)";
        kfry: "N.m.s/rad" = 5.56e-4, [0.0, 100.0], tunable, "Rotational drag coefficient about y (seed 000 Table 1)";
        kfrz: "N.m.s/rad" = 6.35e-4, [0.0, 100.0], tunable, "Rotational drag coefficient about z (seed 000 Table 1)";
        omega_max: "rad/s" = 400.0, [1.0, 1e5], tunable, "Rotor speed limit (not in seed 000: 2x hover speed, docs/model.md#quadrotor-plant)";
        motor_tau: "s" = 0.0, [0.0, 10.0], fixed, "First-order motor lag time constant on rotor speed; 0 = off";
        thrust_lag_omega: "rad/s" = 0.0, [0.0, 1e4], fixed, "Qball-X4 thrust lag bandwidth w_a of F = K u w_a/(s + w_a) (seed 002); 0 = off";
        crash_speed: "m/s" = 3.0, [0.0, 1e3], tunable, "Vertical speed at ground contact above which the vehicle is crashed";
    }
    relations rigid_body;
}

/// `x` to four significant digits, for a message.
fn four_digits(x: f64) -> Num {
    let scale = 10f64.powi(3 - x.abs().log10().floor() as i32);
    Num((x * scale).round() / scale)
}

/// How far past the sum of the other two a principal moment of inertia may be
/// (a fraction of that sum) before [`rigid_body`] refuses it.
pub const INERTIA_SLACK: f64 = 0.1;

/// The principal moments of a rigid body: each is at most the sum of the other
/// two (I_z = ∫(x² + y²) dm ≤ ∫(y² + z²) dm + ∫(x² + z²) dm = I_x + I_y, equal
/// for a flat body). A measured table can be a little past it (seed 000's
/// Table 1 has I_z 0.13 % above I_x + I_y), so up to [`INERTIA_SLACK`] is
/// taken. Far past it the couplings of seed 000 eq. 1, such as (I_z − I_x)/I_y,
/// which no body has above 1, reach thousands and a flight turns non-finite
/// within a second (I_x = 1000 kg m² with Table 1's I_y, I_z: at 0.07 s).
fn rigid_body(p: &QuadParams) -> Result<(), (&'static str, String)> {
    let moments = [
        ("ixx", p.ixx, ("iyy", p.iyy), ("izz", p.izz)),
        ("iyy", p.iyy, ("ixx", p.ixx), ("izz", p.izz)),
        ("izz", p.izz, ("ixx", p.ixx), ("iyy", p.iyy)),
    ];
    for (name, i, (a, ia), (b, ib)) in moments {
        if i > (1.0 + INERTIA_SLACK) * (ia + ib) {
            return Err((
                name,
                format!(
                    "{} kg.m2 is more than {a} + {b} = {} kg.m2: no rigid body has these \
                     principal moments (each is at most the sum of the other two; a table up \
                     to {} % past it is taken)",
                    four_digits(i),
                    four_digits(ia + ib),
                    Num(100.0 * INERTIA_SLACK)
                ),
            ));
        }
    }
    Ok(())
}

/// Names of the 12 rigid-body states, in state-vector order (z up, Euler rates).
pub const STATE_VARS: [VarSpec; 12] = crate::signal_table![
    x: "m", "Position x, earth frame";
    y: "m", "Position y, earth frame";
    z: "m", "Altitude z, earth frame, up";
    phi: "rad", "Roll angle";
    theta: "rad", "Pitch angle";
    psi: "rad", "Yaw angle";
    x_dot: "m/s", "Velocity along x";
    y_dot: "m/s", "Velocity along y";
    z_dot: "m/s", "Vertical velocity, up";
    phi_dot: "rad/s", "Roll rate (Euler)";
    theta_dot: "rad/s", "Pitch rate (Euler)";
    psi_dot: "rad/s", "Yaw rate (Euler)";
];

/// Disturbance accelerations (d_x, d_y, d_z, d_phi, d_theta, d_psi) of seed 000 eq. 1 (docs/model.md#disturbances).
pub const DISTURBANCE_VARS: [VarSpec; 6] = crate::signal_table![
    d_x: "m/s2", "Disturbance acceleration along x";
    d_y: "m/s2", "Disturbance acceleration along y";
    d_z: "m/s2", "Disturbance acceleration along z";
    d_phi: "rad/s2", "Disturbance angular acceleration about x";
    d_theta: "rad/s2", "Disturbance angular acceleration about y";
    d_psi: "rad/s2", "Disturbance angular acceleration about z";
];

/// Rigid-body state (12) followed by the 4 actuator states (actual rotor speed, or
/// actual rotor w^2 for the thrust lag). Integration uses this flat vector.
pub const NX: usize = 16;

/// Rigid-body state indices.
pub mod ix {
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const Z: usize = 2;
    pub const PHI: usize = 3;
    pub const THETA: usize = 4;
    pub const PSI: usize = 5;
    pub const VX: usize = 6;
    pub const VY: usize = 7;
    pub const VZ: usize = 8;
    pub const P: usize = 9;
    pub const Q: usize = 10;
    pub const R: usize = 11;
    pub const ACT: usize = 12;
}

impl QuadParams {
    /// An Iris-like airframe that PX4's and ArduPilot's default multicopter gains
    /// can fly: mass, inertia, rotor thrust and moment constants and the rotor
    /// speed limit are those of the 3DR Iris model PX4 SITL flies in Gazebo Classic
    /// (PX4-SITL_gazebo-classic `models/iris/iris.sdf`: mass 1.5 kg, inertia
    /// 0.029125 / 0.029125 / 0.055225 kg m², `motorConstant` 5.84e-6, `momentConstant`
    /// 0.06, so kd = 0.06 · 5.84e-6; `maxRotVelocity` 1100 rad/s; `timeConstantUp`
    /// 0.0125 s as the motor lag). The arm length is that of the plant's plus frame
    /// that realises the Iris's X-frame wrench (rotors at ±0.13 m forward, ±0.22 m /
    /// ±0.20 m sideways; `rotorsim-autopilot`'s airframe map): 0.22 + 0.20 m, so that
    /// the plus frame has the X frame's full roll torque (both left rotors at the
    /// limit, both right ones stopped: 0.42 kp ω_max²) within its own rotor limits.
    /// At 0.22 m it had half, and the inverse mixer scaled a full roll command of
    /// PX4's down to 0.52 of its torque. Pitch needs less (±0.13 m). The rotor
    /// inertia Jr and the drag coefficients keep the seed-000 values (the Iris model
    /// has no linear drag).
    pub fn iris() -> Self {
        QuadParams {
            mass: 1.5,
            arm_length: 0.42,
            kp: 5.84e-6,
            kd: 0.06 * 5.84e-6,
            ixx: 0.029125,
            iyy: 0.029125,
            izz: 0.055225,
            omega_max: 1100.0,
            motor_tau: 0.0125,
            ..QuadParams::default()
        }
    }

    /// Rotor speed at which the four rotors carry the weight: sqrt(m g / (4 kp)).
    pub fn hover_omega(&self) -> f64 {
        (self.mass * self.g / (4.0 * self.kp)).sqrt()
    }

    /// The four rotors at `omega_max` carry the weight (the hover trim is within
    /// the rotor limit).
    pub fn can_hover(&self) -> bool {
        self.hover_omega() <= self.omega_max
    }

    /// The drag's fastest linear decay rate [1/s] (seed 000 eq. 1: a drag
    /// coefficient over the mass or the inertia it slows), with the names of
    /// the coefficient and of what it divides.
    pub fn fastest_drag_rate(&self) -> (f64, &'static str, &'static str) {
        [
            (self.kftx / self.mass, "kftx", "mass"),
            (self.kfty / self.mass, "kfty", "mass"),
            (self.kftz / self.mass, "kftz", "mass"),
            (self.kfrx / self.ixx, "kfrx", "ixx"),
            (self.kfry / self.iyy, "kfry", "iyy"),
            (self.kfrz / self.izz, "kfrz", "izz"),
        ]
        .into_iter()
        .fold((0.0, "kftx", "mass"), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// Whether RK4 steps of `h` [s] are stable on the drag, whose decay RK4
    /// amplifies once `h` times its rate exceeds [`RK4_STABILITY`]. Past it a
    /// run is numbers, not flight: on the ground, where the contact zeroes the
    /// attitude every step, it even stays finite. The error names the
    /// coefficient and the longest stable step.
    pub fn check_rk4_step(&self, h: f64) -> Result<(), String> {
        let (rate, drag, by) = self.fastest_drag_rate();
        if h * rate <= RK4_STABILITY {
            return Ok(());
        }
        Err(format!(
            "{drag} / {by} = {} 1/s is too fast a drag for RK4 steps of {} s (unstable \
             past {RK4_STABILITY} / rate = {} s)",
            four_digits(rate),
            Num(h),
            four_digits(RK4_STABILITY / rate)
        ))
    }

    /// Scale mass, inertias and drag coefficients (parameter-change events).
    pub fn scaled(&self, mass: f64, inertia: f64, drag: f64) -> Self {
        let mut p = self.clone();
        p.mass *= mass;
        p.ixx *= inertia;
        p.iyy *= inertia;
        p.izz *= inertia;
        p.kftx *= drag;
        p.kfty *= drag;
        p.kftz *= drag;
        p.kfrx *= drag;
        p.kfry *= drag;
        p.kfrz *= drag;
        p
    }

    /// Which actuator model these parameters select (one place for the choice).
    pub fn actuator(&self) -> Actuator {
        if self.thrust_lag_omega > 0.0 {
            Actuator::ThrustLag {
                omega_a: self.thrust_lag_omega,
            }
        } else if self.motor_tau > 0.0 {
            Actuator::MotorLag {
                tau: self.motor_tau,
            }
        } else {
            Actuator::Ideal
        }
    }
}

/// Actuator dynamics between the commanded and the actual rotor speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Actuator {
    /// Rotor speed follows the command instantly (seed 000).
    Ideal,
    /// First-order lag on rotor speed: w' = (w_cmd - w)/tau.
    MotorLag { tau: f64 },
    /// Qball-X4 (seed 002): each rotor's thrust kp w^2 lags the command with
    /// bandwidth w_a, F = K u w_a/(s + w_a). The actuator state holds w^2.
    ThrustLag { omega_a: f64 },
}

/// Wrench from rotor speeds, seed 000 eq. 2. Rotors 1,3 (front/rear) and 2,4 (lateral).
#[inline]
pub fn mixer<S: Scalar>(p: &QuadParams, w2: &[S; 4]) -> [S; 4] {
    let c = S::c;
    let u1 = c(p.kp) * (w2[0] + w2[1] + w2[2] + w2[3]);
    let u2 = c(p.arm_length) * c(p.kp) * (w2[3] - w2[1]);
    let u3 = c(p.arm_length) * c(p.kp) * (w2[2] - w2[0]);
    let u4 = c(p.kd) * (w2[0] - w2[1] + w2[2] - w2[3]);
    [u1, u2, u3, u4]
}

/// Result of the inverse mixer.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MixOutput {
    /// Commanded rotor speeds [rad/s], each in [0, omega_max].
    pub omega: [f64; 4],
    /// Wrench actually produced by `omega` (U1..U4).
    pub wrench: [f64; 4],
    /// Share of the requested torques kept (1 = none scaled away).
    pub torque_scale: f64,
    /// True when the request could not be met exactly (clamping or scaling).
    pub saturated: bool,
}

impl MixOutput {
    /// Rotor speeds given directly (no mixer): each clamped to [0, omega_max],
    /// with the wrench they produce (eq. 2); `saturated` when one was clamped.
    pub fn of_rotor_speeds(p: &QuadParams, w: &[f64; 4]) -> MixOutput {
        let omega = w.map(|w| w.clamp(0.0, p.omega_max));
        let wrench = mixer(p, &omega.map(|w| w * w));
        MixOutput {
            omega,
            wrench,
            torque_scale: 1.0,
            saturated: omega != *w,
        }
    }
}

/// The exact inverse of eq. 2, unsaturated: w_i^2 = base + dt_i, with `base`
/// the thrust share U1/(4 kp) and `dt` each rotor's torque contribution.
#[inline]
pub fn wrench_to_w2<S: Scalar>(p: &QuadParams, u: &[S; 4]) -> (S, [S; 4]) {
    let c = S::c;
    let base = u[0] / (c(4.0) * c(p.kp));
    let a = u[1] / (c(2.0) * c(p.arm_length) * c(p.kp));
    let b = u[2] / (c(2.0) * c(p.arm_length) * c(p.kp));
    let d = u[3] / (c(4.0) * c(p.kd));
    (base, [-b + d, -a - d, b + d, a - d])
}

/// Torque requests [N m] larger than this are saturated in their direction
/// before the mixer's arithmetic (any real vehicle saturates far below).
const TORQUE_HUGE: f64 = 1e150;

/// Inverse of eq. 2 with thrust priority (docs/model.md#mixer, engineering choice 2): the total
/// thrust U1 is clamped to what four rotors can give, then the torque part
/// (U2, U3, U4) is scaled down until every w^2 lies in [0, omega_max^2].
#[inline]
pub fn inverse_mixer(p: &QuadParams, u: &[f64; 4]) -> MixOutput {
    let w2_max = p.omega_max * p.omega_max;
    let u1_max = 4.0 * p.kp * w2_max;
    let u1 = u[0].clamp(0.0, u1_max);
    // A torque request past TORQUE_HUGE is brought down to it in its own
    // direction first: saturated, its result depends on the direction alone,
    // and at |U| ≳ 1e305 its w^2 overflowed to ±inf and the scaling gave NaN.
    let m = u[1].abs().max(u[2].abs()).max(u[3].abs());
    let f = if m > TORQUE_HUGE {
        TORQUE_HUGE / m
    } else {
        1.0
    };
    let (base, dt) = wrench_to_w2(p, &[u1, u[1] * f, u[2] * f, u[3] * f]);
    let mut scale: f64 = 1.0;
    for d in dt {
        if d > 0.0 && base + d > w2_max {
            scale = scale.min((w2_max - base) / d);
        } else if d < 0.0 && base + d < 0.0 {
            scale = scale.min(base / -d);
        }
    }
    let scale = scale.clamp(0.0, 1.0);
    let mut omega = [0.0; 4];
    let mut w2 = [0.0; 4];
    for i in 0..4 {
        // clamp guards rounding only; scale already keeps w^2 in range
        w2[i] = (base + scale * dt[i]).clamp(0.0, w2_max);
        omega[i] = w2[i].sqrt();
    }
    let saturated = scale < 1.0 || u1 != u[0];
    MixOutput {
        omega,
        wrench: mixer(p, &w2),
        torque_scale: scale,
        saturated,
    }
}

/// State derivative of seed 000 eq. 1 (docs/model.md#quadrotor-plant) plus the actuator states.
/// `omega_cmd` is the commanded rotor speed, `d` the disturbance accelerations.
/// Generic over [`Scalar`]: `f64` for RK4, [`crate::dual::Dual`] for the exact
/// Jacobian ([`jacobian`]).
#[inline]
pub fn derivatives<S: Scalar>(
    p: &QuadParams,
    x: &[S; NX],
    omega_cmd: &[S; 4],
    d: &[S; 6],
) -> [S; NX] {
    let c = S::c;
    let act = actuator_output(p, x);
    let w2 = [
        act[0] * act[0],
        act[1] * act[1],
        act[2] * act[2],
        act[3] * act[3],
    ];
    let [u1, u2, u3, u4] = mixer(p, &w2);
    // Omega_r = w1 - w2 + w3 - w4 (seed 000 eq. 1)
    let omega_r = act[0] - act[1] + act[2] - act[3];
    let (sphi, cphi) = x[ix::PHI].sin_cos();
    let (sth, cth) = x[ix::THETA].sin_cos();
    let (spsi, cpsi) = x[ix::PSI].sin_cos();
    let (pr, qr, rr) = (x[ix::P], x[ix::Q], x[ix::R]);
    let m = c(p.mass);
    let (ixx, iyy, izz, jr) = (c(p.ixx), c(p.iyy), c(p.izz), c(p.jr));
    let mut dx = [c(0.0); NX];
    dx[ix::X] = x[ix::VX];
    dx[ix::Y] = x[ix::VY];
    dx[ix::Z] = x[ix::VZ];
    dx[ix::PHI] = pr;
    dx[ix::THETA] = qr;
    dx[ix::PSI] = rr;
    // seed 000 eq. 1, translation
    dx[ix::VX] = (cphi * sth * cpsi + sphi * spsi) * u1 / m - c(p.kftx) / m * x[ix::VX] + d[0];
    dx[ix::VY] = (cphi * sth * spsi - sphi * cpsi) * u1 / m - c(p.kfty) / m * x[ix::VY] + d[1];
    dx[ix::VZ] = cphi * cth * u1 / m - c(p.g) - c(p.kftz) / m * x[ix::VZ] + d[2];
    // seed 000 eq. 1, rotation (Euler-rate near-hover form, gyroscopic term Jr Omega_r)
    dx[ix::P] = (iyy - izz) / ixx * qr * rr - jr / ixx * omega_r * qr - c(p.kfrx) / ixx * pr
        + u2 / ixx
        + d[3];
    dx[ix::Q] = (izz - ixx) / iyy * pr * rr + jr / iyy * omega_r * pr - c(p.kfry) / iyy * qr
        + u3 / iyy
        + d[4];
    dx[ix::R] = (ixx - iyy) / izz * pr * qr - c(p.kfrz) / izz * rr + u4 / izz + d[5];
    match p.actuator() {
        Actuator::Ideal => {}
        Actuator::MotorLag { tau } => {
            for i in 0..4 {
                dx[ix::ACT + i] = (omega_cmd[i] - x[ix::ACT + i]) / c(tau);
            }
        }
        Actuator::ThrustLag { omega_a } => {
            for i in 0..4 {
                dx[ix::ACT + i] = c(omega_a) * (omega_cmd[i] * omega_cmd[i] - x[ix::ACT + i]);
            }
        }
    }
    dx
}

/// Actual rotor speeds given the actuator states. With the ideal actuator the
/// actuator states hold the command itself (set by the stepper before integrating).
#[inline]
pub fn actuator_output<S: Scalar>(p: &QuadParams, x: &[S; NX]) -> [S; 4] {
    let a = [x[ix::ACT], x[ix::ACT + 1], x[ix::ACT + 2], x[ix::ACT + 3]];
    match p.actuator() {
        Actuator::ThrustLag { .. } => a.map(|w2| w2.max0().sqrt()),
        _ => a,
    }
}

/// The 12 rigid-body state derivatives with the ideal actuator (rotor speeds =
/// the commands), as functions of the 12 states, the 4 rotor-speed commands and
/// the 6 disturbance accelerations: the right-hand side of the Model Exchange
/// FMU (docs/fmu.md, "Model Exchange and Jacobians").
#[inline]
pub fn rigid_body_rhs<S: Scalar>(p: &QuadParams, x: &[S], omega: &[S], d: &[S]) -> [S; 12] {
    if p.actuator() != Actuator::Ideal {
        // the actuator states below are the rotor speeds themselves
        let ideal = QuadParams {
            motor_tau: 0.0,
            thrust_lag_omega: 0.0,
            ..p.clone()
        };
        return rigid_body_rhs(&ideal, x, omega, d);
    }
    let mut full = [S::c(0.0); NX];
    full[..12].copy_from_slice(&x[..12]);
    full[ix::ACT..].copy_from_slice(&omega[..4]);
    let om: [S; 4] = std::array::from_fn(|i| omega[i]);
    let dd: [S; 6] = std::array::from_fn(|i| d[i]);
    let dx = derivatives(p, &full, &om, &dd);
    std::array::from_fn(|i| dx[i])
}

/// Exact Jacobian of [`rigid_body_rhs`] (forward-mode AD): 12 rows, columns
/// the 12 states, then the 4 rotor-speed commands, then the 6 disturbances.
pub fn jacobian(p: &QuadParams, x: &[f64; 12], omega: &[f64; 4], d: &[f64; 6]) -> Vec<Vec<f64>> {
    let z: Vec<f64> = x.iter().chain(omega).chain(d).copied().collect();
    crate::dual::jacobian(&z, 12, |v| {
        rigid_body_rhs(p, &v[..12], &v[12..16], &v[16..22]).to_vec()
    })
}

/// Initial actuator states for rotors spinning at `omega`.
pub fn actuator_state_for(p: &QuadParams, omega: [f64; 4]) -> [f64; 4] {
    match p.actuator() {
        Actuator::ThrustLag { .. } => omega.map(|w| w * w),
        _ => omega,
    }
}

/// Linearisation at hover (docs/model.md#quadrotor-plant): `(A, B)` of the 12
/// rigid-body states at rest with yaw `psi`, inputs the wrench deviation
/// [U1 - m g, U2, U3, U4] (rotor speeds from the exact inverse of eq. 2), from
/// the exact Jacobian of [`rigid_body_rhs`] (forward-mode AD). Row-major, A
/// 12 x 12, B 12 x 4.
pub fn hover_jacobians(p: &QuadParams, psi: f64) -> Linearization {
    let mut z = [0.0; 16];
    z[ix::PSI] = psi;
    z[12] = p.mass * p.g;
    let jac = crate::dual::jacobian(&z, 12, |v| {
        let u = [v[12], v[13], v[14], v[15]];
        let (base, dt) = wrench_to_w2(p, &u);
        let omega: Vec<_> = dt.iter().map(|&d| (base + d).sqrt()).collect();
        rigid_body_rhs(p, &v[..12], &omega, &[Dual::c(0.0); 6]).to_vec()
    });
    let a = jac.iter().map(|r| r[..12].to_vec()).collect();
    let b = jac.iter().map(|r| r[12..].to_vec()).collect();
    (a, b)
}

/// A linearisation `(A, B)`, row-major.
pub type Linearization = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The names of the actuator states of [`hover_jacobians_with_actuator`]: the
/// actual rotor speeds behind a motor lag, their squares behind the thrust lag.
pub fn actuator_state_names(p: &QuadParams) -> Option<[&'static str; 4]> {
    match p.actuator() {
        Actuator::Ideal => None,
        Actuator::MotorLag { .. } => Some(["omega1_act", "omega2_act", "omega3_act", "omega4_act"]),
        Actuator::ThrustLag { .. } => Some(["omega1_sq", "omega2_sq", "omega3_sq", "omega4_sq"]),
    }
}

/// Linearisation at hover with the actuator's lag, for a plant that has one:
/// `(A, B)` of the [`NX`] states (the 12 rigid-body states, then the actuator
/// states of [`actuator_state_names`]: ω̇ = (ω_cmd − ω)/τ, or d(ω²)/dt =
/// ω_a (ω_cmd² − ω²), docs/model.md#actuators-and-ground), inputs the commanded wrench
/// deviation [U1 − m g, U2, U3, U4] (rotor-speed commands from the exact inverse
/// of eq. 2), from the exact Jacobian of [`derivatives`]. `None` for the ideal
/// actuator, whose model is [`hover_jacobians`]. Row-major, A 16 x 16, B 16 x 4.
pub fn hover_jacobians_with_actuator(p: &QuadParams, psi: f64) -> Option<Linearization> {
    actuator_state_names(p)?;
    let mut z = [0.0; NX + 4];
    z[ix::PSI] = psi;
    z[ix::ACT..NX].copy_from_slice(&actuator_state_for(p, [p.hover_omega(); 4]));
    z[NX] = p.mass * p.g;
    let jac = crate::dual::jacobian(&z, NX, |v| {
        let x: [Dual; NX] = std::array::from_fn(|i| v[i]);
        let (base, dt) = wrench_to_w2(p, &[v[NX], v[NX + 1], v[NX + 2], v[NX + 3]]);
        let omega_cmd: [Dual; 4] = std::array::from_fn(|i| (base + dt[i]).sqrt());
        derivatives(p, &x, &omega_cmd, &[Dual::c(0.0); 6]).to_vec()
    });
    let a = jac.iter().map(|r| r[..NX].to_vec()).collect();
    let b = jac.iter().map(|r| r[NX..].to_vec()).collect();
    Some((a, b))
}

/// Ground contact outcome of [`ground_contact`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Contact {
    Airborne,
    OnGround,
    /// Touched the ground faster than `crash_speed` [m/s].
    Crashed {
        impact_speed: f64,
    },
}

/// Flat ground at z = 0: the vehicle rests on it and cannot sink through it.
/// A touchdown faster than `crash_speed` is a crash.
pub fn ground_contact(p: &QuadParams, x: &mut [f64; NX]) -> Contact {
    if x[ix::Z] > 0.0 || (x[ix::Z] == 0.0 && x[ix::VZ] > 0.0) {
        return Contact::Airborne;
    }
    let impact_speed = -x[ix::VZ];
    x[ix::Z] = 0.0;
    if x[ix::VZ] < 0.0 {
        x[ix::VZ] = 0.0;
    }
    // resting on flat ground: friction holds it in place and level
    for i in [ix::VX, ix::VY, ix::PHI, ix::THETA, ix::P, ix::Q, ix::R] {
        x[i] = 0.0;
    }
    if impact_speed > p.crash_speed {
        Contact::Crashed { impact_speed }
    } else {
        Contact::OnGround
    }
}

/// Where explicit RK4 stops being stable on a decay: the real-axis bound of its
/// stability region, |1 + z + z²/2 + z³/6 + z⁴/24| = 1 at z ≈ −2.785.
pub const RK4_STABILITY: f64 = 2.78;

/// The named airframes: `seed000` (seed 000 Table 1, the default) and `iris`.
pub const AIRFRAMES: [&str; 2] = ["seed000", "iris"];

/// The airframe named `name` (one of [`AIRFRAMES`]).
pub fn airframe(name: &str) -> Option<QuadParams> {
    match name {
        "seed000" => Some(QuadParams::default()),
        "iris" => Some(QuadParams::iris()),
        _ => None,
    }
}

/// Parameters' variable table (for FMU XML and bridge parameters).
pub fn param_vars() -> &'static [VarSpec] {
    QuadParams::VARS
}
