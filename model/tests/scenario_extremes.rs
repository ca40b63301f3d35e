//! Scenario files with extreme numbers (0, ±1, ±1e300, the smallest subnormal,
//! 1e9, -1e-9) in every reference kind, every disturbance kind and the `[sim]`
//! table, flown by every registry controller in turn. Each is refused with an
//! error that names its field and stays short (no number spelled out in
//! hundreds of digits), or it flies to a reported end; none panics.

use rotorsim_model::compare::run_one;
use rotorsim_model::controller::REGISTRY;
use rotorsim_model::scenario::Scenario;

const EXTREMES: [&str; 9] = [
    "0.0", "-1.0", "1e300", "-1e300", "1e-300", "5e-324", "1e9", "0.5", "-1e-9",
];

fn v3(x: &str) -> String {
    format!("[{x}, {x}, {x}]")
}

fn v6(x: &str) -> String {
    format!("[{x}, {x}, {x}, {x}, {x}, {x}]")
}

/// (table, body) of every case.
fn cases() -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    for x in EXTREMES {
        let (a, b) = (v3(x), v6(x));
        let reference = [
            format!("kind = \"hover\"\nposition = {a}\nyaw = {x}"),
            format!("kind = \"step\"\nfrom = [0.0, 0.0, 1.0]\nto = {a}\nt0 = {x}\nrise_time = {x}\nyaw = {x}"),
            format!("kind = \"line\"\nstart = [0.0, 0.0, 1.0]\nvelocity = {a}\nt0 = {x}\naccel_time = {x}"),
            format!("kind = \"circle\"\ncenter = [0.0, 0.0, 1.0]\nradius = {x}\nomega = {x}\nramp_time = {x}\ncircle_start = {x}\nstart_altitude = {x}"),
            format!("kind = \"helix\"\ncenter = [0.0, 0.0, 1.0]\nradius = {x}\nomega = {x}\nclimb_rate = {x}\nramp_time = {x}"),
            format!("kind = \"figure8\"\ncenter = [0.0, 0.0, 1.0]\namplitude = {x}\nomega = {x}\nstart_altitude = {x}"),
            format!("kind = \"waypoints\"\npoints = [[0.0, 0.0, 1.0, 0.0], [{x}, {x}, {x}, {x}]]\nsegment_time = {x}\nprefilter_omega = {x}"),
            format!("kind = \"waypoints\"\npoints = [[{x}, {x}, {x}, {x}]]\nsegment_time = 1.0\nprefilter_omega = {x}"),
            format!("kind = \"attitude\"\nposition = [0.0, 0.0, 1.0]\noffset = {a}\namplitude = {a}\nomega = {a}\nphase = {a}"),
        ];
        out.extend(reference.into_iter().map(|r| ("reference", r)));
        let disturbance = [
            format!("kind = \"constant\"\nvalue = {b}"),
            format!("kind = \"sinusoid\"\noffset = {b}\namplitude = {b}\nfrequency = {b}"),
            format!("kind = \"seed000\"\nscale = {x}"),
            format!("kind = \"wind\"\naccel = {x}\ndirection = {x}"),
            format!(
                "kind = \"dryden\"\nw20 = {x}\naltitude = {x}\nmin_airspeed = {x}\ncoupling = {x}"
            ),
            format!("kind = \"dryden\"\nw20 = 15.0\ndirection = {x}"),
        ];
        out.extend(disturbance.into_iter().map(|d| ("disturbance", d)));
        let sim = [
            format!("duration = 1.0\nmetrics_start = {x}\ninitial_position = {a}\ninitial_attitude = {a}\ninitial_velocity = {a}\ninitial_rates = {a}"),
            format!("duration = {x}\nmetrics_start = 0.0"),
            format!("duration = 1.0\nmetrics_start = 0.0\ncontrol_dt = {x}\nintegration_dt = {x}"),
            // alone, since control_dt refuses most of these values first
            format!("duration = 1.0\nmetrics_start = 0.0\nintegration_dt = {x}"),
        ];
        out.extend(sim.into_iter().map(|s| ("sim", s)));
    }
    out
}

#[test]
fn extreme_numbers_are_refused_by_name_or_flown_without_panic() {
    let (mut problems, mut flown, mut refused) = (Vec::new(), 0, 0);
    for (k, (table, body)) in cases().into_iter().enumerate() {
        let controller = REGISTRY[k % REGISTRY.len()].name;
        let mut text = format!(
            "preset = \"hover\"\n[controller]\nname = \"{controller}\"\n[{table}]\n{body}\n"
        );
        if table != "sim" {
            text.push_str("[sim]\nduration = 1.0\nmetrics_start = 0.0\n");
        }
        match Scenario::from_toml(&text) {
            Err(e) => {
                refused += 1;
                let message = e.to_string();
                if !e.field.starts_with(table) || message.len() > 160 {
                    problems.push(format!("refused as `{message}`:\n{text}"));
                }
            }
            Ok(s) => {
                flown += 1;
                let run = std::panic::catch_unwind(|| run_one(&s, controller, usize::MAX));
                if run.is_err() {
                    problems.push(format!("panicked:\n{text}"));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n----\n"));
    // both paths are exercised
    assert!(
        flown > 50 && refused > 40,
        "flown {flown}, refused {refused}"
    );
}

#[test]
fn a_refused_number_reads_as_it_was_written() {
    let refusal = |sim: &str| {
        Scenario::from_toml(&format!("preset = \"hover\"\n[sim]\n{sim}\n"))
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        refusal("control_dt = 1e-300"),
        "config field `sim.control_dt`: 1e-300 is out of range [1e-6, 1] s"
    );
    assert_eq!(
        refusal("duration = 1e300"),
        "config field `sim.duration`: must be in (0, 1000000], got 1e300"
    );
    // 1e-300 s would be 1e297 sub-steps per control period: a run that never ends
    assert_eq!(
        refusal("integration_dt = 1e-300"),
        "config field `sim.integration_dt`: 1e-300 is out of range [1e-7, 1] s"
    );
    assert_eq!(
        refusal("control_dt = 0.25e-6"),
        "config field `sim.control_dt`: 2.5e-7 is out of range [1e-6, 1] s"
    );
}

/// A file on a preset keeps the preset's description only where it changes
/// nothing but the name: otherwise the description says which tables the file
/// sets (the figure-8's "no disturbance" stood over a file's Dryden turbulence).
#[test]
fn a_file_that_changes_a_preset_says_so_in_its_description() {
    let s = Scenario::from_toml(
        "preset = \"figure8\"\n[disturbance]\nkind = \"dryden\"\nw20 = 7.72\n[sim]\nduration = 2.0\nmetrics_start = 1.0\n",
    )
    .unwrap();
    let base = rotorsim_model::scenario::preset("figure8").unwrap();
    assert_eq!(
        s.description,
        format!(
            "{} (preset figure8; the file sets [disturbance], [sim])",
            base.description
        )
    );
    assert_eq!(s.name, "figure8+file");
    let own = Scenario::from_toml("preset = \"figure8\"\ndescription = \"mine\"\n[sim]\nduration = 2.0\nmetrics_start = 1.0\n").unwrap();
    assert_eq!(own.description, "mine");
    let renamed = Scenario::from_toml("preset = \"figure8\"\nname = \"f8\"\n").unwrap();
    assert_eq!(renamed.description, base.description);
}
