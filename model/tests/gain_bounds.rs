//! Every gain of every registry controller, at either end of the range its table
//! declares, gives a run that ends as a run ends (it completes, crashes or goes
//! non-finite, and says so) — never a panic. A value the law cannot take (a
//! Lyapunov or Riccati equation without a solution) must be outside the range, so
//! that the config, the FMU and the bridge refuse it and name the field.

use rotorsim_model::compare::run_one;
use rotorsim_model::controller::REGISTRY;
use rotorsim_model::scenario::Scenario;

#[test]
fn every_gain_at_its_bounds_runs_without_panicking() {
    let mut broken = Vec::new();
    for entry in REGISTRY {
        for var in entry.gain_vars {
            for value in [var.min, var.max] {
                // the bound it pairs with, if any, moved with it to keep the
                // interval (a lower bound at its maximum lifts the upper one)
                let partner = entry.ordered.iter().find_map(|&(lo, hi)| {
                    let default = |n: &str| {
                        let i = entry.gain_vars.iter().position(|v| v.name == n)?;
                        (entry.default_gain)(i)
                    };
                    if lo == var.name && value > default(hi)? {
                        Some(format!("{hi} = {value:?}\n"))
                    } else if hi == var.name && value < default(lo)? {
                        Some(format!("{lo} = {value:?}\n"))
                    } else {
                        None
                    }
                });
                let text = format!(
                    "preset = \"hover\"\n[sim]\nduration = 1.0\nmetrics_start = 0.0\n\
                     [controller]\nname = \"{0}\"\n[controller.{0}]\n{1} = {2:?}\n{3}",
                    entry.name,
                    var.name,
                    value,
                    partner.unwrap_or_default()
                );
                let s = Scenario::from_toml(&text).unwrap_or_else(|e| {
                    panic!(
                        "{}.{} = {value:?} is in range but refused: {e}",
                        entry.name, var.name
                    )
                });
                let run = std::panic::catch_unwind(|| run_one(&s, entry.name, usize::MAX));
                if run.is_err() {
                    broken.push(format!("{}.{} = {value:?}", entry.name, var.name));
                }
            }
        }
    }
    assert!(
        broken.is_empty(),
        "these in-range gains make the controller panic: {broken:?}"
    );
}
