//! `simulate` streams its trace: the online metrics equal the batch metrics of
//! the written trace, and SIGINT or a crash leaves a complete trace and a
//! metrics.json saying why. (Peak memory: tests/streaming_memory.rs.)

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use rotorsim_model::metrics::{self, Trace};

use common::{read_json, rotorsim};

/// A scenario file: `preset`, then extra TOML lines.
fn config(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn read_trace(path: &Path) -> Trace {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let columns: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut tr = Trace::new(columns);
    for (i, line) in lines.enumerate() {
        let row: Vec<f64> = line
            .split(',')
            .map(|v| {
                v.parse()
                    .unwrap_or_else(|_| panic!("row {}: bad value {v:?}", i + 1))
            })
            .collect();
        assert_eq!(row.len(), tr.ncols(), "row {} is incomplete", i + 1);
        tr.push(&row);
    }
    tr
}

/// The metrics that `simulate` computed online are the batch metrics of the
/// trace it wrote, to the last bit (the JSON texts are equal).
#[test]
fn online_metrics_equal_the_batch_metrics_of_the_written_trace() {
    let dir = tempfile::tempdir().unwrap();
    let crash = config(
        dir.path(),
        "crash.toml",
        "preset = \"hover\"\n[controller]\nname = \"pd\"\n[sim]\nduration = 10.0\nlog_every = 7\n\
         initial_position = [0.0, 0.0, 3.0]\ninitial_velocity = [0.0, 0.0, -15.0]\n",
    );
    let cases: Vec<(Vec<&str>, i32)> = vec![
        (vec![], 0),
        (vec!["--scenario", "figure8", "--controller", "pd"], 0),
        (vec!["--config", &crash], 2),
    ];
    for (i, (args, code)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("case{i}"));
        let o = rotorsim()
            .arg("simulate")
            .arg("--out")
            .arg(&out)
            .args(args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(*code), "{args:?}");
        let summary = read_json(&out.join("metrics.json"));
        let trace = read_trace(&out.join("trace.csv"));
        let scenario = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
        let s = rotorsim_model::Scenario::from_toml(&scenario).unwrap();
        let batch = metrics::compute(&trace, s.sim.metrics_start).expect("metrics");
        let want = serde_json::to_string_pretty(&batch)
            .unwrap()
            .replace('\n', "\n  ");
        let text = std::fs::read_to_string(out.join("metrics.json")).unwrap();
        assert!(
            text.contains(&format!("\"metrics\": {want}")),
            "{args:?}: online metrics differ from the batch metrics:\n{text}\n--- batch ---\n{want}"
        );
        if *code == 2 {
            assert!(summary["status"].as_str().unwrap().starts_with("crashed"));
            assert_eq!(summary["stopped_reason"], "vehicle crashed");
            let last_t = trace.row(trace.nrows() - 1)[0];
            assert_eq!(summary["last_row_t"].as_f64(), Some(last_t));
        } else {
            assert!(summary.get("stopped_reason").is_none());
        }
    }
}

#[test]
fn sigint_leaves_a_complete_trace_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(
        dir.path(),
        "long.toml",
        "preset = \"hover\"\n[sim]\nduration = 100000.0\nlog_every = 100\n",
    );
    let out = dir.path().join("out");
    let child = rotorsim()
        .args(["simulate", "--config", &cfg, "--json", "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: signalling our own child process.
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) },
        0
    );
    let o = child.wait_with_output().unwrap();
    common::assert_exit(&o, 130);
    let m = read_json(&out.join("metrics.json"));
    assert_eq!(m["status"], "interrupted");
    assert_eq!(m["stopped_reason"], "SIGINT (Ctrl-C)");
    let t_end = m["t_end"].as_f64().unwrap();
    assert!(t_end > 0.0 && t_end < 100000.0, "t_end {t_end}");
    let trace = read_trace(&out.join("trace.csv"));
    let steps = m["steps"].as_u64().unwrap();
    // every 100th step is logged, from step 0
    assert_eq!(trace.nrows() as u64, steps.div_ceil(100));
    let last_t = trace.row(trace.nrows() - 1)[0];
    assert_eq!(m["last_row_t"].as_f64(), Some(last_t));
    assert!(m["metrics"]["position_rmse"].as_f64().unwrap().is_finite());
    // stdout got the same summary
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed["status"], "interrupted");
}

/// A trace that cannot be written stops the run at once; metrics.json says why
/// and the exit code is 1.
#[test]
fn a_failing_trace_write_stops_the_run_and_is_reported() {
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full; skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink("/dev/full", dir.path().join("trace.csv")).unwrap();
    let o = rotorsim()
        .args(["simulate", "--scenario", "hover", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("trace.csv"), "{err}");
    let m = read_json(&dir.path().join("metrics.json"));
    assert_eq!(m["status"], "failed");
    assert!(
        m["stopped_reason"].as_str().unwrap().contains("trace.csv"),
        "{m}"
    );
    assert!(m["steps"].as_u64().unwrap() < 20_000, "stopped early");
}
