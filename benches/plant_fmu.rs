//! Overhead of `simulate --plant-fmu` per control step: one closed-loop step of
//! `hover` (dual-NN SMC, 1 kHz, RK4 at 1 ms, no logging) on the native plant and
//! on our own QuadrotorPlant FMU (FMI 2.0 co-simulation, loaded through the `fmi`
//! importer with examples/plant-fmu/quadrotor-plant.toml): set the inputs,
//! fmi2DoStep over the period, get the 12 states. Needs the FMU from
//! scripts/package-fmus.sh. Both are timed over the same window, fresh runs
//! from t = 0 (the FMU's load and initialization outside the timed region).

use std::path::{Path, PathBuf};
use std::time::Duration;

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rotorsim::plant_fmu::FmuPlant;
use rotorsim_model::scenario::{preset, Scenario, ScenarioSim};
use rotorsim_model::Plant;

/// Steps per fresh run: both plants are timed over the same [0, 2 s] of hover
/// (take-off and settling), from a fresh run every 2,000 steps.
const MAX_STEPS: u64 = 2_000;

fn scenario() -> Scenario {
    let mut s = preset("hover").unwrap();
    s.sim.duration = MAX_STEPS as f64 * s.sim.control_dt;
    s.sim.metrics_start = 0.0;
    s
}

fn fmu() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let p = target.join("fmu/fmi2/QuadrotorPlant.fmu");
    assert!(p.exists(), "{}: run scripts/package-fmus.sh", p.display());
    p
}

/// Time `iters` steps, a fresh run from `make` every MAX_STEPS.
fn time_steps<P: Plant>(iters: u64, make: impl Fn() -> ScenarioSim<P>) -> Duration {
    common::time_in_chunks(iters, MAX_STEPS, make, |sim| {
        std::hint::black_box(sim.step());
    })
}

fn bench(c: &mut Criterion) {
    let s = scenario();
    let fmu = fmu();
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/plant-fmu/quadrotor-plant.toml");
    let mut g = c.benchmark_group("plant_fmu_step");
    g.throughput(Throughput::Elements(1));
    g.bench_function("native/dual-nn-smc/hover", |b| {
        b.iter_custom(|iters| time_steps(iters, || s.build().unwrap()))
    });
    g.bench_function("plant-fmu/dual-nn-smc/hover", |b| {
        b.iter_custom(|iters| {
            time_steps(iters, || {
                s.build_with(FmuPlant::load(&fmu, &map, &s).unwrap())
                    .unwrap()
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
