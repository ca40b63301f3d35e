//! Long and hard flights of the dual-NN SMC, metrics only: the extremes of its
//! adaptive parameters over a whole run, the roll/pitch ringing figure, and the
//! hard cases its robust laws are checked on (long runs, actuator lags, waypoint
//! routes, a fast circle). Used by the tests and by the ablation in the results.

use crate::compare::{focus, Focus};
use crate::controller::dual_nn_smc::DualNnSmcGains;
use crate::metrics::{self, Trace};
use crate::params::VarSpec;
use crate::scenario::{preset, Scenario};
use crate::stepper::StepStatus;

/// A flight whose position error ever exceeds this is not "ok" even if it did
/// not touch the ground [m] (several diverged runs end metres away, status ok).
pub const MAX_POSITION_ERROR: f64 = 1.0;

/// What a flight gave: status, end time, tracking and the extremes of the
/// dual-NN SMC's adaptive parameters (zero for other controllers).
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// No crash, no non-finite state, and (position tasks) the position error
    /// stayed below [`MAX_POSITION_ERROR`] after the metrics start.
    pub ok: bool,
    /// "ok", "crashed", "non-finite" or "diverged".
    pub status: &'static str,
    pub t_end: f64,
    /// Position RMSE over [metrics_start, end], every step [m].
    pub rmse: f64,
    pub max_err: f64,
    /// max k̂ over x, y, z [N] and over roll, pitch, yaw [N m].
    pub k_trans: f64,
    pub k_rot: f64,
    /// min and max of λ̂1 over the six axes.
    pub lambda1: (f64, f64),
    /// max ‖Ŵ‖ and ‖V̂‖ over both networks.
    pub norm_w: f64,
    pub norm_v: f64,
    /// The rotor-speed commands' travel over [metrics_start, end]: the largest
    /// rotor's total variation per second, in hover speeds (the measure of the
    /// run-health `rotor_ringing`, [`crate::health::RINGING_TRAVEL`]).
    pub rotor_travel: f64,
}

fn index(vars: &[VarSpec], n: &str) -> Option<usize> {
    vars.iter().position(|v| v.name == n)
}

/// Fly `s` to its end (or the first non-Ok status) without a trace, tracking
/// the tracking error and the adaptive parameters at every control step.
pub fn fly(s: &Scenario) -> Flight {
    let mut sim = s.build().expect("scenario builds");
    let vars = sim.closed_loop.controller.signal_vars();
    let axes = ["x", "y", "z", "phi", "theta", "psi"];
    let k_idx: Vec<Option<usize>> = axes
        .iter()
        .map(|a| index(vars, &format!("corrective_gain_{a}")))
        .collect();
    let l_idx: Vec<usize> = axes
        .iter()
        .filter_map(|a| index(vars, &format!("slope_lambda1_{a}")))
        .collect();
    let w_idx: Vec<usize> = ["norm_W_trans", "norm_W_rot"]
        .iter()
        .filter_map(|n| index(vars, n))
        .collect();
    let v_idx: Vec<usize> = ["norm_V_trans", "norm_V_rot"]
        .iter()
        .filter_map(|n| index(vars, n))
        .collect();
    let position_task = focus(s) == Focus::Position;
    let mut f = Flight {
        ok: true,
        status: "ok",
        t_end: 0.0,
        rmse: 0.0,
        max_err: 0.0,
        k_trans: 0.0,
        k_rot: 0.0,
        lambda1: (f64::INFINITY, f64::NEG_INFINITY),
        norm_w: 0.0,
        norm_v: 0.0,
        rotor_travel: 0.0,
    };
    let (mut sq, mut n) = (0.0, 0u64);
    let (mut travel, mut last_omega, mut since) = ([0.0f64; 4], None::<[f64; 4]>, None::<f64>);
    while !sim.done() {
        let status = sim.step();
        let last = &sim.closed_loop.last;
        let sig = sim.closed_loop.controller.signals();
        for (j, i) in k_idx.iter().enumerate() {
            if let Some(i) = *i {
                if j < 3 {
                    f.k_trans = f.k_trans.max(sig[i]);
                } else {
                    f.k_rot = f.k_rot.max(sig[i]);
                }
            }
        }
        for &i in &l_idx {
            f.lambda1 = (f.lambda1.0.min(sig[i]), f.lambda1.1.max(sig[i]));
        }
        for &i in &w_idx {
            f.norm_w = f.norm_w.max(sig[i]);
        }
        for &i in &v_idx {
            f.norm_v = f.norm_v.max(sig[i]);
        }
        if last.t >= s.sim.metrics_start {
            let e2: f64 = (0..3)
                .map(|i| (last.setpoint.pos[i] - last.state[i]).powi(2))
                .sum();
            sq += e2;
            n += 1;
            f.max_err = f.max_err.max(e2.sqrt());
            let omega = last.mix.omega;
            if let Some(prev) = last_omega {
                for i in 0..4 {
                    travel[i] += (omega[i] - prev[i]).abs();
                }
            }
            last_omega = Some(omega);
            since.get_or_insert(last.t);
        }
        match status {
            StepStatus::Ok if last.state.iter().all(|x| x.is_finite()) => {}
            StepStatus::Crashed { .. } => {
                f.status = "crashed";
                break;
            }
            _ => {
                f.status = "non-finite";
                break;
            }
        }
    }
    f.t_end = sim.closed_loop.time();
    f.rmse = (sq / n.max(1) as f64).sqrt();
    if let (Some(t0), Some(_)) = (since, last_omega) {
        let seconds = sim.closed_loop.last.t - t0;
        let most = travel.iter().copied().fold(0.0, f64::max);
        f.rotor_travel = most / seconds / s.plant.hover_omega();
    }
    if f.status == "ok" && (!f.rmse.is_finite() || position_task && f.max_err > MAX_POSITION_ERROR)
    {
        f.status = "diverged";
    }
    f.ok = f.status == "ok";
    f
}

/// Roll/pitch ringing: for t > `t_from`, the rms of x minus its centred 0.5 s
/// moving average (a high-pass that keeps what oscillates faster than ≈ 2 Hz),
/// the larger of roll and pitch [rad].
pub fn ringing(trace: &Trace, t_from: f64) -> f64 {
    let (Some(t), Some(phi), Some(theta)) = (
        trace.column("t"),
        trace.column("phi"),
        trace.column("theta"),
    ) else {
        return f64::NAN;
    };
    if t.len() < 3 {
        return f64::NAN;
    }
    let dt = t[1] - t[0];
    let half = ((0.25 / dt).round() as usize).max(1);
    let hp = |x: &[f64]| {
        let (mut sq, mut n) = (0.0, 0usize);
        // running sum over the window [i - half, i + half]
        let w = 2 * half + 1;
        if x.len() < w {
            return f64::NAN;
        }
        let mut sum: f64 = x[..w].iter().sum();
        for i in half..x.len() - half {
            if i > half {
                sum += x[i + half] - x[i - half - 1];
            }
            if t[i] > t_from {
                sq += (x[i] - sum / w as f64).powi(2);
                n += 1;
            }
        }
        (sq / n.max(1) as f64).sqrt()
    };
    hp(&phi).max(hp(&theta))
}

/// Tracking, ringing and chattering of one run, from a full-rate trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Quality {
    /// "ok", "crashed" or "non-finite".
    pub status: String,
    pub t_end: f64,
    pub rmse: f64,
    /// [`ringing`] for t > 10 s [rad].
    pub ringing: f64,
    /// Chattering indices (total variation per second) of U2 and U3 [N m/s].
    pub chattering: [f64; 2],
}

/// Run `s` logging every step and measure [`Quality`].
pub fn quality(s: &Scenario) -> Quality {
    let mut s = s.clone();
    s.sim.log_every = 1;
    let r = s.build().expect("scenario builds").run(1, |_| {});
    let m = metrics::compute(&r.trace, s.sim.metrics_start);
    let ch = |n: &str| {
        m.as_ref()
            .and_then(|m| m.controls.iter().find(|c| c.signal == n))
            .map_or(f64::NAN, |c| c.chattering)
    };
    Quality {
        status: match r.status {
            StepStatus::Ok => "ok",
            StepStatus::Crashed { .. } => "crashed",
            StepStatus::NonFinite => "non-finite",
            StepStatus::PlantFault => "plant fault",
        }
        .to_string(),
        t_end: r.t_end,
        rmse: m.as_ref().map_or(f64::NAN, |m| m.position_rmse),
        ringing: ringing(&r.trace, 10.0),
        chattering: [ch("U2"), ch("U3")],
    }
}

/// Preset `name` flown by the dual-NN SMC for `duration` s, metrics only, with
/// its gains changed by `tweak`.
pub fn dual_nn(name: &str, duration: f64, tweak: impl Fn(&mut DualNnSmcGains)) -> Scenario {
    let mut s = preset(name).expect("known preset");
    s.controller.name = crate::controller::dual_nn_smc::NAME.into();
    s.sim.duration = duration;
    s.sim.log_every = 1000;
    tweak(&mut s.controller.dual_nn_smc);
    s
}

/// The dual-NN SMC's paper variant (seed 000's exact laws).
pub fn paper(g: &mut DualNnSmcGains) {
    g.adaptation = 1.0;
}

/// The robust default (no change).
pub fn robust(_: &mut DualNnSmcGains) {}

/// A five-point waypoint route on the `hover` preset (no disturbance; segment
/// 6 s, set-point prefilter 2 rad/s).
pub fn waypoint_route(duration: f64) -> Scenario {
    let mut s = dual_nn("hover", duration, robust);
    s.reference = crate::reference::Reference::Waypoints {
        points: vec![
            [0.0, 0.0, 1.0, 0.0],
            [1.5, 0.0, 1.5, 0.0],
            [1.5, 1.5, 0.5, 0.0],
            [0.0, 1.5, 1.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
        segment_time: 6.0,
        prefilter_omega: 2.0,
    };
    s.name = "hover+waypoints".into();
    s
}

/// The `circle` preset at 2 m radius and 1.5 rad/s (3 m/s).
pub fn fast_circle(duration: f64) -> Scenario {
    let mut s = dual_nn("circle", duration, robust);
    if let crate::reference::Reference::Circle { radius, omega, .. } = &mut s.reference {
        *radius = 2.0;
        *omega = 1.5;
    }
    s.name = "circle 2 m at 1.5 rad/s".into();
    s
}

/// The `figure8` preset controlled at 50 Hz (`control_dt` = 20 ms, the bridge's
/// lowest `--rate`), every step logged.
pub fn coarse_rate(duration: f64) -> Scenario {
    let mut s = dual_nn("figure8", duration, robust);
    s.sim.control_dt = 0.02;
    s.sim.log_every = 1;
    s.name = "figure8 at 50 Hz".into();
    s
}

/// The `circle` preset with a first-order motor lag `tau` [s].
pub fn motor_lag(tau: f64, duration: f64) -> Scenario {
    let mut s = dual_nn("circle", duration, robust);
    s.plant.motor_tau = tau;
    s.name = format!("circle, motor lag {:.0} ms", tau * 1e3);
    s
}
