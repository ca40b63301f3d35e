use super::net::settles;
use super::select::{ensemble_members, select_candidate};
use super::*;

fn cand(hidden: usize, restart: usize, val_mse: f64, val_se: f64, settles: bool) -> NarxCandidate {
    NarxCandidate {
        score: NarxScore {
            hidden,
            restart,
            chosen_phase: TrainPhase::Parallel,
            val_mse,
            val_se,
            settles,
        },
        theta: Vec::new(),
    }
}

/// Three settling candidates (the lowest measure at index 2, index 0 within one standard
/// error of it) and a non-settling one with the lowest measure of all.
fn four_candidates() -> Vec<NarxCandidate> {
    vec![
        cand(1, 0, 1.05, 0.1, true),
        cand(2, 0, 1.20, 0.1, true),
        cand(2, 1, 1.00, 0.1, true),
        cand(3, 0, 0.50, 0.1, false),
    ]
}

#[test]
fn selection_lowest_one_se_and_settling() {
    let c = four_candidates();
    // Lowest measure, settling ignored.
    assert_eq!(select_candidate(&c, false, false), Some(3));
    // Settling required: the non-settling one is out.
    assert_eq!(select_candidate(&c, false, true), Some(2));
    // 1-SE rule: the first within 1.00 + 0.1 is the one-neuron network.
    assert_eq!(select_candidate(&c, true, true), Some(0));
    // If nothing settles, everything competes.
    let none: Vec<_> = c
        .iter()
        .cloned()
        .map(|mut x| {
            x.score.settles = false;
            x
        })
        .collect();
    assert_eq!(select_candidate(&none, false, true), Some(3));
    assert_eq!(select_candidate(&[], true, true), None);
}

#[test]
fn ensemble_members_best_k_and_one_se() {
    let mut c = four_candidates();
    c.push(cand(3, 1, f64::INFINITY, f64::INFINITY, true));
    assert!(ensemble_members(&c, EnsembleRule::Single, true).is_empty());
    // Lowest settling measures first; the non-settling and the diverged are out.
    assert_eq!(
        ensemble_members(&c, EnsembleRule::BestK(3), true),
        vec![2, 0, 1]
    );
    assert_eq!(
        ensemble_members(&c, EnsembleRule::BestK(9), true),
        vec![2, 0, 1]
    );
    assert_eq!(
        ensemble_members(&c, EnsembleRule::BestK(2), false),
        vec![3, 2]
    );
    assert_eq!(ensemble_members(&c, EnsembleRule::OneSe, true), vec![2, 0]);
}

#[test]
fn settling_test_flags_sustained_oscillation() {
    let s = NarxStructure {
        ny: 2,
        nu: 1,
        nk: 1,
    };
    // y(k) = 0.5 y(k−1) + u(k−1): settles.
    assert!(settles(&[0.5, 0.0, 1.0, 0.0], 0, &s));
    // y(k) = −y(k−2) + u(k−1): poles ±i, a sustained oscillation.
    assert!(!settles(&[0.0, -1.0, 1.0, 0.0], 0, &s));
    // y(k) = 1.1 y(k−1) + u(k−1): diverges.
    assert!(!settles(&[1.1, 0.0, 1.0, 0.0], 0, &s));
}
