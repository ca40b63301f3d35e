//! The FMI 3.0 entry points (complete function set: co-simulation, and Model
//! Exchange for the models that declare it; Scheduled Execution, clocks and
//! co-simulation event mode log and return `fmi3Error`). Types from `fmi-sys`. Each function only names its arguments
//! and hands them to [`crate::glue`].
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use fmi_sys::fmi3::*;

use crate::glue::{
    self, entry, fmu_state_fns, instance_fns, me_vector_fns, no_variable_fns, put, slice,
    slice_mut, unsupported_fns, Logger,
};

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const std::os::raw::c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    entry(instance, "fmi3SetDebugLogging", |inst| {
        glue::set_debug_logging(
            inst,
            "fmi3SetDebugLogging",
            loggingOn,
            categories,
            nCategories,
        )
    })
}

fn logger(cb: fmi3LogMessageCallback, env: fmi3InstanceEnvironment) -> Logger {
    Logger::Fmi3 { cb, env }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    _nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let logger = logger(logMessage, instanceEnvironment);
    let refusal = eventModeUsed
        .then_some("fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)");
    glue::instantiate(
        instanceName,
        instantiationToken,
        logger,
        loggingOn,
        false,
        refusal,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    let logger = logger(logMessage, instanceEnvironment);
    glue::instantiate(
        instanceName,
        instantiationToken,
        logger,
        loggingOn,
        true,
        None,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let msg = "fmi3InstantiateScheduledExecution: Scheduled Execution is not supported (co-simulation FMU)";
    glue::refuse_instantiation(logger(logMessage, instanceEnvironment), msg)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    glue::free_instance(instance)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    entry(instance, "fmi3EnterInitializationMode", |inst| {
        let stop = stopTimeDefined.then_some(stopTime);
        inst.enter_initialization("fmi3EnterInitializationMode", startTime, stop)
    })
}

instance_fns! { fmi3Instance;
    fmi3ExitInitializationMode => exit_initialization;
    fmi3Terminate => terminate;
    fmi3Reset => reset;
}

/// fmi3GetXxx and fmi3SetXxx of one value type the models have variables of.
macro_rules! get_set {
    ($get:ident, $set:ident, $t:ty, $codec:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $t,
            nValues: usize,
        ) -> fmi3Status {
            entry(instance, stringify!($get), |inst| {
                let (vr, nvr) = (valueReferences, nValueReferences);
                glue::get_values(inst, stringify!($get), &$codec, vr, nvr, values, nValues)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $t,
            nValues: usize,
        ) -> fmi3Status {
            entry(instance, stringify!($set), |inst| {
                let (vr, nvr) = (valueReferences, nValueReferences);
                glue::set_values(inst, stringify!($set), &$codec, vr, nvr, values, nValues)
            })
        }
    };
}

get_set!(
    fmi3GetFloat64,
    fmi3SetFloat64,
    fmi3Float64,
    glue::REAL_OR_TIME
);
get_set!(fmi3GetInt32, fmi3SetInt32, fmi3Int32, glue::INTEGER);
get_set!(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean, glue::BOOLEAN);

no_variable_fns! { fmi3Instance, "the model has no variables of this type";
    fmi3GetFloat32(values: *mut fmi3Float32, nValues: usize);
    fmi3GetInt8(values: *mut fmi3Int8, nValues: usize);
    fmi3GetUInt8(values: *mut fmi3UInt8, nValues: usize);
    fmi3GetInt16(values: *mut fmi3Int16, nValues: usize);
    fmi3GetUInt16(values: *mut fmi3UInt16, nValues: usize);
    fmi3GetUInt32(values: *mut fmi3UInt32, nValues: usize);
    fmi3GetInt64(values: *mut fmi3Int64, nValues: usize);
    fmi3GetUInt64(values: *mut fmi3UInt64, nValues: usize);
    fmi3GetString(values: *mut fmi3String, nValues: usize);
    fmi3GetBinary(valueSizes: *mut usize, values: *mut fmi3Binary, nValues: usize);
    fmi3GetClock(values: *mut fmi3Clock);
    fmi3SetFloat32(values: *const fmi3Float32, nValues: usize);
    fmi3SetInt8(values: *const fmi3Int8, nValues: usize);
    fmi3SetUInt8(values: *const fmi3UInt8, nValues: usize);
    fmi3SetInt16(values: *const fmi3Int16, nValues: usize);
    fmi3SetUInt16(values: *const fmi3UInt16, nValues: usize);
    fmi3SetUInt32(values: *const fmi3UInt32, nValues: usize);
    fmi3SetInt64(values: *const fmi3Int64, nValues: usize);
    fmi3SetUInt64(values: *const fmi3UInt64, nValues: usize);
    fmi3SetString(values: *const fmi3String, nValues: usize);
    fmi3SetBinary(valueSizes: *const usize, values: *const fmi3Binary, nValues: usize);
    fmi3SetClock(values: *const fmi3Clock);
    fmi3GetIntervalDecimal(intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier);
    fmi3GetIntervalFraction(counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier);
    fmi3GetShiftDecimal(shifts: *mut fmi3Float64);
    fmi3GetShiftFraction(counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64);
    fmi3SetIntervalDecimal(intervals: *const fmi3Float64);
    fmi3SetIntervalFraction(counters: *const fmi3UInt64, resolutions: *const fmi3UInt64);
    fmi3SetShiftDecimal(shifts: *const fmi3Float64);
    fmi3SetShiftFraction(counters: *const fmi3UInt64, resolutions: *const fmi3UInt64);
}

unsupported_fns! { fmi3Instance, "not supported (the model description lists no dependencies)";
    fmi3GetNumberOfVariableDependencies(_valueReference: fmi3ValueReference, _nDependencies: *mut usize);
    fmi3GetVariableDependencies(_dependent: fmi3ValueReference, _elementIndicesOfDependent: *mut usize, _independents: *mut fmi3ValueReference, _elementIndicesOfIndependents: *mut usize, _dependencyKinds: *mut fmi3DependencyKind, _nDependencies: usize);
}

fmu_state_fns! { fmi3Instance, fmi3FMUState, fmi3Byte;
    fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState,
    fmi3SerializedFMUStateSize, fmi3SerializeFMUState, fmi3DeserializeFMUState
}

/// fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative (Model Exchange,
/// FMI 3.0 §3.2.4): `fname => adjoint`.
macro_rules! derivative_fns {
    ($( $fname:ident => $adjoint:expr ; )*) => { $(
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            unknowns: *const fmi3ValueReference,
            nUnknowns: usize,
            knowns: *const fmi3ValueReference,
            nKnowns: usize,
            seed: *const fmi3Float64,
            nSeed: usize,
            sensitivity: *mut fmi3Float64,
            nSensitivity: usize,
        ) -> fmi3Status {
            entry(instance, stringify!($fname), |inst| {
                match (
                    slice(unknowns, nUnknowns),
                    slice(knowns, nKnowns),
                    slice(seed, nSeed),
                    slice_mut(sensitivity, nSensitivity),
                ) {
                    (Some(u), Some(k), Some(s), Some(out)) => inst.jacobian_product(stringify!($fname), u, k, s, out, $adjoint),
                    _ => inst.error(concat!(stringify!($fname), ": NULL argument")),
                }
            })
        }
    )* };
}

derivative_fns! {
    fmi3GetDirectionalDerivative => false;
    fmi3GetAdjointDerivative => true;
}

unsupported_fns! { fmi3Instance, "not supported (maxOutputDerivativeOrder=0)";
    fmi3GetOutputDerivatives(_valueReferences: *const fmi3ValueReference, _nValueReferences: usize, _orders: *const fmi3Int32, _values: *mut fmi3Float64, _nValues: usize);
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    entry(instance, "fmi3DoStep", |inst| {
        let (t, h) = (currentCommunicationPoint, communicationStepSize);
        let (status, terminate) = inst.do_step_fmi3("fmi3DoStep", t, h);
        put(eventHandlingNeeded, false);
        put(terminateSimulation, terminate);
        put(earlyReturn, false);
        put(lastSuccessfulTime, inst.last_successful_time);
        status
    })
}

// Model Exchange (FMI 3.0 §3.2).
instance_fns! { fmi3Instance;
    fmi3EnterEventMode => enter_event_mode;
    fmi3EnterContinuousTimeMode => enter_continuous_time_mode;
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    entry(instance, "fmi3UpdateDiscreteStates", |inst| {
        let (status, ev) = inst.update_discrete_states("fmi3UpdateDiscreteStates");
        put(discreteStatesNeedUpdate, false);
        put(terminateSimulation, ev.terminate);
        put(nominalsOfContinuousStatesChanged, false);
        put(valuesOfContinuousStatesChanged, ev.states_changed);
        put(nextEventTimeDefined, false);
        put(nextEventTime, 0.0);
        status
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    entry(instance, "fmi3CompletedIntegratorStep", |inst| {
        let (status, event, terminate) =
            inst.completed_integrator_step("fmi3CompletedIntegratorStep");
        put(enterEventMode, event);
        put(terminateSimulation, terminate);
        status
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    entry(instance, "fmi3SetTime", |inst| {
        inst.set_time("fmi3SetTime", time)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetContinuousStates";
    entry(instance, F, |inst| {
        match slice(continuousStates, nContinuousStates) {
            Some(x) => inst.set_continuous_states(F, x),
            None => inst.error(&format!("{F}: NULL argument")),
        }
    })
}

me_vector_fns! { fmi3Instance;
    fmi3GetContinuousStateDerivatives => |_, m| m.derivatives();
    fmi3GetEventIndicators => |_, m| m.event_indicators();
    fmi3GetContinuousStates => |_, m| m.states();
    fmi3GetNominalsOfContinuousStates => |i, _| vec![1.0; i.states.len()];
}

/// fmi3GetNumberOfContinuousStates / fmi3GetNumberOfEventIndicators.
macro_rules! size_getters {
    ($( $fname:ident => $pick:expr ; )*) => { $(
        #[no_mangle]
        pub unsafe extern "C" fn $fname(instance: fmi3Instance, n: *mut usize) -> fmi3Status {
            entry(instance, stringify!($fname), |inst| match inst.me_sizes(stringify!($fname)) {
                Ok(sizes) => {
                    put(n, $pick(sizes));
                    glue::Status::Ok
                }
                Err(s) => s,
            })
        }
    )* };
}

size_getters! {
    fmi3GetNumberOfContinuousStates => |(n, _): (usize, usize)| n;
    fmi3GetNumberOfEventIndicators => |(_, m): (usize, usize)| m;
}

// Functions of interface types or modes the FMUs do not declare.
unsupported_fns! { fmi3Instance, "not supported (co-simulation without event mode, clocks or scheduled execution)";
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3EvaluateDiscreteStates();
    fmi3EnterStepMode();
    fmi3ActivateModelPartition(clockReference: fmi3ValueReference, activationTime: fmi3Float64);
}
