//! The layout's size limits (ARCHITECTURE.md, "Invariants"): no source file
//! outside the tests holds more than 800 lines of code that is not a test, and no
//! module of the bridge's vehicle more than 600. A file that grows past them is
//! split by concern, as `src/identify/` was.

use std::path::Path;
use std::process::Command;

const SOURCE_LIMIT: usize = 800;
const VEHICLE_LIMIT: usize = 600;

/// The lines of `text` outside its `#[cfg(test)] mod … { … }` blocks.
fn lines_outside_tests(text: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let (mut count, mut i) = (0, 0);
    while i < lines.len() {
        let opens_tests = lines[i].trim() == "#[cfg(test)]"
            && lines
                .get(i + 1)
                .is_some_and(|l| l.trim_start().starts_with("mod ") && l.trim_end().ends_with('{'));
        if opens_tests {
            let mut depth = 0i64;
            i += 1;
            while i < lines.len() {
                depth +=
                    lines[i].matches('{').count() as i64 - lines[i].matches('}').count() as i64;
                i += 1;
                if depth == 0 {
                    break;
                }
            }
            continue;
        }
        count += 1;
        i += 1;
    }
    count
}

#[test]
fn no_source_file_outgrows_its_limit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("git")
        .args([
            "ls-files",
            "--cached",
            "--others",
            "--exclude-standard",
            "*.rs",
        ])
        .current_dir(root)
        .output()
        .expect("git runs");
    assert!(out.status.success());
    let mut over = Vec::new();
    for f in String::from_utf8(out.stdout).unwrap().lines() {
        let is_test =
            f.split('/').any(|p| p == "tests" || p == "benches") || f.ends_with("tests.rs");
        if is_test {
            continue;
        }
        let limit = if f.starts_with("bridge/src/vehicle/") {
            VEHICLE_LIMIT
        } else {
            SOURCE_LIMIT
        };
        let n = lines_outside_tests(&std::fs::read_to_string(root.join(f)).unwrap());
        if n > limit {
            over.push(format!("{f}: {n} lines (limit {limit})"));
        }
    }
    assert!(over.is_empty(), "split by concern: {over:#?}");
}

#[test]
fn test_modules_are_not_counted() {
    let text =
        "fn a() {}\n#[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {\n    }\n}\nfn b() {}\n";
    assert_eq!(lines_outside_tests(text), 2);
}
