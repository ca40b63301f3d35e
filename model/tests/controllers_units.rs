//! Unit checks of the pieces of the seed-001/002 controllers.

use nalgebra::DMatrix;
use rotorsim_model::controller::lqr::{bryson, hover_linearisation, LqrGains};
use rotorsim_model::controller::parts::lyapunov::{companion2, lyapunov_residual, solve_lyapunov};
use rotorsim_model::controller::parts::observer::HighGainObserver;
use rotorsim_model::controller::parts::riccati::{care_residual, lqr_gain};
use rotorsim_model::controller::parts::robust_adaptive::{euclidean_norm, project_ball};
use rotorsim_model::controller::{self, ControllerConfig, ControllerContext, Setpoint};
use rotorsim_model::quadrotor::QuadParams;
use rotorsim_model::quantizer::{HysteresisQuantizer, QuantizerConfig, WrenchQuantizer};
use rotorsim_model::scenario::preset;

/// Every eigenvalue of the symmetric `m` is positive.
fn positive_definite(m: &DMatrix<f64>) -> bool {
    m.clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .all(|&l| l > 0.0)
}

fn ctx() -> ControllerContext {
    ControllerContext {
        nominal: QuadParams::default(),
        control_dt: 1e-3,
        seed: 1,
    }
}

#[test]
fn elm_lyapunov_solution_satisfies_the_equation() {
    let g = rotorsim_model::controller::elm_smc::ElmSmcGains::default();
    let a = companion2(g.k1, g.k2);
    let q = DMatrix::from_row_slice(2, 2, &[g.q_e, 0.0, 0.0, 1.0]);
    let p = solve_lyapunov(&a, &q).unwrap();
    // AᵀP + PA = −Q
    assert!(
        lyapunov_residual(&a, &p, &q) < 1e-9 * p.norm(),
        "{}",
        lyapunov_residual(&a, &p, &q)
    );
    assert!(positive_definite(&p));
    // the surface the controller uses is eᵀPB = P12 e + P22 ė, of slope
    // P12/P22 = k2 q_e/(q_e + k1) (10 by design, docs/model.md#seed-001-controllers)
    let (p12, p22) = rotorsim_model::controller::elm_smc::surface_weights(g.k1, g.k2, g.q_e);
    assert!((p12 - p[(0, 1)]).abs() < 1e-15 && (p22 - p[(1, 1)]).abs() < 1e-15);
    assert!((p12 / p22 - g.k2 * g.q_e / (g.q_e + g.k1)).abs() < 1e-9);
    assert!((p12 / p22 - 10.0).abs() < 1e-9);
}

#[test]
fn lqr_gain_satisfies_the_riccati_equation() {
    let p = QuadParams::default();
    let (a, b) = hover_linearisation(&p);
    let (q, r) = bryson(&LqrGains::default());
    let (k, pm) = lqr_gain(&a, &b, &q, &r).unwrap();
    let res = care_residual(&a, &b, &q, &r, &pm);
    assert!(
        res < 1e-8 * pm.norm(),
        "CARE residual {res} vs |P| {}",
        pm.norm()
    );
    assert!((&pm - pm.transpose()).norm() < 1e-9 * pm.norm());
    assert!(positive_definite(&pm));
    // K = R⁻¹BᵀP and A − BK is Hurwitz
    let k2 = r.clone().try_inverse().unwrap() * b.transpose() * &pm;
    assert!((&k - k2).norm() < 1e-12 * k.norm());
    let ac = &a - &b * &k;
    let ev = ac.complex_eigenvalues();
    assert!(ev.iter().all(|l| l.re < -1e-3), "{ev}");
}

#[test]
fn elm_hidden_layer_stays_fixed_and_bp_hidden_layer_trains() {
    let mut cfg = ControllerConfig::default();
    let sp = Setpoint::hover([0.0, 0.0, 1.0], 0.0);
    let mut state = [0.0; 12];
    state[2] = 1.0;
    state[3] = 0.2; // roll error drives the adaptation
    state[9] = 0.5;
    cfg.name = "elm-smc".into();
    let mut elm = rotorsim_model::controller::elm_smc::controller(&cfg, &ctx());
    let hidden0 = elm.state.hidden.clone();
    use rotorsim_model::Controller;
    for k in 0..500 {
        elm.update(&controller::ControlInput {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            setpoint: &sp,
            state: &state,
        });
    }
    assert_eq!(
        elm.state.hidden, hidden0,
        "ELM hidden nodes must never be trained"
    );
    assert!(
        elm.state.beta[0].iter().any(|b| *b != 0.0),
        "output weights adapt"
    );
    // the same seed gives the same random hidden layer; BP starts from it and trains it
    cfg.name = "bp-nn-smc".into();
    let mut bp = controller::build(&cfg, &ctx()).unwrap();
    let bytes0 = bp.save_state();
    for k in 0..500 {
        bp.update(&controller::ControlInput {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            setpoint: &sp,
            state: &state,
        });
    }
    let fresh = rotorsim_model::controller::elm_smc::draw_hidden(1.0, 1.0, 3.0, 1);
    assert_eq!(fresh, hidden0, "ELM and BP-NN share the initial draw");
    // BP's own hidden layer: read it from the saved state (bincode of the struct).
    let before = bp_hidden(&bytes0);
    let after = bp_hidden(&bp.save_state());
    assert_eq!(before, hidden0, "BP starts from the ELM draw");
    // The roll network (index 0) is driven by the roll error; its centres and
    // widths have moved under back-propagation (hidden_rate 0.5).
    let moved = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let dc = moved(&after[0].centers, &before[0].centers);
    let dw = moved(&after[0].widths, &before[0].widths);
    println!("BP roll network after 500 steps: centres moved {dc:.3e}, widths moved {dw:.3e}");
    assert!(dc > 1e-6, "BP centres did not train ({dc})");
    assert!(dw > 1e-6, "BP widths did not train ({dw})");
    assert!(after
        .iter()
        .all(|l| l.centers.iter().chain(&l.widths).all(|v| v.is_finite())));
}

/// The leading fields of BP-NN-SMC's `save_state` (bincode of its gains, then its
/// networks, in declaration order), enough to read its hidden layers.
fn bp_hidden(bytes: &[u8]) -> Vec<rotorsim_model::controller::parts::rbf::RbfLayer> {
    use rotorsim_model::controller::bp_nn_smc::BpNnSmcGains;
    use rotorsim_model::controller::parts::rbf::RbfLayer;
    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct Prefix {
        gains: BpNnSmcGains,
        seed: u64,
        hidden: Vec<RbfLayer>,
    }
    let p: Prefix = bincode::deserialize(bytes).expect("BpNnSmc state layout");
    assert_eq!(p.seed, 1);
    p.hidden
}

#[test]
fn high_gain_observer_converges_from_a_wrong_start() {
    let mut o = HighGainObserver::new(0.02);
    let dt = 1e-3;
    // the vehicle moves at 1 m/s from x = 2; the observer starts at rest
    let mut err: f64 = 0.0;
    for k in 0..2000 {
        let t = k as f64 * dt;
        let (_, v) = o.update(2.0 + t, 0.0, dt);
        if t > 0.5 {
            err = err.max((v - 1.0).abs());
        }
    }
    assert!(err < 1e-3, "{err}");
}

#[test]
fn quantizer_block_is_odd_and_levelled_per_channel() {
    let cfg = QuantizerConfig::default();
    let (mut a, mut b) = (WrenchQuantizer::new(&cfg), WrenchQuantizer::new(&cfg));
    for k in 0..1000 {
        let s = (k as f64 * 0.01).sin();
        let u = [4.8 + s, 0.01 * s, -0.02 * s, 0.001 * s];
        let ya = a.apply(&u);
        let yb = b.apply(&u.map(|v| -v));
        assert_eq!(ya, yb.map(|v| -v));
    }
    let mut q = HysteresisQuantizer::new(cfg.a[0], cfg.rho);
    let y = q.apply(4.77);
    assert!((y - 4.77).abs() <= q.delta() * 4.77);
}

#[test]
fn controllers_are_deterministic_and_state_round_trips() {
    for name in controller::names() {
        let mut s = preset("seed001-circle").unwrap();
        s.controller.name = name.into();
        s.sim.duration = 2.0;
        s.sim.metrics_start = 0.5;
        let a = s.build().unwrap().run(1, |_| {}).trace;
        let b = s.build().unwrap().run(1, |_| {}).trace;
        assert_eq!(a.data, b.data, "{name} not deterministic");
        // save/load mid-run continues identically: a second copy, reset and then
        // restored from the saved bytes, replaces the controller of a second run at
        // t = 0.7 s; both runs then step 1300 more periods and must agree bit for bit.
        let mut sim = s.build().unwrap();
        let mut twin = s.build().unwrap();
        for _ in 0..700 {
            sim.step();
            twin.step();
        }
        let bytes = sim.closed_loop.controller.save_state();
        let mut c2 = sim.closed_loop.controller.boxed_clone();
        c2.init();
        assert_ne!(c2.save_state(), bytes, "{name}: init resets the state");
        c2.load_state(&bytes).unwrap();
        assert_eq!(c2.save_state(), bytes, "{name}");
        twin.closed_loop.controller = c2;
        for k in 0..1300 {
            sim.step();
            twin.step();
            let (a, b) = (&sim.closed_loop.last, &twin.closed_loop.last);
            assert_eq!(a.u_request, b.u_request, "{name}: step {k} after restore");
            assert_eq!(
                sim.closed_loop.controller.signals(),
                twin.closed_loop.controller.signals(),
                "{name}: step {k}"
            );
            assert_eq!(
                sim.closed_loop.plant.state(),
                twin.closed_loop.plant.state()
            );
        }
    }
}

#[test]
fn lqr_closed_loop_poles_are_twelve_and_stable() {
    let ev = rotorsim_model::controller::lqr::closed_loop_poles(
        &QuadParams::default(),
        &LqrGains::default(),
    );
    assert_eq!(ev.len(), 12);
    assert!(ev.iter().all(|(re, _)| *re < 0.0), "{ev:?}");
}

/// The projection of the robust laws (Lavretsky & Wise 11.4) acts on weights
/// whose squares overflow: it scales them onto the ball, where the plain sum of
/// squares (inf) made the scale factor 0 and zeroed them.
#[test]
fn the_weight_projection_holds_for_weights_whose_squares_overflow() {
    let mut w = [3e200, -4e200, 0.0];
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs();
    assert!(close(euclidean_norm(&w), 5e200), "{}", euclidean_norm(&w));
    let before = project_ball(&mut w, 10.0);
    assert!(close(before, 5e200));
    assert!((euclidean_norm(&w) - 10.0).abs() < 1e-12, "{w:?}");
    assert!(
        (w[0] - 6.0).abs() < 1e-12 && (w[1] + 8.0).abs() < 1e-12,
        "{w:?}"
    );
    // below the overflow the norm is the plain one, bit for bit
    let small = [0.1, 0.2, 0.3];
    let plain = small.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert_eq!(euclidean_norm(&small).to_bits(), plain.to_bits());
    // an infinite weight stays non-finite (the run then reports it)
    assert!(!euclidean_norm(&[f64::INFINITY, 1.0]).is_finite());
}
