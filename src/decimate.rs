//! Online decimation for the report's plots: a fixed number of buckets per
//! series, each keeping the points where the series reaches its minimum and its
//! maximum, so that spikes stay visible. When the buckets are full, neighbours
//! merge pairwise and each bucket covers twice as many rows; memory is bounded
//! whatever the run's duration, and a run of any length fills between half and
//! all of the buckets.

use std::ops::ControlFlow;

use rotorsim_model::sink::RowSink;

/// One kept point: its row number and its (x, y).
#[derive(Clone, Copy, Debug)]
struct Ext {
    row: u64,
    x: f64,
    y: f64,
}

const EMPTY: Ext = Ext {
    row: u64::MAX,
    x: f64::NAN,
    y: f64::NAN,
};

/// Slots of a bucket: min y, max y, and (paths only) min x, max x.
#[derive(Clone, Copy)]
enum Slot {
    MinY,
    MaxY,
    MinX,
    MaxX,
}

impl Slot {
    /// Whether `p` should replace `cur` in this slot (ties keep the earlier row).
    fn better(self, p: &Ext, cur: &Ext) -> bool {
        if cur.row == u64::MAX {
            return true;
        }
        let (a, b) = match self {
            Slot::MinY => (cur.y, p.y),
            Slot::MaxY => (p.y, cur.y),
            Slot::MinX => (cur.x, p.x),
            Slot::MaxX => (p.x, cur.x),
        };
        a > b || (a == b && p.row < cur.row)
    }
}

const SLOTS: [Slot; 4] = [Slot::MinY, Slot::MaxY, Slot::MinX, Slot::MaxX];

struct Series {
    x: usize,
    y: usize,
    /// For a difference series: y is row[y] − row[minus].
    minus: Option<usize>,
    /// Slots per bucket: 2 for a time series, 4 for a path (x and y extremes).
    stride: usize,
    ext: Vec<Ext>,
}

/// A [`RowSink`] that keeps, per column, a min/max-preserving decimation of the
/// column against time, and the same for named (x, y) paths.
pub struct Decimator {
    columns: Vec<String>,
    buckets: usize,
    rows_per_bucket: u64,
    rows: u64,
    series: Vec<Series>,
    /// (x column, y column) of each path, in `series` after the columns.
    paths: Vec<(String, String)>,
    /// Names of the difference series, in `series` after the paths.
    diffs: Vec<String>,
}

impl Decimator {
    /// `buckets` per series (at most 2 points each for a time series, 4 for a
    /// path); `paths` are (x, y) column pairs drawn against each other; `diffs` are
    /// (name, a, b) series of the difference a − b against time (tracking errors).
    pub fn new(
        columns: &[String],
        buckets: usize,
        paths: &[(&str, &str)],
        diffs: &[(&str, &str, &str)],
    ) -> Self {
        let buckets = buckets.max(1);
        let idx = |name: &str| columns.iter().position(|c| c == name);
        let t = idx("t").unwrap_or(0);
        let mut series: Vec<Series> = (0..columns.len())
            .map(|j| Series {
                x: t,
                y: j,
                minus: None,
                stride: 2,
                ext: vec![EMPTY; 2 * buckets],
            })
            .collect();
        let mut kept = Vec::new();
        for (a, b) in paths {
            if let (Some(x), Some(y)) = (idx(a), idx(b)) {
                series.push(Series {
                    x,
                    y,
                    minus: None,
                    stride: 4,
                    ext: vec![EMPTY; 4 * buckets],
                });
                kept.push((a.to_string(), b.to_string()));
            }
        }
        let mut diff_names = Vec::new();
        for (name, a, b) in diffs {
            if let (Some(y), Some(m)) = (idx(a), idx(b)) {
                series.push(Series {
                    x: t,
                    y,
                    minus: Some(m),
                    stride: 2,
                    ext: vec![EMPTY; 2 * buckets],
                });
                diff_names.push(name.to_string());
            }
        }
        Decimator {
            columns: columns.to_vec(),
            buckets,
            rows_per_bucket: 1,
            rows: 0,
            series,
            paths: kept,
            diffs: diff_names,
        }
    }

    /// Rows received so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Merge bucket pairs: bucket k takes buckets 2k and 2k + 1.
    fn halve(&mut self) {
        for s in &mut self.series {
            let st = s.stride;
            for k in 0..self.buckets {
                for (j, slot) in SLOTS.iter().enumerate().take(st) {
                    let mut best = EMPTY;
                    for src in [2 * k, 2 * k + 1] {
                        if src < self.buckets {
                            let p = s.ext[src * st + j];
                            if p.row != u64::MAX && slot.better(&p, &best) {
                                best = p;
                            }
                        }
                    }
                    s.ext[k * st + j] = best;
                }
            }
        }
        self.rows_per_bucket *= 2;
    }

    fn points(&self, s: &Series) -> (Vec<f64>, Vec<f64>) {
        let used = (self.rows.div_ceil(self.rows_per_bucket) as usize).min(self.buckets);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        let mut last_row = None;
        for b in 0..used {
            let mut pts: Vec<Ext> = s.ext[b * s.stride..(b + 1) * s.stride]
                .iter()
                .filter(|p| p.row != u64::MAX)
                .copied()
                .collect();
            pts.sort_by_key(|p| p.row);
            for p in pts {
                if last_row != Some(p.row) {
                    xs.push(p.x);
                    ys.push(p.y);
                    last_row = Some(p.row);
                }
            }
        }
        (xs, ys)
    }

    /// The decimated column against time, in time order.
    pub fn series(&self, column: &str) -> Option<(Vec<f64>, Vec<f64>)> {
        let j = self.columns.iter().position(|c| c == column)?;
        Some(self.points(&self.series[j]))
    }

    /// The decimated (x, y) path, in time order, if it was asked for.
    pub fn path(&self, x: &str, y: &str) -> Option<(Vec<f64>, Vec<f64>)> {
        let k = self.paths.iter().position(|(a, b)| a == x && b == y)?;
        Some(self.points(&self.series[self.columns.len() + k]))
    }

    /// The decimated difference series `name` against time, if it was asked for.
    pub fn diff(&self, name: &str) -> Option<(Vec<f64>, Vec<f64>)> {
        let k = self.diffs.iter().position(|d| d == name)?;
        Some(self.points(&self.series[self.columns.len() + self.paths.len() + k]))
    }
}

impl RowSink for Decimator {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        if self.rows / self.rows_per_bucket >= self.buckets as u64 {
            self.halve();
        }
        let b = (self.rows / self.rows_per_bucket) as usize;
        for s in &mut self.series {
            let p = Ext {
                row: self.rows,
                x: row[s.x],
                y: match s.minus {
                    Some(m) => row[s.y] - row[m],
                    None => row[s.y],
                },
            };
            if !(p.x.is_finite() && p.y.is_finite()) {
                continue;
            }
            let st = s.stride;
            for (j, slot) in SLOTS.iter().enumerate().take(st) {
                let cur = &mut s.ext[b * st + j];
                if slot.better(&p, cur) {
                    *cur = p;
                }
            }
        }
        self.rows += 1;
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_and_keeps_spikes() {
        let cols: Vec<String> = ["t", "v"].iter().map(|s| s.to_string()).collect();
        let mut d = Decimator::new(&cols, 100, &[("t", "v")], &[("neg", "t", "v")]);
        let n = 1_000_003u64;
        for i in 0..n {
            let t = i as f64 * 1e-3;
            let spike = match i {
                654_321 => 50.0,
                777_777 => -40.0,
                _ => 0.0,
            };
            let _ = d.push(&[t, (t * 0.7).sin() + spike]);
        }
        let (x, y) = d.series("v").unwrap();
        assert!(x.len() <= 200 && x.len() >= 100, "{} points", x.len());
        assert!(x.windows(2).all(|w| w[0] < w[1]), "time order");
        let hi = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let lo = y.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(hi > 49.0 && lo < -39.0, "{lo} {hi}");
        let (px, _) = d.path("t", "v").unwrap();
        assert!(px.len() <= 400);
        // t − v keeps the spikes too, with their sign turned
        let (_, e) = d.diff("neg").unwrap();
        let lo = e.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(lo < 654.321 - 49.0, "{lo}");
    }
}
