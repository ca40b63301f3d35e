//! NN-NARX identification (docs/model.md#identification, neural method; seed 003 ch. 5).
//!
//! Model: y(k) = f(y(k−1), …, y(k−ny), u(k−nk), …, u(k−nk−nu+1)); the seed's structure
//! y(k+2) = f(y(k+1), y(k), u(k+1), u(k)) (seed 003 §5.2 program code) is
//! `ny = 2, nu = 2, nk = 1`. `f` is either the seed's single linear neuron
//! (`newff(…, [1], {'purelin'})`) or one tanh hidden layer with a linear output neuron
//! (the "natural nonlinear extension", docs/model.md#identification). Signals are scaled to zero mean and
//! unit standard deviation (training statistics) before entering the network.
//!
//! Training (seed 003 §5, Levenberg–Marquardt, [`super::lm`]):
//! 1. series-parallel: one-step prediction error with measured past outputs as
//!    regressors (the seed's method), early-stopped on the validation segment;
//! 2. optional parallel (output-error, free-run) refinement: the simulation error is
//!    minimised, with the Jacobian from forward sensitivity recursion
//!    dŷ(k)/dθ = ∂f/∂θ + Σᵢ ∂f/∂y(k−i) · dŷ(k−i)/dθ (docs/model.md#identification: ARX/series-parallel is
//!    biased under output noise, training on the simulation error is worth offering).
//!
//! The validation measure for early stopping, in both phases, is the MSE on the
//! held-out tail of the estimation record (`val_fraction`) of a free run over the whole
//! record; the final network is
//! whichever phase's best network has the lower validation measure.
//!
//! Selection (defaults): a network is trained for each hidden size in
//! `hidden_candidates` with `restarts` linear-start initialisations each; candidates that
//! fail the settling test (a free run under constant input must come to rest) compete only
//! if none passes, and the kept one is chosen by the one-standard-error rule on the
//! early-stopping measure (docs/identify.md, "Selection"; compared on development seeds
//! in `model/tests/ident_trms.rs`).
//!
//! Ensemble (default, [`EnsembleRule::BestK`] with k = 3): the reported model averages
//! the free runs of the three admissible candidates with the lowest early-stopping
//! measure (variance reduction over initialisations and sizes; the candidates are
//! already trained, so it costs three simulations). The single kept network is still
//! returned (`NarxTraining::net`) for comparison.

use super::lm::{LmOptions, LmResult};
use serde::{Deserialize, Serialize};

mod net;
mod select;
mod train;

pub use net::{n_params, NarxNet, NarxStructure, Scaling, SETTLE_STEPS, SETTLE_TOL, SETTLE_WINDOW};
pub use train::train_narx;

/// NARX training configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NarxConfig {
    pub structure: NarxStructure,
    /// Number of tanh hidden neurons; 0 = the seed's single linear neuron.
    pub hidden: usize,
    /// Fraction of the estimation record (its tail) held out for early stopping.
    pub val_fraction: f64,
    /// Series-parallel LM options.
    pub lm: LmOptions,
    /// Parallel (free-run, output-error) refinement after series-parallel training.
    pub parallel_refine: bool,
    pub parallel_lm: LmOptions,
    /// Number of initialisations per hidden-layer size: for a tanh network the first
    /// is the linear start, the others are seeded random draws. The one with the lowest
    /// early-stopping measure (held-out tail of the estimation record) is kept.
    pub restarts: usize,
    /// Candidate numbers of tanh hidden neurons. If not empty, a network is trained for
    /// each (with `restarts` initialisations each) and the size with the lowest
    /// early-stopping measure is kept; `hidden` is then ignored. The measure is the
    /// free-run MSE on the held-out tail of the *estimation* record, never the separate
    /// validation record used for the reported fit.
    pub hidden_candidates: Vec<usize>,
    /// Initialisation of the restarts after the first of a tanh network: `false` =
    /// further linear starts (the linear model embedded in neuron 0, the other
    /// neurons' weights freshly drawn, their output weights small); `true` = plain
    /// random draws.
    pub random_restarts: bool,
    /// Select among the candidates by the one-standard-error rule (see
    /// `select_candidate`) instead of the plain lowest measure.
    pub one_se_rule: bool,
    /// Only networks that pass the settling test ([`SETTLE_STEPS`]) compete, in the
    /// choice between the two training phases and among the candidates (unless none
    /// passes).
    pub require_settling: bool,
    pub seed: u64,
    /// The modelled signal is the increment of an integrating output (set by
    /// [`super::siso`] for integrating paths): parallel training and validation
    /// measure the error of the summed output.
    pub integrating_output: bool,
    /// Which trained candidates make up the reported model (see [`EnsembleRule`]).
    pub ensemble: EnsembleRule,
}

/// Which of the trained candidates are combined into the reported model. An ensemble's
/// prediction is the mean of its members' own free runs (each member is simulated on
/// its own outputs; the mean is not fed back), and likewise for one-step predictions and
/// step responses. Members are judged, like the single kept network, only by the
/// early-stopping measure on the held-out tail of the estimation record.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnsembleRule {
    /// The single network chosen by `select_candidate`.
    Single,
    /// The `k` admissible candidates (settling, unless none settles) with the lowest
    /// early-stopping measure.
    BestK(usize),
    /// Every admissible candidate whose measure is within one standard error of the
    /// lowest (the set the one-SE rule picks its network from).
    OneSe,
}

impl EnsembleRule {
    /// Plain description for reports.
    pub fn describe(&self) -> String {
        match self {
            Self::Single => "single network (one-standard-error rule)".into(),
            Self::BestK(k) => format!(
                "mean of the free runs of the {k} settling candidates with the lowest early-stopping measure"
            ),
            Self::OneSe => "mean of the free runs of every settling candidate within one standard error of the lowest early-stopping measure".into(),
        }
    }
}

impl Default for NarxConfig {
    fn default() -> Self {
        Self {
            structure: NarxStructure {
                ny: 3,
                nu: 3,
                nk: 1,
            },
            hidden: 2,
            val_fraction: 0.2,
            lm: LmOptions {
                max_epochs: 200,
                ..LmOptions::default()
            },
            parallel_refine: true,
            parallel_lm: LmOptions {
                max_epochs: 100,
                max_val_fail: 10,
                ..LmOptions::default()
            },
            restarts: 4,
            hidden_candidates: vec![1, 2, 3, 4],
            random_restarts: false,
            one_se_rule: true,
            require_settling: true,
            seed: 1,
            integrating_output: false,
            ensemble: EnsembleRule::BestK(3),
        }
    }
}

impl NarxConfig {
    /// The seed's network (seed 003 §5.2): single linear neuron, y(k+2) =
    /// f(y(k+1), y(k), u(k+1), u(k)), series-parallel LM only.
    pub fn seed_linear_neuron() -> Self {
        Self {
            structure: NarxStructure::SEED,
            hidden: 0,
            parallel_refine: false,
            restarts: 1,
            hidden_candidates: Vec::new(),
            one_se_rule: false,
            require_settling: false,
            ensemble: EnsembleRule::Single,
            ..Self::default()
        }
    }
}

/// Phase of a training-performance point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainPhase {
    SeriesParallel,
    Parallel,
}

/// One point of the training-performance curve (seed 003 Fig. 5.3), scaled units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainPoint {
    /// Epoch counted over both phases.
    pub epoch: usize,
    pub phase: TrainPhase,
    /// Training MSE of the phase's criterion (one-step in series-parallel, free-run in
    /// parallel).
    pub train_mse: f64,
    /// Free-run MSE on the held-out validation segment.
    pub val_mse: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxTraining {
    pub net: NarxNet,
    pub curve: Vec<TrainPoint>,
    pub series_parallel: LmResult,
    pub parallel: Option<LmResult>,
    /// Phase whose network was kept.
    pub chosen: TrainPhase,
    /// Validation measure of the kept network.
    pub val_mse: f64,
    /// Its standard error (see `NarxCandidate::val_se`).
    #[serde(default)]
    pub val_se: f64,
    pub n_train: usize,
    pub n_val: usize,
    /// Every trained candidate (hidden size × initialisation) with its early-stopping
    /// measure; the kept network is the admissible one with the lowest.
    #[serde(default)]
    pub candidates: Vec<NarxCandidate>,
    /// The kept network passes the settling test ([`SETTLE_STEPS`]).
    #[serde(default)]
    pub settles: bool,
    /// Indices into `candidates` of the ensemble members (`NarxConfig::ensemble`), in
    /// increasing order of the measure; empty for [`EnsembleRule::Single`].
    #[serde(default)]
    pub ensemble: Vec<usize>,
}

impl NarxTraining {
    /// The ensemble members as networks (same structure and scaling as `net`).
    pub fn ensemble_nets(&self) -> Vec<NarxNet> {
        self.ensemble
            .iter()
            .map(|&i| NarxNet {
                hidden: self.candidates[i].score.hidden,
                theta: self.candidates[i].theta.clone(),
                ..self.net.clone()
            })
            .collect()
    }
}

/// How one trained candidate of the hidden-size / initialisation selection scored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxScore {
    pub hidden: usize,
    /// 0 = linear start (tanh) or the first random draw.
    pub restart: usize,
    pub chosen_phase: TrainPhase,
    /// Free-run MSE on the held-out tail of the estimation record (scaled units).
    pub val_mse: f64,
    /// Standard error of `val_mse`: std of the squared tail errors / √n_tail.
    pub val_se: f64,
    /// Whether the network passes the settling test (see [`SETTLE_STEPS`]).
    pub settles: bool,
}

/// One trained candidate of the hidden-size / initialisation selection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NarxCandidate {
    #[serde(flatten)]
    pub score: NarxScore,
    /// Trained parameters (same layout as [`NarxNet::theta`]).
    pub theta: Vec<f64>,
}

#[cfg(test)]
mod tests;
