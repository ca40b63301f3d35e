//! Dual-neural-network adaptive sliding-mode controller (seed 000 §III–V, docs/model.md#dual-nn-smc).
//!
//! Two MIMO subsystems, translation (x, y, z → Ux, Uy, Uz) and rotation
//! (φ, θ, ψ → U2, U3, U4). In each, an equivalent-control network (one hidden
//! layer, eq. 14–18) and a per-axis corrective network with an adaptive gain k̂
//! and an adaptive, error-scheduled surface slope (eq. 19–26).
//!
//! Two sets of adaptation laws, chosen by the gain `adaptation`:
//! - `1`, the paper's exact laws. k̂̇ = F_k s T(·) is never negative while s ≠ 0, so
//!   k̂ drifts up for as long as the vehicle flies; the corrective term's stiffness
//!   k̂·λ2 (λ2 = c/ε) then rings through the attitude loop's lag and the loop diverges
//!   after a few minutes (docs/model.md#dual-nn-smc).
//! - `0` (default), the same laws and Table 2 gains with standard robust-adaptive
//!   modifications, each a gain of the table (see [`super::robust_adaptive`]):
//!   switching σ-modification and projection of k̂, projection of λ̂1, norm-ball projection of
//!   Ŵ and V̂, a cap on λ2, the nominal feed-forward m (ẍ_d, ÿ_d, g + z̈_d), a
//!   thrust-vector tilt limit that keeps Uz, eq. 4 with the measured yaw, no
//!   translation adaptation while the nominal mixer clamps the thrust or the tilt limit
//!   acts and no rotation adaptation while it scales the torques,
//!   a floor on the attitude slope λ2 (eq. 26), a roll/pitch command filter no
//!   faster than `motor_filter` times the nominal actuator bandwidth, and a bound on
//!   the corrective term's rate gain k̂·λ̂1 by the control period (`sampled_gain_max`,
//!   for coarse control rates). Altitude-priority
//!   thrust (`vertical_thrust`) is an option, off by default.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::parts::cascade::{Cascade, CascadeLaw, CascadeParts};
use super::parts::robust_adaptive::{
    euclidean_norm, project_ball, project_interval, sigma_leak, switching_sigma, tilt_limited_vector,
};
use super::{
    axis_errors, ControlInput, Controller, ControllerConfig, ControllerContext,
};
use crate::params::VarSpec;
use crate::quadrotor::{inverse_mixer, Actuator, QuadParams};
use crate::subnormal::flush_tiny;
use crate::virtual_control::{attitude_from_virtual, thrust_for_vertical, MIN_THRUST};
use crate::param_table;

pub const NAME: &str = "dual-nn-smc";
pub const SUMMARY: &str = "Dual-neural-network adaptive sliding-mode control";
pub const SOURCE: &str = "seed 000 (Boudjedir et al. 2012), docs/model.md#dual-nn-smc";
/// This controller's `[controller.<name>]` table.
pub type Gains = DualNnSmcGains;

param_table! {
    /// Table 2 of seed 000 (docs/model.md#dual-nn-smc). Per-axis gains are named after the axis.
    pub struct DualNnSmcGains {
        fw_trans: "1" = 10.0, [0.0, 1e6], tunable, "F_W, output-weight learning rate, translation network (seed 000 Table 2)";
        fv_trans: "1" = 10.0, [0.0, 1e6], tunable, "F_V, hidden-weight learning rate, translation network (seed 000 Table 2)";
        kappa_trans: "1" = 1.0, [0.0, 1e3], tunable, "kappa, e-modification gain, translation network (seed 000 Table 2)";
        fw_rot: "1" = 10.0, [0.0, 1e6], tunable, "F_W, output-weight learning rate, rotation network (seed 000 Table 2)";
        fv_rot: "1" = 10.0, [0.0, 1e6], tunable, "F_V, hidden-weight learning rate, rotation network (seed 000 Table 2)";
        kappa_rot: "1" = 1.0, [0.0, 1e3], tunable, "kappa, e-modification gain, rotation network (seed 000 Table 2)";
        fk_x: "1" = 100.0, [0.0, 1e6], tunable, "F_k, corrective-gain adaptation rate, x (seed 000 Table 2)";
        fk_y: "1" = 100.0, [0.0, 1e6], tunable, "F_k, corrective-gain adaptation rate, y (seed 000 Table 2)";
        fk_z: "1" = 200.0, [0.0, 1e6], tunable, "F_k, corrective-gain adaptation rate, z (seed 000 Table 2)";
        fk_phi: "1" = 50.0, [0.0, 1e6], tunable, "F_k, corrective-gain adaptation rate, roll (seed 000 Table 2)";
        fk_theta: "1" = 50.0, [0.0, 1e6], tunable, "F_k, corrective-gain adaptation rate, pitch (seed 000 Table 2)";
        fk_psi: "1" = 50.0, [0.0, 1e6], tunable, "F_k, corrective-gain adaptation rate, yaw (seed 000 Table 2)";
        eps_x: "m" = 0.3, [1e-6, 1e3], tunable, "epsilon of the slope schedule eq. 26, x (seed 000 Table 2)";
        eps_y: "m" = 0.3, [1e-6, 1e3], tunable, "epsilon of the slope schedule eq. 26, y (seed 000 Table 2)";
        eps_z: "m" = 0.1, [1e-6, 1e3], tunable, "epsilon of the slope schedule eq. 26, z (seed 000 Table 2)";
        eps_phi: "rad" = 0.01, [1e-6, 1e3], tunable, "epsilon of the slope schedule eq. 26, roll (seed 000 Table 2)";
        eps_theta: "rad" = 0.01, [1e-6, 1e3], tunable, "epsilon of the slope schedule eq. 26, pitch (seed 000 Table 2)";
        eps_psi: "rad" = 0.01, [1e-6, 1e3], tunable, "epsilon of the slope schedule eq. 26, yaw (seed 000 Table 2)";
        c_x: "m/s" = 1.0, [0.0, 1e3], tunable, "c of the slope schedule eq. 26, x (seed 000 Table 2)";
        c_y: "m/s" = 1.0, [0.0, 1e3], tunable, "c of the slope schedule eq. 26, y (seed 000 Table 2)";
        c_z: "m/s" = 0.5, [0.0, 1e3], tunable, "c of the slope schedule eq. 26, z (seed 000 Table 2)";
        c_phi: "rad/s" = 0.2, [0.0, 1e3], tunable, "c of the slope schedule eq. 26, roll (seed 000 Table 2)";
        c_theta: "rad/s" = 0.2, [0.0, 1e3], tunable, "c of the slope schedule eq. 26, pitch (seed 000 Table 2)";
        c_psi: "rad/s" = 1.0, [0.0, 1e3], tunable, "c of the slope schedule eq. 26, yaw (seed 000 Table 2)";
        fgamma_x: "1" = 2.0, [0.0, 1e6], tunable, "a of F_Gamma = diag(a, 0), slope adaptation rate, x (seed 000 Table 2)";
        fgamma_y: "1" = 2.0, [0.0, 1e6], tunable, "a of F_Gamma = diag(a, 0), slope adaptation rate, y (seed 000 Table 2)";
        fgamma_z: "1" = 5.0, [0.0, 1e6], tunable, "a of F_Gamma = diag(a, 0), slope adaptation rate, z (seed 000 Table 2)";
        fgamma_phi: "1" = 20.0, [0.0, 1e6], tunable, "a of F_Gamma = diag(a, 0), slope adaptation rate, roll (seed 000 Table 2)";
        fgamma_theta: "1" = 20.0, [0.0, 1e6], tunable, "a of F_Gamma = diag(a, 0), slope adaptation rate, pitch (seed 000 Table 2)";
        fgamma_psi: "1" = 10.0, [0.0, 1e6], tunable, "a of F_Gamma = diag(a, 0), slope adaptation rate, yaw (seed 000 Table 2)";
        kappa_gamma_x: "1" = 10.0, [0.0, 1e6], tunable, "kappa_Gamma, slope e-modification, x (seed 000 Table 2)";
        kappa_gamma_y: "1" = 10.0, [0.0, 1e6], tunable, "kappa_Gamma, slope e-modification, y (seed 000 Table 2)";
        kappa_gamma_z: "1" = 1.0, [0.0, 1e6], tunable, "kappa_Gamma, slope e-modification, z (seed 000 Table 2)";
        kappa_gamma_phi: "1" = 0.5, [0.0, 1e6], tunable, "kappa_Gamma, slope e-modification, roll (seed 000 Table 2)";
        kappa_gamma_theta: "1" = 0.5, [0.0, 1e6], tunable, "kappa_Gamma, slope e-modification, pitch (seed 000 Table 2)";
        kappa_gamma_psi: "1" = 0.5, [0.0, 1e6], tunable, "kappa_Gamma, slope e-modification, yaw (seed 000 Table 2)";
        init_weight: "1" = 0.1, [0.0, 10.0], fixed, "Initial hidden weights V drawn uniformly in [-init_weight, init_weight] from the seed; W starts at 0 (not in seed 000)";
        k_hat0: "1" = 0.0, [0.0, 1e6], fixed, "Initial corrective gain k_hat of every axis (not in seed 000)";
        adaptation: "1" = 0.0, [0.0, 1.0], fixed, "Adaptation laws: 0 = robust default (the modifications below, docs/model.md#robust-default-laws), 1 = the paper's exact laws (seed 000 eq. 4, 18, 24-26; k_hat drifts and the run crashes after a few minutes); values >= 0.5 select the paper's laws";
        sigma_k: "1" = 0.0001, [0.0, 1e3], tunable, "Robust: sigma-modification of the corrective gain, k_hat' = F_k (s T - sigma_k k_hat) (Ioannou & Sun, Robust Adaptive Control, 8.4.1); 0 = off";
        k_max_trans: "N" = 30.0, [0.0, 1e6], tunable, "Robust: projection of k_hat x, y, z onto [0, k_max_trans] (Ioannou & Sun 4.6)";
        k_max_rot: "N.m" = 1.0, [0.0, 1e6], tunable, "Robust: projection of k_hat roll, pitch, yaw onto [0, k_max_rot] (Ioannou & Sun 4.6)";
        lambda1_min: "1" = 1.0, [0.0, 1e3], tunable, "Robust: lower bound of the projection of the adapted slope lambda1 (eq. 25) onto [lambda1_min, lambda1_max]; keeps the corrective damping";
        lambda1_max: "1" = 10.0, [0.0, 1e6], tunable, "Robust: upper bound of the projection of lambda1 (eq. 25)";
        lambda2_max_trans: "1/s" = 100.0, [0.0, 1e6], tunable, "Robust: cap on the scheduled slope lambda2 = c/(eps + |e|) (eq. 26), x, y, z (c/eps = 3.3 and 5 with Table 2: inactive)";
        lambda2_max_rot: "1/s" = 5.0, [0.0, 1e6], tunable, "Robust: cap on lambda2 (eq. 26), roll, pitch, yaw; c/eps = 20 and 100 make the corrective stiffness k_hat lambda2 ring through the actuator lag";
        w_max_trans: "N" = 20.0, [0.0, 1e6], tunable, "Robust: projection of the translation network's output weights onto ||W|| <= w_max_trans (Lavretsky & Wise, Robust and Adaptive Control, 11.4)";
        w_max_rot: "N.m" = 1.0, [0.0, 1e6], tunable, "Robust: projection of the rotation network's output weights onto ||W|| <= w_max_rot (Lavretsky & Wise 11.4)";
        v_max: "1" = 20.0, [0.0, 1e6], tunable, "Robust: projection of both networks' hidden weights onto ||V|| <= v_max (Lavretsky & Wise 11.4)";
        feedforward: "1" = 1.0, [0.0, 10.0], tunable, "Robust: scale of the nominal feed-forward m (x_d'', y_d'', g + z_d'') added to (Ux, Uy, Uz) (nominal mass; the network learns the rest); 0 = off";
        anti_windup: "1" = 1.0, [0.0, 1.0], tunable, "Robust: 1 = no translation adaptation while the (nominal) mixer clamps the thrust or the tilt limit acts, no rotation adaptation while it scales the torques; 0 = always adapt";
        tilt_vector: "1" = 1.0, [0.0, 1.0], tunable, "Robust: 1 = thrust-vector tilt limit (keep Uz, limit |(Ux, Uy)| to Uz tan tilt_vector_max) before eq. 4; 0 = eq. 4 alone, whose clamped phi_d, theta_d keep |U| and lose the vertical force";
        tilt_vector_max: "rad" = 0.8, [0.01, 1.5], tunable, "Robust: largest lean of the thrust vector under the thrust-vector tilt limit; eq. 4 still clamps phi_d and theta_d each to tilt_max";
        measured_yaw: "1" = 1.0, [0.0, 1.0], tunable, "Robust: 1 = eq. 4 with the measured yaw instead of psi_d (a lagging yaw no longer turns the tilt the wrong way); 0 = psi_d";
        vertical_thrust: "1" = 0.0, [0.0, 1.0], tunable, "Robust option, off by default: 1 = altitude priority, U1 = Uz/(cos phi cos theta) at the measured attitude (eq. 3 solved for U1) instead of U1 = |U| (eq. 4); on the robustness campaign it did not help (99.6 % vs 100 % success)";
        motor_filter: "1" = 2.0, [0.0, 1e3], tunable, "Robust: the roll/pitch command filter's bandwidth is at most motor_filter times the nominal actuator's (1/motor_tau or thrust_lag_omega), so phi_d, theta_d and their derivatives ask no faster than the rotors follow; 0 = attitude_filter_omega alone";
        lambda2_min_trans: "1/s" = 0.0, [0.0, 1e6], tunable, "Robust: floor of the scheduled slope lambda2 (eq. 26), x, y, z; with c/(eps + |e|) alone a large error closes at the constant speed c";
        lambda2_min_rot: "1/s" = 2.0, [0.0, 1e6], tunable, "Robust: floor of lambda2 (eq. 26), roll, pitch, yaw; with Table 2 alone a large attitude error closes at c = 0.2 rad/s, slower than the references move";
        sampled_gain_max: "1" = 1.0, [0.0, 1e3], tunable, "Robust: largest k_hat lambda1 control_dt / M of the corrective term (M the nominal mass, or the axis inertia): past it the argument of T (eq. 22) is scaled down and the amplitude k_hat kept, so the torque held over one control period does not overshoot the rate it corrects (a rate loop K on an inertia M under a zero-order hold is stable for K dt/M < 2); acts only at coarse control periods; 0 = off";
        sigma_k_switch: "1" = 0.1, [0.0, 1.0], tunable, "Robust: switching sigma-modification of k_hat (Ioannou & Sun 8.4.1): no leakage while k_hat < sigma_k_switch k_max, the full sigma_k from twice that, linear between; 0 = the fixed sigma_k always";
    }
    ordered {
        lambda1_min <= lambda1_max;
        lambda2_min_trans <= lambda2_max_trans;
        lambda2_min_rot <= lambda2_max_rot;
    }
}

/// Hidden neurons per equivalent-control network (seed 000 §IV: 3).
pub const HIDDEN: usize = 3;
/// Network inputs: per axis [e, e_dot, y_d, y_d_dot, y_d_ddot] (docs/model.md#dual-nn-smc, F_V = 10 I15).
pub const INPUTS: usize = 15;
/// Internal signals per axis, see [`SIGNALS`].
const PER_AXIS: usize = 7;

macro_rules! axis_signals {
    ($( $ax:literal : $len:literal, $rate:literal, $force:literal, $kmax:literal; )*
     extra { $( $name:ident : $unit:literal, $desc:literal $(, adapted($gain:ident))? ; )* }) => {
        &[ $(
            VarSpec::signal(concat!("e_", $ax), $len, concat!("Tracking error e = y_d - y, ", $ax, " (seed 000 eq. 6)")),
            VarSpec::signal(concat!("sliding_surface_", $ax), $rate, concat!("Sliding surface s = e_dot + lambda e, ", $ax, " (seed 000 eq. 7)")),
            VarSpec::signal(concat!("u_eq_", $ax), $force, concat!("Equivalent control from the NN, ", $ax, " (seed 000 eq. 14)")),
            VarSpec::signal(concat!("u_cor_", $ax), $force, concat!("Corrective term k_hat T(Gamma^T chi_e), ", $ax, " (seed 000 eq. 19)")),
            VarSpec::adapted(concat!("corrective_gain_", $ax), $force, concat!("Adaptive corrective gain k_hat, ", $ax, " (seed 000 eq. 24)"), Some(($kmax, 1.0))),
            VarSpec::adapted(concat!("slope_lambda1_", $ax), "1", concat!("Adapted slope lambda1 (weight of e_dot), ", $ax, " (seed 000 eq. 25)"), Some(("lambda1_max", 1.0))),
            VarSpec::signal(concat!("slope_lambda2_", $ax), "1/s", concat!("Scheduled slope lambda2 = c/(eps + |e|), ", $ax, " (seed 000 eq. 26)")),
        )* $( $crate::signal_table!(@spec $name, $unit, $desc $(, adapted($gain))?), )* ]
    };
}

/// All internal signals: 7 per axis (x, y, z, φ, θ, ψ), then the norms and Ux..Uz.
const SIGNALS: &[VarSpec] = axis_signals! {
    "x": "m", "m/s", "N", "k_max_trans";
    "y": "m", "m/s", "N", "k_max_trans";
    "z": "m", "m/s", "N", "k_max_trans";
    "phi": "rad", "rad/s", "N.m", "k_max_rot";
    "theta": "rad", "rad/s", "N.m", "k_max_rot";
    "psi": "rad", "rad/s", "N.m", "k_max_rot";
    extra {
        norm_W_trans: "1", "Frobenius norm of the output weights W, translation network", adapted(w_max_trans);
        norm_V_trans: "1", "Frobenius norm of the hidden weights V, translation network", adapted(v_max);
        norm_W_rot: "1", "Frobenius norm of the output weights W, rotation network", adapted(w_max_rot);
        norm_V_rot: "1", "Frobenius norm of the hidden weights V, rotation network", adapted(v_max);
        Ux: "N", "Virtual control Ux (seed 000 eq. 3)";
        Uy: "N", "Virtual control Uy (seed 000 eq. 3)";
        Uz: "N", "Virtual control Uz (seed 000 eq. 3)";
    }
};

/// Equivalent-control network Û_eq = Ŵᵀ σ(V̂ᵀ χ) (seed 000 eq. 14).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct EqNetwork {
    /// V̂: input × hidden.
    v: [[f64; HIDDEN]; INPUTS],
    /// Ŵ: hidden × output.
    w: [[f64; 3]; HIDDEN],
}

impl EqNetwork {
    fn random(rng: &mut ChaCha8Rng, scale: f64) -> Self {
        let mut n = EqNetwork {
            v: [[0.0; HIDDEN]; INPUTS],
            w: [[0.0; 3]; HIDDEN],
        };
        for row in n.v.iter_mut() {
            for x in row.iter_mut() {
                *x = scale * rng.gen_range(-1.0..=1.0);
            }
        }
        // Ŵ(0) = 0: Û_eq(0) = 0, and an output whose surface stays at zero keeps a
        // zero column of Ŵ (eq. 18), so no axis is commanded before it has an error.
        n
    }

    fn norms(&self) -> (f64, f64) {
        (
            euclidean_norm(self.w.as_flattened()),
            euclidean_norm(self.v.as_flattened()),
        )
    }
}

/// Per-axis corrective network state (seed 000 eq. 19–26).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Corrective {
    k_hat: f64,
    lambda1: f64,
}

/// Per-axis gains gathered from the flat table.
#[derive(Clone, Copy)]
struct AxisGains {
    fk: f64,
    eps: f64,
    c: f64,
    fgamma: f64,
    kappa_gamma: f64,
}

#[derive(Clone, Copy)]
struct NetGains {
    fw: f64,
    fv: f64,
    kappa: f64,
}

impl DualNnSmcGains {
    fn axis(&self) -> [AxisGains; 6] {
        let g = self;
        let mk = |fk, eps, c, fgamma, kappa_gamma| AxisGains {
            fk,
            eps,
            c,
            fgamma,
            kappa_gamma,
        };
        [
            mk(g.fk_x, g.eps_x, g.c_x, g.fgamma_x, g.kappa_gamma_x),
            mk(g.fk_y, g.eps_y, g.c_y, g.fgamma_y, g.kappa_gamma_y),
            mk(g.fk_z, g.eps_z, g.c_z, g.fgamma_z, g.kappa_gamma_z),
            mk(
                g.fk_phi,
                g.eps_phi,
                g.c_phi,
                g.fgamma_phi,
                g.kappa_gamma_phi,
            ),
            mk(
                g.fk_theta,
                g.eps_theta,
                g.c_theta,
                g.fgamma_theta,
                g.kappa_gamma_theta,
            ),
            mk(
                g.fk_psi,
                g.eps_psi,
                g.c_psi,
                g.fgamma_psi,
                g.kappa_gamma_psi,
            ),
        ]
    }
}

/// What the controller learns: the two equivalent-control networks and the six
/// corrective networks, and the seed their initial weights are drawn from.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Learned {
    seed: u64,
    trans: EqNetwork,
    rot: EqNetwork,
    corrective: [Corrective; 6],
}

impl Learned {
    /// Before the first reset, which draws the initial weights from `seed`.
    pub fn new(seed: u64) -> Self {
        Learned {
            seed,
            trans: EqNetwork::random(&mut ChaCha8Rng::seed_from_u64(0), 0.0),
            rot: EqNetwork::random(&mut ChaCha8Rng::seed_from_u64(0), 0.0),
            corrective: [Corrective {
                k_hat: 0.0,
                lambda1: 1.0,
            }; 6],
        }
    }
}

/// The dual-NN SMC: its law in the shared cascade frame.
pub type DualNnSmc = Cascade<DualNnSmcGains>;

/// The dual-NN SMC for `cfg` and `ctx` (the initial weights are drawn from `ctx.seed`).
pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    let learned = Learned::new(ctx.seed);
    let c: DualNnSmc = Cascade::new((NAME, SIGNALS), cfg.dual_nn_smc.clone(), learned, cfg, ctx);
    Box::new(c)
}

#[inline]
fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Settings of the robust laws of one subsystem (docs/model.md#robust-default-laws); `None` where the
/// paper's exact laws are used.
#[derive(Clone, Copy)]
struct Robust {
    sigma_k: f64,
    /// Switching-σ threshold M0 on k̂ (0: the fixed σ always).
    sigma_m0: f64,
    k_max: f64,
    lambda1_min: f64,
    lambda1_max: f64,
    lambda2_min: f64,
    lambda2_max: f64,
    w_max: f64,
    v_max: f64,
    /// Largest small-signal rate gain k̂·λ̂1 of the corrective term per axis,
    /// `sampled_gain_max`·M/dt (+inf when off): a rate loop of gain K on an
    /// inertia M, its torque held over the control period dt, is stable for
    /// K·dt/M < 2 (ω_{k+1} = (1 − K·dt/M)·ω_k).
    k_lambda1_max: [f64; 3],
}

/// What one subsystem's control law computed at this step, kept for its
/// adaptation (which runs after the actuator check of the robust laws).
struct Forward {
    s: [f64; 3],
    tz: [f64; 3],
    /// The scale β ≤ 1 of the corrective term's argument (1 unless the sampled-data
    /// bound acts), for the chain rule of eq. 25.
    beta: [f64; 3],
    sigma: [f64; HIDDEN],
    u: [f64; 3],
}

/// eq. 26 scheduled slope λ2 = c/(ε + |e|); the robust laws cap it (docs/model.md#robust-default-laws: the
/// corrective term acts near e = 0 as a spring of stiffness k̂·λ2).
#[inline]
fn slope_lambda2(g: &AxisGains, e: f64, robust: Option<&Robust>) -> f64 {
    let l2 = g.c / (g.eps + e.abs());
    match robust {
        Some(r) => l2.max(r.lambda2_min).min(r.lambda2_max),
        None => l2,
    }
}

/// One subsystem's control law (eq. 7, 10, 14–22): the three controls; writes
/// the axis signals. `err` are (e, ė) per axis, `chi` the network input.
#[allow(clippy::needless_range_loop)] // index form follows eq. 14–22 term by term
fn forward(
    net: &EqNetwork,
    corr: &[Corrective],
    gains: &[AxisGains],
    robust: Option<&Robust>,
    chi: &[f64; INPUTS],
    err: &[(f64, f64); 3],
    signals: &mut [f64],
) -> Forward {
    // eq. 26 scheduled slope and eq. 7 sliding surface
    let mut s = [0.0; 3];
    let mut lambda2 = [0.0; 3];
    for i in 0..3 {
        let (e, ed) = err[i];
        lambda2[i] = slope_lambda2(&gains[i], e, robust);
        s[i] = ed + lambda2[i] * e;
    }
    // eq. 14–16: Û_eq = Ŵᵀ σ(V̂ᵀ χ)
    let mut sigma = [0.0; HIDDEN];
    for (h, sig) in sigma.iter_mut().enumerate() {
        let mut a = 0.0;
        for (i, c) in chi.iter().enumerate() {
            a += net.v[i][h] * c;
        }
        *sig = sigmoid(a);
    }
    let mut u_eq = [0.0; 3];
    for (j, u) in u_eq.iter_mut().enumerate() {
        for h in 0..HIDDEN {
            *u += net.w[h][j] * sigma[h];
        }
    }
    // eq. 19–22: û_cor = k̂ T(Γ̂ᵀ χe), T = tanh, χe = [ė, e], Γ̂ = [λ̂1, λ2]; the
    // robust laws scale the argument by β = K_max/(k̂ λ̂1) where k̂ λ̂1 passes the
    // sampled-data bound K_max (a boundary layer that widens with the control period)
    let mut u = [0.0; 3];
    let mut tz = [0.0; 3];
    let mut u_cor = [0.0; 3];
    let mut beta = [1.0; 3];
    for i in 0..3 {
        let (e, ed) = err[i];
        let mut z = corr[i].lambda1 * ed + lambda2[i] * e;
        if let Some(r) = robust {
            let gain = corr[i].k_hat * corr[i].lambda1;
            if gain > r.k_lambda1_max[i] {
                beta[i] = r.k_lambda1_max[i] / gain;
                z *= beta[i];
            }
        }
        tz[i] = z.tanh();
        u_cor[i] = corr[i].k_hat * tz[i];
        u[i] = u_eq[i] + u_cor[i];
    }
    for i in 0..3 {
        let k = i * PER_AXIS;
        signals[k] = err[i].0;
        signals[k + 1] = s[i];
        signals[k + 2] = u_eq[i];
        signals[k + 3] = u_cor[i];
        signals[k + 4] = corr[i].k_hat;
        signals[k + 5] = corr[i].lambda1;
        signals[k + 6] = lambda2[i];
    }
    Forward {
        s,
        tz,
        beta,
        sigma,
        u,
    }
}

/// eq. 18 (e-modification, our reading): Ŵ̇ = F_W(σ̂ Sᵀ − κ‖S‖Ŵ),
/// V̂̇ = F_V(χ (σ̂'ᵀ Ŵ S)ᵀ − κ‖S‖V̂); explicit Euler at the control rate. The
/// robust laws add the norm-ball projection of Ŵ and V̂ (Lavretsky & Wise §11.4).
#[allow(clippy::needless_range_loop)] // index form follows eq. 18 term by term
fn adapt_network(
    net: &mut EqNetwork,
    ng: NetGains,
    f: &Forward,
    chi: &[f64; INPUTS],
    dt: f64,
    robust: Option<&Robust>,
) {
    let (s, sigma) = (&f.s, &f.sigma);
    let norm_s = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    let mut back = [0.0; HIDDEN];
    for h in 0..HIDDEN {
        let ws: f64 = (0..3).map(|j| net.w[h][j] * s[j]).sum();
        back[h] = sigma[h] * (1.0 - sigma[h]) * ws;
    }
    for h in 0..HIDDEN {
        for j in 0..3 {
            let w = net.w[h][j];
            // seed 000 eq. 18 leaks a column whose surface stays at 0: flush (crate::subnormal)
            net.w[h][j] = flush_tiny(w + dt * ng.fw * (sigma[h] * s[j] - ng.kappa * norm_s * w));
        }
    }
    for (i, c) in chi.iter().enumerate() {
        for h in 0..HIDDEN {
            let v = net.v[i][h];
            // seed 000 eq. 18 leaks a row whose input stays at 0: flush (crate::subnormal)
            net.v[i][h] = flush_tiny(v + dt * ng.fv * (c * back[h] - ng.kappa * norm_s * v));
        }
    }
    if let Some(r) = robust {
        project_ball(net.w.as_flattened_mut(), r.w_max);
        project_ball(net.v.as_flattened_mut(), r.v_max);
    }
}

/// eq. 24–25: k̂̇ = F_k s T, λ̂1̇ = a (k̂ s T' ė − κΓ |s| λ̂1); λ2 follows eq. 26.
/// The robust laws add σ-modification on k̂ and project k̂ onto [0, k_max] and
/// λ̂1 onto [λ1_min, λ1_max] (Ioannou & Sun §4.6, §8.4.1).
fn adapt_corrective(
    corr: &mut [Corrective],
    gains: &[AxisGains],
    f: &Forward,
    err: &[(f64, f64); 3],
    dt: f64,
    robust: Option<&Robust>,
) {
    for i in 0..3 {
        let (_, ed) = err[i];
        let g = gains[i];
        let c = &mut corr[i];
        let (s, tz) = (f.s[i], f.tz[i]);
        // β = 1 unless the sampled-data bound acts (a product with 1.0 is exact)
        let dt_prime = f.beta[i] * (1.0 - tz * tz);
        let k_hat = c.k_hat;
        match robust {
            None => {
                c.k_hat += dt * g.fk * s * tz;
                c.lambda1 += dt
                    * g.fgamma
                    * (k_hat * s * dt_prime * ed - g.kappa_gamma * s.abs() * c.lambda1);
                // seed 000 eq. 25 leaks λ̂1 too: flush (crate::subnormal)
                c.lambda1 = flush_tiny(c.lambda1);
            }
            Some(r) => {
                let sigma = switching_sigma(r.sigma_k, k_hat, r.sigma_m0);
                let k = k_hat + dt * g.fk * sigma_leak(s * tz, sigma, k_hat);
                c.k_hat = project_interval(k, 0.0, r.k_max);
                let l1 = c.lambda1
                    + dt * g.fgamma
                        * (k_hat * s * dt_prime * ed - g.kappa_gamma * s.abs() * c.lambda1);
                c.lambda1 = project_interval(l1, r.lambda1_min, r.lambda1_max);
            }
        }
    }
}

impl DualNnSmcGains {
    /// The robust settings of (translation, rotation) at the control period `dt`
    /// with the nominal model `n`, or `None` for the paper's laws.
    fn robust(&self, dt: f64, n: &QuadParams) -> Option<(Robust, Robust)> {
        let g = self;
        if g.adaptation >= 0.5 {
            return None;
        }
        // the sampled-data bound on the corrective term's rate gain, from the
        // nominal mass and inertias and the control period (+inf when off)
        let k = if g.sampled_gain_max > 0.0 {
            g.sampled_gain_max / dt
        } else {
            f64::INFINITY
        };
        let r = |k_max, lambda2_min, lambda2_max, w_max, k_lambda1_max| Robust {
            sigma_k: g.sigma_k,
            sigma_m0: g.sigma_k_switch * k_max,
            k_max,
            lambda1_min: g.lambda1_min,
            lambda1_max: g.lambda1_max,
            lambda2_min,
            lambda2_max,
            w_max,
            v_max: g.v_max,
            k_lambda1_max,
        };
        Some((
            r(
                g.k_max_trans,
                g.lambda2_min_trans,
                g.lambda2_max_trans,
                g.w_max_trans,
                [k * n.mass; 3],
            ),
            r(
                g.k_max_rot,
                g.lambda2_min_rot,
                g.lambda2_max_rot,
                g.w_max_rot,
                [k * n.ixx, k * n.iyy, k * n.izz],
            ),
        ))
    }
}

impl CascadeLaw for DualNnSmcGains {
    type State = Learned;

    fn reset(&self, l: &mut Learned) {
        let mut rng = ChaCha8Rng::seed_from_u64(l.seed);
        l.trans = EqNetwork::random(&mut rng, self.init_weight);
        l.rot = EqNetwork::random(&mut rng, self.init_weight);
        for c in l.corrective.iter_mut() {
            c.k_hat = self.k_hat0;
            c.lambda1 = 1.0; // nominal Γ = [1, c/(ε+|e|)] (eq. 26)
        }
    }

    fn step(&self, l: &mut Learned, c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let g = self;
        let axis = g.axis();
        let robust = g.robust(dt, &c.nominal);
        let (rt, rr) = match &robust {
            Some((t, r)) => (Some(t), Some(r)),
            None => (None, None),
        };
        // translation subsystem: outputs x, y, z; inputs Ux, Uy, Uz (eq. 3)
        let mut chi_t = [0.0; INPUTS];
        let mut err_t = [(0.0, 0.0); 3];
        for i in 0..3 {
            let e = sp.pos[i] - x[i];
            let ed = sp.vel[i] - x[6 + i];
            err_t[i] = (e, ed);
            chi_t[5 * i..5 * i + 5].copy_from_slice(&[e, ed, sp.pos[i], sp.vel[i], sp.acc[i]]);
        }
        let ft = forward(
            &l.trans,
            &l.corrective[0..3],
            &axis[0..3],
            rt,
            &chi_t,
            &err_t,
            &mut c.signals[0..3 * PER_AXIS],
        );
        let mut u_xyz = ft.u;
        let mut tilt_limited = false;
        let (u_vec, yaw_eq4) = if robust.is_some() {
            // nominal feed-forward m (ẍ_d, ÿ_d, g + z̈_d) (docs/model.md#robust-default-laws): the network and
            // the corrective term only learn the rest, instead of carrying gravity
            let m = g.feedforward * c.nominal.mass;
            u_xyz[0] += m * sp.acc[0];
            u_xyz[1] += m * sp.acc[1];
            u_xyz[2] += m * (c.nominal.g + sp.acc[2]);
            let v = if g.tilt_vector >= 0.5 {
                let (v, lim) = tilt_limited_vector(u_xyz, g.tilt_vector_max);
                tilt_limited = lim;
                v
            } else {
                u_xyz
            };
            (v, if g.measured_yaw >= 0.5 { x[5] } else { sp.yaw })
        } else {
            (u_xyz, sp.yaw)
        };
        // eq. 4: thrust and attitude references, guarded (docs/model.md#virtual-control)
        let mut cmd = attitude_from_virtual(u_vec, yaw_eq4, c.common.tilt_max);
        if robust.is_some() && g.vertical_thrust >= 0.5 && cmd.thrust >= MIN_THRUST {
            // altitude priority: U1 = Uz/(cφ cθ) at the measured attitude (eq. 3
            // solved for U1). U1 = |U| gives more than Uz upward while the attitude
            // lags its reference or eq. 4 clamps it (a climb-away in a hard lean);
            // the two agree once the attitude follows its unclamped reference.
            cmd.thrust = thrust_for_vertical(u_vec[2], x[3], x[4], c.common.tilt_max);
        }
        tilt_limited |= cmd.limited;
        if robust.is_some() {
            let omega = c.common.attitude_filter_omega;
            let ratio = g.motor_filter;
            let omega = match (ratio > 0.0, c.nominal.actuator()) {
                (true, Actuator::MotorLag { tau }) => omega.min(ratio / tau),
                (true, Actuator::ThrustLag { omega_a }) => omega.min(ratio * omega_a),
                _ => omega,
            };
            c.attitude.set_bandwidth(omega);
        }
        let (eta_d, thrust) = c.attitude.targets_and_thrust(input, &cmd, u_vec[2], c.common.tilt_max);
        // rotation subsystem: outputs φ, θ, ψ; inputs U2, U3, U4
        let mut chi_r = [0.0; INPUTS];
        let mut err_r = [(0.0, 0.0); 3];
        for i in 0..3 {
            let (yd, yd1, yd2) = eta_d[i];
            let (e, ed) = axis_errors(eta_d[i], x, i);
            err_r[i] = (e, ed);
            chi_r[5 * i..5 * i + 5].copy_from_slice(&[e, ed, yd, yd1, yd2]);
        }
        let fr = forward(
            &l.rot,
            &l.corrective[3..6],
            &axis[3..6],
            rr,
            &chi_r,
            &err_r,
            &mut c.signals[3 * PER_AXIS..6 * PER_AXIS],
        );
        let u_rot = fr.u;
        // anti-windup (robust laws): no adaptation of a subsystem while the
        // nominal mixer cannot give its part of the request, nor in translation
        // while the tilt limit acts
        let (adapt_t, adapt_r) = if robust.is_some() && g.anti_windup >= 0.5 {
            // per channel: the thrust clamped stops the translation's learning,
            // torques scaled the rotation's. One flag for both deadlocked a
            // vehicle heavier than its model on the ground: a yaw turn asked
            // there scaled the torques, the thrust could not learn the weight
            // and stayed at the nominal m g, and it never took off.
            let mix = inverse_mixer(&c.nominal, &[thrust, u_rot[0], u_rot[1], u_rot[2]]);
            let thrust_clamped = (mix.wrench[0] - thrust).abs() > 1e-9 * thrust.abs().max(1.0);
            (!thrust_clamped && !tilt_limited, mix.torque_scale >= 1.0)
        } else {
            (true, true)
        };
        let ng_t = NetGains {
            fw: g.fw_trans,
            fv: g.fv_trans,
            kappa: g.kappa_trans,
        };
        let ng_r = NetGains {
            fw: g.fw_rot,
            fv: g.fv_rot,
            kappa: g.kappa_rot,
        };
        if adapt_t {
            adapt_network(&mut l.trans, ng_t, &ft, &chi_t, dt, rt);
            adapt_corrective(&mut l.corrective[0..3], &axis[0..3], &ft, &err_t, dt, rt);
        }
        if adapt_r {
            adapt_network(&mut l.rot, ng_r, &fr, &chi_r, dt, rr);
            adapt_corrective(&mut l.corrective[3..6], &axis[3..6], &fr, &err_r, dt, rr);
        }
        let (wt, vt) = l.trans.norms();
        let (wr, vr) = l.rot.norms();
        let k = 6 * PER_AXIS;
        c.signals[k..k + 7].copy_from_slice(&[wt, vt, wr, vr, u_vec[0], u_vec[1], u_vec[2]]);
        [thrust, u_rot[0], u_rot[1], u_rot[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Setpoint;
    use crate::quadrotor::QuadParams;

    fn with_seed(seed: u64) -> Box<dyn Controller> {
        let ctx = ControllerContext {
            nominal: QuadParams::default(),
            control_dt: 1e-3,
            seed,
        };
        build(&ControllerConfig::default(), &ctx)
    }

    #[test]
    fn initialisation_is_seeded_and_deterministic() {
        let a = with_seed(7);
        let b = with_seed(7);
        let c = with_seed(8);
        assert_eq!(a.save_state(), b.save_state());
        assert_ne!(a.save_state(), c.save_state());
    }

    #[test]
    fn signal_table_matches_signal_vector() {
        let c = with_seed(1);
        assert_eq!(c.signals().len(), c.signal_vars().len());
        assert_eq!(SIGNALS[1].name, "sliding_surface_x");
        assert_eq!(SIGNALS[4].name, "corrective_gain_x");
    }

    #[test]
    fn below_reference_pushes_up() {
        let mut c = with_seed(1);
        let sp = Setpoint::hover([0.0, 0.0, 1.0], 0.0);
        let x = [0.0; 12];
        let mut u = [0.0; 4];
        for k in 0..200 {
            u = c.update(&ControlInput {
                t: k as f64 * 1e-3,
                dt: 1e-3,
                setpoint: &sp,
                state: &x,
            });
        }
        // sliding surface positive, corrective gain grows, thrust grows
        assert!(c.signals()[2 * PER_AXIS + 1] > 0.0);
        assert!(c.signals()[2 * PER_AXIS + 4] > 0.0);
        assert!(u[0] > 0.5, "thrust {}", u[0]);
    }
}
