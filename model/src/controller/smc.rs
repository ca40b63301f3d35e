//! Standard sliding-mode control with a boundary layer (baseline of seed 001 §5.1).
//!
//! Same outer loop as ELM-SMC (seed 001 eq. 17–21). Per attitude axis, with
//! e = y_ref − y and the surface s = ė + λ e:
//!   u = (1/b)(ÿ_ref + λ ė + η sat(s/Φ)),  b = 1/I
//! so ṡ = −η sat(s/Φ) − (f + d): inside the layer ë = −(λ + η/Φ) ė − λ(η/Φ) e.
//! It is the shared seed-001 law ([`super::parts::seed001_family`]) with k = (0, λ),
//! c = λ and no network; λ = 20, η/Φ = 20 give the family's in-layer poles (s + 20)².

use super::prelude::*;

use super::parts::seed001_family::{seed001_gain_table, static_member_step, InLayerLaw};

pub const NAME: &str = "smc";
pub const SUMMARY: &str = "Standard sliding-mode attitude control with a boundary layer (seed-001 outer loop)";
pub const SOURCE: &str = "seed 001 baseline";
/// This controller's `[controller.<name>]` table.
pub type Gains = SmcGains;

seed001_gain_table! {
    /// Standard SMC gains (seed 001's values lost; same design rule as ELM-SMC).
    pub struct SmcGains {
        lambda: "1/s" = 20.0, [0.0, 1e5], tunable, "Sliding surface slope lambda, s = e_dot + lambda e";
        eta: "rad/s2" = 10.0, [0.0, 1e5], tunable, "Sliding gain eta >= disturbance bound D";
        boundary_layer: "rad/s" = 0.5, [1e-9, 1e4], tunable, "Boundary layer Phi of sat(s/Phi)";
    }
}

/// The shared seed-001 law of these gains: u = (1/b)(ÿ_ref + λ ė + η sat(s/Φ)).
pub fn in_layer_law(g: &SmcGains) -> InLayerLaw {
    InLayerLaw {
        k1: 0.0,
        k2: g.lambda,
        slope: g.lambda,
        eta: g.eta,
        phi: g.boundary_layer,
    }
}

const SIGNALS: &[VarSpec] = &signal_table![
    sliding_surface_phi: "rad/s", "Sliding surface s = e_dot + lambda e, roll";
    sliding_surface_theta: "rad/s", "Sliding surface, pitch";
    sliding_surface_psi: "rad/s", "Sliding surface, yaw";
];

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Cascade::new((NAME, SIGNALS), cfg.smc.clone(), (), cfg, ctx))
}

impl CascadeLaw for SmcGains {
    type State = ();

    fn step(&self, _: &mut (), c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (u, surfaces, _) = static_member_step(c, input, self.outer_gains(), in_layer_law(self));
        c.signals.copy_from_slice(&surfaces);
        u
    }
}
