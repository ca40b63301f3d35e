//! The generic FMI glue: one instance type, one state machine, one logger, used
//! by both the FMI 2.0 and the FMI 3.0 entry points. It drives any
//! [`CosimModel`] and knows nothing about quadrotors.
//!
//! * this file: the instance, its state machine (the union of the FMI 2.0 and
//!   3.0 co-simulation state machines), logging, get/set by value reference,
//!   the experiment times and `doStep`;
//! * [`entry`]: the C side shared by every entry point of both versions (panic
//!   guard, pointer checks, instantiation, value-reference loops, unsupported
//!   functions);
//! * [`state`]: FMU state snapshots and their serialisation;
//! * [`me`]: Model Exchange (event and continuous-time modes, states,
//!   derivatives, event indicators, directional and adjoint derivatives).

use std::ffi::{c_void, CStr, CString};

use rotorsim_model::cosim::{Causality, CosimModel, Kind, StepResult, Variability, MODELS};
use rotorsim_model::params::Num;

mod entry;
mod me;
mod state;

pub use entry::*;
pub use me::*;
pub use state::*;

/// FMI status, common to both versions (same numeric codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// Instance state (union of the FMI 2.0 and 3.0 co-simulation and Model
/// Exchange state machines).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// After an unrecoverable error (a panic): only get, reset and free.
    Error,
    /// Model Exchange: event mode (also right after initialisation).
    Event,
    /// Model Exchange: continuous-time mode (the host integrates).
    Continuous,
}

impl Mode {
    /// Every mode, in declaration order (a mode's index is its position here).
    pub const ALL: [Mode; 7] = [
        Mode::Instantiated,
        Mode::Initialization,
        Mode::Step,
        Mode::Terminated,
        Mode::Error,
        Mode::Event,
        Mode::Continuous,
    ];
}

/// The log categories, declared once with the model tables.
pub use rotorsim_model::cosim::LOG_CATEGORIES;

/// The host's logger, as it was passed at instantiation.
#[derive(Clone, Copy)]
pub enum Logger {
    Fmi2 {
        cb: fmi_sys::fmi2::fmi2CallbackLogger,
        env: *mut c_void,
    },
    Fmi3 {
        cb: fmi_sys::fmi3::fmi3LogMessageCallback,
        env: *mut c_void,
    },
}

/// One FMU instance. Everything an instance needs lives here: no global state.
pub struct Instance {
    pub model: Box<dyn CosimModel>,
    pub name: CString,
    logger: Logger,
    logging_on: bool,
    categories: Vec<bool>,
    pub mode: Mode,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub terminated_by_model: bool,
    pub last_successful_time: f64,
    /// Instantiated for Model Exchange (else co-simulation).
    pub me: bool,
    /// The model's warnings as last reported: a step logs only those that are
    /// new (an input changed the plant), not the same ones at every step.
    pub warned: Vec<String>,
}

fn cstr<'a>(p: *const std::ffi::c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the FMI standard requires NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// Log through a logger without an instance (failed instantiation).
pub fn log_with(logger: &Logger, name: &CStr, status: Status, category: &str, msg: &str) {
    let cat = CString::new(category).unwrap_or_default();
    let msg = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the callbacks come from the host and take NUL-terminated strings.
    unsafe {
        match *logger {
            Logger::Fmi2 { cb: Some(f), env } => f(
                env,
                name.as_ptr(),
                status as fmi_sys::fmi2::fmi2Status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            ),
            Logger::Fmi3 { cb: Some(f), env } => f(
                env,
                status as fmi_sys::fmi3::fmi3Status,
                cat.as_ptr(),
                msg.as_ptr(),
            ),
            _ => {}
        }
    }
}

impl Instance {
    /// Create the model whose token (GUID / instantiationToken) is `token`.
    pub fn new(
        name: *const std::ffi::c_char,
        token: *const std::ffi::c_char,
        logger: Logger,
        logging_on: bool,
        me: bool,
    ) -> Option<Box<Instance>> {
        let name_s = cstr(name).unwrap_or("");
        let cname = CString::new(name_s).unwrap_or_default();
        let Some(token) = cstr(token) else {
            log_with(
                &logger,
                &cname,
                Status::Error,
                "logStatusError",
                "the GUID / instantiationToken is missing",
            );
            return None;
        };
        let refuse = |msg: &str| {
            log_with(&logger, &cname, Status::Error, "logStatusError", msg);
            None
        };
        for entry in MODELS {
            let model = (entry.create)();
            if model.info().token() == token {
                if me && model.info().me.is_none() {
                    return refuse(&format!(
                        "{} has no Model Exchange interface (co-simulation only)",
                        entry.name
                    ));
                }
                let inst = Box::new(Instance {
                    model,
                    name: cname,
                    logger,
                    logging_on,
                    categories: vec![true; LOG_CATEGORIES.len()],
                    mode: Mode::Instantiated,
                    start_time: 0.0,
                    stop_time: None,
                    terminated_by_model: false,
                    last_successful_time: 0.0,
                    me,
                    warned: Vec::new(),
                });
                inst.log(
                    Status::Ok,
                    "logEvents",
                    &format!("instantiated {} ({token})", entry.name),
                );
                return Some(inst);
            }
        }
        let known: Vec<String> = MODELS
            .iter()
            .map(|m| format!("{} {}", m.name, ((m.info)()).token()))
            .collect();
        refuse(&format!(
            "GUID / instantiationToken `{token}` matches none of this binary's models ({})",
            known.join(", ")
        ))
    }

    /// Errors, discards and fatals are always logged; the rest when logging is on.
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        let always = status >= Status::Discard;
        let enabled = self.logging_on
            && LOG_CATEGORIES
                .iter()
                .position(|(c, _)| *c == category)
                .map(|i| self.categories[i] || self.categories[LOG_CATEGORIES.len() - 1])
                .unwrap_or(true);
        if always || enabled {
            log_with(&self.logger, &self.name, status, category, msg);
        }
    }

    pub fn error(&self, msg: &str) -> Status {
        self.log(Status::Error, "logStatusError", msg);
        Status::Error
    }

    pub fn set_debug_logging(
        &mut self,
        on: bool,
        categories: &[*const std::ffi::c_char],
    ) -> Status {
        self.logging_on = on;
        if categories.is_empty() {
            self.categories.iter_mut().for_each(|c| *c = true);
            return Status::Ok;
        }
        self.categories.iter_mut().for_each(|c| *c = false);
        for &c in categories {
            let name = cstr(c).unwrap_or("");
            match LOG_CATEGORIES.iter().position(|(n, _)| *n == name) {
                Some(i) => self.categories[i] = true,
                None => {
                    return self.error(&format!("setDebugLogging: unknown log category `{name}`"))
                }
            }
        }
        Status::Ok
    }

    /// The state-machine check every call makes.
    pub fn allowed(&self, func: &str, modes: &[Mode]) -> Result<(), Status> {
        if modes.contains(&self.mode) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{func}: illegal call sequence (the instance is in {:?} mode)",
                self.mode
            )))
        }
    }

    /// Index of the variable with value reference `vr` and type `kind`.
    fn index(&self, vr: u32, kind: Kind) -> Result<usize, String> {
        let vars = &self.model.info().vars;
        let i = (vr as usize).wrapping_sub(1);
        match vars.get(i) {
            Some(v) if v.kind == kind => Ok(i),
            Some(v) => {
                // "an Integer", "a Real"
                let a = |k: Kind| match format!("{k:?}").starts_with(['A', 'E', 'I', 'O', 'U']) {
                    true => format!("an {k:?}"),
                    false => format!("a {k:?}"),
                };
                Err(format!(
                    "value reference {vr} (`{}`) is {}, not {}",
                    v.name,
                    a(v.kind),
                    a(kind)
                ))
            }
            None => Err(format!("invalid value reference {vr}")),
        }
    }

    /// Get values; `time_vr0` lets FMI 3.0 read the independent variable (vr 0).
    pub fn get<T>(
        &self,
        func: &str,
        vrs: &[u32],
        kind: Kind,
        out: &mut [T],
        conv: impl Fn(f64) -> T,
        time_vr0: bool,
    ) -> Status {
        // readable in every mode (after an error too), but for FMI 2.0 not
        // before initialisation: its state machine has no get in Instantiated
        // (FMI 2.0 §2.2.1, §4.2.4), while FMI 3.0's reads start values there
        let modes = match self.logger {
            Logger::Fmi2 { .. } => &Mode::ALL[1..],
            Logger::Fmi3 { .. } => &Mode::ALL[..],
        };
        debug_assert_eq!(Mode::ALL[0], Mode::Instantiated);
        if let Err(s) = self.allowed(func, modes) {
            return s;
        }
        if out.len() != vrs.len() {
            return self.error(&format!(
                "{func}: {} values for {} value references",
                out.len(),
                vrs.len()
            ));
        }
        for (k, &vr) in vrs.iter().enumerate() {
            if time_vr0 && vr == 0 && kind == Kind::Real {
                out[k] = conv(self.model.time());
                continue;
            }
            match self.index(vr, kind) {
                Ok(i) => out[k] = conv(self.model.get(i)),
                Err(e) => return self.error(&format!("{func}: {e}")),
            }
        }
        Status::Ok
    }

    pub fn set(
        &mut self,
        func: &str,
        vrs: &[u32],
        kind: Kind,
        values: impl Fn(usize) -> f64,
    ) -> Status {
        if let Err(s) = self.allowed(
            func,
            &[
                Mode::Instantiated,
                Mode::Initialization,
                Mode::Step,
                Mode::Event,
                Mode::Continuous,
            ],
        ) {
            return s;
        }
        for (k, &vr) in vrs.iter().enumerate() {
            let i = match self.index(vr, kind) {
                Ok(i) => i,
                Err(e) => return self.error(&format!("{func}: {e}")),
            };
            let var = &self.model.info().vars[i];
            let settable = match (var.causality, var.variability, self.mode) {
                (Causality::Output | Causality::Local, _, _) => false,
                (_, _, Mode::Instantiated | Mode::Initialization) => true,
                (Causality::Input, _, Mode::Step | Mode::Event | Mode::Continuous) => true,
                (Causality::Parameter, Variability::Tunable, Mode::Step | Mode::Event) => true,
                _ => false,
            };
            if !settable {
                let what = match var.causality {
                    Causality::Output => "an output".to_string(),
                    Causality::Local => "computed".to_string(),
                    _ => format!("a {:?} {:?}", var.variability, var.causality).to_lowercase(),
                };
                let msg = format!(
                    "{func}: `{}` (vr {vr}) is {what} and cannot be set in {:?} mode",
                    var.name, self.mode
                );
                return self.error(&msg);
            }
            if let Err(e) = self.model.set(i, values(k)) {
                return self.error(&format!("{func}: {e}"));
            }
        }
        Status::Ok
    }

    /// fmi2SetupExperiment (FMI 2.0 §2.1.6): the experiment's start and stop
    /// times, checked again when initialisation is entered.
    pub fn setup_experiment(
        &mut self,
        func: &str,
        start: f64,
        stop_defined: bool,
        stop: f64,
    ) -> Status {
        if let Err(s) = self.allowed(func, &[Mode::Instantiated]) {
            return s;
        }
        if !start.is_finite() || (stop_defined && (stop.is_nan() || stop < start)) {
            return self.error(&format!("{func}: invalid start {start} / stop {stop}"));
        }
        self.start_time = start;
        self.stop_time = stop_defined.then_some(stop);
        Status::Ok
    }

    pub fn enter_initialization(&mut self, func: &str, start: f64, stop: Option<f64>) -> Status {
        if let Err(s) = self.allowed(func, &[Mode::Instantiated]) {
            return s;
        }
        if !start.is_finite() || stop.is_some_and(|t| t.is_nan() || t < start) {
            return self.error(&format!(
                "{func}: invalid experiment start {start} / stop {stop:?}"
            ));
        }
        self.start_time = start;
        self.stop_time = stop;
        self.mode = Mode::Initialization;
        Status::Ok
    }

    pub fn exit_initialization(&mut self, func: &str) -> Status {
        if let Err(s) = self.allowed(func, &[Mode::Initialization]) {
            return s;
        }
        let checked = self.model.initialize(self.start_time).and_then(|()| {
            match (self.me, self.model.continuous()) {
                (true, Some(c)) => c.check(),
                (true, None) => Err("the model has no Model Exchange interface".into()),
                (false, _) => Ok(()),
            }
        });
        match checked {
            Ok(()) => {
                self.mode = if self.me { Mode::Event } else { Mode::Step };
                self.terminated_by_model = false;
                self.last_successful_time = self.start_time;
                self.log(
                    Status::Ok,
                    "logEvents",
                    &format!("initialised at t = {}", self.start_time),
                );
                self.warned.clear();
                self.report_new_warnings(|| func.to_string())
            }
            Err(e) => self.error(&format!("{func}: {e}")),
        }
    }

    /// Log the model's warnings that were not in its last report, each under
    /// `logStatusWarning`: `Warning` when there is one, else `Ok`.
    /// `context` (the call, and the time) is formatted only when there is one:
    /// this runs at every step.
    pub(super) fn report_new_warnings(&mut self, context: impl Fn() -> String) -> Status {
        let now = self.model.warnings();
        if now == self.warned {
            return Status::Ok;
        }
        let mut status = Status::Ok;
        for w in now.iter().filter(|w| !self.warned.contains(w)) {
            self.log(
                Status::Warning,
                "logStatusWarning",
                &format!("{}: {w}", context()),
            );
            status = Status::Warning;
        }
        self.warned = now;
        status
    }

    /// One communication step. `Discard` when the model terminated.
    pub fn do_step(&mut self, func: &str, t: f64, h: f64) -> Status {
        if self.me {
            return self.error(&format!(
                "{func}: the instance is a Model Exchange instance (no doStep)"
            ));
        }
        if let Err(s) = self.allowed(func, &[Mode::Step]) {
            return s;
        }
        if self.terminated_by_model {
            return self.error(&format!(
                "{func}: the model terminated at t = {}; call terminate or reset",
                self.last_successful_time
            ));
        }
        if h <= 0.0 || !h.is_finite() {
            return self.error(&format!(
                "{func}: communication step size must be > 0, got {}",
                Num(h)
            ));
        }
        let now = self.model.time();
        let tol = 1e-9 * now.abs().max(1.0);
        if !t.is_finite() || (t - now).abs() > tol {
            return self.error(&format!(
                "{func}: currentCommunicationPoint = {t} but the FMU is at t = {now}"
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return self.error(&format!(
                    "{func}: the step to {} goes beyond the stop time {stop}",
                    t + h
                ));
            }
        }
        match self.model.step(h) {
            Ok(StepResult::Ok) => {
                self.last_successful_time = self.model.time();
                let t = self.last_successful_time;
                self.report_new_warnings(|| format!("{func} to t = {t}"))
            }
            Ok(StepResult::Terminated {
                reason,
                last_successful_time,
            }) => {
                self.terminated_by_model = true;
                self.last_successful_time = last_successful_time;
                self.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!("{func}: simulation terminated: {reason}"),
                );
                Status::Discard
            }
            Err(e) => self.error(&format!("{func}: {e}")),
        }
    }

    /// fmi3DoStep (FMI 3.0 §4, co-simulation): the model ending the run is
    /// reported through `terminateSimulation` (the `bool`) with `fmi3OK`, not as
    /// `Discard` as in FMI 2.0.
    pub fn do_step_fmi3(&mut self, func: &str, t: f64, h: f64) -> (Status, bool) {
        match self.do_step(func, t, h) {
            Status::Discard => (Status::Ok, true),
            other => (other, false),
        }
    }

    pub fn terminate(&mut self, func: &str) -> Status {
        if let Err(s) = self.allowed(
            func,
            &[
                Mode::Initialization,
                Mode::Step,
                Mode::Event,
                Mode::Continuous,
            ],
        ) {
            return s;
        }
        self.mode = Mode::Terminated;
        self.log(Status::Ok, "logEvents", "terminated");
        Status::Ok
    }

    pub fn reset(&mut self, func: &str) -> Status {
        self.model.reset();
        self.mode = Mode::Instantiated;
        self.start_time = 0.0;
        self.stop_time = None;
        self.terminated_by_model = false;
        self.last_successful_time = 0.0;
        self.warned.clear();
        self.log(Status::Ok, "logEvents", &format!("{func}: reset"));
        Status::Ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guard_turns_a_panic_into_the_error_status() {
        let r = guard(None, "test", Status::Error, |_| -> Status {
            panic!("boom")
        });
        assert_eq!(r, Status::Error);
        let mut inst = Instance::new(
            c"inst".as_ptr(),
            CString::new((MODELS[0].info)().token()).unwrap().as_ptr(),
            Logger::Fmi3 {
                cb: None,
                env: std::ptr::null_mut(),
            },
            false,
            false,
        )
        .expect("instance");
        let r = guard(Some(&mut inst), "test", Status::Fatal, |_| -> Status {
            panic!("boom")
        });
        assert_eq!(r, Status::Fatal);
        assert_eq!(inst.mode, Mode::Error);
        // after the panic only get/reset/free are allowed
        assert_eq!(inst.do_step("doStep", 0.0, 1e-3), Status::Error);
        assert_eq!(inst.reset("fmi3Reset"), Status::Ok);
        assert_eq!(inst.mode, Mode::Instantiated);
    }

    /// FMI 2.0 has no get before initialisation (its state machine, §4.2.4);
    /// FMI 3.0 reads start values in Instantiated.
    #[test]
    fn fmi2_refuses_a_get_before_initialisation() {
        use rotorsim_model::cosim::CosimVar;
        let token = CString::new((MODELS[1].info)().token()).unwrap();
        for (logger, expected) in [
            (
                Logger::Fmi2 {
                    cb: None,
                    env: std::ptr::null_mut(),
                },
                Status::Error,
            ),
            (
                Logger::Fmi3 {
                    cb: None,
                    env: std::ptr::null_mut(),
                },
                Status::Ok,
            ),
        ] {
            let inst = Instance::new(c"inst".as_ptr(), token.as_ptr(), logger, false, false)
                .expect("instance");
            let vars = &inst.model.info().vars;
            let vr = CosimVar::vr(vars.iter().position(|v| v.kind == Kind::Real).unwrap());
            let mut out = [0.0];
            let got = inst.get("getReal", &[vr], Kind::Real, &mut out, |v| v, false);
            assert_eq!(got, expected);
        }
    }
}
