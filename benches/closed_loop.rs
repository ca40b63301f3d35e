//! Per-step cost of the closed loop (dual-NN SMC or PD, mixer, RK4 at 1 ms, no
//! logging) as a function of simulated time: over [0, 100 s] and over
//! [5,000, 5,100 s] of `hover`.
//!
//! The simulation is run to the window's start once, outside the timed region,
//! and kept as a snapshot. Each measurement steps fresh copies of that snapshot,
//! at most 100,000 steps (100 s) per copy, so every timed step lies inside the
//! window whatever iteration count criterion picks.

use std::time::Duration;

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rotorsim_model::scenario::{preset, ScenarioSim};

const WINDOW_STEPS: u64 = 100_000; // 100 s at 1 kHz

fn at(ctrl: &str, start_steps: u64) -> ScenarioSim {
    let mut s = preset("hover").unwrap();
    s.controller.name = ctrl.into();
    s.sim.duration = 5_100.0;
    let mut sim = s.build().unwrap();
    while sim.closed_loop.steps < start_steps {
        assert!(sim.step().is_ok());
    }
    sim
}

/// Time `iters` steps, all inside [start, start + 100 s] of `snapshot`.
fn time_in_window(snapshot: &ScenarioSim, iters: u64) -> Duration {
    common::time_in_chunks(
        iters,
        WINDOW_STEPS,
        || snapshot.clone(),
        |sim| {
            std::hint::black_box(sim.step());
        },
    )
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_step");
    g.throughput(Throughput::Elements(1));
    for ctrl in ["dual-nn-smc", "pd"] {
        for (label, start) in [("0-100s", 0), ("5000-5100s", 5_000_000)] {
            let snapshot = at(ctrl, start);
            g.bench_function(format!("{ctrl}/hover/{label}"), |b| {
                b.iter_custom(|iters| time_in_window(&snapshot, iters))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
