//! ELM-assisted sliding-mode control (seed 001, docs/model.md#seed-001-controllers).
//!
//! Outer loop: PD position control with small-angle inversion and backstepping
//! altitude ([`super::position_loop::seed001_outer`], seed 001 eq. 17–21).
//! Inner loop per attitude axis, ẍ = f + b u + d with b = 1/I known:
//!   u = u_n + u_s,  u_n = (1/b)(−f̂ + ÿ_ref + kᵀe)            (eq. 23, 26)
//!   f̂ = h(x)ᵀβ, RBF hidden layer random and frozen (ELM, eq. 3, 27)
//!   β̇ = −γ h eᵀPB, AᵀP + PA = −Q for the companion matrix A of k (eq. 35, 37)
//!   u_s = (1/b) η sat(s/Φ), s = eᵀPB                          (eq. 39, sat for sign)
//! with e = [y_ref − y, ẏ_ref − ẏ]; with this sign of e the law reads +η sat and
//! −γ h s (V = ½eᵀPe + β̃ᵀβ̃/(2γ) gives V̇ = −½eᵀQe − s(ε + η sat) ≤ 0).

use super::prelude::*;

use super::parts::seed001_family::{seed001_gain_table, network_member_step, InLayerLaw, Learning, Networks};
// the network parts of the family, where ELM-SMC's users have found them
pub use super::parts::seed001_family::{draw_hidden, network_input, surface_weights, HIDDEN, INPUTS, SQRT_HIDDEN};

pub const NAME: &str = "elm-smc";
pub const SUMMARY: &str = "ELM-assisted SMC: PD position, backstepping altitude, RBF-ELM attitude with Lyapunov-adapted output weights";
pub const SOURCE: &str = "seed 001 (docs/model.md#seed-001-controllers)";
/// This controller's `[controller.<name>]` table.
pub type Gains = ElmSmcGains;

seed001_gain_table! {
    /// Seed 001's numeric gains were lost in extraction; these follow one design
    /// rule shared by all seed-001 controllers (docs/results.md): position poles
    /// 2 rad/s, altitude 3 rad/s, in-layer attitude error poles at 20 rad/s (double):
    /// ë + (k2 + η/Φ) ė + (k1 + c η/Φ) e = 0 with c = P12/P22 = k2 q_e/(q_e + k1) = 10
    /// gives (s + 20)² for k = (200, 20), η/Φ = 20 (docs/model.md#seed-001-controllers).
    pub struct ElmSmcGains {
        k1: "1/s2" = 200.0, [1e-9, 1e7], tunable, "Error-feedback gain k1 on e (seed 001 eq. 23-24); with the sliding term's in-layer share the error poles are (s + 20)^2";
        k2: "1/s" = 20.0, [1e-9, 1e5], tunable, "Error-feedback gain k2 on e_dot (seed 001 eq. 23-24)";
        q_e: "1" = 200.0, [1e-9, 1e9], fixed, "Q = diag(q_e, 1) of A^T P + P A = -Q (seed 001 eq. 35); 200 puts s = e^T P B on e_dot + 10 e";
        learning_rate: "1" = 2.0, [0.0, 1e7], tunable, "gamma P22: output-weight learning rate on the normalised surface s/P22 (seed 001 eq. 37); adaptation ~10x slower than the error poles";
        eta: "rad/s2" = 10.0, [0.0, 1e5], tunable, "Sliding gain eta >= disturbance bound D (seed 001 eq. 39)";
        boundary_layer: "rad/s" = 0.5, [1e-9, 1e4], tunable, "Boundary layer Phi of sat(s/Phi) on the normalised surface (seed 001 §4.3)";
        beta_max: "rad/s2" = 200.0, [0.0, 1e7], tunable, "Projection bound on each output weight (engineering guard, not in seed 001)";
        center_range: "1" = 1.0, [0.0, 100.0], fixed, "RBF centres drawn in [-c, c] on the normalised inputs (seed 001 §5.1; interval lost, ours)";
        width_min: "1" = 1.0, [1e-6, 100.0], fixed, "RBF impact factors drawn in [width_min, width_max] (seed 001 §5.1)";
        width_max: "1" = 3.0, [1e-6, 100.0], fixed, "RBF impact factors drawn in [width_min, width_max] (seed 001 §5.1)";
    }
    ordered { width_min <= width_max; }
}


/// The shared seed-001 law of these gains (docs/model.md#seed-001-controllers): kᵀe,
/// the surface slope P12/P22 of s = eᵀPB and the sliding term.
pub fn in_layer_law(g: &ElmSmcGains) -> InLayerLaw {
    lyapunov_surface_law(g.k1, g.k2, g.q_e, g.eta, g.boundary_layer)
}

/// The law of ELM-SMC and BP-NN-SMC from its gains: kᵀe = k1 e + k2 ė, the surface
/// s = eᵀPB normalised by P22 (P of A^T P + P A = -diag(q_e, 1), seed 001 eq. 35 and
/// 39) and the sliding term η sat(s/Φ).
pub fn lyapunov_surface_law(k1: f64, k2: f64, q_e: f64, eta: f64, phi: f64) -> InLayerLaw {
    surface_law(k1, k2, surface_weights(k1, k2, q_e), eta, phi)
}

/// [`lyapunov_surface_law`] from the surface weights (P12, P22) already solved.
pub fn surface_law(k1: f64, k2: f64, (p12, p22): (f64, f64), eta: f64, phi: f64) -> InLayerLaw {
    InLayerLaw {
        k1,
        k2,
        slope: p12 / p22,
        eta,
        phi,
    }
}


const SIGNALS: &[VarSpec] = &signal_table![
    sliding_surface_phi: "rad/s", "Normalised surface e^T P B / P22, roll (seed 001 eq. 39)";
    sliding_surface_theta: "rad/s", "Normalised surface e^T P B / P22, pitch";
    sliding_surface_psi: "rad/s", "Normalised surface e^T P B / P22, yaw";
    f_hat_phi: "rad/s2", "ELM estimate f_hat = h^T beta, roll (seed 001 eq. 27)";
    f_hat_theta: "rad/s2", "ELM estimate, pitch";
    f_hat_psi: "rad/s2", "ELM estimate, yaw";
    elm_beta_norm_phi: "rad/s2", "Norm of the ELM output weights beta, roll (seed 001 Fig. 6)", adapted(beta_max * SQRT_HIDDEN);
    elm_beta_norm_theta: "rad/s2", "Norm of the ELM output weights, pitch", adapted(beta_max * SQRT_HIDDEN);
    elm_beta_norm_psi: "rad/s2", "Norm of the ELM output weights, yaw", adapted(beta_max * SQRT_HIDDEN);
    lyapunov_P12: "1", "P12 of the Lyapunov solution (seed 001 eq. 35)";
    lyapunov_P22: "1", "P22 of the Lyapunov solution (seed 001 eq. 35)";
];


/// ELM-SMC: the seed-001 cascade with frozen random hidden layers.
pub type ElmSmc = Cascade<ElmSmcGains>;

/// ELM-SMC for `cfg` and `ctx` (the hidden layers are drawn from `ctx.seed`).
pub fn controller(cfg: &ControllerConfig, ctx: &ControllerContext) -> ElmSmc {
    let nets = Networks::new(ctx.seed);
    Cascade::new((NAME, SIGNALS), cfg.elm_smc.clone(), nets, cfg, ctx)
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(controller(cfg, ctx))
}

impl CascadeLaw for ElmSmcGains {
    type State = Networks;

    fn reset(&self, nets: &mut Networks) {
        nets.reset(self.center_range, self.width_min, self.width_max);
    }

    fn step(&self, nets: &mut Networks, c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        // the ELM's hidden layer is frozen: no hidden-layer learning rate
        let learn = Learning::new(self.learning_rate, 0.0, self.beta_max);
        let w = nets.surface_weights(self.k1, self.k2, self.q_e);
        let law = surface_law(self.k1, self.k2, w, self.eta, self.boundary_layer);
        let u = network_member_step(nets, c, input, self.outer_gains(), (law, learn));
        (c.signals[9], c.signals[10]) = w;
        u
    }
}
