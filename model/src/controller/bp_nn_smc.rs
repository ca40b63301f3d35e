//! SMC with a back-propagation-trained neural network (baseline of seed 001 §5.1).
//!
//! The standard SMC of [`super::smc`] plus a compensation f̂ = βᵀh(x) from an RBF
//! network of the same size and the same initial parameters as ELM-SMC's (same
//! seed, same draw, β(0) = 0, seed 001 §5.1). Unlike the ELM, every layer is
//! trained by back-propagation (gradient descent on ½s², ∂ṡ/∂f̂ = 1):
//!   β̇ = −η_β s h,  ȧ_j = −η_h s β_j ∂h_j/∂a_j,  ḃ_j = −η_h s β_j ∂h_j/∂b_j.
//!   u = (1/b)(−f̂ + ÿ_ref + λ ė + η sat(s/Φ)),  s = ė + λ e.

use super::prelude::*;

use super::elm_smc::{draw_hidden, network_input, HIDDEN};
use super::parts::position_loop::{sat, seed001_outer, AttitudeShaper};
use super::parts::rbf::RbfLayer;

pub const NAME: &str = "bp-nn-smc";
pub const SUMMARY: &str = "SMC with a back-propagation-trained RBF network (same size and initial parameters as the ELM)";
pub const SOURCE: &str = "seed 001 baseline";
/// This controller's `[controller.<name>]` table.
pub type Gains = BpNnSmcGains;

param_table! {
    /// Gains: the SMC's, plus the ELM's network settings and learning rate.
    pub struct BpNnSmcGains {
        kp_xy: "1/s2" = 4.0, [0.0, 1e6], tunable, "Position PD proportional gain (seed 001 eq. 17)";
        kd_xy: "1/s" = 4.0, [0.0, 1e6], tunable, "Position PD derivative gain (seed 001 eq. 17)";
        c1_z: "1/s" = 3.0, [0.0, 1e4], tunable, "Altitude backstepping gain c1 (seed 001 eq. 21)";
        c2_z: "1/s" = 3.0, [0.0, 1e4], tunable, "Altitude backstepping gain c2 (seed 001 eq. 21)";
        lambda: "1/s" = 20.0, [0.0, 1e5], tunable, "Sliding surface slope lambda, s = e_dot + lambda e";
        eta: "rad/s2" = 10.0, [0.0, 1e5], tunable, "Sliding gain eta";
        boundary_layer: "rad/s" = 0.5, [1e-9, 1e4], tunable, "Boundary layer Phi of sat(s/Phi)";
        learning_rate: "1" = 2.0, [0.0, 1e7], tunable, "Output-weight learning rate eta_beta (same as ELM-SMC)";
        hidden_rate: "1" = 0.5, [0.0, 1e7], tunable, "Back-propagation rate eta_h of the centres and widths";
        beta_max: "rad/s2" = 200.0, [0.0, 1e7], tunable, "Projection bound on each output weight (same guard as ELM-SMC)";
        center_range: "1" = 1.0, [0.0, 100.0], fixed, "Initial RBF centres in [-c, c] (same as ELM-SMC)";
        width_min: "1" = 1.0, [1e-6, 100.0], fixed, "Initial RBF widths in [width_min, width_max] (same as ELM-SMC)";
        width_max: "1" = 3.0, [1e-6, 100.0], fixed, "Initial RBF widths (same as ELM-SMC)";
    }
}

const SIGNALS: &[VarSpec] = &[
    VarSpec::signal(
        "sliding_surface_phi",
        "rad/s",
        "Sliding surface s = e_dot + lambda e, roll",
    ),
    VarSpec::signal("sliding_surface_theta", "rad/s", "Sliding surface, pitch"),
    VarSpec::signal("sliding_surface_psi", "rad/s", "Sliding surface, yaw"),
    VarSpec::signal("f_hat_phi", "rad/s2", "BP-NN estimate f_hat, roll"),
    VarSpec::signal("f_hat_theta", "rad/s2", "BP-NN estimate, pitch"),
    VarSpec::signal("f_hat_psi", "rad/s2", "BP-NN estimate, yaw"),
    VarSpec::adapted(
        "bp_beta_norm_phi",
        "rad/s2",
        "Norm of the output weights, roll",
        Some(("beta_max", super::elm_smc::SQRT_HIDDEN)),
    ),
    VarSpec::adapted(
        "bp_beta_norm_theta",
        "rad/s2",
        "Norm of the output weights, pitch",
        Some(("beta_max", super::elm_smc::SQRT_HIDDEN)),
    ),
    VarSpec::adapted(
        "bp_beta_norm_psi",
        "rad/s2",
        "Norm of the output weights, yaw",
        Some(("beta_max", super::elm_smc::SQRT_HIDDEN)),
    ),
];

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BpNnSmc {
    gains: BpNnSmcGains,
    common: CommonSettings,
    nominal: QuadParams,
    seed: u64,
    pub hidden: Vec<RbfLayer>,
    pub beta: Vec<Vec<f64>>,
    attitude: AttitudeShaper,
    signals: Vec<f64>,
}

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    let mut c = BpNnSmc {
        gains: cfg.bp_nn_smc.clone(),
        common: cfg.common(),
        nominal: ctx.nominal.clone(),
        seed: ctx.seed,
        hidden: Vec::new(),
        beta: Vec::new(),
        attitude: AttitudeShaper::new(cfg.attitude_filter_omega),
        signals: vec![0.0; SIGNALS.len()],
    };
    c.init();
    Box::new(c)
}

impl Controller for BpNnSmc {
    fn name(&self) -> &'static str {
        NAME
    }

    fn init(&mut self) {
        let g = &self.gains;
        self.hidden = draw_hidden(g.center_range, g.width_min, g.width_max, self.seed);
        self.beta = vec![vec![0.0; HIDDEN]; 3];
        self.attitude.reset();
        self.signals = vec![0.0; SIGNALS.len()];
    }

    fn update(&mut self, input: &ControlInput) -> [f64; 4] {
        let (sp, x, dt) = (input.setpoint, input.state, input.dt);
        let g = self.gains.clone();
        let p = &self.nominal;
        let outer = seed001_outer(
            sp,
            x,
            g.kp_xy,
            g.kd_xy,
            g.c1_z,
            g.c2_z,
            self.common.tilt_max,
            p,
        );
        let (eta, thrust_override) = self.attitude.targets(sp, outer.phi_d, outer.theta_d, dt);
        let inertia = [p.ixx, p.iyy, p.izz];
        let mut tau = [0.0; 3];
        let mut h = [0.0; HIDDEN];
        for i in 0..3 {
            let (yd, yd1, yd2) = eta[i];
            let e = if i == 2 {
                wrap_angle(yd - x[3 + i])
            } else {
                yd - x[3 + i]
            };
            let e_dot = yd1 - x[9 + i];
            let s = e_dot + g.lambda * e;
            let xin = network_input(e, e_dot, x[9 + i], yd2);
            self.hidden[i].eval(&xin, &mut h);
            let f_hat: f64 = h.iter().zip(self.beta[i].iter()).map(|(a, b)| a * b).sum();
            tau[i] =
                inertia[i] * (-f_hat + yd2 + g.lambda * e_dot + g.eta * sat(s, g.boundary_layer));
            // back-propagation of ½s² through the hidden layer, then the output layer
            // ∂ṡ/∂f̂ = +1, so the error signal of ½s² at the output is s
            self.hidden[i].backprop(&xin, &h, &self.beta[i], s, dt * g.hidden_rate, 0.05);
            for (b, hj) in self.beta[i].iter_mut().zip(h.iter()) {
                *b = (*b - dt * g.learning_rate * hj * s).clamp(-g.beta_max, g.beta_max);
            }
            let norm = self.beta[i].iter().map(|b| b * b).sum::<f64>().sqrt();
            self.signals[i] = s;
            self.signals[3 + i] = f_hat;
            self.signals[6 + i] = norm;
        }
        [
            thrust_override.unwrap_or(outer.thrust),
            tau[0],
            tau[1],
            tau[2],
        ]
    }

    controller_common!(signals, BpNnSmcGains);
}
