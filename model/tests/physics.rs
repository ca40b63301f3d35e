//! Physics tests of the quadrotor plant (docs/model.md#quadrotor-plant), mixer and integrator.

use rotorsim_model::integrator::rk4_step;
use rotorsim_model::quadrotor::{derivatives, inverse_mixer, ix, mixer, QuadParams, NX};
use rotorsim_model::stepper::{QuadPlant, StepStatus};

fn airborne(z: f64) -> [f64; 12] {
    let mut x = [0.0; 12];
    x[ix::Z] = z;
    x
}

#[test]
fn exact_hover_thrust_holds_the_equilibrium() {
    let p = QuadParams::default();
    let w = p.hover_omega();
    assert!(
        (w - 200.0).abs() < 0.5,
        "hover speed {w} (docs/model.md#quadrotor-plant: about 200 rad/s)"
    );
    let mut plant = QuadPlant::new(p, &airborne(2.0));
    for _ in 0..10_000 {
        assert_eq!(plant.advance(&[w; 4], &[0.0; 6], 1e-3, 1), StepStatus::Ok);
    }
    let s = plant.state();
    for (i, v) in s.iter().enumerate() {
        let expect = if i == ix::Z { 2.0 } else { 0.0 };
        assert!((v - expect).abs() < 1e-9, "state {i} drifted to {v}");
    }
}

#[test]
fn free_fall_accelerates_at_minus_g() {
    let p = QuadParams::default();
    let mut x = [0.0; NX];
    x[ix::Z] = 100.0;
    let d = derivatives(&p, &x, &[0.0; 4], &[0.0; 6]);
    assert_eq!(d[ix::VZ], -p.g);
    let mut plant = QuadPlant::new(p.clone(), &airborne(100.0));
    for _ in 0..1000 {
        plant.advance(&[0.0; 4], &[0.0; 6], 1e-3, 1);
    }
    // z = 100 - g t²/2 with a small linear drag correction after 1 s
    let s = plant.state();
    assert!((s[ix::VZ] + p.g).abs() < 2e-3 * p.g, "vz {}", s[ix::VZ]);
    assert!(
        (s[ix::Z] - (100.0 - 0.5 * p.g)).abs() < 1e-2,
        "z {}",
        s[ix::Z]
    );
}

#[test]
fn drag_opposes_motion_with_the_right_magnitude() {
    let p = QuadParams::default();
    let w = p.hover_omega();
    let mut x = [0.0; NX];
    x[ix::Z] = 5.0;
    x[ix::VX] = 2.0;
    x[ix::P] = 1.0;
    x[ix::ACT..].copy_from_slice(&[w; 4]);
    let d = derivatives(&p, &x, &[w; 4], &[0.0; 6]);
    assert!((d[ix::VX] - (-p.kftx / p.mass * 2.0)).abs() < 1e-12);
    assert!(
        d[ix::VX] < 0.0 && d[ix::VX] > -0.01,
        "order of magnitude: {}",
        d[ix::VX]
    );
    assert!(
        (d[ix::P] - (-p.kfrx / p.ixx)).abs() < 1e-12,
        "roll-rate drag {}",
        d[ix::P]
    );
}

#[test]
fn gyroscopic_term_has_the_sign_of_eq_1() {
    let p = QuadParams::default();
    // rotors 1,3 faster than 2,4: Omega_r > 0
    let (wa, wb) = (210.0, 190.0);
    let mut x = [0.0; NX];
    x[ix::Z] = 5.0;
    x[ix::Q] = 1.0; // pitch rate
    x[ix::ACT..].copy_from_slice(&[wa, wb, wa, wb]);
    let d = derivatives(&p, &x, &[wa, wb, wa, wb], &[0.0; 6]);
    let omega_r = 2.0 * (wa - wb);
    // phi_ddot contains -(Jr/Ix) Omega_r theta_dot, and -kfrx p = 0 here
    let expect = -p.jr / p.ixx * omega_r * 1.0;
    assert!((d[ix::P] - expect).abs() < 1e-9, "{} vs {expect}", d[ix::P]);
    assert!(d[ix::P] < 0.0);
    // about 0.3 rad/s² for 40 rad/s of rotor imbalance at 1 rad/s pitch rate
    assert!(expect.abs() > 0.1 && expect.abs() < 1.0);
    // theta_ddot contains +(Jr/Iy) Omega_r phi_dot
    x[ix::Q] = 0.0;
    x[ix::P] = 1.0;
    let d = derivatives(&p, &x, &[wa, wb, wa, wb], &[0.0; 6]);
    assert!(d[ix::Q] > 0.0);
}

#[test]
fn mixer_round_trips() {
    let p = QuadParams::default();
    for w in [
        [200.0, 190.0, 210.0, 205.0],
        [150.0, 250.0, 180.0, 220.0],
        [300.0; 4],
    ] {
        let w2 = w.map(|v| v * v);
        let u = mixer(&p, &w2);
        let back = inverse_mixer(&p, &u);
        assert!(!back.saturated);
        for i in 0..4 {
            assert!(
                (back.omega[i] - w[i]).abs() < 1e-9,
                "{:?} vs {w:?}",
                back.omega
            );
            assert!((back.wrench[i] - u[i]).abs() < 1e-9 * (1.0 + u[i].abs()));
        }
    }
}

#[test]
fn saturation_is_reported_and_thrust_keeps_priority() {
    let p = QuadParams::default();
    let hover_thrust = p.mass * p.g;
    // an impossible roll torque at hover thrust: torques are scaled, thrust kept
    let m = inverse_mixer(&p, &[hover_thrust, 5.0, 0.0, 0.0]);
    assert!(m.saturated);
    assert!(m.torque_scale < 1.0);
    assert!((m.wrench[0] - hover_thrust).abs() < 1e-9);
    assert!(m.wrench[1] > 0.0 && m.wrench[1] < 5.0);
    for w in m.omega {
        assert!((0.0..=p.omega_max).contains(&w));
    }
    // more thrust than four rotors give: clamped
    let m = inverse_mixer(&p, &[100.0, 0.0, 0.0, 0.0]);
    assert!(m.saturated);
    assert!((m.omega[0] - p.omega_max).abs() < 1e-9);
    // negative thrust: rotors stop
    let m = inverse_mixer(&p, &[-1.0, 0.0, 0.0, 0.0]);
    assert!(m.saturated && m.omega == [0.0; 4]);
    // a torque request of any finite size saturates in its direction (past
    // 1e305 its w^2 overflowed and the rotor speeds were NaN)
    for huge in [1e305, 1e308, f64::MAX] {
        let m = inverse_mixer(&p, &[hover_thrust, huge, 0.0, -huge]);
        let big = inverse_mixer(&p, &[hover_thrust, 1e6, 0.0, -1e6]);
        assert!(m.saturated, "{huge}");
        for (a, b) in m.omega.iter().zip(big.omega) {
            assert!(
                (a - b).abs() <= 1e-9 * p.omega_max,
                "{huge}: {:?} {:?}",
                m.omega,
                big.omega
            );
        }
    }
}

/// RK4 on the plant itself: 4th-order convergence on a smooth manoeuvre.
#[test]
fn rk4_converges_at_fourth_order_on_the_plant() {
    let p = QuadParams::default();
    let w = p.hover_omega();
    let cmd = [w * 1.02, w * 0.99, w * 1.0, w * 1.01];
    let run = |h: f64| {
        let mut x = [0.0; NX];
        x[ix::Z] = 10.0;
        x[ix::ACT..].copy_from_slice(&cmd);
        let n = (1.0 / h).round() as usize;
        for _ in 0..n {
            x = rk4_step(
                |_, s| derivatives(&p, s, &cmd, &[0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
                0.0,
                &x,
                h,
            );
        }
        x
    };
    let reference = run(1e-4);
    let err = |h: f64| {
        let x = run(h);
        (0..12)
            .map(|i| (x[i] - reference[i]).abs())
            .fold(0.0, f64::max)
    };
    let (e1, e2) = (err(0.04), err(0.02));
    let order = (e1 / e2).log2();
    assert!(
        (order - 4.0).abs() < 0.3,
        "observed order {order} (errors {e1:e}, {e2:e})"
    );
}

#[test]
fn hard_landing_is_a_crash_and_soft_contact_rests() {
    let p = QuadParams::default();
    let mut plant = QuadPlant::new(p.clone(), &airborne(5.0));
    let mut status = StepStatus::Ok;
    for _ in 0..3000 {
        status = plant.advance(&[0.0; 4], &[0.0; 6], 1e-3, 1);
        if !status.is_ok() {
            break;
        }
    }
    assert!(matches!(status, StepStatus::Crashed { impact_speed } if impact_speed > 5.0));
    let mut plant = QuadPlant::new(p, &airborne(0.0));
    for _ in 0..1000 {
        assert_eq!(
            plant.advance(&[100.0; 4], &[0.0; 6], 1e-3, 1),
            StepStatus::Ok
        );
    }
    assert!(plant.on_ground && plant.state()[ix::Z] == 0.0);
}

#[test]
fn motor_lag_follows_its_exact_solution_even_when_faster_than_the_step() {
    // a first-order motor lag much faster than the 1 ms step (kh = 5, beyond
    // RK4's stability limit of 2.78): the rotor speeds follow the exact
    // exponential and the vehicle does not blow up
    for tau in [0.0002, 0.001, 0.02] {
        let p = QuadParams {
            motor_tau: tau,
            ..Default::default()
        };
        let mut plant = QuadPlant::new(p.clone(), &airborne(2.0));
        let w0 = p.hover_omega();
        let cmd = [1.1 * w0, 0.9 * w0, 1.1 * w0, 0.9 * w0];
        for k in 1..=20 {
            assert_eq!(plant.advance(&cmd, &[0.0; 6], 1e-3, 1), StepStatus::Ok);
            let e = (-(k as f64) * 1e-3 / tau).exp();
            let w = plant.rotor_speeds();
            for i in 0..4 {
                let exact = cmd[i] + (w0 - cmd[i]) * e;
                assert!(
                    (w[i] - exact).abs() <= 1e-9 * w0,
                    "tau {tau} step {k} rotor {i}: {} vs {exact}",
                    w[i]
                );
            }
        }
        let x = plant.state();
        assert!(
            x.iter().all(|v| v.is_finite() && v.abs() < 50.0),
            "tau {tau}: {x:?}"
        );
    }
}

/// The hover linearisation with the actuator's lag: its actuator block is the
/// lag's pole (−1/τ, or −ω_a on ω²) on each rotor, its rigid-body block is the
/// rigid-body model's A, and once the lag has settled the commanded wrench acts
/// as the rigid-body model's B does: A_ra (−A_aa)⁻¹ B_a = B (to rounding). The
/// ideal actuator has no such model.
#[test]
fn the_hover_model_with_the_actuator_settles_to_the_rigid_body_model() {
    use rotorsim_model::quadrotor::{hover_jacobians, hover_jacobians_with_actuator, QuadParams};
    assert!(hover_jacobians_with_actuator(&QuadParams::default(), 0.0).is_none());
    let motor = QuadParams {
        motor_tau: 0.072,
        ..QuadParams::default()
    };
    let thrust = QuadParams {
        thrust_lag_omega: 15.0,
        ..QuadParams::default()
    };
    for (p, pole) in [(motor, -1.0 / 0.072), (thrust, -15.0)] {
        let (a12, b12) = hover_jacobians(&p, 0.3);
        let (a, b) = hover_jacobians_with_actuator(&p, 0.3).unwrap();
        assert_eq!((a.len(), a[0].len(), b.len(), b[0].len()), (16, 16, 16, 4));
        for (i, row) in a.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                let want = match (i, j) {
                    (i, j) if i < 12 && j < 12 => a12[i][j],
                    (i, j) if i >= 12 && i == j => pole,
                    (i, _) if i >= 12 => 0.0,
                    _ => continue,
                };
                assert!(
                    (x - want).abs() <= 1e-9 * (1.0 + want.abs()),
                    "A[{i}][{j}] = {x} != {want}"
                );
            }
        }
        for (i, (row, want_row)) in a.iter().zip(&b12).enumerate() {
            for (k, &want) in want_row.iter().enumerate() {
                assert_eq!(b[i][k], 0.0, "the wrench acts through the actuator only");
                let settled: f64 = (12..16).map(|j| row[j] * b[j][k] / -pole).sum();
                assert!(
                    (settled - want).abs() <= 1e-9 * (1.0 + want.abs()),
                    "B[{i}][{k}]: {settled} != {want}"
                );
            }
        }
    }
}
