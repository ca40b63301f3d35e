//! A plant whose step does not return for a while (as a plant FMU's doStep that
//! hangs): the vehicle stands still, and the watchdog reports the stall once,
//! on the log and in the `control_stalls` counter, instead of saying nothing.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use rotorsim_bridge::{run, BridgeConfig, PlantSource};
use rotorsim_model::quadrotor::{MixOutput, QuadParams};
use rotorsim_model::{Plant, QuadPlant, StepStatus};

/// The native plant, asleep for 2.5 s in its 50th step.
struct Sleepy {
    inner: QuadPlant,
    steps: u64,
}

impl Plant for Sleepy {
    fn state(&self) -> [f64; 12] {
        Plant::state(&self.inner)
    }
    fn advance(&mut self, cmd: &MixOutput, d: &[f64; 6], dt: f64, substeps: usize) -> StepStatus {
        self.steps += 1;
        if self.steps == 50 {
            std::thread::sleep(Duration::from_millis(2500));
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

#[test]
fn a_step_that_does_not_return_is_reported_once() {
    let cfg = BridgeConfig {
        // a link nobody listens on: the vehicle only has to tick
        remotes: vec!["127.0.0.1:9".parse().unwrap()],
        duration: Some(3.5),
        realtime: false,
        plant: PlantSource::Imported {
            name: "sleepy".into(),
            build: Arc::new(|setup| {
                Ok(Box::new(Sleepy {
                    inner: QuadPlant::new(setup.nominal.clone(), &[0.0; 12]),
                    steps: 0,
                }) as Box<dyn Plant>)
            }),
        },
        ..BridgeConfig::default()
    };
    let report = run(cfg, Arc::new(AtomicBool::new(false))).unwrap();
    assert_eq!(report.counters.control_stalls, 1, "{:?}", report.counters);
    // it ticked before and after the stall
    assert!(report.timing.ticks > 100, "{}", report.timing.ticks);
}
