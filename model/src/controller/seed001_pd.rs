//! The PD baseline of seed 001 §5.1 on the seed-001 outer loop: the shared seed-001
//! attitude law ([`super::parts::seed001_family`]) with k = (kp, kd), no sliding term
//! and no network, so its error poles are the family's (s + 20)²
//! (docs/model.md#seed-001-controllers). `pd` is the repository's own cascaded PD
//! (its own outer loop); this one differs from ELM-SMC only in the attitude law.

use super::prelude::*;

use super::parts::seed001_family::{seed001_gain_table, static_member_step, InLayerLaw};

pub const NAME: &str = "seed001-pd";
pub const SUMMARY: &str =
    "PD attitude control on the seed-001 outer loop (the PD baseline of seed 001, same outer loop and error poles as ELM-SMC)";
pub const SOURCE: &str = "seed 001 baseline";
/// This controller's `[controller.<name>]` table.
pub type Gains = Seed001PdGains;

seed001_gain_table! {
    /// The seed-001 outer loop's gains and the family's attitude error poles (s + 20)².
    pub struct Seed001PdGains {
        kp_att: "1/s2" = 400.0, [0.0, 1e7], tunable, "Attitude proportional gain, all three axes (error poles (s + 20)^2)";
        kd_att: "1/s" = 40.0, [0.0, 1e5], tunable, "Attitude derivative gain, all three axes";
    }
}

/// The shared seed-001 law of these gains.
pub fn in_layer_law(g: &Seed001PdGains) -> InLayerLaw {
    InLayerLaw {
        k1: g.kp_att,
        k2: g.kd_att,
        slope: 0.0,
        eta: 0.0,
        phi: 1.0,
    }
}

const SIGNALS: &[VarSpec] = &signal_table![
    ax_cmd: "m/s2", "Commanded acceleration x (seed 001 eq. 17)";
    ay_cmd: "m/s2", "Commanded acceleration y (seed 001 eq. 17)";
];

pub fn build(cfg: &ControllerConfig, ctx: &ControllerContext) -> Box<dyn Controller> {
    Box::new(Cascade::new((NAME, SIGNALS), cfg.seed001_pd.clone(), (), cfg, ctx))
}

impl CascadeLaw for Seed001PdGains {
    type State = ();

    fn step(&self, _: &mut (), c: &mut CascadeParts, input: &ControlInput) -> [f64; 4] {
        let (u, _, acc) = static_member_step(c, input, self.outer_gains(), in_layer_law(self));
        c.signals.copy_from_slice(&acc);
        u
    }
}
