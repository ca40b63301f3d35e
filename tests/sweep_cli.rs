//! `rotorsim sweep`: thread-count independence, SIGINT + --resume, --replay,
//! --export, the errors that name the field, and the built-in campaigns.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rotorsim");

/// A small campaign: every kind of draw, a Dryden field, two controllers.
const SMALL: &str = r#"
name = "small"
base = "hover"
controllers = ["pd", "dual-nn-smc"]
samples = 12
seed = 5
[set]
"sim.duration" = 4.0
"sim.metrics_start" = 1.0
"sim.log_every" = 10
"disturbance" = { kind = "sum", parts = [
  { kind = "wind", accel = 0.0 },
  { kind = "dryden", w20 = 10.0, coupling = 0.3 },
] }
[vary]
"plant.mass" = { uniform = [0.8, 1.2], relative = true }
"plant.ixx, plant.iyy" = { normal = [1.0, 0.05], relative = true }
"plant.kftx" = { lognormal = [0.0, 0.3], relative = true }
"plant.motor_tau" = { loguniform = [0.001, 0.03] }
"disturbance.parts[0].accel" = { choice = [0.0, 0.5, 1.0] }
"disturbance.parts[1].w20" = { uniform = [7.72, 15.43] }
[reference]
families = ["circle", "figure8", "helix", "waypoints"]
speed = [0.3, 1.0]
radius = [0.5, 1.0]
yaw = [-0.5, 0.5]
[pass]
max_rmse = 0.5
"#;

fn write_campaign(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(args: &[&str]) -> Output {
    Command::new(BIN)
        .arg("sweep")
        .args(args)
        .arg("--quiet")
        .output()
        .expect("runs")
}

/// `sweep --campaign C --threads N --out OUT`.
fn sweep_threads(campaign: &Path, threads: usize, out: &Path) -> Output {
    let n = threads.to_string();
    sweep(&["--campaign", s(campaign), "--threads", &n, "--out", s(out)])
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn want_with_header(header: &str, row: &str) -> String {
    format!("{header}\n{row}\n")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn one_and_two_threads_give_identical_files_and_replay_matches() {
    let d = tempfile::tempdir().unwrap();
    let c = write_campaign(d.path(), "small.toml", SMALL);
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    ok(&sweep_threads(&c, 1, &a));
    ok(&sweep_threads(&c, 2, &b));
    let x = std::fs::read(a.join("samples.csv")).unwrap();
    let y = std::fs::read(b.join("samples.csv")).unwrap();
    assert_eq!(x, y, "samples.csv differs between 1 and 2 threads");
    assert_eq!(
        std::fs::read(a.join("summary.json")).unwrap(),
        std::fs::read(b.join("summary.json")).unwrap()
    );
    let text = String::from_utf8(x).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 12 * 2);
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    assert!(html.contains("Wilson") && html.contains("--replay"));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["controllers"].as_array().unwrap().len(), 2);

    // --replay K reproduces row K's metrics exactly
    let k = 7;
    let want = lines
        .iter()
        .find(|l| l.starts_with(&format!("{k},dual-nn-smc,")))
        .unwrap();
    let r = d.path().join("r");
    ok(&sweep(&[
        "--campaign",
        s(&c),
        "--replay",
        &k.to_string(),
        "--controller",
        "dual-nn-smc",
        "--out",
        s(&r),
    ]));
    let dir = r.join(format!("replay-{k}-dual-nn-smc"));
    let row = std::fs::read_to_string(dir.join("row.csv")).unwrap();
    assert_eq!(row.lines().nth(1).unwrap(), *want);
    let two = want_with_header(lines[0], want);
    let mut rd = csv::Reader::from_reader(two.as_bytes());
    let rmse_col = rd
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "position_rmse")
        .unwrap();
    let rec = rd.records().next().unwrap().unwrap();
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("metrics.json")).unwrap()).unwrap();
    let csv_rmse: f64 = rec[rmse_col].parse().unwrap();
    assert_eq!(
        m["metrics"]["position_rmse"].as_f64().unwrap(),
        csv_rmse,
        "trace metrics differ from the row"
    );
    assert!(dir.join("trace.csv").exists() && dir.join("report.html").exists());

    // --export K is a scenario that `simulate --config` accepts
    let t = ok(&sweep(&["--campaign", s(&c), "--export", "3"]));
    let f = write_campaign(d.path(), "s3.toml", &t);
    let o = Command::new(BIN)
        .args(["simulate", "--json", "--config", s(&f), "--out"])
        .arg(d.path().join("sim"))
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0) | Some(2)), "{o:?}");
}

#[test]
fn sigint_then_resume_equals_an_uninterrupted_run() {
    let d = tempfile::tempdir().unwrap();
    let text = SMALL
        .replace("samples = 12", "samples = 600")
        .replace("[\"pd\", \"dual-nn-smc\"]", "[\"pd\"]");
    let c = write_campaign(d.path(), "long.toml", &text);
    let (full, cut) = (d.path().join("full"), d.path().join("cut"));
    ok(&sweep_threads(&c, 2, &full));

    let child = Command::new(BIN)
        .args([
            "sweep",
            "--quiet",
            "--threads",
            "1",
            "--campaign",
            s(&c),
            "--out",
        ])
        .arg(&cut)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let csv = cut.join("samples.csv");
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(&csv)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if n > 20 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    common::interrupt(&child);
    let out = child.wait_with_output().unwrap();
    common::assert_exit(&out, 130);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("interrupted: ")
            && said.contains("continue with the same command and --resume"),
        "{said}"
    );
    let partial = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(partial > 20 && partial < 601, "{partial} rows");
    // the same command without --resume refuses to overwrite
    let again = sweep(&["--campaign", s(&c), "--out", s(&cut)]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    ok(&sweep(&[
        "--campaign",
        s(&c),
        "--threads",
        "2",
        "--out",
        s(&cut),
        "--resume",
    ]));
    assert_eq!(
        std::fs::read(full.join("samples.csv")).unwrap(),
        std::fs::read(&csv).unwrap(),
        "resumed file differs from the uninterrupted one"
    );
}

#[test]
fn bad_input_names_the_field() {
    let d = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &str)] = &[
        (
            "\"plant.mass\" = { uniform",
            "\"plant.mas\" = { uniform",
            "plant.mas",
        ),
        (
            "[0.8, 1.2], relative",
            "[1.2, 0.8], relative",
            "inverted range",
        ),
        ("[1.0, 0.05]", "[1.0, -0.05]", "negative standard deviation"),
        ("samples = 12", "samples = 0", "samples"),
        (
            "[\"pd\", \"dual-nn-smc\"]",
            "[\"pd\", \"nope\"]",
            "unknown controller `nope`",
        ),
    ];
    for (i, (from, to, expect)) in cases.iter().enumerate() {
        assert!(SMALL.contains(from), "{from}");
        let c = write_campaign(d.path(), &format!("bad{i}.toml"), &SMALL.replace(from, to));
        let o = sweep(&["--campaign", s(&c), "--out", s(&d.path().join("o"))]);
        assert_eq!(o.status.code(), Some(1));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(expect), "case {i}: {e}");
        assert!(e.contains("field"), "case {i}: {e}");
    }
    let c = write_campaign(d.path(), "ok.toml", SMALL);
    let o = sweep(&["--campaign", s(&c), "--samples", "0"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("samples"));
    let o = sweep(&["--campaign", "no-such-campaign"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("robustness"));
    // --controller without --replay or --export flew every controller without a word
    let o = sweep(&[
        "--campaign",
        s(&c),
        "--controller",
        "pd",
        "--out",
        s(&d.path().join("p")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--controller `pd` selects the controller of --replay or --export"),
        "{e}"
    );
    assert!(!d.path().join("p").exists(), "nothing is flown");
    // --list lists the built-in campaigns, and takes no --campaign
    let o = sweep(&["--list", "--campaign", s(&c)]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--list"));
}

/// The built-in campaigns run over every registry controller (a short slice
/// here; the 200-sample timing is in the README).
#[test]
fn builtin_robustness_runs_every_controller() {
    let d = tempfile::tempdir().unwrap();
    let list = ok(&sweep(&["--list"]));
    assert!(list.contains("robustness") && list.contains("seed000-uncertainty"));
    let out = d.path().join("rob");
    let robustness = |extra: &[&str]| {
        let base = [
            "--campaign",
            "robustness",
            "--samples",
            "6",
            "--out",
            s(&out),
        ];
        ok(&sweep(&[&base[..], extra].concat()))
    };
    robustness(&[]);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let ctrls = Command::new(BIN).arg("controllers").output().unwrap();
    let n = String::from_utf8_lossy(&ctrls.stdout).lines().count();
    assert_eq!(summary["controllers"].as_array().unwrap().len(), n);
    let results = d.path().join("results.md");
    std::fs::write(&results, "# doc\n").unwrap();
    robustness(&["--resume", "--results", s(&results)]);
    let r = std::fs::read_to_string(&results).unwrap();
    assert!(r.starts_with("# doc\n") && r.contains("<!-- sweep:robustness:end -->"));
    assert!(r.contains("| dual-nn-smc |"));
}

/// A campaign on an attitude task is judged on the attitude: x and y are not
/// controlled, the vehicle drifts about 40 m in the preset's 20 s, and with the
/// position rule every flight of the built-in `seed001-uncertainty` failed
/// (0 of 200 for each of its six controllers).
#[test]
fn an_attitude_campaign_is_judged_on_the_attitude() {
    let d = tempfile::tempdir().unwrap();
    let camp = write_campaign(
        d.path(),
        "att.toml",
        r#"name = "att"
base = "seed001-attitude-tracking"
controllers = ["elm-smc", "px4-cascade"]
samples = 4
seed = 1
[set]
"sim.log_every" = 10
[vary]
"events.param_change[0].mass" = { uniform = [0.8, 1.2], relative = true }
[pass]
max_rmse = 0.01
max_error = 1.0
"#,
    );
    let out = d.path().join("out");
    let text = ok(&sweep(&["--campaign", s(&camp), "--out", s(&out)]));
    assert!(
        text.contains("An attitude task (x and y are not controlled)"),
        "{text}"
    );
    assert!(text.contains("p50 mrad"), "{text}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["judged"], "attitude");
    let c = &summary["controllers"];
    // elm-smc holds its attitude to about 2 mrad RMSE: every flight passes;
    // px4-cascade's 0.14 rad is above the 0.01 rad limit: none does
    assert_eq!(c[0]["controller"], "elm-smc");
    assert_eq!(c[0]["passes"], 4, "{summary}");
    assert!(
        c[0]["attitude_rmse"]["max"].as_f64().unwrap() < 0.005,
        "{summary}"
    );
    assert!(c[0]["position_rmse"].is_null(), "{summary}");
    assert_eq!(c[1]["passes"], 0, "{summary}");
    // the rows keep the position figures under their own names
    let rows = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    let head: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let at = head.iter().position(|h| *h == "position_rmse").unwrap();
    let first: Vec<&str> = rows.lines().nth(1).unwrap().split(',').collect();
    assert!(first[at].parse::<f64>().unwrap() > 10.0, "{}", first[at]);
    // a position campaign says so
    let pos = ok(&sweep(&[
        "--campaign",
        "robustness",
        "--samples",
        "2",
        "--out",
        s(&d.path().join("p")),
    ]));
    assert!(
        pos.contains("p50 cm") && !pos.contains("attitude task"),
        "{pos}"
    );
    let p: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("p/summary.json")).unwrap()).unwrap();
    assert_eq!(p["judged"], "position");
}

/// A draw that leaves a field outside its range (a mass of normal(0, 1) kg is
/// negative half the time) is an invalid sample: not flown, counted apart and
/// named, not a failure of the controller (it lowered every success rate).
#[test]
fn invalid_draws_are_counted_apart_from_failures() {
    let tmp = tempfile::tempdir().unwrap();
    let c = write_campaign(
        tmp.path(),
        "neg.toml",
        r#"
name = "neg"
base = "hover"
controllers = ["pd"]
samples = 16
seed = 2
[set]
"sim.duration" = 6.0
"sim.log_every" = 100
[vary]
"plant.mass" = { normal = [0.5, 0.5] }
[pass]
max_rmse = 0.5
"#,
    );
    let out = tmp.path().join("out");
    let o = sweep(&["--campaign", s(&c), "--out", s(&out)]);
    ok(&o);
    let summary = common::read_json(&out.join("summary.json"));
    let pd = &summary["controllers"][0];
    let (runs, invalid) = (
        pd["runs"].as_u64().unwrap(),
        pd["invalid"].as_u64().unwrap(),
    );
    assert!(invalid > 0 && runs > 0 && runs + invalid == 16, "{pd}");
    let example = pd["invalid_example"].as_str().unwrap();
    assert!(example.contains("plant.mass"), "{example}");
    // no invalid sample is among the statuses the success rate is over
    assert!(
        pd["statuses"]
            .as_object()
            .unwrap()
            .keys()
            .all(|k| !k.starts_with("error")),
        "{pd}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains(&format!("{invalid} of 16 samples are invalid")),
        "report.html"
    );
}

/// A results file that cannot be written is refused before the campaign runs
/// (it ran the whole campaign, then failed on the last write).
#[test]
fn a_results_file_that_cannot_be_written_is_refused_before_the_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let with_results = |results: &Path| {
        sweep(&[
            "--campaign",
            "robustness",
            "--samples",
            "2",
            "--out",
            s(&out),
            "--results",
            s(results),
        ])
    };
    // a folder where the file should be
    let o = with_results(tmp.path());
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("is a folder, not a file"), "{e}");
    // a folder below a file: it cannot be created
    let file = tmp.path().join("plain");
    std::fs::write(&file, "x").unwrap();
    let o = with_results(&file.join("r.md"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("creating its folder"));
    assert!(
        !out.join("samples.csv").exists(),
        "the campaign ran before the refusal"
    );
    // a new file in a new folder is taken, the folder created
    let fresh = tmp.path().join("new").join("r.md");
    ok(&with_results(&fresh));
    assert!(std::fs::read_to_string(&fresh)
        .unwrap()
        .contains("sweep:robustness:begin"));
}

/// The fields of one samples.csv line (a quoted field may hold commas).
fn csv_fields(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut field)),
            c => field.push(c),
        }
    }
    fields.push(field);
    fields
}

/// The figures the README gives for `examples/wide-envelope.toml` (the slow-motor
/// limit of the default controller), from a full run of it: the success rates on
/// the feasible samples, the dual-NN SMC's interval and RMSE p90, its crashes
/// all at a motor lag of 41 ms or more, and 19 crashes among the 25 samples with
/// a lag of 60 ms or more, all 16 with an inertia 1.3 times the seed's or more
/// among them, against none for px4-cascade; and 24 of its passing flights that ring.
#[test]
fn the_wide_envelope_figures_of_the_readme_hold() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("wide");
    let campaign = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/wide-envelope.toml");
    ok(&sweep_threads(&campaign, 2, &out));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let of = |name: &str| {
        summary["controllers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["controller"] == name)
            .unwrap_or_else(|| panic!("{name} missing"))
            .clone()
    };
    let pct = |c: &serde_json::Value, k: &str| (c[k].as_f64().unwrap() * 1000.0).round() / 10.0;
    let dual = of("dual-nn-smc");
    assert_eq!(
        (dual["runs"].as_u64(), dual["passes"].as_u64()),
        (Some(180), Some(161))
    );
    assert_eq!(pct(&dual, "success_rate"), 89.4);
    let w = &dual["wilson95"];
    let round1 = |x: f64| (x * 1000.0).round() / 10.0;
    assert_eq!(
        (
            round1(w[0].as_f64().unwrap()),
            round1(w[1].as_f64().unwrap())
        ),
        (84.1, 93.1)
    );
    let p90_cm = (dual["position_rmse"]["p90"].as_f64().unwrap() * 1000.0).round() / 10.0;
    assert_eq!(p90_cm, 5.8);
    assert_eq!(dual["statuses"]["crashed"].as_u64(), Some(19));
    // 24 of its passing flights ring, none of the others'
    assert_eq!(dual["ringing"].as_u64(), Some(24));
    let most = (dual["rotor_travel_max"].as_f64().unwrap() * 100.0).round() / 100.0;
    assert_eq!(most, 12.10);
    assert_eq!(of("px4-cascade")["ringing"].as_u64(), Some(0));
    assert_eq!(of("pd")["ringing"].as_u64(), Some(0));
    assert_eq!(pct(&of("px4-cascade"), "success_rate"), 66.1);
    assert_eq!(pct(&of("pd"), "success_rate"), 35.0);
    // per sample: the crashes and the motor lags
    let text = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    let mut lines = text.lines();
    let header = csv_fields(lines.next().unwrap());
    let col = |n: &str| {
        header
            .iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (c, lag, status, feasible) = (
        col("controller"),
        col("plant.motor_tau"),
        col("status"),
        col("feasible"),
    );
    let rows: Vec<Vec<String>> = lines.map(csv_fields).collect();
    let slow = |ctrl: &str| {
        let of_ctrl = rows
            .iter()
            .filter(|r| r[c] == ctrl && r[lag].parse::<f64>().unwrap() >= 0.06);
        let (n, crashed) = of_ctrl.fold((0, 0), |(n, k), r| {
            (n + 1, k + r[status].starts_with("crashed") as usize)
        });
        (n, crashed)
    };
    assert_eq!(slow("dual-nn-smc"), (25, 19));
    assert_eq!(slow("px4-cascade").1, 0);
    // of those 25, the 16 with an inertia 1.3 times the seed's or more all crash
    let inertia = col("plant.ixx, plant.iyy, plant.izz");
    let heavy: Vec<&Vec<String>> = rows
        .iter()
        .filter(|r| r[c] == "dual-nn-smc" && r[lag].parse::<f64>().unwrap() >= 0.06)
        .filter(|r| r[inertia].parse::<f64>().unwrap() >= 1.3)
        .collect();
    let crashed = heavy
        .iter()
        .filter(|r| r[status].starts_with("crashed"))
        .count();
    assert_eq!((heavy.len(), crashed), (16, 16));
    let feasible_crash_lags: Vec<f64> = rows
        .iter()
        .filter(|r| {
            r[c] == "dual-nn-smc" && r[feasible] == "true" && r[status].starts_with("crashed")
        })
        .map(|r| r[lag].parse().unwrap())
        .collect();
    assert_eq!(feasible_crash_lags.len(), 19);
    assert!(
        feasible_crash_lags.iter().all(|&l| l >= 0.04),
        "{feasible_crash_lags:?}"
    );
}

#[test]
fn a_resume_after_the_base_file_changed_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().join("base.toml");
    std::fs::write(&base, "preset = \"hover\"\n[sim]\nduration = 6.0\n").unwrap();
    let c = write_campaign(
        d.path(),
        "c.toml",
        "name = \"b\"\nbase = \"base.toml\"\nsamples = 2\ncontrollers = [\"pd\"]\n[vary]\n\"plant.mass\" = { uniform = [0.9, 1.1], relative = true }\n",
    );
    let out = d.path().join("out");
    ok(&sweep_threads(&c, 1, &out));
    let resume = || {
        sweep(&[
            "--campaign",
            s(&c),
            "--threads",
            "1",
            "--out",
            s(&out),
            "--resume",
        ])
    };
    // the same files: a resume of a finished campaign is taken
    ok(&resume());
    // the base scenario edited (its name kept): refused, not mixed
    std::fs::write(&base, "preset = \"hover\"\n[sim]\nduration = 7.0\n").unwrap();
    let o = resume();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("holds a different campaign"), "{err}");
    assert!(err.contains("base scenario file"), "{err}");
}
