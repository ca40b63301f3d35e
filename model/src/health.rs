//! Run-health checks, computed row by row over the metrics window: the warnings a
//! user should see next to the metrics, because a run can end "ok" and still be
//! unsound.
//!
//! - **Saturation**: the mixer could not give the request (thrust clamped or torques
//!   scaled, docs/model.md#mixer) for more than [`SATURATION_SHARE`] of the window.
//! - **Tilt**: roll or pitch came within [`TILT_FRACTION`] of the tilt limit
//!   `controller.tilt_max` (docs/model.md#virtual-control).
//! - **Adapted estimates** (controller signals declared with [`VarSpec::adapted`]):
//!   *at the bound*: |value| within [`BOUND_TOLERANCE`] of its projection bound (a
//!   gain of the controller's own table) for at least [`AT_BOUND_SHARE`] of the
//!   window; *growing without limit*: the largest |value| rises in every quarter of
//!   the window, to at least [`GROWTH_RATIO`] times the first quarter's, and the rise
//!   does not slow down (the last quarter's increase is at least half the second's),
//!   which tells a drift (the paper laws' k̂) from an estimate that converges,
//!   once it is visible at all (at least [`GROWTH_FLOOR`] of its bound, or of one
//!   unit without one: a rise from 1e-31 to 1e-20 is rounding);
//!   *not finite*: the estimate is NaN or infinite in some row. The commands can
//!   stay finite (a clamp or a saturation passes a number on), so the run goes
//!   on and ends "ok" while its adaptation has diverged.
//!
//! - **Rotor ringing**: a rotor-speed command travels more than [`RINGING_TRAVEL`]
//!   hover speeds per second over the window (its total variation): the run can
//!   track well and end "ok" while the attitude loop rings through the actuator's
//!   lag and the commands swing across most of their range.
//!
//! Only the signals' declarations are read: no check knows a controller.
//!
//! One check comes before the flight, from the plant's parameters alone
//! ([`hover_warning`]): rotors that cannot carry the weight even at `omega_max`.
//! Such a run still ends "ok" (it sits on the ground, or falls to it, saturated),
//! and the saturation share alone does not say why.

use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use crate::params::{Num, VarSpec};
use crate::quadrotor::QuadParams;
use crate::sink::RowSink;

pub const SATURATION_SHARE: f64 = 0.10;
pub const TILT_FRACTION: f64 = 0.9;
pub const AT_BOUND_SHARE: f64 = 0.05;
pub const BOUND_TOLERANCE: f64 = 1e-3;
pub const GROWTH_RATIO: f64 = 1.5;
/// The least last-quarter |value| that can be a drift: this share of the
/// estimate's projection bound, or of one unit when it has none.
pub const GROWTH_FLOOR: f64 = 1e-6;
/// A rotor-speed command that travels more than this many times the hover
/// speed per second over the window (its total variation over every control
/// step, [`RowSink::control_step`]) rings. Over the 121 preset flights (11 presets × 11 controllers), the
/// position flights stay at 0.11 or below and the attitude steps and tracking at
/// 0.61 or below, but for three that ring at 2.1 to 8.
pub const RINGING_TRAVEL: f64 = 1.0;
/// The rotor-speed command columns the ringing check reads.
pub const ROTOR_COMMANDS: [&str; 4] = ["omega1", "omega2", "omega3", "omega4"];

/// One warning: its kind (`saturation`, `tilt`, `adapted_at_bound`,
/// `adapted_growth`, `adapted_non_finite`, `rotor_ringing`, `cannot_hover`), the
/// signal it is about, and the sentence shown.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HealthWarning {
    pub kind: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub signal: Option<String>,
    pub message: String,
}

/// At most four decimals, in scientific notation outside [0.01, 1e5).
fn num(v: f64) -> String {
    if v == 0.0 || (0.01..1e5).contains(&v.abs()) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.3e}")
    }
}

/// `cannot_hover`: the four rotors at `omega_max` cannot carry the plant's weight,
/// from the start or after the first parameter change (at time t, mass × factor)
/// that makes it so. `None` when every mass the run flies can hover.
pub fn hover_warning(
    plant: &QuadParams,
    mass_changes: impl IntoIterator<Item = (f64, f64)>,
) -> Option<HealthWarning> {
    let first = std::iter::once((None, 1.0))
        .chain(mass_changes.into_iter().map(|(t, m)| (Some(t), m)))
        .find(|(_, m)| !plant.scaled(*m, 1.0, 1.0).can_hover())?;
    let (t, factor) = first;
    let p = plant.scaled(factor, 1.0, 1.0);
    let when = match t {
        None => String::new(),
        Some(t) => format!(
            " from the parameter change at t = {} s (mass × {})",
            Num(t),
            Num(factor)
        ),
    };
    Some(HealthWarning {
        kind: "cannot_hover".into(),
        signal: None,
        message: format!(
            "this plant cannot hover{when}: its weight needs {:.1} rad/s on every rotor, above omega_max = {} rad/s",
            p.hover_omega(),
            Num(p.omega_max)
        ),
    })
}

struct Watch {
    name: &'static str,
    unit: &'static str,
    col: usize,
    /// (gain name, bound value)
    bound: Option<(&'static str, f64)>,
    quarter_max: [f64; 4],
    seen: [bool; 4],
    at_bound: u64,
    exceeded: bool,
    /// Rows where the value is not finite, and the first such time.
    non_finite: u64,
    first_non_finite: f64,
}

/// A [`RowSink`] that accumulates the checks; [`HealthMonitor::warnings`] reads them.
pub struct HealthMonitor {
    t: Option<usize>,
    phi: Option<usize>,
    theta: Option<usize>,
    saturated: Option<usize>,
    window: (f64, f64),
    tilt_max: f64,
    rows: u64,
    saturated_rows: u64,
    tilt_peak: (f64, f64),
    near_tilt: u64,
    watches: Vec<Watch>,
    travel: RotorTravel,
}

/// The rotor-speed commands' travel from `t0` on: each one's total variation per
/// second, in hover speeds ([`RotorTravel::busiest`]), over every control step
/// when the run gives them ([`RowSink::control_step`]), else over the rows. A
/// row sink, shared by the ringing check and the campaigns' `rotor_travel` column.
pub struct RotorTravel {
    t: Option<usize>,
    t0: f64,
    /// (name, index in [`ROTOR_COMMANDS`], column) of each rotor command logged.
    rotors: Vec<(&'static str, usize, usize)>,
    last: [f64; 4],
    total: [f64; 4],
    hover_omega: f64,
    /// The first and the last time of the rows (or steps) seen.
    span: (f64, f64),
    /// [`RowSink::control_step`] has been called: the travel is summed over every
    /// control step, and the rows are not read.
    stepped: bool,
}

impl RotorTravel {
    /// The [`ROTOR_COMMANDS`] of `columns`, from `t0` on, against `hover_omega`.
    pub fn new(columns: &[String], hover_omega: f64, t0: f64) -> Self {
        let col = |n: &str| columns.iter().position(|c| c == n);
        RotorTravel {
            t: col("t"),
            t0,
            rotors: ROTOR_COMMANDS
                .iter()
                .enumerate()
                .filter_map(|(k, &n)| Some((n, k, col(n)?)))
                .collect(),
            last: [f64::NAN; 4],
            total: [0.0; 4],
            hover_omega,
            span: (f64::NAN, f64::NAN),
            stepped: false,
        }
    }

    /// The busiest rotor and its travel [hover speeds per second]; `None` before
    /// two rows, or without the columns.
    pub fn busiest(&self) -> Option<(&'static str, f64)> {
        let seconds = self.span.1 - self.span.0;
        self.rotors
            .iter()
            .enumerate()
            .map(|(i, (name, ..))| (*name, self.total[i] / seconds / self.hover_omega))
            .filter(|(_, travel)| travel.is_finite())
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

impl RotorTravel {
    /// Add the commands at time `t`; `omega(k)` is the command of
    /// `ROTOR_COMMANDS[k]`.
    fn add(&mut self, t: f64, omega: impl Fn(usize) -> f64) {
        if t.is_nan() || t < self.t0 - 1e-12 {
            return;
        }
        if self.span.0.is_nan() {
            self.span.0 = t;
        }
        self.span.1 = t;
        for (i, &(_, k, _)) in self.rotors.iter().enumerate() {
            let v = omega(k);
            if self.last[i].is_finite() && v.is_finite() {
                self.total[i] += (v - self.last[i]).abs();
            }
            self.last[i] = v;
        }
    }
}

impl RowSink for RotorTravel {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        if !self.stepped {
            let t = self.t.map_or(f64::NAN, |c| row[c]);
            let mut cols = [0; 4];
            for &(_, k, col) in &self.rotors {
                cols[k] = col;
            }
            self.add(t, |k| row[cols[k]]);
        }
        ControlFlow::Continue(())
    }

    /// The travel over every step, the same for any `log_every`.
    fn control_step(&mut self, t: f64, _wrench: &[f64; 4], omega: &[f64; 4]) {
        self.stepped = true;
        self.add(t, |k| omega[k]);
    }
}

impl HealthMonitor {
    /// `columns` of the log; `signals` the controller's signal table (its columns
    /// are looked up by name); `gain` the value of a gain of the controller's table
    /// by name; `tilt_max` the tilt limit; `hover_omega` the rotor speed that
    /// carries the plant's weight; the checks cover t in `window`.
    pub fn new(
        columns: &[String],
        signals: &'static [VarSpec],
        gain: impl Fn(&str) -> Option<f64>,
        (tilt_max, hover_omega): (f64, f64),
        window: (f64, f64),
    ) -> Self {
        let col = |n: &str| columns.iter().position(|c| c == n);
        let watches = signals
            .iter()
            .filter_map(|v| {
                let a = v.adapted?;
                Some(Watch {
                    name: v.name,
                    unit: v.unit,
                    col: col(v.name)?,
                    bound: a
                        .bound
                        .and_then(|(g, k)| gain(g).map(|x| (g, k * x)))
                        .filter(|(_, b)| b.is_finite() && *b > 0.0),
                    quarter_max: [0.0; 4],
                    seen: [false; 4],
                    at_bound: 0,
                    exceeded: false,
                    non_finite: 0,
                    first_non_finite: f64::NAN,
                })
            })
            .collect();
        HealthMonitor {
            t: col("t"),
            phi: col("phi"),
            theta: col("theta"),
            saturated: col("saturated"),
            window,
            tilt_max,
            rows: 0,
            saturated_rows: 0,
            tilt_peak: (0.0, f64::NAN),
            near_tilt: 0,
            watches,
            travel: RotorTravel::new(columns, hover_omega, window.0),
        }
    }

    /// The warnings of the rows seen so far.
    pub fn warnings(&self) -> Vec<HealthWarning> {
        let mut out = Vec::new();
        if self.rows == 0 {
            return out;
        }
        let share = |n: u64| n as f64 / self.rows as f64;
        let sat = share(self.saturated_rows);
        if sat > SATURATION_SHARE {
            out.push(HealthWarning {
                kind: "saturation".into(),
                signal: None,
                message: format!(
                    "the mixer saturated {:.1} % of the metrics window (warning above {:.0} %): the controller asks for more thrust or torque than the rotors can give",
                    100.0 * sat,
                    100.0 * SATURATION_SHARE
                ),
            });
        }
        let (peak, at) = self.tilt_peak;
        if peak >= TILT_FRACTION * self.tilt_max {
            out.push(HealthWarning {
                kind: "tilt".into(),
                signal: None,
                message: format!(
                    "roll/pitch reached {peak:.3} rad at t = {at:.2} s, {:.0} % of the tilt limit {} rad; {:.1} % of the window above {:.0} % of it",
                    100.0 * peak / self.tilt_max,
                    self.tilt_max,
                    100.0 * share(self.near_tilt),
                    100.0 * TILT_FRACTION
                ),
            });
        }
        if let Some((name, travel)) = self.travel.busiest().filter(|(_, x)| *x > RINGING_TRAVEL) {
            out.push(HealthWarning {
                kind: "rotor_ringing".into(),
                signal: Some(name.into()),
                message: format!(
                    "the rotor-speed commands ring: {name} travels {travel:.2} times the hover speed per second over the metrics window (total variation over every control step; warning above {RINGING_TRAVEL}), as an attitude loop ringing through the actuator's lag does"
                ),
            });
        }
        for w in &self.watches {
            if w.non_finite > 0 {
                out.push(HealthWarning {
                    kind: "adapted_non_finite".into(),
                    signal: Some(w.name.into()),
                    message: format!(
                        "{} is not finite from t = {:.3} s ({:.1} % of the metrics window): the adaptation diverged, whatever the commands look like",
                        w.name,
                        w.first_non_finite,
                        100.0 * share(w.non_finite)
                    ),
                });
                continue;
            }
            if let Some((gain, b)) = w.bound {
                let s = share(w.at_bound);
                if !w.exceeded && s >= AT_BOUND_SHARE {
                    out.push(HealthWarning {
                        kind: "adapted_at_bound".into(),
                        signal: Some(w.name.into()),
                        message: format!(
                            "{} sits at its bound {} {} (from the gain {gain}) for {:.1} % of the metrics window: the projection, not the adaptation law, sets it",
                            w.name, num(b), w.unit, 100.0 * s
                        ),
                    });
                }
            }
            let m = w.quarter_max;
            let rising = w.seen.iter().all(|s| *s) && m[0] < m[1] && m[1] < m[2] && m[2] < m[3];
            // numerically nothing (an estimate that starts at zero and grows
            // by rounding, 1e-31 to 1e-20) is no drift, however fast it rises
            let scale = w.bound.map_or(1.0, |(_, b)| b.abs());
            let visible = m[3] >= GROWTH_FLOOR * scale;
            if rising
                && visible
                && m[3] >= GROWTH_RATIO * m[0]
                && m[3] - m[2] >= 0.5 * (m[1] - m[0])
            {
                out.push(HealthWarning {
                    kind: "adapted_growth".into(),
                    signal: Some(w.name.into()),
                    message: format!(
                        "{} grows without limit: its largest |value| in each quarter of the metrics window is {}, {}, {}, {} {}",
                        w.name, num(m[0]), num(m[1]), num(m[2]), num(m[3]), w.unit
                    ),
                });
            }
        }
        out
    }
}

impl RowSink for HealthMonitor {
    fn control_step(&mut self, t: f64, wrench: &[f64; 4], omega: &[f64; 4]) {
        self.travel.control_step(t, wrench, omega);
    }

    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        let t = self.t.map_or(f64::NAN, |c| row[c]);
        let (t0, t1) = self.window;
        if t.is_nan() || t < t0 - 1e-12 {
            return ControlFlow::Continue(());
        }
        self.rows += 1;
        let _ = self.travel.push(row);
        if self.saturated.is_some_and(|c| row[c] > 0.5) {
            self.saturated_rows += 1;
        }
        let tilt = [self.phi, self.theta]
            .iter()
            .flatten()
            .map(|&c| row[c].abs())
            .fold(0.0, f64::max);
        if tilt > self.tilt_peak.0 {
            self.tilt_peak = (tilt, t);
        }
        if tilt >= TILT_FRACTION * self.tilt_max {
            self.near_tilt += 1;
        }
        let q = if t1 > t0 {
            (((t - t0) / (t1 - t0)) * 4.0).floor().clamp(0.0, 3.0) as usize
        } else {
            0
        };
        for w in &mut self.watches {
            let v = row[w.col].abs();
            if !v.is_finite() {
                if w.non_finite == 0 {
                    w.first_non_finite = t;
                }
                w.non_finite += 1;
                continue;
            }
            w.quarter_max[q] = w.quarter_max[q].max(v);
            w.seen[q] = true;
            if let Some((_, b)) = w.bound {
                if v > b * (1.0 + BOUND_TOLERANCE) {
                    w.exceeded = true;
                } else if v >= b * (1.0 - BOUND_TOLERANCE) {
                    w.at_bound += 1;
                }
            }
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static SIGNALS: &[VarSpec] = &crate::signal_table![
        k_hat: "N", "adaptive gain", adapted(k_max);
        drift: "N", "drifting estimate", adapted;
        settles: "N", "converging estimate", adapted;
        e: "m", "tracking error";
    ];

    fn monitor(rows: impl Iterator<Item = [f64; 8]>) -> Vec<HealthWarning> {
        let cols: Vec<String> = [
            "t",
            "phi",
            "theta",
            "saturated",
            "k_hat",
            "drift",
            "settles",
            "e",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let gain = |g: &str| (g == "k_max").then_some(2.0);
        let mut m = HealthMonitor::new(&cols, SIGNALS, gain, (0.6, 400.0), (0.0, 10.0));
        for r in rows {
            let _ = m.push(&r);
        }
        m.warnings()
    }

    #[test]
    fn each_check_fires_on_its_case_and_only_on_it() {
        let w = monitor((0..1000).map(|k| {
            let t = k as f64 * 0.01;
            [
                t,
                0.57 * (t * 0.5).sin(), // reaches 95 % of the tilt limit
                0.0,
                if k % 4 == 0 { 1.0 } else { 0.0 }, // 25 % saturated
                (t).min(2.0),                       // at its bound 2.0 from t = 2 s
                0.3 * t * t,                        // drifts faster and faster
                1.0 - (-t).exp(),                   // converges
                (t * 3.0).sin(),                    // not adapted: never watched
            ]
        }));
        let kinds: Vec<(&str, Option<&str>)> = w
            .iter()
            .map(|x| (x.kind.as_str(), x.signal.as_deref()))
            .collect();
        assert!(kinds.contains(&("saturation", None)), "{w:#?}");
        assert!(kinds.contains(&("tilt", None)), "{w:#?}");
        assert!(
            kinds.contains(&("adapted_at_bound", Some("k_hat"))),
            "{w:#?}"
        );
        assert!(kinds.contains(&("adapted_growth", Some("drift"))), "{w:#?}");
        assert!(
            !kinds
                .iter()
                .any(|k| k.1 == Some("settles") || k.1 == Some("e")),
            "{w:#?}"
        );
        assert_eq!(w.len(), 4, "{w:#?}");
    }

    #[test]
    fn a_drift_too_small_to_matter_is_not_a_warning() {
        let w = monitor((0..1000).map(|k| {
            let t = k as f64 * 0.01;
            [t, 0.0, 0.0, 0.0, 1.0, 1e-20 * t.powi(8), 1.0, 0.0]
        }));
        assert!(w.is_empty(), "{w:#?}");
        let w = monitor((0..1000).map(|k| {
            let t = k as f64 * 0.01;
            [t, 0.0, 0.0, 0.0, 1.0, 1e-3 * t * t, 1.0, 0.0]
        }));
        assert_eq!(w.len(), 1, "{w:#?}");
        assert_eq!(w[0].kind, "adapted_growth");
    }

    #[test]
    fn a_non_finite_estimate_is_named_with_its_first_time() {
        let w = monitor((0..1000).map(|k| {
            let t = k as f64 * 0.01;
            let settles = if t >= 7.5 { f64::NAN } else { 1.0 - (-t).exp() };
            [t, 0.0, 0.0, 0.0, 1.0, 1.0, settles, 0.0]
        }));
        assert_eq!(w.len(), 1, "{w:#?}");
        assert_eq!(w[0].kind, "adapted_non_finite");
        assert_eq!(w[0].signal.as_deref(), Some("settles"));
        assert!(
            w[0].message.contains("from t = 7.500 s (25.0 % of"),
            "{}",
            w[0].message
        );
    }

    /// Rotor commands that swing by ±100 rad/s at 5 Hz around a 200 rad/s hover
    /// travel 10 hover speeds a second and ring; a slow ±10 rad/s manoeuvre at
    /// 0.5 Hz (0.1 a second) does not. The loudest rotor is named.
    #[test]
    fn rotor_commands_that_swing_ring_and_a_manoeuvre_does_not() {
        let cols: Vec<String> = ["t", "omega1", "omega2", "omega3", "omega4"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let run = |amplitude: f64, hz: f64| {
            let mut m = HealthMonitor::new(&cols, &[], |_| None, (0.6, 200.0), (0.0, 10.0));
            for k in 0..10_000 {
                let t = k as f64 * 1e-3;
                let swing = amplitude * (std::f64::consts::TAU * hz * t).sin();
                let _ = m.push(&[t, 200.0 + swing, 200.0 - swing, 200.0 + 0.5 * swing, 200.0]);
            }
            m.warnings()
        };
        let w = run(100.0, 5.0);
        assert_eq!(w.len(), 1, "{w:#?}");
        assert_eq!(
            (w[0].kind.as_str(), w[0].signal.as_deref()),
            ("rotor_ringing", Some("omega1"))
        );
        assert!(
            w[0].message.contains("travels 10.00 times the hover speed"),
            "{}",
            w[0].message
        );
        assert!(run(10.0, 0.5).is_empty());
    }

    #[test]
    fn a_calm_run_has_no_warning() {
        let w = monitor((0..1000).map(|k| {
            let t = k as f64 * 0.01;
            [t, 0.1, -0.1, 0.0, 1.0, 0.5, 0.5, 0.0]
        }));
        assert!(w.is_empty(), "{w:#?}");
    }

    #[test]
    fn a_bound_that_is_exceeded_is_not_enforced() {
        // the paper's laws: no projection, the value passes the gain's value
        let w = monitor((0..1000).map(|k| {
            let t = k as f64 * 0.01;
            [
                t,
                0.0,
                0.0,
                0.0,
                if t < 5.0 { 2.0 } else { 3.0 },
                0.0,
                0.0,
                0.0,
            ]
        }));
        assert!(!w.iter().any(|x| x.kind == "adapted_at_bound"), "{w:#?}");
    }

    #[test]
    fn a_plant_the_rotors_cannot_lift_is_named_with_the_change_that_makes_it_so() {
        let p = QuadParams::default();
        let limit = (p.omega_max / p.hover_omega()).powi(2); // mass factor at the limit
        assert!(hover_warning(&p, []).is_none());
        assert!(
            hover_warning(&p, [(3.0, 0.999 * limit)]).is_none(),
            "below the limit it hovers"
        );
        let w = hover_warning(&p, [(1.0, 0.5), (3.0, 1.01 * limit), (4.0, 9.0)]).unwrap();
        assert_eq!(w.kind, "cannot_hover");
        assert!(w.message.contains("at t = 3 s"), "{}", w.message);
        let heavy = p.scaled(2.0 * limit, 1.0, 1.0);
        let w = hover_warning(&heavy, []).unwrap();
        assert!(!w.message.contains("parameter change"), "{}", w.message);
        assert!(w
            .message
            .contains(&format!("omega_max = {} rad/s", p.omega_max)));
    }
}
