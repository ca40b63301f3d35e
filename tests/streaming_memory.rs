//! `simulate` streams its trace: peak memory does not grow with the duration.
//!
//! This test has its own test binary on purpose. A child started with vfork
//! (as `std::process::Command` does) is charged, at its exec, with the peak RSS
//! of the parent's address space, so other tests of the same binary that hold
//! large traces in memory would inflate the figure read here.

mod common;

use std::process::Stdio;

use common::{read_json, rotorsim};

/// Run the binary to the end and return its exit code and peak resident set
/// size in kB, read from the kernel's accounting of that child (wait4).
#[allow(clippy::zombie_processes)] // reaped by wait4, not by Child::wait
fn run_with_peak_rss(args: &[&str]) -> (i32, i64) {
    let child = rotorsim()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("rotorsim starts");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 fills it for our own child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4: {}", std::io::Error::last_os_error());
    assert!(libc::WIFEXITED(status), "rotorsim did not exit normally");
    (libc::WEXITSTATUS(status), usage.ru_maxrss)
}

#[test]
fn peak_memory_does_not_grow_with_the_duration() {
    let dir = tempfile::tempdir().unwrap();
    // one row in 50 keeps the files small; the trace is still streamed
    let cfg = dir.path().join("hover.toml");
    std::fs::write(&cfg, "preset = \"hover\"\n[sim]\nlog_every = 50\n").unwrap();
    let cfg = cfg.to_str().unwrap().to_string();
    let mut peaks = Vec::new();
    for duration in ["600", "3600"] {
        let out = dir.path().join(duration);
        let (code, kb) = run_with_peak_rss(&[
            "simulate",
            "--config",
            &cfg,
            "--duration",
            duration,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "hover {duration} s");
        let m = read_json(&out.join("metrics.json"));
        assert_eq!(m["t_end"].as_f64(), Some(duration.parse().unwrap()));
        peaks.push(kb);
    }
    let grow_mb = (peaks[1] - peaks[0]) as f64 / 1024.0;
    eprintln!(
        "peak RSS: 600 s {} kB, 3600 s {} kB ({grow_mb:+.1} MB)",
        peaks[0], peaks[1]
    );
    assert!(
        grow_mb.abs() < 20.0,
        "peak RSS 600 s {} kB vs 3600 s {} kB",
        peaks[0],
        peaks[1]
    );
}
