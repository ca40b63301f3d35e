//! SMC with a back-propagation-trained neural network (baseline of seed 001 §5.1).
//!
//! ELM-SMC's law exactly (the shared seed-001 law of
//! [`super::parts::seed001_family`]: u = u_n + u_s with kᵀe, the surface s = eᵀPB
//! and the sliding term, the same gains), with the same network (same size, seed
//! and draw, β(0) = 0, seed 001 §5.1). The only difference is how the network
//! learns: every layer is trained by back-propagation (gradient descent on ½s²,
//! ∂ṡ/∂f̂ = 1): β̇ = −η_β s h (the ELM's law), ȧ_j = −η_h s β_j ∂h_j/∂a_j,
//! ḃ_j = −η_h s β_j ∂h_j/∂b_j.

use super::prelude::*;

use super::elm_smc::{lyapunov_surface_law, surface_law};
use super::parts::seed001_family::{seed001_gain_table, network_member_step, InLayerLaw, Learning, Networks};

pub const NAME: &str = "bp-nn-smc";
pub const SUMMARY: &str = "ELM-SMC's law with a back-propagation-trained RBF network (same size and initial parameters as the ELM)";
pub const SOURCE: &str = "seed 001 baseline";
/// This controller's `[controller.<name>]` table.
pub type Gains = BpNnSmcGains;

seed001_gain_table! {
    /// Gains: the SMC's, plus the ELM's network settings and learning rate.
    pub struct BpNnSmcGains {
        k1: "1/s2" = 200.0, [1e-9, 1e7], tunable, "Error-feedback gain k1 on e (same law and value as ELM-SMC)";
        k2: "1/s" = 20.0, [1e-9, 1e5], tunable, "Error-feedback gain k2 on e_dot (same as ELM-SMC)";
        q_e: "1" = 200.0, [1e-9, 1e9], fixed, "Q = diag(q_e, 1) of the Lyapunov equation giving s = e^T P B (same as ELM-SMC)";
        eta: "rad/s2" = 10.0, [0.0, 1e5], tunable, "Sliding gain eta (same as ELM-SMC)";
        boundary_layer: "rad/s" = 0.5, [1e-9, 1e4], tunable, "Boundary layer Phi of sat(s/Phi) on the normalised surface (same as ELM-SMC)";
        learning_rate: "1" = 2.0, [0.0, 1e7], tunable, "Output-weight learning rate eta_beta (same as ELM-SMC)";
        hidden_rate: "1" = 0.5, [0.0, 1e7], tunable, "Back-propagation rate eta_h of the centres and widths";
        beta_max: "rad/s2" = 200.0, [0.0, 1e7], tunable, "Projection bound on each output weight (same guard as ELM-SMC)";
        center_range: "1" = 1.0, [0.0, 100.0], fixed, "Initial RBF centres in [-c, c] (same as ELM-SMC)";
        width_min: "1" = 1.0, [1e-6, 100.0], fixed, "Initial RBF widths in [width_min, width_max] (same as ELM-SMC)";
        width_max: "1" = 3.0, [1e-6, 100.0], fixed, "Initial RBF widths (same as ELM-SMC)";
    }
    ordered { width_min <= width_max; }
}

/// The shared seed-001 law of these gains (the same as ELM-SMC's for the same gains).
pub fn in_layer_law(g: &BpNnSmcGains) -> InLayerLaw {
    lyapunov_surface_law(g.k1, g.k2, g.q_e, g.eta, g.boundary_layer)
}

const SIGNALS: &[VarSpec] = &signal_table![
    sliding_surface_phi: "rad/s", "Normalised surface e^T P B / P22, roll (as ELM-SMC)";
    sliding_surface_theta: "rad/s", "Sliding surface, pitch";
    sliding_surface_psi: "rad/s", "Sliding surface, yaw";
    f_hat_phi: "rad/s2", "BP-NN estimate f_hat, roll";
    f_hat_theta: "rad/s2", "BP-NN estimate, pitch";
    f_hat_psi: "rad/s2", "BP-NN estimate, yaw";
    bp_beta_norm_phi: "rad/s2", "Norm of the output weights, roll", adapted(beta_max * super::elm_smc::SQRT_HIDDEN);
    bp_beta_norm_theta: "rad/s2", "Norm of the output weights, pitch", adapted(beta_max * super::elm_smc::SQRT_HIDDEN);
    bp_beta_norm_psi: "rad/s2", "Norm of the output weights, yaw", adapted(beta_max * super::elm_smc::SQRT_HIDDEN);
];

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    let nets = Networks::new(ctx.seed);
    Box::new(Cascade::new((NAME, SIGNALS), cfg.bp_nn_smc.clone(), nets, cfg, ctx))
}

impl CascadeLaw for BpNnSmcGains {
    type State = Networks;

    /// The same draw as ELM-SMC's (same seed and settings).
    fn reset(&self, nets: &mut Networks) {
        nets.reset(self.center_range, self.width_min, self.width_max);
    }

    fn step(&self, nets: &mut Networks, c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let learn = Learning::new(self.learning_rate, self.hidden_rate, self.beta_max);
        let w = nets.surface_weights(self.k1, self.k2, self.q_e);
        let law = surface_law(self.k1, self.k2, w, self.eta, self.boundary_layer);
        network_member_step(nets, c, input, self.outer_gains(), (law, learn))
    }
}
