//! Choice among the trained NARX candidates: the kept network (lowest measure or the
//! one-standard-error rule) and the ensemble members.

use super::{EnsembleRule, NarxCandidate};

/// Indices, in training order, of the candidates that compete: those with a finite
/// early-stopping measure and, with `require_settling`, only the settling ones unless
/// none settles.
fn admissible(c: &[NarxCandidate], require_settling: bool) -> Vec<usize> {
    let any_ok = require_settling
        && c.iter()
            .any(|x| x.score.settles && x.score.val_mse.is_finite());
    (0..c.len())
        .filter(|&i| c[i].score.val_mse.is_finite() && (c[i].score.settles || !any_ok))
        .collect()
}

/// One-standard-error threshold around candidate `best`: its measure plus its standard
/// error (none if that is not finite).
fn one_se_threshold(c: &[NarxCandidate], best: usize) -> f64 {
    let se = if c[best].score.val_se.is_finite() {
        c[best].score.val_se
    } else {
        0.0
    };
    c[best].score.val_mse + se
}

/// Indices of the ensemble members for `rule` (see [`EnsembleRule`]), lowest measure
/// first; the pool is the same as `select_candidate`'s.
pub(super) fn ensemble_members(
    c: &[NarxCandidate],
    rule: EnsembleRule,
    require_settling: bool,
) -> Vec<usize> {
    let mut pool = admissible(c, require_settling);
    pool.sort_by(|&a, &b| c[a].score.val_mse.total_cmp(&c[b].score.val_mse));
    match rule {
        EnsembleRule::Single => Vec::new(),
        EnsembleRule::BestK(k) => pool.into_iter().take(k.max(1)).collect(),
        EnsembleRule::OneSe => {
            let Some(&best) = pool.first() else {
                return Vec::new();
            };
            let thr = one_se_threshold(c, best);
            pool.into_iter()
                .filter(|&i| c[i].score.val_mse <= thr)
                .collect()
        }
    }
}

/// Index of the kept candidate. With `require_settling`, only admissible (settling)
/// candidates compete, unless there are none. Without `one_se_rule`: the lowest
/// early-stopping measure. With it (Breiman's one-standard-error rule): the first
/// candidate, in the training order (fewest hidden neurons first, the linear start
/// before the other initialisations), whose measure is within one standard error of
/// the lowest; a long list of candidates otherwise tends to pick one that is best on
/// the short held-out tail by chance.
pub(super) fn select_candidate(
    c: &[NarxCandidate],
    one_se_rule: bool,
    require_settling: bool,
) -> Option<usize> {
    let pool = admissible(c, require_settling);
    if pool.is_empty() {
        return if c.is_empty() { None } else { Some(0) };
    }
    let best = *pool
        .iter()
        .min_by(|&&a, &&b| c[a].score.val_mse.total_cmp(&c[b].score.val_mse))
        .expect("non-empty");
    if !one_se_rule {
        return Some(best);
    }
    let thr = one_se_threshold(c, best);
    pool.into_iter().find(|&i| c[i].score.val_mse <= thr)
}
