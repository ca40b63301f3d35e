//! `rotorsim identify` end to end: the TRMS mode with `--json`, the
//! report files, and the `--csv FILE --input COL --output COL` mode on rotorsim's own
//! quadrotor logs, with its errors.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

mod common;

use common::stderr;

fn rotorsim(args: &[&str]) -> Output {
    common::rotorsim()
        .args(args)
        .output()
        .expect("rotorsim runs")
}

/// `rotorsim identify --csv CSV --input INPUT --output OUTPUT --out OUT`, then `extra`.
fn identify_csv(csv: &Path, (input, output): (&str, &str), out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "identify",
        "--csv",
        csv.to_str().unwrap(),
        "--input",
        input,
        "--output",
        output,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    rotorsim(&args)
}

/// [`identify_csv`] of the columns u and y.
fn identify_u_y(csv: &Path, out: &Path, extra: &[&str]) -> Output {
    identify_csv(csv, ("u", "y"), out, extra)
}

/// `rotorsim simulate --scenario NAME --duration 10 --out DIR` (or `--config FILE`
/// when NAME ends in `.toml`), returns DIR/trace.csv.
fn simulate_log(dir: &Path, scenario: &str) -> std::path::PathBuf {
    let out = dir.join(
        Path::new(scenario)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default(),
    );
    let flag = if scenario.ends_with(".toml") {
        "--config"
    } else {
        "--scenario"
    };
    let o = rotorsim(&[
        "simulate",
        flag,
        scenario,
        "--duration",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "simulate {scenario}: {}", stderr(&o));
    let csv = out.join("trace.csv");
    assert!(csv.is_file(), "no trace.csv for {scenario}");
    csv
}

fn method<'a>(path: &'a Value, name: &str) -> &'a Value {
    path["methods"]
        .as_array()
        .expect("methods array")
        .iter()
        .find(|m| m["method"] == name)
        .unwrap_or_else(|| panic!("method {name} missing in {path}"))
}

/// The HTML report exists, is one self-contained page and carries the seed's figures
/// as inline SVG (`with_truth`: the "actual vs corrupted" figure, when the noise-free
/// output is known).
fn check_report(dir: &Path, min_svg: usize, with_truth: bool) {
    let html = std::fs::read_to_string(dir.join("identify.html")).expect("identify.html");
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));
    let n_svg = html.matches("<svg").count();
    assert!(
        n_svg >= min_svg,
        "{n_svg} SVG figures, expected ≥ {min_svg}"
    );
    assert_eq!(n_svg, html.matches("</svg>").count(), "unbalanced <svg>");
    let mut figs = vec![
        "System output vs NN output",
        "simulated model output (validation record)",
        "Training performance",
        "Step response",
        "Frequency response: magnitude",
        "Frequency response: phase",
        "Poles (x)",
        "Autocorrelation of ARX residuals",
    ];
    if with_truth {
        figs.push("Actual vs corrupted signal");
    }
    for fig in figs {
        assert!(html.contains(fig), "report lacks the figure '{fig}'");
    }
    assert!(
        !html.contains("src=\"http"),
        "the report must be self-contained"
    );
}

#[test]
fn trms_mode_json_summary_and_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("id");
    let t0 = std::time::Instant::now();
    let o = rotorsim(&[
        "identify",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "--records",
    ]);
    let secs = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "identify: {}", stderr(&o));
    // The acceptance asks for < 30 s in release; leave room for debug builds here.
    assert!(secs < 120.0, "identify took {secs:.1} s");
    let stdout: Value = serde_json::from_slice(&o.stdout).expect("stdout is the JSON summary");
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("identify.json")).unwrap()).unwrap();
    assert_eq!(stdout, file, "stdout and identify.json differ");

    assert_eq!(file["source"], "trms");
    assert_eq!(file["n_est"], 500);
    assert_eq!(file["n_val"], 500);
    assert_eq!(file["ts"], 0.1);
    assert_eq!(file["snr_db"], 25.0);
    assert_eq!(file["seed"], 3);
    let paths = file["paths"].as_array().expect("paths");
    let names: Vec<&str> = paths.iter().map(|p| p["path"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["main_pitch", "main_yaw", "cross_pitch", "cross_yaw"],
        "the four paths of seed 003"
    );
    for (p, (i, y)) in
        paths
            .iter()
            .zip([("u1", "psi"), ("u2", "phi"), ("u1", "phi"), ("u2", "psi")])
    {
        assert_eq!(p["input"], i);
        assert_eq!(p["output"], y);
        for m in ["arx", "narx_linear_seed", "narx_tanh"] {
            let fit = method(p, m)["fit_val_pct"]
                .as_f64()
                .unwrap_or_else(|| panic!("{}: {m} fit is not a number", p["path"]));
            assert!(
                fit.is_finite() && fit <= 100.0,
                "{}: {m} fit {fit}",
                p["path"]
            );
        }
        let arx = method(p, "arx")["fit_val_pct"].as_f64().unwrap();
        let nn = method(p, "narx_tanh")["fit_val_pct"].as_f64().unwrap();
        let beats = p["narx_beats_arx"].as_bool().expect("narx_beats_arx");
        assert_eq!(beats, nn > arx, "{}", p["path"]);
        let verdict = p["verdict"].as_str().expect("verdict");
        assert!(verdict.starts_with(p["path"].as_str().unwrap()));
        assert_eq!(verdict.contains("does NOT beat"), !beats, "{verdict}");
        let best = p["best_method"].as_str().unwrap();
        assert!(["arx", "narx_linear_seed", "narx_tanh"].contains(&best));
        assert!(!p["arx_discrete_den"].as_array().unwrap().is_empty());
        assert!(!p["arx_continuous_den"].as_array().unwrap().is_empty());
    }
    // Every path and method: the free-run validation fit just below the figure
    // measured for the default configuration (seed 3; the same run as
    // model/tests/ident_trms.rs). narx_linear_seed is the linear network that seeds
    // the tanh NARX; its free run is poor by nature, but still pinned.
    let measured = [
        ("main_pitch", [88.18, 32.51, 87.48]),
        ("main_yaw", [81.39, -19.43, 80.96]),
        ("cross_pitch", [47.32, -209.36, 51.58]),
        ("cross_yaw", [90.45, 46.86, 89.63]),
    ];
    for (p, (name, figs)) in paths.iter().zip(measured) {
        assert_eq!(p["path"], name);
        for (m, fig) in ["arx", "narx_linear_seed", "narx_tanh"].iter().zip(figs) {
            let fit = method(p, m)["fit_val_pct"].as_f64().unwrap();
            assert!(
                fit >= fig - 2.0,
                "{name} {m}: fit {fit:.2} % (measured {fig} %)"
            );
        }
    }
    // 4 paths × 9 figures.
    check_report(&out, 36, true);
    // --records: the noise-free experiment records (read by tests/python/test_fmu_trms.py).
    for name in [
        "A_estimation",
        "A_validation",
        "B_estimation",
        "B_validation",
    ] {
        let text = std::fs::read_to_string(out.join(format!("trms_record_{name}.csv")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,u1,u2,psi,phi"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 500, "{name}");
        assert!(rows
            .iter()
            .all(|r| r.len() == 5 && r.iter().all(|v| v.is_finite())));
        // Experiment A excites u1 around 0.5 V with u2 = 0; B excites u2 with u1 = 0.5 V.
        let (ui, uc, c) = if name.starts_with('A') {
            (1, 2, 0.0)
        } else {
            (2, 1, 0.5)
        };
        assert!(rows.iter().all(|r| r[uc] == c), "{name}: held input");
        assert!(
            rows.iter().any(|r| (r[ui] - rows[0][ui]).abs() > 0.1),
            "{name}: excited input"
        );
    }
}

#[test]
fn csv_mode_on_a_quadrotor_log() {
    let tmp = tempfile::tempdir().unwrap();
    // Roll torque → roll rate of a circle flight, flown with the paper's exact
    // laws (adaptation = 1): their chattering excites U2. The robust default's U2
    // is smooth, and ARX's free run on its log drifts away (measured -530 %).
    let cfg = tmp.path().join("circle-paper-laws.toml");
    std::fs::write(
        &cfg,
        "preset = \"circle\"\nname = \"circle\"\n[controller.dual-nn-smc]\nadaptation = 1.0\n",
    )
    .unwrap();
    let csv = simulate_log(tmp.path(), cfg.to_str().unwrap());
    let out = tmp.path().join("id_csv");
    let o = rotorsim(&[
        "identify",
        "--csv",
        csv.to_str().unwrap(),
        "--input",
        "U2",
        "--output",
        "phi_dot",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "identify --csv: {}", stderr(&o));
    let s: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert!(s["source"].as_str().unwrap().starts_with("csv:"));
    // 10 s logged at 1 kHz, the last 30 % kept for validation; Ts from the t column.
    let (n_est, n_val) = (s["n_est"].as_u64().unwrap(), s["n_val"].as_u64().unwrap());
    assert_eq!(n_est + n_val, 10_000, "{n_est} + {n_val}");
    assert_eq!(n_val, 3000);
    assert!(
        (s["ts"].as_f64().unwrap() - 1e-3).abs() < 1e-9,
        "ts {}",
        s["ts"]
    );
    assert!(s["snr_db"].is_null() && s["seed"].is_null());
    let paths = s["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 1);
    let p = &paths[0];
    assert_eq!(p["path"], "U2->phi_dot");
    assert_eq!(p["input"], "U2");
    assert_eq!(p["output"], "phi_dot");
    // Free-run validation fit just below the measured figures: ARX 32.9 % (its
    // one-step fit is 99.999 %: U2 -> phi_dot is near-exactly linear one step ahead,
    // but the free run drifts), tanh NARX 84.5 %, the linear seed network -0.6 %.
    for (m, fig) in [
        ("arx", 32.9),
        ("narx_linear_seed", -0.6),
        ("narx_tanh", 84.5),
    ] {
        let fit = method(p, m)["fit_val_pct"].as_f64();
        assert!(
            fit.is_some_and(|f| f >= fig - 2.5 && f <= 100.0),
            "{m}: fit {:?} (measured {fig} %)",
            method(p, m)["fit_val_pct"]
        );
    }
    let one_step = method(p, "arx")["fit_val_one_step_pct"].as_f64().unwrap();
    assert!(
        one_step > 99.9,
        "ARX one-step fit {one_step} (measured 99.999 %)"
    );
    assert!(p["verdict"].as_str().unwrap().starts_with("U2->phi_dot"));
    // One path: its 8 figures (no "actual vs corrupted" without a true output).
    check_report(&out, 8, false);
    assert!(out.join("identify.json").is_file());
}

#[test]
fn csv_mode_errors_are_clear() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = simulate_log(tmp.path(), "hover");
    let csv_s = csv.to_str().unwrap();
    let out = tmp.path().join("id_err");
    let out_s = out.to_str().unwrap();
    // Missing column: named, with the available columns listed.
    let o = rotorsim(&[
        "identify", "--csv", csv_s, "--input", "U9", "--output", "phi_dot", "--out", out_s,
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("column 'U9' not found"), "{e}");
    assert!(
        e.contains("U2") && e.contains("phi_dot"),
        "columns not listed: {e}"
    );
    let o = rotorsim(&[
        "identify", "--csv", csv_s, "--input", "U2", "--output", "nope", "--out", out_s,
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("column 'nope' not found"),
        "{}",
        stderr(&o)
    );
    // A hover has no roll command at all: U2 is constant, which is said plainly.
    let o = rotorsim(&[
        "identify", "--csv", csv_s, "--input", "U2", "--output", "phi_dot", "--out", out_s,
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("'U2' is constant"), "{e}");
    // --input without --csv's companion.
    let o = rotorsim(&["identify", "--csv", csv_s, "--input", "U2", "--out", out_s]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--output"), "{}", stderr(&o));
    // --records belongs to the TRMS mode.
    let o = rotorsim(&[
        "identify",
        "--csv",
        csv_s,
        "--input",
        "U1",
        "--output",
        "z_dot",
        "--records",
        "--out",
        out_s,
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--records"), "{}", stderr(&o));
    // every option of one mode given to the other is refused by name (they were
    // silently ignored: --seed 4 with --csv ran the CSV, --ts without it the TRMS)
    for opt in [
        &["--seed", "4"][..],
        &["--snr-db", "10"],
        &["--snr-reference", "0dBW"],
        &["--preset", "manual"],
    ] {
        let mut args = vec![
            "identify", "--csv", csv_s, "--input", "U1", "--output", "z_dot", "--out", out_s,
        ];
        args.extend_from_slice(opt);
        let o = rotorsim(&args);
        assert_eq!(o.status.code(), Some(1), "{opt:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(opt[0]), "{opt:?}: {}", stderr(&o));
    }
    for opt in [
        &["--input", "U1"][..],
        &["--output", "z"],
        &["--ts", "0.01"],
        &["--val-fraction", "0.2"],
        &["--integrating"],
    ] {
        let mut args = vec!["identify", "--out", out_s];
        args.extend_from_slice(opt);
        let o = rotorsim(&args);
        assert_eq!(o.status.code(), Some(1), "{opt:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("--csv"), "{opt:?}: {}", stderr(&o));
    }
    // A file that does not exist.
    let missing = tmp.path().join("missing.csv");
    let o = rotorsim(&[
        "identify",
        "--csv",
        missing.to_str().unwrap(),
        "--input",
        "U2",
        "--output",
        "phi_dot",
        "--out",
        out_s,
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing.csv"), "{}", stderr(&o));
    assert!(!out.join("identify.json").exists(), "no summary on error");
}

/// The sampling time is read from the time column only when the column has one:
/// a log whose rate changes half-way, or whose time goes back, is refused with
/// the rows that show it, and `--ts` takes the rows as evenly spaced. A file too
/// short to identify says so, not that it lacks a time column.
#[test]
fn csv_time_column_must_be_evenly_sampled() {
    let tmp = tempfile::tempdir().unwrap();
    let write = |name: &str, times: &[f64]| {
        let mut text = String::from("t,u,y\n");
        let mut y = 0.0;
        for (k, t) in times.iter().enumerate() {
            let u = if (k / 20) % 2 == 0 { -1.0 } else { 1.0 };
            y = 0.9 * y + 0.1 * u;
            text.push_str(&format!("{t},{u},{y}\n"));
        }
        let path = tmp.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let identify = |csv: &std::path::Path, extra: &[&str]| {
        let out = tmp
            .path()
            .join(format!("id-{}", csv.file_stem().unwrap().to_str().unwrap()));
        identify_u_y(csv, &out, &[&["--force"], extra].concat())
    };
    // 200 rows at 100 Hz, then 200 at 20 Hz
    let times: Vec<f64> = (0..400)
        .map(|k| {
            if k < 200 {
                k as f64 * 0.01
            } else {
                2.0 + (k - 200) as f64 * 0.05
            }
        })
        .collect();
    let uneven = write("uneven.csv", &times);
    let o = identify(&uneven, &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("not evenly sampled") && e.contains("0.01 s") && e.contains("0.05 s"),
        "{e}"
    );
    assert!(e.contains("--ts"), "the way out is named: {e}");
    let o = identify(&uneven, &["--ts", "0.01"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // taken, and said to be off the column's mean step (11.95 s / 399 rows)
    let e = stderr(&o);
    assert!(
        e.contains("--ts 0.01 s is not the time column's mean step, 0.0299"),
        "{e}"
    );
    // time that goes back at one row (row 52 of the file: the header is row 1)
    let mut times: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
    times[50] = 0.2;
    let o = identify(&write("back.csv", &times), &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("not increasing at row 52"), "{e}");
    // timing jitter of 0.2 % of the step is a steady rate
    let times: Vec<f64> = (0..200)
        .map(|k| k as f64 * 0.01 + if k % 2 == 0 { 1e-5 } else { -1e-5 })
        .collect();
    let jitter = write("jitter.csv", &times);
    let o = identify(&jitter, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // a --ts that agrees with the column is not remarked on
    let o = identify(&jitter, &["--ts", "0.01"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("mean step"), "{}", stderr(&o));
    // a header with no rows
    let o = identify(&write("empty.csv", &[]), &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("0 data rows are too few"), "{e}");
}

/// A model whose free run leaves the data is reported "diverged" with no fit number
/// and does not win the verdict: on the seed000 log, U4 → psi (the closed loop holds
/// the yaw at 0; ARX's free run explodes, measured −3.65e83 % before this check).
#[test]
fn a_diverged_model_has_no_fit_and_never_wins() {
    let tmp = tempfile::tempdir().unwrap();
    let sim = tmp.path().join("seed000");
    let o = rotorsim(&["simulate", "--out", sim.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = sim.join("trace.csv");
    let out = tmp.path().join("id");
    let args = [
        "identify",
        "--csv",
        csv.to_str().unwrap(),
        "--input",
        "U4",
        "--output",
        "psi",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = rotorsim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("identify.json")).unwrap()).unwrap();
    let p = &s["paths"][0];
    let arx = method(p, "arx");
    assert_eq!(arx["status"], "diverged", "{arx}");
    assert!(
        arx["fit_val_pct"].is_null() && arx["fit_est_pct"].is_null(),
        "{arx}"
    );
    assert_ne!(p["best_method"], "arx");
    let verdict = p["verdict"].as_str().unwrap();
    assert!(verdict.contains("ARX is diverged"), "{verdict}");
    assert!(
        !verdict.contains("e83") && !verdict.contains("NaN"),
        "{verdict}"
    );
    // every number shown is finite; the diverged fits read "diverged"
    let arx_row = table
        .lines()
        .find(|l| l.split_whitespace().nth(1) == Some("arx"))
        .unwrap();
    assert!(arx_row.contains("diverged"), "{table}");
    assert!(!table.contains("NaN") && !table.contains("e83"), "{table}");
    for m in p["methods"].as_array().unwrap() {
        for f in ["fit_val_pct", "fit_est_pct"] {
            assert!(m[f].is_null() || m[f].as_f64().unwrap().abs() < 1e4, "{m}");
        }
    }
    let html = std::fs::read_to_string(out.join("identify.html")).unwrap();
    assert!(html.contains("diverged") && !html.contains("NaN"));
}

/// Main pitch (TRMS): the ARX model is stable but its gain rises far above the
/// excitation band; the report flags it, limits the Bode diagram to the band with the
/// data's own estimate beside it, and keeps the plant's step visible.
#[test]
fn bode_is_limited_to_the_excitation_band_and_out_of_band_gain_is_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("id");
    let o = rotorsim(&["identify", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(table.contains("gain above the excitation band"), "{table}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("identify.json")).unwrap()).unwrap();
    for p in s["paths"].as_array().unwrap() {
        let arx = method(p, "arx");
        let pole = arx["max_pole_modulus"].as_f64().unwrap();
        assert_eq!(arx["status"], if pole < 1.0 { "ok" } else { "unstable" });
    }
    let main = &s["paths"][0];
    let rise = method(main, "arx")["gain_above_band_db"].as_f64().unwrap();
    assert!(
        rise > 60.0,
        "main pitch ARX gain rise above the band {rise} dB"
    );
    let html = std::fs::read_to_string(out.join("identify.html")).unwrap();
    assert!(html.contains("within the excitation band"));
    assert!(html.contains("data: Welch"));
    assert!(
        html.contains("clipped"),
        "the ARX step is clipped to the plant's scale"
    );
}

/// Without --out the CSV mode writes to a directory named after the file and the
/// columns, and no run overwrites an earlier report without --force.
#[test]
fn default_output_is_named_after_the_input_and_never_overwritten_silently() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("circle-paper-laws.toml");
    std::fs::write(
        &cfg,
        "preset = \"circle\"\n[controller.dual-nn-smc]\nadaptation = 1.0\n",
    )
    .unwrap();
    let sim = tmp.path().join("out/circle10");
    let o = rotorsim(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--duration",
        "4",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .current_dir(tmp.path())
            .args([
                "identify",
                "--csv",
                "out/circle10/trace.csv",
                "--input",
                "U2",
                "--output",
                "phi_dot",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = tmp.path().join("out/identify-circle10-trace-U2-phi_dot");
    assert!(dir.join("identify.json").is_file(), "{}", dir.display());
    let before = std::fs::read(dir.join("identify.json")).unwrap();
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("--force") && e.contains("identify-circle10-trace-U2-phi_dot"),
        "{e}"
    );
    assert_eq!(std::fs::read(dir.join("identify.json")).unwrap(), before);
    let o = run(&["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // the TRMS mode's default is out/identify, with the same rule
    assert!(!tmp.path().join("out/identify").exists());
}

/// A first-order plant y(k) = 0.9 y(k−1) + 0.1 u(k − d) under a ±1 sequence
/// (a fixed-seed linear congruential stream), with a small output ripple so
/// that the record is not exactly noise-free; the CSV's rows are (t, u, y).
fn delayed_first_order_csv(path: &Path, d: usize) {
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        state >> 33
    };
    let u: Vec<f64> = (0..2000)
        .map(|_| if next() & 1 == 0 { -1.0 } else { 1.0 })
        .collect();
    let mut text = String::from("t,u,y\n");
    let mut y = 0.0;
    for k in 0..u.len() {
        y = 0.9 * y + 0.1 * if k >= d { u[k - d] } else { 0.0 };
        let ripple = 0.01 * ((next() % 1000) as f64 / 500.0 - 1.0);
        text.push_str(&format!("{},{},{}\n", k as f64 * 0.01, u[k], y + ripple));
    }
    std::fs::write(path, text).unwrap();
}

/// An output that answers the input of its own row (nk = 0), or only after a
/// dead time longer than the default search's input lags reach (nk = 1..3 with
/// nb up to 10: 12 samples), has no model in that search: the fit is poor, and
/// the summary says which delay the data favour and which flag takes it in.
/// With that flag the ARX fits.
#[test]
fn an_input_delay_outside_the_search_is_named_with_its_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let fit = |summary: &Value| {
        method(&summary["paths"][0], "arx")["fit_val_pct"]
            .as_f64()
            .unwrap()
    };
    for (d, flag, taken_in) in [
        (0, "--nk-min 0", ["--nk-min", "0"]),
        (15, "--nk-max 15", ["--nk-max", "15"]),
    ] {
        let csv = tmp.path().join(format!("delay{d}.csv"));
        delayed_first_order_csv(&csv, d);
        let out = tmp.path().join(format!("id{d}"));
        let run = |extra: &[&str]| {
            let o = identify_u_y(&csv, &out, &[&["--json", "--force"], extra].concat());
            assert!(o.status.success(), "{}", stderr(&o));
            serde_json::from_slice::<Value>(&o.stdout).unwrap()
        };
        let plain = run(&[]);
        let hint = plain["delay_hint"]
            .as_str()
            .unwrap_or_else(|| panic!("no delay hint: {plain}"));
        assert!(
            hint.contains(&format!("a delay of {d} samples")) && hint.ends_with(flag),
            "{hint}"
        );
        let taken = run(&taken_in);
        assert!(taken.get("delay_hint").is_none(), "{taken}");
        let (before, after) = (fit(&plain), fit(&taken));
        println!("delay {d}: ARX fit {before:.1} % by default, {after:.1} % with {flag}");
        assert!(before < 50.0 && after > 90.0, "{before} {after}");
    }
    // a log of rotorsim's own (controls of row k act from row k + 1): no hint, for
    // a rate and for an integrating angle (scanned on its increments; on the angle
    // itself the closed loop's drift favoured the scan's last delay)
    let csv = simulate_log(tmp.path(), "circle");
    for (output, extra) in [("psi_dot", None), ("psi", Some("--integrating"))] {
        let own = tmp.path().join(format!("own-{output}"));
        let flags: Vec<&str> = ["--json", "--force"].into_iter().chain(extra).collect();
        let o = identify_csv(&csv, ("U4", output), &own, &flags);
        assert!(o.status.success(), "{}", stderr(&o));
        let s: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(s.get("delay_hint").is_none(), "{output}: {s}");
    }
    // the range itself is checked
    let csv = tmp.path().join("delay0.csv");
    let bad_out = tmp.path().join("bad");
    let bad = |extra: &[&str], needle: &str| {
        let o = identify_u_y(&csv, &bad_out, extra);
        assert!(
            !o.status.success() && stderr(&o).contains(needle),
            "{extra:?}: {}",
            stderr(&o)
        );
    };
    bad(&["--nk-min", "4"], "--nk-min 4 is above --nk-max 3");
    bad(&["--nk-max", "51"], "--nk-max 51 is above 50 samples");
    let o = rotorsim(&[
        "identify",
        "--nk-min",
        "0",
        "--out",
        tmp.path().join("trms").to_str().unwrap(),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--csv"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_short_record_fits_arx_and_says_why_the_narx_cannot_follow() {
    // 40 rows of a second-order record: the order search once failed on its own
    // largest orders ("ARX: 28 samples are too few for order (na=6, nb=10 …)");
    // now it skips them, and the NARX's own limit is named
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("short.csv");
    let (mut y1, mut y2, mut u1) = (0.0f64, 0.0f64, 0.0f64);
    let mut text = String::from("t,u,y\n");
    for k in 0..40 {
        let u = if (k / 7) % 2 == 1 { 1.0 } else { -1.0 };
        let y = 1.5 * y1 - 0.7 * y2 + 0.3 * u1 + 1e-3 * ((k * 7919 % 13) as f64 - 6.0);
        text += &format!("{},{u},{y}\n", k as f64 * 0.1);
        (y2, y1, u1) = (y1, y, u);
    }
    std::fs::write(&csv, text).unwrap();
    let o = identify_u_y(&csv, &tmp.path().join("id"), &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(!e.contains("failed: ARX:"), "{e}");
    assert!(
        e.contains("NARX:") && e.contains("the comparison needs a longer record"),
        "{e}"
    );
}

#[test]
fn no_winner_is_named_when_both_models_are_worse_than_the_mean() {
    // at −20 dB SNR every fit is below 0 %: "the tanh NARX beats ARX (−0.7 % vs
    // −1.9 %)" named a winner among two non-models
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("id");
    let o = rotorsim(&[
        "identify",
        "--snr-db",
        "-20",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::assert_ok(&o);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("main_pitch: neither model fits"), "{said}");
    assert!(
        !said.contains("main_pitch: the tanh NARX beats ARX"),
        "{said}"
    );
}
