use super::*;
use crate::quadrotor::{DISTURBANCE_VARS, STATE_VARS};
use crate::scenario;
use crate::stepper::{setpoint_signals, SETPOINT_VARS};

#[test]
fn tables_have_unique_names_and_stable_tokens() {
    for m in MODELS {
        let info = (m.info)();
        let mut names: Vec<_> = info.vars.iter().map(|v| v.name.as_str()).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len(), "{}", m.name);
        assert_eq!((m.create)().info().token(), info.token());
        // the token is a GUID-shaped hash of the table: {8-4-4-4-12} hex
        let tok = info.token();
        let groups: Vec<usize> = tok
            .trim_matches(|c| c == '{' || c == '}')
            .split('-')
            .map(str::len)
            .collect();
        assert_eq!(groups, [8, 4, 4, 4, 12], "{tok}");
        assert!(tok
            .chars()
            .all(|c| c.is_ascii_hexdigit() || "{}-".contains(c)));
        // any change of the table changes it: a start value by one ulp, a unit, a description
        let mut a = info.clone();
        a.vars[0].start = f64::from_bits(a.vars[0].start.to_bits() + 1);
        let mut b = info.clone();
        b.vars[0].unit = "furlong";
        let mut c = info.clone();
        c.vars[0].description.push('.');
        for changed in [a, b, c] {
            assert_ne!(changed.token(), tok, "{}", m.name);
        }
    }
    let mut tokens: Vec<String> = MODELS.iter().map(|m| (m.info)().token()).collect();
    tokens.sort();
    tokens.dedup();
    assert_eq!(tokens.len(), MODELS.len(), "tokens are pairwise different");
}

/// Step `m` beside the scenario runner of `s` for `steps` control periods, fed
/// the scenario's reference and disturbance (and seed 000's parameter change at
/// 10 s), asserting the same plant state bit for bit.
fn assert_replays_scenario(s: &scenario::Scenario, m: &mut QuadrotorModel, steps: u64, what: &str) {
    let mut sim = s.build().unwrap();
    let info = m.info().clone();
    let ix = |n: &str| info.index_of(n).unwrap();
    m.initialize(0.0).unwrap();
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        let sp = s.reference.sample(t);
        let d = s.disturbance.at(t);
        let vals = setpoint_signals(&sp);
        for (i, v) in SETPOINT_VARS.iter().enumerate() {
            m.set(ix(v.name), vals[i]).unwrap();
        }
        for (i, v) in DISTURBANCE_VARS.iter().enumerate() {
            m.set(ix(v.name), d[i]).unwrap();
        }
        let sc = if t >= 10.0 - 1e-12 { 1.5 } else { 1.0 };
        for n in ["mass_scale", "inertia_scale", "drag_scale"] {
            m.set(ix(n), sc).unwrap();
        }
        assert_eq!(m.step(1e-3).unwrap(), StepResult::Ok, "{what}");
        sim.step();
        let st = sim.closed_loop.plant.state();
        for (i, v) in STATE_VARS.iter().enumerate() {
            assert_eq!(
                m.get(ix(v.name)).to_bits(),
                st[i].to_bits(),
                "{what}: {} at step {k}",
                v.name
            );
        }
        assert_eq!(
            m.get(ix("U1")),
            sim.closed_loop.last.mix.wrench[0],
            "{what}"
        );
    }
}

/// The closed-loop model replays `rotorsim simulate` bit for bit.
#[test]
fn quadrotor_matches_scenario_runner() {
    let s = scenario::preset("seed000").unwrap();
    assert_replays_scenario(&s, &mut QuadrotorModel::new(), 12_000, "seed000");
}

/// Every gain, fixed ones included (the LQR's Bryson maxima are its design, used
/// once when it is built), reaches the controller the FMU builds as it reaches
/// the one a scenario's `[controller.<name>]` table builds.
#[test]
fn every_gain_set_before_initialisation_flies_as_the_scenario_table() {
    let base = scenario::preset("seed000").unwrap();
    for (idx, entry) in crate::controller::REGISTRY.iter().enumerate() {
        for (i, spec) in entry.gain_vars.iter().enumerate() {
            let d = (entry.default_gain)(i).unwrap();
            let mut s = base.clone();
            s.controller.name = entry.name.into();
            let Some(v) = [d * 1.25, d * 0.8, d + 0.01, d - 0.01]
                .into_iter()
                .find(|&v| {
                    let mut c = s.controller.clone();
                    v != d && c.set_selected_gain(i, v) && c.validate().is_ok()
                })
            else {
                panic!("{}.{}: no other value", entry.name, spec.name);
            };
            s.controller.set_selected_gain(i, v);
            let mut m = QuadrotorModel::new();
            let name = format!("{}{}", quad_parts::prefix(entry.name), spec.name);
            let info = m.info().clone();
            m.set(info.index_of("controller").unwrap(), idx as f64)
                .unwrap();
            m.set(info.index_of(&name).unwrap(), v).unwrap();
            assert_replays_scenario(&s, &mut m, 300, &format!("{name} = {v}"));
        }
    }
}

#[test]
fn save_load_replays_bit_identically() {
    for entry in MODELS {
        let mut m = (entry.create)();
        m.initialize(0.0).unwrap();
        for _ in 0..100 {
            m.step(1e-3).unwrap();
        }
        let saved = m.save();
        for _ in 0..50 {
            m.step(1e-3).unwrap();
        }
        let a: Vec<u64> = (0..m.info().vars.len())
            .map(|i| m.get(i).to_bits())
            .collect();
        m.load(&saved).unwrap();
        for _ in 0..50 {
            m.step(1e-3).unwrap();
        }
        let b: Vec<u64> = (0..m.info().vars.len())
            .map(|i| m.get(i).to_bits())
            .collect();
        assert_eq!(a, b, "{}", entry.name);
    }
}

// ------------------------------------------------------------ any communication step

use crate::stepper::{Piece, Split, SNAP};

/// The pieces of one interval of length `h` from phase `rest`.
fn pieces(h: f64, dt: f64, rest: &mut f64) -> Vec<Piece> {
    let mut split = Split::new(h, dt, 0.0);
    std::iter::from_fn(|| split.next(rest)).collect()
}

#[test]
fn split_cuts_at_update_instants() {
    let dt = 1e-3;
    let mut rest = 0.0;
    // a whole period from an update instant: the update, then exactly dt
    assert_eq!(pieces(dt, dt, &mut rest), [Piece::Update, Piece::Hold(dt)]);
    assert_eq!(rest, 0.0);
    // 1.5 ms: update, whole period, update, half a period
    let p = pieces(1.5e-3, dt, &mut rest);
    assert_eq!(p.len(), 4);
    assert_eq!(p[..3], [Piece::Update, Piece::Hold(dt), Piece::Update]);
    let Piece::Hold(half) = p[3] else { panic!() };
    assert!((half - 0.5e-3).abs() < 1e-18);
    assert!((rest - 0.5e-3).abs() < 1e-18);
    // 0.25 ms inside the period: no update, the plant only
    let p = pieces(0.25e-3, dt, &mut rest);
    assert_eq!(p.len(), 1);
    assert!(matches!(p[0], Piece::Hold(l) if (l - 0.25e-3).abs() < 1e-18));
    // the rest of the period ends on the instant; the update there is left to the next step
    let p = pieces(0.25e-3, dt, &mut rest);
    assert!(matches!(p[..], [Piece::Hold(_)]));
    assert_eq!(rest, 0.0);
    // 7.3 ms: 8 updates (at 0, 1, ..., 7 ms from now), 7 whole periods and 0.3 ms
    let p = pieces(7.3e-3, dt, &mut rest);
    assert_eq!(p.iter().filter(|p| **p == Piece::Update).count(), 8);
    assert_eq!(p.iter().filter(|p| **p == Piece::Hold(dt)).count(), 7);
    assert_eq!(p.len(), 16);
}

#[test]
fn split_snaps_points_within_the_tolerance_onto_update_instants() {
    let dt = 1e-3;
    let tol = SNAP * dt;
    for h in [dt - 0.9 * tol, dt, dt + 0.9 * tol] {
        let mut rest = 0.0;
        assert_eq!(
            pieces(h, dt, &mut rest),
            [Piece::Update, Piece::Hold(dt)],
            "{h}"
        );
        assert_eq!(rest, 0.0, "{h}");
    }
    // outside the tolerance the point is not the instant
    let mut rest = 0.0;
    let p = pieces(dt - 2.0 * tol, dt, &mut rest);
    assert!(matches!(p[..], [Piece::Update, Piece::Hold(l)] if l < dt));
    assert!(rest > tol);
    let mut rest = 0.0;
    let p = pieces(dt + 2.0 * tol, dt, &mut rest);
    assert_eq!(p[..3], [Piece::Update, Piece::Hold(dt), Piece::Update]);
    // a step that ends within the tolerance before an instant lands on it
    let mut rest = 0.4e-3;
    assert_eq!(
        pieces(0.4e-3 - 0.5 * tol, dt, &mut rest),
        [Piece::Hold(0.4e-3)]
    );
    assert_eq!(rest, 0.0);
    // at 10^4 s a 1 ms grid computed as start + n·h is off by ulps of 10^4
    // (1.8e-12 s, more than SNAP·dt): the tolerance grows with |t|
    let t = 1e4;
    for h in [(t + 2e-3) - (t + 1e-3), (t + 3e-3) - (t + 2e-3)] {
        assert_ne!(h, dt);
        let mut rest = 0.0;
        let mut split = Split::new(h, dt, t);
        let p: Vec<_> = std::iter::from_fn(|| split.next(&mut rest)).collect();
        assert_eq!(p, [Piece::Update, Piece::Hold(dt)], "{h}");
        assert_eq!(rest, 0.0);
    }
    // a step of at most the tolerance at an instant does nothing
    let mut rest = 0.0;
    assert!(pieces(0.5 * tol, dt, &mut rest).is_empty());
    assert_eq!(rest, 0.0);
}

/// Quadrotor with a lateral step through the prefilter (a non-trivial flight).
fn stepped_quadrotor() -> QuadrotorModel {
    let mut m = QuadrotorModel::new();
    let info = m.info().clone();
    let ix = |n: &str| info.index_of(n).unwrap();
    for (n, v) in [
        ("x_ref", 0.5),
        ("y_ref", -0.3),
        ("z_ref", 1.2),
        ("yaw_ref", 0.2),
    ] {
        m.set(ix(n), v).unwrap();
    }
    m.set(ix("use_reference_derivatives"), 0.0).unwrap();
    m.set(ix("d_x"), 0.05).unwrap();
    m.initialize(0.0).unwrap();
    m
}

/// The communication points of a host stepping by `h` to `stop` as fmpy does
/// (`start + n·h`, the last point `stop`).
fn grid(h: f64, stop: f64) -> Vec<f64> {
    let n = (stop / h - 1e-9).ceil() as usize;
    (1..=n).map(|k| (k as f64 * h).min(stop)).collect()
}

/// Every output of `m` at each of `points` (stepping from 0 by their differences).
fn run(m: &mut dyn CosimModel, points: &[f64]) -> Vec<(f64, Vec<f64>)> {
    let outs: Vec<usize> = (0..m.info().vars.len())
        .filter(|&i| m.info().vars[i].causality == Causality::Output)
        .collect();
    let mut rows = Vec::new();
    let mut t = 0.0;
    for &p in points {
        assert_eq!(m.step(p - t).unwrap(), StepResult::Ok, "at {t}");
        t = p;
        // the glue's check of the next communication point (fmu/src/glue)
        assert!(
            (m.time() - t).abs() <= 1e-9 * t.max(1.0),
            "{} vs {t}",
            m.time()
        );
        rows.push((t, outs.iter().map(|&i| m.get(i)).collect()));
    }
    rows
}

/// Largest |a - b| / max(|b|, floor) over the points of `a` that are points of `b`
/// (floor 1e-3: the bound, 1e-6 relative with an absolute floor of 1e-9,
/// is this ≤ 1e-6)
/// (to 1e-9 s); returns it and the number of common points.
fn max_rel_diff(a: &[(f64, Vec<f64>)], b: &[(f64, Vec<f64>)], floor: f64) -> (f64, usize) {
    let (mut worst, mut n) = (0.0f64, 0);
    let mut j = 0;
    for (t, va) in a {
        while j < b.len() && b[j].0 < t - 1e-9 {
            j += 1;
        }
        if j < b.len() && (b[j].0 - t).abs() <= 1e-9 {
            n += 1;
            for (x, y) in va.iter().zip(&b[j].1) {
                worst = worst.max((x - y).abs() / y.abs().max(floor));
            }
        }
    }
    (worst, n)
}

#[test]
fn whole_periods_replay_the_one_millisecond_run_bit_for_bit() {
    let stop = 2.0;
    // steps of exactly 1 ms (h = 1e-3 at every call)
    let mut t = 0.0;
    let exact: Vec<f64> = (0..2000)
        .map(|_| {
            t += 1e-3;
            t
        })
        .collect();
    let base = run(&mut stepped_quadrotor(), &exact);
    // 2 ms and 5 ms steps; 1 ms on fmpy's grid (steps off by an ulp)
    for h in [2e-3, 5e-3] {
        let other = run(&mut stepped_quadrotor(), &grid(h, stop));
        let mut n = 0;
        for (t, v) in &other {
            let row = base.iter().find(|(tb, _)| (tb - t).abs() < 1e-9).unwrap();
            assert_eq!(
                v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                row.1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "h = {h}, t = {t}"
            );
            n += 1;
        }
        assert_eq!(n, (stop / h).round() as usize);
    }
    let fmpy_grid = run(&mut stepped_quadrotor(), &grid(1e-3, stop));
    assert_eq!(fmpy_grid.len(), base.len());
    for ((_, a), (_, b)) in fmpy_grid.iter().zip(&base) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

#[test]
fn coarse_and_fine_steps_agree_with_the_one_millisecond_run() {
    let stop = 20.0;
    let base = run(&mut stepped_quadrotor(), &grid(1e-3, stop));
    for h in [0.25e-3, 0.5e-3, 1.5e-3, 7.3e-3] {
        let other = run(&mut stepped_quadrotor(), &grid(h, stop));
        let (d, n) = max_rel_diff(&other, &base, 1e-3);
        // every 1 ms, 2 ms, 3 ms; 7.3 ms: every 73 ms and the end
        let expect = [20_000, 20_000, 6_667, 274][[0.25e-3, 0.5e-3, 1.5e-3, 7.3e-3]
            .iter()
            .position(|x| *x == h)
            .unwrap()];
        assert_eq!(n, expect, "h = {h}: common points");
        println!("h = {h}: {n} common points, max relative difference {d:.3e}");
        assert!(d <= 1e-6, "h = {h}: max relative difference {d:e}");
    }
}

#[test]
fn a_step_inside_a_period_moves_the_plant_only() {
    let mut m = stepped_quadrotor();
    let info = m.info().clone();
    let ix = |n: &str| info.index_of(n).unwrap();
    m.step(1e-3).unwrap();
    let (u1, z) = (m.get(ix("U1_req")), m.get(ix("z_dot")));
    // two quarter periods from an update instant: the update at 1 ms runs in the
    // first, none in the second; the controls hold, the plant moves
    m.step(0.25e-3).unwrap();
    let u1_after = m.get(ix("U1_req"));
    assert_ne!(u1_after, u1);
    m.step(0.25e-3).unwrap();
    assert_eq!(m.get(ix("U1_req")), u1_after);
    assert_ne!(m.get(ix("z_dot")), z);
    assert!((m.time() - 1.5e-3).abs() < 1e-15);
}

#[test]
fn controller_model_keeps_its_own_clock() {
    let mk = || {
        let mut c = ControllerModel::new();
        let info = c.info().clone();
        c.set(info.index_of("z_ref").unwrap(), 1.0).unwrap();
        c.set(info.index_of("z").unwrap(), 0.2).unwrap();
        c.initialize(0.0).unwrap();
        c
    };
    // inputs held: 0.3 ms steps update at the same instants as 1 ms steps, so
    // the outputs agree bit for bit at the common points
    let a = run(&mut mk(), &grid(1e-3, 0.03));
    let b = run(&mut mk(), &grid(0.3e-3, 0.03));
    let (d, n) = max_rel_diff(&b, &a, 1e-300);
    assert_eq!(d, 0.0);
    assert_eq!(n, 10); // every 3 ms
                       // the outputs change only at the steps that contain an update instant
    let mut c = mk();
    let outs = |c: &ControllerModel| {
        (0..c.info().vars.len())
            .map(|i| c.get(i).to_bits())
            .collect::<Vec<_>>()
    };
    c.step(1e-3).unwrap();
    let mut last = outs(&c);
    let mut changed = 0;
    for k in 0..10 {
        c.step(0.4e-3).unwrap();
        let now = outs(&c);
        // the step [1 + 0.4k, 1.4 + 0.4k) ms holds an update when a whole ms lies in it
        let t0 = 1.0 + k as f64 * 0.4;
        let holds = (1..6).any(|i| (i as f64) >= t0 - 1e-9 && (i as f64) < t0 + 0.4 - 1e-9);
        assert_eq!(now != last, holds, "step {k}");
        changed += (now != last) as usize;
        last = now;
    }
    assert_eq!(changed, 4); // at 1, 2, 3 and 4 ms
}

/// A measured state the law cannot act on (finite, 1e300 m) ends the run with
/// the reason, as the plant models end theirs on a non-finite state: the
/// controller alone never hands a host a NaN rotor-speed command.
#[test]
fn controller_model_terminates_on_a_non_finite_command() {
    let mut c = ControllerModel::new();
    let info = c.info().clone();
    c.set(info.index_of("z_ref").unwrap(), 1.0).unwrap();
    c.initialize(0.0).unwrap();
    assert_eq!(c.step(5e-3).unwrap(), StepResult::Ok);
    for name in ["x", "y", "z", "x_dot", "y_dot", "z_dot"] {
        c.set(info.index_of(name).unwrap(), 1e300).unwrap();
    }
    let mut ended = None;
    for _ in 0..10 {
        match c.step(1e-3).unwrap() {
            StepResult::Ok => {}
            StepResult::Terminated {
                reason,
                last_successful_time,
            } => {
                ended = Some((reason, last_successful_time));
                break;
            }
        }
    }
    let (reason, t) = ended.expect("a non-finite command ends the run");
    assert!(reason.contains("not finite"), "{reason}");
    assert!((0.005..0.016).contains(&t), "ended at {t}");
    // the outputs a host reads after it are the last finite command
    for name in ["omega1", "omega4", "U1", "U2", "U3", "U4"] {
        let v = c.get(info.index_of(name).unwrap());
        assert!(v.is_finite(), "{name} = {v}");
    }
}

#[test]
fn any_step_save_load_and_crash() {
    // a state saved inside a control period replays bit for bit
    let mut m = stepped_quadrotor();
    m.step(1.3e-3).unwrap();
    let saved = m.save();
    let after = |m: &mut QuadrotorModel| {
        for h in [0.4e-3, 2.9e-3, 0.1e-3] {
            m.step(h).unwrap();
        }
        (0..m.info().vars.len())
            .map(|i| m.get(i).to_bits())
            .collect::<Vec<_>>()
    };
    let a = after(&mut m);
    m.load(&saved).unwrap();
    assert!((m.time() - 1.3e-3).abs() < 1e-18);
    assert_eq!(after(&mut m), a);
    // a crash inside a long step ends at the failed piece; its start is the last
    // successful time
    let mut m = QuadrotorModel::new();
    let info = m.info().clone();
    m.set(info.index_of("z_0").unwrap(), 0.5).unwrap();
    m.set(info.index_of("omega_max").unwrap(), 1.0).unwrap();
    m.initialize(0.0).unwrap();
    let mut t = 0.0;
    loop {
        match m.step(7.3e-3).unwrap() {
            StepResult::Ok => t += 7.3e-3,
            StepResult::Terminated {
                last_successful_time,
                ..
            } => {
                assert!(last_successful_time >= t - 1e-12 && last_successful_time < t + 7.3e-3);
                assert!(m.time() > last_successful_time && m.time() <= t + 7.3e-3 + 1e-12);
                assert!((m.time() - last_successful_time) <= 1e-3 + 1e-12);
                break;
            }
        }
        assert!(t < 1.0);
    }
}

/// A host whose clock starts at a large time (a Unix time of 1.7e9 s, or 1e10):
/// every model advances by each step, and the closed loop flies as it does from
/// 0. The relative snap tolerance once grew to a whole control period there, and
/// the models with a controller clock then integrated nothing, stepping "OK".
#[test]
fn every_model_advances_at_large_start_times() {
    for start in [1.7e9, 1e10] {
        for entry in MODELS {
            let mut m = (entry.create)();
            m.initialize(start).unwrap();
            for k in 1..=2000u32 {
                assert_eq!(m.step(1e-3).unwrap(), StepResult::Ok, "{}", entry.name);
                let want = start + f64::from(k) * 1e-3;
                // a time of 1e10 s resolves to about 2e-6 s; the models that
                // take any step sum them, so a rounding each
                assert!(
                    (m.time() - want).abs() <= f64::from(k + 4) * f64::EPSILON * start,
                    "{} from {start}: at {} after {k} steps, not {want}",
                    entry.name,
                    m.time()
                );
            }
        }
        // the closed loop climbs to its 1 m reference as it does from 0
        let (mut late, mut early) = (QuadrotorModel::new(), QuadrotorModel::new());
        late.initialize(start).unwrap();
        early.initialize(0.0).unwrap();
        for _ in 0..2000 {
            late.step(1e-3).unwrap();
            early.step(1e-3).unwrap();
        }
        let z = late.info().index_of("z").unwrap();
        assert!(
            (late.get(z) - early.get(z)).abs() < 1e-6,
            "z {} from {start}, {} from 0",
            late.get(z),
            early.get(z)
        );
    }
}

/// A step of 1e300 s (or any that is more than 10^8 periods of the model's
/// clock) is refused at once with the count; it ran for ever.
#[test]
fn a_step_of_more_than_1e8_periods_is_refused() {
    for entry in MODELS {
        let mut m = (entry.create)();
        m.initialize(0.0).unwrap();
        let e = m.step(1e300).unwrap_err();
        assert!(
            e.contains("one step takes at most 100000000"),
            "{}: {e}",
            entry.name
        );
        // nothing moved: the next ordinary step is the first
        assert_eq!(m.time(), 0.0, "{}", entry.name);
        assert_eq!(m.step(1e-3).unwrap(), StepResult::Ok, "{}", entry.name);
    }
}

/// A single long step ends on its communication point: the time left is
/// counted in whole periods, not the difference of 100,000 subtractions (a
/// 100 s step at 1 ms ended 1.1e-10 s short, 1e4 s 1.6e-6 s short).
#[test]
fn a_long_single_step_ends_on_its_communication_point() {
    for (name, mut m) in [
        (
            "Quadrotor",
            Box::new(QuadrotorModel::new()) as Box<dyn CosimModel>,
        ),
        ("DualNnSmc", Box::new(ControllerModel::new())),
    ] {
        m.initialize(0.0).unwrap();
        assert_eq!(m.step(0.0137).unwrap(), StepResult::Ok, "{name}");
        assert_eq!(m.step(100.0).unwrap(), StepResult::Ok, "{name}");
        let t = m.time();
        assert!((t - 100.0137).abs() <= 1e-13 * t, "{name}: {t}");
        assert_eq!(m.step(0.001).unwrap(), StepResult::Ok, "{name}");
    }
}

/// A drag within its range but too fast for the RK4 sub-step (kfrx / ixx =
/// 5236 1/s at 1 ms) is an error naming it: at initialisation for the closed
/// loop, at the step for the plant (whose sub-step depends on the step, and
/// which Model Exchange integrates with the host's solver). A drag_scale input
/// that makes it so is refused by the step that takes it, nothing moved.
#[test]
fn a_drag_too_fast_for_the_rk4_step_is_an_error() {
    let mut q = QuadrotorModel::new();
    let kfrx = q.info().index_of("kfrx").unwrap();
    q.set(kfrx, 20.0).unwrap();
    let e = q.initialize(0.0).unwrap_err();
    assert!(
        e.contains("kfrx / ixx = 5236 1/s") && e.contains("lower integration_dt"),
        "{e}"
    );

    let mut p = PlantModel::new();
    let ix = |n: &str| p.info().index_of(n).unwrap();
    let (kfrx, dt, drag_scale) = (ix("kfrx"), ix("integration_dt"), ix("drag_scale"));
    p.set(kfrx, 20.0).unwrap();
    p.initialize(0.0).unwrap();
    assert!(p.step(1e-3).unwrap_err().contains("kfrx / ixx"));
    // a finer sub-step takes it (stable below 0.000531 s)
    p.set(dt, 5e-4).unwrap();
    assert_eq!(p.step(1e-3).unwrap(), StepResult::Ok);

    // kfrx = 5: 1309 1/s, stable at 1 ms; a drag_scale of 3 makes it 3927 1/s
    let mut q = QuadrotorModel::new();
    let iq = |n: &str| q.info().index_of(n).unwrap();
    let (q_kfrx, q_drag_scale, phi) = (iq("kfrx"), iq("drag_scale"), iq("phi"));
    q.set(q_kfrx, 5.0).unwrap();
    q.initialize(0.0).unwrap();
    assert_eq!(q.step(1e-3).unwrap(), StepResult::Ok);
    q.set(q_drag_scale, 3.0).unwrap();
    let e = q.step(1e-3).unwrap_err();
    assert!(
        e.contains("kfrx / ixx = 3927 1/s") && e.contains("drag_scale"),
        "{e}"
    );
    assert_eq!(q.time(), 1e-3);
    // back to a stable scale, it flies on
    q.set(q_drag_scale, 1.0).unwrap();
    assert_eq!(q.step(1e-3).unwrap(), StepResult::Ok);
    assert!(q.get(phi).is_finite());

    p.set(drag_scale, 3.0).unwrap();
    p.set(kfrx, 5.0).unwrap();
    p.set(dt, 1e-3).unwrap();
    assert!(p.step(1e-3).unwrap_err().contains("3927 1/s"));
}

/// Inertias no rigid body has (one principal moment far above the sum of the
/// other two) are refused at initialisation, naming the moment, by each
/// model that takes a quadrotor table: the closed loop and the plant (their
/// vehicle), the controller (its nominal model).
#[test]
fn inertias_no_rigid_body_has_are_refused_at_initialisation() {
    let refused = |m: &mut dyn CosimModel| {
        let ixx = m.info().index_of("ixx").unwrap();
        m.set(ixx, 1000.0).unwrap();
        let e = m.initialize(0.0).unwrap_err();
        assert!(
            e.contains("`ixx`: 1000 kg.m2 is more than iyy + izz") && e.contains("no rigid body"),
            "{e}"
        );
        // a table 5 % past the bound, as a measured one can be, is taken
        m.set(ixx, 1.05 * (3.82e-3 + 7.65e-3)).unwrap();
        m.initialize(0.0).unwrap();
    };
    refused(&mut QuadrotorModel::new());
    refused(&mut PlantModel::new());
    refused(&mut ControllerModel::new());
    // in step mode, the next step refuses it and moves nothing
    let mut q = QuadrotorModel::new();
    let ixx = q.info().index_of("ixx").unwrap();
    q.initialize(0.0).unwrap();
    assert_eq!(q.step(1e-3).unwrap(), StepResult::Ok);
    q.set(ixx, 1000.0).unwrap();
    assert!(q.step(1e-3).unwrap_err().contains("no rigid body"));
    assert_eq!(q.time(), 1e-3);
    q.set(ixx, 3.82e-3).unwrap();
    assert_eq!(q.step(1e-3).unwrap(), StepResult::Ok);
}

/// A gain bound above the bound it pairs with is refused at initialisation,
/// named (each gain is set on its own, so only the whole table can be checked).
#[test]
fn a_lower_bound_above_its_upper_bound_is_refused_at_initialisation() {
    let mut q = QuadrotorModel::new();
    let ix = |n: &str| q.info().index_of(n).unwrap();
    let (lo, hi) = (ix("dual_nn_smc.lambda1_min"), ix("dual_nn_smc.lambda1_max"));
    q.set(lo, 50.0).unwrap();
    q.set(hi, 2.0).unwrap();
    let e = q.initialize(0.0).unwrap_err();
    assert!(
        e.contains("lambda1_min = 50 is above lambda1_max = 2"),
        "{e}"
    );
    q.set(hi, 60.0).unwrap();
    q.initialize(0.0).unwrap();
}

/// In step mode the bounds are tunable one at a time: a step taken while the
/// pair is misordered is refused and nothing moves; once the other bound
/// follows, the run goes on. Both models that carry a controller.
#[test]
fn a_step_with_a_lower_bound_above_its_upper_bound_is_refused_and_moves_nothing() {
    let mut q = QuadrotorModel::new();
    let ix = |n: &str| q.info().index_of(n).unwrap();
    let (lo, hi, z) = (
        ix("dual_nn_smc.lambda1_min"),
        ix("dual_nn_smc.lambda1_max"),
        ix("z"),
    );
    q.initialize(0.0).unwrap();
    assert_eq!(q.step(1e-3).unwrap(), StepResult::Ok);
    let z1 = q.get(z);
    q.set(lo, 50.0).unwrap();
    let e = q.step(1e-3).unwrap_err();
    assert!(
        e.contains("lambda1_min = 50 is above lambda1_max = 10"),
        "{e}"
    );
    assert_eq!((q.time(), q.get(z)), (1e-3, z1));
    q.set(hi, 60.0).unwrap();
    assert_eq!(q.step(1e-3).unwrap(), StepResult::Ok);
    assert_eq!(q.time(), 2e-3);

    let mut c = ControllerModel::new();
    let ix = |n: &str| c.info().index_of(n).unwrap();
    let (lo, hi, dt) = (
        ix("dual_nn_smc.lambda1_min"),
        ix("dual_nn_smc.lambda1_max"),
        ix("control_dt"),
    );
    let h = c.get(dt);
    c.initialize(0.0).unwrap();
    assert_eq!(c.step(h).unwrap(), StepResult::Ok);
    c.set(lo, 50.0).unwrap();
    assert!(c.step(h).unwrap_err().contains("lambda1_min = 50"));
    assert_eq!(c.time(), h);
    c.set(hi, 60.0).unwrap();
    assert_eq!(c.step(h).unwrap(), StepResult::Ok);
}

/// A TRMS parameter within its range but too fast for the RK4 step is refused
/// by the step, naming the rate, and nothing moves; a shorter integration_dt
/// flies it. (T11 = 0.003 s at the default 0.01 s step reached 1e302 rad with
/// every step "ok" until a value overflowed at 3 s.)
#[test]
fn a_trms_too_fast_for_its_rk4_step_is_refused() {
    let entry = model("Trms").unwrap();
    let info = (entry.info)();
    let idx = |n: &str| info.index_of(n).unwrap();
    let mut m = (entry.create)();
    let t11 = idx("T11");
    m.set(t11, 0.003).unwrap();
    m.initialize(0.0).unwrap();
    let pitch = idx("pitch");
    let before = m.get(pitch);
    let Err(e) = m.step(0.1) else {
        panic!("accepted")
    };
    assert!(
        e.contains("T10 / T11") && e.contains("integration_dt"),
        "{e}"
    );
    assert_eq!(m.get(pitch), before);
    assert_eq!(m.time(), 0.0);
    let mut m = (entry.create)();
    m.set(t11, 0.003).unwrap();
    m.set(idx("integration_dt"), 0.001).unwrap();
    m.initialize(0.0).unwrap();
    for _ in 0..30 {
        assert!(matches!(m.step(0.1), Ok(StepResult::Ok)));
    }
    assert!(m.get(pitch).abs() < 2.0, "pitch {}", m.get(pitch));
}
