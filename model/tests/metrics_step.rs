//! Settling time and overshoot (docs/model.md#metrics) against the closed-form step response of
//! a second-order system, y(t) = 1 − e^{−ζω t}/√(1−ζ²) · sin(ω_d t + acos ζ).
//! Its overshoot is exp(−ζπ/√(1−ζ²)); the extrema of the error lie at t_k = kπ/ω_d
//! with |e(t_k)| = e^{−ζω t_k}, so the 2 % settling time is the one crossing of
//! |e| = 0.02 after the last extremum above the band (found here by bisection).

use rotorsim_model::metrics::{self, Trace};

fn response(zeta: f64, omega: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    1.0 - (-zeta * omega * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + zeta.acos()).sin()
}

/// The exact 2 % settling time of the unit step response.
fn settling_time(zeta: f64, omega: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let band: f64 = 0.02;
    // last extremum whose |e| = e^{-ζω kπ/ω_d} exceeds the band
    let k = ((-band.ln()) * wd / (zeta * omega * std::f64::consts::PI)).floor();
    let (mut a, mut b) = (
        k * std::f64::consts::PI / wd,
        (k + 1.0) * std::f64::consts::PI / wd,
    );
    let err = |t: f64| (1.0 - response(zeta, omega, t)).abs() - band;
    assert!(err(a) > 0.0 && err(b) < 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if err(m) > 0.0 {
            a = m
        } else {
            b = m
        }
    }
    0.5 * (a + b)
}

fn trace(zeta: f64, omega: f64, dt: f64, n: usize) -> Trace {
    let mut tr = Trace::new(vec!["t".into(), "z".into(), "z_ref".into()]);
    for i in 0..n {
        let t = i as f64 * dt;
        // the reference steps from 0 to 1 at the first sample after t = 0
        let r = if i == 0 { 0.0 } else { 1.0 };
        tr.push(&[t, response(zeta, omega, t), r]);
    }
    tr
}

#[test]
fn settling_time_and_overshoot_of_a_second_order_step() {
    let dt = 1e-3;
    for (zeta, omega) in [(0.2, 5.0), (0.5, 2.0), (0.7, 10.0)] {
        let m = metrics::compute(&trace(zeta, omega, dt, 20_000), 0.0).unwrap();
        let z = m.axes.iter().find(|a| a.axis == "z").unwrap();
        let os = 100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        let ts = settling_time(zeta, omega);
        let got_os = z
            .overshoot_pct
            .expect("step-like reference has an overshoot");
        let got_ts = z.settling_time.expect("settles");
        println!(
            "zeta {zeta} omega {omega}: overshoot {got_os:.6} % (exact {os:.6} %), settling {got_ts:.4} s (exact {ts:.6} s)"
        );
        // the sampled peak lies within dt/2 of t = π/ω_d, where dy/dt = 0: O(dt²)
        assert!((got_os - os).abs() < 1e-3, "overshoot {got_os} vs {os}");
        // the metric reports the first sample after the last excursion beyond the band
        assert!(
            got_ts >= ts && got_ts - ts <= dt + 1e-12,
            "settling {got_ts} vs {ts}"
        );
    }
}

#[test]
fn an_overdamped_response_has_no_overshoot() {
    // ζ = 1 limit: y = 1 − (1 + ωt) e^{−ωt}, never beyond 1; 2 % settling at
    // (1 + ωt) e^{−ωt} = 0.02, i.e. ωt = 5.8335 (bisection below).
    let omega = 4.0;
    let dt = 1e-3;
    let mut tr = Trace::new(vec!["t".into(), "x".into(), "x_ref".into()]);
    for i in 0..10_000 {
        let t = i as f64 * dt;
        let y = 1.0 - (1.0 + omega * t) * (-omega * t).exp();
        tr.push(&[t, y, if i == 0 { 0.0 } else { 1.0 }]);
    }
    let m = metrics::compute(&tr, 0.0).unwrap();
    let x = &m.axes[0];
    assert_eq!(x.overshoot_pct, Some(0.0));
    let (mut a, mut b) = (1.0f64, 10.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if (1.0 + mid) * (-mid).exp() > 0.02 {
            a = mid
        } else {
            b = mid
        }
    }
    let ts = 0.5 * (a + b) / omega;
    let got = x.settling_time.unwrap();
    assert!(got >= ts && got - ts <= dt + 1e-12, "{got} vs {ts}");
}
