//! The repository is self-contained: every `docs/model.md#section` reference in the
//! code and the docs names a heading of docs/model.md, and nothing points to a
//! document outside the repository (a `../shared` path or a "SPEC §n" section).

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// Files that still carry "SPEC §n" references because they are being edited
/// elsewhere at the same time; each is to be converted with the mapping of the
/// docs/model.md sections, then removed from this list.
const PENDING: &[&str] = &[
    "model/src/controller/dual_nn_smc.rs",
    "model/src/controller/parts/robust_adaptive.rs",
    "model/src/controller/parts/position_loop.rs",
    "model/src/controller/parts/lyapunov.rs",
    // generated from the dual-NN SMC's gain table
    "docs/results.md",
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// GitHub's heading anchor: lower case, spaces to '-', other punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

fn tracked_text_files() -> Vec<(String, String)> {
    let out = Command::new("git")
        .args(["ls-files", "--cached", "--others", "--exclude-standard"])
        .current_dir(root())
        .output()
        .expect("git runs");
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter(|f| !f.starts_with("target/"))
        .filter_map(|f| {
            let text = std::fs::read_to_string(root().join(f)).ok()?;
            Some((f.to_string(), text))
        })
        .collect()
}

#[test]
fn model_md_references_name_existing_sections() {
    let model = std::fs::read_to_string(root().join("docs/model.md")).unwrap();
    let anchors: BTreeSet<String> = model
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| anchor(l.trim_start_matches('#')))
        .collect();
    let mut bad = Vec::new();
    let mut seen = 0;
    for (file, text) in tracked_text_files() {
        if file == "tests/docs_links.rs" {
            continue;
        }
        for (i, _) in text.match_indices("model.md#") {
            let rest = &text[i + "model.md#".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_')
                .collect();
            seen += 1;
            if !anchors.contains(&name) {
                bad.push(format!("{file}: model.md#{name}"));
            }
        }
    }
    assert!(seen > 50, "only {seen} references to docs/model.md found");
    assert!(bad.is_empty(), "references to missing sections: {bad:#?}");
}

#[test]
fn nothing_points_outside_the_repository() {
    let mut bad = Vec::new();
    for (file, text) in tracked_text_files() {
        if file == "tests/docs_links.rs" {
            continue;
        }
        for (n, line) in text.lines().enumerate() {
            let outside = line.contains("../shared") || line.contains("SPEC.md");
            let spec = line.contains("SPEC §") || line.contains("SPEC:");
            if outside || (spec && !PENDING.contains(&file.as_str())) {
                bad.push(format!("{file}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "references outside the repository: {bad:#?}"
    );
}
