//! Controller comparison: run a matrix of scenarios × controllers and
//! turn each run into a table row, and judge each seed's claim from the rows.
//! Pure: no I/O, no clocks; the same inputs give bit-identical rows.

use std::ops::ControlFlow;

use crate::health::RotorTravel;
use crate::metrics::{Metrics, Trace};
use crate::online_metrics::OnlineMetrics;
use crate::scenario::{preset, Claim, Scenario};
use crate::sink::RowSink;

/// The presets judged under a claim (their `claim` tag), in list order.
pub fn claim_scenarios(claim: Claim) -> Vec<&'static str> {
    crate::scenario::presets::with_claim(claim).collect()
}

/// The default matrix: the checks, then every seed's presets.
pub fn default_scenarios() -> Vec<&'static str> {
    [Claim::Check, Claim::Seed000, Claim::Seed001, Claim::Seed002]
        .into_iter()
        .flat_map(claim_scenarios)
        .collect()
}

/// A run diverged when an error of a tracked reference exceeds these: position
/// [m] and yaw [rad] on a position task; roll, pitch and yaw [rad] on an attitude
/// task. A position task's roll and pitch references are each controller's own
/// intermediate commands (eq. 4 and its like), not references the user gave, so
/// they are not judged; a vehicle that loses its attitude shows in the position.
pub const DIVERGENCE_POSITION: f64 = 5.0;
pub const DIVERGENCE_ATTITUDE: f64 = 1.0;

/// Which axes a scenario is judged on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Focus {
    Position,
    Attitude,
}

pub fn focus(s: &Scenario) -> Focus {
    match s.reference {
        crate::reference::Reference::Attitude { .. } => Focus::Attitude,
        _ => Focus::Position,
    }
}

/// One run of the matrix.
#[derive(Clone, Debug)]
pub struct Row {
    pub scenario: String,
    pub controller: String,
    pub focus: Focus,
    /// "ok", "diverged", "crashed", "non-finite" or "error: …".
    pub status: String,
    pub t_end: f64,
    pub metrics: Option<Metrics>,
    /// The figure of merit: RMS of the 3-D position error, or of the attitude error.
    pub primary: f64,
    /// Decimated trace (t, focus axes and references) for plots.
    pub plot: Option<Trace>,
    /// The busiest rotor-speed command's travel over the metrics window, in hover
    /// speeds per second ([`crate::health::RotorTravel`]; above
    /// [`crate::health::RINGING_TRAVEL`] the rotors ring).
    pub rotor_travel: Option<f64>,
}

impl Row {
    pub fn stable(&self) -> bool {
        self.status == "ok"
    }
}

/// RMS over the focus axes (√(Σ RMSE²)).
pub fn primary_metric(m: &Metrics, f: Focus) -> f64 {
    let names: &[&str] = match f {
        Focus::Position => &["x", "y", "z"],
        Focus::Attitude => &["phi", "theta", "psi"],
    };
    m.axes
        .iter()
        .filter(|a| names.contains(&a.axis.as_str()))
        .map(|a| a.rmse * a.rmse)
        .sum::<f64>()
        .sqrt()
}

/// The figure a run is judged on, as `simulate` states it first: the position
/// RMSE for a position task; for an attitude task (x and y not controlled, seed
/// 001 §5.1) the attitude RMSE of [`primary_metric`], with the altitude it holds
/// and the position error that a drifting x, y makes meaningless.
pub struct Headline {
    pub what: &'static str,
    pub value: f64,
    pub unit: &'static str,
    /// What follows the figure (starts with ", ").
    pub rest: String,
}

pub fn headline(m: &Metrics, f: Focus) -> Headline {
    match f {
        Focus::Position => Headline {
            what: "position RMSE",
            value: m.position_rmse,
            unit: "m",
            rest: format!(", max {:.4} m", m.position_max),
        },
        Focus::Attitude => {
            let z = m
                .axes
                .iter()
                .find(|a| a.axis == "z")
                .map_or(f64::NAN, |a| a.rmse);
            Headline {
                what: "attitude RMSE (phi, theta, psi)",
                value: primary_metric(m, f),
                unit: "rad",
                rest: format!(
                    ", altitude RMSE {z:.4} m; x and y are not controlled in an attitude task (position RMSE {:.4} m)",
                    m.position_rmse
                ),
            }
        }
    }
}

/// The status of a run that completed: "non-finite", "diverged" (see
/// [`DIVERGENCE_POSITION`] and [`divergence`]) or "ok".
pub fn completed_status(f: Focus, m: &Metrics) -> &'static str {
    if !m.finite {
        "non-finite"
    } else if divergence(f, m).is_some() {
        "diverged"
    } else {
        "ok"
    }
}

/// The error that passed its divergence bound, in words ("the position error
/// reached 7.2 m, over the bound of 5 m"), or `None`: on a position task the 3-D
/// position error or the yaw error, on an attitude task the roll, pitch or yaw
/// error. The first that passes is named.
pub fn divergence(f: Focus, m: &Metrics) -> Option<String> {
    if f == Focus::Position && m.position_max > DIVERGENCE_POSITION {
        return Some(format!(
            "the position error reached {:.3} m, over the bound of {DIVERGENCE_POSITION} m",
            m.position_max
        ));
    }
    let angles: &[&str] = match f {
        Focus::Position => &["psi"],
        Focus::Attitude => &["phi", "theta", "psi"],
    };
    m.axes
        .iter()
        .filter(|a| angles.contains(&a.axis.as_str()))
        .find(|a| a.max_abs > DIVERGENCE_ATTITUDE)
        .map(|a| {
            format!(
                "the {} error reached {:.3} rad, over the bound of {DIVERGENCE_ATTITUDE} rad",
                a.axis, a.max_abs
            )
        })
}

/// Fly `base` with `controller`: its row of the matrix, with every
/// `plot_every`-th logged row kept for the plots (at most [`MAX_PLOT_ROWS`]).
pub fn run_one(base: &Scenario, controller: &str, plot_every: usize) -> Row {
    run_until(base, controller, plot_every, &|| false).0
}

/// [`run_one`], stopped within 1000 steps once `stop` says so (an interrupted
/// comparison): the row of a stopped run is of no use, and `None`.
pub fn run_one_until(
    base: &Scenario,
    controller: &str,
    plot_every: usize,
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<Row> {
    let row = run_until(base, controller, plot_every, stop);
    row.1.then_some(row.0)
}

/// The run of [`run_one_until`], and whether it went to its end.
fn run_until(
    base: &Scenario,
    controller: &str,
    plot_every: usize,
    stop: &(dyn Fn() -> bool + Sync),
) -> (Row, bool) {
    let mut s = base.clone();
    s.controller.name = controller.to_string();
    let f = focus(&s);
    let mut row = Row {
        scenario: s.name.clone(),
        controller: controller.to_string(),
        focus: f,
        status: String::new(),
        t_end: 0.0,
        metrics: None,
        primary: f64::NAN,
        plot: None,
        rotor_travel: None,
    };
    let mut sim = match s.build() {
        Ok(sim) => sim,
        Err(e) => {
            row.status = format!("error: {e}");
            return (row, true);
        }
    };
    // The metrics are taken online (bit for bit the batch metrics of the whole
    // trace, tests/online_metrics.rs) and only the plot's rows are kept, so a
    // flight of any length runs in bounded memory: an in-memory trace of a
    // 10^6 s flight grew by 200 MB/s until the allocation failed.
    let columns = sim.closed_loop.columns();
    let mut online = OnlineMetrics::new(&columns, s.sim.metrics_start);
    let logged = sim.total_steps / s.sim.log_every.max(1) as u64 + 1;
    let every = (plot_every as u64).max(logged.div_ceil(MAX_PLOT_ROWS));
    let mut plot = PlotRows::new(&columns, every);
    let mut travel = RotorTravel::new(&columns, s.plant.hover_omega(), s.sim.metrics_start);
    let end = sim.run_with(
        s.sim.log_every,
        &mut (&mut online, (&mut plot, &mut travel)),
        |_| {
            if stop() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    );
    if end.stopped {
        return (row, false);
    }
    row.rotor_travel = travel.busiest().map(|(_, x)| x);
    row.t_end = end.t_end;
    let m = online.finish();
    row.status = match end.status {
        crate::stepper::StepStatus::Crashed { .. } => "crashed".into(),
        crate::stepper::StepStatus::NonFinite => "non-finite".into(),
        crate::stepper::StepStatus::PlantFault => "plant fault".into(),
        crate::stepper::StepStatus::Ok => match &m {
            Some(m) => completed_status(f, m).into(),
            None => "non-finite".into(),
        },
    };
    if let Some(m) = &m {
        row.primary = primary_metric(m, f);
    }
    row.metrics = m;
    row.plot = Some(plot.trace);
    (row, true)
}

/// Most rows a run keeps for its plots: a long flight is thinned further than
/// `plot_every` asks (17 columns, 13.6 MB).
pub const MAX_PLOT_ROWS: u64 = 100_000;

/// The tracked axes and controls kept for the overlay plots.
const PLOT_COLUMNS: [&str; 17] = [
    "t",
    "x",
    "y",
    "z",
    "phi",
    "theta",
    "psi",
    "x_ref",
    "y_ref",
    "z_ref",
    "phi_ref",
    "theta_ref",
    "psi_ref",
    "U1",
    "U2",
    "U3",
    "U4",
];

/// Every `every`-th logged row, [`PLOT_COLUMNS`] only (NaN for a column the
/// run does not have).
struct PlotRows {
    idx: Vec<Option<usize>>,
    every: u64,
    seen: u64,
    trace: Trace,
}

impl PlotRows {
    fn new(columns: &[String], every: u64) -> Self {
        PlotRows {
            idx: PLOT_COLUMNS
                .iter()
                .map(|c| columns.iter().position(|n| n == c))
                .collect(),
            every: every.max(1),
            seen: 0,
            trace: Trace::new(PLOT_COLUMNS.iter().map(|c| c.to_string()).collect()),
        }
    }
}

impl RowSink for PlotRows {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        if self.seen.is_multiple_of(self.every) {
            let v: Vec<f64> = self
                .idx
                .iter()
                .map(|k| k.map(|k| row[k]).unwrap_or(f64::NAN))
                .collect();
            self.trace.push(&v);
        }
        self.seen += 1;
        ControlFlow::Continue(())
    }
}

/// The scenarios by name (unknown names are an error naming them).
pub fn scenarios(names: &[&str]) -> Result<Vec<Scenario>, String> {
    names
        .iter()
        .map(|n| {
            preset(n).ok_or_else(|| {
                crate::params::unknown_name_message("scenario", n, crate::scenario::preset_names())
            })
        })
        .collect()
}

/// A claim's verdict, from the rows.
#[derive(Clone, Debug)]
pub struct Verdict {
    pub seed: &'static str,
    pub claim: &'static str,
    /// "supported", "partly supported", "not supported" or "not tested".
    pub verdict: String,
    /// One line per scenario with the numbers.
    pub evidence: Vec<String>,
}

fn find<'a>(rows: &'a [Row], scenario: &str, controller: &str) -> Option<&'a Row> {
    rows.iter()
        .find(|r| r.scenario == scenario && r.controller == controller)
}

fn unit(f: Focus) -> &'static str {
    match f {
        Focus::Position => "m",
        Focus::Attitude => "rad",
    }
}

/// Two primary figures within this relative difference are a tie, not a win.
pub const TIE: f64 = 0.01;

/// The attitude-loop figure of a position task: RMS of the roll and pitch errors
/// against the controller's own references (how well its inner loop follows what
/// its outer loop asks), √(RMSE_φ² + RMSE_θ²) [rad].
pub fn attitude_loop_figure(r: &Row) -> Option<f64> {
    let m = r.metrics.as_ref()?;
    let sq = |n: &str| m.axes.iter().find(|a| a.axis == n).map(|a| a.rmse * a.rmse);
    Some((sq("phi")? + sq("theta")?).sqrt())
}

/// The seed-001 family: one outer loop and one in-layer attitude law
/// (docs/model.md#seed-001-controllers). On a position task a tie between two of
/// them is decided by that shared outer loop.
pub const SEED001_FAMILY: [&str; 4] = ["elm-smc", "seed001-pd", "smc", "bp-nn-smc"];

/// The practical baselines every adaptive controller's claim is also judged against.
pub const PRACTICAL: [&str; 2] = ["px4-cascade", "se3-geometric"];

/// "X beats each of `rivals` on each of `scenarios`" by the primary metric; a
/// run that is not stable loses.
fn beats(
    rows: &[Row],
    seed: &'static str,
    claim: &'static str,
    champion: &str,
    rivals: &[&str],
    scenarios: &[&str],
) -> Verdict {
    let (mut wins, mut ties, mut total, mut by_default, mut nondisc) = (0, 0, 0, 0, 0);
    let mut evidence = Vec::new();
    for sc in scenarios {
        let Some(c) = find(rows, sc, champion) else {
            continue;
        };
        let score = |r: &Row| if r.stable() { r.primary } else { f64::INFINITY };
        let mut parts = vec![format!(
            "{champion} {}",
            if c.stable() {
                format!("{:.4} {}", c.primary, unit(c.focus))
            } else {
                c.status.clone()
            }
        )];
        let mut all = true;
        for rv in rivals {
            let Some(r) = find(rows, sc, rv) else {
                continue;
            };
            total += 1;
            let (a, b) = (score(c), score(r));
            let same_outer = c.focus == Focus::Position
                && SEED001_FAMILY.contains(&champion)
                && SEED001_FAMILY.contains(rv);
            let outcome = if a.is_finite() && b.is_finite() && (a - b).abs() <= TIE * b.abs() {
                ties += 1;
                all = false;
                if same_outer {
                    nondisc += 1;
                    "tie, non-discriminating: the shared outer loop decides"
                } else {
                    "tie"
                }
            } else if a < b && !r.stable() {
                wins += 1;
                by_default += 1;
                "win by default: the rival was not stable"
            } else if a < b {
                wins += 1;
                "win"
            } else {
                all = false;
                "loss"
            };
            let inner = match (same_outer, attitude_loop_figure(c), attitude_loop_figure(r)) {
                (true, Some(x), Some(y)) => format!(
                    "; attitude loop φ/θ RMSE {x:.4} vs {y:.4} rad{}",
                    if x < y * (1.0 - TIE) {
                        ", lower"
                    } else if x > y * (1.0 + TIE) {
                        ", higher"
                    } else {
                        ", tie"
                    }
                ),
                _ => String::new(),
            };
            parts.push(format!(
                "{rv} {} ({outcome}{inner})",
                if r.stable() {
                    format!("{:.4}", r.primary)
                } else {
                    r.status.clone()
                }
            ));
        }
        evidence.push(format!(
            "`{sc}`: {} — {}",
            parts.join(", "),
            if all {
                "beats all"
            } else {
                "does not beat all"
            }
        ));
    }
    if by_default > 0 {
        evidence.push(format!(
            "{by_default} of the {wins} wins are by default (the rival run crashed or diverged); they say nothing about tracking quality"
        ));
    }
    if nondisc > 0 {
        evidence.push(format!(
            "{nondisc} of the {ties} ties are non-discriminating: position tasks where both controllers share the seed-001 outer loop, so the position error says nothing about the attitude laws being compared (their attitude-loop figures are shown beside)"
        ));
    }
    let verdict = if total == 0 {
        "not tested".into()
    } else if wins == total && by_default == 0 {
        "supported".into()
    } else if wins == total {
        format!("supported, but {by_default} of {total} wins are by default")
    } else if wins == 0 {
        format!("not supported (0 of {total} pairwise comparisons won, {ties} tied)")
    } else {
        format!("partly supported ({wins} of {total} pairwise comparisons won, {ties} tied within {:.0} %)", TIE * 100.0)
    };
    Verdict {
        seed,
        claim,
        verdict,
        evidence,
    }
}

/// The three seed claims, judged by the primary metric of each scenario.
pub fn verdicts(rows: &[Row]) -> Vec<Verdict> {
    let mut v = vec![
        beats(
            rows,
            "seed 001",
            "ELM-SMC beats PD, standard SMC and SMC with a BP network (and the practical baselines)",
            "elm-smc",
            &["seed001-pd", "smc", "bp-nn-smc", PRACTICAL[0], PRACTICAL[1]],
            &claim_scenarios(Claim::Seed001),
        ),
        beats(
            rows,
            "seed 002",
            "Adaptive fuzzy quantized DSC beats LQR and backstepping-SMC (and the practical baselines)",
            "fuzzy-dsc",
            &["lqr", "backstepping-smc", PRACTICAL[0], PRACTICAL[1]],
            &claim_scenarios(Claim::Seed002),
        ),
    ];
    // seed 000: the dual-NN SMC flies the seed-000 scenario (disturbances, +50 %)
    // robustly; judged against every other controller on that scenario.
    let others: Vec<&str> = rows
        .iter()
        .filter(|r| r.scenario == "seed000" && r.controller != "dual-nn-smc")
        .map(|r| r.controller.as_str())
        .collect();
    let mut s0 = beats(
        rows,
        "seed 000",
        "Dual-NN SMC tracks robustly under the eq. 33 disturbances and +50 % parameters (here: better than every other controller)",
        "dual-nn-smc",
        &others,
        &claim_scenarios(Claim::Seed000),
    );
    if let Some(r) = find(rows, "seed000", "dual-nn-smc") {
        s0.evidence.push(format!(
            "dual-nn-smc (robust default) on `seed000`: status {}, position RMSE {:.4} m; the paper's exact laws, chattering and long flights side by side: see the dual-NN SMC section below",
            r.status, r.primary
        ));
    }
    v.push(s0);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A long flight keeps at most MAX_PLOT_ROWS plot rows (its metrics are
    /// online), and its metrics are those of the whole in-memory trace.
    #[test]
    fn a_long_flight_runs_in_bounded_memory() {
        let mut s = crate::scenario::preset("hover").unwrap();
        s.sim.duration = 250.0;
        let row = run_one(&s, "pd", 1);
        let plot = row.plot.as_ref().unwrap();
        // 250,000 logged rows, every 3rd kept
        assert_eq!(plot.nrows(), 83_334);
        assert!(plot.nrows() as u64 <= MAX_PLOT_ROWS);
        assert_eq!(row.status, "ok");
        let mut short = s.clone();
        short.sim.duration = 20.0;
        short.controller.name = "pd".into();
        let batch = short.build().unwrap().run(1, |_| {});
        let m = crate::metrics::compute(&batch.trace, short.sim.metrics_start);
        let online = run_one(&short, "pd", 20);
        assert_eq!(format!("{:?}", online.metrics), format!("{m:?}"));
        assert_eq!(online.plot.unwrap().nrows(), 1000);
    }

    #[test]
    fn a_position_task_is_judged_on_position_and_yaw_only() {
        let mut s = crate::scenario::preset("hover").unwrap();
        s.sim.duration = 2.0;
        s.sim.metrics_start = 0.5;
        let r = s.build().unwrap().run(1, |_| {});
        let mut m = crate::metrics::compute(&r.trace, 0.5).unwrap();
        assert_eq!(completed_status(Focus::Position, &m), "ok");
        let set = |m: &mut Metrics, axis: &str, v: f64| {
            m.axes.iter_mut().find(|a| a.axis == axis).unwrap().max_abs = v;
        };
        // a roll reference of a position task is the controller's own command
        set(&mut m, "phi", 1.2);
        assert_eq!(completed_status(Focus::Position, &m), "ok");
        assert_eq!(completed_status(Focus::Attitude, &m), "diverged");
        set(&mut m, "phi", 0.0);
        set(&mut m, "psi", 1.2);
        assert_eq!(completed_status(Focus::Position, &m), "diverged");
        set(&mut m, "psi", 0.0);
        m.position_max = 6.0;
        assert_eq!(completed_status(Focus::Position, &m), "diverged");
        assert_eq!(completed_status(Focus::Attitude, &m), "ok");
        m.finite = false;
        assert_eq!(completed_status(Focus::Position, &m), "non-finite");
    }
}
