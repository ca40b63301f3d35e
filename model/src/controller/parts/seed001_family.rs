//! The attitude law the whole seed-001 family shares (docs/model.md#seed-001-controllers):
//! ELM-SMC, SMC, BP-NN-SMC and the seed-001 PD differ only in their gains and in
//! whether (and how) a network supplies f̂. Per attitude axis, ẍ = f + b u + d with
//! b = 1/I, e = y_ref − y:
//!   u = (1/b) v,   v = −f̂ + ÿ_ref + k1 e + k2 ė + η sat(s/Φ),   s = ė + c e
//! (seed 001 eq. 23, 26 and 39, sat for sign). Inside the boundary layer (|s| < Φ)
//! and with f̂ = f the error obeys ë + (k2 + η/Φ) ė + (k1 + c η/Φ) e = 0: these
//! in-layer poles are what the shared pole rule fixes, and a test checks that every
//! member has the same ones.

use serde::{Deserialize, Serialize};

use nalgebra::DMatrix;

use super::cascade::CascadeParts;
use super::lyapunov::{companion2, solve_lyapunov};
use super::position_loop::{sat, seed001_outer};
use super::rbf::RbfLayer;
use crate::controller::{axis_errors, ControlInput};

/// Hidden RBF nodes per attitude axis (seed 001 §5.1; number lost, ours).
pub const HIDDEN: usize = 10;
/// √HIDDEN: with every output weight projected onto ±beta_max, the norm of β is at
/// most beta_max·√HIDDEN (the bound the run-health check watches).
pub const SQRT_HIDDEN: f64 = 3.162_277_660_168_379_5;
/// Network inputs per axis: [e/0.2 rad, ė/1 rad/s, ẏ/2 rad/s, ÿ_ref/10 rad/s²].
pub const INPUTS: usize = 4;
const INPUT_SCALE: [f64; INPUTS] = [0.2, 1.0, 2.0, 10.0];

/// Network input of one axis (normalised so the RBF interval is meaningful).
pub fn network_input(e: f64, e_dot: f64, rate: f64, acc_ref: f64) -> [f64; INPUTS] {
    let raw = [e, e_dot, rate, acc_ref];
    std::array::from_fn(|i| raw[i] / INPUT_SCALE[i])
}

/// The P matrix entries (P12, P22) for the surface s = eᵀPB = P12 e + P22 ė.
pub fn surface_weights(k1: f64, k2: f64, q_e: f64) -> (f64, f64) {
    let a = companion2(k1, k2);
    let q = DMatrix::from_row_slice(2, 2, &[q_e, 0.0, 0.0, 1.0]);
    let p = solve_lyapunov(&a, &q).expect("companion matrix of positive k is Hurwitz");
    (p[(0, 1)], p[(1, 1)])
}

/// The hidden layers of axis i are drawn from seed·1000 + i (shared with BP-NN-SMC).
pub fn draw_hidden(g_center: f64, w_lo: f64, w_hi: f64, seed: u64) -> Vec<RbfLayer> {
    (0..3)
        .map(|i| {
            RbfLayer::random(
                INPUTS,
                HIDDEN,
                g_center,
                w_lo,
                w_hi.max(w_lo),
                seed.wrapping_mul(1000).wrapping_add(i),
            )
        })
        .collect()
}

/// The gain table of a seed-001 member: the outer loop's gains (seed 001 eq. 17
/// and 21), the same for every member and declared here once, then the member's
/// own, as [`param_table!`](crate::param_table) lines. The table also gets
/// `outer_gains()`, the four in the order [`outer_and_targets`] takes them.
macro_rules! seed001_gain_table {
    ($(#[$meta:meta])* pub struct $name:ident { $($own:tt)* } $($ordered:tt)*) => {
        $crate::param_table! {
            $(#[$meta])*
            pub struct $name {
                kp_xy: "1/s2" = 4.0, [0.0, 1e6], tunable, "Position PD proportional gain (seed 001 eq. 17)";
                kd_xy: "1/s" = 4.0, [0.0, 1e6], tunable, "Position PD derivative gain (seed 001 eq. 17)";
                c1_z: "1/s" = 3.0, [0.0, 1e4], tunable, "Altitude backstepping gain c1 (seed 001 eq. 21)";
                c2_z: "1/s" = 3.0, [0.0, 1e4], tunable, "Altitude backstepping gain c2 (seed 001 eq. 21)";
                $($own)*
            }
            $($ordered)*
        }

        impl $name {
            /// [kp_xy, kd_xy, c1_z, c2_z] of the outer loop (seed 001 eq. 17–21).
            pub fn outer_gains(&self) -> [f64; 4] {
                [self.kp_xy, self.kd_xy, self.c1_z, self.c2_z]
            }
        }
    };
}
pub(crate) use seed001_gain_table;

/// The linear part of the shared law, from a member's gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InLayerLaw {
    /// Feedback on e and ė (seed 001 eq. 23: kᵀe).
    pub k1: f64,
    pub k2: f64,
    /// Surface slope c of s = ė + c e.
    pub slope: f64,
    /// Sliding gain η and boundary layer Φ (η = 0: no sliding term).
    pub eta: f64,
    pub phi: f64,
}

impl InLayerLaw {
    /// (v, s) of one axis for the network estimate `f_hat`.
    #[inline]
    pub fn accel(&self, e: f64, e_dot: f64, acc_ref: f64, f_hat: f64) -> (f64, f64) {
        let s = e_dot + self.slope * e;
        let sliding = if self.eta == 0.0 {
            0.0
        } else {
            self.eta * sat(s, self.phi)
        };
        (
            -f_hat + acc_ref + self.k1 * e + self.k2 * e_dot + sliding,
            s,
        )
    }

    /// (a0, a1) of the in-layer error polynomial λ² + a1 λ + a0.
    pub fn in_layer_polynomial(&self) -> (f64, f64) {
        let g = if self.eta == 0.0 {
            0.0
        } else {
            self.eta / self.phi
        };
        (self.k1 + self.slope * g, self.k2 + g)
    }

    /// The two in-layer closed-loop poles (re, im), the one with im ≥ 0 first.
    pub fn in_layer_poles(&self) -> [(f64, f64); 2] {
        let (a0, a1) = self.in_layer_polynomial();
        let d = a1 * a1 - 4.0 * a0;
        if d >= 0.0 {
            let r = d.sqrt();
            [((-a1 + r) / 2.0, 0.0), ((-a1 - r) / 2.0, 0.0)]
        } else {
            let i = (-d).sqrt() / 2.0;
            [(-a1 / 2.0, i), (-a1 / 2.0, -i)]
        }
    }
}

/// The shared law without a network (f̂ = 0: SMC and the seed-001 PD): the
/// torques u = I v and the surfaces s, per axis.
pub fn law_attitude(
    law: InLayerLaw,
    targets: &[(f64, f64, f64); 3],
    x: &[f64; 12],
    inertia: [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let mut tau = [0.0; 3];
    let mut surfaces = [0.0; 3];
    for i in 0..3 {
        let (e, e_dot) = axis_errors(targets[i], x, i);
        let (v, s) = law.accel(e, e_dot, targets[i].2, 0.0);
        tau[i] = inertia[i] * v;
        surfaces[i] = s;
    }
    (tau, surfaces)
}

/// How the network of ELM-SMC and BP-NN-SMC learns: the output weights by
/// β̇ = −γ h s (seed 001 eq. 37; for BP-NN-SMC gradient descent on ½s², the same
/// law), each projected onto ±β_max; the hidden centres and widths by
/// back-propagation at `hidden_rate` (0 for the ELM, whose hidden layer is frozen).
#[derive(Clone, Copy, Debug)]
pub struct Learning {
    pub rate: f64,
    pub hidden_rate: f64,
    pub beta_max: f64,
}

impl Learning {
    pub fn new(rate: f64, hidden_rate: f64, beta_max: f64) -> Self {
        Learning {
            rate,
            hidden_rate,
            beta_max,
        }
    }
}

/// The network part of one axis: f̂ = hᵀβ at the input `xin` (returned, from before
/// the step), then one learning step on the surface `s`; `h` receives the hidden
/// outputs.
#[allow(clippy::too_many_arguments)]
pub fn network_step(
    layer: &mut RbfLayer,
    beta: &mut [f64],
    h: &mut [f64],
    xin: &[f64],
    s: f64,
    dt: f64,
    learn: Learning,
) -> f64 {
    layer.eval(xin, h);
    let f_hat: f64 = h.iter().zip(beta.iter()).map(|(a, b)| a * b).sum();
    if learn.hidden_rate > 0.0 {
        // ∂ṡ/∂f̂ = +1, so the error signal of ½s² at the output is s
        layer.backprop(xin, h, beta, s, dt * learn.hidden_rate, 0.05);
    }
    for (b, hj) in beta.iter_mut().zip(h.iter()) {
        *b = (*b - dt * learn.rate * hj * s).clamp(-learn.beta_max, learn.beta_max);
    }
    f_hat
}

/// ‖β‖ of one axis (the run-health signal of the adapted weights).
pub fn norm(beta: &[f64]) -> f64 {
    beta.iter().map(|b| b * b).sum::<f64>().sqrt()
}

/// The attitude loop of a network member (ELM-SMC, BP-NN-SMC) for the three axes:
/// per axis the surface s, the network step on s and the shared law, u = I v.
/// Writes s, f̂ and ‖β‖ to `signals[i]`, `signals[3 + i]`, `signals[6 + i]`.
#[allow(clippy::too_many_arguments)]
pub fn network_attitude(
    hidden: &mut [RbfLayer],
    beta: &mut [Vec<f64>],
    law: InLayerLaw,
    learn: Learning,
    targets: &[(f64, f64, f64); 3],
    x: &[f64; 12],
    inertia: [f64; 3],
    dt: f64,
    signals: &mut [f64],
) -> [f64; 3] {
    let mut tau = [0.0; 3];
    let mut h = [0.0; HIDDEN];
    for i in 0..3 {
        let (e, e_dot) = axis_errors(targets[i], x, i);
        let xin = network_input(e, e_dot, x[9 + i], targets[i].2);
        // s = eᵀPB normalised by P22 = ė + (P12/P22) e (seed 001 eq. 39)
        let s = e_dot + law.slope * e;
        let f_hat = network_step(&mut hidden[i], &mut beta[i], &mut h, &xin, s, dt, learn);
        // eq. 23/26 + eq. 39 (sat for sign), b = 1/I
        tau[i] = inertia[i] * law.accel(e, e_dot, targets[i].2, f_hat).0;
        signals[i] = s;
        signals[3 + i] = f_hat;
        signals[6 + i] = norm(&beta[i]);
    }
    tau
}

/// The front every member's update shares: the seed-001 outer loop (eq. 17–21) with
/// the gains [kp_xy, kd_xy, c1_z, c2_z], then the attitude targets. Returns the
/// targets, the thrust (the set-point's, if it gives one) and the commanded
/// horizontal accelerations.
pub fn outer_and_targets(
    c: &mut CascadeParts,
    input: &ControlInput,
    [kp_xy, kd_xy, c1_z, c2_z]: [f64; 4],
) -> ([(f64, f64, f64); 3], f64, [f64; 2]) {
    let (sp, x) = (input.setpoint, input.state);
    let outer = seed001_outer(
        sp,
        x,
        kp_xy,
        kd_xy,
        c1_z,
        c2_z,
        c.common.tilt_max,
        &c.nominal,
    );
    let (eta, thrust_override) = c.attitude.targets(sp, outer.phi_d, outer.theta_d, input.dt);
    (eta, thrust_override.unwrap_or(outer.thrust), outer.acc)
}

/// The networks of ELM-SMC and BP-NN-SMC, one per attitude axis: the RBF hidden
/// layers drawn from `seed` and the output weights β.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Networks {
    seed: u64,
    pub hidden: Vec<RbfLayer>,
    pub beta: Vec<Vec<f64>>,
    /// The last solve of the surface weights (P12, P22) with the gains it was
    /// solved for: the gains change only when tuned, so the Lyapunov equation is not
    /// solved at every step. Not saved: a restored controller solves it again.
    #[serde(skip)]
    surface: Option<([f64; 3], (f64, f64))>,
}

impl Networks {
    /// Empty until [`Networks::reset`] draws them.
    pub fn new(seed: u64) -> Self {
        Networks {
            seed,
            hidden: Vec::new(),
            beta: Vec::new(),
            surface: None,
        }
    }

    /// (P12, P22) of [`surface_weights`]
    /// for these gains, solved again only when one of them changes.
    pub fn surface_weights(&mut self, k1: f64, k2: f64, q_e: f64) -> (f64, f64) {
        let gains = [k1, k2, q_e];
        match self.surface {
            Some((solved_for, w)) if solved_for.map(f64::to_bits) == gains.map(f64::to_bits) => w,
            _ => {
                let w = surface_weights(k1, k2, q_e);
                self.surface = Some((gains, w));
                w
            }
        }
    }

    /// Draw the hidden layers again (centres in ±`center_range`, widths in
    /// [`width_min`, `width_max`]) and zero the output weights.
    pub fn reset(&mut self, center_range: f64, width_min: f64, width_max: f64) {
        self.hidden = draw_hidden(center_range, width_min, width_max, self.seed);
        self.beta = vec![vec![0.0; HIDDEN]; 3];
    }
}

/// One step of a network member: the outer loop, then [`network_attitude`] with
/// the member's law and learning. Writes s, f̂ and ‖β‖ to the first nine signals.
pub fn network_member_step(
    nets: &mut Networks,
    c: &mut CascadeParts,
    input: &ControlInput,
    outer: [f64; 4],
    (law, learn): (InLayerLaw, Learning),
) -> [f64; 4] {
    let (eta, thrust, _) = outer_and_targets(c, input, outer);
    let p = &c.nominal;
    let tau = network_attitude(
        &mut nets.hidden,
        &mut nets.beta,
        law,
        learn,
        &eta,
        input.state,
        [p.ixx, p.iyy, p.izz],
        input.dt,
        &mut c.signals,
    );
    [thrust, tau[0], tau[1], tau[2]]
}

/// One step of a member without a network (SMC, the seed-001 PD): the wrench, the
/// surfaces s and the commanded horizontal accelerations.
pub fn static_member_step(
    c: &mut CascadeParts,
    input: &ControlInput,
    outer: [f64; 4],
    law: InLayerLaw,
) -> ([f64; 4], [f64; 3], [f64; 2]) {
    let (eta, thrust, acc) = outer_and_targets(c, input, outer);
    let p = &c.nominal;
    let (tau, surfaces) = law_attitude(law, &eta, input.state, [p.ixx, p.iyy, p.izz]);
    ([thrust, tau[0], tau[1], tau[2]], surfaces, acc)
}
