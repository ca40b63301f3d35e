//! Cost of one `Quadrotor` doStep (default inputs: hover), through direct calls of
//! the exported FMI functions (`fmi2DoStep`, `fmi3DoStep`): with a 1 ms
//! communication step (= control_dt) as a function of simulated time, over
//! [0, 100 s] and over [5,000, 5,100 s]; and with 0.25 ms and 10 ms steps over
//! [0, 100 s] (a quarter period of plant integration, with a controller update at
//! every fourth step; ten control periods).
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

const WINDOW: f64 = 100.0; // s
/// (label, step h, window start in steps of h)
const CASES: [(&str, f64, u64); 4] = [
    ("h = 1 ms)/0-100s", 1e-3, 0),
    ("h = 1 ms)/5000-5100s", 1e-3, 5_000_000),
    ("h = 0.25 ms)/0-100s", 0.25e-3, 0),
    ("h = 10 ms)/0-100s", 10e-3, 0),
];

fn token(model: &str) -> CString {
    let info = (cosim::model(model).expect("model").info)();
    CString::new(info.token()).unwrap()
}

/// Time `iters` doSteps of `h` from the window start `k0` (in steps), restoring
/// the saved state before each run of at most one window; the communication
/// points are `k·h`, as fmpy computes them.
fn time_in_window(
    iters: u64,
    h: f64,
    k0: u64,
    mut restore: impl FnMut(),
    mut step: impl FnMut(f64),
) -> Duration {
    let window_steps = (WINDOW / h).round() as u64;
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let n = left.min(window_steps);
        restore();
        let t = Instant::now();
        for k in k0..k0 + n {
            step(k as f64 * h);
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
    for (label, h, k0) in CASES {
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
                let s = fmi2::fmi2DoStep(inst, t, h, 1);
                assert_eq!(s, fmi2Status_fmi2OK);
            };
            (0..k0).for_each(|k| step(k as f64 * h));
            let mut snap: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2::fmi2GetFMUstate(inst, &mut snap), 0);
            let restore = || assert_eq!(fmi2::fmi2SetFMUstate(inst, snap), 0);
            c.bench_function(&format!("Quadrotor fmi2DoStep ({label}"), |b| {
                b.iter_custom(|iters| time_in_window(iters, h, k0, restore, step))
            });
            assert_eq!(fmi2::fmi2FreeFMUstate(inst, &mut snap), 0);
            fmi2::fmi2FreeInstance(inst);
        }
    }
    for (label, h, k0) in CASES {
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
                    fmi3::fmi3DoStep(inst, t, h, true, &mut ev, &mut term, &mut early, &mut last);
                assert!(s == 0 && !term);
            };
            (0..k0).for_each(|k| step(k as f64 * h));
            let mut snap: fmi3FMUState = std::ptr::null_mut();
            assert_eq!(fmi3::fmi3GetFMUState(inst, &mut snap), 0);
            let restore = || assert_eq!(fmi3::fmi3SetFMUState(inst, snap), 0);
            c.bench_function(&format!("Quadrotor fmi3DoStep ({label}"), |b| {
                b.iter_custom(|iters| time_in_window(iters, h, k0, restore, step))
            });
            assert_eq!(fmi3::fmi3FreeFMUState(inst, &mut snap), 0);
            fmi3::fmi3FreeInstance(inst);
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
