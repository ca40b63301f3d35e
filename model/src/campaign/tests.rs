use super::*;
use crate::scenario::preset;

const TEXT: &str = r#"
name = "t"
base = "circle"
controllers = ["pd", "dual-nn-smc"]
samples = 10
seed = 3
[set]
"sim.duration" = 12.0
[vary]
"plant.mass" = { uniform = [0.8, 1.2], relative = true }
"plant.ixx, plant.iyy" = { normal = [1.0, 0.1], relative = true }
"disturbance.scale" = { choice = [0.0, 1.0, 2.0] }
[reference]
families = ["circle", "waypoints"]
speed = [0.5, 3.0]
[pass]
max_rmse = 0.3
"#;

fn sampler() -> Sampler {
    let c = Campaign::from_toml(TEXT).unwrap();
    c.prepare(&preset("circle").unwrap()).unwrap()
}

#[test]
fn sample_depends_only_on_seed_and_index() {
    let s = sampler();
    let a = s.sample(7).unwrap();
    let _ = s.sample(3).unwrap();
    let b = s.sample(7).unwrap();
    assert_eq!(a.scenario, b.scenario);
    assert_ne!(a.scenario, s.sample(8).unwrap().scenario);
    let base = preset("circle").unwrap();
    let col = |k: &str| a.values.iter().find(|(c, _)| c == k).unwrap().1.clone();
    let f = col("plant.mass").as_float().unwrap();
    assert!([0.0, 1.0, 2.0].contains(&col("disturbance.scale").as_float().unwrap()));
    assert_eq!(a.scenario.plant.mass, base.plant.mass * f);
    assert!((0.8..=1.2).contains(&f));
    assert_eq!(
        a.scenario.plant.ixx / base.plant.ixx,
        a.scenario.plant.iyy / base.plant.iyy
    );
    assert_eq!(a.scenario.sim.duration, 12.0);
}

#[test]
fn errors_name_the_field() {
    let base = preset("circle").unwrap();
    let check = |text: &str, field: &str| {
        let e = Campaign::from_toml(text).and_then(|c| c.prepare(&base).map(|_| ()));
        let e = e.expect_err(text);
        assert!(e.field.contains(field), "{text}: {e}");
    };
    check("[vary]\n\"plant.mas\" = { uniform = [1, 2] }", "plant.mas");
    check(
        "[vary]\n\"plant.mass\" = { uniform = [2, 1] }",
        "plant.mass",
    );
    check(
        "[vary]\n\"plant.mass\" = { normal = [1, -1] }",
        "plant.mass",
    );
    check("samples = 0", "samples");
    check("controllers = [\"nope\"]", "controllers");
    check("[pass]\nmax_rmse = -1", "pass.max_rmse");
    check("[set]\n\"plant.mass\" = -1.0", "plant.mass");
}

#[test]
fn wilson_interval() {
    let (lo, hi) = wilson(8, 10);
    assert!((lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3);
}
