//! LQR on the hover linearisation (baseline of seed 002; docs/model.md#seed-002-controllers).
//!
//! Linearising seed 000 eq. 1 at hover (ψ = 0, U1 = m g) with the controller's
//! nominal model, states [x, y, z, φ, θ, ψ, ẋ, ẏ, ż, φ̇, θ̇, ψ̇] and inputs
//! [U1 − m g, U2, U3, U4], by the exact Jacobian of the plant's right-hand side
//! ([`crate::quadrotor::hover_jacobians`]), which is, up to rounding:
//!   ẍ = g θ − (k_ftx/m) ẋ,  ÿ = −g φ − (k_fty/m) ẏ,  z̈ = δU1/m − (k_ftz/m) ż,
//!   φ̈ = U2/Ix − (k_frx/Ix) φ̇,  θ̈ = U3/Iy − …,  ψ̈ = U4/Iz − ….
//! K = R⁻¹BᵀP with P the stabilising CARE solution, computed at build time in
//! [`super::riccati`] (no hard-coded gains). Q and R by Bryson's rule from the
//! largest acceptable deviations below. Tracking: u = u_ff − K (x − x_ref), the
//! horizontal errors expressed in the heading frame, x_ref holding the
//! small-angle attitude that produces the reference acceleration.

use super::prelude::*;

use nalgebra::{DMatrix, DVector};

use super::parts::riccati::lqr_gain;

pub const NAME: &str = "lqr";
pub const SUMMARY: &str = "LQR on the hover linearisation (CARE solved at build time)";
pub const SOURCE: &str = "seed 002 baseline";
/// This controller's `[controller.<name>]` table.
pub type Gains = LqrGains;

param_table! {
    /// Bryson's rule: Q_ii = 1/max_i², R_jj = 1/max_j², one design pass. Nominal
    /// closed-loop poles |λ| ≈ 3.2 rad/s horizontal, 5–6 altitude/yaw, 7 roll/pitch
    /// (`closed_loop_poles`): slower in attitude than the 20 rad/s of the other
    /// controllers. Maxima that put the attitude poles near 20 rad/s (0.1, 0.07,
    /// 0.05, 0.3, 1, 0.5, 0.1) crashed on `seed002-position`: with the 15 rad/s
    /// Qball thrust lag that design is unstable, so the one-pass design is kept.
    pub struct LqrGains {
        max_pos_xy: "m" = 0.1, [1e-6, 1e3], fixed, "Largest acceptable horizontal position error";
        max_pos_z: "m" = 0.05, [1e-6, 1e3], fixed, "Largest acceptable altitude error";
        max_angle: "rad" = 0.1, [1e-6, 10.0], fixed, "Largest acceptable roll/pitch/yaw error";
        max_vel: "m/s" = 0.5, [1e-6, 1e3], fixed, "Largest acceptable velocity error";
        max_rate: "rad/s" = 1.0, [1e-6, 1e3], fixed, "Largest acceptable angular-rate error";
        max_thrust: "N" = 1.0, [1e-6, 1e3], fixed, "Largest acceptable thrust deviation from m g";
        max_torque: "N.m" = 0.02, [1e-9, 1e3], fixed, "Largest acceptable torque";
    }
}

/// Hover linearisation (A, B) of seed 000 eq. 1 for the nominal parameters:
/// the exact Jacobians of the plant's right-hand side at hover, ψ = 0.
pub fn hover_linearisation(p: &QuadParams) -> (DMatrix<f64>, DMatrix<f64>) {
    let (a, b) = crate::quadrotor::hover_jacobians(p, 0.0);
    let m = |rows: &[Vec<f64>]| {
        DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    };
    (m(&a), m(&b))
}

/// Bryson weights (Q, R) from the gains.
pub fn bryson(g: &LqrGains) -> (DMatrix<f64>, DMatrix<f64>) {
    let w = |m: f64| 1.0 / (m * m);
    let q = [
        g.max_pos_xy,
        g.max_pos_xy,
        g.max_pos_z,
        g.max_angle,
        g.max_angle,
        g.max_angle,
        g.max_vel,
        g.max_vel,
        g.max_vel,
        g.max_rate,
        g.max_rate,
        g.max_rate,
    ]
    .map(w);
    let r = [g.max_thrust, g.max_torque, g.max_torque, g.max_torque].map(w);
    (
        DMatrix::from_diagonal(&DVector::from_row_slice(&q)),
        DMatrix::from_diagonal(&DVector::from_row_slice(&r)),
    )
}

const SIGNALS: &[VarSpec] = &signal_table![
    lqr_du1: "N", "Thrust deviation -K_1 (x - x_ref)";
    lqr_cost_rate: "1", "Instantaneous cost (x - x_ref)^T P (x - x_ref)";
];

/// The design LQR keeps: K and P of the hover CARE, row-major.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LqrDesign {
    /// K (4 × 12).
    pub k: Vec<f64>,
    /// P (12 × 12).
    pub p: Vec<f64>,
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    let (a, b) = hover_linearisation(&ctx.nominal);
    let (q, r) = bryson(&cfg.lqr);
    let (k, p) = lqr_gain(&a, &b, &q, &r).expect("hover linearisation is stabilisable");
    let row_major = |m: &DMatrix<f64>| -> Vec<f64> {
        (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)])
            .collect()
    };
    let design = LqrDesign {
        k: row_major(&k),
        p: row_major(&p),
    };
    Box::new(Cascade::new((NAME, SIGNALS), cfg.lqr.clone(), design, cfg, ctx))
}

impl CascadeLaw for LqrGains {
    type State = LqrDesign;

    fn step(&self, design: &mut LqrDesign, parts: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let p = &parts.nominal;
        let (s, c) = x[5].sin_cos();
        let rot = |v: [f64; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
        let ep = rot([x[0] - sp.pos[0], x[1] - sp.pos[1]]);
        let ev = rot([x[6] - sp.vel[0], x[7] - sp.vel[1]]);
        let acc = rot([sp.acc[0], sp.acc[1]]);
        // equilibrium attitude of the reference acceleration (small angles)
        let tilt = parts.common.tilt_max;
        let theta_ff = (acc[0] / p.g).clamp(-tilt, tilt);
        let phi_ff = (-acc[1] / p.g).clamp(-tilt, tilt);
        let (eta, thrust_override) = parts.attitude.targets(sp, phi_ff, theta_ff, dt);
        let mut dx = [0.0; 12];
        if sp.attitude.is_none() {
            dx[0] = ep[0];
            dx[1] = ep[1];
            dx[6] = ev[0];
            dx[7] = ev[1];
        }
        dx[2] = x[2] - sp.pos[2];
        dx[8] = x[8] - sp.vel[2];
        for j in 0..3 {
            let e = x[3 + j] - eta[j].0;
            dx[3 + j] = if j == 2 { wrap_angle(e) } else { e };
            dx[9 + j] = x[9 + j] - eta[j].1;
        }
        let mut du = [0.0; 4];
        for (i, d) in du.iter_mut().enumerate() {
            *d = -(0..12).map(|j| design.k[i * 12 + j] * dx[j]).sum::<f64>();
        }
        let cos = (x[3].cos() * x[4].cos()).max(0.5);
        let thrust = (p.mass * (p.g + sp.acc[2]) / cos + du[0]).max(0.0);
        let inertia = [p.ixx, p.iyy, p.izz];
        let tau: [f64; 3] = std::array::from_fn(|j| du[1 + j] + inertia[j] * eta[j].2);
        let cost: f64 = (0..12)
            .map(|i| dx[i] * (0..12).map(|j| design.p[i * 12 + j] * dx[j]).sum::<f64>())
            .sum();
        parts.signals.copy_from_slice(&[du[0], cost]);
        [thrust_override.unwrap_or(thrust), tau[0], tau[1], tau[2]]
    }
}

/// Closed-loop eigenvalues (re, im) of A − BK for the nominal hover
/// linearisation, sorted by real part (for the documentation of the design).
pub fn closed_loop_poles(p: &QuadParams, g: &LqrGains) -> Vec<(f64, f64)> {
    let (a, b) = hover_linearisation(p);
    let (q, r) = bryson(g);
    let Some((k, _)) = lqr_gain(&a, &b, &q, &r) else {
        return Vec::new();
    };
    let mut ev: Vec<(f64, f64)> = (&a - &b * &k)
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    ev.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.total_cmp(&y.1)));
    ev
}

#[cfg(test)]
mod linearisation_tests {
    use super::*;

    /// The hand-derived hover model of the module comment.
    fn by_hand(p: &QuadParams) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut a = DMatrix::<f64>::zeros(12, 12);
        let mut b = DMatrix::<f64>::zeros(12, 4);
        for i in 0..6 {
            a[(i, 6 + i)] = 1.0;
        }
        a[(6, 4)] = p.g;
        a[(7, 3)] = -p.g;
        a[(6, 6)] = -p.kftx / p.mass;
        a[(7, 7)] = -p.kfty / p.mass;
        a[(8, 8)] = -p.kftz / p.mass;
        a[(9, 9)] = -p.kfrx / p.ixx;
        a[(10, 10)] = -p.kfry / p.iyy;
        a[(11, 11)] = -p.kfrz / p.izz;
        b[(8, 0)] = 1.0 / p.mass;
        b[(9, 1)] = 1.0 / p.ixx;
        b[(10, 2)] = 1.0 / p.iyy;
        b[(11, 3)] = 1.0 / p.izz;
        (a, b)
    }

    /// The exact Jacobians the LQR uses agree with the hand-derived model to
    /// rounding, for the seed 000 parameters, a heavier vehicle and one with
    /// the Qball-X4 thrust lag, and so do the gains.
    #[test]
    fn jacobians_agree_with_the_hand_derived_model() {
        let heavy = QuadParams {
            mass: 1.4,
            ixx: 0.03,
            iyy: 0.03,
            izz: 0.04,
            ..QuadParams::default()
        };
        // the actuator dynamics are not part of the rigid-body model
        let lagged = QuadParams {
            thrust_lag_omega: 15.0,
            ..QuadParams::default()
        };
        for p in [QuadParams::default(), heavy, lagged] {
            let (a, b) = hover_linearisation(&p);
            let (ah, bh) = by_hand(&p);
            let close = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
                x.iter().zip(y.iter()).all(|(u, v)| (u - v).abs() <= 1e-12 * v.abs().max(1.0))
            };
            assert!(close(&a, &ah), "A = {a} vs {ah}");
            assert!(close(&b, &bh), "B = {b} vs {bh}");
            let (q, r) = bryson(&LqrGains::default());
            let (k, _) = lqr_gain(&a, &b, &q, &r).unwrap();
            let (kh, _) = lqr_gain(&ah, &bh, &q, &r).unwrap();
            assert!((k - &kh).abs().max() <= 1e-9 * kh.abs().max(), "K differs");
        }
    }
}
