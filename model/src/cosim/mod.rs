//! Co-simulation models: a small interface that knows nothing of any
//! co-simulation standard, and the models behind it (one file each).
//!
//! A [`CosimModel`] is a flat table of scalar variables ([`CosimVar`]:
//! parameters, inputs, outputs, each with unit, range and description, derived
//! from the crate's variable tables) plus `initialize`, `step`, `save`/`load`.
//! The FMI glue (crate `rotorsim-fmu`) and the model-description generator (the
//! root `build.rs`) work only through this module: they never see the physics,
//! and nothing here knows FMI. A new model is one more file here, declaring its
//! table with [`builder::Builder`], and one more entry in [`MODELS`].
//!
//! Timing (docs/fmu.md, "Timing"): `step(h)` takes any h > 0. The controller
//! of the quadrotor models is a sampled-data system on its own clock: it updates
//! at `t0 + k·control_dt` whatever the communication points are, and its outputs
//! are held in between. After a step that ends at `t`, the state outputs are the
//! plant state at `t`; the control outputs (U1..U4, rotor speed commands,
//! attitude references, controller signals) are those of the last update before
//! `t`, computed from the inputs held over the step (zero-order hold). This is
//! the same update and plant integration as [`crate::stepper::ClosedLoop::step`], the CLI's
//! loop, split at the update instants ([`crate::stepper::ClosedLoop::advance`]).

mod builder;
mod controller;
mod plant;
mod quad_parts;
mod quadrotor;
mod system;
#[cfg(test)]
mod tests;
mod trms;

use crate::params::Num;

pub use controller::ControllerModel;
pub use plant::PlantModel;
pub use quadrotor::QuadrotorModel;
pub use system::{system, Connection, SystemEntry, SYSTEMS};
pub use trms::TrmsModel;

/// The FMU log categories (FMI 2.0 §2.1.5, FMI 3.0 §2.4.1), for the model
/// descriptions and the glue's logger alike.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Instantiation, initialisation, termination and reset",
    ),
    ("logStatusWarning", "Calls that return fmiWarning"),
    (
        "logStatusDiscard",
        "Calls that return fmiDiscard (model terminated)",
    ),
    (
        "logStatusError",
        "Calls that return fmiError (always logged)",
    ),
    (
        "logStatusFatal",
        "Calls that return fmiFatal (always logged)",
    ),
    ("logAll", "Every category"),
];

/// Escape a text for an XML attribute or element (the model descriptions,
/// the SSP files).
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Who sets a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    /// Computed, not an output: the state derivatives and event indicators of
    /// Model Exchange ([`MeInfo`]).
    Local,
}

/// When a variable may change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Set before initialisation only.
    Fixed,
    /// May be set between steps; takes effect at the next controller update
    /// (gains) or the next step (plant parameters).
    Tunable,
    Continuous,
}

/// Value type (all values travel as f64 inside the model).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// One scalar variable of a co-simulation model.
#[derive(Clone, Debug, PartialEq)]
pub struct CosimVar {
    pub name: String,
    pub unit: &'static str,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind,
    pub start: f64,
    pub min: f64,
    pub max: f64,
}

impl CosimVar {
    /// Value reference of the variable at `index` (0 is reserved for time).
    pub const fn vr(index: usize) -> u32 {
        index as u32 + 1
    }

    /// Check a value against the declaration (finite, in range, integral).
    pub fn check(&self, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!(
                "`{}`: value must be finite, got {}",
                self.name,
                Num(v)
            ));
        }
        if let Some(e) = crate::params::out_of_range(v, (self.min, self.max), self.unit) {
            return Err(format!("`{}`: {e}", self.name));
        }
        if self.kind != Kind::Real && v.fract() != 0.0 {
            return Err(format!("`{}`: {} is not an integer", self.name, Num(v)));
        }
        Ok(())
    }
}

/// A model's variable table and default experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    /// Model identifier (`Quadrotor`).
    pub name: &'static str,
    pub description: &'static str,
    pub vars: Vec<CosimVar>,
    /// Default communication step = the controller rate [s].
    pub default_step: f64,
    pub default_stop: f64,
    /// The Model Exchange view, for models that have one.
    pub me: Option<MeInfo>,
}

/// The Model Exchange view of a model (FMI 2.0 §3, FMI 3.0 §3): which
/// variables are the continuous states, their derivatives and the event
/// indicators, and what the derivatives depend on.
#[derive(Clone, Debug, PartialEq)]
pub struct MeInfo {
    /// Indices of the continuous-state variables (outputs), in state order.
    pub states: Vec<usize>,
    /// Index of each state's derivative variable (a `Local`), same order.
    pub derivatives: Vec<usize>,
    /// The inputs of the Jacobian ([`Continuous::jacobian`]'s columns after
    /// the states).
    pub jacobian_inputs: Vec<usize>,
    /// For each derivative, the indices of the states and inputs it depends on
    /// (ModelStructure `dependencies`).
    pub dependencies: Vec<Vec<usize>>,
    /// Indices of the event-indicator variables (`Local`s).
    pub indicators: Vec<usize>,
}

/// Outcome of [`Continuous::event_update`].
#[derive(Clone, Debug, PartialEq)]
pub enum EventUpdate {
    /// Nothing changed.
    None,
    /// The continuous states were re-initialised (e.g. ground contact).
    StatesChanged,
    /// The model cannot go on (a crash); the reason.
    Terminate(String),
}

/// Model Exchange: the model's continuous states and right-hand side, driven
/// by the host's integrator. The right-hand side is the one RK4 integrates in
/// [`CosimModel::step`].
pub trait Continuous {
    /// Check that the parameters allow Model Exchange (called once after
    /// initialisation).
    fn check(&self) -> Result<(), String>;
    fn set_time(&mut self, t: f64);
    fn states(&self) -> Vec<f64>;
    fn set_states(&mut self, x: &[f64]) -> Result<(), String>;
    fn derivatives(&self) -> Vec<f64>;
    fn event_indicators(&self) -> Vec<f64>;
    /// Event mode: apply what a state event changes (ground contact).
    fn event_update(&mut self) -> EventUpdate;
    /// Exact Jacobian of the derivatives at the current point: one row per
    /// state, columns the states then [`MeInfo::jacobian_inputs`].
    fn jacobian(&self) -> Vec<Vec<f64>>;
}

/// 128-bit FNV-1a over a sequence of fields, each closed by a 0xff byte (so
/// that "ab", "c" and "a", "bc" differ).
pub struct Fnv128(u128);

impl Default for Fnv128 {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv128 {
    const PRIME: u128 = 0x0000000001000000000000000000013B;

    pub fn new() -> Self {
        Fnv128(0x6c62272e07bb014262b821756295c58d)
    }

    /// Add one field.
    pub fn eat(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u128;
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(Self::PRIME);
    }

    pub fn finish(&self) -> u128 {
        self.0
    }
}

impl ModelInfo {
    /// A token derived from every field of the table (128-bit FNV-1a), formatted
    /// as a GUID. Description generator and binary both compute it from the same
    /// table, so they cannot disagree.
    pub fn token(&self) -> String {
        let mut fnv = Fnv128::new();
        let mut eat = |bytes: &[u8]| fnv.eat(bytes);
        eat(self.name.as_bytes());
        eat(self.description.as_bytes());
        eat(&self.default_step.to_bits().to_le_bytes());
        eat(&self.default_stop.to_bits().to_le_bytes());
        if let Some(me) = &self.me {
            eat(format!("{me:?}").as_bytes());
        }
        for v in &self.vars {
            eat(v.name.as_bytes());
            eat(v.unit.as_bytes());
            eat(v.description.as_bytes());
            eat(format!("{:?}{:?}{:?}", v.causality, v.variability, v.kind).as_bytes());
            for x in [v.start, v.min, v.max] {
                eat(&x.to_bits().to_le_bytes());
            }
        }
        let s = format!("{:032x}", fnv.finish());
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &s[0..8],
            &s[8..12],
            &s[12..16],
            &s[16..20],
            &s[20..32]
        )
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }
}

/// Outcome of a successful `step` call.
#[derive(Clone, Debug, PartialEq)]
pub enum StepResult {
    Ok,
    /// The model cannot go on (ground impact, non-finite state). The state is
    /// that at the end of the failed integration piece (a control period when
    /// the steps are whole periods), which starts at `last_successful_time`.
    Terminated {
        reason: String,
        last_successful_time: f64,
    },
}

/// The co-simulation interface the FMI glue drives.
pub trait CosimModel: Send {
    fn info(&self) -> &ModelInfo;
    /// Value of variable `index` (parameters and inputs as set, outputs as
    /// computed at the last communication point).
    fn get(&self, index: usize) -> f64;
    /// Set a parameter or input (checked against the table). A tunable
    /// parameter or an input set after initialisation applies at the next step.
    fn set(&mut self, index: usize, value: f64) -> Result<(), String>;
    /// Build the model from the parameters; `start_time` becomes its time.
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;
    /// What the initialised model has to say that is not an error (a plant its
    /// rotors cannot lift): the glue logs each as a warning, and exiting
    /// initialisation returns the warning status.
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
    /// Advance from `time()` by any `h` > 0 with the inputs held.
    fn step(&mut self, h: f64) -> Result<StepResult, String>;
    fn time(&self) -> f64;
    /// Back to the just-created state (start values).
    fn reset(&mut self);
    /// The complete state as bytes; `load` of them replays bit-identically.
    fn save(&self) -> Vec<u8>;
    fn load(&mut self, bytes: &[u8]) -> Result<(), String>;
    fn boxed_clone(&self) -> Box<dyn CosimModel>;
    /// The Model Exchange interface, when [`ModelInfo::me`] is set.
    fn continuous(&mut self) -> Option<&mut dyn Continuous> {
        None
    }
}

/// One co-simulation model.
pub struct ModelEntry {
    pub name: &'static str,
    pub info: fn() -> ModelInfo,
    pub create: fn() -> Box<dyn CosimModel>,
}

/// Every co-simulation model (each becomes an FMI 2.0 and an FMI 3.0 FMU).
pub const MODELS: &[ModelEntry] = &[
    ModelEntry {
        name: "Quadrotor",
        info: quadrotor::info,
        create: || Box::new(QuadrotorModel::new()),
    },
    ModelEntry {
        name: "QuadrotorPlant",
        info: plant::info,
        create: || Box::new(PlantModel::new()),
    },
    ModelEntry {
        name: "DualNnSmc",
        info: controller::info,
        create: || Box::new(ControllerModel::new()),
    },
    ModelEntry {
        name: "Trms",
        info: trms::info,
        create: || Box::new(TrmsModel::new()),
    },
];

pub fn model(name: &str) -> Option<&'static ModelEntry> {
    MODELS.iter().find(|m| m.name == name)
}
