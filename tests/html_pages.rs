//! Every HTML page the CLI writes (simulate's report.html, compare.html,
//! identify.html), rendered by headless Chromium: each page's charts are there, laid
//! out (non-zero size, charts across the page's width) and not empty (they hold drawn
//! lines). scripts/test-all.sh installs Chromium (Debian package `chromium`).
//!
//! The check runs in the page itself: a script appended to a copy of the page
//! measures every SVG after layout and writes the result into the DOM, which
//! `chromium --headless --dump-dom` prints.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn rotorsim(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args(args)
        .output()
        .expect("rotorsim runs");
    assert!(
        o.status.success(),
        "rotorsim {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn chromium() -> PathBuf {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|b| {
            let o = Command::new("sh")
                .args(["-c", &format!("command -v {b}")])
                .output()
                .ok()?;
            o.status
                .success()
                .then(|| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
        })
        .expect("headless Chromium is needed (Debian package `chromium`, installed by scripts/test-all.sh)")
}

const PROBE: &str = r#"<script>
window.addEventListener('load', () => {
  const body = document.body.getBoundingClientRect().width;
  const svgs = [...document.querySelectorAll('svg')].map(s => {
    const r = s.getBoundingClientRect();
    return {
      chart: s.classList.contains('chart'),
      w: r.width, h: r.height,
      drawn: s.querySelectorAll('polyline, path, line, circle, rect').length,
      texts: s.querySelectorAll('text').length,
    };
  });
  const out = document.createElement('pre');
  out.id = 'probe';
  out.textContent = JSON.stringify({ body, svgs });
  document.body.appendChild(out);
});
</script>"#;

/// Render `page` in headless Chromium; the probe's measurements.
fn render(page: &Path) -> Value {
    let html = std::fs::read_to_string(page).unwrap();
    let probed = page.with_extension("probe.html");
    std::fs::write(&probed, html.replace("</body>", &format!("{PROBE}</body>"))).unwrap();
    let o = Command::new("timeout")
        .arg("120")
        .arg(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--window-size=1280,900",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("file://{}", probed.display()))
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&o.stdout);
    let start = dom.find("<pre id=\"probe\">").unwrap_or_else(|| {
        panic!(
            "{}: no probe output; stderr: {}",
            page.display(),
            String::from_utf8_lossy(&o.stderr)
        )
    }) + "<pre id=\"probe\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let json = dom[start..end]
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    serde_json::from_str(&json).unwrap()
}

fn check(page: &Path, min_charts: usize) {
    let v = render(page);
    let body = v["body"].as_f64().unwrap();
    let svgs = v["svgs"].as_array().unwrap();
    let charts: Vec<&Value> = svgs.iter().filter(|s| s["chart"] == true).collect();
    assert!(
        charts.len() >= min_charts,
        "{}: {} charts, expected ≥ {min_charts}",
        page.display(),
        charts.len()
    );
    for (i, s) in svgs.iter().enumerate() {
        let (w, h) = (s["w"].as_f64().unwrap(), s["h"].as_f64().unwrap());
        assert!(
            w > 50.0 && h > 50.0,
            "{} svg {i}: {w} × {h}",
            page.display()
        );
        assert!(
            s["drawn"].as_u64().unwrap() > 5 && s["texts"].as_u64().unwrap() > 2,
            "{} svg {i} is empty: {s}",
            page.display()
        );
    }
    for (i, s) in charts.iter().enumerate() {
        let w = s["w"].as_f64().unwrap();
        assert!(
            w >= 0.95 * body,
            "{} chart {i} is {w} px wide on a {body} px page",
            page.display()
        );
    }
}

#[test]
fn every_page_renders_its_charts_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |n: &str| tmp.path().join(n);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    rotorsim(&[
        "simulate",
        "--scenario",
        "circle",
        "--duration",
        "8",
        "--out",
        &s(&d("sim")),
    ]);
    check(&d("sim").join("report.html"), 20);
    rotorsim(&[
        "compare",
        "--scenario",
        "hover",
        "--scenario",
        "seed002-attitude",
        "--controllers",
        "dual-nn-smc,pd,lqr",
        "--out",
        &s(&d("cmp")),
    ]);
    check(&d("cmp").join("compare.html"), 6);
    rotorsim(&["identify", "--out", &s(&d("id"))]);
    check(&d("id").join("identify.html"), 30);
}
