//! Closed-loop tests of the dual-NN SMC and the PD baseline on the presets.
//!
//! The regression bounds guard the values measured when they were written
//! (README "Results"), with a small margin; they are not targets.

use rotorsim_model::metrics::{self, Metrics};
use rotorsim_model::scenario::{preset, RunResult, Scenario};

fn run(s: &Scenario) -> (RunResult, Metrics) {
    let mut sim = s.build().expect("preset builds");
    let r = sim.run(1, |_| {});
    let m = metrics::compute(&r.trace, s.sim.metrics_start).expect("metrics");
    (r, m)
}

fn bounded(r: &RunResult, limit: f64) {
    let t = &r.trace;
    for name in [
        "x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot",
    ] {
        let c = t.column(name).unwrap();
        let max = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(max.is_finite() && max < limit, "{name} reached {max}");
    }
}

#[test]
fn seed000_is_stable_through_disturbances_and_parameter_change() {
    let s = preset("seed000").unwrap();
    let (r, m) = run(&s);
    assert!(r.status.is_ok(), "{:?}", r.status);
    assert_eq!(r.steps, s.sim.total_steps());
    assert!(m.finite, "NaN or inf in the log");
    bounded(&r, 3.0);
    // rotor saturation < 5 % of the time after take-off (metrics window starts at 5 s)
    assert!(
        m.saturation_fraction < 0.05,
        "saturated {:.2} %",
        100.0 * m.saturation_fraction
    );
    // measured 0.0249 m RMSE, 0.0635 m max (robust default laws, Table 2 gains;
    // the paper's exact laws, adaptation = 1: 0.0296 m, 0.0555 m)
    println!(
        "seed000 position RMSE {:.4} m, max {:.4} m",
        m.position_rmse, m.position_max
    );
    assert!(
        m.position_rmse < 0.032,
        "regression: RMSE {}",
        m.position_rmse
    );
    assert!(m.position_max < 0.066, "regression: max {}", m.position_max);
    // After the +50 % change at t = 10 s, once k̂ has re-adapted (t >= 15 s), the
    // error is smaller than over the whole window: measured 0.0240 m RMSE, 0.0431 m max
    // (against 0.0249 m and 0.0635 m from t = 5 s).
    let after = metrics::compute(&r.trace, 15.0).unwrap();
    println!(
        "seed000 t >= 15 s: RMSE {:.4} m, max {:.4} m",
        after.position_rmse, after.position_max
    );
    assert!(
        after.position_max < 0.046,
        "regression: max after t = 15 s {}",
        after.position_max
    );
    assert!(
        after.position_rmse < 0.026,
        "regression: RMSE after t = 15 s {}",
        after.position_rmse
    );
}

#[test]
fn pd_on_seed000_is_reported_as_it_is() {
    // README "Results": the PD baseline has no integral action and measures
    // 60.4 cm RMSE, 85.7 cm max on seed000; guarded from both sides so that the
    // published figure cannot go stale.
    let mut s = preset("seed000").unwrap();
    s.controller.name = "pd".into();
    let (r, m) = run(&s);
    assert!(r.status.is_ok(), "{:?}", r.status);
    println!(
        "pd seed000 position RMSE {:.4} m, max {:.4} m, saturated {:.2} %",
        m.position_rmse,
        m.position_max,
        100.0 * m.saturation_fraction
    );
    assert!(
        (m.position_rmse - 0.604).abs() < 0.005,
        "pd seed000 RMSE {} (README: 60.4 cm)",
        m.position_rmse
    );
    assert!(
        (m.position_max - 0.857).abs() < 0.005,
        "pd seed000 max {} (README: 85.7 cm)",
        m.position_max
    );
    assert_eq!(m.saturation_fraction, 0.0);
}

#[test]
fn circle_rmse_after_transient_is_reported_and_guarded() {
    let s = preset("circle").unwrap();
    let (r, m) = run(&s);
    assert!(r.status.is_ok());
    // The ambition is <= 1 cm on this 1 m, 0.5 rad/s circle under the seed-000
    // disturbances; with the paper's gains it measures 2.4 cm (z carries most).
    println!(
        "circle position RMSE {:.4} m (axes {:?})",
        m.position_rmse,
        m.axes.iter().map(|a| a.rmse).collect::<Vec<_>>()
    );
    assert!(
        m.position_rmse < 0.026,
        "regression: RMSE {}",
        m.position_rmse
    );
    assert!(m.saturation_fraction < 0.05);
}

#[test]
fn tuned_variant_improves_on_the_paper_gains() {
    let (r, m) = run(&preset("seed000-tuned").unwrap());
    assert!(r.status.is_ok());
    println!("seed000-tuned position RMSE {:.4} m", m.position_rmse);
    // measured 0.0185 m (robust default laws; 0.0155 m with the paper's, adaptation = 1)
    assert!(
        m.position_rmse < 0.020,
        "regression: RMSE {}",
        m.position_rmse
    );
    assert!(m.saturation_fraction < 0.05);
}

#[test]
fn every_registered_controller_holds_a_hover() {
    for entry in rotorsim_model::REGISTRY {
        let mut s = preset("hover").unwrap();
        s.controller.name = entry.name.to_string();
        let (r, m) = run(&s);
        assert!(r.status.is_ok(), "{}: {:?}", entry.name, r.status);
        assert!(m.finite, "{}", entry.name);
        assert!(
            m.position_max < 0.1,
            "{} hover error {}",
            entry.name,
            m.position_max
        );
    }
}

#[test]
fn pd_tracks_the_figure_eight() {
    let mut s = preset("figure8").unwrap();
    s.controller.name = "pd".into();
    let (r, m) = run(&s);
    assert!(r.status.is_ok());
    // README "Results": measured 0.38 cm RMSE, 0.68 cm max.
    println!(
        "pd figure8 position RMSE {:.5} m, max {:.5} m",
        m.position_rmse, m.position_max
    );
    assert!(
        m.position_rmse < 0.0040,
        "pd figure8 RMSE {}",
        m.position_rmse
    );
    assert!(m.position_max < 0.0072, "pd figure8 max {}", m.position_max);
}

#[test]
fn same_config_gives_bit_identical_traces() {
    let mut s = preset("seed000").unwrap();
    s.sim.duration = 12.0;
    let (a, _) = run(&s);
    let (b, _) = run(&s);
    assert_eq!(a.trace.columns, b.trace.columns);
    assert!(a
        .trace
        .data
        .iter()
        .zip(&b.trace.data)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    // a different seed changes the initial weights, hence the trace
    s.sim.seed += 1;
    let (c, _) = run(&s);
    assert!(a
        .trace
        .data
        .iter()
        .zip(&c.trace.data)
        .any(|(x, y)| x.to_bits() != y.to_bits()));
}

#[test]
fn csv_has_every_internal_signal() {
    let s = preset("hover").unwrap();
    let sim = s.build().unwrap();
    let cols = sim.closed_loop.columns();
    for c in [
        "t",
        "x",
        "psi_dot",
        "x_ref",
        "phi_ref",
        "U1",
        "U4",
        "omega1",
        "saturated",
        "d_psi",
        "sliding_surface_z",
        "corrective_gain_phi",
        "u_cor_x",
        "slope_lambda2_psi",
        "norm_W_trans",
        "norm_V_rot",
    ] {
        assert!(cols.iter().any(|x| x == c), "missing column {c}");
    }
    let mut unique = cols.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), cols.len(), "duplicate column names");
}
