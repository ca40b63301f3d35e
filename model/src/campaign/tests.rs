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
"plant.ixx, plant.iyy, plant.izz" = { normal = [1.0, 0.1], relative = true }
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
    // one factor for the three moments: a rigid body's inertias stay one
    assert_eq!(
        a.scenario.plant.ixx / base.plant.ixx,
        a.scenario.plant.iyy / base.plant.iyy
    );
    assert_eq!(
        a.scenario.plant.ixx / base.plant.ixx,
        a.scenario.plant.izz / base.plant.izz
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
    // the name makes a folder and a results section's markers
    for bad in ["", "x-->y", "a/b", "a b"] {
        check(&format!("name = \"{bad}\""), "name");
    }
    // 10^10 samples would exhaust the memory before the first flight
    check("samples = 10000000000", "samples");
    check("controllers = [\"nope\"]", "controllers");
    check("[pass]\nmax_rmse = -1", "pass.max_rmse");
    check("[set]\n\"plant.mass\" = -1.0", "plant.mass");
    // paths the sampler sets itself: a value there was overwritten without a word
    for (text, field, why) in [
        (
            "[vary]\n\"sim.seed\" = { uniform = [0, 100] }",
            "vary.\"sim.seed\"",
            "own sim.seed",
        ),
        (
            "[set]\n\"sim.seed\" = 7",
            "set.\"sim.seed\"",
            "own sim.seed",
        ),
        (
            "[vary]\n\"controller.name\" = { choice = [\"lqr\", \"smc\"] }",
            "vary.\"controller.name\"",
            "`controllers` list",
        ),
    ] {
        let e = Campaign::from_toml(text).and_then(|c| c.prepare(&base).map(|_| ()));
        let e = e.expect_err(text);
        assert!(e.field == field && e.message.contains(why), "{text}: {e}");
    }
    // a drawn value of the wrong type: one line, as a scenario file's error is
    let text = "[vary]\n\"plant.mass\" = { choice = [\"heavy\"] }";
    let e = Campaign::from_toml(text)
        .and_then(|c| c.prepare(&base).map(|_| ()))
        .expect_err(text);
    assert_eq!(e.field, "plant.mass");
    assert_eq!(
        e.message,
        "invalid type: string \"heavy\", expected f64 (in sample 0; each of the first 32 samples is invalid for this field)"
    );
    // a [set] plant value of the wrong type, with the plant drawn: the
    // controllers' nominal model is a copy of that plant, and the error names
    // the plant field the campaign wrote (it named `nominal.ixx`)
    let text = "[set]\n\"plant.ixx\" = \"big\"\n[vary]\n\"plant.mass\" = { uniform = [1, 2] }";
    let e = Campaign::from_toml(text)
        .and_then(|c| c.prepare(&base).map(|_| ()))
        .expect_err(text);
    assert_eq!(e.field, "plant.ixx", "{e}");
}

/// A draw out of range by chance is that sample's (an invalid row), not the
/// campaign's, even when it is sample 0's; a distribution wholly out of range,
/// or a [set] value every sample refuses, is the campaign's, named.
#[test]
fn an_invalid_first_sample_is_the_samples_and_an_invalid_distribution_the_campaigns() {
    let base = preset("hover").unwrap();
    let prepare = |text: String| {
        Campaign::from_toml(&text)
            .unwrap()
            .prepare(&base)
            .map(|_| ())
    };
    let mass =
        |dist: &str, n: u64| format!("samples = {n}\nseed = 2\n[vary]\n\"plant.mass\" = {dist}\n");
    // seed 2: sample 0 draws a negative mass from normal(0.2, 0.5), a later one does not
    let c = Campaign::from_toml(&mass("{ normal = [0.2, 0.5] }", 8)).unwrap();
    let s = c
        .prepare(&base)
        .expect("a campaign with some valid samples");
    let e = s
        .sample(0)
        .map(|_| ())
        .expect_err("sample 0 of seed 2 is invalid");
    assert_eq!(e.field, "plant.mass");
    assert!((1..8).any(|k| s.sample(k).is_ok()));
    // with that one sample only, nothing could fly
    let e = prepare(mass("{ normal = [0.2, 0.5] }", 1)).unwrap_err();
    assert!(e.message.ends_with("(in sample 0; the only one)"), "{e}");
    let e = prepare(mass("{ uniform = [-2.0, -1.0] }", 100)).unwrap_err();
    assert_eq!(e.field, "plant.mass");
    let why = "(in sample 0; each of the first 32 samples is invalid for this field)";
    assert!(e.message.ends_with(why), "{e}");
    // the [set] error of every sample is named, not sample 0's negative mass
    let e = prepare(mass("{ normal = [0.2, 0.5] }", 8) + "[set]\n\"sim.duration\" = 2.0\n")
        .unwrap_err();
    assert_eq!(e.field, "sim.metrics_start", "{e}");
    let why = "(in sample 1; each of the first 8 samples is invalid, 7 of them for this field)";
    assert!(e.message.ends_with(why), "{e}");
}

#[test]
fn wilson_interval() {
    let (lo, hi) = wilson(8, 10);
    assert!((lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3);
}

#[test]
fn student_t_quantiles() {
    // exact values: R qt(0.975, df)
    for (df, t) in [
        (9, 2.262157),
        (11, 2.200985),
        (20, 2.085963),
        (30, 2.042272),
        (199, 1.971957),
        (1000, 1.962339),
    ] {
        assert!(
            (t_975(df) - t).abs() < 1e-3,
            "df {df}: {} vs {t}",
            t_975(df)
        );
    }
    let (m, h) = mean_ci95(&[1.0, 2.0, 3.0]);
    assert_eq!(m, 2.0);
    assert!((h - 4.303 / 3f64.sqrt()).abs() < 1e-9);
    assert!(mean_ci95(&[1.0]).1.is_nan());
}

#[test]
fn max_accel_bounds_the_drawn_routes() {
    let text = TEXT
        .replace(
            "speed = [0.5, 3.0]",
            "speed = [0.5, 3.0]\nmax_accel = 2.0\nfamilies = [\"circle\", \"figure8\", \"helix\"]",
        )
        .replace("families = [\"circle\", \"waypoints\"]\n", "");
    let c = Campaign::from_toml(&text).unwrap();
    let s = c.prepare(&preset("circle").unwrap()).unwrap();
    for k in 0..40 {
        let r = s.sample(k).unwrap().scenario.reference;
        let mut peak: f64 = 0.0;
        // the steady route, after the take-off ramp (circle_start 3 s + ramp_time 5 s)
        for i in 0..4000 {
            let sp = r.sample(8.0 + i as f64 * 5e-3);
            peak = peak.max((sp.acc[0].powi(2) + sp.acc[1].powi(2)).sqrt());
        }
        assert!(peak <= 2.0 * (1.0 + 1e-6), "sample {k}: {peak} m/s²");
    }
    let bad = TEXT.replace("speed = [0.5, 3.0]", "speed = [0.5, 3.0]\nmax_accel = -1.0");
    let e = Campaign::from_toml(&bad).unwrap_err();
    assert_eq!(e.field, "reference.max_accel");
}

#[test]
fn feasibility_flags_what_no_controller_can_fly() {
    use crate::campaign::feasibility::required_tilt;
    let mut s = preset("hover").unwrap();
    s.reference = crate::reference::Reference::Hover {
        position: [0.0, 0.0, 1.0],
        yaw: 0.0,
    };
    s.disturbance = crate::disturbance::Disturbance::None {};
    assert!(required_tilt(&s) < 1e-9);
    // a constant 3 m/s² wind needs atan(3/9.81) = 0.296 rad of lean
    s.disturbance = crate::disturbance::Disturbance::Wind {
        accel: 3.0,
        direction: 0.0,
    };
    assert!((required_tilt(&s) - (3.0f64 / 9.81).atan()).abs() < 1e-9);
    // 9 m/s² needs 0.74 rad: beyond the default tilt limit of 0.6
    s.disturbance = crate::disturbance::Disturbance::Wind {
        accel: 9.0,
        direction: 1.0,
    };
    assert!(required_tilt(&s) > s.controller.tilt_max);
    // the sampler writes both columns
    let smp = sampler();
    let a = smp.sample(1).unwrap();
    assert!(a.values.iter().any(|(k, _)| k == "required_tilt"));
    assert!(a
        .values
        .iter()
        .any(|(k, v)| k == "feasible" && v.as_bool().is_some()));
}

#[test]
fn a_claim_table_gives_its_verdict_and_bad_claims_name_the_field() {
    let with = |claim: &str| Campaign::from_toml(&format!("{TEXT}\n[claim]\n{claim}"));
    let c =
        with("text = \"x\"\nsupported_min_success = 0.95\npartly_max_median_rmse = 0.05").unwrap();
    let rule = c.claim.unwrap();
    assert_eq!(rule.verdict(0.96, Some(0.2)), "supported");
    assert_eq!(rule.verdict(0.67, Some(0.028)), "partly supported");
    assert_eq!(rule.verdict(0.67, Some(0.08)), "not supported");
    assert_eq!(rule.verdict(0.67, None), "not supported");
    assert!(Campaign::from_toml(TEXT).unwrap().claim.is_none());
    let e = with("text = \"x\"\nsupported_min_success = 1.5\npartly_max_median_rmse = 0.05")
        .unwrap_err();
    assert_eq!(e.field, "claim.supported_min_success");
    let e = with("text = \"x\"\npartly_max_median_rmse = 0.05").unwrap_err();
    assert_eq!(e.field, "claim.supported_min_success");
    let e =
        with("text = \"x\"\nsupported_min_success = 0.9\npartly_max_median_rmse = 0.05\nextra = 1")
            .unwrap_err();
    assert_eq!(e.field, "claim.extra");
}

/// A route's random waypoints are bounded: `points = [1e8, 1e8]` held 18 GB, and
/// 1e12 would not fit any machine.
#[test]
fn route_points_are_bounded() {
    let with = |points: &str| {
        Campaign::from_toml(&TEXT.replace(
            "speed = [0.5, 3.0]",
            &format!("speed = [0.5, 3.0]\npoints = {points}"),
        ))
    };
    assert!(with(&format!("[3, {MAX_ROUTE_POINTS}]")).is_ok());
    let e = with("[1000000000000, 1000000000000]").unwrap_err();
    assert_eq!(e.field, "reference.points");
    assert!(
        e.message.contains("at most 10000 random waypoints")
            && e.message.contains("got 1000000000000"),
        "{e}"
    );
}

/// A campaign's draw of `plant.*` is the vehicle that flies; the controllers
/// keep the base's model (the robustness campaign's mass and inertia draws were
/// the controllers' own model too: a redesign per sample, not an uncertainty).
/// Varying `nominal.*` with it tells them.
#[test]
fn plant_draws_are_not_told_to_the_controllers() {
    let s = sampler();
    let base = preset("circle").unwrap();
    let a = s.sample(7).unwrap();
    assert_ne!(a.scenario.plant.mass, base.plant.mass);
    assert_eq!(a.scenario.nominal(), &base.plant);
    // the built scenario's controller and mixer use the nominal model
    let sim = a.scenario.build().unwrap();
    assert_eq!(sim.closed_loop.mixer_params, base.plant);
    // told: the same draw on both
    let told = TEXT.replace("\"plant.mass\" = ", "\"plant.mass, nominal.mass\" = ");
    let c = Campaign::from_toml(&told).unwrap();
    let t = c.prepare(&base).unwrap().sample(7).unwrap();
    assert_eq!(t.scenario.nominal().mass, t.scenario.plant.mass);
    assert_eq!(t.scenario.nominal().ixx, base.plant.ixx);
}

/// Two mistakes that ran without a word: a relative draw on a field whose base
/// value is 0 (every sample flew 0), and a path drawn twice (the factors
/// compounded, while each key's CSV column showed its own draw).
#[test]
fn a_draw_that_varies_nothing_or_twice_is_refused() {
    let base = preset("circle").unwrap();
    let prep = |vary: &str| {
        let text = TEXT.replace(
            "\"plant.mass\" = { uniform = [0.8, 1.2], relative = true }",
            vary,
        );
        Campaign::from_toml(&text).unwrap().prepare(&base)
    };
    let e = prep("\"plant.motor_tau\" = { uniform = [0.8, 1.2], relative = true }").unwrap_err();
    assert_eq!(e.field, "vary.\"plant.motor_tau\"");
    assert!(e.message.contains("base value is 0"), "{}", e.message);
    // (the keys are taken in their sorted order: the later one is named)
    let e =
        prep("\"plant.mass, plant.ixx\" = { uniform = [0.8, 1.2], relative = true }").unwrap_err();
    assert_eq!(e.field, "vary.\"plant.mass, plant.ixx\"");
    assert!(
        e.message
            .contains("varied by `plant.ixx, plant.iyy, plant.izz` too"),
        "{e:?}"
    );
    let e =
        prep("\"plant.mass, plant.mass\" = { uniform = [0.8, 1.2], relative = true }").unwrap_err();
    assert!(e.message.contains("varied by"), "{e:?}");
    assert!(prep("\"plant.motor_tau\" = { uniform = [0.0, 0.05] }").is_ok());
}

/// A draw into an integer field is rounded there, and its CSV column says the
/// value that flew (it showed the raw draw, 3.7 for a run of 4).
#[test]
fn a_draw_into_an_integer_field_is_recorded_as_set() {
    let base = preset("circle").unwrap();
    let text = TEXT.replace(
        "\"disturbance.scale\" = { choice = [0.0, 1.0, 2.0] }",
        "\"sim.log_every\" = { uniform = [1, 9] }",
    );
    let s = Campaign::from_toml(&text).unwrap().prepare(&base).unwrap();
    for k in 0..20 {
        let a = s.sample(k).unwrap();
        let col = a.values.iter().find(|(c, _)| c == "sim.log_every").unwrap();
        let n = col.1.as_integer().expect("an integer column");
        assert_eq!(n as u32, a.scenario.sim.log_every, "sample {k}");
        assert!((1..=9).contains(&n));
    }
}
