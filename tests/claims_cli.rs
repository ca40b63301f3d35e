//! `rotorsim claims`: the claim-campaign sections of a results file are written
//! with their intervals and verdicts, replaced in place on a second run, the same
//! at any thread count, and kept by `compare --results`.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn claims(results: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .arg("claims")
        .args(extra)
        .arg("--results")
        .arg(results)
        .output()
        .expect("runs")
}

fn ok(o: &Output) {
    common::assert_ok(o);
}

fn between<'a>(text: &'a str, name: &str) -> &'a str {
    let b = format!("<!-- sweep:{name}:begin -->");
    let e = format!("<!-- sweep:{name}:end -->");
    let i = text.find(&b).unwrap_or_else(|| panic!("no {b} in\n{text}"));
    let j = text.find(&e).unwrap_or_else(|| panic!("no {e}"));
    assert_eq!(text.matches(&b).count(), 1, "{name} written twice");
    &text[i..j]
}

#[test]
fn claim_sections_are_written_replaced_and_deterministic() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("results.md");
    std::fs::write(&p, "# kept\n\nhand-written text\n").unwrap();
    ok(&claims(&p, &["--samples", "2", "--threads", "1"]));
    let first = std::fs::read_to_string(&p).unwrap();
    assert!(
        first.starts_with("# kept\n\nhand-written text\n"),
        "{first}"
    );
    let q = between(&first, "seed002-quantizer");
    // 2 presets × 5 densities, each with both compensations judged against off
    assert_eq!(q.matches("\n| `seed002-").count(), 10, "{q}");
    assert!(
        q.contains("The robust term (default) against off: **"),
        "{q}"
    );
    let s0 = between(&first, "seed000-uncertainty");
    // every other registry controller is a rival of the dual-NN SMC on seed000
    assert!(s0.matches("\n| `seed000` | ").count() >= 10, "{s0}");
    assert!(s0.contains("**Verdict from the campaign: "), "{s0}");
    let s3 = between(&first, "seed003-identification");
    assert!(s3.contains("the 2 excitation/noise seeds 3–4"), "{s3}");
    assert_eq!(s3.matches("- Claim (1) under `").count(), 2, "{s3}");

    // a second run at another thread count replaces the sections with the same text
    ok(&claims(&p, &["--samples", "2", "--threads", "2"]));
    assert_eq!(std::fs::read_to_string(&p).unwrap(), first);

    // one campaign alone leaves the other section as it was
    ok(&claims(
        &p,
        &["--samples", "3", "--only", "seed003-identification"],
    ));
    let t = std::fs::read_to_string(&p).unwrap();
    assert_eq!(between(&t, "seed002-quantizer"), q);
    assert_eq!(between(&t, "seed000-uncertainty"), s0);
    assert!(between(&t, "seed003-identification").contains("the 3 excitation/noise seeds 3–5"));

    // compare --results replaces the file: with hand-written text in it, it is
    // refused and nothing changes ...
    let compare = || {
        Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .args([
                "compare",
                "--scenario",
                "hover",
                "--controllers",
                "pd",
                "--out",
            ])
            .arg(d.path().join("cmp"))
            .arg("--results")
            .arg(&p)
            .output()
            .unwrap()
    };
    let o = compare();
    assert_eq!(o.status.code(), Some(1));
    assert!(common::stderr(&o).contains("is not a results file compare wrote"));
    assert_eq!(std::fs::read_to_string(&p).unwrap(), t);
    // ... and with the sections alone it regenerates the file and keeps them
    let sections = t.strip_prefix("# kept\n\nhand-written text\n\n").unwrap();
    std::fs::write(&p, sections).unwrap();
    ok(&compare());
    let c = std::fs::read_to_string(&p).unwrap();
    assert!(c.starts_with("# Controller comparison (generated)"), "{c}");
    assert_eq!(between(&c, "seed002-quantizer"), q);
    assert_eq!(between(&c, "seed000-uncertainty"), s0);
    assert!(c.contains("<!-- sweep:seed003-identification:end -->"));
}

#[test]
fn bad_arguments_name_what_is_wrong() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("r.md");
    let o = claims(&p, &["--only", "seed004-flight"]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--only") && e.contains("seed004-flight"), "{e}");
    let o = claims(&p, &["--samples", "1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--samples"));
    assert!(!p.exists(), "nothing is written on bad input");
}

#[test]
fn sweep_and_claims_do_not_replace_each_others_section_of_one_name() {
    // the built-in sweep campaign `seed000-uncertainty` and the claim campaign of
    // that name share its markers; each refuses, before any run, the other's section
    let d = tempfile::tempdir().unwrap();
    let results = common::copy_of_committed_results(d.path());
    let before = std::fs::read_to_string(&results).unwrap();
    let o = common::rotorsim()
        .args([
            "sweep",
            "--campaign",
            "seed000-uncertainty",
            "--samples",
            "2",
            "--quiet",
        ])
        .arg("--out")
        .arg(d.path().join("out"))
        .arg("--results")
        .arg(&results)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = common::stderr(&o);
    assert!(
        err.contains("its section `seed000-uncertainty` was written by `rotorsim claims`"),
        "{err}"
    );
    assert!(!d.path().join("out").join("samples.csv").exists());
    assert_eq!(std::fs::read_to_string(&results).unwrap(), before);
    // and claims refuses a sweep section of one of its names
    let sweep_only = d.path().join("sweep.md");
    std::fs::write(
        &sweep_only,
        "<!-- sweep:seed002-quantizer:begin -->\n## Monte Carlo campaign `seed002-quantizer` (generated)\n<!-- sweep:seed002-quantizer:end -->\n",
    )
    .unwrap();
    let o = claims(
        &sweep_only,
        &["--only", "seed002-quantizer", "--samples", "2"],
    );
    assert!(!o.status.success());
    assert!(
        common::stderr(&o).contains("was written by `rotorsim sweep`"),
        "{}",
        common::stderr(&o)
    );
}
