//! The online metrics of a streamed run equal, bit for bit, the batch metrics of
//! the in-memory trace of the same run (one run feeds both sinks).

use std::ops::ControlFlow;

use rotorsim_model::metrics::{self, Trace};
use rotorsim_model::online_metrics::OnlineMetrics;
use rotorsim_model::reference::Reference;
use rotorsim_model::scenario::{preset, Scenario};

/// Debug text prints every f64 exactly (and tells -0.0 and NaN apart).
fn online_and_batch(s: &Scenario, window_start: f64, stop_at: Option<u64>) -> (String, String) {
    let mut sim = s.build().unwrap();
    let mut trace = Trace::new(sim.closed_loop.columns());
    let mut online = OnlineMetrics::new(&trace.columns, window_start);
    let end = sim.run_with(s.sim.log_every, &mut (&mut trace, &mut online), |k| {
        if stop_at.is_some_and(|n| k >= n) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    if end.status.is_ok() {
        assert_eq!(end.stopped, stop_at.is_some());
    } else {
        assert!(!end.stopped, "a crash is not a stop");
    }
    assert_eq!(online.rows(), trace.nrows() as u64);
    (
        format!("{:?}", online.finish()),
        format!("{:?}", metrics::compute(&trace, window_start)),
    )
}

#[test]
fn seed000_online_equals_batch() {
    let s = preset("seed000").unwrap();
    let (online, batch) = online_and_batch(&s, s.sim.metrics_start, None);
    assert!(batch.starts_with("Some("), "{batch}");
    assert_eq!(online, batch);
}

#[test]
fn other_runs_online_equal_batch() {
    // a step reference (overshoot defined), sparse logging, other windows
    let mut step = preset("hover").unwrap();
    step.sim.duration = 12.0;
    step.sim.log_every = 7;
    step.controller.name = "pd".into();
    let mut circle = preset("circle").unwrap();
    circle.sim.duration = 9.0;
    circle.sim.log_every = 3;
    let mut crash = preset("hover").unwrap();
    crash.controller.name = "pd".into();
    crash.sim.duration = 10.0;
    crash.sim.initial_position = [0.0, 0.0, 3.0];
    crash.sim.initial_velocity = [0.0, 0.0, -15.0];
    let mut line = preset("hover").unwrap();
    line.sim.duration = 8.0;
    line.reference = Reference::Line {
        start: [0.0, 0.0, 1.0],
        velocity: [0.3, -0.1, 0.05],
        t0: 1.0,
        accel_time: 1.0,
        yaw: 0.0,
    };
    for (name, s) in [
        ("step", &step),
        ("circle", &circle),
        ("crash", &crash),
        ("line", &line),
    ] {
        for ws in [0.0, 0.0105, 2.0, 8.5, 50.0] {
            let (online, batch) = online_and_batch(s, ws, None);
            assert_eq!(online, batch, "{name}, window start {ws}");
        }
        // stopped early, as on Ctrl-C
        let (online, batch) = online_and_batch(s, 1.0, Some(3000));
        assert_eq!(online, batch, "{name} stopped at step 3000");
    }
    let (_, batch) = online_and_batch(&step, 0.0, None);
    assert!(batch.contains("overshoot_pct: Some"), "{batch}");
}
