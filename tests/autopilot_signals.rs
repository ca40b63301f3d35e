//! `rotorsim px4-sim` and `rotorsim ardupilot-sim` end on SIGINT or SIGTERM, as
//! a session with a real autopilot usually does, and still print their summary
//! with the counters (they printed nothing: the summary came only at
//! `--duration`, and ardupilot-sim's default is to run until stopped).

mod common;

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Child, Stdio};
use std::time::Duration;

use common::{rotorsim, wait_at_most};

/// A loopback port free now (the OS picks it).
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Start `sim` on `port` and wait for its "listening on" line.
fn start(sim: &str, port: u16) -> Child {
    let mut child = rotorsim()
        .args([sim, "--port", &port.to_string(), "--no-sensor-noise"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(line.contains("listening on"), "{sim}: {line}");
    // keep draining stderr so that the child never blocks on it
    std::thread::spawn(move || for _ in err.lines() {});
    child
}

/// Send `signal` and wait (at most 10 s) for the exit: (code, stdout).
fn stop(mut child: Child, signal: &str) -> (i32, serde_json::Value) {
    let pid = child.id().to_string();
    assert!(std::process::Command::new("kill")
        .args([&format!("-{signal}"), &pid])
        .status()
        .unwrap()
        .success());
    let status = wait_at_most(
        &mut child,
        Duration::from_secs(10),
        &format!("still running 10 s after SIG{signal}"),
    );
    let mut out = String::new();
    std::io::Read::read_to_string(&mut child.stdout.take().unwrap(), &mut out).unwrap();
    let summary = serde_json::from_str(out.trim())
        .unwrap_or_else(|e| panic!("no JSON summary on stdout ({e}): {out:?}"));
    (status.code().expect("an exit code"), summary)
}

#[test]
fn ardupilot_sim_prints_its_counters_when_stopped() {
    let port = free_port();
    let child = start("ardupilot-sim", port);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    // three servo frames (magic 18458, 400 Hz, 16 PWM values), one of them
    // sent twice, and one packet with a bad magic
    let packet = |magic: u16, count: u32| {
        let mut b = Vec::new();
        b.extend_from_slice(&magic.to_le_bytes());
        b.extend_from_slice(&400u16.to_le_bytes());
        b.extend_from_slice(&count.to_le_bytes());
        for _ in 0..16 {
            b.extend_from_slice(&1000u16.to_le_bytes());
        }
        b
    };
    let mut buf = [0u8; 4096];
    for count in [1, 2, 2, 3] {
        sock.send_to(&packet(18458, count), ("127.0.0.1", port))
            .unwrap();
        let (n, _) = sock.recv_from(&mut buf).expect("a JSON reply");
        assert!(
            buf[..n].starts_with(b"\n{\"timestamp\"") && buf[..n].ends_with(b"}\n"),
            "{:?}",
            &buf[..n.min(40)]
        );
    }
    sock.send_to(&packet(1234, 4), ("127.0.0.1", port)).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let (code, summary) = stop(child, "TERM");
    assert_eq!(code, 143, "{summary}");
    let stats = &summary["stats"];
    assert_eq!(stats["duplicates"], 1, "{summary}");
    assert_eq!(stats["bad_magic"], 1, "{summary}");
    assert!(summary["sim_time_s"].as_f64().unwrap() > 0.0, "{summary}");
}

#[test]
fn px4_sim_prints_its_summary_when_stopped_before_px4_connects() {
    let child = start("px4-sim", free_port());
    std::thread::sleep(Duration::from_millis(200));
    let (code, summary) = stop(child, "INT");
    assert_eq!(code, 130, "{summary}");
    assert_eq!(summary["sim_time_s"], 0.0, "{summary}");
    assert!(summary["stats"].is_object(), "{summary}");
}
