//! The metrics of docs/model.md#metrics computed row by row while a run streams, so that nothing
//! grows with the run's duration. The definitions are those of
//! [`metrics::compute`](crate::metrics::compute), and so are the results, bit for
//! bit: every sum is accumulated in the same order, from the same starting value.
//!
//! Each row is processed when the next one arrives, since a row's weight `dt` is
//! the time to the next row (the last row reuses the spacing before it).
//! Two metrics depend on quantities known only at the end of the run:
//! - settling time: the band is 2 % of the reference's whole-run range, so the
//!   row after the last |e| above the band is known only at the end. The band
//!   can only grow as rows arrive, so we keep the strict suffix maxima of |e|
//!   that are above the current band (a short stack once the run settles).
//! - overshoot: the final reference value and whether the reference rests over
//!   the last quarter of the rows. The extreme excursion needs only the min and
//!   max of the state; the rest test needs the reference values of the last
//!   quarter, kept as runs of equal values and pruned as soon as two of them are
//!   too far apart to both lie within the rest tolerance.

use std::collections::VecDeque;
use std::ops::ControlFlow;

use crate::metrics::{axis_error, AxisMetrics, ControlMetrics, Metrics, AXES, CONTROLS};
use crate::sink::RowSink;

/// The starting value of `Iterator::sum` for f64: the batch code sums with it, so
/// the online sums start from it too.
fn sum_zero() -> f64 {
    std::iter::empty::<f64>().sum()
}

/// The rest tolerance of `metrics::compute`: |v - rf| <= 1e-9 (1 + |rf|).
fn rest_tol(rf: f64) -> f64 {
    1e-9 * (1.0 + rf.abs())
}

/// Whether the reference values `a` and `v` are too far apart for both to be
/// within the rest tolerance of any final value (2 tolerances, with margin).
fn too_far(a: f64, v: f64) -> bool {
    (a - v).abs() > 4e-9 * (1.0 + v.abs())
}

/// Reference values from (a lower bound of) the start of the last quarter on.
#[derive(Clone, Debug, Default)]
struct RestWindow {
    /// Runs of equal values: (index of the run's first row, value); contiguous,
    /// the last run ends at the newest row.
    runs: VecDeque<(u64, f64)>,
    /// Every window starting at or before this row contains two values that
    /// cannot both be at rest (or a non-finite value).
    broken_upto: Option<u64>,
}

impl RestWindow {
    fn push(&mut self, i: u64, v: f64) {
        if !v.is_finite() {
            // (NaN - rf) and (inf - rf) never pass the rest test
            self.runs.clear();
            self.broken_upto = Some(i);
            return;
        }
        if let Some(k) = self.runs.iter().rposition(|&(_, a)| too_far(a, v)) {
            let end = self.runs.get(k + 1).map_or(i - 1, |&(f, _)| f - 1);
            self.broken_upto = Some(end);
            self.runs.drain(..=k);
        }
        match self.runs.back() {
            Some(&(_, a)) if a == v => {}
            _ => self.runs.push_back((i, v)),
        }
        // the final window starts at j(n) = n - n/4 - 1 >= j(rows so far)
        let n = i + 1;
        let j_min = n - n / 4 - 1;
        while self.runs.len() >= 2 && self.runs[1].0 <= j_min {
            self.runs.pop_front();
        }
    }

    /// `r[j..].iter().all(|&v| (v - rf).abs() <= tol)` for j = n - n/4 - 1.
    fn at_rest(&self, n: u64, rf: f64) -> bool {
        let j = n - n / 4 - 1;
        if self.broken_upto.is_some_and(|b| b >= j) {
            return false;
        }
        let start = self.runs.iter().rposition(|&(f, _)| f <= j).unwrap_or(0);
        let (lo, hi) = self
            .runs
            .iter()
            .skip(start)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, v)| {
                (a.min(v), b.max(v))
            });
        // v -> (v - rf) is monotone in floating point, so the extremes decide
        let tol = rest_tol(rf);
        (lo - rf).abs() <= tol && (hi - rf).abs() <= tol
    }
}

#[derive(Clone, Debug)]
struct AxisAcc {
    name: &'static str,
    unit: &'static str,
    y: usize,
    r: usize,
    /// Index in [`AXES`].
    k: usize,
    /// One of x, y, z: part of the position error.
    position: bool,
    sq: f64,
    abs: f64,
    max_abs: f64,
    r_lo: f64,
    r_hi: f64,
    r0: f64,
    r_last: f64,
    y_lo: f64,
    y_hi: f64,
    /// Strict suffix maxima of |e| above the current band: (|e|, time of the
    /// next row, or None for the last row), values decreasing.
    settle: Vec<(f64, Option<f64>)>,
    rest: RestWindow,
}

impl AxisAcc {
    fn band(&self) -> f64 {
        0.02 * (self.r_hi - self.r_lo).max(1.0)
    }
}

#[derive(Clone, Debug)]
struct ControlAcc {
    name: &'static str,
    col: usize,
    /// Index in [`CONTROLS`], and in the wrench of [`RowSink::control_step`].
    k: usize,
    effort: f64,
    tv: f64,
    prev: Option<f64>,
}

/// A [`RowSink`] that computes [`Metrics`] over rows with t >= `window_start`,
/// equal to `metrics::compute` on the same rows.
#[derive(Clone, Debug)]
pub struct OnlineMetrics {
    window_start: f64,
    ncols: usize,
    t: Option<usize>,
    saturated: Option<usize>,
    axes: Vec<AxisAcc>,
    controls: Vec<ControlAcc>,
    /// Rows received.
    n: u64,
    /// The newest row, processed when the next one gives its dt.
    pending: Vec<f64>,
    /// Time of the row before `pending`.
    prev_t: f64,
    t0: f64,
    /// Index of the first row in the window.
    first: Option<u64>,
    first_t: f64,
    span: f64,
    pos: f64,
    pos_max: f64,
    att_max: f64,
    saturation: f64,
    finite: bool,
    /// [`RowSink::control_step`] has been called: the effort and the chattering
    /// are summed over every control step of the window, not over the rows.
    stepped: bool,
    /// The newest step in the window (its time and wrench), added when the next
    /// one gives its dt, and the spacing before it.
    step_pending: Option<(f64, [f64; 4])>,
    step_dt: f64,
    /// The newest step, in the window or not: the window of a run that ended
    /// before it is its last step, as it is its last row.
    step_last: Option<(f64, [f64; 4])>,
}

impl OnlineMetrics {
    pub fn new(columns: &[String], window_start: f64) -> Self {
        let idx = |name: &str| columns.iter().position(|c| c == name);
        let axes = AXES
            .iter()
            .enumerate()
            .filter_map(|(k, &(name, rname, unit))| {
                Some(AxisAcc {
                    name,
                    unit,
                    y: idx(name)?,
                    r: idx(rname)?,
                    k,
                    position: k < 3,
                    sq: 0.0,
                    abs: 0.0,
                    max_abs: 0.0,
                    r_lo: f64::INFINITY,
                    r_hi: f64::NEG_INFINITY,
                    r0: f64::NAN,
                    r_last: f64::NAN,
                    y_lo: f64::INFINITY,
                    y_hi: f64::NEG_INFINITY,
                    settle: Vec::new(),
                    rest: RestWindow::default(),
                })
            })
            .collect();
        let controls = CONTROLS
            .iter()
            .enumerate()
            .filter_map(|(k, &name)| {
                Some(ControlAcc {
                    name,
                    col: idx(name)?,
                    k,
                    effort: sum_zero(),
                    tv: sum_zero(),
                    prev: None,
                })
            })
            .collect();
        OnlineMetrics {
            window_start,
            ncols: columns.len(),
            t: idx("t"),
            saturated: idx("saturated"),
            axes,
            controls,
            n: 0,
            pending: Vec::with_capacity(columns.len()),
            prev_t: f64::NAN,
            t0: f64::NAN,
            first: None,
            first_t: f64::NAN,
            span: sum_zero(),
            pos: 0.0,
            pos_max: 0.0,
            att_max: 0.0,
            saturation: sum_zero(),
            finite: true,
            stepped: false,
            step_pending: None,
            step_dt: f64::NAN,
            step_last: None,
        }
    }

    /// Rows received so far.
    pub fn rows(&self) -> u64 {
        self.n
    }

    /// Row `i` (the pending one) with its weight `dt`; `t_next` is the time of the
    /// row after it, `None` for the last row.
    fn process(&mut self, i: u64, dt: f64, t_next: Option<f64>, is_last: bool) {
        let row = &self.pending;
        let t = self.t.map_or(f64::NAN, |c| row[c]);
        if self.first.is_none() && (t >= self.window_start - 1e-12 || is_last) {
            self.first = Some(i);
            self.first_t = t;
        }
        // settling (all rows)
        for a in &mut self.axes {
            let e = axis_error(a.k, row[a.r], row[a.y]).abs();
            while a.settle.last().is_some_and(|&(v, _)| v <= e) {
                a.settle.pop();
            }
            if e > a.band() {
                a.settle.push((e, t_next));
            }
        }
        let Some(first) = self.first else { return };
        self.span += dt;
        let (mut pos_sq, mut att_sq) = (0.0, 0.0);
        for a in &mut self.axes {
            let e = axis_error(a.k, row[a.r], row[a.y]);
            if a.position {
                pos_sq += e * e;
            } else {
                att_sq += e * e;
            }
            a.sq += e * e * dt;
            a.abs += e.abs() * dt;
            a.max_abs = a.max_abs.max(e.abs());
        }
        self.pos += pos_sq * dt;
        self.pos_max = self.pos_max.max(pos_sq.sqrt());
        self.att_max = self.att_max.max(att_sq.sqrt());
        for c in &mut self.controls {
            if self.stepped {
                break;
            }
            let u = row[c.col];
            c.effort += u * u * dt;
            if i > first {
                if let Some(p) = c.prev {
                    c.tv += (u - p).abs();
                }
            }
            c.prev = Some(u);
        }
        if let Some(s) = self.saturated {
            if row[s] > 0.5 {
                self.saturation += dt;
            }
        }
    }

    /// The effort of the pending step, held for `dt`.
    fn add_pending_step(&mut self, dt: f64) {
        if let Some((_, w)) = self.step_pending {
            for c in &mut self.controls {
                c.effort += w[c.k] * w[c.k] * dt;
            }
        }
    }

    /// The metrics of the rows received, as `metrics::compute` gives them for the
    /// same rows (with the effort and the chattering of every control step when
    /// the run gave them, [`RowSink::control_step`]); `None` without a time
    /// column or with fewer than two rows.
    pub fn finish(mut self) -> Option<Metrics> {
        self.t?;
        let n = self.n;
        if n < 2 {
            return None;
        }
        let t_last = self.pending[self.t?];
        let dt_last = t_last - self.prev_t;
        self.process(n - 1, dt_last, None, true);
        // the last step holds for the spacing before it, as the last row does;
        // a run that ended before the window has its last step for a window
        if self.step_pending.is_none() {
            self.step_pending = self.step_last;
        }
        let dt = if self.step_dt.is_nan() {
            dt_last
        } else {
            self.step_dt
        };
        self.add_pending_step(dt);
        let first = self.first?;
        let span = self.span;
        let axes = self
            .axes
            .iter()
            .map(|a| {
                let rmse = (a.sq / span).sqrt();
                let band = a.band();
                let settling_time = match a.settle.iter().rev().find(|(v, _)| *v > band) {
                    None => Some(self.t0),
                    Some(&(_, t_next)) => t_next,
                };
                let (r0, rf) = (a.r0, a.r_last);
                let step = rf - r0;
                let overshoot_pct = if a.rest.at_rest(n, rf) && step.abs() > 1e-6 {
                    let s = step.signum();
                    // the largest (y - rf) s is at the extreme of y on the side of s
                    let y_ext = if s > 0.0 { a.y_hi } else { a.y_lo };
                    let beyond = 0.0f64.max((y_ext - rf) * s);
                    Some(100.0 * beyond / step.abs())
                } else {
                    None
                };
                AxisMetrics {
                    axis: a.name.to_string(),
                    unit: a.unit.to_string(),
                    rmse,
                    mvte: a.abs / span,
                    rmsvte: rmse,
                    max_abs: a.max_abs,
                    settling_time,
                    overshoot_pct,
                }
            })
            .collect();
        let controls = self
            .controls
            .iter()
            .map(|c| ControlMetrics {
                signal: c.name.to_string(),
                // as the batch code: `0.0 +` makes an empty sum's -0.0 a 0
                effort: 0.0 + c.effort,
                chattering: (0.0 + c.tv) / span,
            })
            .collect();
        let saturation_time = 0.0 + self.saturated.map_or(0.0, |_| self.saturation);
        Some(Metrics {
            window_start: self.first_t,
            window_end: t_last + dt_last,
            samples: (n - first) as usize,
            position_rmse: (self.pos / span).sqrt(),
            position_max: self.pos_max,
            attitude_max: self.att_max,
            axes,
            controls,
            saturation_time,
            saturation_fraction: saturation_time / span,
            finite: self.finite,
        })
    }
}

impl RowSink for OnlineMetrics {
    /// The effort and the chattering over every step from `window_start` on,
    /// each step held until the next: with every step logged they are the rows'
    /// sums, term for term.
    fn control_step(&mut self, t: f64, wrench: &[f64; 4], _omega: &[f64; 4]) {
        self.stepped = true;
        self.step_last = Some((t, *wrench));
        if t < self.window_start - 1e-12 {
            return;
        }
        if let Some((t_prev, _)) = self.step_pending {
            self.step_dt = t - t_prev;
            self.add_pending_step(self.step_dt);
        }
        for c in &mut self.controls {
            let u = wrench[c.k];
            if let Some(p) = c.prev {
                c.tv += (u - p).abs();
            }
            c.prev = Some(u);
        }
        self.step_pending = Some((t, *wrench));
    }

    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        debug_assert_eq!(row.len(), self.ncols);
        let i = self.n;
        self.n += 1;
        self.finite &= row.iter().all(|v| v.is_finite());
        // statistics over every row that need no dt
        for a in &mut self.axes {
            let (y, r) = (row[a.y], row[a.r]);
            a.r_lo = a.r_lo.min(r);
            a.r_hi = a.r_hi.max(r);
            if i == 0 {
                a.r0 = r;
            }
            a.r_last = r;
            a.y_lo = a.y_lo.min(y);
            a.y_hi = a.y_hi.max(y);
            a.rest.push(i, r);
            // the band has grown: drop the |e| that can no longer leave it
            let band = a.band();
            while a.settle.last().is_some_and(|&(v, _)| v <= band) {
                a.settle.pop();
            }
        }
        if let Some(tc) = self.t {
            let t = row[tc];
            if i == 0 {
                self.t0 = t;
            } else {
                let t_prev = self.pending[tc];
                self.process(i - 1, t - t_prev, Some(t), false);
                self.prev_t = t_prev;
            }
        }
        self.pending.clear();
        self.pending.extend_from_slice(row);
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{compute, Trace};

    fn both(tr: &Trace, window_start: f64) -> (String, String) {
        let mut on = OnlineMetrics::new(&tr.columns, window_start);
        for i in 0..tr.nrows() {
            let _ = RowSink::push(&mut on, tr.row(i));
        }
        (
            format!("{:?}", compute(tr, window_start)),
            format!("{:?}", on.finish()),
        )
    }

    fn columns() -> Vec<String> {
        ["t", "x", "x_ref", "z", "z_ref", "U1", "saturated"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    #[test]
    fn equals_batch_on_a_step_response_with_spikes() {
        let mut tr = Trace::new(columns());
        for i in 0..2000 {
            let t = i as f64 * 0.01;
            // x: a step to 1 at t = 2 with an overshooting response
            let xr = if t < 2.0 { 0.0 } else { 1.0 };
            let x = if t < 2.0 {
                0.0
            } else {
                1.0 - (-(t - 2.0)).exp() * (3.0 * (t - 2.0)).cos()
            };
            // z: a ramp (never at rest), a spike at t = 12
            let zr = 0.1 * t;
            let z = zr - 0.05 * (t * 1.7).sin() + if i == 1200 { 0.4 } else { 0.0 };
            let u = (t * 50.0).sin() + 0.3 * (i % 3) as f64;
            let sat = if i % 17 == 0 { 1.0 } else { 0.0 };
            tr.push(&[t, x, xr, z, zr, u, sat]);
        }
        for ws in [0.0, 1.0, 5.0, 19.99, 25.0] {
            let (batch, online) = both(&tr, ws);
            assert_eq!(batch, online, "window start {ws}");
        }
        assert!(both(&tr, 0.0).0.contains("overshoot_pct: Some"));
    }

    #[test]
    fn equals_batch_with_non_finite_values_and_short_traces() {
        let mut tr = Trace::new(columns());
        for i in 0..300 {
            let t = i as f64 * 0.1;
            let x = if i == 150 { f64::NAN } else { (t * 0.3).cos() };
            let zr = if i == 40 { f64::INFINITY } else { 2.0 };
            tr.push(&[t, x, -0.5, 2.0 - (-t).exp(), zr, -1.0, 0.0]);
            let (batch, online) = both(&tr, 3.0);
            assert_eq!(batch, online, "{} rows", i + 1);
        }
    }

    #[test]
    fn rest_window_drops_what_the_last_quarter_cannot_need() {
        let mut w = RestWindow::default();
        for i in 0..100_000u64 {
            w.push(i, (i / 10_000) as f64); // a staircase
        }
        assert!(w.runs.len() <= 2, "{}", w.runs.len());
        assert!(!w.at_rest(100_000, 9.0));
        for i in 100_000..200_000u64 {
            w.push(i, 9.0);
        }
        assert!(w.at_rest(200_000, 9.0));
        assert_eq!(w.runs.len(), 1);
    }
}
