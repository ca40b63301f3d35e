//! The seed-001 family shares one structure (docs/model.md#seed-001-controllers):
//! the same outer loop and the same in-layer attitude error dynamics. The poles are
//! computed from each member's default gains by its own `in_layer_law`.

use rotorsim_model::controller::parts::seed001_family::InLayerLaw;
use rotorsim_model::controller::{bp_nn_smc, elm_smc, seed001_pd, smc};

fn members() -> Vec<(&'static str, InLayerLaw)> {
    vec![
        (
            elm_smc::NAME,
            elm_smc::in_layer_law(&elm_smc::ElmSmcGains::default()),
        ),
        (smc::NAME, smc::in_layer_law(&smc::SmcGains::default())),
        (
            bp_nn_smc::NAME,
            bp_nn_smc::in_layer_law(&bp_nn_smc::BpNnSmcGains::default()),
        ),
        (
            seed001_pd::NAME,
            seed001_pd::in_layer_law(&seed001_pd::Seed001PdGains::default()),
        ),
    ]
}

#[test]
fn in_layer_closed_loop_poles_are_equal_across_the_family() {
    let all = members();
    let (name0, law0) = all[0];
    let p0 = law0.in_layer_poles();
    println!("{name0}: in-layer poles {p0:?}");
    assert!(p0.iter().all(|(re, _)| *re < 0.0), "{name0} poles {p0:?}");
    for (name, law) in &all[1..] {
        let p = law.in_layer_poles();
        println!("{name}: in-layer poles {p:?}");
        for (a, b) in p.iter().zip(p0.iter()) {
            assert!(
                (a.0 - b.0).abs() < 1e-6 * b.0.abs() && (a.1 - b.1).abs() < 1e-6 * b.0.abs(),
                "{name} poles {p:?} differ from {name0} {p0:?}"
            );
        }
    }
}

#[test]
fn elm_and_bp_share_the_law_and_the_outer_loop() {
    let e = elm_smc::ElmSmcGains::default();
    let b = bp_nn_smc::BpNnSmcGains::default();
    assert_eq!(
        elm_smc::in_layer_law(&e),
        bp_nn_smc::in_layer_law(&b),
        "ELM and BP-NN differ only in how the network learns"
    );
    assert_eq!(e.learning_rate, b.learning_rate);
    let s = smc::SmcGains::default();
    let p = seed001_pd::Seed001PdGains::default();
    for (kp, kd, c1, c2) in [
        (b.kp_xy, b.kd_xy, b.c1_z, b.c2_z),
        (s.kp_xy, s.kd_xy, s.c1_z, s.c2_z),
        (p.kp_xy, p.kd_xy, p.c1_z, p.c2_z),
    ] {
        assert_eq!((kp, kd, c1, c2), (e.kp_xy, e.kd_xy, e.c1_z, e.c2_z));
    }
}

/// The networks keep the last Lyapunov solve; a gain tuned at run time is solved
/// again, and every answer is the fresh solve's, bit for bit.
#[test]
fn cached_surface_weights_follow_tuned_gains() {
    use rotorsim_model::controller::elm_smc::surface_weights;
    use rotorsim_model::controller::parts::seed001_family::Networks;
    let mut nets = Networks::new(1);
    for (k1, k2, q_e) in [
        (200.0, 20.0, 200.0),
        (200.0, 20.0, 200.0),
        (100.0, 20.0, 200.0),
        (100.0, 15.0, 200.0),
        (100.0, 15.0, 50.0),
        (200.0, 20.0, 200.0),
    ] {
        let (a, b) = nets.surface_weights(k1, k2, q_e);
        let (c, d) = surface_weights(k1, k2, q_e);
        assert_eq!(
            (a.to_bits(), b.to_bits()),
            (c.to_bits(), d.to_bits()),
            "k = ({k1}, {k2}), q_e = {q_e}"
        );
    }
}
