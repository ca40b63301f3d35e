//! A gain declared tunable acts when it is changed on a built controller (the
//! FMU's and the bridge's `set_gain`) exactly as if the controller had been built
//! with it from the scenario's `[controller.<name>]` table: same commands and
//! same signals, bit for bit, for every tunable gain of every registry entry.

use rotorsim_model::controller::{
    self, ControlInput, Controller, ControllerConfig, ControllerContext, Setpoint,
};
use rotorsim_model::quadrotor::QuadParams;

fn ctx() -> ControllerContext {
    ControllerContext {
        nominal: QuadParams::default(),
        control_dt: 1e-3,
        seed: 7,
    }
}

/// A moving reference and a measured state that errs about it on every axis, so
/// that every loop of a cascade works (the same inputs for every controller).
fn inputs(k: u32) -> (Setpoint, [f64; 12]) {
    let t = k as f64 * 1e-3;
    let (s, c) = (0.8 * t).sin_cos();
    let sp = Setpoint {
        pos: [s, 1.0 - c, 1.0 + 0.2 * t],
        vel: [0.8 * c, 0.8 * s, 0.2],
        acc: [-0.64 * s, 0.64 * c, 0.0],
        yaw: 0.3 * t,
        yaw_rate: 0.3,
        yaw_acc: 0.0,
        attitude: None,
    };
    let w = |a: f64, f: f64| a * (f * t).sin();
    let x = [
        sp.pos[0] + 0.2 + w(0.1, 3.0),
        sp.pos[1] - 0.1 + w(0.1, 2.0),
        sp.pos[2] + 0.15 + w(0.05, 4.0),
        0.05 + w(0.05, 7.0),
        -0.04 + w(0.05, 5.0),
        sp.yaw + 0.1 + w(0.05, 3.0),
        sp.vel[0] + w(0.2, 3.0),
        sp.vel[1] + w(0.2, 2.0),
        sp.vel[2] + w(0.1, 4.0),
        w(0.3, 7.0),
        w(0.3, 5.0),
        0.3 + w(0.2, 3.0),
    ];
    (sp, x)
}

/// The commands and signals of 1.5 s of updates, as bits.
fn fly(c: &mut dyn Controller) -> Vec<u64> {
    let mut out = Vec::new();
    for k in 0..1500 {
        let (sp, x) = inputs(k);
        let u = c.update(&ControlInput {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            setpoint: &sp,
            state: &x,
        });
        out.extend(u.iter().chain(c.signals()).map(|v| v.to_bits()));
    }
    out
}

/// A value of gain `i` other than its default, inside its range, that the
/// table accepts (an ordered pair stays ordered).
fn other_value(name: &str, i: usize) -> Option<(f64, ControllerConfig)> {
    let entry = controller::lookup(name).unwrap();
    let spec = &entry.gain_vars[i];
    let d = (entry.default_gain)(i).unwrap();
    let span = spec.max - spec.min;
    let candidates = [
        d * 1.25,
        d * 0.8,
        d + 1e-2 * span.min(1.0),
        d - 1e-2 * span.min(1.0),
    ];
    candidates.into_iter().find_map(|v| {
        if v == d || !(spec.min..=spec.max).contains(&v) {
            return None;
        }
        let mut cfg = ControllerConfig {
            name: name.into(),
            ..ControllerConfig::default()
        };
        assert!(cfg.set_selected_gain(i, v));
        cfg.validate().ok().map(|()| (v, cfg))
    })
}

#[test]
fn a_tunable_gain_set_on_a_built_controller_acts_as_if_built_with_it() {
    let mut checked = 0;
    let mut mismatched = Vec::new();
    for entry in controller::REGISTRY {
        let defaults = ControllerConfig {
            name: entry.name.into(),
            ..ControllerConfig::default()
        };
        for (i, spec) in entry.gain_vars.iter().enumerate() {
            if !spec.tunable {
                continue;
            }
            let Some((v, cfg)) = other_value(entry.name, i) else {
                panic!("{}.{}: no other value in range", entry.name, spec.name);
            };
            let mut built = controller::build(&cfg, &ctx()).unwrap();
            let mut tuned = controller::build(&defaults, &ctx()).unwrap();
            tuned.set_gain(i, v).unwrap();
            assert_eq!(tuned.gain(i), Some(v));
            if fly(built.as_mut()) != fly(tuned.as_mut()) {
                mismatched.push(format!("{}.{} = {v}", entry.name, spec.name));
            }
            checked += 1;
        }
    }
    assert!(checked > 50, "{checked} tunable gains");
    assert!(
        mismatched.is_empty(),
        "set on a built controller, these tunable gains fly otherwise than when built with them: {mismatched:?}"
    );
}
