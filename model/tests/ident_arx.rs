//! ARX least squares (docs/model.md#identification, seed 003 ch. 4): recovery of a known system.

use rotorsim_model::ident::arx::{arx_fit, arx_order_search, ArxOrder, OrderSearch};
use rotorsim_model::ident::signals::{add_noise_snr, prbs, white_noise};
use rotorsim_model::ident::tf::DiscreteTf;
use rotorsim_model::ident::validate::{fit_percent, residual_autocorr};

/// A(q) = 1 − 1.5 q⁻¹ + 0.7 q⁻², B(q) = q⁻¹ (1 + 0.5 q⁻¹).
const A: [f64; 2] = [-1.5, 0.7];
const B: [f64; 2] = [1.0, 0.5];

fn simulate(u: &[f64], e: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; u.len()];
    for k in 2..u.len() {
        y[k] = -A[0] * y[k - 1] - A[1] * y[k - 2] + B[0] * u[k - 1] + B[1] * u[k - 2] + e[k];
    }
    y
}

/// The structure of the simulated system.
const TRUE_ORDER: ArxOrder = ArxOrder {
    na: 2,
    nb: 2,
    nk: 1,
};

#[test]
fn noiseless_arx_recovers_coefficients() {
    let u = white_noise(400, 1.0, 0.0, 7);
    let y = simulate(&u, &vec![0.0; 400]);
    let m = arx_fit(&u, &y, TRUE_ORDER, 0.1).unwrap();
    for (a, t) in m.a.iter().zip(A) {
        assert!((a - t).abs() < 1e-6, "{a} vs {t}");
    }
    for (b, t) in m.b.iter().zip(B) {
        assert!((b - t).abs() < 1e-6, "{b} vs {t}");
    }
    // Free run reproduces the data.
    assert!(fit_percent(&y, &m.simulate(&u, &y[..2])) > 99.999);
    // Order search on noiseless data finds the true structure's loss ≈ 0 and a model
    // at least as good.
    let (best, _) = arx_order_search(&u, &y, 0.1, &OrderSearch::default()).unwrap();
    assert!(best.loss < 1e-20);
    assert!(fit_percent(&y, &best.simulate(&u, &y[..best.order.start()])) > 99.99);
}

#[test]
fn arx_with_equation_noise_within_tolerance() {
    // White equation error (the ARX noise model): LS is consistent; with N = 2000 and
    // σ_e = 0.1 the coefficients are within 0.05.
    let n = 2000;
    let u = prbs(n, 10, 1, 1.0, 0.0, 3);
    let e = white_noise(n, 0.1, 0.0, 4);
    let y = simulate(&u, &e);
    let m = arx_fit(&u, &y, TRUE_ORDER, 0.1).unwrap();
    for (x, t) in m.a.iter().chain(&m.b).zip(A.iter().chain(&B)) {
        assert!((x - t).abs() < 0.05, "{x} vs {t}");
    }
    // The residuals are white: at most 2 of 25 lags outside the 99 % band.
    let r = residual_autocorr(&m.residuals(&u, &y), 25);
    assert!(r.n_outside <= 2, "{r:?}");
}

#[test]
fn arx_under_output_noise_is_biased_but_close() {
    // Output noise (25 dB) makes the equation error coloured: LS is biased (docs/model.md#identification);
    // the tolerance stated here is 0.15 on each coefficient.
    let n = 2000;
    let u = prbs(n, 10, 2, 1.0, 0.0, 5);
    let y = simulate(&u, &vec![0.0; n]);
    let (yn, _) = add_noise_snr(&y, 25.0, 6);
    let m = arx_fit(&u, &yn, TRUE_ORDER, 0.1).unwrap();
    for (x, t) in m.a.iter().chain(&m.b).zip(A.iter().chain(&B)) {
        assert!((x - t).abs() < 0.15, "{x} vs {t}");
    }
}

#[test]
fn transfer_function_poles_zeros_and_tustin() {
    let tf = DiscreteTf::from_arx(&A, &B, 1, 0.1);
    assert_eq!(tf.den, vec![1.0, -1.5, 0.7]);
    assert_eq!(tf.num, vec![0.0, 1.0, 0.5]);
    let p = tf.poles();
    // z² − 1.5 z + 0.7: z = 0.75 ± j 0.3708
    assert!(p
        .iter()
        .all(|z| (z.re - 0.75).abs() < 1e-12 && (z.im.abs() - 0.3708).abs() < 1e-4));
    let z = tf.zeros();
    assert_eq!(z.len(), 1);
    assert!((z[0].re + 0.5).abs() < 1e-12);
    // DC gain preserved by Tustin; step response converges to the DC gain.
    let c = tf.to_continuous_tustin();
    assert!((c.dc_gain() - tf.dc_gain()).abs() < 1e-9);
    let s = tf.step_response(400);
    assert!((s[399] - tf.dc_gain()).abs() < 1e-6);
    // Tustin poles map back: z = (1 + sT/2)/(1 − sT/2).
    for sp in c.poles() {
        let h = nalgebra::Complex::new(0.05, 0.0);
        let one = nalgebra::Complex::new(1.0, 0.0);
        let zb = (one + sp * h) / (one - sp * h);
        assert!(p.iter().any(|pz| (pz - zb).norm() < 1e-8));
    }
    // Bode at low frequency equals the DC gain.
    let b = tf.bode(1e-4, 10);
    assert!((b[0].mag_db - 20.0 * tf.dc_gain().abs().log10()).abs() < 1e-3);
}

/// An unstable system identified exactly: the ARX model is flagged `unstable` (its
/// free run follows the growing data, so it has a fit) and never wins the verdict.
#[test]
fn an_unstable_model_is_flagged_and_not_ranked() {
    use rotorsim_model::ident::siso::{identify_siso, SisoConfig, SisoData, SisoRecords};
    use rotorsim_model::ident::validate::{Detrend, ModelStatus};
    let record = |seed: u64| {
        let u = white_noise(300, 1.0, 0.0, seed);
        let mut y = vec![0.0; u.len()];
        for k in 1..u.len() {
            y[k] = 1.01 * y[k - 1] + u[k - 1];
        }
        (u, y)
    };
    let (u_est, y_est) = record(1);
    let (u_val, y_val) = record(2);
    let data = SisoData {
        name: "unstable".into(),
        input_name: "u".into(),
        output_name: "y".into(),
        ts: 0.1,
        records: SisoRecords {
            u_est,
            y_est,
            y_est_true: None,
            u_val,
            y_val,
            y_val_true: None,
        },
        detrend_u: Detrend::None,
        detrend_y: Detrend::None,
        true_step: None,
        step_amplitude: 1.0,
        integrating: false,
    };
    let mut cfg = SisoConfig::default();
    cfg.order_search.na_max = 2;
    cfg.order_search.nb_max = 2;
    cfg.narx_tanh.hidden_candidates = vec![1];
    cfg.narx_tanh.restarts = 1;
    let r = identify_siso(&data, &cfg).unwrap();
    assert!(
        r.arx.max_pole_modulus > 1.005,
        "pole {}",
        r.arx.max_pole_modulus
    );
    assert_eq!(r.arx.status, ModelStatus::Unstable);
    assert!(
        r.arx.fit_val_pct > 90.0,
        "its fit is measured: {}",
        r.arx.fit_val_pct
    );
    assert_ne!(r.best_method, "arx");
    assert!(r.verdict.contains("unstable"), "{}", r.verdict);
    assert!(!r.verdict.contains("does NOT beat ARX on"), "{}", r.verdict);
}

#[test]
fn a_free_run_that_leaves_the_data_has_diverged() {
    use rotorsim_model::ident::validate::diverged;
    let y: Vec<f64> = (0..100).map(|k| (k as f64 * 0.1).sin()).collect();
    assert!(!diverged(&y, &y));
    let mut far = y.clone();
    far[50] = 1e3;
    assert!(diverged(&y, &far));
    far[50] = f64::NAN;
    assert!(diverged(&y, &far));
    let near: Vec<f64> = y.iter().map(|v| 3.0 * v).collect();
    assert!(!diverged(&y, &near), "a poor fit is not a diverged run");
}

/// On noise-free data every order at or above the true one fits to rounding,
/// and ln V of the rounding errors picked the largest (na = 6, nb = 4, with a
/// cancelling pole at z = 1 that then failed the stability check). The loss
/// floor makes those orders tie, and the penalty picks the true one: with a
/// white input and with a slow piecewise-constant one.
#[test]
fn noiseless_order_search_picks_the_true_order() {
    let n = 2100;
    let slow: Vec<f64> = prbs(n / 20, 10, 1, 1.0, 0.0, 9)
        .iter()
        .flat_map(|&v| std::iter::repeat_n(v, 20))
        .collect();
    for (name, u) in [
        ("white", white_noise(n, 1.0, 0.0, 7)),
        ("held 20 samples", slow),
    ] {
        let y = simulate(&u, &vec![0.0; u.len()]);
        let (best, table) = arx_order_search(&u, &y, 0.1, &OrderSearch::default()).unwrap();
        let mut sorted = table.clone();
        sorted.sort_by(|a, b| a.criterion.total_cmp(&b.criterion));
        assert_eq!(best.order, TRUE_ORDER, "{name}: {:#?}", &sorted[..6]);
    }
}
