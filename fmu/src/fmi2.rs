//! The FMI 2.0 entry points (complete common, co-simulation and Model Exchange
//! function set; Model Exchange for the models that declare it). Types from
//! `fmi-sys`.
//! Each function only names its arguments and hands them to [`crate::glue`].
#![allow(non_snake_case, clippy::missing_safety_doc)]

use fmi_sys::fmi2::*;

use crate::glue::{
    self, entry, fmu_state_fns, instance_fns, me_vector_fns, no_variable_fns, put, slice,
    slice_mut, unsupported_fns, Logger,
};

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const std::os::raw::c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const std::os::raw::c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    entry(c, "fmi2SetDebugLogging", |inst| {
        glue::set_debug_logging(
            inst,
            "fmi2SetDebugLogging",
            loggingOn != 0,
            categories,
            nCategories,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let logger = match functions.as_ref() {
        Some(f) => Logger::Fmi2 {
            cb: f.logger,
            env: f.componentEnvironment,
        },
        None => Logger::Fmi2 {
            cb: None,
            env: std::ptr::null_mut(),
        },
    };
    let me = fmuType == fmi2Type_fmi2ModelExchange;
    let refusal =
        (fmuType != fmi2Type_fmi2CoSimulation && !me).then_some("fmi2Instantiate: unknown fmuType");
    glue::instantiate(instanceName, fmuGUID, logger, loggingOn != 0, me, refusal)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    glue::free_instance(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    entry(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            "fmi2SetupExperiment",
            startTime,
            stopTimeDefined != 0,
            stopTime,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    entry(c, "fmi2EnterInitializationMode", |inst| {
        let (start, stop) = (inst.start_time, inst.stop_time);
        inst.enter_initialization("fmi2EnterInitializationMode", start, stop)
    })
}

instance_fns! { fmi2Component;
    fmi2ExitInitializationMode => exit_initialization;
    fmi2Terminate => terminate;
    fmi2Reset => reset;
}

/// fmi2GetXxx and fmi2SetXxx of one value type (FMI 2.0 §2.1.7).
macro_rules! get_set {
    ($get:ident, $set:ident, $t:ty, $codec:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            entry(c, stringify!($get), |inst| {
                glue::get_values(inst, stringify!($get), &$codec, vr, nvr, value, nvr)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            entry(c, stringify!($set), |inst| {
                glue::set_values(inst, stringify!($set), &$codec, vr, nvr, value, nvr)
            })
        }
    };
}

get_set!(fmi2GetReal, fmi2SetReal, fmi2Real, glue::REAL);
get_set!(fmi2GetInteger, fmi2SetInteger, fmi2Integer, glue::INTEGER);
get_set!(
    fmi2GetBoolean,
    fmi2SetBoolean,
    fmi2Boolean,
    glue::BOOLEAN_INT
);

no_variable_fns! { fmi2Component, "the model has no String variables";
    fmi2GetString(_value: *mut fmi2String);
    fmi2SetString(_value: *const fmi2String);
}

fmu_state_fns! { fmi2Component, fmi2FMUstate, fmi2Byte;
    fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
    fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    entry(c, "fmi2DoStep", |inst| {
        inst.do_step(
            "fmi2DoStep",
            currentCommunicationPoint,
            communicationStepSize,
        )
    })
}

/// The status queries of FMI 2.0 §4.2.3 (doStep is synchronous: only the
/// doStep status, the last successful time and "terminated" exist).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    entry(c, "fmi2GetStatus", |inst| {
        let v = if s != fmi2StatusKind_fmi2DoStepStatus {
            Err(format!(
                "fmi2GetStatus: status kind {s} is not available (doStep is synchronous)"
            ))
        } else if inst.terminated_by_model {
            Ok(fmi2Status_fmi2Discard)
        } else {
            Ok(fmi2Status_fmi2OK)
        };
        glue::status_query(inst, "fmi2GetStatus", value, v)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    entry(c, "fmi2GetRealStatus", |inst| {
        let v = if s == fmi2StatusKind_fmi2LastSuccessfulTime {
            Ok(inst.last_successful_time)
        } else {
            Err(format!(
                "fmi2GetRealStatus: status kind {s} is not a Real status"
            ))
        };
        glue::status_query(inst, "fmi2GetRealStatus", value, v)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    entry(c, "fmi2GetBooleanStatus", |inst| {
        let v = if s == fmi2StatusKind_fmi2Terminated {
            Ok(inst.terminated_by_model as fmi2Boolean)
        } else {
            Err(format!(
                "fmi2GetBooleanStatus: status kind {s} is not a Boolean status"
            ))
        };
        glue::status_query(inst, "fmi2GetBooleanStatus", value, v)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    let msg = format!("fmi2GetIntegerStatus: status kind {s} is not an Integer status");
    glue::unsupported(c, "fmi2GetIntegerStatus", &msg)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    let msg = format!("fmi2GetStringStatus: status kind {s} is not available");
    glue::unsupported(c, "fmi2GetStringStatus", &msg)
}

unsupported_fns! { fmi2Component, "doStep is synchronous; there is no pending step to cancel";
    fmi2CancelStep();
}

unsupported_fns! { fmi2Component, "not supported (canInterpolateInputs=false); inputs are held over the step";
    fmi2SetRealInputDerivatives(_vr: *const fmi2ValueReference, _nvr: usize, _order: *const fmi2Integer, _value: *const fmi2Real);
}

unsupported_fns! { fmi2Component, "not supported (maxOutputDerivativeOrder=0)";
    fmi2GetRealOutputDerivatives(_vr: *const fmi2ValueReference, _nvr: usize, _order: *const fmi2Integer, _value: *mut fmi2Real);
}

/// Directional derivatives of the state derivatives (and states) with respect
/// to the states and inputs (Model Exchange, FMI 2.0 §3.2.1).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    entry(c, F, |inst| {
        match (
            slice(vUnknown_ref, nUnknown),
            slice(vKnown_ref, nKnown),
            slice(dvKnown, nKnown),
            slice_mut(dvUnknown, nUnknown),
        ) {
            (Some(u), Some(k), Some(seed), Some(out)) => {
                inst.jacobian_product(F, u, k, seed, out, false)
            }
            _ => inst.error(&format!("{F}: NULL argument")),
        }
    })
}

// Model Exchange (FMI 2.0 §3.2).
instance_fns! { fmi2Component;
    fmi2EnterEventMode => enter_event_mode;
    fmi2EnterContinuousTimeMode => enter_continuous_time_mode;
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    entry(c, "fmi2NewDiscreteStates", |inst| {
        let (status, ev) = inst.update_discrete_states("fmi2NewDiscreteStates");
        if let Some(e) = eventInfo.as_mut() {
            e.newDiscreteStatesNeeded = 0;
            e.terminateSimulation = ev.terminate as fmi2Boolean;
            e.nominalsOfContinuousStatesChanged = 0;
            e.valuesOfContinuousStatesChanged = ev.states_changed as fmi2Boolean;
            e.nextEventTimeDefined = 0;
            e.nextEventTime = 0.0;
        }
        status
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    entry(c, "fmi2CompletedIntegratorStep", |inst| {
        let (status, event, terminate) =
            inst.completed_integrator_step("fmi2CompletedIntegratorStep");
        put(enterEventMode, event as fmi2Boolean);
        put(terminateSimulation, terminate as fmi2Boolean);
        status
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    entry(c, "fmi2SetTime", |inst| inst.set_time("fmi2SetTime", time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    entry(c, "fmi2SetContinuousStates", |inst| match slice(x, nx) {
        Some(x) => inst.set_continuous_states("fmi2SetContinuousStates", x),
        None => inst.error("fmi2SetContinuousStates: NULL argument"),
    })
}

me_vector_fns! { fmi2Component;
    fmi2GetDerivatives => |_, m| m.derivatives();
    fmi2GetEventIndicators => |_, m| m.event_indicators();
    fmi2GetContinuousStates => |_, m| m.states();
    fmi2GetNominalsOfContinuousStates => |i, _| vec![1.0; i.states.len()];
}
