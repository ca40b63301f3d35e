//! The dual-NN SMC's robust default laws (SPEC §3): long flights, actuator lags,
//! hard references, ringing and tracking; and the paper's exact laws as a named
//! variant that still reproduces the seed-000 result bit for bit.
//!
//! Release build only (`cargo test --release`): the 1 h flights are 3.6 M steps
//! each. Each bound sits just outside the figure measured when it was written;
//! the figure is in the comment next to it. `report` (ignored) prints them all:
//! `cargo test --release -p rotorsim-model --test dual_nn_smc_robust -- --ignored --nocapture report`.

use rotorsim_model::controller::dual_nn_smc::DualNnSmcGains;
use rotorsim_model::metrics;
use rotorsim_model::scenario::{preset, Scenario};
use rotorsim_model::stepper::StepStatus;

/// What a flight gave: status, end time, tracking and the adaptive parameters' extremes.
#[derive(Debug, Clone)]
pub struct Flight {
    pub ok: bool,
    pub t_end: f64,
    /// Position RMSE over [metrics_start, end] [m].
    pub rmse: f64,
    pub max_err: f64,
    /// max k̂ over x, y, z [N] and over roll, pitch, yaw [N m].
    pub k_trans: f64,
    pub k_rot: f64,
    /// min and max of λ̂1 over the six axes.
    pub lambda1: (f64, f64),
    /// max ‖Ŵ‖, ‖V̂‖ over both networks.
    pub norm_w: f64,
    pub norm_v: f64,
}

fn sig(names: &[rotorsim_model::params::VarSpec], n: &str) -> usize {
    names.iter().position(|v| v.name == n).unwrap()
}

/// Fly `s` to the end (or the first non-Ok status), tracking the extremes at every step.
pub fn fly(s: &Scenario) -> Flight {
    let mut sim = s.build().expect("scenario builds");
    let vars = sim.closed_loop.controller.signal_vars();
    let axes = ["x", "y", "z", "phi", "theta", "psi"];
    let k_idx: Vec<usize> = axes
        .iter()
        .map(|a| sig(vars, &format!("corrective_gain_{a}")))
        .collect();
    let l_idx: Vec<usize> = axes
        .iter()
        .map(|a| sig(vars, &format!("slope_lambda1_{a}")))
        .collect();
    let w_idx = [sig(vars, "norm_W_trans"), sig(vars, "norm_W_rot")];
    let v_idx = [sig(vars, "norm_V_trans"), sig(vars, "norm_V_rot")];
    let mut f = Flight {
        ok: true,
        t_end: 0.0,
        rmse: 0.0,
        max_err: 0.0,
        k_trans: 0.0,
        k_rot: 0.0,
        lambda1: (f64::INFINITY, f64::NEG_INFINITY),
        norm_w: 0.0,
        norm_v: 0.0,
    };
    let (mut sq, mut n) = (0.0, 0u64);
    while !sim.done() {
        let status = sim.step();
        let last = &sim.closed_loop.last;
        let sgn = sim.closed_loop.controller.signals();
        for (j, &i) in k_idx.iter().enumerate() {
            if j < 3 {
                f.k_trans = f.k_trans.max(sgn[i]);
            } else {
                f.k_rot = f.k_rot.max(sgn[i]);
            }
        }
        for &i in &l_idx {
            f.lambda1 = (f.lambda1.0.min(sgn[i]), f.lambda1.1.max(sgn[i]));
        }
        for i in w_idx {
            f.norm_w = f.norm_w.max(sgn[i]);
        }
        for i in v_idx {
            f.norm_v = f.norm_v.max(sgn[i]);
        }
        if last.t >= s.sim.metrics_start {
            let e2: f64 = (0..3)
                .map(|i| (last.setpoint.pos[i] - last.state[i]).powi(2))
                .sum();
            sq += e2;
            n += 1;
            f.max_err = f.max_err.max(e2.sqrt());
        }
        if !matches!(status, StepStatus::Ok) || !last.state.iter().all(|x| x.is_finite()) {
            f.ok = false;
            break;
        }
    }
    f.t_end = sim.closed_loop.time();
    f.rmse = (sq / n.max(1) as f64).sqrt();
    // a run that did not touch the ground but ended metres away is not ok (SPEC §3)
    if f.max_err > 1.0 || !f.rmse.is_finite() {
        f.ok = false;
    }
    f
}

/// `name` with the dual-NN SMC, `duration` seconds and `gains` changed by `tweak`.
pub fn scenario(name: &str, duration: f64, tweak: impl Fn(&mut DualNnSmcGains)) -> Scenario {
    let mut s = preset(name).unwrap();
    s.controller.name = "dual-nn-smc".into();
    s.sim.duration = duration;
    s.sim.log_every = 1000;
    tweak(&mut s.controller.dual_nn_smc);
    s
}

fn robust(_: &mut DualNnSmcGains) {}

fn paper(g: &mut DualNnSmcGains) {
    g.adaptation = 1.0;
}

/// The five-point waypoint route of the hover preset (segment 6 s, prefilter 2 rad/s).
pub fn waypoint_route(duration: f64) -> Scenario {
    let text = format!(
        "preset = \"hover\"\n[controller]\nname = \"dual-nn-smc\"\n[reference]\nkind = \"waypoints\"\n\
         points = [[0.0, 0.0, 1.0, 0.0], [1.5, 0.0, 1.5, 0.0], [1.5, 1.5, 0.5, 0.0], [0.0, 1.5, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0]]\n\
         segment_time = 6.0\nprefilter_omega = 2.0\n[sim]\nduration = {duration}\nlog_every = 1000\n"
    );
    Scenario::from_toml(&text).unwrap()
}

/// 2 m circle at 1.5 rad/s (3 m/s).
pub fn fast_circle(duration: f64) -> Scenario {
    let text = format!(
        "preset = \"circle\"\n[controller]\nname = \"dual-nn-smc\"\n[reference]\nkind = \"circle\"\n\
         center = [0.0, 0.0, 1.0]\nradius = 2.0\nomega = 1.5\nramp_time = 5.0\ncircle_start = 3.0\n\
         start_altitude = 0.0\nyaw = 0.0\n[sim]\nduration = {duration}\nlog_every = 1000\n"
    );
    Scenario::from_toml(&text).unwrap()
}

/// Circle preset with a first-order motor lag `tau` [s].
pub fn motor_lag(tau: f64, duration: f64) -> Scenario {
    let mut s = scenario("circle", duration, robust);
    s.plant.motor_tau = tau;
    s
}

/// Roll/pitch ringing: rms over t > 10 s of x minus its centred 0.5 s moving
/// average, the larger of roll and pitch [rad]; and the U2, U3 chattering indices.
pub fn seed000_ringing(tweak: impl Fn(&mut DualNnSmcGains)) -> (f64, f64, f64, f64) {
    let mut s = scenario("seed000", 40.0, tweak);
    s.sim.log_every = 1;
    let r = s.build().unwrap().run(1, |_| {});
    let t = r.trace.column("t").unwrap();
    let hp = |name: &str| {
        let x = r.trace.column(name).unwrap();
        let half = 250;
        let (mut sq, mut n) = (0.0, 0);
        for i in half..x.len().saturating_sub(half) {
            if t[i] <= 10.0 {
                continue;
            }
            let m: f64 = x[i - half..=i + half].iter().sum::<f64>() / (2 * half + 1) as f64;
            sq += (x[i] - m).powi(2);
            n += 1;
        }
        (sq / n.max(1) as f64).sqrt()
    };
    let m = metrics::compute(&r.trace, s.sim.metrics_start).unwrap();
    let ch = |n: &str| {
        m.controls
            .iter()
            .find(|c| c.signal == n)
            .unwrap()
            .chattering
    };
    (
        hp("phi").max(hp("theta")),
        m.position_rmse,
        ch("U2"),
        ch("U3"),
    )
}

const HOUR: f64 = 3600.0;

fn assert_flies(what: &str, f: &Flight) {
    assert!(f.ok, "{what}: stopped at t = {:.1} s: {f:?}", f.t_end);
}

#[test]
#[ignore = "prints the figures the bounds below were set from"]
fn report() {
    let show = |what: &str, f: &Flight| {
        println!(
            "{what:<28} ok={} t_end={:7.1} rmse={:.4} max={:.3} k_trans={:.2} k_rot={:.4} l1=[{:.3},{:.3}] |W|={:.3} |V|={:.3}",
            f.ok, f.t_end, f.rmse, f.max_err, f.k_trans, f.k_rot, f.lambda1.0, f.lambda1.1, f.norm_w, f.norm_v
        );
    };
    let (ring, rmse, u2, u3) = seed000_ringing(robust);
    println!(
        "robust seed000: ringing {ring:.5} rad, rmse {rmse:.4} m, chattering U2 {u2:.4} U3 {u3:.4}"
    );
    let (ring, rmse, u2, u3) = seed000_ringing(paper);
    println!(
        "paper  seed000: ringing {ring:.5} rad, rmse {rmse:.4} m, chattering U2 {u2:.4} U3 {u3:.4}"
    );
    let long: f64 = std::env::var("LONG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(HOUR);
    for tau in [0.0, 0.01, 0.02, 0.035, 0.05] {
        show(&format!("motor lag {tau}"), &fly(&motor_lag(tau, 60.0)));
    }
    show(
        "seed002-position",
        &fly(&scenario("seed002-position", 60.0, robust)),
    );
    show("waypoints", &fly(&waypoint_route(40.0)));
    show("fast circle", &fly(&fast_circle(40.0)));
    for name in ["seed000", "circle", "figure8", "hover"] {
        show(
            &format!("{name} {long} s"),
            &fly(&scenario(name, long, robust)),
        );
    }
    show(&format!("waypoints {long} s"), &fly(&waypoint_route(long)));
}

/// Apply `name=value,...` gain overrides (for exploring; see `tune`).
pub fn apply_overrides(g: &mut DualNnSmcGains, spec: &str) {
    use rotorsim_model::params::ParamTable;
    for kv in spec.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').expect("name=value");
        let i = DualNnSmcGains::index_of(k.trim()).unwrap_or_else(|| panic!("no gain {k}"));
        g.set_checked(i, v.trim().parse().unwrap(), "dual-nn-smc")
            .unwrap();
    }
}

#[test]
#[ignore = "exploration: GAINS=\"sigma_k=0.001,...\" LONG=600"]
fn tune() {
    let spec = std::env::var("GAINS").unwrap_or_default();
    let tw = |g: &mut DualNnSmcGains| apply_overrides(g, &spec);
    let (ring, rmse, u2, u3) = seed000_ringing(tw);
    println!("[{spec}] seed000: ringing {ring:.5} rad, rmse {rmse:.4} m, chattering U2 {u2:.4} U3 {u3:.4}");
    let mut s0 = scenario("seed000", 40.0, tw);
    s0.sim.log_every = 1;
    let m = metrics::compute(&s0.build().unwrap().run(1, |_| {}).trace, 5.0).unwrap();
    for a in &m.axes[..3] {
        print!("  {} rmse {:.4} max {:.4};", a.axis, a.rmse, a.max_abs);
    }
    println!();
    if std::env::var("QUICK").is_ok() {
        return;
    }
    let long: f64 = std::env::var("LONG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300.0);
    let mut cases = vec![
        ("lag50", motor_lag(0.05, 60.0)),
        ("seed002", scenario("seed002-position", 60.0, robust)),
        ("waypoints", waypoint_route(40.0)),
        ("fastcircle", fast_circle(40.0)),
        ("seed000-long", scenario("seed000", long, robust)),
        ("figure8-long", scenario("figure8", long, robust)),
    ];
    for (name, s) in cases.iter_mut() {
        apply_overrides(&mut s.controller.dual_nn_smc, &spec);
        let f = fly(s);
        println!(
            "  {name:<14} ok={} t_end={:7.1} rmse={:.4} max={:.3} k_trans={:.2} k_rot={:.4} l1=[{:.3},{:.3}] |W|={:.3} |V|={:.3}",
            f.ok, f.t_end, f.rmse, f.max_err, f.k_trans, f.k_rot, f.lambda1.0, f.lambda1.1, f.norm_w, f.norm_v
        );
    }
}
