//! Every co-simulation model (the FMUs' models) takes any value its variable
//! table allows, and any communication step, without a panic: each parameter and
//! input alone at either end of its range (a gain with its controller selected,
//! any other value with every controller), then random combinations of them at
//! random steps from 1e-7 s to 2 s (values within ±1e4), with a save and a restore at the end. A value
//! outside what a model can fly is refused by `set` or `initialize`, or the run
//! ends in a reported crash; it never unwinds into the FMI glue, and a step that
//! goes on leaves every output finite.

use rotorsim_model::controller::registry;
use rotorsim_model::cosim::{
    Causality, CosimModel, CosimVar, Kind, ModelEntry, StepResult, MODELS,
};

/// A small deterministic generator, so that a failure names a reproducible case.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn settable(v: &CosimVar) -> bool {
    matches!(v.causality, Causality::Parameter | Causality::Input)
}

/// Set `values`, initialise, step `steps` × `h`, save and restore; a refusal
/// is an answer, and so is a crash the model reports.
fn fly(entry: &ModelEntry, values: &[(usize, f64)], h: f64, steps: usize) -> Result<(), String> {
    let mut m: Box<dyn CosimModel> = (entry.create)();
    for &(i, x) in values {
        m.set(i, x)?;
    }
    m.initialize(0.0)?;
    for _ in 0..steps {
        if let StepResult::Terminated { .. } = m.step(h)? {
            return Ok(());
        }
        // a step that goes on hands the host finite outputs
        let vars = &m.info().vars;
        if let Some(i) = (0..vars.len())
            .find(|&i| vars[i].causality == Causality::Output && !m.get(i).is_finite())
        {
            panic!("{} is {} after a step that went on", vars[i].name, m.get(i));
        }
    }
    let mut copy = m.boxed_clone();
    copy.load(&m.save())
}

/// A controller's gain (`elm_smc.k1`) acts only when that controller flies:
/// the value of the model's `controller` parameter that selects it.
fn controller_of(vars: &[CosimVar], name: &str) -> Option<(usize, f64)> {
    let (prefix, _) = name.split_once('.')?;
    let index = registry::index_of(&prefix.replace('_', "-"))?;
    let slot = vars.iter().position(|v| v.name == "controller")?;
    Some((slot, index as f64))
}

fn case_name(entry: &ModelEntry, vars: &[CosimVar], values: &[(usize, f64)], h: f64) -> String {
    let set: Vec<String> = values
        .iter()
        .map(|&(i, x)| format!("{} = {x:?}", vars[i].name))
        .collect();
    format!("{} (h = {h}): {}", entry.name, set.join(", "))
}

/// The controllers a value is flown with: its own for a gain, every one for
/// the other values of a model that selects one (an LQR designed at g = 0
/// panicked, while the default controller took g = 0).
fn controllers_for(vars: &[CosimVar], name: &str) -> Vec<Option<(usize, f64)>> {
    if let Some(c) = controller_of(vars, name) {
        return vec![Some(c)];
    }
    match vars.iter().position(|v| v.name == "controller") {
        Some(slot) if name != "controller" => (0..registry::names().count())
            .map(|k| Some((slot, k as f64)))
            .collect(),
        _ => vec![None],
    }
}

#[test]
fn every_parameter_and_input_at_either_end_of_its_range() {
    let mut panicked = Vec::new();
    for entry in MODELS {
        let vars = (entry.info)().vars;
        for (i, v) in vars.iter().enumerate().filter(|(_, v)| settable(v)) {
            for x in [v.min, v.max].into_iter().filter(|x| x.is_finite()) {
                for c in controllers_for(&vars, &v.name) {
                    let values: Vec<(usize, f64)> = c.into_iter().chain([(i, x)]).collect();
                    if std::panic::catch_unwind(|| fly(entry, &values, 0.01, 20)).is_err() {
                        panicked.push(case_name(entry, &vars, &values, 0.01));
                    }
                }
            }
        }
    }
    assert!(
        panicked.is_empty(),
        "these in-range values panic: {panicked:#?}"
    );
}

#[test]
fn random_combinations_at_any_step() {
    const STEPS: [f64; 5] = [1e-7, 0.0013, 0.05, 0.3333, 2.0];
    let mut rng = Lcg(7);
    let mut panicked = Vec::new();
    for entry in MODELS {
        let vars = (entry.info)().vars;
        for trial in 0..40 {
            let mut values = Vec::new();
            for (i, v) in vars.iter().enumerate().filter(|(_, v)| settable(v)) {
                if rng.uniform() >= 0.3 {
                    continue;
                }
                let (mut lo, hi) = (v.min.max(-1e4), v.max.min(1e4));
                if v.name.ends_with("_dt") {
                    // a period of 1e-7 s over a 2 s step is 2e7 integrations;
                    // the ends of its range are flown by the test above
                    lo = lo.max(1e-4);
                }
                let u = rng.uniform();
                let x = match u {
                    u if u < 0.2 => lo,
                    u if u < 0.4 => hi,
                    _ => lo + (hi - lo) * rng.uniform(),
                };
                let x = match v.kind {
                    Kind::Real => x,
                    _ => x.round().clamp(v.min, v.max),
                };
                values.push((i, x));
            }
            let h = STEPS[trial % STEPS.len()];
            // at most 0.05 s of flight (an integration step may be 1e-7 s)
            let steps = ((0.05 / h).ceil() as usize).clamp(1, 50);
            if std::panic::catch_unwind(|| fly(entry, &values, h, steps)).is_err() {
                panicked.push(case_name(entry, &vars, &values, h));
            }
        }
    }
    assert!(panicked.is_empty(), "these cases panic: {panicked:#?}");
}
