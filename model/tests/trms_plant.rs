//! TRMS plant (docs/model.md#trms): equilibrium, cross-coupling sign, no chatter at low speed.

use rotorsim_model::trms::{TrmsParams, TrmsPlant, TrmsPreset};

#[test]
fn equilibrium_pitch_matches_torque_balance() {
    // With the yaw free, the cross-reaction turns the beam and the gyroscopic term
    // shifts the balance; set Kgy = 0 and kc = 0 to test M1(τ1ss) = Mg sin ψ alone.
    let p = TrmsParams {
        kgy: 0.0,
        kc: 0.0,
        ..TrmsParams::manual()
    };
    for u1 in [0.3, 0.5, 1.0] {
        let mut plant = TrmsPlant::new(p.clone());
        for _ in 0..20000 {
            plant.step(u1, 0.0, 0.01); // 200 s
        }
        let tau1ss = p.k1 * u1 / p.t10;
        let want = (p.m1(tau1ss) / p.mg).asin();
        assert!((plant.tau1() - tau1ss).abs() < 1e-6);
        assert!(
            (plant.psi() - want).abs() < 2e-3,
            "u1 = {u1}: ψ = {} vs {want}",
            plant.psi()
        );
        assert!((p.pitch_equilibrium(u1).unwrap() - want).abs() < 1e-12);
    }
}

#[test]
fn operating_point_is_steady() {
    let p = TrmsParams::manual();
    let plant = TrmsPlant::at_operating_point(p, 0.5, 0.0);
    let d = plant.derivatives(&plant.x, 0.5, 0.0);
    // All derivatives vanish except the yaw angle (steady yaw rate).
    for (i, v) in d.iter().enumerate() {
        if i != 2 {
            assert!(v.abs() < 1e-9, "state {i}: {v}");
        }
    }
}

#[test]
fn main_rotor_step_moves_yaw_in_the_direction_set_by_kc() {
    // I2 φ̈ = … − M_R with M_R = kc (T0 s+1)/(Tp s+1) τ1: a positive u1 step gives
    // τ1 > 0, so the yaw accelerates with sign −kc.
    for preset in [TrmsPreset::Manual, TrmsPreset::PublishedTable] {
        let p = TrmsParams::preset(preset);
        let mut plant = TrmsPlant::new(p.clone());
        for _ in 0..300 {
            plant.step(1.0, 0.0, 0.01);
        }
        let expected = -p.kc.signum();
        assert_eq!(plant.phi().signum(), expected, "{preset:?}");
        assert_eq!(plant.phi_dot().signum(), expected, "{preset:?}");
    }
}

#[test]
fn inputs_are_clamped() {
    let p = TrmsParams::manual();
    let plant = TrmsPlant::new(p.clone());
    let a = plant.derivatives(&plant.x, 10.0, -10.0);
    let b = plant.derivatives(&plant.x, 2.5, -2.5);
    assert_eq!(a, b);
}

#[test]
fn no_chatter_when_sticking_at_low_speed() {
    // A tail torque below the Coulomb level B2φ: the yaw should (nearly) stick. With the
    // smoothed sign the velocity creeps monotonically, never oscillating in sign, with
    // RK4 at the default 10 ms step.
    let p = TrmsParams::manual();
    // M2 = a2 τ2² + b2 τ2 ≈ 0.5 B2φ.
    let tau2 = 0.5 * p.b2_phi / p.b2;
    let u2 = tau2 * p.t20 / p.k2;
    let mut plant = TrmsPlant::new(p.clone());
    let mut sign_changes = 0;
    let mut prev = 0.0f64;
    let mut max_rate = 0.0f64;
    for k in 0..5000 {
        plant.step(0.0, u2, 0.01);
        let w = plant.phi_dot();
        if k > 10 && w.signum() != prev.signum() && w != 0.0 && prev != 0.0 {
            sign_changes += 1;
        }
        prev = w;
        if k > 500 {
            max_rate = max_rate.max(w.abs());
        }
    }
    assert_eq!(sign_changes, 0);
    // Creep well below the smoothing velocity scale.
    assert!(max_rate < p.friction_v_eps, "creep {max_rate}");
    // And the pitch at rest with u1 = 0 stays exactly at rest.
    assert_eq!(plant.psi(), 0.0);
}
