//! The seed claim sections of docs/results.md written by `compare --results`: the
//! campaign verdicts of seeds 001 and 002, seed 000's claims, seed 002's quantizer
//! densities, and seed 003's claim list with the check of the identification
//! operating point (docs/model.md#identification). The longer claim campaigns are
//! `claims.rs`.

use std::fmt::Write as _;

use rayon::prelude::*;
use rotorsim_model::ident::trms_paths::{yaw_balance, TrmsIdentConfig};
use rotorsim_model::trms::TrmsParams;

pub fn seed003_section() -> String {
    let mut d = String::from("## Seed 003: claims of the TRMS identification\n\n");
    d += "Claims of seed 003, in our words: (1) the neural-network (NARX) models identify the TRMS better than the analytical ARX models, being more tolerant of noise (conclusion, ch. 6). Setup: the models are identified from records corrupted by white noise at 25 dB SNR, `yn = awgn(y, 25)` (§5.2). Matlab's `awgn(y, 25)` without `'measured'` takes the signal power as 0 dBW, so σ = 10^(−25/20) = 0.056 rad whatever the angle's excursion; the other reading measures the SNR against the noise-free output's variance. Both readings are flown (`rotorsim identify --snr-reference 0dBW|signal`; `signal` is the default). The verdict, over 200 excitation/noise seeds under each reading, is the campaign section `seed003-identification` at the end of this page (`cargo run --release -- claims --results docs/results.md`; `rotorsim compare --results` keeps it).\n\n";
    let b = yaw_balance(&TrmsParams::manual(), TrmsIdentConfig::default().u1_op);
    let _ = writeln!(
        d,
        "**Operating point.** The identification runs about u1 = {:.1} V, u2 = 0 (docs/model.md#identification). There the steady cross-reaction momentum is M_R = kc τ1 = {:.3} N m, while the tail torque M2 = a2 τ2² + b2 τ2 can go no lower than −b2²/(4 a2) = {:.3} N m (at u2 = {:.2} V, beyond the ±2.5 V clamp; over the admissible u2, M2 ∈ [{:.3}, {:.3}] N m). So {}; with u2 = 0 the beam turns at {:.2} rad/s after 60 s. The seed's step tests (§4.1–4.4, Fig. 4.1, 4.6, 4.11, 4.16) are of its identified models, from 0 to 1, and it reports three of the four as settling, the main yaw path included. A settling u2 → φ model needs a restoring yaw torque (the real beam's cable) that the manual's model does not have, so the operating point cannot match the seed's step tests here: we keep it, fit the yaw paths' increments, and the yaw-path verdicts are about an integrating path, not the seed's.\n",
        b.u1,
        b.m_r,
        b.m2_min,
        b.u2_at_min,
        b.m2_range.0,
        b.m2_range.1,
        if b.holdable {
            "some admissible u2 holds the yaw still"
        } else {
            "no admissible u2 holds the yaw still at this u1"
        },
        b.yaw_rate_u2_zero
    );
    d
}

/// Quantizer densities of the seed-002 sweep (0.95 is the presets' default).
const RHOS: [f64; 6] = [0.95, 0.8, 0.6, 0.5, 0.4, 0.3];

/// One seed-002 quantizer run of the fuzzy DSC and what it measured.
struct QuantRun {
    status: String,
    primary: f64,
    /// Output changes of the four quantizers per second, over the metrics window.
    transitions_per_s: f64,
    /// Smallest Q(u)/u outside the dead zone (the claimed ι1 ≥ λ = 1 − δ) and the
    /// largest |Q(u) − u| inside it (the claimed |ι2| ≤ a), over unsaturated rows.
    min_gain: f64,
    max_offset: f64,
    /// RMS of the high-gain observer's velocity error (x, y, z together) [m/s].
    observer_rms: f64,
}

fn quant_run(scenario: &str, rho: f64, comp: f64, rate: f64) -> Option<QuantRun> {
    use rotorsim_model::quantizer::QuantizerConfig;
    let mut s = rotorsim_model::scenario::preset(scenario)?;
    let q = QuantizerConfig {
        rho,
        ..QuantizerConfig::default()
    };
    s.sim.quantizer = Some(q.clone());
    s.controller.name = "fuzzy-dsc".into();
    s.controller.fuzzy_dsc.quant_comp = comp;
    s.controller.fuzzy_dsc.quant_rate = rate;
    let r = s.build().ok()?.run(1, |_| {});
    let tr = &r.trace;
    let focus = rotorsim_model::compare::focus(&s);
    let m = rotorsim_model::metrics::compute(tr, s.sim.metrics_start);
    let status = match (&r.status, &m) {
        (rotorsim_model::stepper::StepStatus::Ok, Some(m)) => {
            rotorsim_model::compare::completed_status(focus, m).to_string()
        }
        (rotorsim_model::stepper::StepStatus::Crashed { .. }, _) => "crashed".into(),
        _ => "non-finite".into(),
    };
    let primary = m.as_ref().map_or(f64::NAN, |m| {
        rotorsim_model::compare::primary_metric(m, focus)
    });
    let col = |n: &str| tr.index(n);
    let (t, sat) = (col("t")?, col("saturated")?);
    let ch: Vec<(usize, usize)> = (1..=4)
        .map(|k| Some((col(&format!("U{k}"))?, col(&format!("U{k}_req"))?)))
        .collect::<Option<_>>()?;
    let obs: Vec<(usize, usize)> = ["x", "y", "z"]
        .iter()
        .map(|a| Some((col(&format!("{a}_dot_hat"))?, col(&format!("{a}_dot"))?)))
        .collect::<Option<_>>()?;
    let (mut trans, mut min_gain, mut max_offset, mut se, mut n) =
        (0u64, f64::INFINITY, 0.0f64, 0.0, 0u64);
    let mut prev: Option<Vec<f64>> = None;
    let (mut t0, mut t1) = (f64::NAN, f64::NAN);
    for i in 0..tr.nrows() {
        let v = tr.row(i);
        if v[t] < s.sim.metrics_start {
            continue;
        }
        if t0.is_nan() {
            t0 = v[t];
        }
        t1 = v[t];
        let applied: Vec<f64> = ch.iter().map(|(a, _)| v[*a]).collect();
        if let Some(p) = &prev {
            trans += p.iter().zip(&applied).filter(|(a, b)| a != b).count() as u64;
        }
        prev = Some(applied);
        if v[sat] == 0.0 {
            for (k, (a, rq)) in ch.iter().enumerate() {
                let (qv, u) = (v[*a], v[*rq]);
                if u.abs() >= q.a[k] {
                    min_gain = min_gain.min(qv / u);
                } else {
                    max_offset = max_offset.max((qv - u).abs() / q.a[k]);
                }
            }
        }
        for (h, x) in &obs {
            se += (v[*h] - v[*x]).powi(2);
        }
        n += 1;
    }
    Some(QuantRun {
        status,
        primary,
        transitions_per_s: trans as f64 / (t1 - t0).max(1e-9),
        min_gain,
        max_offset,
        observer_rms: (se / n.max(1) as f64).sqrt(),
    })
}

pub fn seed002_section() -> String {
    let mut d = String::from("## Seed 002: the quantized design\n\n");
    d += "Claims of seed 002, in our words (§V and the conclusion): (1) the compound design tracks position and attitude more precisely than LQR and backstepping-SMC — judged in the verdicts above; (2) the strong nonlinearity of the quantizer is mitigated by the quantized adaptive design; (3) the high-gain observer estimates the unmeasured velocities, so position tracking needs position only; (4) the quantizer obeys Q(U) = ι1 U + ι2 with ι1 ≥ λ = 1 − δ and |ι2| ≤ a (Appendix A), and the tracking error is bounded, with an L∞ bound that design gains can make arbitrarily small (Theorem 1; its constants depend on the lost Tables I–II, so only boundedness is testable); (5) the hysteresis quantizer chatters less than a logarithmic one (Remark 2) — not testable here (no logarithmic quantizer is implemented).\n\n";
    d += "`fuzzy-dsc` on `seed002-position` (RMS position error, metrics window) and `seed002-attitude` (RMS attitude error) with the quantizer density ρ swept from 0.95 (the presets' value, nearly transparent) to 0.3 (coarse). Compensation (docs/model.md#seed-002-controllers): *off* (`quant_comp = 0`), *robust term* (the default: w = w_d − (ā/λ) tanh(S2/μ) against ι2), *robust + adaptive gain* (also ĵ ≈ 1/ι1, `quant_rate = 0.01`). Transitions: output changes of the four quantizers per second (default compensation). ι1 and ι2: the smallest Q(u)/u outside the dead zone (claimed ≥ 1 − δ) and the largest |Q(u) − u|/a inside it (claimed ≤ 1), over unsaturated rows. Observer: RMS of (x̂̇ − ẋ) over x, y, z.\n\n";
    d += "| ρ | 1 − δ | position: off | robust term | robust + ĵ | attitude: off | robust term | robust + ĵ | transitions [1/s] | min Q/u | max \\|Q − u\\|/a | observer RMS [m/s] |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    let cells: Vec<Vec<Option<QuantRun>>> = RHOS
        .par_iter()
        .map(|&rho| {
            let mut v = Vec::new();
            for sc in ["seed002-position", "seed002-attitude"] {
                for (comp, rate) in [(0.0, 0.0), (1.0, 0.0), (1.0, 0.01)] {
                    v.push(quant_run(sc, rho, comp, rate));
                }
            }
            v
        })
        .collect();
    let show = |r: &Option<QuantRun>| match r {
        Some(r) if r.status == "ok" => format!("{:.4}", r.primary),
        Some(r) => format!("**{}**", r.status),
        None => "–".into(),
    };
    let (mut pos_better, mut att_better) = (0, 0);
    for (rho, v) in RHOS.iter().zip(&cells) {
        let better = |off: &Option<QuantRun>, on: &Option<QuantRun>| match (off, on) {
            (Some(a), Some(b)) => b.status == "ok" && (a.status != "ok" || b.primary < a.primary),
            _ => false,
        };
        pos_better += better(&v[0], &v[1]) as usize;
        att_better += better(&v[3], &v[4]) as usize;
        let def = v[1].as_ref();
        let _ = writeln!(
            d,
            "| {rho} | {:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            2.0 * rho / (1.0 + rho),
            show(&v[0]),
            show(&v[1]),
            show(&v[2]),
            show(&v[3]),
            show(&v[4]),
            show(&v[5]),
            def.map_or("–".into(), |r| format!("{:.0}", r.transitions_per_s)),
            def.map_or("–".into(), |r| format!("{:.3}", r.min_gain)),
            def.map_or("–".into(), |r| format!("{:.3}", r.max_offset)),
            def.map_or("–".into(), |r| format!("{:.4}", r.observer_rms)),
        );
    }
    let _ = writeln!(
        d,
        "\n- Claim (2), single runs: the default compensation lowers the position error at {pos_better} of {} densities and the attitude error at {att_better} of {}. Differences of a few per cent in single runs are not significant: the verdict, with the `seed002-uncertainty` draws and confidence intervals at each density, is the campaign section `seed002-quantizer` at the end of this page (`cargo run --release -- claims --results docs/results.md`).",
        RHOS.len(),
        RHOS.len()
    );
    d += "- Claims (3) and (4): the observer and sector columns above (a finite observer error; min Q/u against 1 − δ, max |Q − u|/a against 1).\n\n";
    d
}

/// Smoothness index of a run: the larger of the U2 and U3 chattering (total
/// variation per second of the roll and pitch torques over the metrics window).
fn smoothness(r: &rotorsim_model::compare::Row) -> Option<f64> {
    let m = r.metrics.as_ref()?;
    Some(
        m.controls
            .get(1)?
            .chattering
            .max(m.controls.get(2)?.chattering),
    )
}

/// The fixed-Γ ablation of the dual-NN SMC: λ̂1 frozen at 1 (F_Γ = 0) and λ2 fixed
/// at its small-error value (c/ε = 3.3 on x, y, z; the cap 5 on the angles).
fn fixed_gamma(g: &mut rotorsim_model::controller::dual_nn_smc::DualNnSmcGains) {
    g.fgamma_x = 0.0;
    g.fgamma_y = 0.0;
    g.fgamma_z = 0.0;
    g.fgamma_phi = 0.0;
    g.fgamma_theta = 0.0;
    g.fgamma_psi = 0.0;
    let trans = g.c_x / g.eps_x;
    g.lambda2_min_trans = trans;
    g.lambda2_max_trans = trans;
    g.lambda2_min_rot = g.lambda2_max_rot;
}

pub fn seed000_section(rows: &[rotorsim_model::compare::Row]) -> String {
    use rotorsim_model::compare::{run_one, Row};
    use rotorsim_model::reference::Reference;
    let mut d = String::from("## Seed 000: claims of the dual-NN SMC\n\n");
    d += "Claims of seed 000, in our words: (1) the scheme tracks robustly under the eq. 33 disturbances and a +50 % parameter change (§V) — the verdict above, and at the end of this page the paired campaign `seed000-uncertainty` (every other controller on the same 200 draws) and the `robustness` campaign; (2) replacing the sign function by the corrective network removes the chattering of sliding-mode control (abstract, §IV); (3) the rotating sliding surface (the adapted and scheduled slopes of eq. 25–26) shortens the response time (§IV, Fig. 4); (4) the adaptive corrective gain needs no tuning of the sliding gain (§IV) — tested as insensitivity to F_k and c over a decade, campaign `seed000-gains` below.\n\n";
    // (2) chattering: the smoothness index on seed000 against every other controller
    let on = |c: &str| {
        rows.iter()
            .find(|r| r.scenario == "seed000" && r.controller == c)
    };
    if let (Some(dn), Some(smc)) = (on("dual-nn-smc"), on("smc")) {
        let others: Vec<(&str, f64)> = rows
            .iter()
            .filter(|r| r.scenario == "seed000" && r.controller != "dual-nn-smc" && r.stable())
            .filter_map(|r| Some((r.controller.as_str(), smoothness(r)?)))
            .collect();
        let best = others.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(x), Some(s), Some((bn, bv))) = (smoothness(dn), smoothness(smc), best) {
            let verdict = if x <= s { "supported" } else { "not supported" };
            let _ = writeln!(
                d,
                "- Claim (2), smoothness index max(TV(U2), TV(U3)) per second on `seed000`: dual-nn-smc {x:.2e} N m/s, the boundary-layer `smc` {s:.2e} ({:.1}×), the smoothest controller `{bn}` {bv:.2e} ({:.1}×): **{verdict}** against a sliding-mode controller with a boundary layer; the paper's own laws (`adaptation = 1`) in the dual-NN SMC section below.",
                x / s,
                x / bv
            );
        }
    }
    // (3) response time: a smoothed 1 m step in x and z from the ground, settling (2 % band)
    let Some(mut step) = rotorsim_model::scenario::preset("hover") else {
        return d;
    };
    step.name = "step".into();
    step.reference = Reference::Step {
        from: [0.0; 3],
        to: [1.0, 0.0, 1.0],
        t0: 0.0,
        rise_time: 1.0,
        yaw: 0.0,
    };
    step.sim.metrics_start = 0.0;
    let mut fixed = step.clone();
    fixed_gamma(&mut fixed.controller.dual_nn_smc);
    let mut paper = step.clone();
    paper.controller.dual_nn_smc.adaptation = 1.0;
    let settle = |r: &Row, a: &str| {
        r.metrics
            .as_ref()
            .and_then(|m| m.axes.iter().find(|x| x.axis == a))
            .and_then(|x| x.settling_time)
    };
    let runs = [
        (
            "robust default (adaptive slope)",
            run_one(&step, "dual-nn-smc", 0),
        ),
        (
            "fixed Γ (F_Γ = 0, λ2 fixed)",
            run_one(&fixed, "dual-nn-smc", 0),
        ),
        (
            "paper laws (`adaptation = 1`)",
            run_one(&paper, "dual-nn-smc", 0),
        ),
    ];
    d += "\nResponse time: a smoothed step (rise time 1 s) from the ground to (1, 0, 1) m, no disturbance; settling time into the 2 % band (s) and RMS position error over the flight.\n\n| variant | status | x settling [s] | z settling [s] | position RMSE [m] |\n|---|---|---:|---:|---:|\n";
    let f = |v: Option<f64>| v.map_or("–".into(), |x| format!("{x:.2}"));
    for (name, r) in &runs {
        let _ = writeln!(
            d,
            "| {name} | {} | {} | {} | {:.4} |",
            r.status,
            f(settle(r, "x")),
            f(settle(r, "z")),
            r.primary
        );
    }
    let (a, b) = (&runs[0].1, &runs[1].1);
    let faster = |ax: &str| match (settle(a, ax), settle(b, ax)) {
        (Some(x), Some(y)) => Some(x < y),
        _ => None,
    };
    let verdict = match (faster("x"), faster("z")) {
        (Some(true), Some(true)) => "supported (both axes settle sooner with the adaptive slope)",
        (Some(false), Some(false)) => "not supported (the fixed slope settles sooner on both axes)",
        (None, _) | (_, None) => "not testable here (a run did not settle)",
        _ => "partly supported (one axis sooner, one later)",
    };
    let _ = writeln!(
        d,
        "\n- Claim (3): **{verdict}**; one deterministic run per variant.\n- Claim (4): its verdict is computed with the campaign `seed000-gains` at the end of this page (`cargo run --release -- sweep --campaign seed000-gains --results docs/results.md`, 200 samples; a pass is an RMSE ≤ 5 cm, twice the nominal 2.5 cm), by the rule in the campaign's `[claim]` table.\n"
    );
    d
}

/// A paired difference champion − rival over a campaign's samples.
pub(crate) struct PairedDiff {
    pub mean: f64,
    /// Half-width of the 95 % t-interval of the mean.
    pub half: f64,
    /// Samples both flew stably.
    pub pairs: usize,
    /// Samples the champion, the rival did not fly stably.
    pub bad_c: usize,
    pub bad_r: usize,
    pub outcome: &'static str,
    /// The champion's figure is lower: the interval excludes zero and the
    /// difference exceeds `tie` times the rival's mean figure.
    pub won: bool,
}

/// Judge the per-sample figures of champion and rival (NaN: not stable). A
/// champion not stable on more draws than the rival loses, whatever its figure
/// on the rest. A difference within `tie` of the rival's mean figure is a tie
/// even where the interval excludes zero (practical significance, as in the
/// single-run verdicts).
pub(crate) fn paired_diff(champ: &[f64], riv: &[f64], tie: f64) -> PairedDiff {
    use rotorsim_model::campaign::mean_ci95;
    let diffs: Vec<f64> = champ
        .iter()
        .zip(riv)
        .map(|(a, b)| a - b)
        .filter(|x| x.is_finite())
        .collect();
    let (mean, half) = mean_ci95(&diffs);
    let ok: Vec<f64> = riv.iter().copied().filter(|x| x.is_finite()).collect();
    let rival_mean = ok.iter().sum::<f64>() / (ok.len().max(1) as f64);
    let bad_c = champ.iter().filter(|v| v.is_nan()).count();
    let bad_r = riv.iter().filter(|v| v.is_nan()).count();
    let (outcome, won) = if bad_c > bad_r {
        // stability first, as in the single runs: an unstable run loses
        ("loss (not stable on more draws)", false)
    } else if diffs.len() < 2 {
        ("not testable (too few stable pairs)", false)
    } else if mean.abs() <= tie * rival_mean.abs() {
        ("tie (within 1 %)", false)
    } else if mean - half <= 0.0 && mean + half >= 0.0 {
        ("no difference", false)
    } else if mean < 0.0 {
        ("win", true)
    } else {
        ("loss", false)
    };
    PairedDiff {
        mean,
        half,
        pairs: diffs.len(),
        bad_c,
        bad_r,
        outcome,
        won,
    }
}

/// Paired campaign statistics of one claim: the champion against each rival on each
/// of the seed's presets, every sample flown by every controller with the same draw
/// (the built-in campaign `campaign`, its base replaced by each preset).
pub fn paired_section(
    title: &str,
    campaign_toml: &str,
    samples: Option<u64>,
    champion: &str,
    rivals: &[&str],
    scenarios: &[&str],
) -> String {
    use rotorsim_model::campaign::Campaign;
    use rotorsim_model::compare::{run_one, Focus, SEED001_FAMILY, TIE};
    let mut d = format!("### {title}\n\n");
    let Ok(mut campaign) = Campaign::from_toml(campaign_toml) else {
        return d + "campaign file does not parse\n\n";
    };
    if let Some(n) = samples {
        campaign.samples = n;
    }
    let n = campaign.samples;
    let _ = writeln!(
        d,
        "Campaign `{}` ({n} samples, seed {}): {} Every sample is flown by every controller with the same draw; the difference is champion − rival of the primary figure per sample, over the samples both flew stably, with its 95 % t-interval (mean ± t(0.975, n − 1) s/√n). A champion not stable on more draws than the rival loses; otherwise a difference wins only where the interval excludes zero and it exceeds 1 % of the rival's mean figure (the tie rule of the single runs).\n\n| scenario | rival | mean difference | 95 % interval | pairs | champion / rival not stable | outcome |\n|---|---|---:|---|---:|---|---|",
        campaign.name, campaign.seed, campaign.description
    );
    let (mut wins, mut total, mut nondisc) = (0, 0, 0);
    for sc in scenarios {
        let Some(base) = rotorsim_model::scenario::preset(sc) else {
            continue;
        };
        let mut c = campaign.clone();
        c.base = sc.to_string();
        let Ok(sampler) = c.prepare(&base) else {
            continue;
        };
        // on a position task a rival of the seed-001 family shares the champion's outer
        // loop: that comparison is non-discriminating by construction and not flown
        let focus = rotorsim_model::compare::focus(&base);
        let same_outer = |rv: &str| {
            focus == Focus::Position
                && SEED001_FAMILY.contains(&champion)
                && SEED001_FAMILY.contains(&rv)
        };
        for rv in rivals.iter().filter(|r| same_outer(r)) {
            total += 1;
            nondisc += 1;
            let _ = writeln!(
                d,
                "| `{sc}` | {rv} | – | – | – | – | non-discriminating: the shared outer loop decides (single-run tie above); not flown |"
            );
        }
        let flown: Vec<&str> = rivals.iter().copied().filter(|r| !same_outer(r)).collect();
        let names: Vec<&str> = std::iter::once(champion)
            .chain(flown.iter().copied())
            .collect();
        // per sample: the primary figure of each controller (NaN if not stable)
        let runs: Vec<Vec<f64>> = (0..n)
            .into_par_iter()
            .filter_map(|k| {
                let s = sampler.sample(k).ok()?.scenario;
                Some(
                    names
                        .iter()
                        .map(|c| run_one(&s, c, 0))
                        .map(|r| if r.stable() { r.primary } else { f64::NAN })
                        .collect(),
                )
            })
            .collect();
        let column = |j: usize| -> Vec<f64> { runs.iter().map(|v| v[j]).collect() };
        let champ = column(0);
        for (j, rv) in flown.iter().enumerate() {
            total += 1;
            let riv = column(j + 1);
            let p = paired_diff(&champ, &riv, TIE);
            wins += p.won as usize;
            let (mean, h, outcome, bad_c, bad_r) = (p.mean, p.half, p.outcome, p.bad_c, p.bad_r);
            let u = if focus == Focus::Position { "m" } else { "rad" };
            let _ = writeln!(
                d,
                "| `{sc}` | {rv} | {mean:+.5} {u} | [{:+.5}, {:+.5}] | {} | {bad_c} / {bad_r} | {outcome} |",
                mean - h,
                mean + h,
                p.pairs
            );
        }
    }
    let verdict = if total == 0 {
        "not testable here".to_string()
    } else if wins == total {
        "supported".into()
    } else if wins == 0 {
        format!("not supported (0 of {total} differences won)")
    } else {
        format!(
            "partly supported ({wins} of {total} differences won, {nondisc} non-discriminating)"
        )
    };
    let _ = writeln!(d, "\n**Verdict from the campaign: {verdict}.**\n");
    d
}

/// The campaign verdicts of seeds 001 and 002.
pub fn campaign_verdicts() -> String {
    use rotorsim_model::compare::claim_scenarios;
    use rotorsim_model::scenario::Claim;
    let mut d = String::from("## Verdicts from campaigns (with confidence intervals)\n\n");
    d += "Claims of seed 001, in our words (§5): (1) ELM-SMC makes the attitude converge faster than PD, SMC and SMC with a BP network in regulation (§5.1 case 1, Fig. 4); (2) it tracks an attitude sinusoid best, the others lagging (case 2, Fig. 7); (3) it has the smallest error on the straight line and the circle (Fig. 10–13); (4) its output weights converge faster than the BP network's (Fig. 12, 14) — not testable as a verdict here (the learning curves are logged as `elm_beta_norm_*`/`bp_beta_norm_*`). Claims (1)–(3) are judged below by scenario against the seed's own rivals and the practical baselines `px4-cascade` and `se3-geometric`; position-task differences inside the seed-001 family are non-discriminating (their shared outer loop decides them; the attitude-loop figures are in the single-run verdicts above). Claims of seed 002: (1) below; (2)–(5) in the seed-002 section further down.\n\n";
    d += &paired_section(
        "seed 001 — ELM-SMC beats PD, standard SMC and SMC with a BP network (and the practical baselines)",
        include_str!("../campaigns/seed001-uncertainty.toml"),
        None,
        "elm-smc",
        &["seed001-pd", "smc", "bp-nn-smc", "px4-cascade", "se3-geometric"],
        &claim_scenarios(Claim::Seed001),
    );
    d += &paired_section(
        "seed 002 — Adaptive fuzzy quantized DSC beats LQR and backstepping-SMC (and the practical baselines)",
        include_str!("../campaigns/seed002-uncertainty.toml"),
        None,
        "fuzzy-dsc",
        &["lqr", "backstepping-smc", "px4-cascade", "se3-geometric"],
        &claim_scenarios(Claim::Seed002),
    );
    d
}
