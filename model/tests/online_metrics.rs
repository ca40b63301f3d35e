//! The online metrics of a streamed run equal, bit for bit, the batch metrics of
//! the in-memory trace of the same run (one run feeds both sinks). The online
//! metrics also get every control step (`RowSink::control_step`) and take the
//! metrics of the commands from them: with every step logged those are the
//! rows' too; with fewer rows logged they are the same as with every step.

use std::ops::ControlFlow;

use rotorsim_model::metrics::{self, Trace};
use rotorsim_model::online_metrics::OnlineMetrics;
use rotorsim_model::reference::Reference;
use rotorsim_model::scenario::{preset, Scenario};
use rotorsim_model::sink::RowSink;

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
    let batch = metrics::compute(&trace, window_start);
    // the same rows replayed without the control steps: the rows' metrics
    let mut replayed = OnlineMetrics::new(&trace.columns, window_start);
    for i in 0..trace.nrows() {
        let _ = RowSink::push(&mut replayed, trace.row(i));
    }
    assert_eq!(format!("{:?}", replayed.finish()), format!("{batch:?}"));
    let mut online = online.finish();
    if s.sim.log_every > 1 {
        // the commands' metrics come from every step, the rest from the rows
        if let (Some(o), Some(b)) = (&mut online, &batch) {
            o.controls.clone_from(&b.controls);
        }
    }
    (format!("{online:?}"), format!("{batch:?}"))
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

/// The effort and chattering of the commands, and the rotor travel of the
/// ringing check, are sums over every control step, so `log_every` does not
/// change them. Over the rows, a 6 Hz yaw ringing (the dual-NN SMC on
/// seed002-position) logged at 10 Hz read as a fifth of its chattering.
#[test]
fn the_metrics_of_the_commands_do_not_depend_on_log_every() {
    use rotorsim_model::health::RotorTravel;
    let mut s = preset("seed002-position").unwrap();
    s.controller.name = "dual-nn-smc".into();
    s.sim.duration = 60.0;
    let run = |log_every: u32| {
        let mut s = s.clone();
        s.sim.log_every = log_every;
        let mut sim = s.build().unwrap();
        let columns = sim.closed_loop.columns();
        let mut trace = Trace::new(columns.clone());
        let mut online = OnlineMetrics::new(&columns, s.sim.metrics_start);
        let mut travel = RotorTravel::new(&columns, s.plant.hover_omega(), s.sim.metrics_start);
        let end = sim.run_with(
            log_every,
            &mut ((&mut trace, &mut online), &mut travel),
            |_| ControlFlow::Continue(()),
        );
        assert!(end.status.is_ok());
        let rows = metrics::compute(&trace, s.sim.metrics_start).unwrap();
        (online.finish().unwrap(), travel.busiest().unwrap().1, rows)
    };
    let (every, travel, _) = run(1);
    assert!(
        travel > 1.0,
        "the dual-NN SMC rings on seed002-position: {travel}"
    );
    for n in [10, 100, 1000] {
        let (m, t, rows) = run(n);
        assert_eq!(t, travel, "rotor travel at log_every {n}");
        for (a, b) in m.controls.iter().zip(&every.controls) {
            assert_eq!(a.effort, b.effort, "{} effort at log_every {n}", a.signal);
            let rel = (a.chattering - b.chattering).abs() / b.chattering;
            assert!(
                rel < 1e-12,
                "{} chattering at log_every {n}: {rel}",
                a.signal
            );
        }
        if n == 100 {
            // what the rows alone give: U2's chattering under a fifth
            let u2 = |m: &metrics::Metrics| m.controls[1].chattering;
            assert!(
                u2(&rows) < 0.25 * u2(&every),
                "{} {}",
                u2(&rows),
                u2(&every)
            );
        }
    }
}
