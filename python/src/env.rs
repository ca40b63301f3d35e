//! The core of the Gymnasium environments (`rotorsim/gym.py`): N vehicles, each
//! a scenario stepped by the model's runner with the agent's command in place
//! of the controller (`ScenarioSim::step_command`), and a registry controller
//! callable from Python (the scripted baselines).
//!
//! Observation (20 values): the 12 states of seed 000 eq. 1 (x, y, z, phi,
//! theta, psi, their rates) and the reference error: position (3), yaw
//! (wrapped), velocity (3), yaw rate. Reward per step:
//! `-(|e_pos| + 0.1 |e_vel| + 0.1 |e_yaw|)`, and `CRASH_REWARD` on the step
//! that terminates. Terminated: a ground impact, a non-finite state, a position
//! error above `max_position_error` or a tilt above `max_tilt`. Truncated: the
//! scenario's duration reached. A vehicle that ended is reset on the next
//! `step` (Gymnasium's next-step autoreset), its action ignored.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rotorsim_model::campaign::Sampler;
use rotorsim_model::controller::{self, wrap_angle, ControlInput, Controller, ControllerContext};
use rotorsim_model::params::Num;
use rotorsim_model::scenario::{Scenario, ScenarioSim};
use rotorsim_model::stepper::{setpoint_from_signals, setpoint_signals, Command, StepStatus};

use crate::{guarded, value_error};

/// The most environments one vector holds: 2^20 of them take about 4 GB, and
/// a larger count would fail to allocate, which aborts the process instead of
/// raising.
const MAX_ENVS: usize = 1 << 20;

/// Values in an observation.
pub const OBS_DIM: usize = 20;
/// Reward of the step that terminates an episode.
pub const CRASH_REWARD: f64 = -100.0;
/// From this many vehicles on, a step runs them on every core.
const PARALLEL_FROM: usize = 64;

#[derive(Clone, Copy, PartialEq)]
enum Action {
    /// Normalized rotor speeds in [-1, 1]: omega = (a + 1)/2 · omega_max.
    Rotor,
    /// U1 [N], U2..U4 [N·m] through the mixer.
    Wrench,
}

/// A scenario runner holds its controller (`Send`, not `Sync`); Python classes
/// must be `Sync`, so each runner sits in a mutex, reached without locking
/// (`get_mut`) from every `&mut self` method.
struct Vehicle {
    sim: Mutex<ScenarioSim>,
    steps: u64,
    /// The episode ended: the next step resets it.
    ended: bool,
}

fn bad(msg: String) -> PyErr {
    PyValueError::new_err(msg)
}

/// The components of `init_noise`: name, unit and the largest half-width. An
/// attitude offset past half a turn only wraps round; the others are bounded
/// so that a draw stays a number the integrator can take.
const INIT_NOISE_LIMITS: [(&str, &str, f64); 4] = [
    ("position", "m", 1e6),
    ("attitude", "rad", std::f64::consts::PI),
    ("velocity", "m/s", 1e6),
    ("rates", "rad/s", 1e6),
];

/// Draws of a campaign's samples at a reset, one after the other invalid, before
/// the reset gives up (a campaign whose samples are almost all invalid).
const MAX_INVALID_DRAWS: usize = 1000;

/// N vehicles on one scenario (optionally drawn from a campaign at each reset).
#[pyclass(module = "rotorsim._native")]
pub struct EnvCore {
    base: Scenario,
    sampler: Option<Sampler>,
    action: Action,
    /// Half-widths of the uniform initial-state draw: position [m], attitude
    /// [rad], velocity [m/s], rates [rad/s].
    init_noise: [f64; 4],
    max_position_error: f64,
    max_tilt: f64,
    /// Each vehicle's draws of initial states and campaign samples: its own
    /// stream, so that a vehicle's episodes do not depend on when the others
    /// end, and a vehicle seeded alone flies as a single environment so seeded.
    rngs: Vec<ChaCha8Rng>,
    vehicles: Vec<Vehicle>,
    /// The pool that steps [`PARALLEL_FROM`] or more vehicles, with the id of
    /// the process that built it. A child of `os.fork()` has none of its
    /// parent's threads (rayon's global pool then waits for ever on workers
    /// that are not there), so the child builds its own.
    pool: Option<(u32, rayon::ThreadPool)>,
}

/// `n` streams of one seed: stream i for vehicle i.
fn streams(seed: u64, n: usize) -> Vec<ChaCha8Rng> {
    (0..n)
        .map(|i| {
            let mut r = ChaCha8Rng::seed_from_u64(seed);
            r.set_stream(i as u64);
            r
        })
        .collect()
}

impl EnvCore {
    /// Builds the pool in a process that has none of its own yet.
    fn ensure_pool(&mut self) -> PyResult<()> {
        let pid = std::process::id();
        if !matches!(&self.pool, Some((p, _)) if *p == pid) {
            let built = rayon::ThreadPoolBuilder::new()
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("no worker threads: {e}")))?;
            // a parent's pool is not dropped in a child: its drop would signal
            // threads that do not exist in this process
            if let Some(old) = self.pool.replace((pid, built)) {
                std::mem::forget(old);
            }
        }
        Ok(())
    }

    fn draw(&mut self, i: usize) -> anyhow::Result<ScenarioSim> {
        let rng = &mut self.rngs[i];
        let mut s = match &self.sampler {
            Some(sm) => {
                // one of the campaign's samples, as a sweep of it runs them; an
                // invalid one (a draw the scenario refuses, which a sweep counts
                // apart and does not fly) is drawn again
                let mut tries = 0;
                let mut x = loop {
                    let k = rng.gen_range(0..sm.campaign.samples);
                    match sm.sample(k) {
                        Ok(x) => break x.scenario,
                        Err(e) if tries + 1 >= MAX_INVALID_DRAWS => {
                            anyhow::bail!(
                                "campaign: {MAX_INVALID_DRAWS} draws in a row were invalid \
                                 samples, the last sample {k}: {e}"
                            )
                        }
                        Err(_) => tries += 1,
                    }
                };
                x.controller = self.base.controller.clone();
                x
            }
            None => self.base.clone(),
        };
        let [np, na, nv, nr] = self.init_noise;
        let mut u = |a: f64| {
            if a > 0.0 {
                rng.gen_range(-a..=a)
            } else {
                0.0
            }
        };
        for i in 0..3 {
            s.sim.initial_position[i] += u(np);
            s.sim.initial_attitude[i] += u(na);
            s.sim.initial_velocity[i] += u(nv);
            s.sim.initial_rates[i] += u(nr);
        }
        s.sim.initial_position[2] = s.sim.initial_position[2].max(0.0);
        s.build().map_err(|e| anyhow::anyhow!("{e}"))
    }

    fn reset_vehicle(&mut self, i: usize) -> anyhow::Result<()> {
        let sim = self.draw(i)?;
        self.vehicles[i] = Vehicle {
            sim: Mutex::new(sim),
            steps: 0,
            ended: false,
        };
        Ok(())
    }

    fn command(&self, a: &[f64]) -> Command {
        match self.action {
            Action::Wrench => Command::Wrench([a[0], a[1], a[2], a[3]]),
            Action::Rotor => {
                let w = self.base.plant.omega_max;
                Command::RotorSpeeds(std::array::from_fn(|i| {
                    (a[i].clamp(-1.0, 1.0) + 1.0) * 0.5 * w
                }))
            }
        }
    }
}

/// Observation of one vehicle into `out` (OBS_DIM values).
fn observe(sim: &ScenarioSim, out: &mut [f64]) {
    let x = sim.closed_loop.plant.state();
    let sp = sim.setpoint_at(sim.closed_loop.time());
    out[..12].copy_from_slice(&x);
    for i in 0..3 {
        out[12 + i] = x[i] - sp.pos[i];
        out[16 + i] = x[6 + i] - sp.vel[i];
    }
    out[15] = wrap_angle(x[5] - sp.yaw);
    out[19] = x[11] - sp.yaw_rate;
}

/// One step of one vehicle: (reward, terminated, truncated).
fn step_vehicle(
    v: &mut Vehicle,
    cmd: &Command,
    max_pos: f64,
    max_tilt: f64,
    out: &mut [f64],
) -> (f64, bool, bool) {
    let sim = v.sim.get_mut().unwrap_or_else(|p| p.into_inner());
    let status = sim.step_command(cmd);
    v.steps += 1;
    observe(sim, out);
    let e_pos = (out[12] * out[12] + out[13] * out[13] + out[14] * out[14]).sqrt();
    let e_vel = (out[16] * out[16] + out[17] * out[17] + out[18] * out[18]).sqrt();
    let failed = !matches!(status, StepStatus::Ok)
        || out.iter().any(|v| !v.is_finite())
        || e_pos > max_pos
        || out[3].abs() > max_tilt
        || out[4].abs() > max_tilt;
    let truncated = !failed && sim.done();
    v.ended = failed || truncated;
    let reward = if failed {
        CRASH_REWARD
    } else {
        -(e_pos + 0.1 * e_vel + 0.1 * out[15].abs())
    };
    (reward, failed, truncated)
}

#[pymethods]
impl EnvCore {
    #[new]
    #[pyo3(signature = (scenario, overrides, n, action, campaign, init_noise, max_position_error, max_tilt, seed))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
        n: usize,
        action: &str,
        campaign: Option<&str>,
        init_noise: [f64; 4],
        max_position_error: f64,
        max_tilt: f64,
        seed: u64,
    ) -> PyResult<Self> {
        guarded(|| {
            let base = crate::value::scenario(scenario, overrides)?.map_err(value_error)?;
            // the observation, the reward and Controller.update carry the
            // position and yaw errors: an attitude task's roll and pitch
            // references would be dropped, and it would fly a position hold
            if matches!(
                base.reference,
                rotorsim_model::reference::Reference::Attitude { .. }
            ) {
                return Err(bad(format!(
                    "scenario: `{}` is an attitude task (its reference sets roll and pitch and \
                     leaves x and y free); an environment observes and rewards position and yaw \
                     errors only, so it would fly a position hold. rotorsim.simulate flies it",
                    base.name
                )));
            }
            let action = match action {
                "rotor" => Action::Rotor,
                "wrench" => Action::Wrench,
                other => {
                    return Err(bad(format!(
                        "action: expected 'rotor' or 'wrench', got {other:?}"
                    )))
                }
            };
            if n == 0 {
                return Err(bad("num_envs: must be >= 1".into()));
            }
            if n > MAX_ENVS {
                return Err(bad(format!(
                    "num_envs: at most {MAX_ENVS} (each environment holds a whole simulation, \
                     about 4 kB), got {n}"
                )));
            }
            for ((name, unit, max), v) in INIT_NOISE_LIMITS.iter().zip(init_noise) {
                if !(v.is_finite() && (0.0..=*max).contains(&v)) {
                    return Err(bad(format!(
                        "init_noise.{name}: must be in [0, {}] {unit}, got {}",
                        Num(*max),
                        Num(v)
                    )));
                }
            }
            if !(max_position_error.is_finite() && max_position_error > 0.0) {
                return Err(bad(format!(
                    "max_position_error: must be finite and > 0, got {}",
                    Num(max_position_error)
                )));
            }
            if !(max_tilt.is_finite() && max_tilt > 0.0) {
                return Err(bad(format!(
                    "max_tilt: must be finite and > 0, got {}",
                    Num(max_tilt)
                )));
            }
            let sampler = match campaign {
                None => None,
                Some(src) => {
                    let (text, dir) = rotorsim::sweep::campaign_text(src).map_err(value_error)?;
                    let _ = dir;
                    let c = rotorsim_model::campaign::Campaign::from_toml(&text)
                        .map_err(|e| value_error(anyhow::anyhow!("{src}: {e}")))?;
                    Some(c.prepare(&base).map_err(|e| {
                        value_error(anyhow::anyhow!("{src} on this environment's scenario: {e}"))
                    })?)
                }
            };
            let first = base
                .build()
                .map_err(|e| value_error(anyhow::anyhow!("{e}")))?;
            let mut vehicles = Vec::new();
            vehicles
                .try_reserve_exact(n)
                .map_err(|_| bad(format!("num_envs: not enough memory for {n} environments")))?;
            vehicles.extend((0..n).map(|_| Vehicle {
                sim: Mutex::new(first.clone()),
                steps: 0,
                ended: true,
            }));
            Ok(EnvCore {
                base,
                sampler,
                action,
                init_noise,
                max_position_error,
                max_tilt,
                rngs: streams(seed, n),
                vehicles,
                pool: None,
            })
        })
    }

    /// Number of vehicles.
    #[getter]
    fn num_envs(&self) -> usize {
        self.vehicles.len()
    }

    /// Control period = one environment step [s].
    #[getter]
    fn control_dt(&self) -> f64 {
        self.base.sim.control_dt
    }

    /// Steps in a full episode (the scenario's duration).
    #[getter]
    fn max_steps(&self) -> u64 {
        self.base.sim.total_steps()
    }

    /// The scenario every episode starts from, as TOML.
    #[getter]
    fn scenario_toml(&self) -> String {
        self.base.to_toml()
    }

    /// (low, high) of the action space.
    fn action_bounds(&self) -> ([f64; 4], [f64; 4]) {
        let p = &self.base.plant;
        match self.action {
            Action::Rotor => ([-1.0; 4], [1.0; 4]),
            Action::Wrench => {
                let w2 = p.omega_max * p.omega_max;
                let u1 = 4.0 * p.kp * w2;
                let roll = 2.0 * p.arm_length * p.kp * w2;
                let yaw = 2.0 * p.kd * w2;
                ([0.0, -roll, -roll, -yaw], [u1, roll, roll, yaw])
            }
        }
    }

    /// Reseed the draws of initial states and campaign samples: vehicle i
    /// draws from stream i of `seed` (vehicle 0's is the seed's first stream,
    /// which a single environment draws from).
    fn seed(&mut self, seed: u64) {
        self.rngs = streams(seed, self.vehicles.len());
    }

    /// Reseed each vehicle's draws with its own seed, as [`seed`](Self::seed)
    /// seeds a single environment.
    fn seed_each(&mut self, seeds: Vec<u64>) -> PyResult<()> {
        if seeds.len() != self.vehicles.len() {
            return Err(PyValueError::new_err(format!(
                "seed: {} seeds for {} environments",
                seeds.len(),
                self.vehicles.len()
            )));
        }
        self.rngs = seeds.into_iter().map(ChaCha8Rng::seed_from_u64).collect();
        Ok(())
    }

    /// Reset every vehicle; the observations (n × 20).
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(|| {
            let n = self.vehicles.len();
            let mut obs = Array2::<f64>::zeros((n, OBS_DIM));
            for i in 0..n {
                self.reset_vehicle(i).map_err(value_error)?;
                let sim = self.vehicles[i]
                    .sim
                    .get_mut()
                    .unwrap_or_else(|p| p.into_inner());
                observe(sim, obs.row_mut(i).as_slice_mut().expect("row"));
            }
            Ok(obs.into_pyarray(py))
        })
    }

    /// One step of every vehicle with its action row (n × 4); (observations,
    /// rewards, terminated, truncated). Vehicles whose episode ended are reset
    /// instead (reward 0, flags false).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        guarded(|| {
            let a = actions.as_array();
            let n = self.vehicles.len();
            if a.shape() != [n, 4] {
                return Err(bad(format!(
                    "actions: expected shape ({n}, 4), got {:?}",
                    a.shape()
                )));
            }
            if let Some(((i, j), v)) = a.indexed_iter().find(|(_, v)| !v.is_finite()) {
                return Err(bad(format!(
                    "actions[{i}, {j}]: must be finite, got {}",
                    Num(*v)
                )));
            }
            let cmds: Vec<Command> = a
                .rows()
                .into_iter()
                .map(|r| self.command(&[r[0], r[1], r[2], r[3]]))
                .collect();
            let mut obs = Array2::<f64>::zeros((n, OBS_DIM));
            let mut rew = Array1::<f64>::zeros(n);
            let mut term = Array1::<bool>::from_elem(n, false);
            let mut trunc = Array1::<bool>::from_elem(n, false);
            let fresh: Vec<bool> = self.vehicles.iter().map(|v| v.ended).collect();
            for (i, _) in fresh.iter().enumerate().filter(|(_, f)| **f) {
                self.reset_vehicle(i).map_err(value_error)?;
            }
            let (mp, mt) = (self.max_position_error, self.max_tilt);
            let one = |(((v, o), c), fresh): (((&mut Vehicle, &mut [f64]), &Command), &bool)| {
                if *fresh {
                    observe(v.sim.get_mut().unwrap_or_else(|p| p.into_inner()), o);
                    (0.0, false, false)
                } else {
                    step_vehicle(v, c, mp, mt, o)
                }
            };
            let rows = obs.as_slice_mut().expect("contiguous");
            let results: Vec<(f64, bool, bool)> = if n >= PARALLEL_FROM {
                self.ensure_pool()?;
                let (pool, vehicles) = (&self.pool.as_ref().expect("built").1, &mut self.vehicles);
                py.detach(|| {
                    pool.install(|| {
                        vehicles
                            .par_iter_mut()
                            .zip(rows.par_chunks_mut(OBS_DIM))
                            .zip(cmds.par_iter())
                            .zip(fresh.par_iter())
                            .map(one)
                            .collect()
                    })
                })
            } else {
                self.vehicles
                    .iter_mut()
                    .zip(rows.chunks_mut(OBS_DIM))
                    .zip(cmds.iter())
                    .zip(fresh.iter())
                    .map(one)
                    .collect()
            };
            for (i, (r, te, tr)) in results.into_iter().enumerate() {
                rew[i] = r;
                term[i] = te;
                trunc[i] = tr;
            }
            Ok((
                obs.into_pyarray(py),
                rew.into_pyarray(py),
                term.into_pyarray(py),
                trunc.into_pyarray(py),
            ))
        })
    }

    /// Time of vehicle i [s].
    fn time(&self, i: usize) -> PyResult<f64> {
        self.with_sim(i, |s| s.closed_loop.time())
    }

    /// The set-point of vehicle i now: x, y, z, yaw, their rates and accelerations
    /// (12 values, the order of the trace's reference columns).
    fn setpoint<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let r = self.with_sim(i, |s| {
            setpoint_signals(&s.setpoint_at(s.closed_loop.time()))
        })?;
        Ok(PyArray1::from_slice(py, &r))
    }

    /// Rotor speeds of vehicle i [rad/s].
    fn rotor_speeds<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let w = self.with_sim(i, |s| s.closed_loop.plant.rotor_speeds())?;
        Ok(PyArray1::from_slice(py, &w))
    }
}

impl EnvCore {
    fn with_sim<T>(&self, i: usize, f: impl FnOnce(&ScenarioSim) -> T) -> PyResult<T> {
        let v = self
            .vehicles
            .get(i)
            .ok_or_else(|| bad(format!("vehicle {i}: there are {}", self.vehicles.len())))?;
        let sim = v.sim.lock().unwrap_or_else(|p| p.into_inner());
        Ok(f(&sim))
    }
}

/// A registry controller on its own, for scripted policies: `update(t, state,
/// setpoint)` gives U1..U4 as the closed loop would request them.
#[pyclass(module = "rotorsim._native")]
pub struct ControllerCore {
    /// In a mutex for `Sync` (see [`Vehicle`]), reached with `get_mut`.
    ctrl: Mutex<Box<dyn Controller>>,
    control_dt: f64,
}

#[pymethods]
impl ControllerCore {
    #[new]
    #[pyo3(signature = (name, scenario=None, overrides=None))]
    fn new(
        name: &str,
        scenario: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        guarded(|| {
            let mut s = crate::value::scenario(scenario, overrides)?.map_err(value_error)?;
            s.controller.name = name.to_string();
            s.validate()
                .map_err(|e| value_error(anyhow::anyhow!("{e}")))?;
            let ctx = ControllerContext {
                nominal: s.nominal().clone(),
                control_dt: s.sim.control_dt,
                seed: s.sim.seed,
            };
            let ctrl = controller::build(&s.controller, &ctx)
                .map_err(|e| value_error(anyhow::anyhow!("{e}")))?;
            Ok(ControllerCore {
                ctrl: Mutex::new(ctrl),
                control_dt: s.sim.control_dt,
            })
        })
    }

    /// The controller's command (U1 [N], U2..U4 [N·m]) at time t for the 12
    /// states and the 12 set-point values.
    fn update(
        &mut self,
        t: f64,
        state: PyReadonlyArray1<'_, f64>,
        setpoint: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<[f64; 4]> {
        guarded(|| {
            let x: [f64; 12] = state
                .as_slice()
                .ok()
                .and_then(|s| s.try_into().ok())
                .ok_or_else(|| {
                    bad(format!(
                        "state: expected 12 contiguous values, shape (12,), got shape ({},)",
                        state.as_array().len()
                    ))
                })?;
            let r: [f64; 12] = setpoint
                .as_slice()
                .ok()
                .and_then(|s| s.try_into().ok())
                .ok_or_else(|| {
                    bad(format!(
                        "setpoint: expected 12 contiguous values, shape (12,), got shape ({},)",
                        setpoint.as_array().len()
                    ))
                })?;
            if !t.is_finite() {
                return Err(bad(format!("t: must be finite, got {}", Num(t))));
            }
            for (name, v) in [("state", &x), ("setpoint", &r)] {
                if let Some((i, v)) = v.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(bad(format!("{name}[{i}]: must be finite, got {}", Num(*v))));
                }
            }
            let sp = setpoint_from_signals(&r);
            let ctrl = self.ctrl.get_mut().unwrap_or_else(|p| p.into_inner());
            let u = ctrl.update(&ControlInput {
                t,
                dt: self.control_dt,
                setpoint: &sp,
                state: &x,
            });
            // A non-finite command is no command: say so rather than hand it over
            // (an adaptive law that met such a state keeps non-finite weights
            // until reset, so every later command would be NaN too).
            if u.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "the controller's command at t = {} is not finite ({u:?}): the state \
                     is beyond what it can act on; call reset() before using it again",
                    Num(t)
                )));
            }
            Ok(u)
        })
    }

    /// Back to the controller's initial state.
    fn reset(&mut self) {
        self.ctrl
            .get_mut()
            .unwrap_or_else(|p| p.into_inner())
            .init();
    }

    /// Registry name.
    #[getter]
    fn name(&self) -> &'static str {
        self.ctrl.lock().unwrap_or_else(|p| p.into_inner()).name()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<EnvCore>()?;
    m.add_class::<ControllerCore>()?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("MAX_ENVS", MAX_ENVS)?;
    m.add("CRASH_REWARD", CRASH_REWARD)?;
    Ok(())
}
