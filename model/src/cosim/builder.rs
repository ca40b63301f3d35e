//! The table builder every co-simulation model uses to declare its variables,
//! and the checks and step bookkeeping they share.

use std::sync::Arc;

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use super::{Causality, CosimVar, Kind, ModelInfo, StepResult, Variability};
use crate::params::VarSpec;
use crate::stepper::StepStatus;

pub(super) struct Builder {
    pub(super) vars: Vec<CosimVar>,
}

impl Builder {
    pub(super) fn new() -> Self {
        Builder { vars: Vec::new() }
    }
    pub(super) fn push(&mut self, v: CosimVar) -> usize {
        self.vars.push(v);
        self.vars.len() - 1
    }
    /// Parameters from a variable table; returns the first index.
    pub(super) fn params(&mut self, prefix: &str, specs: &[VarSpec]) -> usize {
        let first = self.vars.len();
        for s in specs {
            let name = format!("{prefix}{}", s.name);
            let variability = if s.tunable {
                Variability::Tunable
            } else {
                Variability::Fixed
            };
            let how = (Causality::Parameter, variability, Kind::Real);
            self.var((&name, s.unit, s.description), how, s.start, (s.min, s.max));
        }
        first
    }
    /// One variable: name, unit, description, (causality, variability, kind),
    /// start value and range.
    fn var(
        &mut self,
        (name, unit, desc): (&str, &'static str, &str),
        (causality, variability, kind): (Causality, Variability, Kind),
        start: f64,
        (min, max): (f64, f64),
    ) -> usize {
        self.push(CosimVar {
            name: name.into(),
            unit,
            description: desc.into(),
            causality,
            variability,
            kind,
            start,
            min,
            max,
        })
    }
    pub(super) fn param(
        &mut self,
        name: &str,
        unit: &'static str,
        kind: Kind,
        start: f64,
        range: (f64, f64),
        desc: &str,
    ) -> usize {
        let how = (Causality::Parameter, Variability::Fixed, kind);
        self.var((name, unit, desc), how, start, range)
    }
    pub(super) fn signals(
        &mut self,
        causality: Causality,
        prefix: &str,
        suffix: &str,
        specs: &[VarSpec],
        desc_prefix: &str,
    ) -> usize {
        let first = self.vars.len();
        for s in specs {
            let name = format!("{prefix}{}{suffix}", s.name);
            let desc = format!("{desc_prefix}{}", s.description);
            let how = (causality, Variability::Continuous, Kind::Real);
            self.var((&name, s.unit, &desc), how, s.start, (s.min, s.max));
        }
        first
    }
    pub(super) fn input(
        &mut self,
        name: &str,
        unit: &'static str,
        start: f64,
        range: (f64, f64),
        desc: &str,
    ) -> usize {
        let how = (Causality::Input, Variability::Continuous, Kind::Real);
        self.var((name, unit, desc), how, start, range)
    }
    /// A computed variable that is not an output (a state derivative, an
    /// event indicator of Model Exchange).
    pub(super) fn local(&mut self, name: &str, unit: &'static str, desc: &str) -> usize {
        let i = self.output(name, unit, desc);
        self.vars[i].causality = Causality::Local;
        i
    }
    pub(super) fn output(&mut self, name: &str, unit: &'static str, desc: &str) -> usize {
        let how = (Causality::Output, Variability::Continuous, Kind::Real);
        self.var((name, unit, desc), how, 0.0, (-INF, INF))
    }
}

pub(super) fn starts(vars: &[CosimVar]) -> Vec<f64> {
    vars.iter().map(|v| v.start).collect()
}

pub(super) const INF: f64 = f64::INFINITY;

/// Common input check: finite and in range.
pub(super) fn set_checked(
    info: &ModelInfo,
    values: &mut [f64],
    index: usize,
    v: f64,
) -> Result<bool, String> {
    let var = info
        .vars
        .get(index)
        .ok_or_else(|| format!("no variable with index {index}"))?;
    if matches!(var.causality, Causality::Output | Causality::Local) {
        return Err(format!("`{}` is computed and cannot be set", var.name));
    }
    var.check(v)?;
    let changed = values[index].to_bits() != v.to_bits();
    values[index] = v;
    Ok(changed)
}

/// The result of a failed integration piece [t_start, t_end] (a whole control
/// period when the steps are whole periods).
pub(super) fn status_result(status: StepStatus, t_start: f64, t_end: f64) -> Option<StepResult> {
    match status {
        StepStatus::Ok => None,
        StepStatus::Crashed { impact_speed } => Some(StepResult::Terminated {
            reason: format!("ground impact at {impact_speed:.3} m/s in [{t_start}, {t_end}] s"),
            last_successful_time: t_start,
        }),
        StepStatus::NonFinite => Some(StepResult::Terminated {
            reason: format!("non-finite state in [{t_start}, {t_end}] s"),
            last_successful_time: t_start,
        }),
        StepStatus::PlantFault => Some(StepResult::Terminated {
            reason: format!("plant fault in [{t_start}, {t_end}] s"),
            last_successful_time: t_start,
        }),
    }
}

/// A communication step must be positive and finite; any such length is taken
/// (docs/fmu.md, "Timing").
/// The most periods (control updates or integration steps) one communication
/// step may take: 10^8, a minute or two of CPU. A step of 1e300 s is a host's
/// error, and it would otherwise run for ever.
pub const MAX_PERIODS_PER_STEP: f64 = 1e8;

/// A communication step of `h` over a clock of `period` (`what`: its name).
pub(super) fn check_step(h: f64, period: f64, what: &str) -> Result<(), String> {
    if !(h > 0.0 && h.is_finite()) {
        return Err(format!("communication step {h} s must be > 0 and finite"));
    }
    let n = h / period;
    if n > MAX_PERIODS_PER_STEP {
        return Err(format!(
            "communication step {} s is {} {what}s of {} s; one step takes at most {} \
             (step in shorter pieces)",
            crate::params::Num(h),
            crate::params::Num(n.ceil()),
            crate::params::Num(period),
            crate::params::Num(MAX_PERIODS_PER_STEP)
        ));
    }
    Ok(())
}

pub(super) fn not_initialized() -> String {
    "the model is not initialised".into()
}

/// The ModelStructure dependencies of each derivative: the columns (variable
/// indices `cols`) where any of the Jacobians `jacs`, taken at generic points
/// (no coordinate zero or special), is non-zero.
pub(super) fn dependencies(jacs: &[Vec<Vec<f64>>], cols: &[usize]) -> Vec<Vec<usize>> {
    (0..jacs[0].len())
        .map(|i| {
            let mut d: Vec<usize> = (0..cols.len())
                .filter(|&j| jacs.iter().any(|jac| jac[i][j] != 0.0))
                .map(|j| cols[j])
                .collect();
            d.sort_unstable();
            d
        })
        .collect()
}

/// The index layout of a model: where each group of its variables starts in
/// the table, built together with the table.
pub trait ModelLayout: Sized {
    fn build() -> (ModelInfo, Self);
}

/// What every co-simulation model holds: its variable table and layout
/// (shared by the copies of an instance), the values of its variables,
/// whether a plant parameter or scale input changed since the last step (a
/// model without plant parameters leaves it false), and its simulation once
/// initialised. Each model is this frame with its own layout `L` and
/// simulation `S`, and implements [`super::CosimModel`] on it.
#[derive(Clone)]
pub struct Model<L, S> {
    pub(super) info: Arc<ModelInfo>,
    pub(super) l: Arc<L>,
    pub(super) values: Vec<f64>,
    pub(super) dirty: bool,
    pub(super) sim: Option<S>,
}

impl<L: ModelLayout, S> Model<L, S> {
    /// Every variable at its start value, not initialised.
    pub fn new() -> Self {
        let (info, l) = L::build();
        Model {
            values: starts(&info.vars),
            info: Arc::new(info),
            l: Arc::new(l),
            dirty: false,
            sim: None,
        }
    }
}

impl<L, S> Model<L, S> {
    /// Back to the start values, not initialised (fmi2Reset / fmi3Reset).
    pub(super) fn clear(&mut self) {
        self.values = starts(&self.info.vars);
        self.sim = None;
        self.dirty = false;
    }
}

/// A model's saved state (fmi2GetFMUstate / fmi3GetFMUState, and their
/// serialisation): the values, the dirty flag and the saved simulation.
#[derive(Serialize, Deserialize)]
pub struct Saved<T> {
    pub values: Vec<f64>,
    pub dirty: bool,
    pub sim: Option<T>,
}

impl<L, S> Model<L, S> {
    /// The state as bytes, with the simulation saved as `sim`.
    pub(super) fn save_with<T: Serialize>(&self, sim: Option<T>) -> Vec<u8> {
        let saved = Saved {
            values: self.values.clone(),
            dirty: self.dirty,
            sim,
        };
        bincode::serialize(&saved).expect("state serialises")
    }

    /// Saved bytes of this model (the same variable table), read back.
    pub(super) fn read_saved<T: DeserializeOwned>(&self, bytes: &[u8]) -> Result<Saved<T>, String> {
        let s: Saved<T> = bincode::deserialize(bytes).map_err(|e| format!("bad FMU state: {e}"))?;
        if s.values.len() != self.values.len() {
            return Err("FMU state belongs to another model".into());
        }
        Ok(s)
    }
}

impl<L: ModelLayout, S> Default for Model<L, S> {
    fn default() -> Self {
        Self::new()
    }
}

/// The [`super::CosimModel`] methods every model's frame answers alike: its
/// table, reset and copy. `frame_methods!(whole)` also saves and restores a
/// simulation that is serialisable as it is (the plant-only models).
macro_rules! frame_methods {
    () => {
        fn info(&self) -> &ModelInfo {
            &self.info
        }
        fn reset(&mut self) {
            self.clear();
        }
        fn boxed_clone(&self) -> Box<dyn CosimModel> {
            Box::new(self.clone())
        }
    };
    (whole) => {
        frame_methods!();
        fn save(&self) -> Vec<u8> {
            self.save_with(self.sim.clone())
        }
        fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
            let s = self.read_saved(bytes)?;
            (self.values, self.dirty, self.sim) = (s.values, s.dirty, s.sim);
            self.write_outputs();
            Ok(())
        }
    };
}
pub(super) use frame_methods;
