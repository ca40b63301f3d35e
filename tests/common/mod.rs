//! What the CLI tests share: running the `rotorsim` binary and checking how it
//! ended. Each test file includes this module (`mod common;`) and uses part of it.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// The `rotorsim` binary this test run built.
pub fn rotorsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
}

/// Its standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert that the run succeeded; the failure message is its standard error.
#[track_caller]
pub fn assert_ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// Assert that the run exited with `code`; the failure message is its standard error.
#[track_caller]
pub fn assert_exit(o: &Output, code: i32) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
}

/// Wait at most `limit` for `child` to exit; past it the child is killed and the
/// test fails with `what` ("still running 10 s after SIGTERM").
#[track_caller]
pub fn wait_at_most(
    child: &mut std::process::Child,
    limit: std::time::Duration,
    what: &str,
) -> std::process::ExitStatus {
    let t0 = std::time::Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t0.elapsed() > limit {
            child.kill().unwrap();
            panic!("{what}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// A JSON file the run wrote.
/// Send SIGINT (Ctrl-C) to a child process.
pub fn interrupt(child: &std::process::Child) {
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(st.success(), "kill -INT {}", child.id());
}

pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A copy of docs/results.md in `dir`, named results.md, for a test that
/// regenerates part of it: the sections it does not write are kept as they are.
pub fn copy_of_committed_results(dir: &Path) -> std::path::PathBuf {
    let copy = dir.join("results.md");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md"),
        &copy,
    )
    .unwrap();
    copy
}

/// Assert that `fresh`, a results file the test regenerated, is docs/results.md
/// byte for byte. On a mismatch the message names the first differing line, and
/// either the platform the committed file was made on (crash times and the errors
/// of diverging runs depend on the math library's last bits) or `regenerate`, the
/// command that writes it again.
#[track_caller]
pub fn assert_is_committed_results(fresh: &str, regenerate: &str) {
    let committed =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap();
    if committed == fresh {
        return;
    }
    let (c, f) = (committed.as_str(), fresh);
    let first = c
        .lines()
        .zip(f.lines())
        .position(|(a, b)| a != b)
        .unwrap_or(c.lines().count().min(f.lines().count()));
    let platform = |t: &str| {
        t.lines()
            .find_map(|l| l.strip_prefix("Platform: "))
            .and_then(|l| l.split(". ").next())
            .unwrap_or("")
            .to_string()
    };
    let (pc, pf) = (platform(c), platform(f));
    let (lead, hint) = if pc != pf {
        (
            "docs/results.md was generated on another platform",
            format!(
                "\nit was made on {pc}, this is {pf}: crash times and the errors of diverging \
                 runs depend on the math library's last bits (README, \"Reproducing the \
                 results\"); check it on that platform"
            ),
        )
    } else {
        (
            "docs/results.md is stale",
            format!("\nregenerate with {regenerate}"),
        )
    };
    panic!(
        "{lead}; first differing line {}:\n committed: {:?}\n fresh:     {:?}{hint}",
        first + 1,
        c.lines().nth(first),
        f.lines().nth(first)
    );
}
