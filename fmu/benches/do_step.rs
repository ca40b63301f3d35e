//! Cost of one `Quadrotor` doStep with a 1 ms communication step (default inputs:
//! hover), through direct calls of the exported FMI functions (`fmi2DoStep`,
//! `fmi3DoStep`), as a function of simulated time: over [0, 100 s] and over
//! [5,000, 5,100 s].
//!
//! A fresh instance per window is stepped to the window's start outside the timed
//! region and its state saved (`fmi2GetFMUstate` / `fmi3GetFMUState`). Each
//! measurement restores that state (untimed) at least every 100,000 steps, so every
//! timed doStep lies inside the window whatever iteration count criterion picks.

use std::ffi::CString;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use fmi_sys::fmi2::*;
use fmi_sys::fmi3::fmi3FMUState;
use rotorsim_fmu::{fmi2, fmi3};
use rotorsim_model::cosim;

const H: f64 = 1e-3;
const WINDOW_STEPS: u64 = 100_000; // 100 s
const WINDOWS: [(&str, u64); 2] = [("0-100s", 0), ("5000-5100s", 5_000_000)];

fn token(model: &str) -> CString {
    let info = (cosim::model(model).expect("model").info)();
    CString::new(info.token()).unwrap()
}

/// Time `iters` doSteps from the window start `k0` (in steps), restoring the
/// saved state before each run of at most `WINDOW_STEPS`.
fn time_in_window(
    iters: u64,
    k0: u64,
    mut restore: impl FnMut(),
    mut step: impl FnMut(f64),
) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let n = left.min(WINDOW_STEPS);
        restore();
        let t = Instant::now();
        for k in k0..k0 + n {
            step(k as f64 * H);
        }
        total += t.elapsed();
        left -= n;
    }
    total
}

fn bench(c: &mut Criterion) {
    let name = CString::new("bench").unwrap();
    let guid = token("Quadrotor");
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    for (label, k0) in WINDOWS {
        unsafe {
            let inst = fmi2::fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            );
            assert!(!inst.is_null());
            assert_eq!(fmi2::fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(fmi2::fmi2EnterInitializationMode(inst), 0);
            assert_eq!(fmi2::fmi2ExitInitializationMode(inst), 0);
            let step = |t: f64| {
                let s = fmi2::fmi2DoStep(inst, t, H, 1);
                assert_eq!(s, fmi2Status_fmi2OK);
            };
            (0..k0).for_each(|k| step(k as f64 * H));
            let mut snap: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2::fmi2GetFMUstate(inst, &mut snap), 0);
            let restore = || assert_eq!(fmi2::fmi2SetFMUstate(inst, snap), 0);
            c.bench_function(&format!("Quadrotor fmi2DoStep (h = 1 ms)/{label}"), |b| {
                b.iter_custom(|iters| time_in_window(iters, k0, restore, step))
            });
            assert_eq!(fmi2::fmi2FreeFMUstate(inst, &mut snap), 0);
            fmi2::fmi2FreeInstance(inst);
        }
    }
    for (label, k0) in WINDOWS {
        unsafe {
            let inst = fmi3::fmi3InstantiateCoSimulation(
                name.as_ptr(),
                guid.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                None,
            );
            assert!(!inst.is_null());
            assert_eq!(
                fmi3::fmi3EnterInitializationMode(inst, false, 0.0, 0.0, false, 0.0),
                0
            );
            assert_eq!(fmi3::fmi3ExitInitializationMode(inst), 0);
            let step = |t: f64| {
                let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
                let s =
                    fmi3::fmi3DoStep(inst, t, H, true, &mut ev, &mut term, &mut early, &mut last);
                assert!(s == 0 && !term);
            };
            (0..k0).for_each(|k| step(k as f64 * H));
            let mut snap: fmi3FMUState = std::ptr::null_mut();
            assert_eq!(fmi3::fmi3GetFMUState(inst, &mut snap), 0);
            let restore = || assert_eq!(fmi3::fmi3SetFMUState(inst, snap), 0);
            c.bench_function(&format!("Quadrotor fmi3DoStep (h = 1 ms)/{label}"), |b| {
                b.iter_custom(|iters| time_in_window(iters, k0, restore, step))
            });
            assert_eq!(fmi3::fmi3FreeFMUState(inst, &mut snap), 0);
            fmi3::fmi3FreeInstance(inst);
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
