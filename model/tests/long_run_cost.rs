//! The cost of a control step must not grow with simulated time.
//!
//! On a long `hover`, the dual-NN SMC's hidden weights on inputs that stay at zero
//! (x, y and the z reference's rate and acceleration) leak to zero through the
//! e-modification of seed 000 eq. 18. Unflushed, they reached the subnormal range
//! after ≈ 4,000 s and stayed there, and every later step cost 2.5–4× more. This
//! test compares, in one run and one thread, the per-step cost over
//! [5,000, 5,100 s] with the cost over [0, 100 s].
//!
//! Robust to a loaded machine: both windows are cut into a hundred 1 s slices
//! (1,000 steps, well under a scheduler time slice), the slices of the two windows
//! are timed alternately (so a load change hits both), three rounds, and the ratio
//! is taken between the two windows' 10th percentiles. A low quantile is the cost
//! of a step when the thread was not preempted; on a shared machine the median
//! mostly measures the share of a core the thread happened to get. Subnormal
//! arithmetic slows every slice of the late window, so it moves the quantile too.

use std::time::Instant;

use rotorsim_model::scenario::{preset, ScenarioSim};

const SLICE_STEPS: u64 = 1_000; // 1 s at 1 kHz
const SLICES: usize = 100; // 100 slices = the 100 s window
const ROUNDS: usize = 3;

/// Snapshots of the simulation at the start of each slice of [t0, t0 + 100 s];
/// `sim` must be at t0 and is left at t0 + 100 s.
fn slice_starts(sim: &mut ScenarioSim) -> Vec<ScenarioSim> {
    let mut starts = Vec::with_capacity(SLICES);
    for _ in 0..SLICES {
        starts.push(sim.clone());
        for _ in 0..SLICE_STEPS {
            assert!(sim.step().is_ok());
        }
    }
    starts
}

/// Nanoseconds per step over one slice, from a fresh copy of its start.
fn time_slice(start: &ScenarioSim) -> f64 {
    let mut sim = start.clone();
    let t = Instant::now();
    for _ in 0..SLICE_STEPS {
        std::hint::black_box(sim.step());
    }
    t.elapsed().as_nanos() as f64 / SLICE_STEPS as f64
}

/// The q-quantile (nearest rank) of `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

#[test]
fn hover_step_cost_at_5000_s_is_within_1_3x_of_the_first_100_s() {
    let mut s = preset("hover").unwrap();
    assert_eq!(s.controller.name, "dual-nn-smc");
    s.sim.duration = 5_100.0;
    let mut sim = s.build().unwrap();
    let early = slice_starts(&mut sim);
    while sim.closed_loop.steps < 5_000_000 {
        assert!(
            sim.step().is_ok(),
            "hover failed at t = {}",
            sim.closed_loop.time()
        );
    }
    let late = slice_starts(&mut sim);
    assert_eq!(sim.closed_loop.steps, 5_100_000);

    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        for i in 0..SLICES {
            a.push(time_slice(&early[i]));
            b.push(time_slice(&late[i]));
        }
    }
    let (ea, eb) = (quantile(&a, 0.1), quantile(&b, 0.1));
    let ratio = eb / ea;
    eprintln!(
        "hover per-step cost, 10th percentile (median): [0, 100 s] {ea:.0} ns ({:.0} ns), \
         [5000, 5100 s] {eb:.0} ns ({:.0} ns), ratio {ratio:.2}",
        quantile(&a, 0.5),
        quantile(&b, 0.5)
    );
    assert!(
        ratio <= 1.3,
        "a step at 5,000 s costs {ratio:.2}× a step in the first 100 s \
         ({eb:.0} ns vs {ea:.0} ns): some state is decaying into subnormal floats"
    );
}
