//! NARX training (seed 003 §5, Levenberg–Marquardt): the series-parallel and parallel
//! least-squares problems, initialisation, and the loop over hidden sizes and restarts.

use super::net::{
    forward, free_run, n_params, regressor, settles, simulate_scaled, Hidden, NarxNet,
    NarxStructure, Scaling, DIVERGED,
};
use super::select::{ensemble_members, select_candidate};
use super::{
    EnsembleRule, NarxCandidate, NarxConfig, NarxScore, NarxTraining, TrainPhase, TrainPoint,
};
use crate::ident::lm::{levenberg_marquardt, LeastSquaresProblem};
use crate::ident::IdentError;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Training problem on scaled data.
struct NarxProblem<'a> {
    s: NarxStructure,
    hidden: usize,
    u: &'a [f64],
    y: &'a [f64],
    /// Training residuals for k ∈ [start, n_train).
    n_train: usize,
    /// Validation segment [n_train, n_val_end) (free-run, initial conditions measured).
    n_val_end: usize,
    parallel: bool,
    /// The network models increments of an integrating output: parallel-mode and
    /// validation errors are measured on the summed (integrated) output.
    integrating: bool,
    /// The last parallel-mode free run, (θ, ŷ[..n_train]). The validation free run
    /// from the same θ computes the same ŷ over the training part, so it continues
    /// this one from n_train (Levenberg–Marquardt validates the θ it just accepted).
    last_free_run: Option<(Vec<f64>, Vec<f64>)>,
    /// The hidden outputs of the last residual pass, (θ, h of rows [start, n_train),
    /// `hidden` per row): the Jacobian pass at the θ Levenberg–Marquardt just
    /// accepted computes the same regressors, so it reuses them.
    last_hidden: Option<(Vec<f64>, Vec<f64>)>,
}

/// Bit-for-bit equality of two parameter vectors.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn cumsum_in_place(v: &mut [f64]) {
    let mut acc = 0.0;
    for x in v.iter_mut() {
        acc += *x;
        *x = acc;
    }
}

impl<'a> NarxProblem<'a> {
    fn validation_mse(&self, theta: &[f64]) -> Option<f64> {
        self.validation_stats(theta).map(|(m, _)| m)
    }

    /// Early-stopping measure and its standard error: the mean of the squared free-run
    /// errors e(k)² over the held-out tail, and std(e²)/√n_tail.
    fn validation_stats(&self, theta: &[f64]) -> Option<(f64, f64)> {
        if self.n_val_end <= self.n_train {
            return None;
        }
        // Free run over the whole record from its first samples; the error is measured
        // on the held-out tail only (no re-initialisation from noisy measurements there).
        let (y_init, k0) = match &self.last_free_run {
            Some((t, yh)) if same_bits(t, theta) => (yh.as_slice(), self.n_train),
            _ => (self.y, self.s.start()),
        };
        let yh = simulate_scaled(
            theta,
            self.hidden,
            &self.s,
            self.u,
            y_init,
            k0,
            self.n_val_end,
        );
        Some(match yh {
            None => (f64::INFINITY, f64::INFINITY),
            Some(yh) => {
                let n = (self.n_val_end - self.n_train) as f64;
                let mut e: Vec<f64> = (0..self.n_val_end).map(|k| yh[k] - self.y[k]).collect();
                if self.integrating {
                    cumsum_in_place(&mut e);
                }
                let sq: Vec<f64> = e[self.n_train..].iter().map(|v| v * v).collect();
                let m = sq.iter().sum::<f64>() / n;
                let var = sq.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
                (m, (var / n).sqrt())
            }
        })
    }
}

impl<'a> LeastSquaresProblem for NarxProblem<'a> {
    fn residuals(&mut self, theta: &DVector<f64>) -> Option<DVector<f64>> {
        let th = theta.as_slice();
        let st = self.s.start();
        let m = self.n_train - st;
        let mut kept = match self.last_hidden.take() {
            Some((_, h)) if h.len() == m * self.hidden => h,
            _ => vec![0.0; m * self.hidden],
        };
        if self.parallel {
            let mut yh = vec![0.0; self.n_train];
            yh[..st].copy_from_slice(&self.y[..st]);
            let kept_rows = Some(kept.as_mut_slice());
            free_run(th, self.hidden, &self.s, self.u, &mut yh, st, kept_rows).ok()?;
            self.last_hidden = Some((th.to_vec(), kept));
            let mut r = DVector::from_iterator(m, (st..self.n_train).map(|k| yh[k] - self.y[k]));
            if self.integrating {
                cumsum_in_place(r.as_mut_slice());
            }
            self.last_free_run = Some((th.to_vec(), yh));
            Some(r)
        } else {
            let mut x = vec![0.0; self.s.n_inputs()];
            let mut r = DVector::zeros(m);
            for (i, k) in (st..self.n_train).enumerate() {
                regressor(&self.s, k, self.y, self.u, &mut x);
                let act = Hidden::Keep(&mut kept[i * self.hidden..]);
                r[i] = forward(th, self.hidden, &x, act, None, None) - self.y[k];
            }
            self.last_hidden = Some((th.to_vec(), kept));
            Some(r)
        }
    }

    fn jacobian(&mut self, theta: &DVector<f64>) -> Option<DMatrix<f64>> {
        let th = theta.as_slice();
        let st = self.s.start();
        let m = self.n_train - st;
        let p = th.len();
        let ni = self.s.n_inputs();
        // Built row by row (one row per sample) in a row-major buffer: the
        // sensitivity recursion reads the previous rows, which are then adjacent.
        let mut rows = vec![0.0; m * p];
        let mut x = vec![0.0; ni];
        let mut gx = vec![0.0; ni];
        let h = self.hidden;
        let kept = match &self.last_hidden {
            Some((t, kept)) if same_bits(t, th) => Some(kept.as_slice()),
            _ => None,
        };
        let act = |i: usize| match kept {
            Some(kept) => Hidden::Reuse(&kept[i * h..]),
            None => Hidden::Compute,
        };
        if !self.parallel {
            for (i, (row, k)) in rows.chunks_exact_mut(p).zip(st..self.n_train).enumerate() {
                regressor(&self.s, k, self.y, self.u, &mut x);
                forward(th, h, &x, act(i), Some(row), None);
            }
            return Some(DMatrix::from_row_slice(m, p, &rows));
        }
        // Parallel: forward sensitivity recursion S(k) = ∂f/∂θ + Σᵢ ∂f/∂x_i S(k−i).
        let mut yh = vec![0.0; self.n_train];
        yh[..st].copy_from_slice(&self.y[..st]);
        let mut gth = vec![0.0; p];
        for (i, k) in (st..self.n_train).enumerate() {
            regressor(&self.s, k, &yh, self.u, &mut x);
            let v = forward(th, h, &x, act(i), Some(&mut gth), Some(&mut gx));
            if !v.is_finite() || v.abs() > DIVERGED {
                return None;
            }
            yh[k] = v;
            // output lag l+1 → sample k−1−l → Jacobian row i−1−l if simulated
            let lags = self.s.ny.min(i);
            let (done, rest) = rows.split_at_mut(i * p);
            let row = &mut rest[..p];
            for c in 0..p {
                let mut acc = gth[c];
                for l in 0..lags {
                    acc += gx[l] * done[(i - 1 - l) * p + c];
                }
                row[c] = acc;
            }
        }
        if self.integrating {
            // Residuals are cumulative sums, so are their Jacobian rows.
            for i in 1..m {
                let (done, rest) = rows.split_at_mut(i * p);
                for (v, prev) in rest[..p].iter_mut().zip(&done[(i - 1) * p..]) {
                    *v += *prev;
                }
            }
        }
        Some(DMatrix::from_row_slice(m, p, &rows))
    }

    fn validation(&mut self, theta: &DVector<f64>) -> Option<f64> {
        self.validation_mse(theta.as_slice())
    }
}

fn init_theta(n_in: usize, hidden: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let p = n_params(n_in, hidden);
    if hidden == 0 {
        return (0..p).map(|_| rng.gen_range(-0.1..0.1)).collect();
    }
    let mut th = vec![0.0; p];
    let sw = 1.0 / (n_in as f64).sqrt();
    for v in th.iter_mut().take(hidden * n_in) {
        *v = rng.gen_range(-sw..sw);
    }
    for j in 0..hidden {
        th[hidden * n_in + j] = rng.gen_range(-0.5..0.5);
        th[hidden * n_in + hidden + j] = rng.gen_range(-0.5..0.5) / (hidden as f64).sqrt();
    }
    th
}

/// Embed a linear neuron `[w, b]` in a tanh layer: neuron 0 carries ε w with output
/// weight 1/ε (tanh(ε a)/ε ≈ a), the others start small, so that the network starts as
/// (almost) the linear model.
fn embed_linear(lin: &[f64], n_in: usize, hidden: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    const EPS: f64 = 0.1;
    let mut th = init_theta(n_in, hidden, rng);
    for v in th.iter_mut().skip(hidden * n_in + hidden).take(hidden) {
        *v *= 0.01;
    }
    for i in 0..n_in {
        th[i] = EPS * lin[i];
    }
    th[hidden * n_in] = 0.0;
    th[hidden * n_in + hidden] = 1.0 / EPS;
    th[hidden * n_in + 2 * hidden] = lin[n_in];
    th
}

/// Train a NARX network on an estimation record (u, y).
///
/// For each hidden-layer size (`hidden_candidates`, or just `hidden`) and each of the
/// `restarts` initialisations, the network is trained (series-parallel, then the
/// optional parallel refinement); the candidate with the lowest early-stopping measure
/// on the held-out tail of `(u, y)` is returned. Nothing outside `(u, y)` is used.
pub fn train_narx(u: &[f64], y: &[f64], cfg: &NarxConfig) -> Result<NarxTraining, IdentError> {
    if u.len() != y.len() {
        return Err(IdentError::new("NARX: input and output lengths differ"));
    }
    let s = cfg.structure;
    if s.ny == 0 || s.nu == 0 {
        return Err(IdentError::new("NARX: ny and nu must be at least 1"));
    }
    let n = y.len();
    let n_val = ((n as f64) * cfg.val_fraction.clamp(0.0, 0.9)).round() as usize;
    let n_train = n - n_val;
    let sizes: Vec<usize> = if cfg.hidden_candidates.is_empty() {
        vec![cfg.hidden]
    } else {
        cfg.hidden_candidates.clone()
    };
    let fits = |h: usize| n_train > s.start() + n_params(s.n_inputs(), h);
    let sizes: Vec<usize> = {
        let ok: Vec<usize> = sizes.iter().copied().filter(|h| fits(*h)).collect();
        if ok.is_empty() {
            let h = sizes.iter().copied().min().unwrap_or(0);
            return Err(IdentError::new(format!(
                "NARX: {n_train} training samples are too few for {} parameters",
                n_params(s.n_inputs(), h)
            )));
        }
        ok
    };
    let scaling = Scaling::of(&u[..n_train], &y[..n_train]);
    let un = scaling.scale_u(u);
    let yn = scaling.scale_y(y);
    // Linear start (first initialisation of a tanh network): the linear neuron with the
    // same lags, trained series-parallel then parallel, embedded in the tanh layer.
    let linear_start = if sizes.iter().any(|h| *h > 0) {
        let lin_cfg = NarxConfig {
            hidden: 0,
            hidden_candidates: Vec::new(),
            restarts: 1,
            parallel_refine: true,
            ensemble: EnsembleRule::Single,
            ..cfg.clone()
        };
        train_narx(u, y, &lin_cfg).ok().map(|t| t.net.theta)
    } else {
        None
    };
    let mut runs: Vec<NarxTraining> = Vec::new();
    let mut candidates = Vec::new();
    for &hidden in &sizes {
        // One random stream per size, so that a size's draws do not depend on the list
        // (a single size uses `seed` itself).
        let mut rng = ChaCha8Rng::seed_from_u64(if sizes.len() == 1 {
            cfg.seed
        } else {
            cfg.seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(hidden as u64)
        });
        // A one-neuron linear start carries no random draw: its restarts would repeat it.
        let n_runs = if hidden == 1 && linear_start.is_some() && !cfg.random_restarts {
            1
        } else {
            cfg.restarts.max(1)
        };
        for restart in 0..n_runs {
            let theta0 = match (&linear_start, restart, hidden) {
                (Some(lin), r, h) if h > 0 && (r == 0 || !cfg.random_restarts) => {
                    embed_linear(lin, s.n_inputs(), h, &mut rng)
                }
                _ => init_theta(s.n_inputs(), hidden, &mut rng),
            };
            let cand = train_from(&un, &yn, cfg, hidden, &theta0, n_train, n_val, scaling);
            candidates.push(NarxCandidate {
                score: NarxScore {
                    hidden,
                    restart,
                    chosen_phase: cand.chosen,
                    val_mse: cand.val_mse,
                    val_se: cand.val_se,
                    settles: cand.settles,
                },
                theta: cand.net.theta.clone(),
            });
            runs.push(cand);
        }
    }
    let pick = select_candidate(&candidates, cfg.one_se_rule, cfg.require_settling)
        .ok_or_else(|| IdentError::new("NARX: no training run"))?;
    let mut best = runs.swap_remove(pick);
    best.ensemble = ensemble_members(&candidates, cfg.ensemble, cfg.require_settling);
    best.candidates = candidates;
    Ok(best)
}

/// One training run from `theta0` on scaled data: series-parallel LM, then the optional
/// parallel refinement; the phase with the lower early-stopping measure is kept.
#[allow(clippy::too_many_arguments)]
fn train_from(
    un: &[f64],
    yn: &[f64],
    cfg: &NarxConfig,
    hidden: usize,
    theta0: &[f64],
    n_train: usize,
    n_val: usize,
    scaling: Scaling,
) -> NarxTraining {
    let s = cfg.structure;
    let mut prob = NarxProblem {
        s,
        hidden,
        u: un,
        y: yn,
        n_train,
        n_val_end: un.len(),
        parallel: false,
        integrating: cfg.integrating_output,
        last_free_run: None,
        last_hidden: None,
    };
    let sp = levenberg_marquardt(&mut prob, theta0, &cfg.lm);
    let sp_val = prob.validation_mse(&sp.theta).unwrap_or(sp.final_mse);
    let mut curve: Vec<TrainPoint> = sp
        .history
        .iter()
        .map(|h| TrainPoint {
            epoch: h.epoch,
            phase: TrainPhase::SeriesParallel,
            train_mse: h.train_mse,
            val_mse: h.val,
        })
        .collect();
    let mut theta = sp.theta.clone();
    let mut chosen = TrainPhase::SeriesParallel;
    let mut val = sp_val;
    let mut ok = settles(&sp.theta, hidden, &s);
    let req = cfg.require_settling;
    let mut par = None;
    if cfg.parallel_refine {
        prob.parallel = true;
        let pr = levenberg_marquardt(&mut prob, &sp.theta, &cfg.parallel_lm);
        let off = curve.last().map_or(0, |c| c.epoch);
        curve.extend(pr.history.iter().skip(1).map(|h| TrainPoint {
            epoch: off + h.epoch,
            phase: TrainPhase::Parallel,
            train_mse: h.train_mse,
            val_mse: h.val,
        }));
        let pv = prob.validation_mse(&pr.theta).unwrap_or(pr.final_mse);
        let p_ok = settles(&pr.theta, hidden, &s);
        // With `require_settling`, admissible first; then the lower early-stopping measure.
        let lower = pv < val || !val.is_finite();
        let better = if req {
            (p_ok && !ok) || (p_ok == ok && lower)
        } else {
            lower
        };
        if pv.is_finite() && pr.final_mse.is_finite() && better {
            theta = pr.theta.clone();
            chosen = TrainPhase::Parallel;
            val = pv;
            ok = p_ok;
        }
        par = Some(pr);
    }
    let val_se = prob
        .validation_stats(&theta)
        .map_or(f64::INFINITY, |(_, se)| se);
    NarxTraining {
        net: NarxNet {
            structure: s,
            hidden,
            theta,
            scaling,
        },
        curve,
        series_parallel: sp,
        parallel: par,
        chosen,
        val_mse: val,
        val_se,
        n_train,
        n_val,
        candidates: Vec::new(),
        settles: ok,
        ensemble: Vec::new(),
    }
}

#[cfg(test)]
mod free_run_reuse {
    use super::*;

    /// The validation run continued from the last parallel-mode residual pass gives,
    /// bit for bit, what the run from the record's first samples gives.
    #[test]
    fn validation_after_a_parallel_pass_is_the_full_free_run() {
        let n = 400;
        let u: Vec<f64> = (0..n).map(|k| (0.05 * k as f64).sin()).collect();
        let y: Vec<f64> = (0..n)
            .map(|k| 0.3 * (0.05 * k as f64 - 0.2).sin())
            .collect();
        let s = NarxStructure::SEED;
        for integrating in [false, true] {
            let problem = |u, y| NarxProblem {
                s,
                hidden: 3,
                u,
                y,
                n_train: 300,
                n_val_end: n,
                parallel: true,
                integrating,
                last_free_run: None,
                last_hidden: None,
            };
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let theta = DVector::from_vec(init_theta(s.n_inputs(), 3, &mut rng));
            let other = theta.map(|v| v * 0.9);
            let mut warm = problem(&u, &y);
            warm.residuals(&theta).expect("admissible");
            assert!(warm.last_free_run.is_some());
            for th in [&theta, &other] {
                let cold = problem(&u, &y).validation_stats(th.as_slice()).unwrap();
                let reused = warm.validation_stats(th.as_slice()).unwrap();
                assert_eq!(
                    cold.0.to_bits(),
                    reused.0.to_bits(),
                    "integrating {integrating}"
                );
                assert_eq!(
                    cold.1.to_bits(),
                    reused.1.to_bits(),
                    "integrating {integrating}"
                );
            }
        }
    }
}
