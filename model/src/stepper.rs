//! The one simulation loop: reference → controller → mixer and saturation →
//! actuator → plant integrator. The CLI, the FMU's doStep and the bridge's
//! real-time loop all drive [`ClosedLoop::step`] (or [`QuadPlant::advance`] for
//! the plant-only FMU). A co-simulation host that steps to arbitrary
//! communication points drives [`ClosedLoop::advance`], the same controller
//! update and plant integration split at the controller's update instants by
//! [`Split`] (docs/fmu.md, "Timing").

use serde::{Deserialize, Serialize};

use crate::controller::{ControlInput, Controller, Setpoint};
use crate::integrator::{rk4_step, substeps};
use crate::params::VarSpec;
use crate::quadrotor::{
    actuator_output, actuator_state_for, derivatives, ground_contact, inverse_mixer, ix, Actuator,
    Contact, MixOutput, QuadParams, DISTURBANCE_VARS, NX, STATE_VARS,
};

/// Outcome of a step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StepStatus {
    Ok,
    /// Touched the ground faster than `crash_speed`.
    Crashed {
        impact_speed: f64,
    },
    /// A state became NaN or infinite.
    NonFinite,
    /// A plant outside this crate (an imported plant FMU) failed the step; its
    /// [`Plant::fault`] says why.
    PlantFault,
}

impl StepStatus {
    pub fn is_ok(&self) -> bool {
        matches!(self, StepStatus::Ok)
    }
}

/// The plant alone: state, parameters and ground contact.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct QuadPlant {
    pub params: QuadParams,
    pub x: [f64; NX],
    pub on_ground: bool,
}

impl QuadPlant {
    /// Rigid-body initial state (12) with the rotors at hover speed.
    pub fn new(params: QuadParams, initial: &[f64; 12]) -> Self {
        let mut x = [0.0; NX];
        x[..12].copy_from_slice(initial);
        let act = actuator_state_for(&params, [params.hover_omega(); 4]);
        x[ix::ACT..].copy_from_slice(&act);
        QuadPlant {
            on_ground: initial[ix::Z] <= 0.0,
            params,
            x,
        }
    }

    pub fn state(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.x[i])
    }

    /// Actual rotor speeds [rad/s].
    pub fn rotor_speeds(&self) -> [f64; 4] {
        actuator_output(&self.params, &self.x)
    }

    /// Advance by `dt` in `substeps` RK4 steps, rotor-speed command and
    /// disturbance held (zero-order hold) over the interval.
    pub fn advance(
        &mut self,
        omega_cmd: &[f64; 4],
        d: &[f64; 6],
        dt: f64,
        substeps: usize,
    ) -> StepStatus {
        let p = &self.params;
        let mut x = self.x;
        if p.actuator() == Actuator::Ideal {
            x[ix::ACT..].copy_from_slice(omega_cmd);
        }
        let h = dt / substeps as f64;
        // The actuator lag (rate k towards its target, the held command) has the
        // exact solution a(s) = target + (a0 - target) e^{-k s}. RK4 uses it at its
        // stage times instead of integrating it: explicit RK4 on the lag alone is
        // unstable once k h > 2.78 (a motor faster than 0.36 ms at h = 1 ms).
        let lag = match p.actuator() {
            Actuator::Ideal => None,
            Actuator::MotorLag { tau } => Some((1.0 / tau, *omega_cmd)),
            Actuator::ThrustLag { omega_a } => Some((omega_a, omega_cmd.map(|w| w * w))),
        };
        // e^{-k s} at RK4's stage times 0, h/2 and h (`rk4_step` passes 0 + 0.5 h and
        // 0 + h), the same in every sub-step: computed once per call
        let decay = lag.map(|(k, _)| [(-k * 0.0).exp(), (-k * (0.5 * h)).exp(), (-k * h).exp()]);
        let decay_at = |s: f64, k: f64| -> f64 {
            match decay {
                Some([e0, _, _]) if s == 0.0 => e0,
                Some([_, e_half, _]) if s == 0.5 * h => e_half,
                Some([_, _, e_h]) if s == h => e_h,
                _ => (-k * s).exp(),
            }
        };
        let mut status = StepStatus::Ok;
        for _ in 0..substeps {
            let a0: [f64; 4] = std::array::from_fn(|i| x[ix::ACT + i]);
            let exact = |s: f64, k: f64, target: [f64; 4]| -> [f64; 4] {
                let e = decay_at(s, k);
                std::array::from_fn(|i| target[i] + (a0[i] - target[i]) * e)
            };
            x = rk4_step(
                |t, s| match lag {
                    None => derivatives(p, s, omega_cmd, d),
                    Some((k, target)) => {
                        let mut s = *s;
                        s[ix::ACT..].copy_from_slice(&exact(t, k, target));
                        derivatives(p, &s, omega_cmd, d)
                    }
                },
                0.0,
                &x,
                h,
            );
            if let Some((k, target)) = lag {
                x[ix::ACT..].copy_from_slice(&exact(h, k, target));
            }
            match ground_contact(p, &mut x) {
                Contact::Airborne => self.on_ground = false,
                Contact::OnGround => self.on_ground = true,
                Contact::Crashed { impact_speed } => {
                    self.on_ground = true;
                    status = StepStatus::Crashed { impact_speed };
                }
            }
        }
        if x.iter().any(|v| !v.is_finite()) {
            status = StepStatus::NonFinite;
        }
        self.x = x;
        status
    }
}

/// The plant side of [`ClosedLoop`]: what the one loop needs from a vehicle.
/// [`QuadPlant`] is the native one; a plant behind another interface (an
/// imported co-simulation FMU, in the CLI) implements it too and is flown by
/// the same loop. Static dispatch: `ClosedLoop<QuadPlant>` compiles to the
/// same code as before the trait.
pub trait Plant {
    /// The 12 rigid-body states (docs/model.md, "Quadrotor plant").
    fn state(&self) -> [f64; 12];
    /// Advance by `dt` with the update's command held (zero-order hold), the
    /// disturbance `d` too; `substeps` RK4 steps for a plant that integrates here.
    fn advance(&mut self, cmd: &MixOutput, d: &[f64; 6], dt: f64, substeps: usize) -> StepStatus;
    /// A parameter-change event: the plant's mass, inertia and drag become
    /// those of `base` times the factors (the controller is not told).
    fn scale_params(&mut self, base: &QuadParams, mass: f64, inertia: f64, drag: f64);
    /// Why the last step returned [`StepStatus::PlantFault`].
    fn fault(&self) -> Option<String> {
        None
    }
    /// Inertial acceleration [m/s², world ENU] now, under the held rotor-speed
    /// command `omega_cmd`: what an accelerometer senses, plus gravity (0 at
    /// rest on the ground).
    fn acceleration(&self, omega_cmd: &[f64; 4]) -> [f64; 3];
    /// Rotor speeds [rad/s]: the plant's own, after its actuator lag.
    fn rotor_speeds(&self) -> [f64; 4];
    /// Back at rest at the 12 states `x`, rotors stopped, parameters as they
    /// are (a vehicle restart). A plant that cannot be placed says why.
    fn reset(&mut self, x: &[f64; 12]) -> Result<(), String>;
    /// The plant's own parameters, where it exposes them (the native plant);
    /// `None` for a plant that keeps them behind its interface.
    fn params(&self) -> Option<&QuadParams> {
        None
    }
    /// See [`Plant::params`].
    fn params_mut(&mut self) -> Option<&mut QuadParams> {
        None
    }
}

/// A boxed plant is a plant: front ends that choose the plant at run time
/// (the bridge: native or an imported FMU) hold a `ClosedLoop<Box<dyn Plant>>`.
impl<P: Plant + ?Sized> Plant for Box<P> {
    #[inline]
    fn state(&self) -> [f64; 12] {
        (**self).state()
    }
    #[inline]
    fn advance(&mut self, cmd: &MixOutput, d: &[f64; 6], dt: f64, substeps: usize) -> StepStatus {
        (**self).advance(cmd, d, dt, substeps)
    }
    fn scale_params(&mut self, base: &QuadParams, mass: f64, inertia: f64, drag: f64) {
        (**self).scale_params(base, mass, inertia, drag)
    }
    fn fault(&self) -> Option<String> {
        (**self).fault()
    }
    fn acceleration(&self, omega_cmd: &[f64; 4]) -> [f64; 3] {
        (**self).acceleration(omega_cmd)
    }
    fn rotor_speeds(&self) -> [f64; 4] {
        (**self).rotor_speeds()
    }
    fn reset(&mut self, x: &[f64; 12]) -> Result<(), String> {
        (**self).reset(x)
    }
    fn params(&self) -> Option<&QuadParams> {
        (**self).params()
    }
    fn params_mut(&mut self) -> Option<&mut QuadParams> {
        (**self).params_mut()
    }
}

impl Plant for QuadPlant {
    #[inline]
    fn state(&self) -> [f64; 12] {
        QuadPlant::state(self)
    }
    #[inline]
    fn advance(&mut self, cmd: &MixOutput, d: &[f64; 6], dt: f64, substeps: usize) -> StepStatus {
        QuadPlant::advance(self, &cmd.omega, d, dt, substeps)
    }
    fn scale_params(&mut self, base: &QuadParams, mass: f64, inertia: f64, drag: f64) {
        self.params = base.scaled(mass, inertia, drag);
    }
    /// From the right-hand side (seed 000 eq. 1) at the current state.
    fn acceleration(&self, omega_cmd: &[f64; 4]) -> [f64; 3] {
        if self.on_ground {
            return [0.0; 3];
        }
        let dx = derivatives(&self.params, &self.x, omega_cmd, &[0.0; 6]);
        [dx[6], dx[7], dx[8]]
    }
    fn rotor_speeds(&self) -> [f64; 4] {
        QuadPlant::rotor_speeds(self)
    }
    fn reset(&mut self, x: &[f64; 12]) -> Result<(), String> {
        let mut p = QuadPlant::new(self.params.clone(), x);
        p.x[ix::ACT..].copy_from_slice(&actuator_state_for(&p.params, [0.0; 4]));
        *self = p;
        Ok(())
    }
    fn params(&self) -> Option<&QuadParams> {
        Some(&self.params)
    }
    fn params_mut(&mut self) -> Option<&mut QuadParams> {
        Some(&mut self.params)
    }
}

/// A point within `SNAP · control_dt + TIME_REL · |t|` of a controller update
/// instant is that instant. The first term makes a host's grid of whole control
/// periods computed in floating point (`start + n·h`, `t + h`) land on the update
/// instants and replay the fixed-step loop bit for bit; the second covers the
/// rounding a time of magnitude |t| carries (a host that sums its steps drifts
/// by about 1e-13·|t| over 10^5 steps), so that this holds at any time, up to
/// [`TOL_MAX`]·control_dt: past |t| = 10^10·control_dt (10^7 s at 1 ms) that
/// term would swallow whole periods, and a step would integrate nothing. No
/// integration piece is ever shorter than the tolerance.
pub const SNAP: f64 = 1e-9;
/// See [`SNAP`].
pub const TIME_REL: f64 = 1e-12;
/// See [`SNAP`]: the largest tolerance, as a fraction of the control period.
pub const TOL_MAX: f64 = 0.01;

/// Time of a sampled-data clock: `t0 + ticks·dt` (counted, never accumulated)
/// minus `rest`, the part of the current period not yet integrated.
#[inline]
pub fn clock_time(t0: f64, ticks: u64, dt: f64, rest: f64) -> f64 {
    let instant = t0 + ticks as f64 * dt;
    if rest == 0.0 {
        instant
    } else {
        instant - rest
    }
}

/// One piece of an interval split by [`Split`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Piece {
    /// The controller updates now (its instant `t0 + ticks·dt`).
    Update,
    /// Integrate over this length with the command held; never crosses an
    /// update instant. A whole period is exactly `dt`.
    Hold(f64),
}

/// Splits an interval of length `h` at the update instants of a controller
/// clock of period `dt`. The clock's phase is `rest`, kept by the caller between
/// intervals: the time from now to the next update instant, 0 when now is an
/// update instant whose update has not run yet (the update at a communication
/// point runs at the start of the step that leaves it, with the inputs set
/// there). Pieces come in time order: an update at every instant in
/// [now, now + h), and the holds between them.
#[derive(Clone, Copy, Debug)]
pub struct Split {
    h: f64,
    left: f64,
    dt: f64,
    tol: f64,
    /// What the holds up to the last update instant reached covered: the
    /// partial periods (the first, when the interval starts between instants)
    /// and the count of whole ones, so that `left` is `h − partial − whole·dt`,
    /// counted, not the difference of as many subtractions (a single 100 s step
    /// at 1 ms ended 1.1e-10 s short of its communication point).
    partial: f64,
    whole: u64,
}

impl Split {
    /// An interval of length `h` from time `t` on a clock of period `dt`.
    pub fn new(h: f64, dt: f64, t: f64) -> Self {
        Split {
            h,
            left: h,
            dt,
            tol: SNAP * dt + (TIME_REL * t.abs()).min(TOL_MAX * dt),
            partial: 0.0,
            whole: 0,
        }
    }

    /// The next piece, `rest` advanced past it; `None` at the end of the interval.
    #[inline]
    pub fn next(&mut self, rest: &mut f64) -> Option<Piece> {
        let tol = self.tol;
        if *rest == 0.0 {
            // at an update instant: an end within `tol` after it is the instant
            if self.left <= tol {
                return None;
            }
            *rest = self.dt;
            return Some(Piece::Update);
        }
        if self.left <= 0.0 {
            return None;
        }
        if self.left >= *rest - tol {
            // reaches the next update instant (an end within `tol` before it snaps onto it)
            let len = *rest;
            if len == self.dt {
                self.whole += 1;
            } else {
                self.partial += len;
            }
            self.left = self.h - self.partial - self.whole as f64 * self.dt;
            *rest = 0.0;
            Some(Piece::Hold(len))
        } else {
            let len = self.left;
            *rest -= len;
            self.left = 0.0;
            Some(Piece::Hold(len))
        }
    }
}

/// Where [`ClosedLoop::advance`] stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Advance {
    pub status: StepStatus,
    /// Start of the last integrated piece (the failed one if `status` is not Ok;
    /// a whole control period when the interval is one).
    pub piece_start: f64,
}

/// What happened in the last control step (for logs and FMU outputs).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct LastStep {
    /// Time at the start of the step.
    pub t: f64,
    /// State at the start of the step (the controller's measurement).
    pub state: [f64; 12],
    pub setpoint: Setpoint,
    pub disturbance: [f64; 6],
    /// Wrench the controller asked for.
    pub u_request: [f64; 4],
    /// Mixer output: rotor-speed commands, the wrench they give, saturation.
    pub mix: MixOutput,
    pub attitude_ref: [f64; 3],
}

/// A command given from outside the controller ([`ClosedLoop::step_command`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// Total thrust U1 [N] and torques U2..U4 [N·m] (seed 000 eq. 2), through the mixer.
    Wrench([f64; 4]),
    /// Rotor-speed commands [rad/s], clamped to [0, omega_max].
    RotorSpeeds([f64; 4]),
}

/// Plant + controller + mixer, stepped at the control rate.
#[derive(Clone)]
pub struct ClosedLoop<P: Plant = QuadPlant> {
    pub plant: P,
    /// The controller side's vehicle model, used by the mixer (allocation).
    pub mixer_params: QuadParams,
    pub controller: Box<dyn Controller>,
    pub control_dt: f64,
    pub substeps: usize,
    pub t0: f64,
    /// Controller updates done; the next one is at `t0 + steps·control_dt`.
    pub steps: u64,
    /// Time from the plant's time to the next update instant: 0 between whole
    /// control periods ([`ClosedLoop::step`]), in (0, control_dt) inside one
    /// ([`ClosedLoop::advance`]).
    pub rest: f64,
    pub saturated_steps: u64,
    pub last: LastStep,
    /// Optional seed 002 eq. 7 hysteresis quantizer between controller and mixer.
    pub quantizer: Option<crate::quantizer::WrenchQuantizer>,
}

impl<P: Plant> ClosedLoop<P> {
    pub fn new(
        plant: P,
        mixer_params: QuadParams,
        controller: Box<dyn Controller>,
        control_dt: f64,
        substeps: usize,
    ) -> Self {
        ClosedLoop {
            plant,
            mixer_params,
            controller,
            control_dt,
            substeps: substeps.max(1),
            t0: 0.0,
            steps: 0,
            rest: 0.0,
            saturated_steps: 0,
            last: LastStep::default(),
            quantizer: None,
        }
    }

    /// Put the seed 002 eq. 7 quantizer on the controller's output (None = off).
    pub fn with_quantizer(mut self, cfg: Option<&crate::quantizer::QuantizerConfig>) -> Self {
        self.quantizer = cfg.map(crate::quantizer::WrenchQuantizer::new);
        self
    }

    /// Current time: `t0 + steps·control_dt` (an exact multiple of the control
    /// period after `t0`) less the part of the current period still to integrate.
    #[inline]
    pub fn time(&self) -> f64 {
        clock_time(self.t0, self.steps, self.control_dt, self.rest)
    }

    /// One control period from an update instant: controller, mixer with
    /// saturation, plant.
    pub fn step(&mut self, setpoint: &Setpoint, disturbance: &[f64; 6]) -> StepStatus {
        debug_assert_eq!(self.rest, 0.0, "step starts at an update instant");
        self.update(setpoint, disturbance);
        self.plant
            .advance(&self.last.mix, disturbance, self.control_dt, self.substeps)
    }

    /// Advance by any `h` > 0, as a sampled-data system: the controller updates
    /// at each of its instants `t0 + k·control_dt` in [time, time + h), taking
    /// its set-point from `setpoint` there; between updates the command is held
    /// and the plant integrates, its RK4 sub-steps split at the update instants
    /// and never longer than a whole period's (`control_dt / substeps`). The
    /// disturbance is held over the interval. For `h` a whole number of periods
    /// from an update instant this is that many [`ClosedLoop::step`]s, bit for bit.
    /// Stops after a piece that crashed or went non-finite.
    pub fn advance(
        &mut self,
        h: f64,
        disturbance: &[f64; 6],
        mut setpoint: impl FnMut() -> Setpoint,
    ) -> Advance {
        let mut piece_start = self.time();
        let mut split = Split::new(h, self.control_dt, piece_start);
        loop {
            let from = self.time();
            match split.next(&mut self.rest) {
                None => break,
                Some(Piece::Update) => self.update(&setpoint(), disturbance),
                Some(Piece::Hold(len)) => {
                    piece_start = from;
                    let n = if len == self.control_dt {
                        self.substeps
                    } else {
                        substeps(len, self.control_dt / self.substeps as f64)
                    };
                    let status = self.plant.advance(&self.last.mix, disturbance, len, n);
                    if !status.is_ok() {
                        return Advance {
                            status,
                            piece_start,
                        };
                    }
                }
            }
        }
        Advance {
            status: StepStatus::Ok,
            piece_start,
        }
    }

    /// One control period from an update instant with the command given from
    /// outside instead of the controller's (a learning agent's action): a wrench
    /// through [quantizer and] the mixer, or rotor-speed commands clamped to
    /// [0, omega_max]; then the plant, as in [`ClosedLoop::step`].
    pub fn step_command(
        &mut self,
        command: &Command,
        setpoint: &Setpoint,
        disturbance: &[f64; 6],
    ) -> StepStatus {
        debug_assert_eq!(self.rest, 0.0, "step starts at an update instant");
        let state = self.plant.state();
        let (u, mix) = match command {
            Command::Wrench(u) => (*u, self.mix(u)),
            Command::RotorSpeeds(w) => {
                let mix = MixOutput::of_rotor_speeds(&self.mixer_params, w);
                (mix.wrench, mix)
            }
        };
        // no attitude reference: the command did not come from an attitude loop
        self.finish_update(state, setpoint, disturbance, u, mix, [f64::NAN; 3]);
        self.plant
            .advance(&self.last.mix, disturbance, self.control_dt, self.substeps)
    }

    /// Wrench request through [the quantizer and] the mixer with saturation.
    fn mix(&mut self, u: &[f64; 4]) -> MixOutput {
        match self.quantizer.as_mut() {
            Some(q) => inverse_mixer(&self.mixer_params, &q.apply(u)),
            None => inverse_mixer(&self.mixer_params, u),
        }
    }

    /// The controller update at the instant `t0 + steps·control_dt`:
    /// controller, [quantizer], mixer with saturation. Its command is held until
    /// the next update.
    fn update(&mut self, setpoint: &Setpoint, disturbance: &[f64; 6]) {
        let t = self.t0 + self.steps as f64 * self.control_dt;
        let state = self.plant.state();
        let u = self.controller.update(&ControlInput {
            t,
            dt: self.control_dt,
            setpoint,
            state: &state,
        });
        let mix = self.mix(&u);
        let attitude_ref = self.controller.attitude_reference();
        self.finish_update(state, setpoint, disturbance, u, mix, attitude_ref);
    }

    /// Record an update's command (held until the next one) and count the step.
    fn finish_update(
        &mut self,
        state: [f64; 12],
        setpoint: &Setpoint,
        disturbance: &[f64; 6],
        u: [f64; 4],
        mix: MixOutput,
        attitude_ref: [f64; 3],
    ) {
        let t = self.t0 + self.steps as f64 * self.control_dt;
        if mix.saturated {
            self.saturated_steps += 1;
        }
        self.last = LastStep {
            t,
            state,
            setpoint: *setpoint,
            disturbance: *disturbance,
            u_request: u,
            mix,
            attitude_ref,
        };
        self.steps += 1;
    }

    /// Column names of [`ClosedLoop::record`], derived from the variable tables.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = vec!["t".into()];
        c.extend(STATE_VARS.iter().map(|v| v.name.to_string()));
        c.extend(REFERENCE_VARS.iter().map(|v| v.name.to_string()));
        c.extend(CONTROL_VARS.iter().map(|v| v.name.to_string()));
        c.extend(DISTURBANCE_VARS.iter().map(|v| v.name.to_string()));
        c.extend(
            self.controller
                .signal_vars()
                .iter()
                .map(|v| v.name.to_string()),
        );
        c
    }

    /// Units, same order as [`ClosedLoop::columns`].
    pub fn units(&self) -> Vec<&'static str> {
        let mut c = vec!["s"];
        for table in [
            &STATE_VARS[..],
            REFERENCE_VARS,
            CONTROL_VARS,
            &DISTURBANCE_VARS[..],
            self.controller.signal_vars(),
        ] {
            c.extend(table.iter().map(|v| v.unit));
        }
        c
    }

    /// The last step as one row: time, state and inputs at the start of the step.
    pub fn record(&self, row: &mut Vec<f64>) {
        let l = &self.last;
        row.clear();
        row.push(l.t);
        row.extend_from_slice(&l.state);
        let sp = &l.setpoint;
        row.extend_from_slice(&sp.pos);
        row.extend_from_slice(&l.attitude_ref);
        row.extend_from_slice(&sp.vel);
        row.extend_from_slice(&l.mix.wrench);
        row.extend_from_slice(&l.u_request);
        row.extend_from_slice(&l.mix.omega);
        row.push(if l.mix.saturated { 1.0 } else { 0.0 });
        row.push(l.mix.torque_scale);
        row.extend_from_slice(&l.disturbance);
        row.extend_from_slice(self.controller.signals());
    }
}

const X_REF: VarSpec = VarSpec::signal("x_ref", "m", "Position reference x");
const Y_REF: VarSpec = VarSpec::signal("y_ref", "m", "Position reference y");
const Z_REF: VarSpec = VarSpec::signal("z_ref", "m", "Position reference z (up)");
const X_REF_DOT: VarSpec = VarSpec::signal("x_ref_dot", "m/s", "Velocity reference x");
const Y_REF_DOT: VarSpec = VarSpec::signal("y_ref_dot", "m/s", "Velocity reference y");
const Z_REF_DOT: VarSpec = VarSpec::signal("z_ref_dot", "m/s", "Velocity reference z");

/// Reference columns of the log.
pub const REFERENCE_VARS: &[VarSpec] = &[
    X_REF,
    Y_REF,
    Z_REF,
    VarSpec::signal(
        "phi_ref",
        "rad",
        "Roll reference (from the position loop, eq. 4)",
    ),
    VarSpec::signal(
        "theta_ref",
        "rad",
        "Pitch reference (from the position loop, eq. 4)",
    ),
    VarSpec::signal("psi_ref", "rad", "Yaw reference"),
    X_REF_DOT,
    Y_REF_DOT,
    Z_REF_DOT,
];

/// The set-point as signals (a [`Setpoint`] without the attitude override):
/// position and yaw, then their first and second derivatives. The co-simulation
/// models take these as inputs.
pub const SETPOINT_VARS: [VarSpec; 12] = [
    X_REF,
    Y_REF,
    Z_REF,
    VarSpec::signal("yaw_ref", "rad", "Yaw reference"),
    X_REF_DOT,
    Y_REF_DOT,
    Z_REF_DOT,
    VarSpec::signal("yaw_ref_dot", "rad/s", "Yaw-rate reference"),
    VarSpec::signal("x_ref_ddot", "m/s2", "Acceleration reference x"),
    VarSpec::signal("y_ref_ddot", "m/s2", "Acceleration reference y"),
    VarSpec::signal("z_ref_ddot", "m/s2", "Acceleration reference z"),
    VarSpec::signal("yaw_ref_ddot", "rad/s2", "Yaw-acceleration reference"),
];

/// A set-point as the values of [`SETPOINT_VARS`], in that order.
pub fn setpoint_signals(sp: &Setpoint) -> [f64; 12] {
    [
        sp.pos[0],
        sp.pos[1],
        sp.pos[2],
        sp.yaw,
        sp.vel[0],
        sp.vel[1],
        sp.vel[2],
        sp.yaw_rate,
        sp.acc[0],
        sp.acc[1],
        sp.acc[2],
        sp.yaw_acc,
    ]
}

/// The set-point given by the values of [`SETPOINT_VARS`] (no attitude override).
pub fn setpoint_from_signals(r: &[f64; 12]) -> Setpoint {
    Setpoint {
        pos: [r[0], r[1], r[2]],
        yaw: r[3],
        vel: [r[4], r[5], r[6]],
        yaw_rate: r[7],
        acc: [r[8], r[9], r[10]],
        yaw_acc: r[11],
        attitude: None,
    }
}

/// Control columns of the log.
pub const CONTROL_VARS: &[VarSpec] = &crate::signal_table![
    U1: "N", "Total thrust applied (after saturation, seed 000 eq. 2)";
    U2: "N.m", "Roll torque applied";
    U3: "N.m", "Pitch torque applied";
    U4: "N.m", "Yaw torque applied";
    U1_req: "N", "Total thrust requested by the controller";
    U2_req: "N.m", "Roll torque requested";
    U3_req: "N.m", "Pitch torque requested";
    U4_req: "N.m", "Yaw torque requested";
    omega1: "rad/s", "Rotor 1 speed command (front)";
    omega2: "rad/s", "Rotor 2 speed command (right)";
    omega3: "rad/s", "Rotor 3 speed command (rear)";
    omega4: "rad/s", "Rotor 4 speed command (left)";
    saturated: "1", "1 when the mixer clamped or scaled the request";
    torque_scale: "1", "Share of the requested torques the mixer kept";
];
