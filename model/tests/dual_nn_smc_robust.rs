//! The dual-NN SMC's robust default laws (docs/model.md#robust-default-laws): hour-long flights, actuator
//! lags, hard references, ringing, chattering and tracking; and the paper's exact
//! laws as a named variant that still reproduces the seed-000 result bit for bit.
//!
//! Release build (`cargo test --release`): the 1 h flights are 3.6 M steps each,
//! metrics only. Each bound sits just outside the figure measured when it was
//! written; the figure is in the comment next to it. `report` (ignored) prints them:
//! `cargo test --release -p rotorsim-model --test dual_nn_smc_robust -- --ignored --nocapture report`.

use rotorsim_model::controller::dual_nn_smc::DualNnSmcGains;
use rotorsim_model::endurance::{
    coarse_rate, dual_nn, fast_circle, fly, motor_lag, paper, quality, robust, waypoint_route,
    Flight,
};
use rotorsim_model::metrics;
use rotorsim_model::params::ParamTable;
use rotorsim_model::reference::Reference;
use rotorsim_model::scenario::preset;

const HOUR: f64 = 3600.0;

fn assert_flies(what: &str, f: &Flight, rmse_max: f64) {
    assert!(f.ok, "{what}: {} at t = {:.1} s: {f:?}", f.status, f.t_end);
    assert!(f.rmse <= rmse_max, "{what}: RMSE {} > {rmse_max}", f.rmse);
    // bounded adaptation: the projections' bounds (Table of gains defaults)
    let g = DualNnSmcGains::default();
    assert!(
        f.k_trans <= g.k_max_trans && f.k_rot <= g.k_max_rot,
        "{what}: {f:?}"
    );
    assert!(
        f.lambda1.0 >= g.lambda1_min && f.lambda1.1 <= g.lambda1_max,
        "{what}: {f:?}"
    );
    assert!(
        f.norm_w <= g.w_max_trans.max(g.w_max_rot) && f.norm_v <= g.v_max,
        "{what}: {f:?}"
    );
}

#[test]
fn paper_variant_reproduces_the_seed000_result_bit_for_bit() {
    let mut s = dual_nn("seed000", 40.0, paper);
    s.sim.log_every = 1;
    let r = s.build().unwrap().run(1, |_| {});
    let m = metrics::compute(&r.trace, s.sim.metrics_start).unwrap();
    // the figures of the paper's laws before the robust laws were added
    // (`rotorsim simulate`, trace.csv sha256 caa825d7…5b35)
    assert_eq!(m.position_rmse.to_bits(), 0.029565617609970517f64.to_bits());
    assert_eq!(m.axes[0].rmse.to_bits(), 0.012767948169936854f64.to_bits());
    assert_eq!(
        m.axes[2].max_abs.to_bits(),
        0.04261741803863228f64.to_bits()
    );
}

#[test]
fn paper_variant_drifts_and_crashes_on_a_long_circle() {
    // k̂̇ = F_k s T is never negative: k̂ grows until the loop rings and crashes
    let f = fly(&dual_nn("circle", 300.0, paper));
    assert_eq!(f.status, "crashed", "{f:?}");
    assert!(f.t_end > 200.0 && f.t_end < 240.0, "{f:?}"); // measured 220.7 s
}

#[test]
fn seed000_tracks_without_ringing_or_chattering() {
    let q = quality(&dual_nn("seed000", 40.0, robust));
    assert!(q.rmse <= 0.026, "{q:?}"); // measured 0.0246 m (paper laws: 0.0296 m)
    assert!(q.ringing <= 0.0012, "{q:?}"); // measured 0.00086 rad (paper laws: 0.0853 rad)
                                           // chattering within 5x of LQR's (1.24e-3, 1.28e-3), the smoothest of the
                                           // classic baselines; the smoothest controller overall is se3-geometric
                                           // (1.19e-3 on U3: the dual-NN SMC is 4.8x it, as docs/results.md says)
    let mut lqr = preset("seed000").unwrap();
    lqr.controller.name = "lqr".into();
    let best = quality(&lqr).chattering;
    // measured 3.5e-3 and 5.7e-3 (paper laws: 0.69, 0.70)
    assert!(q.chattering[0] <= 5.0 * best[0], "U2 {q:?} lqr {best:?}");
    assert!(q.chattering[1] <= 5.0 * best[1], "U3 {q:?} lqr {best:?}");
    let p = quality(&dual_nn("seed000", 40.0, paper));
    assert!(p.ringing > 0.05, "the paper's laws ring: {p:?}");
}

#[test]
fn one_hour_flights_stay_bounded() {
    // measured (RMSE m, max k̂ x/y/z N): seed000 0.0185, 27.7; circle 0.0124, 6.9;
    // figure8 0.0007, 2.9; hover 0.0002, 2.3; waypoints 0.0012, 5.2. Max λ̂1 1.12,
    // ‖Ŵ‖ 0.99, ‖V̂‖ 0.40, k̂ roll/pitch/yaw 1.0 N m (the projection bound). With
    // a fixed σ (before the switching σ) figure8 0.0033, hover 0.0016, waypoints
    // 0.0034 m, and the rotor commands travelled 0.13-0.14 hover speeds per
    // second on seed000, circle and figure8: the error came back in bursts as
    // k̂ leaked; now 0.00-0.02.
    let cases = [
        ("seed000", dual_nn("seed000", HOUR, robust), 0.020),
        ("circle", dual_nn("circle", HOUR, robust), 0.014),
        ("figure8", dual_nn("figure8", HOUR, robust), 0.001),
        ("hover", dual_nn("hover", HOUR, robust), 0.0005),
        ("waypoints", waypoint_route(HOUR), 0.0015),
    ];
    let flights: Vec<Flight> = std::thread::scope(|sc| {
        let h: Vec<_> = cases.iter().map(|(_, s, _)| sc.spawn(|| fly(s))).collect();
        h.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for ((name, _, bound), f) in cases.iter().zip(&flights) {
        assert_flies(&format!("{name} 1 h"), f, *bound);
        assert!((f.t_end - HOUR).abs() < 1e-6);
        assert!(f.rotor_travel <= 0.06, "{name} 1 h: the rotors work: {f:?}");
    }
}

#[test]
fn motor_lags_up_to_50_ms_and_the_qball_lag_fly() {
    // measured RMSE 0.0131, 0.0131, 0.0130, 0.0129, 0.0127 m
    for tau in [0.0, 0.01, 0.02, 0.035, 0.05] {
        assert_flies(
            &format!("motor lag {tau}"),
            &fly(&motor_lag(tau, 60.0)),
            0.015,
        );
    }
    // measured 0.0041 m
    let f = fly(&dual_nn("seed002-position", 60.0, robust));
    assert_flies("seed002-position", &f, 0.006);
}

#[test]
fn waypoint_route_and_fast_circle_fly() {
    // measured 0.0122 m
    assert_flies("waypoints", &fly(&waypoint_route(40.0)), 0.016);
    // 3 m/s: measured RMSE 0.0143 m, max 0.051 m (other controllers, `rotorsim
    // simulate`: 0.19-0.30 m RMSE, max 0.47-0.69 m)
    let f = fly(&fast_circle(40.0));
    assert_flies("fast circle", &f, 0.017);
    assert!(f.max_err <= 0.06, "{f:?}");
}

#[test]
fn coarse_control_rates_fly_with_the_sampled_data_bound() {
    // 100 and 50 Hz (the bridge's lowest --rate), 60 s, every step logged.
    // measured (RMSE m, no health warning): seed000 0.0232, 0.0233; circle
    // 0.0131, 0.0130; figure8 0.0054, 0.0056
    for (name, bound) in [("seed000", 0.026), ("circle", 0.015), ("figure8", 0.007)] {
        for dt in [0.01, 0.02] {
            let mut s = dual_nn(name, 60.0, robust);
            s.sim.control_dt = dt;
            s.sim.log_every = 1;
            assert_flies(&format!("{name} at control_dt {dt}"), &fly(&s), bound);
        }
    }
    // without the bound k̂ at its projection bound flips roll and pitch every
    // period: figure8 at 50 Hz crashed at 11.2 s, circle at 20.0 s
    let mut s = coarse_rate(60.0);
    s.controller.dual_nn_smc.sampled_gain_max = 0.0;
    let f = fly(&s);
    assert_eq!(f.status, "crashed", "{f:?}");
}

#[test]
fn a_long_hover_that_nothing_excites_keeps_its_feedback() {
    // a 2 m move on the perfect-model `hover` preset, then 570 s of hover with
    // nothing to excite the adaptation. A fixed σ leaks k̂ towards 0, and the
    // corrective term is the loop's feedback: measured, max error over 30–600 s
    // 14 mm in bursts (the first, 9.3 mm in z, at about 60 s, k̂_z 2.4 → about
    // 0.7 N). Switching σ
    // keeps what k̂ learned below a tenth of its bound: 2.8e-14 m.
    let hover = |switch: f64| {
        let mut s = dual_nn("hover", 600.0, |g| g.sigma_k_switch = switch);
        s.sim.initial_position = [0.0, 0.0, 1.0];
        s.reference = Reference::Hover {
            position: [2.0, 0.0, 1.0],
            yaw: 0.0,
        };
        s.sim.metrics_start = 30.0;
        fly(&s)
    };
    let f = hover(DualNnSmcGains::default().sigma_k_switch);
    assert_flies("hover after a 2 m move", &f, 1e-9);
    assert!(f.max_err < 1e-9, "{f:?}");
    let fixed = hover(0.0);
    assert!(fixed.ok && fixed.max_err > 5e-3, "{fixed:?}");
}

/// Apply `name=value,...` gain overrides (for exploring; see `tune`).
fn apply_overrides(g: &mut DualNnSmcGains, spec: &str) {
    for kv in spec.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').expect("name=value");
        let i = DualNnSmcGains::index_of(k.trim()).unwrap_or_else(|| panic!("no gain {k}"));
        g.set_checked(i, v.trim().parse().unwrap(), "dual-nn-smc")
            .unwrap();
    }
}

fn show(what: &str, f: &Flight) {
    println!(
        "{what:<28} {:<10} t_end={:7.1} rmse={:.4} max={:.3} k_trans={:.2} k_rot={:.4} l1=[{:.3},{:.3}] |W|={:.3} |V|={:.3}",
        f.status, f.t_end, f.rmse, f.max_err, f.k_trans, f.k_rot, f.lambda1.0, f.lambda1.1, f.norm_w, f.norm_v
    );
}

/// Prints the figures behind the bounds; `GAINS="sigma_k=0.001,..."` changes the
/// gains of every run, `LONG=600` the length of the long runs (default 1 h).
#[test]
#[ignore = "prints the figures the bounds above were set from"]
fn report() {
    let spec = std::env::var("GAINS").unwrap_or_default();
    let tw = |g: &mut DualNnSmcGains| apply_overrides(g, &spec);
    for (name, q) in [
        ("robust", quality(&dual_nn("seed000", 40.0, tw))),
        ("paper", quality(&dual_nn("seed000", 40.0, paper))),
    ] {
        println!(
            "{name} seed000: ringing {:.5} rad, rmse {:.4} m, chattering U2 {:.4} U3 {:.4}",
            q.ringing, q.rmse, q.chattering[0], q.chattering[1]
        );
    }
    let long: f64 = std::env::var("LONG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(HOUR);
    let mut cases = vec![];
    for tau in [0.0, 0.01, 0.02, 0.035, 0.05] {
        cases.push(motor_lag(tau, 60.0));
    }
    cases.push(dual_nn("seed002-position", 60.0, robust));
    cases.push(waypoint_route(40.0));
    cases.push(fast_circle(40.0));
    for name in ["seed000", "circle", "figure8", "hover"] {
        cases.push(dual_nn(name, long, robust));
    }
    cases.push(waypoint_route(long));
    for s in cases.iter_mut() {
        apply_overrides(&mut s.controller.dual_nn_smc, &spec);
        let what = format!("{} {}", s.name, s.sim.duration);
        show(&what, &fly(s));
    }
}
