//! A plant whose step does not return for a while (as a plant FMU's doStep that
//! hangs): the vehicle stands still, and the watchdog reports the stall once,
//! on the log and in the `control_stalls` counter, instead of saying nothing;
//! and Ctrl-C twice ends a bridge whose step never returns.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use rotorsim_bridge::{run, BridgeConfig, PlantSource};
use rotorsim_model::quadrotor::{MixOutput, QuadParams};
use rotorsim_model::{Plant, QuadPlant, StepStatus};

/// The native plant, asleep for `sleep` in its 50th step.
struct Sleepy {
    inner: QuadPlant,
    steps: u64,
    sleep: Duration,
}

impl Plant for Sleepy {
    fn state(&self) -> [f64; 12] {
        Plant::state(&self.inner)
    }
    fn advance(&mut self, cmd: &MixOutput, d: &[f64; 6], dt: f64, substeps: usize) -> StepStatus {
        self.steps += 1;
        if self.steps == 50 {
            std::thread::sleep(self.sleep);
        }
        Plant::advance(&mut self.inner, cmd, d, dt, substeps)
    }
    fn scale_params(&mut self, base: &QuadParams, mass: f64, inertia: f64, drag: f64) {
        self.inner.scale_params(base, mass, inertia, drag)
    }
    fn acceleration(&self, omega_cmd: &[f64; 4]) -> [f64; 3] {
        self.inner.acceleration(omega_cmd)
    }
    fn rotor_speeds(&self) -> [f64; 4] {
        self.inner.rotor_speeds()
    }
    fn reset(&mut self, x: &[f64; 12]) -> Result<(), String> {
        Plant::reset(&mut self.inner, x)
    }
}

/// A bridge on a link nobody listens on, flying `Sleepy`.
fn sleepy_bridge(sleep: Duration, duration: Option<f64>) -> BridgeConfig {
    BridgeConfig {
        // a link nobody listens on: the vehicle only has to tick
        remotes: vec!["127.0.0.1:9".parse().unwrap()],
        duration,
        realtime: false,
        plant: PlantSource::Imported {
            name: "sleepy".into(),
            build: Arc::new(move |setup| {
                Ok(Box::new(Sleepy {
                    inner: QuadPlant::new(setup.nominal.clone(), &[0.0; 12]),
                    steps: 0,
                    sleep,
                }) as Box<dyn Plant>)
            }),
        },
        ..BridgeConfig::default()
    }
}

#[test]
fn a_step_that_does_not_return_is_reported_once() {
    let cfg = sleepy_bridge(Duration::from_millis(2500), Some(3.5));
    let report = run(cfg, Arc::new(AtomicBool::new(false))).unwrap();
    assert_eq!(report.counters.control_stalls, 1, "{:?}", report.counters);
    // it ticked before and after the stall
    assert!(report.timing.ticks > 100, "{}", report.timing.ticks);
}

/// Set in the child process this test starts: there it is the hung bridge.
const CHILD: &str = "ROTORSIM_STALLED_BRIDGE_CHILD";

/// The first Ctrl-C cannot end a bridge whose control step sleeps for ten
/// minutes (the loop never sees it); the second exits at once with 130. The
/// bridge runs in a child process (this test binary again, this test only),
/// since the exit ends the process.
#[test]
fn ctrl_c_twice_ends_a_bridge_whose_step_does_not_return() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    use std::time::Instant;
    if std::env::var_os(CHILD).is_some() {
        let cfg = sleepy_bridge(Duration::from_secs(600), None);
        let _ = run(cfg, Arc::new(AtomicBool::new(false)));
        panic!("the hung bridge returned");
    }
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "ctrl_c_twice_ends_a_bridge_whose_step_does_not_return",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    // wait for the watchdog's report: the step has hung for 2 s
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let reported = lines
        .by_ref()
        .map_while(Result::ok)
        .any(|l| l.contains("has not returned"));
    assert!(reported, "no watchdog report");
    // SAFETY: plain libc call on our own child
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the first Ctrl-C ended a hung bridge?"
    );
    let t = Instant::now();
    // SAFETY: as above
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("the second Ctrl-C did not end the bridge in 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(130), "{status:?}");
    println!(
        "second Ctrl-C: exit 130 after {:.0} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
}
