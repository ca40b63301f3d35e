//! `rotorsim compare`: tables are written, complete and identical across runs.

use std::process::Command;

fn compare(dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args([
            "compare",
            "--scenario",
            "hover",
            "--scenario",
            "seed002-attitude",
            "--controllers",
            "pd,lqr,fuzzy-dsc",
            "--out",
        ])
        .arg(dir)
        .arg("--results")
        .arg(dir.join("results.md"))
        .output()
        .expect("runs")
}

#[test]
fn compare_is_complete_and_deterministic() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let oa = compare(a.path());
    assert!(
        oa.status.success(),
        "{}",
        String::from_utf8_lossy(&oa.stderr)
    );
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
fn unknown_names_are_errors() {
    let d = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args(["compare", "--controllers", "nope", "--out"])
        .arg(d.path())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown controller"));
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
    let fresh = d.path().join("results.md");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md"),
        &fresh,
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args(["compare", "--out"])
        .arg(d.path())
        .arg("--results")
        .arg(&fresh)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let committed = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap();
    let fresh = std::fs::read(&fresh).unwrap();
    if committed != fresh {
        let (c, f) = (
            String::from_utf8_lossy(&committed),
            String::from_utf8_lossy(&fresh),
        );
        let first = c
            .lines()
            .zip(f.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(c.lines().count().min(f.lines().count()));
        panic!(
            "docs/results.md is stale; first differing line {}:\n committed: {:?}\n fresh:     {:?}\n\
             regenerate with `cargo run --release -- compare --results docs/results.md`",
            first + 1,
            c.lines().nth(first),
            f.lines().nth(first)
        );
    }
}
