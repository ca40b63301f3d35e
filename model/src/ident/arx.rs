//! ARX least squares (docs/model.md#identification, "analytical" method; seed 003 ch. 4 and §5.1
//! y(k) = a1 y(k−1) + … + an y(k−n) + b1 u(k−1) + … + bn u(k−n) + ε(k)).
//!
//! Matlab convention: A(q) y(k) = B(q) u(k) + e(k),
//! A = 1 + a1 q⁻¹ + … + a_na q⁻ⁿᵃ, B = b1 q⁻ⁿᵏ + … + b_nb q⁻ⁿᵏ⁻ⁿᵇ⁺¹
//! (so the seed's a_i are −a_i here). Solved by SVD least squares on the regression
//! matrix (never the normal equations).

use super::tf::DiscreteTf;
use super::IdentError;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArxOrder {
    pub na: usize,
    pub nb: usize,
    pub nk: usize,
}

impl ArxOrder {
    /// First sample index k for which the regressor is complete.
    pub fn start(&self) -> usize {
        self.na.max(self.nk + self.nb.max(1) - 1)
    }
    pub fn n_params(&self) -> usize {
        self.na + self.nb
    }
}

/// Column count of the regression: na + nb, plus one for the offset term.
fn n_cols(o: ArxOrder, offset: bool) -> usize {
    o.n_params() + usize::from(offset)
}

/// Information criterion for order selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrderCriterion {
    /// Akaike: N ln V + 2 d.
    Aic,
    /// Rissanen MDL (= BIC): N ln V + d ln N.
    Mdl,
    /// Akaike final prediction error: V (1 + d/N)/(1 − d/N).
    Fpe,
}

impl OrderCriterion {
    pub fn value(&self, v: f64, d: usize, n: usize) -> f64 {
        let (nf, df) = (n as f64, d as f64);
        match self {
            Self::Aic => nf * v.ln() + 2.0 * df,
            Self::Mdl => nf * v.ln() + df * nf.ln(),
            Self::Fpe => {
                if df >= nf {
                    f64::INFINITY
                } else {
                    v * (1.0 + df / nf) / (1.0 - df / nf)
                }
            }
        }
    }
}

/// An estimated ARX model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArxModel {
    pub order: ArxOrder,
    /// a1..a_na of A(q).
    pub a: Vec<f64>,
    /// b1..b_nb of B(q).
    pub b: Vec<f64>,
    pub ts: f64,
    /// Loss V = mean squared one-step residual on the estimation data.
    pub loss: f64,
    /// Number of residuals used.
    pub n_used: usize,
    /// Constant equation-error term c (A(q) y = B(q) u + c + e), when estimated: the
    /// effect of a constant input at the operating point, e.g. the steady yaw drift of
    /// the TRMS. 0 when not estimated.
    pub offset: f64,
    pub with_offset: bool,
}

fn regression(
    u: &[f64],
    y: &[f64],
    o: ArxOrder,
    start: usize,
    offset: bool,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = y.len();
    let rows = n - start;
    let d = n_cols(o, offset);
    let mut phi = DMatrix::<f64>::zeros(rows, d);
    let mut t = DVector::<f64>::zeros(rows);
    for (r, k) in (start..n).enumerate() {
        for i in 0..o.na {
            phi[(r, i)] = -y[k - 1 - i];
        }
        for j in 0..o.nb {
            phi[(r, o.na + j)] = u[k - o.nk - j];
        }
        if offset {
            phi[(r, d - 1)] = 1.0;
        }
        t[r] = y[k];
    }
    (phi, t)
}

/// Least-squares ARX fit using samples k ≥ `start` (≥ `order.start()`) as residuals.
pub fn arx_fit_from(
    u: &[f64],
    y: &[f64],
    order: ArxOrder,
    ts: f64,
    start: usize,
    offset: bool,
) -> Result<ArxModel, IdentError> {
    if u.len() != y.len() {
        return Err(IdentError::new("ARX: input and output lengths differ"));
    }
    if order.nb == 0 {
        return Err(IdentError::new("ARX: nb must be at least 1"));
    }
    let start = start.max(order.start());
    let d = n_cols(order, offset);
    if y.len() < start + d + 1 {
        return Err(IdentError::new(format!(
            "ARX: {} samples are too few for order (na={}, nb={}, nk={})",
            y.len(),
            order.na,
            order.nb,
            order.nk
        )));
    }
    let (phi, t) = regression(u, y, order, start, offset);
    let svd = phi.clone().svd(true, true);
    let theta = svd
        .solve(&t, 1e-12)
        .map_err(|e| IdentError::new(format!("ARX: SVD solve failed: {e}")))?;
    let res = &t - &phi * &theta;
    let n_used = res.len();
    let loss = res.norm_squared() / n_used as f64;
    Ok(ArxModel {
        order,
        a: theta.rows(0, order.na).iter().copied().collect(),
        b: theta.rows(order.na, order.nb).iter().copied().collect(),
        ts,
        loss,
        n_used,
        offset: if offset { theta[d - 1] } else { 0.0 },
        with_offset: offset,
    })
}

/// Least-squares ARX fit (all complete regressors used), without offset term.
pub fn arx_fit(u: &[f64], y: &[f64], order: ArxOrder, ts: f64) -> Result<ArxModel, IdentError> {
    arx_fit_from(u, y, order, ts, order.start(), false)
}

/// One row of the order search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderCandidate {
    pub order: ArxOrder,
    pub loss: f64,
    pub criterion: f64,
}

/// Search ranges for the order selection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrderSearch {
    pub na_max: usize,
    pub nb_max: usize,
    pub nk_min: usize,
    pub nk_max: usize,
    pub criterion: OrderCriterion,
    /// Estimate a constant equation-error term c as well.
    pub offset: bool,
}

impl Default for OrderSearch {
    fn default() -> Self {
        Self {
            na_max: 10,
            nb_max: 10,
            nk_min: 1,
            nk_max: 3,
            criterion: OrderCriterion::Aic,
            offset: false,
        }
    }
}

/// The share of the output's variance below which a one-step loss is the data's
/// own rounding (a residual under 1e-9 of the output's spread): the order search
/// takes such a loss as this floor. On noise-free data (a simulator's trace) every
/// order at or above the true one fits to rounding, and ln V of the rounding
/// errors, not the penalty, picked the largest order: na = 6, nb = 4 with a
/// cancelling pole at z = 1 on an exact ARX(2, 2). With the floor the exact
/// orders tie on the loss and the penalty picks the smallest.
pub const LOSS_FLOOR: f64 = 1e-18;

/// Order selection over na ∈ 1..=na_max, nb ∈ 1..=nb_max, nk ∈ nk_min..=nk_max by the
/// information criterion. All candidates use the same residual samples (from the
/// largest start index of the search) so that their losses are comparable, and a
/// loss below [`LOSS_FLOOR`] of the output's variance counts as that floor.
pub fn arx_order_search(
    u: &[f64],
    y: &[f64],
    ts: f64,
    search: &OrderSearch,
) -> Result<(ArxModel, Vec<OrderCandidate>), IdentError> {
    let common_start = search.na_max.max(search.nk_max + search.nb_max - 1);
    let rest = y.get(common_start..).unwrap_or(&[]);
    let mean = rest.iter().sum::<f64>() / rest.len().max(1) as f64;
    let spread =
        rest.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / rest.len().max(1) as f64;
    let floor = (LOSS_FLOOR * spread).max(1e-300);
    let mut best: Option<(f64, ArxModel)> = None;
    let mut table = Vec::new();
    for nk in search.nk_min..=search.nk_max {
        for na in 1..=search.na_max {
            for nb in 1..=search.nb_max {
                let order = ArxOrder { na, nb, nk };
                // an order with no more residual samples than parameters cannot be
                // fitted on this record: left out of the search (a short record
                // failed on the search's largest orders, not on the ones it holds)
                if y.len() < common_start + n_cols(order, search.offset) + 1 {
                    continue;
                }
                let m = arx_fit_from(u, y, order, ts, common_start, search.offset)?;
                let c = search.criterion.value(
                    m.loss.max(floor),
                    n_cols(order, search.offset),
                    m.n_used,
                );
                table.push(OrderCandidate {
                    order,
                    loss: m.loss,
                    criterion: c,
                });
                if best.as_ref().is_none_or(|(bc, _)| c < *bc) {
                    best = Some((c, m));
                }
            }
        }
    }
    let (_, m) = best.ok_or_else(|| {
        IdentError::new(format!(
            "ARX: {} samples are too few for any order of the search (na, nb up to {}, {}; \
             nk {} to {})",
            y.len(),
            search.na_max,
            search.nb_max,
            search.nk_min,
            search.nk_max
        ))
    })?;
    // Refit the selected order on every complete regressor.
    let m = arx_fit_from(u, y, m.order, ts, m.order.start(), search.offset)?;
    Ok((m, table))
}

/// The residual variance of an ARX(2, 2) with an offset at each input delay
/// nk = 0..=nk_max, all on the same samples: the delay the data favour is the one
/// with the smallest (a delay estimate in the manner of Ljung's `delayest`,
/// System Identification §16.4, a fixed low order against every delay).
pub fn delay_losses(
    u: &[f64],
    y: &[f64],
    ts: f64,
    nk_max: usize,
) -> Result<Vec<(usize, f64)>, IdentError> {
    let search = OrderSearch {
        na_max: 2,
        nb_max: 2,
        nk_min: 0,
        nk_max,
        criterion: OrderCriterion::Aic,
        offset: true,
    };
    let (_, table) = arx_order_search(u, y, ts, &search)?;
    Ok(table
        .iter()
        .filter(|c| c.order.na == 2 && c.order.nb == 2)
        .map(|c| (c.order.nk, c.loss))
        .collect())
}

impl ArxModel {
    /// One-step-ahead prediction ŷ(k|k−1) from measured data; the first
    /// `order.start()` samples are copied from y.
    pub fn predict(&self, u: &[f64], y: &[f64]) -> Vec<f64> {
        let s = self.order.start();
        (0..y.len())
            .map(|k| if k < s { y[k] } else { self.eval(k, u, y) })
            .collect()
    }

    fn eval(&self, k: usize, u: &[f64], y: &[f64]) -> f64 {
        let mut acc = self.offset;
        for (i, a) in self.a.iter().enumerate() {
            acc -= a * y[k - 1 - i];
        }
        for (j, b) in self.b.iter().enumerate() {
            acc += b * u[k - self.order.nk - j];
        }
        acc
    }

    /// Free-run simulation (docs/model.md#identification, validation): the model's own past outputs are fed
    /// back; the first `order.start()` outputs are initial conditions taken from `y0`.
    pub fn simulate(&self, u: &[f64], y0: &[f64]) -> Vec<f64> {
        let s = self.order.start();
        let mut yh = vec![0.0; u.len()];
        for k in 0..u.len() {
            yh[k] = if k < s {
                y0.get(k).copied().unwrap_or(0.0)
            } else {
                self.eval(k, u, &yh)
            };
        }
        yh
    }

    /// One-step residuals e(k) = y(k) − ŷ(k|k−1) for k ≥ start.
    pub fn residuals(&self, u: &[f64], y: &[f64]) -> Vec<f64> {
        let p = self.predict(u, y);
        let s = self.order.start();
        (s..y.len()).map(|k| y[k] - p[k]).collect()
    }

    pub fn to_tf(&self) -> DiscreteTf {
        DiscreteTf::from_arx(&self.a, &self.b, self.order.nk, self.ts)
    }
}
