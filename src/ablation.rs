//! The dual-NN SMC section of `docs/results.md`: the paper's exact laws next to
//! the robust default on seed 000 (tracking, ringing, chattering, long flights),
//! the paper variant's time to crash on every preset, and an ablation that
//! removes each robust modification in turn. Every figure is simulated here.

use std::fmt::Write as _;

use rayon::prelude::*;
use rotorsim_model::campaign::{wilson, Campaign, Sampler};
use rotorsim_model::compare::{focus, run_one, Focus, Row};
use rotorsim_model::controller::dual_nn_smc::DualNnSmcGains;
use rotorsim_model::endurance::{
    coarse_rate, dual_nn, fast_circle, fly, motor_lag, paper, quality, robust, waypoint_route,
    Flight,
};
use rotorsim_model::health::RINGING_TRAVEL;
use rotorsim_model::scenario::{preset, preset_names, Scenario};

/// Length of the long flights [s].
const HOUR: f64 = 3600.0;

type Tweak = fn(&mut DualNnSmcGains);

/// (name, what is changed from the robust default, gain change).
const VARIANTS: &[(&str, &str, Tweak)] = &[
    ("robust default", "—", robust),
    ("paper laws", "`adaptation = 1`", paper),
    ("− σ-modification", "`sigma_k = 0`", |g| g.sigma_k = 0.0),
    ("fixed σ (no switching)", "`sigma_k_switch = 0`", |g| {
        g.sigma_k_switch = 0.0
    }),
    ("− k̂ projection", "`k_max_* = 1e6`", |g| {
        g.k_max_trans = 1e6;
        g.k_max_rot = 1e6;
    }),
    ("− σ and k̂ projection", "both of the above", |g| {
        g.sigma_k = 0.0;
        g.k_max_trans = 1e6;
        g.k_max_rot = 1e6;
    }),
    (
        "− λ̂1 projection",
        "`lambda1_min = 0, lambda1_max = 1e6`",
        |g| {
            g.lambda1_min = 0.0;
            g.lambda1_max = 1e6;
        },
    ),
    ("− λ2 cap (attitude)", "`lambda2_max_rot = 1e6`", |g| {
        g.lambda2_max_rot = 1e6
    }),
    ("− weight projection", "`w_max_* = v_max = 1e6`", |g| {
        g.w_max_trans = 1e6;
        g.w_max_rot = 1e6;
        g.v_max = 1e6;
    }),
    ("− feed-forward", "`feedforward = 0`", |g| {
        g.feedforward = 0.0
    }),
    ("− anti-windup", "`anti_windup = 0`", |g| {
        g.anti_windup = 0.0
    }),
    ("− thrust-vector tilt limit", "`tilt_vector = 0`", |g| {
        g.tilt_vector = 0.0
    }),
    ("− measured yaw in eq. 4", "`measured_yaw = 0`", |g| {
        g.measured_yaw = 0.0
    }),
    (
        "+ altitude-priority thrust (option)",
        "`vertical_thrust = 1`",
        |g| g.vertical_thrust = 1.0,
    ),
    ("− λ2 floor (attitude)", "`lambda2_min_rot = 0`", |g| {
        g.lambda2_min_rot = 0.0
    }),
    (
        "− motor-bandwidth command filter",
        "`motor_filter = 0`",
        |g| g.motor_filter = 0.0,
    ),
    (
        "− sampled-data bound on k̂·λ̂1",
        "`sampled_gain_max = 0`",
        |g| g.sampled_gain_max = 0.0,
    ),
];

/// Number of hard cases per variant, see [`cases`].
const CASES: usize = 6;

/// The built-in `robustness` campaign, prepared on its base preset.
fn robustness_campaign() -> (Campaign, Sampler) {
    let c = Campaign::from_toml(include_str!("../campaigns/robustness.toml"))
        .expect("the built-in campaign parses");
    let base = preset(&c.base).expect("its base is a preset");
    let s = c.prepare(&base).expect("it samples");
    (c, s)
}

fn campaign_samples() -> u64 {
    robustness_campaign().0.samples
}

/// Success of the dual-NN SMC on the feasible samples of the `robustness` campaign
/// for each variant: (number of feasible samples, [(rate, Wilson low, high)]).
fn campaign_rates(tweaks: &[Tweak]) -> (u64, Vec<(f64, f64, f64)>) {
    let (c, sampler) = robustness_campaign();
    let samples: Vec<Scenario> = (0..c.samples)
        .filter_map(|k| {
            let smp = sampler.sample(k).ok()?;
            let feasible = smp
                .values
                .iter()
                .any(|(key, v)| key == "feasible" && v.as_bool() == Some(true));
            feasible.then_some(smp.scenario)
        })
        .collect();
    let n = samples.len() as u64;
    let rates = tweaks
        .iter()
        .map(|t| {
            let passes = samples
                .par_iter()
                .filter(|s| {
                    let s = with((*s).clone(), *t);
                    let row = run_one(&s, "dual-nn-smc", usize::MAX);
                    let focus = rotorsim_model::compare::focus(&s);
                    c.pass.passes(&row.status, row.metrics.as_ref(), focus)
                })
                .count() as u64;
            let (lo, hi) = wilson(passes, n);
            (passes as f64 / n.max(1) as f64, lo, hi)
        })
        .collect();
    (n, rates)
}

fn with(mut s: Scenario, tweak: Tweak) -> Scenario {
    tweak(&mut s.controller.dual_nn_smc);
    s
}

/// The hard cases of the ablation, each built for one variant.
fn cases(tweak: Tweak) -> Vec<Scenario> {
    vec![
        with(dual_nn("seed000", HOUR, robust), tweak),
        with(motor_lag(0.05, 60.0), tweak),
        with(motor_lag(0.1, 60.0), tweak),
        with(waypoint_route(40.0), tweak),
        with(fast_circle(40.0), tweak),
        with(coarse_rate(60.0), tweak),
    ]
}

fn cell(f: &Flight) -> String {
    match f.status {
        "ok" => format!("{:.2} cm", f.rmse * 100.0),
        "diverged" => format!("**max error {:.2} m**", f.max_err),
        s => format!("**{s} at {:.1} s**", f.t_end),
    }
}

/// Best (smallest) U2 and U3 chattering of the other controllers on `seed000`.
fn best_other_chattering(rows: &[Row]) -> Option<(f64, f64, String)> {
    let mut best: Option<(f64, f64, String)> = None;
    for r in rows
        .iter()
        .filter(|r| r.scenario == "seed000" && r.controller != "dual-nn-smc" && r.stable())
    {
        let m = r.metrics.as_ref()?;
        let ch = |n: &str| {
            m.controls
                .iter()
                .find(|c| c.signal == n)
                .map_or(f64::NAN, |c| c.chattering)
        };
        let (u2, u3) = (ch("U2"), ch("U3"));
        if best.as_ref().is_none_or(|b| u2 < b.0) {
            best = Some((u2, u3, r.controller.clone()));
        }
    }
    best
}

/// The Markdown section (starts with a level-2 heading).
pub fn section(rows: &[Row]) -> String {
    let mut d = String::new();
    d += "## Dual-NN SMC: the paper's laws and the robust default\n\n";
    d += "The dual-NN SMC has two sets of adaptation laws (gain `adaptation`). `adaptation = 1` is \
seed 000's exact laws (eq. 4, 18, 24–26, Table 2). Its corrective gain law k̂̇ = F_k s T(·) is never \
negative while s ≠ 0, so k̂ grows for as long as the vehicle flies. Near e = 0 the corrective term acts \
as a spring of stiffness k̂·λ2 with λ2 = c/ε (20 on roll/pitch, 100 on yaw), so the loop gets stiffer \
until it rings through the attitude loop's lag, then diverges. The default `adaptation = 0` keeps \
Table 2's gains and adds standard robust-adaptive-control modifications: switching σ-modification (no leakage of k̂ \
below a tenth of its bound) and projection \
of k̂ onto [0, k_max], projection of λ̂1 onto [λ1_min, λ1_max] (Ioannou & Sun, *Robust Adaptive \
Control*, §4.6, §8.4.1), norm-ball projection of the network weights (Lavretsky & Wise, *Robust and \
Adaptive Control*, §11.4), a cap on λ2 on the attitude axes, the nominal feed-forward m̂(ẍ_d, ÿ_d, \
g + z̈_d) in (Ux, Uy, Uz), a thrust-vector tilt limit that keeps Uz (lean ≤ `tilt_vector_max`), eq. 4 with the measured yaw, \
no translation adaptation while the nominal mixer clamps the thrust or the tilt limit acts and no \
rotation adaptation while it scales the torques, a floor on the \
attitude slope λ2 (eq. 26 alone closes a large attitude error at c = 0.2 rad/s), a roll/pitch command \
filter no faster than twice the nominal actuator bandwidth, and a bound on the corrective term's rate gain \
k̂·λ̂1 ≤ M/control_dt (M the nominal mass or axis inertia; past it the argument of T is scaled down and the \
amplitude k̂ kept, so that the torque held over one control period does not overshoot, which acts only at \
coarse control rates). Altitude-priority thrust U1 = Uz/(cφ cθ) at the \
measured attitude is an option (`vertical_thrust`), off by default: it did not help on the robustness campaign. \
Each has a gain in the `dual-nn-smc` table below.\n\n";
    // seed000 side by side
    let q: Vec<_> = [robust as Tweak, paper]
        .par_iter()
        .map(|t| quality(&dual_nn("seed000", 40.0, *t)))
        .collect();
    let long: Vec<Flight> = [robust as Tweak, paper]
        .par_iter()
        .map(|t| fly(&dual_nn("seed000", HOUR, *t)))
        .collect();
    d += "### seed 000: tracking, ringing, chattering and robustness\n\n";
    d += "Ringing: roll and pitch minus their centred 0.5 s moving average, rms over t > 10 s (larger of the two). \
Chattering: total variation per second of the torque command over the metrics window.\n\n";
    d += "| | position RMSE (5–40 s) | ringing [rad] | U2 chattering [N m/s] | U3 chattering [N m/s] | 1 h flight | max k̂ x/y/z over it [N] |\n|---|---:|---:|---:|---:|---|---:|\n";
    for (i, name) in [
        "robust default (`adaptation = 0`)",
        "paper laws (`adaptation = 1`)",
    ]
    .iter()
    .enumerate()
    {
        let f = &long[i];
        let _ = writeln!(
            d,
            "| {name} | {:.2} cm | {:.4} | {:.2e} | {:.2e} | {} | {:.1} |",
            q[i].rmse * 100.0,
            q[i].ringing,
            q[i].chattering[0],
            q[i].chattering[1],
            cell(f).replace("**", ""),
            f.k_trans
        );
    }
    if let Some((u2, u3, who)) = best_other_chattering(rows) {
        let _ = writeln!(
            d,
            "| best other controller (`{who}`) | | | {u2:.2e} | {u3:.2e} | | |"
        );
        let _ = writeln!(
            d,
            "\nChattering of the robust default over the best other controller: U2 {:.1}×, U3 {:.1}× \
(the paper's laws: {:.0}×, {:.0}×).",
            q[0].chattering[0] / u2,
            q[0].chattering[1] / u3,
            q[1].chattering[0] / u2,
            q[1].chattering[1] / u3
        );
    }
    d += "\nSeed 000 says the dual-NN scheme removes chattering. With the paper's laws as read here, it \
does not: roll and pitch ring at about 1.7 Hz and the torque chattering is hundreds of times that of \
the other controllers. The robust default removes the ringing and keeps the tracking within the 3 cm \
target. The verdict above compares position RMSE only.\n\n";
    let (n, rates) = campaign_rates(&[robust, paper]);
    let _ = writeln!(
        d,
        "Robustness, on the `robustness` campaign (its {n} feasible samples of {}; see the campaign \
section at the end): the robust default passes {:.1} % (Wilson 95 %: {:.1}–{:.1} %), the paper's laws \
{:.1} % ({:.1}–{:.1} %).\n",
        campaign_samples(),
        100.0 * rates[0].0,
        100.0 * rates[0].1,
        100.0 * rates[0].2,
        100.0 * rates[1].0,
        100.0 * rates[1].1,
        100.0 * rates[1].2
    );
    // time to crash of the paper variant on every preset
    let presets: Vec<&str> = preset_names().collect();
    let runs: Vec<(usize, usize)> = (0..presets.len())
        .flat_map(|i| (0..2).map(move |j| (i, j)))
        .collect();
    let res: Vec<Flight> = runs
        .par_iter()
        .map(|&(i, j)| {
            let t: Tweak = if j == 0 { paper } else { robust };
            fly(&dual_nn(presets[i], HOUR, t))
        })
        .collect();
    d += "### Time to crash on every preset (1 h flights)\n\n";
    d += "Each preset flown for 3600 s, metrics only. A run is not ok once its position error exceeds 1 m \
after the metrics start (position tasks; shown as the max error), even if it did not touch the ground. \
Attitude tasks leave x and y free, so only their status is shown. RMSE over the whole flight \
after the metrics start.\n\n";
    d += "| preset | paper laws | robust default | robust: max k̂ x/y/z [N], roll/pitch/yaw [N m] | robust: rotor travel [hover speeds/s] |\n|---|---|---|---:|---:|\n";
    for (i, p) in presets.iter().enumerate() {
        let (a, b) = (&res[2 * i], &res[2 * i + 1]);
        let attitude_task = preset(p).is_some_and(|s| focus(&s) == Focus::Attitude);
        let show = |f: &Flight| match f.status {
            "ok" if attitude_task => "ok (attitude task)".to_string(),
            "ok" => format!("ok, {:.2} cm", f.rmse * 100.0),
            _ => cell(f),
        };
        let travel = if b.rotor_travel > RINGING_TRAVEL {
            format!("**{:.2}**", b.rotor_travel)
        } else {
            format!("{:.2}", b.rotor_travel)
        };
        let _ = writeln!(
            d,
            "| `{p}` | {} | {} | {:.1}, {:.3} | {travel} |",
            show(a),
            show(b),
            b.k_trans,
            b.k_rot
        );
    }
    let _ = writeln!(
        d,
        "\nRotor travel: the total variation per second of the busiest rotor's speed command over the \
         flight after the metrics start, in hover speeds; above {RINGING_TRAVEL} (bold) the rotor \
         commands ring, as `simulate` warns (`rotor_ringing`): the seed-002 presets' thrust lag \
         (15 rad/s) rings through the robust default's attitude loop while the position tracks."
    );
    // ablation
    let jobs: Vec<(usize, usize)> = (0..VARIANTS.len())
        .flat_map(|v| (0..CASES).map(move |c| (v, c)))
        .collect();
    let flights: Vec<Flight> = jobs
        .par_iter()
        .map(|&(v, c)| fly(&cases(VARIANTS[v].2)[c]))
        .collect();
    let seed000: Vec<_> = VARIANTS
        .par_iter()
        .map(|v| quality(&with(dual_nn("seed000", 40.0, robust), v.2)))
        .collect();
    d += "\n### Ablation: each modification removed in turn\n\n";
    d += "Position RMSE (after the metrics start) or how the run ended. Cases: `seed000` (40 s, with its \
ringing figure, and 1 h); the `circle` preset with a 50 ms and a 100 ms motor lag (60 s; the issue's range is 0–50 ms, 100 ms shows the command filter); a five-point waypoint route \
on `hover` (legs of 1.5 m and ±0.5 m in height, segment 6 s, prefilter 2 rad/s, 40 s); the `circle` preset \
at 2 m and 1.5 rad/s (3 m/s, 40 s); the `figure8` preset controlled at 50 Hz (`control_dt = 0.02`, the \
bridge's lowest `--rate`, 60 s; every other case at 1 kHz).\n\n";
    d += "| variant | change | seed000 40 s | ringing [rad] | seed000 1 h | motor lag 50 ms | motor lag 100 ms | waypoints | 3 m/s circle | figure-8 at 50 Hz |\n|---|---|---:|---:|---|---|---|---|---|---|\n";
    let mut same = Vec::new();
    let mut default_row = String::new();
    for (v, (name, change, _)) in VARIANTS.iter().enumerate() {
        let f = &flights[CASES * v..CASES * v + CASES];
        let q = &seed000[v];
        let s0 = if q.status == "ok" {
            format!("{:.2} cm", q.rmse * 100.0)
        } else {
            format!("**{} at {:.1} s**", q.status, q.t_end)
        };
        let row = format!(
            "{s0} | {:.4} | {} | {} | {} | {} | {} | {}",
            q.ringing,
            cell(&f[0]),
            cell(&f[1]),
            cell(&f[2]),
            cell(&f[3]),
            cell(&f[4]),
            cell(&f[5])
        );
        if v == 0 {
            default_row = row.clone();
        } else if row == default_row {
            same.push(name.trim_start_matches("− ").to_string());
        }
        let _ = writeln!(d, "| {name} | {change} | {row} |");
    }
    if !same.is_empty() {
        let _ = writeln!(
            d,
            "\nRemoving {} changes nothing in these cases: the bound or the condition is never reached \
(σ-modification alone keeps k̂ far below k_max, the weights far inside their balls, and no case here \
turns the yaw quickly). They are kept as guards for flights these cases do not cover. A row better \
than the default is reported as measured. The default keeps σ-modification because without it k̂ \
is bounded by the projection alone and climbs to k_max for good (with neither, the 1 h flight \
diverges). It switches σ off below a tenth of k_max because a fixed σ leaks k̂ towards 0 while \
nothing excites it, and the corrective term is the loop's feedback: on a long hover the error then \
grows in bursts (the rotor-travel column of the 1 h table; docs/model.md). It keeps the anti-windup as the standard guard against adapting while the actuator \
cannot follow the command, at the cost the waypoint column shows.",
            same.join(", ")
        );
    }
    d += "\n";
    d
}
