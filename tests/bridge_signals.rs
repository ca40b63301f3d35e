//! `rotorsim bridge --count N` (PX4's multi-vehicle scheme, one process) stops
//! every vehicle on one SIGTERM or SIGINT and exits 0 (a second signal, while it
//! stops, exits at once with 128 + its number: `bridge/tests/stalled_plant.rs`).
//! A fleet of three once exited 143 on the first SIGTERM, under load: one
//! vehicle's stop flag, set in reaction to the signal, was read by another
//! vehicle's handler during the same delivery.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{rotorsim, wait_at_most};

/// PX4 instance numbers far from the ports other tests use (14540-14599,
/// 18570-18599): instance `FIRST + n` binds 14580 + that and 18570 + that.
const FIRST: u8 = 120;

/// Start a fleet of `count` and wait until every vehicle has bound its links.
/// Returns the child and the channel of its remaining stderr lines.
fn start_fleet(count: u8) -> (Child, mpsc::Receiver<String>) {
    let mut child = rotorsim()
        .args([
            "bridge",
            "--instance",
            &FIRST.to_string(),
            "--count",
            &count.to_string(),
            "--no-realtime",
            "--speed",
            "4",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let err = BufReader::new(child.stderr.take().unwrap());
    std::thread::spawn(move || {
        for line in err.lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    // two links per vehicle
    let mut links = 0;
    let t0 = Instant::now();
    while links < 2 * count as usize {
        let line = rx
            .recv_timeout(Duration::from_secs(10).saturating_sub(t0.elapsed()))
            .expect("the fleet did not bind its links in 10 s");
        links += line.contains("-> udp") as usize;
    }
    // let every vehicle tick a while (its signal action is installed before its links)
    std::thread::sleep(Duration::from_millis(300));
    (child, rx)
}

fn kill(child: &Child, signal: &str) {
    assert!(std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success());
}

/// Wait (at most 15 s) for the exit: (code, the stderr lines after the start).
fn wait(mut child: Child, rx: mpsc::Receiver<String>) -> (i32, Vec<String>) {
    let status = wait_at_most(
        &mut child,
        Duration::from_secs(15),
        "the fleet still runs 15 s after the signal",
    );
    let lines = rx.iter().collect();
    (status.code().expect("an exit code, not a signal"), lines)
}

#[test]
fn one_signal_stops_every_vehicle_of_a_fleet_and_exits_0() {
    // several rounds and a larger fleet: the old fault depended on the order in
    // which the vehicles' handlers were installed
    for (round, signal) in ["TERM", "INT", "TERM", "INT"].into_iter().enumerate() {
        let count = 3 + 2 * round as u8;
        let (child, rx) = start_fleet(count);
        kill(&child, signal);
        let (code, lines) = wait(child, rx);
        let stopped = lines.iter().filter(|l| l.contains("stopped after")).count();
        assert_eq!(
            (code, stopped),
            (0, count as usize),
            "SIG{signal} to a fleet of {count}: {lines:#?}"
        );
    }
}
