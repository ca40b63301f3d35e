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

/// The closed-loop model replays `rotorsim simulate` bit for bit.
#[test]
fn quadrotor_matches_scenario_runner() {
    let s = scenario::preset("seed000").unwrap();
    let mut sim = s.build().unwrap();
    let mut m = QuadrotorModel::new();
    let info = m.info().clone();
    let ix = |n: &str| info.index_of(n).unwrap();
    m.initialize(0.0).unwrap();
    for k in 0..12_000u64 {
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
        assert_eq!(m.step(1e-3).unwrap(), StepResult::Ok);
        sim.step();
        let st = sim.closed_loop.plant.state();
        for (i, v) in STATE_VARS.iter().enumerate() {
            assert_eq!(
                m.get(ix(v.name)).to_bits(),
                st[i].to_bits(),
                "{} at step {k}",
                v.name
            );
        }
        assert_eq!(m.get(ix("U1")), sim.closed_loop.last.mix.wrench[0]);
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
