//! Bad scenario files get an error naming the field; nothing panics.

use rotorsim_model::scenario::Scenario;

fn err(text: &str) -> String {
    match Scenario::from_toml(text) {
        Ok(_) => panic!("accepted bad config:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_field_is_named() {
    let e = err("[plant]\nmasss = 1.0\n");
    assert!(e.contains("plant") && e.contains("masss"), "{e}");
    let e = err("[sim]\nduraton = 3.0\n");
    assert!(e.contains("duraton"), "{e}");
    let e = err("[controller.dual-nn-smc]\nfk_q = 3.0\n");
    assert!(e.contains("fk_q"), "{e}");
    let e = err("bogus = 1\n");
    assert!(e.contains("bogus"), "{e}");
}

#[test]
fn nan_is_named() {
    let e = err("[plant]\nixx = nan\n");
    assert!(e.contains("plant.ixx") && e.contains("finite"), "{e}");
    let e = err("[controller.dual-nn-smc]\nfk_z = nan\n");
    assert!(e.contains("controller.dual-nn-smc.fk_z"), "{e}");
    let e = err("[reference]\nkind = \"hover\"\nposition = [0.0, nan, 1.0]\n");
    assert!(e.contains("reference.position"), "{e}");
    let e = err("[reference]\nyaw = nan\n");
    assert!(e.contains("reference.yaw"), "{e}");
    let e = err("[reference]\nkind = \"figure8\"\ncenter = [0.0, 0.0, 1.0]\namplitude = 1.0\nomega = 0.5\nyaw = nan\n");
    assert!(e.contains("reference.yaw"), "{e}");
}

#[test]
fn negative_mass_or_inertia_is_named() {
    let e = err("[plant]\nmass = -0.5\n");
    assert!(
        e.contains("plant.mass") && e.contains("out of range"),
        "{e}"
    );
    let e = err("[plant]\nizz = -1e-3\n");
    assert!(e.contains("plant.izz"), "{e}");
}

/// One principal moment far above the sum of the other two (a unit slip in one
/// field): no rigid body, and the run would turn non-finite within a second.
/// Refused, naming the moment, in the vehicle and in the controllers' model;
/// the seed's own table (I_z 0.13 % above I_x + I_y) and a pair scaled by 0.95
/// (5 % past) are taken.
#[test]
fn inertias_no_rigid_body_has_are_named() {
    let e = err("[plant]\nixx = 1000\n");
    assert!(
        e.contains("plant.ixx")
            && e.contains("1000 kg.m2 is more than iyy + izz = 0.01147 kg.m2")
            && e.contains("no rigid body"),
        "{e}"
    );
    let e = err("[nominal]\nizz = 0.5\n");
    assert!(e.contains("nominal.izz") && e.contains("ixx + iyy"), "{e}");
    Scenario::from_toml("[plant]\nixx = 3.629e-3\niyy = 3.629e-3\n").unwrap();
    let e = err("[plant]\nixx = 3.4e-3\niyy = 3.4e-3\n");
    assert!(e.contains("plant.izz"), "{e}");
}

#[test]
fn duration_below_one_control_step_is_named() {
    // 1e-4 s rounds to no step of the 1 ms control step; before the check the
    // run ended "ok" with no metrics
    let e = err("[sim]\nduration = 1e-4\nmetrics_start = 0.0\n");
    assert!(
        e.contains("sim.duration") && e.contains("control step") && e.contains("0.001"),
        "{e}"
    );
    // half a step rounds to one step and runs
    let s = Scenario::from_toml("[sim]\nduration = 5e-4\nmetrics_start = 0.0\n").unwrap();
    assert_eq!(s.sim.total_steps(), 1);
}

#[test]
fn unknown_controller_is_named() {
    let e = err("[controller]\nname = \"mpc\"\n");
    assert!(
        e.contains("controller.name") && e.contains("mpc") && e.contains("dual-nn-smc"),
        "{e}"
    );
}

#[test]
fn wrong_types_and_syntax_are_reported() {
    let e = err("[plant]\nmass = \"heavy\"\n");
    assert!(e.contains("plant.mass"), "{e}");
    let e = err("[plant\nmass = 1\n");
    assert!(e.contains("TOML"), "{e}");
    let e = err("preset = \"nope\"\n");
    assert!(e.contains("preset") && e.contains("seed000"), "{e}");
    let e = err("[sim]\ncontrol_dt = 0.0\n");
    assert!(e.contains("sim.control_dt"), "{e}");
    let e = err("[[events.param_change]]\nt = 1.0\nmass = -2.0\n");
    assert!(e.contains("events.param_change[0].mass"), "{e}");
}

#[test]
fn a_partial_file_is_enough() {
    let s = Scenario::from_toml("preset = \"circle\"\n[sim]\nduration = 8.0\n").unwrap();
    assert_eq!(s.sim.duration, 8.0);
    assert_eq!(s.name, "circle+file");
    assert_eq!(s.controller.name, "dual-nn-smc");
}

/// (field named, message) of a bad file.
fn field_err(text: &str) -> (String, String) {
    match Scenario::from_toml(text) {
        Ok(_) => panic!("accepted bad config:\n{text}"),
        Err(e) => (e.field, e.message),
    }
}

#[test]
fn the_full_path_of_a_bad_value_inside_a_kind_table_is_named() {
    // `[disturbance]` and `[reference]` are chosen by `kind`; serde alone reports
    // only the table for a value inside them
    let (f, m) = field_err("[disturbance]\nkind = \"constant\"\nvalue = [1.0, 2.0]\n");
    assert_eq!(f, "disturbance.value", "{m}");
    assert!(m.contains("invalid length 2"), "{m}");
    assert!(!m.contains("\nin `"), "no repeated path: {m}");
    let (f, m) = field_err(
        "[disturbance]\nkind = \"sinusoid\"\noffset = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\namplitude = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nfrequency = \"fast\"\n",
    );
    assert_eq!(f, "disturbance.frequency", "{m}");
    let (f, _) = field_err("[disturbance]\nkind = \"constant\"\n");
    assert_eq!(f, "disturbance.value");
    let (f, m) = field_err("[disturbance]\nkind = \"wind\"\naccel = 1.0\ndirecton = 0.5\n");
    assert_eq!(f, "disturbance.directon");
    assert!(m.contains("did you mean `direction`?"), "{m}");
    let (f, _) = field_err(
        "[disturbance]\nkind = \"sum\"\n[[disturbance.parts]]\nkind = \"constant\"\nvalue = [1.0]\n",
    );
    assert_eq!(f, "disturbance.parts[0].value");
    // a key or a kind inside one part is named at that part (serde gives the sum's
    // table only: `disturbance.acel`, `disturbance`)
    let (f, m) = field_err(
        "[disturbance]\nkind = \"sum\"\nparts = [{ kind = \"seed000\" }, { kind = \"wind\", acel = 1.0 }]\n",
    );
    assert_eq!(f, "disturbance.parts[1].acel", "{m}");
    assert!(m.contains("did you mean `accel`?"), "{m}");
    let (f, m) = field_err(
        "[disturbance]\nkind = \"sum\"\nparts = [{ kind = \"seed000\" }, { kind = \"wnd\" }]\n",
    );
    assert_eq!(f, "disturbance.parts[1].kind", "{m}");
    assert!(
        m.contains("unknown variant `wnd`") && m.contains("did you mean `wind`?"),
        "{m}"
    );
    // a sum inside a sum
    let (f, m) = field_err(
        "[disturbance]\nkind = \"sum\"\nparts = [{ kind = \"sum\", parts = [{ kind = \"wind\", accel = 1.0, direction = 0.0, gust = 2.0 }] }]\n",
    );
    assert_eq!(f, "disturbance.parts[0].parts[0].gust", "{m}");
    // a bad key beside the parts is the sum table's
    let (f, m) =
        field_err("[disturbance]\nkind = \"sum\"\nscale = 2.0\nparts = [{ kind = \"seed000\" }]\n");
    assert_eq!(f, "disturbance.scale", "{m}");
    let (f, m) = field_err(
        "[reference]\nkind = \"waypoints\"\npoints = [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0]]\nsegment_time = 2.0\n",
    );
    assert_eq!(f, "reference.points[1]", "{m}");
    // two values that fit the message: the table, and both candidates
    let (f, m) = field_err(
        "[reference]\nkind = \"step\"\nfrom = [0.0, 0.0, 1.0, 0.0]\nto = [1.0, 0.0, 1.0, 0.0]\n",
    );
    assert_eq!(f, "reference", "{m}");
    assert!(
        m.ends_with("(in `reference.from` or `reference.to`)"),
        "{m}"
    );
    // outside a kind table serde's own path stays
    let (f, _) = field_err("[sim]\ninitial_position = [1.0]\n");
    assert_eq!(f, "sim.initial_position");
    let (f, _) = field_err("[plant]\nmass = \"heavy\"\n");
    assert_eq!(f, "plant.mass");
}

#[test]
fn the_top_level_list_includes_preset() {
    let (f, m) = field_err("bogus = 1\n");
    assert_eq!(f, "bogus");
    assert!(m.contains("expected one of `preset`, `name`"), "{m}");
    for k in [
        "plant",
        "controller",
        "reference",
        "disturbance",
        "events",
        "sim",
    ] {
        assert!(m.contains(&format!("`{k}`")), "{k} missing: {m}");
    }
    // a table's list is its own keys, without `preset`
    let (_, m) = field_err("[plant]\nbogus = 1.0\n");
    assert!(!m.contains("`preset`"), "{m}");
}

#[test]
fn misspelt_keys_and_names_get_a_suggestion() {
    let cases = [
        ("presett = \"hover\"\n", "presett", "preset"),
        ("[controler]\nname = \"pd\"\n", "controler", "controller"),
        ("[plant]\nmas = 1.0\n", "plant.mas", "mass"),
        ("[sim]\nduraton = 3.0\n", "sim.duraton", "duration"),
        (
            "[controller.pd]\nkp_xyy = 1.0\n",
            "controller.pd.kp_xyy",
            "kp_xy",
        ),
        (
            "[disturbance]\nkind = \"constnt\"\n",
            "disturbance.kind",
            "constant",
        ),
        (
            "[reference]\nkind = \"circl\"\n",
            "reference.kind",
            "circle",
        ),
        (
            "[controller]\nname = \"dual-nn\"\n",
            "controller.name",
            "dual-nn-smc",
        ),
        ("[controller]\nname = \"PD\"\n", "controller.name", "pd"),
        ("preset = \"hovr\"\n", "preset", "hover"),
        ("preset = \"seed-000\"\n", "preset", "seed000"),
    ];
    for (text, field, meant) in cases {
        let (f, m) = field_err(text);
        assert_eq!(f, field, "{text}");
        assert!(
            m.contains(&format!("(did you mean `{meant}`?)")),
            "{text}: {m}"
        );
    }
    // nothing close: no suggestion, the list only
    let (_, m) = field_err("[controller]\nname = \"mpc\"\n");
    assert!(!m.contains("did you mean"), "{m}");
    assert!(m.contains("known: dual-nn-smc"), "{m}");
    let (_, m) = field_err("[plant]\nzzzzzz = 1.0\n");
    assert!(!m.contains("did you mean"), "{m}");
}

#[test]
fn suggestions_of_names() {
    use rotorsim_model::params::did_you_mean;
    let names = ["seed000", "seed000-tuned", "hover", "circle", "figure8"];
    assert_eq!(did_you_mean("figure-8", names), Some("figure8"));
    assert_eq!(did_you_mean("Hover", names), Some("hover"));
    assert_eq!(did_you_mean("seed000-tund", names), Some("seed000-tuned"));
    assert_eq!(did_you_mean("quadrotor", names), None);
}

#[test]
fn a_gain_the_law_cannot_take_is_refused_by_name() {
    // k1 = 0 or k2 = 0 leaves the Lyapunov equation of ELM-SMC's and BP-NN-SMC's
    // surface (seed 001 eq. 35) without a solution
    for (ctrl, gain) in [
        ("elm-smc", "k1"),
        ("elm-smc", "k2"),
        ("bp-nn-smc", "k1"),
        ("bp-nn-smc", "k2"),
    ] {
        let e = err(&format!(
            "[controller]\nname = \"{ctrl}\"\n[controller.{ctrl}]\n{gain} = 0.0\n"
        ));
        assert!(
            e.contains(&format!("controller.{ctrl}.{gain}")) && e.contains("out of range"),
            "{e}"
        );
    }
}

/// A drag too fast for the RK4 step (kfrx = 20 N·m·s/rad is within its range,
/// but kfrx/ixx = 5236 1/s at a 1 ms step): refused, naming the coefficient and
/// the longest stable step. It flew "ok" on the ground with roll angles of
/// 1e44 rad, since the ground contact zeroes the attitude at every step.
#[test]
fn a_drag_too_fast_for_the_integration_step_is_named() {
    let e = err("[plant]\nkfrx = 20.0\n");
    assert!(
        e.contains("plant.kfrx") && e.contains("kfrx / ixx = 5236 1/s") && e.contains("0.000531 s"),
        "{e}"
    );
    // a 50 Hz loop and plant with a drag 3600 times the paper's
    let e = err("[sim]\ncontrol_dt = 0.02\nintegration_dt = 0.02\n[plant]\nkfry = 2.0\n");
    assert!(
        e.contains("plant.kfry") && e.contains("RK4 steps of 0.02 s"),
        "{e}"
    );
    // a finer integration step takes it
    let ok = "[sim]\ncontrol_dt = 0.02\nintegration_dt = 0.005\n[plant]\nkfry = 2.0\n";
    assert!(Scenario::from_toml(ok).is_ok());
    // a parameter change that makes the drag so, within the run; not one after it
    let e = err("[sim]\nduration = 10.0\n[[events.param_change]]\nt = 2.0\ndrag = 30000.0\n");
    assert!(
        e.contains("events.param_change[0]") && e.contains("drag × 30000"),
        "{e}"
    );
    let later = "[sim]\nduration = 10.0\n[[events.param_change]]\nt = 20.0\ndrag = 30000.0\n";
    assert!(Scenario::from_toml(later).is_ok());
}

/// A start below the ground is refused: the ground contact lifted it to z = 0 in
/// the first step, a jump of metres the trace showed as a flight.
#[test]
fn a_start_below_the_ground_is_refused() {
    let e = err("[sim]\ninitial_position = [0.0, 0.0, -2.0]\n");
    assert!(
        e.contains("sim.initial_position") && e.contains("z = -2 m is below the ground"),
        "{e}"
    );
    assert!(Scenario::from_toml("[sim]\ninitial_position = [0.0, 0.0, 0.0]\n").is_ok());
}

/// A bound above the bound it pairs with is refused by name (the projection onto
/// [lambda1_min, lambda1_max] with min 50 > max 2 held lambda1 at 2 and the run
/// said nothing; ELM-SMC drew its widths from an empty interval).
#[test]
fn a_lower_bound_above_its_upper_bound_is_named() {
    for (ctrl, lo, hi) in [
        ("dual-nn-smc", "lambda1_min", "lambda1_max"),
        ("dual-nn-smc", "lambda2_min_rot", "lambda2_max_rot"),
        ("elm-smc", "width_min", "width_max"),
        ("bp-nn-smc", "width_min", "width_max"),
    ] {
        let e = err(&format!(
            "[controller]\nname = \"{ctrl}\"\n[controller.{ctrl}]\n{lo} = 50.0\n{hi} = 2.0\n"
        ));
        assert!(
            e.contains(&format!("controller.{ctrl}.{lo}"))
                && e.contains(&format!("50 is above {hi} = 2")),
            "{e}"
        );
        let equal = format!(
            "[controller]\nname = \"{ctrl}\"\n[controller.{ctrl}]\n{lo} = 2.0\n{hi} = 2.0\n"
        );
        assert!(
            Scenario::from_toml(&equal).is_ok(),
            "{ctrl}: a point interval"
        );
    }
}

/// A table given as something else is named: `plant = [5.0]` was read by
/// position as the mass, the preset's other fields kept without a word; a
/// `kind = "none"` disturbance took any other key unread.
#[test]
fn a_table_given_as_an_array_and_keys_the_none_disturbance_lacks_are_named() {
    let e = err("plant = [5.0]\n");
    assert!(
        e.contains("`plant`") && e.contains("expected a table"),
        "{e}"
    );
    let e = err("[controller]\nname = \"pd\"\npd = [1.0, 2.0]\n");
    assert!(
        e.contains("controller.pd") && e.contains("expected a table"),
        "{e}"
    );
    let e = err("[disturbance]\nkind = \"none\"\nscale = 3.0\n");
    assert!(
        e.contains("disturbance.scale") && e.contains("unknown field"),
        "{e}"
    );
    assert!(Scenario::from_toml("[disturbance]\nkind = \"none\"\n").is_ok());
}

/// g = 0 was in range: the LQR's hover design then panicked (its linearisation
/// has no tilt-to-acceleration coupling) and four controllers gave NaN. The
/// range starts at 0.1 m/s², and every controller flies there.
#[test]
fn a_weightless_plant_is_refused_and_low_gravity_flies() {
    let e = err("[plant]\ng = 0.0\n");
    assert!(e.contains("plant.g"), "{e}");
    for name in rotorsim_model::controller::registry::names() {
        let s = Scenario::from_toml(&format!(
            "preset = \"hover\"\n[plant]\ng = 0.1\n[sim]\nduration = 2.0\nmetrics_start = 0.0\n[controller]\nname = \"{name}\"\n"
        ))
        .unwrap();
        let r = s.build().unwrap().run(100, |_| {});
        assert!(r.status.is_ok(), "{name}: {:?}", r.status);
        let z = r.trace.column("z").unwrap();
        assert!(z.iter().all(|v| v.is_finite()), "{name}");
    }
}

/// `[nominal]` is the vehicle as the controller knows it: what it does not give
/// is the plant's; its values are checked and named like the plant's.
#[test]
fn a_nominal_model_takes_the_plant_where_it_is_silent() {
    let s =
        Scenario::from_toml("[plant]\nmass = 0.7\nixx = 0.005\n[nominal]\nmass = 0.6\n").unwrap();
    let n = s.nominal.clone().expect("a nominal model");
    assert_eq!((n.mass, n.ixx), (0.6, 0.005));
    assert_eq!(s.plant.mass, 0.7);
    // written out, it reads back the same
    let again = Scenario::from_toml(&s.to_toml()).unwrap();
    assert_eq!(again.nominal, s.nominal);
    let e = err("[nominal]\nmass = -1.0\n");
    assert!(e.contains("nominal.mass"), "{e}");
    let e = err("[nominal]\nmasss = 1.0\n");
    assert!(e.contains("masss"), "{e}");
    // without it the controller knows the plant
    let s = Scenario::from_toml("[plant]\nmass = 0.7\n").unwrap();
    assert!(s.nominal.is_none() && s.nominal().mass == 0.7);
}

/// A fixed point of the reference below the ground is refused, named (it flew
/// with status "ok", the vehicle sitting on the ground).
#[test]
fn a_reference_below_the_ground_is_named() {
    for (text, field) in [
        ("[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, -3.0]\n", "reference.position"),
        (
            "[reference]\nkind = \"waypoints\"\npoints = [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, -5.0, 0.0]]\nsegment_time = 2.0\nprefilter_omega = 2.0\n",
            "reference.points[1]",
        ),
        (
            "[reference]\nkind = \"step\"\nfrom = [0.0, 0.0, 1.0]\nto = [0.0, 0.0, -1.0]\n",
            "reference.to",
        ),
        (
            "[reference]\nkind = \"circle\"\ncenter = [0.0, 0.0, -1.0]\nradius = 1.0\nomega = 0.5\n",
            "reference.center",
        ),
    ] {
        let (f, m) = field_err(text);
        assert_eq!(f, field, "{m}");
        assert!(m.contains("below the ground (z = 0, up positive)"), "{m}");
    }
    // on the ground is a place a route may go (a landing)
    Scenario::from_toml("[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n").unwrap();
}

/// A seed past the largest TOML integer (a float in a file, or a Python int past
/// i64) gives the range a file can hold, not serde's `expected u64` alone.
#[test]
fn a_seed_out_of_the_toml_integer_range_gives_the_range() {
    let (f, m) = field_err("[sim]\nseed = 1.8446744073709552e19\n");
    assert_eq!(f, "sim.seed", "{m}");
    assert!(
        m.ends_with("(a whole number from 0 to 9223372036854775807, the largest TOML integer)"),
        "{m}"
    );
    let e = Scenario::from_toml("[sim]\nseed = 9223372036854775808\n").unwrap_err();
    assert!(
        e.message.contains("line 2")
            && e.message
                .ends_with("a TOML integer is at most 9223372036854775807)"),
        "{e}"
    );
}
