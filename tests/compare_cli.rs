//! `rotorsim compare`: tables are written, complete and identical across runs.

mod common;

use std::process::Command;

/// `rotorsim compare ARGS --out DIR`.
fn compare_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .arg("compare")
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .expect("runs")
}

fn compare(dir: &std::path::Path) -> std::process::Output {
    let results = dir.join("results.md");
    let scenarios = ["--scenario", "hover", "--scenario", "seed002-attitude"];
    let rest = [
        "--controllers",
        "pd,lqr,fuzzy-dsc",
        "--results",
        results.to_str().unwrap(),
    ];
    compare_in(dir, &[scenarios, rest].concat())
}

#[test]
fn compare_is_complete_and_deterministic() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let oa = compare(a.path());
    common::assert_ok(&oa);
    assert!(compare(b.path()).status.success());
    for f in ["compare.md", "compare.csv", "results.md"] {
        let x = std::fs::read_to_string(a.path().join(f)).unwrap();
        let y = std::fs::read_to_string(b.path().join(f)).unwrap();
        assert_eq!(x, y, "{f} differs between two identical runs");
    }
    let csv = std::fs::read_to_string(a.path().join("compare.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 2 * 3, "header + 6 runs");
    let ncols = lines[0].split(',').count();
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), ncols, "ragged row: {l}");
        assert!(l.contains(",ok,"), "{l}");
    }
    let html = std::fs::read_to_string(a.path().join("compare.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("seed002-attitude"));
    let res = std::fs::read_to_string(a.path().join("results.md")).unwrap();
    assert!(res.contains("Verdict") && res.contains("How the gains were chosen"));
}

#[test]
fn the_control_table_shows_which_controllers_ring() {
    // seed002-position: the Qball thrust lag rings through the dual-NN SMC's
    // attitude loop (rotor travel 2.11 hover speeds/s) while its position tracks
    // to 4 mm and its status is "ok"; the LQR's rotors stay calm (0.05)
    let d = tempfile::tempdir().unwrap();
    let args = [
        "--scenario",
        "seed002-position",
        "--controllers",
        "dual-nn-smc,lqr",
    ];
    let o = compare_in(d.path(), &args);
    common::assert_ok(&o);
    let md = std::fs::read_to_string(d.path().join("compare.md")).unwrap();
    let row = |c: &str| {
        md.lines()
            .rfind(|l| l.starts_with(&format!("| {c} |")))
            .unwrap_or_else(|| panic!("no control row of {c}:\n{md}"))
            .to_string()
    };
    assert!(
        row("dual-nn-smc").ends_with("| **2.11** |"),
        "{}",
        row("dual-nn-smc")
    );
    assert!(row("lqr").ends_with("| 0.05 |"), "{}", row("lqr"));
    let note = md
        .lines()
        .find(|l| l.starts_with("Rotor travel above 1 hover speed"))
        .unwrap_or_else(|| panic!("no ringing note:\n{md}"));
    assert!(
        note.contains("dual-nn-smc") && !note.contains("lqr"),
        "{note}"
    );
    // the same figure in compare.csv, by name
    let csv = std::fs::read_to_string(d.path().join("compare.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = head
        .iter()
        .position(|h| *h == "rotor_travel")
        .expect("rotor_travel column");
    let travel: Vec<(String, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].to_string(), f[at].parse().unwrap())
        })
        .collect();
    assert!(
        travel
            .iter()
            .any(|(c, x)| c == "dual-nn-smc" && (2.0..2.2).contains(x)),
        "{travel:?}"
    );
    assert!(
        travel.iter().any(|(c, x)| c == "lqr" && *x < 0.1),
        "{travel:?}"
    );
}

#[test]
fn unknown_names_are_errors() {
    let d = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args(["compare", "--controllers", "nope", "--out"])
        .arg(d.path())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown controller"));
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .args(["compare", "--scenario", "hover", "--out"])
            .arg(d.path())
            .args(args)
            .output()
            .unwrap()
    };
    // a controller given twice
    let o = run(&["--controllers", "pd,lqr,pd"]);
    common::assert_exit(&o, 1);
    assert!(
        common::stderr(&o).contains("`pd` is given twice"),
        "{}",
        common::stderr(&o)
    );
    // --results replaces its file: one that compare did not write is refused
    // before any run, and kept (a slip like `--results README.md` lost it)
    let mine = d.path().join("notes.md");
    std::fs::write(&mine, "# My notes\n\nkeep me\n").unwrap();
    let o = run(&["--controllers", "pd", "--results", mine.to_str().unwrap()]);
    common::assert_exit(&o, 1);
    assert!(
        common::stderr(&o).contains("is not a results file compare wrote"),
        "{}",
        common::stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(&mine).unwrap(),
        "# My notes\n\nkeep me\n"
    );
    assert!(
        !d.path().join("compare.csv").exists(),
        "it ran before refusing"
    );
    // a new file, and then the file it wrote, are taken
    let res = d.path().join("res.md");
    common::assert_ok(&run(&[
        "--controllers",
        "pd",
        "--results",
        res.to_str().unwrap(),
    ]));
    common::assert_ok(&run(&[
        "--controllers",
        "pd",
        "--results",
        res.to_str().unwrap(),
    ]));
}

#[test]
fn committed_results_md_is_what_compare_produces_today() {
    // docs/results.md publishes the verdicts: it must be exactly a fresh
    // `rotorsim compare --results` (wall times go to timing.md, not into it).
    // After a deliberate change of behaviour, regenerate it with
    // `cargo run --release -- compare --results docs/results.md` in the same commit.
    // The robustness section comes from `rotorsim sweep` and is kept by
    // `compare` when it rewrites the file, so the fresh file starts as a copy.
    let d = tempfile::tempdir().unwrap();
    let fresh = common::copy_of_committed_results(d.path());
    common::assert_ok(&compare_in(
        d.path(),
        &["--results", fresh.to_str().unwrap()],
    ));
    let fresh = std::fs::read_to_string(&fresh).unwrap();
    common::assert_is_committed_results(
        &fresh,
        "`cargo run --release -- compare --results docs/results.md`",
    );
}

#[test]
fn compare_takes_scenario_files_next_to_presets() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a.toml");
    let b = d.path().join("b.toml");
    std::fs::write(
        &a,
        "preset = \"hover\"\nname = \"my-hover\"\n[sim]\nduration = 6.0\n",
    )
    .unwrap();
    std::fs::write(
        &b,
        "preset = \"circle\"\nname = \"my-circle\"\n[sim]\nduration = 7.0\n",
    )
    .unwrap();
    let run = |args: &[&std::ffi::OsStr]| {
        Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .arg("compare")
            .args(args)
            .args(["--controllers", "pd,lqr", "--out"])
            .arg(d.path().join("out"))
            .output()
            .unwrap()
    };
    let o = run(&[
        "--config".as_ref(),
        a.as_os_str(),
        "--config".as_ref(),
        b.as_os_str(),
        "--scenario".as_ref(),
        "hover".as_ref(),
    ]);
    common::assert_ok(&o);
    let csv = std::fs::read_to_string(d.path().join("out/compare.csv")).unwrap();
    for s in ["hover", "my-hover", "my-circle"] {
        for c in ["pd", "lqr"] {
            assert!(
                csv.lines().any(|l| l.starts_with(&format!("{s},{c},ok,"))),
                "{s} × {c} missing:\n{csv}"
            );
        }
    }
    assert_eq!(csv.lines().count(), 1 + 3 * 2);
    let md = std::fs::read_to_string(d.path().join("out/compare.md")).unwrap();
    assert!(
        md.contains("Window [5.0, 7.0] s"),
        "the file's duration is used"
    );
    // a file given to --scenario says where it belongs; two files with one name fail
    let o = run(&["--scenario".as_ref(), a.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--config"), "{err}");
    let o = run(&[
        "--config".as_ref(),
        a.as_os_str(),
        "--config".as_ref(),
        a.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("my-hover"));
    // a bad file is named
    std::fs::write(&b, "[plant]\nmass = -1.0\n").unwrap();
    let o = run(&["--config".as_ref(), b.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("plant.mass"));
}

#[test]
fn ctrl_c_stops_a_comparison_at_once_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let cfg = d.path().join("long.toml");
    // two runs of 30,000 s: about 10 s of work uninterrupted
    std::fs::write(
        &cfg,
        "preset = \"hover\"\n[sim]\nduration = 30000.0\nlog_every = 1000\n",
    )
    .unwrap();
    let out = d.path().join("out");
    let child = common::rotorsim()
        .args(["compare", "--controllers", "pd,lqr", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let t0 = std::time::Instant::now();
    common::interrupt(&child);
    let o = child.wait_with_output().unwrap();
    common::assert_exit(&o, 130);
    assert!(t0.elapsed().as_secs_f64() < 2.0, "{:?}", t0.elapsed());
    assert!(
        common::stderr(&o).contains("interrupted"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.join("compare.csv").exists());
}

#[test]
fn ctrl_c_while_the_results_sections_fly_stops_at_once_and_writes_nothing() {
    // the full matrix's single runs take seconds; its results sections fly their
    // own runs for minutes, and an interrupt there once went unheeded until they
    // had all flown and every file was written
    use std::io::{BufRead, BufReader};
    let d = tempfile::tempdir().unwrap();
    let (out, results) = (d.path().join("out"), d.path().join("r").join("results.md"));
    let mut child = common::rotorsim()
        .args(["compare", "--out"])
        .arg(&out)
        .arg("--results")
        .arg(&results)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while err.read_line(&mut line).unwrap() > 0 && !line.contains("runs done") {
        line.clear();
    }
    assert!(line.contains("runs done"), "{line}");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let t0 = std::time::Instant::now();
    common::interrupt(&child);
    let status = child.wait().unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    assert_eq!(status.code(), Some(130), "{rest}");
    assert!(t0.elapsed().as_secs_f64() < 2.0, "{:?}", t0.elapsed());
    assert!(rest.contains("interrupted: no table written"), "{rest}");
    assert!(!out.join("compare.md").exists() && !results.exists());
}
