//! The `rotorsim` binary end to end: simulate writes CSV, metrics JSON and an
//! HTML report; the same config gives a bit-identical CSV; bad input is named.

mod common;

use std::path::Path;

use common::rotorsim;

fn simulate(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut c = rotorsim();
    c.arg("simulate").arg("--out").arg(out).args(extra);
    c.output().expect("rotorsim runs")
}

/// `simulate --config <toml> --json` into `dir`, which must exit with 2 (a crashed or
/// diverged run); the JSON summary it still prints.
fn simulate_expecting_2(dir: &Path, toml: &str) -> serde_json::Value {
    let cfg = dir.join("case.toml");
    std::fs::write(&cfg, toml).unwrap();
    let out = simulate(dir, &["--config", cfg.to_str().unwrap(), "--json"]);
    common::assert_exit(&out, 2);
    serde_json::from_slice(&out.stdout).expect("--json still prints")
}

#[test]
fn default_simulate_writes_csv_metrics_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(dir.path(), &["--json"]);
    common::assert_ok(&out);
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("--json prints JSON");
    assert_eq!(summary["scenario"], "seed000");
    assert_eq!(summary["controller"], "dual-nn-smc");
    assert_eq!(summary["status"], "ok");
    assert!(summary["sim_seconds_per_wall_second"].as_f64().unwrap() > 1.0);
    let rmse = summary["metrics"]["position_rmse"].as_f64().unwrap();
    assert!(rmse > 0.0 && rmse < 0.035, "{rmse}");

    let csv = std::fs::read_to_string(dir.path().join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t",
        "x",
        "z_ref",
        "U1",
        "omega4",
        "sliding_surface_z",
        "corrective_gain_x",
        "norm_W_rot",
    ] {
        assert!(header.split(',').any(|c| c == col), "missing {col}");
    }
    assert_eq!(
        csv.lines().count(),
        40_001,
        "header + one row per 1 ms step"
    );

    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(metrics["metrics"]["axes"].as_array().unwrap().len(), 6);

    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(
        html.matches("<svg").count() >= 12,
        "expected the report's plots"
    );
    // the controller's signals, one chart per family and unit (from its variable table)
    for title in [
        "Sliding surface s = e_dot + lambda e (sliding_surface_*) [m/s]",
        "Sliding surface s = e_dot + lambda e (sliding_surface_*) [rad/s]",
        "Corrective term k_hat T(Gamma^T chi_e) (u_cor_*) [N]",
        "Corrective term k_hat T(Gamma^T chi_e) (u_cor_*) [N m]",
        "Adapted slope lambda1 (weight of e_dot) (slope_lambda1_*) [1]",
        "Frobenius norm of the output weights W (norm_W_*) [1]",
        "Tracking errors, position",
        "Horizontal path (top view, equal scale)",
        "Rotor speeds",
    ] {
        assert!(html.contains(title), "report lacks {title}");
    }
}

#[test]
fn same_config_gives_a_bit_identical_csv() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for d in [&a, &b] {
        let out = simulate(d.path(), &["--scenario", "circle", "--duration", "8"]);
        assert!(out.status.success());
    }
    let ca = std::fs::read(a.path().join("trace.csv")).unwrap();
    let cb = std::fs::read(b.path().join("trace.csv")).unwrap();
    assert!(ca == cb, "CSV differs between identical runs");
}

#[test]
fn config_file_and_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("s.toml");
    std::fs::write(
        &cfg,
        "preset = \"hover\"\n[plant]\nmass = 0.55\n[sim]\nduration = 6.0\n",
    )
    .unwrap();
    let out = simulate(
        dir.path(),
        &[
            "--config",
            cfg.to_str().unwrap(),
            "--controller",
            "pd",
            "--json",
        ],
    );
    common::assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["controller"], "pd");
    assert_eq!(v["steps"], 6000);
}

#[test]
fn bad_input_is_named_and_exits_nonzero() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[plant]\nmass = -1.0\n").unwrap();
    let out = simulate(dir.path(), &["--config", cfg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("plant.mass"), "{err}");
    let out = simulate(dir.path(), &["--controller", "nope"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("controller.name"));
    let out = simulate(dir.path(), &["--scenario", "nope"]);
    assert_eq!(out.status.code(), Some(1), "unknown scenario is bad input");
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown scenario"));
    let out = simulate(dir.path(), &["--scenario", "hovr"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("(did you mean `hover`?)"), "{err}");
    let out = simulate(dir.path(), &["--controller", "dual-nn"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("(did you mean `dual-nn-smc`?)"), "{err}");
}

/// Exit codes: 0 ok (and --help, --version), 1 bad input of any kind (clap usage
/// errors included, whose own default is 2), 2 a crashed or diverged run.
#[test]
fn usage_errors_exit_1_like_every_other_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("x.toml");
    std::fs::write(&cfg, "preset = \"hover\"\n").unwrap();
    let cfg = cfg.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["simulate", "--duration", "-5"], "sim.duration"),
        (&["simulate", "--duration=-5"], "sim.duration"),
        (&["simulate", "--duration", "abc"], "--duration"),
        (
            &["simulate", "--scenario", "hover", "--config", cfg],
            "cannot be used with",
        ),
        (&["simulate", "--no-such-flag"], "--no-such-flag"),
        (&["no-such-command"], "no-such-command"),
        (&["compare", "--controllers"], "--controllers"),
        (&["identify", "--snr-db", "x"], "--snr-db"),
        // worker threads: 0 is not a count, and a count in the billions was
        // created thread by thread until the system refused
        (&["compare", "--jobs", "0"], "--jobs"),
        (&["compare", "--jobs", "99999999999"], "--jobs"),
        (
            &["sweep", "--campaign", "robustness", "--threads", "0"],
            "--threads",
        ),
        (
            &[
                "sweep",
                "--campaign",
                "robustness",
                "--threads",
                "99999999999",
            ],
            "--threads",
        ),
    ];
    for (args, named) in cases {
        let out = rotorsim()
            .args(*args)
            .arg("--out")
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(named), "{args:?} should name {named}: {err}");
    }
    for flag in ["--help", "--version"] {
        let out = rotorsim().arg(flag).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{flag}");
        assert!(!out.stdout.is_empty(), "{flag} prints to stdout");
    }
    // --version names the math library path the published results hold on
    let out = rotorsim().arg("--version").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.lines()
            .any(|l| l.starts_with("platform: ") && l.contains(std::env::consts::ARCH)),
        "{text}"
    );
    let out = rotorsim().args(["simulate", "--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
}

/// The servers' numeric options past their ends: each is refused at once, with
/// exit code 1 and the option named, before anything is bound. (A `--speed` of
/// 1e-300 and a `--lost-after` of 1e300 used to panic when turned into a
/// `Duration`, an `--integration-dt` of 1e-300 never finished a tick, a NaN
/// `--duration` ran for ever, and a home 1e300 m up gave a NaN barometer.)
#[test]
fn server_options_past_their_ends_are_refused_by_name() {
    let links = ["--api", "127.0.0.1:9", "--gcs", "127.0.0.1:9"];
    let mut cases: Vec<(Vec<&str>, &str)> = Vec::new();
    for v in ["0", "-1", "nan", "inf", "1e-300", "1e300"] {
        cases.push((vec!["bridge", "--speed", v], "--speed"));
        cases.push((vec!["bridge", "--rate", v], "--rate"));
        cases.push((vec!["bridge", "--integration-dt", v], "--integration-dt"));
        for sim in ["px4-sim", "ardupilot-sim"] {
            cases.push((vec![sim, "--lost-after", v], "--lost-after"));
        }
    }
    for v in ["0", "-1", "nan", "inf", "-1e300"] {
        cases.push((vec!["bridge", "--duration", v], "--duration"));
        for sim in ["px4-sim", "ardupilot-sim"] {
            cases.push((vec![sim, "--duration", v], "--duration"));
        }
    }
    for home in ["0,0,1e300", "0,181,0", "90,0,0", "nan,0,0", "1,2"] {
        cases.push((vec!["bridge", "--home", home], "--home"));
    }
    for allow in ["999:1", "1", "a:b"] {
        cases.push((vec!["bridge", "--allow", allow], "--allow"));
    }
    for (args, named) in cases {
        let mut c = rotorsim();
        c.args(&args[..1]).arg(format!("{}={}", args[1], args[2]));
        if args[0] == "bridge" {
            c.args(links);
        } else {
            c.args(["--port", "0"]);
        }
        let mut child = c
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        common::wait_at_most(
            &mut child,
            std::time::Duration::from_secs(10),
            &format!("{args:?} runs on instead of being refused"),
        );
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(named) && !err.contains("panicked"),
            "{args:?} should name {named}: {err}"
        );
        assert!(err.len() < 160, "{args:?}: {err}");
    }
}

#[test]
fn the_terminal_table_gives_units() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(dir.path(), &["--scenario", "hover", "--duration", "6"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let row = |name: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} row:\n{text}"))
            .to_string()
    };
    assert!(row("axis").contains("unit") && row("axis").contains("settle [s]"));
    assert_eq!(row("x").split_whitespace().nth(1), Some("m"), "{text}");
    assert_eq!(row("psi").split_whitespace().nth(1), Some("rad"), "{text}");
    assert!(row("U1").contains(" N ") && row("U1").contains("N² s") && row("U1").contains("N/s"));
    assert!(
        row("U3").contains("(N m)² s") && row("U3").contains("N m/s"),
        "{text}"
    );
    // the report's table gives them too
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(html.contains("U2 [N m]") && html.contains("(N m)² s"));
}

/// An attitude task (seed 001 §5.1) is judged on its attitude: x and y are not
/// controlled, so the vehicle drifts (38 m in x over the preset's 20 s) and the
/// position RMSE says nothing about the controller. The table and the report
/// lead with the attitude RMSE and the altitude held, and say why the position
/// error is large; a position task keeps its position headline.
#[test]
fn an_attitude_task_leads_with_its_attitude_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(dir.path(), &["--scenario", "seed001-attitude-tracking"]);
    common::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let head = text
        .lines()
        .find(|l| l.starts_with("window ["))
        .unwrap_or_else(|| panic!("no window line:\n{text}"));
    assert!(
        head.starts_with("window [2.0, 20.0] s: attitude RMSE (phi, theta, psi) 0.0020 rad, altitude RMSE 0.1804 m; x and y are not controlled"),
        "{head}"
    );
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(
        html.contains("attitude RMSE (phi, theta, psi) <b>0.0020 rad</b>"),
        "{html}"
    );
    // metrics.json is unchanged: every axis, and the position RMSE under its name
    let m = common::read_json(&dir.path().join("metrics.json"));
    assert!(m["metrics"]["position_rmse"].as_f64().unwrap() > 10.0);
    let out = simulate(dir.path(), &["--scenario", "hover", "--duration", "6"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("s: position RMSE 0.0089 m, max 0.0168 m, saturation"),
        "{text}"
    );
}

/// Run health: a warning is printed, written to metrics.json and shown in the report,
/// for a high saturation share, an attitude at the tilt limit, an adapted estimate
/// held at its bound or gone NaN, a plant the rotors cannot lift (from the
/// start or after a parameter change) and rotor commands that ring; a healthy run
/// has none.
#[test]
fn run_health_warnings_are_printed_and_recorded() {
    let cases = [
        // rotors limited to 215 rad/s (hover 200): the mixer saturates most of the time
        (
            "preset = \"seed000\"\n[plant]\nomega_max = 215.0\n[sim]\nduration = 20.0\n",
            "saturation",
            None,
        ),
        // a 0.05 rad tilt limit on the circle: the attitude lives at the limit
        (
            "preset = \"circle\"\n[controller]\ntilt_max = 0.05\n[sim]\nduration = 12.0\n",
            "tilt",
            None,
        ),
        // ELM output weights projected onto ±1e-6: their norm sits at its bound
        (
            "preset = \"circle\"\n[controller]\nname = \"elm-smc\"\n[controller.elm-smc]\nbeta_max = 1e-6\n[sim]\nduration = 12.0\n",
            "adapted_at_bound",
            Some("elm_beta_norm_phi"),
        ),
        // the fuzzy weights' rate at the top of its range: the discrete update
        // explodes and the weights go NaN while the clamped commands stay finite
        (
            "preset = \"hover\"\n[controller]\nname = \"fuzzy-dsc\"\n[controller.fuzzy-dsc]\nr_pos = 1e6\n[sim]\nduration = 5.0\nmetrics_start = 0.0\n",
            "adapted_non_finite",
            Some("fuzzy_weights_norm_z"),
        ),
        // a plant its rotors cannot lift (hover trim 2000 rad/s, omega_max 400)
        (
            "preset = \"hover\"\n[plant]\nmass = 100.0\n[sim]\nduration = 8.0\n",
            "cannot_hover",
            None,
        ),
        // one it can, until a payload of four times its mass is hooked on at 2 s
        (
            "preset = \"hover\"\n[sim]\nduration = 8.0\n[[events.param_change]]\nt = 2.0\nmass = 5.0\n",
            "cannot_hover",
            None,
        ),
        // a 72 ms motor lag under a 47 % heavier roll and pitch inertia: the run
        // tracks within 3 cm and ends "ok", but the dual-NN SMC's attitude loop
        // rings through the lag and the rotor commands swing by most of their range
        (
            "preset = \"seed000\"\n[plant]\nmotor_tau = 0.072\nixx = 0.0056\niyy = 0.0056\n[sim]\nduration = 20.0\n",
            "rotor_ringing",
            None,
        ),
        ("preset = \"hover\"\n[sim]\nduration = 8.0\n", "", None),
    ];
    for (toml, kind, signal) in cases {
        let dir = tempfile::tempdir().unwrap();
        let cfg = dir.path().join("case.toml");
        std::fs::write(&cfg, toml).unwrap();
        let out = simulate(dir.path(), &["--config", cfg.to_str().unwrap()]);
        common::assert_ok(&out);
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("metrics.json")).unwrap(),
        )
        .unwrap();
        let warnings = m["warnings"].as_array().expect("metrics.json has warnings");
        let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
        if kind.is_empty() {
            assert!(warnings.is_empty(), "{toml}: {warnings:?}");
            assert!(!text.contains("warning:") && !html.contains("Run health"));
            continue;
        }
        let w = warnings
            .iter()
            .find(|w| w["kind"] == kind && signal.is_none_or(|s| w["signal"] == s))
            .unwrap_or_else(|| panic!("{toml}: no {kind} warning in {warnings:?}"));
        let msg = w["message"].as_str().unwrap();
        assert!(text.contains(&format!("warning: {msg}")), "{text}");
        assert!(html.contains("Run health"), "{kind}: report");
        let first_words: String = msg.chars().take(30).collect();
        assert!(
            html.contains(&first_words),
            "{kind}: report lacks {first_words}"
        );
    }
}

/// --log-every thins the trace (the default keeps every step); --format parquet
/// writes the same values as float64 columns with their units.
#[test]
fn log_every_and_parquet_trace() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sub: &str, extra: &[&str]| {
        let out = dir.path().join(sub);
        let o = simulate(
            &out,
            &[&["--scenario", "hover", "--duration", "6"], extra].concat(),
        );
        common::assert_ok(&o);
        out
    };
    let rows = |p: &std::path::Path| std::fs::read_to_string(p).unwrap().lines().count() - 1;
    let all = run("all", &[]);
    let thin = run("thin", &["--log-every", "10"]);
    assert_eq!(rows(&all.join("trace.csv")), 6000);
    assert_eq!(rows(&thin.join("trace.csv")), 600);
    let toml = std::fs::read_to_string(thin.join("scenario.toml")).unwrap();
    assert!(toml.contains("log_every = 10"), "scenario.toml records it");
    let o = simulate(&dir.path().join("bad"), &["--log-every", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sim.log_every"));

    let pq = run("pq", &["--format", "parquet"]);
    assert!(!pq.join("trace.csv").exists());
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let file = std::fs::File::open(pq.join("trace.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata().file_metadata();
    let csv = std::fs::read_to_string(all.join("trace.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let names: Vec<&str> = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    assert_eq!(names, header);
    let units: serde_json::Value = meta
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == "units"))
        .and_then(|k| k.value.as_deref())
        .map(|v| serde_json::from_str(v).unwrap())
        .expect("units metadata");
    assert_eq!(units["z_dot"], "m/s");
    assert_eq!(units["U2"], "N.m");
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for row in reader.get_row_iter(None).unwrap() {
        let row = row.unwrap();
        for (j, (_, field)) in row.get_column_iter().enumerate() {
            match field {
                parquet::record::Field::Double(v) => values[j].push(*v),
                f => panic!("column {j}: {f:?} is not a double"),
            }
        }
    }
    assert_eq!(values[0].len(), 6000);
    for (k, line) in csv.lines().skip(1).enumerate() {
        for (j, v) in line.split(',').enumerate() {
            assert_eq!(
                v.parse::<f64>().unwrap().to_bits(),
                values[j][k].to_bits(),
                "row {k} {}",
                names[j]
            );
        }
    }
}

#[test]
fn a_diverged_run_exits_2() {
    // Constant angular disturbances of 1e300 rad/s²: the rates overflow within a
    // few steps and the state becomes non-finite.
    let dir = tempfile::tempdir().unwrap();
    let v = simulate_expecting_2(
        dir.path(),
        "preset = \"hover\"\n[disturbance]\nkind = \"constant\"\nvalue = [0.0, 0.0, 0.0, 1e300, 1e300, 1e300]\n[sim]\nduration = 1.0\nmetrics_start = 0.0\ninitial_position = [0.0, 0.0, 1.0]\n",
    );
    assert!(v["status"].as_str().unwrap().contains("diverged"), "{v}");
    assert!(dir.path().join("metrics.json").is_file());
}

#[test]
fn a_crash_exits_2_and_still_writes_every_file() {
    // Hover preset, but thrown at the ground at 20 m/s from 1 m: the vehicle hits
    // it above crash_speed long before the controller can brake.
    let dir = tempfile::tempdir().unwrap();
    let v = simulate_expecting_2(
        dir.path(),
        "preset = \"hover\"\n[sim]\nduration = 3.0\nmetrics_start = 0.0\ninitial_position = [0.0, 0.0, 1.0]\ninitial_velocity = [0.0, 0.0, -20.0]\n",
    );
    let status = v["status"].as_str().unwrap();
    assert!(status.contains("crash"), "{status}");
    for f in ["trace.csv", "metrics.json", "report.html", "scenario.toml"] {
        let p = dir.path().join(f);
        assert!(
            p.is_file() && std::fs::metadata(&p).unwrap().len() > 0,
            "{f} not written"
        );
    }
    // the trace stops at the crash, well before the 3 s
    let csv = std::fs::read_to_string(dir.path().join("trace.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 0 && rows < 3000, "{rows} rows");
}

#[test]
fn scenario_toml_is_written_and_reruns_the_same_run() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let out = simulate(
        a.path(),
        &[
            "--scenario",
            "circle",
            "--controller",
            "pd",
            "--duration",
            "4",
        ],
    );
    assert!(out.status.success());
    let toml = a.path().join("scenario.toml");
    assert!(toml.is_file(), "scenario.toml not written");
    let out = simulate(b.path(), &["--config", toml.to_str().unwrap()]);
    common::assert_ok(&out);
    for f in ["trace.csv", "scenario.toml"] {
        let x = std::fs::read(a.path().join(f)).unwrap();
        let y = std::fs::read(b.path().join(f)).unwrap();
        assert!(x == y, "{f} differs when re-run from scenario.toml");
    }
}

/// A directory holds one run: a rerun in the other trace format removes the
/// earlier trace (and says so), and a run that cannot start leaves the earlier
/// run's files as they were (its scenario.toml still matches its metrics).
#[test]
fn an_output_directory_holds_one_run() {
    let d = tempfile::tempdir().unwrap();
    let short = ["--scenario", "hover", "--duration", "0.5"];
    common::assert_ok(&simulate(d.path(), &short));
    assert!(d.path().join("trace.csv").is_file());

    let out = simulate(d.path(), &[&short[..], &["--format", "parquet"]].concat());
    common::assert_ok(&out);
    assert!(d.path().join("trace.parquet").is_file());
    assert!(
        !d.path().join("trace.csv").exists(),
        "the CSV trace of the earlier run is left"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("removed") && err.contains("trace.csv"),
        "{err}"
    );

    let before: Vec<Vec<u8>> = [
        "scenario.toml",
        "metrics.json",
        "report.html",
        "trace.parquet",
    ]
    .iter()
    .map(|f| std::fs::read(d.path().join(f)).unwrap())
    .collect();
    let bogus = d.path().join("bogus.fmu");
    std::fs::write(&bogus, "not a zip").unwrap();
    let out = simulate(
        d.path(),
        &[
            "--scenario",
            "seed000",
            "--plant-fmu",
            bogus.to_str().unwrap(),
            "--map",
            d.path().join("missing.toml").to_str().unwrap(),
        ],
    );
    common::assert_exit(&out, 1);
    for (f, b) in [
        "scenario.toml",
        "metrics.json",
        "report.html",
        "trace.parquet",
    ]
    .iter()
    .zip(&before)
    {
        assert!(
            &std::fs::read(d.path().join(f)).unwrap() == b,
            "{f} changed by a run that did not start"
        );
    }
    assert!(!d.path().join("trace.csv").exists());
}

#[test]
fn lists_presets_and_controllers() {
    let out = rotorsim().arg("scenarios").output().unwrap();
    let s = String::from_utf8_lossy(&out.stdout);
    for p in ["seed000", "hover", "circle", "figure8"] {
        assert!(s.contains(p));
    }
    let out = rotorsim().arg("controllers").output().unwrap();
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("dual-nn-smc") && s.contains("pd"));
}

/// `linearize` prints the hover A and B of the exact Jacobians: the
/// hand-derived entries of docs/model.md to rounding (the LQR's model), and for
/// a lagging actuator the model with its states as well.
#[test]
fn linearize_prints_the_hover_jacobians() {
    let out = rotorsim()
        .args(["linearize", "--scenario", "hover", "--json"])
        .output()
        .expect("rotorsim runs");
    common::assert_ok(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let at = |m: &str, i: usize, k: usize| j[m][i][k].as_f64().unwrap();
    let p = rotorsim_model::quadrotor::QuadParams::default();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(close(at("A", 6, 4), p.g) && close(at("A", 7, 3), -p.g));
    assert!(close(at("A", 0, 6), 1.0) && close(at("A", 9, 9), -p.kfrx / p.ixx));
    assert!(close(at("B", 8, 0), 1.0 / p.mass) && close(at("B", 11, 3), 1.0 / p.izz));
    assert_eq!(j["A"].as_array().unwrap().len(), 12);
    assert_eq!(j["B"][0].as_array().unwrap().len(), 4);
    let bad = rotorsim()
        .args(["linearize", "--scenario", "nope"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("nope"));
    assert_eq!(j["trim"]["feasible"], true);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // `linearize --json --config FILE` of a file with this text: (JSON, stderr)
    let d = tempfile::tempdir().unwrap();
    let linearize_file = |name: &str, text: &str| {
        let cfg = d.path().join(name);
        std::fs::write(&cfg, text).unwrap();
        let out = rotorsim()
            .args(["linearize", "--json", "--config", cfg.to_str().unwrap()])
            .output()
            .unwrap();
        common::assert_ok(&out);
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (j, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    // a plant whose rotors cannot lift it: the trim is printed, and said to be unreachable
    let (j, err) = linearize_file("heavy.toml", "preset = \"hover\"\n[plant]\nmass = 100.0\n");
    assert_eq!(j["trim"]["feasible"], false);
    assert!(err.contains("above omega_max = 400 rad/s"), "{err}");
    assert!(
        j.get("with_actuator").is_none(),
        "the ideal actuator has no lag model"
    );

    // a 72 ms motor lag: the rigid-body pair as before, and the 16-state model
    // with the four lagged rotor speeds (pole −1/τ), driven by the commanded wrench
    let (j, _) = linearize_file(
        "lag.toml",
        "preset = \"hover\"\n[plant]\nmotor_tau = 0.072\n",
    );
    assert_eq!(j["A"].as_array().unwrap().len(), 12);
    let lagged = &j["with_actuator"];
    assert_eq!(lagged["actuator"], "motor lag, tau = 0.072 s");
    assert_eq!(lagged["states"][12], "omega1_act");
    let a = |i: usize, k: usize| lagged["A"][i][k].as_f64().unwrap();
    assert!(close(a(12, 12), -1.0 / 0.072) && a(12, 13) == 0.0);
    assert_eq!(
        lagged["B"][8][0].as_f64(),
        Some(0.0),
        "thrust acts through the rotors"
    );
    let text = rotorsim()
        .args([
            "linearize",
            "--config",
            d.path().join("lag.toml").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("with the actuator (motor lag, tau = 0.072 s)"),
        "{text}"
    );
}

/// An output that cannot be written is named in the error (it said only "Is a
/// directory (os error 21)", without saying which file).
#[test]
fn an_output_that_cannot_be_written_is_named() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("metrics.json")).unwrap();
    let out = simulate(d.path(), &["--scenario", "hover", "--duration", "0.5"]);
    common::assert_exit(&out, 1);
    let err = common::stderr(&out);
    assert!(
        err.contains("writing ") && err.contains("metrics.json"),
        "{err}"
    );
    // the trace before it is written whole
    assert!(d.path().join("trace.csv").is_file());
}

/// A reader that goes away (`rotorsim controllers | head -1`) ends the command
/// quietly, as other Unix tools do: it panicked on the write, exit 101.
#[test]
fn a_closed_pipe_ends_a_listing_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    for args in [&["controllers"][..], &["scenarios", "--show", "seed000"]] {
        let mut child = rotorsim()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before anything is written
        let out = child.wait_with_output().unwrap();
        let err = common::stderr(&out);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            out.status.success() || out.status.signal() == Some(libc::SIGPIPE),
            "{args:?}: {:?} {err}",
            out.status
        );
    }
}

/// A flight that runs to its end but that compare and sweep count as diverged
/// (here it starts 1 km from its hover point) says so: its status is "ok" as
/// before, and a warning of kind "diverged" gives the error and the rule.
#[test]
fn a_completed_run_that_compare_counts_as_diverged_is_warned_about() {
    let d = tempfile::tempdir().unwrap();
    let j = {
        let cfg = d.path().join("far.toml");
        std::fs::write(
            &cfg,
            "preset = \"hover\"\n[sim]\nduration = 6.0\nmetrics_start = 0.0\ninitial_position = [1000.0, 0.0, 1.0]\n",
        )
        .unwrap();
        let out = simulate(d.path(), &["--config", cfg.to_str().unwrap(), "--json"]);
        common::assert_ok(&out);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    assert_eq!(j["status"], "ok");
    let kinds: Vec<&str> = j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"diverged"), "{kinds:?}");
    assert!(
        j["warnings"]
            .to_string()
            .contains("compare and sweep count this run as diverged"),
        "{}",
        j["warnings"]
    );
    // nor a rise from 1e-31 to 1e-20 N m of an adapted gain taken for a drift
    assert!(!kinds.contains(&"adapted_growth"), "{kinds:?}");
    // a hover that holds has no such warning
    let out = simulate(
        d.path(),
        &["--scenario", "hover", "--duration", "6", "--json"],
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        !j["warnings"].to_string().contains("diverged"),
        "{}",
        j["warnings"]
    );
}

/// A yaw reference outside (−π, π] is flown the short way round (4 rad as
/// −2.28 rad) by every controller, and the metrics take the yaw error the same
/// way: the hover holds, with no yaw error and no "diverged" (the error was
/// 2π, and the warning named the position error, 1e-7 m). A yaw that does
/// cross its bound is named in the warning.
#[test]
fn a_yaw_reference_past_pi_is_tracked_the_short_way_round() {
    let d = tempfile::tempdir().unwrap();
    let run = |name: &str, toml: &str| {
        let cfg = d.path().join(format!("{name}.toml"));
        std::fs::write(&cfg, toml).unwrap();
        let out = simulate(
            &d.path().join(name),
            &["--config", cfg.to_str().unwrap(), "--json"],
        );
        common::assert_ok(&out);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    for controller in ["dual-nn-smc", "pd", "lqr"] {
        let j = run(
            controller,
            &format!(
                "preset = \"hover\"\n[sim]\nduration = 10.0\n[controller]\nname = \"{controller}\"\n\
                 [reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 1.0]\nyaw = 4.0\n"
            ),
        );
        let psi = j["metrics"]["axes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["axis"] == "psi")
            .unwrap()
            .clone();
        assert!(
            psi["max_abs"].as_f64().unwrap() < 0.05,
            "{controller}: {psi}"
        );
        assert!(
            !j["warnings"].to_string().contains("diverged"),
            "{controller}: {}",
            j["warnings"]
        );
    }
    // with the metrics from t = 0, the first 3 rad of a turn pass the 1 rad
    // bound, and the warning says it was the yaw
    let j = run(
        "turn",
        "preset = \"hover\"\n[sim]\nduration = 4.0\nmetrics_start = 0.0\n[controller]\nname = \"pd\"\n\
         [reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 1.0]\nyaw = 3.0\n",
    );
    let warnings = j["warnings"].to_string();
    assert!(warnings.contains("the psi error reached"), "{warnings}");
    assert!(!warnings.contains("position error"), "{warnings}");
}

/// Standard output that takes nothing (`> /dev/full`): one error line and exit
/// 1, as any other error (println! panicked with a backtrace, exit 101).
#[test]
fn a_full_standard_output_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = rotorsim().arg("controllers").stdout(full).output().unwrap();
    common::assert_exit(&out, 1);
    let err = common::stderr(&out);
    assert!(err.starts_with("error: failed printing to stdout"), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

/// A metrics window that no logged row falls in (the last 0.5 ms of a run
/// logged once a second) says where its metrics come from: the last row, which
/// is before the window.
#[test]
fn metrics_from_outside_their_window_are_warned_about() {
    let d = tempfile::tempdir().unwrap();
    let cfg = d.path().join("coarse.toml");
    std::fs::write(
        &cfg,
        "preset = \"hover\"\n[sim]\nduration = 3.0\nmetrics_start = 2.9995\nlog_every = 1000\n",
    )
    .unwrap();
    let out = simulate(d.path(), &["--config", cfg.to_str().unwrap(), "--json"]);
    common::assert_ok(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let w = j["warnings"].to_string();
    assert!(
        w.contains("metrics_window")
            && w.contains("the metrics are those of the last row, at t = 2 s"),
        "{w}"
    );
    // a window with rows in it has no such warning
    let out = simulate(
        d.path(),
        &["--scenario", "hover", "--duration", "6", "--json"],
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(!j["warnings"].to_string().contains("metrics_window"));
    // one logged row (a log_every above the run's steps): no metrics, and a
    // warning that says so (it had `"metrics": null` and no warning)
    let out = simulate(
        d.path(),
        &[
            "--scenario",
            "hover",
            "--duration",
            "10",
            "--log-every",
            "100000",
            "--json",
        ],
    );
    common::assert_ok(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["metrics"].is_null());
    let w = j["warnings"].to_string();
    assert!(
        w.contains("metrics_window") && w.contains("fewer than the two rows the metrics need"),
        "{w}"
    );
}

/// An instance whose port is past 65535 is refused by name (the port wrapped:
/// px4-sim --instance 65535 listened on 4559).
#[test]
fn an_instance_past_the_last_port_is_refused_by_name() {
    for (sim, n) in [("px4-sim", "60976"), ("ardupilot-sim", "6554")] {
        let out = rotorsim().args([sim, "--instance", n]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{sim}: {err}");
        assert!(
            err.contains("--instance") && err.contains("65535"),
            "{sim}: {err}"
        );
    }
}

/// A fleet's or an instance's links are PX4's ports: an --api or --gcs given
/// with them is refused, not dropped without a word.
#[test]
fn explicit_links_with_an_instance_or_a_fleet_are_refused() {
    for args in [
        ["--count", "3", "--api", "127.0.0.1:47100"],
        ["--instance", "1", "--gcs", "127.0.0.1:47101"],
    ] {
        let out = rotorsim().arg("bridge").args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("cannot be used with") && err.contains(args[2]),
            "{err}"
        );
    }
}
