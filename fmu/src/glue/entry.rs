//! The C side of the glue: what every `extern "C"` entry point of both FMI
//! versions does around the instance: the panic guard, the NULL and length
//! checks of pointer arguments, instantiation and freeing, the value-reference
//! loops, and the bodies of the functions the FMUs do not support. The
//! version files only spell out the signatures.

use std::ffi::{c_char, c_uint, c_void};

use rotorsim_model::cosim::Kind;

use super::{log_with, Instance, Logger, Mode, Status};

/// Run an entry point body, turning a panic into an error status: no panic
/// crosses the C ABI.
pub fn guard<R>(
    inst: Option<&mut Instance>,
    func: &str,
    fail: R,
    body: impl FnOnce(Option<&mut Instance>) -> R,
) -> R {
    let ptr = inst.map(|i| i as *mut Instance);
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: the pointer came from a live &mut just above.
        body(ptr.map(|p| unsafe { &mut *p }))
    }));
    match r {
        Ok(v) => v,
        Err(payload) => {
            let what = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            if let Some(p) = ptr {
                // SAFETY: as above; the body has returned (unwound).
                let inst = unsafe { &mut *p };
                inst.mode = Mode::Error;
                inst.log(
                    Status::Fatal,
                    "logStatusFatal",
                    &format!("{func}: internal error: {what}"),
                );
            }
            fail
        }
    }
}

/// Borrow the instance behind an FMI component pointer.
///
/// # Safety
/// `c` must be null or a pointer returned by this library's instantiate and not
/// yet freed.
pub unsafe fn instance<'a>(c: *mut c_void) -> Option<&'a mut Instance> {
    (c as *mut Instance).as_mut()
}

/// A slice from an FMI (pointer, length) pair; null with length 0 is empty.
///
/// # Safety
/// `p` must point to `n` valid elements when `n > 0`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

/// # Safety
/// As [`slice`], mutable.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

/// Run the body of an entry point on the instance behind the handle `c`
/// (`fmi2Component` / `fmi3Instance`) inside [`guard`]: a NULL handle and a
/// panic give the error status. Returns the status code (the same numbers in
/// `fmi2Status` and `fmi3Status`).
///
/// # Safety
/// As [`instance`].
pub unsafe fn entry(
    c: *mut c_void,
    func: &str,
    body: impl FnOnce(&mut Instance) -> Status,
) -> c_uint {
    let status = match instance(c) {
        None => Status::Error,
        Some(i) => guard(Some(i), func, Status::Error, |i| body(i.expect("instance"))),
    };
    status as c_uint
}

/// An entry point the FMU does not support: logs `msg`, returns the error
/// status.
///
/// # Safety
/// As [`instance`].
pub unsafe fn unsupported(c: *mut c_void, func: &str, msg: &str) -> c_uint {
    entry(c, func, |inst| inst.error(msg))
}

/// Log `msg` and return NULL: an instantiation function of an interface
/// type the FMUs do not provide.
pub fn refuse_instantiation(logger: Logger, msg: &str) -> *mut c_void {
    instantiate(
        std::ptr::null(),
        std::ptr::null(),
        logger,
        false,
        false,
        Some(msg),
    )
}

/// Create an instance (fmi2Instantiate, fmi3InstantiateCoSimulation,
/// fmi3InstantiateModelExchange; `me` for Model Exchange), or log `refusal`
/// and return NULL. NULL as well for an unknown token, a model without Model
/// Exchange asked for it, or a panic.
pub fn instantiate(
    name: *const c_char,
    token: *const c_char,
    logger: Logger,
    logging_on: bool,
    me: bool,
    refusal: Option<&str>,
) -> *mut c_void {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if let Some(msg) = refusal {
            log_with(&logger, c"rotorsim", Status::Error, "logStatusError", msg);
            return std::ptr::null_mut();
        }
        match Instance::new(name, token, logger, logging_on, me) {
            Some(b) => Box::into_raw(b) as *mut c_void,
            None => std::ptr::null_mut(),
        }
    }))
    .unwrap_or(std::ptr::null_mut())
}

/// fmi2FreeInstance / fmi3FreeInstance.
///
/// # Safety
/// As [`instance`]; `c` is not used afterwards.
pub unsafe fn free_instance(c: *mut c_void) {
    if !c.is_null() {
        let _ = std::panic::catch_unwind(|| drop(Box::from_raw(c as *mut Instance)));
    }
}

/// fmi2SetDebugLogging / fmi3SetDebugLogging.
///
/// # Safety
/// `categories` points to `n` C strings.
pub unsafe fn set_debug_logging(
    inst: &mut Instance,
    func: &str,
    on: bool,
    categories: *const *const c_char,
    n: usize,
) -> Status {
    match slice(categories, n) {
        Some(cats) => inst.set_debug_logging(on, cats),
        None => inst.error(&format!("{func}: categories is NULL")),
    }
}

/// How one C value type of an FMI get/set function maps onto the model's
/// `f64` values.
pub struct Codec<T> {
    pub kind: Kind,
    /// FMI 3.0: value reference 0 is the independent variable `time`.
    pub time_vr0: bool,
    pub from_model: fn(f64) -> T,
    pub to_model: fn(T) -> f64,
}

/// `fmi2Real`, `fmi3Float64`.
pub const REAL: Codec<f64> = Codec {
    kind: Kind::Real,
    time_vr0: false,
    from_model: |v| v,
    to_model: |v| v,
};
/// `fmi3Float64` of FMI 3.0, where value reference 0 is `time`.
pub const REAL_OR_TIME: Codec<f64> = Codec {
    time_vr0: true,
    ..REAL
};
/// `fmi2Integer`, `fmi3Int32`.
pub const INTEGER: Codec<i32> = Codec {
    kind: Kind::Integer,
    time_vr0: false,
    from_model: |v| v as i32,
    to_model: |v| v as f64,
};
/// `fmi2Boolean` (a C `int`).
pub const BOOLEAN_INT: Codec<std::ffi::c_int> = Codec {
    kind: Kind::Boolean,
    time_vr0: false,
    from_model: |v| (v != 0.0) as std::ffi::c_int,
    to_model: |v| if v != 0 { 1.0 } else { 0.0 },
};
/// `fmi3Boolean` (a C `bool`).
pub const BOOLEAN: Codec<bool> = Codec {
    kind: Kind::Boolean,
    time_vr0: false,
    from_model: |v| v != 0.0,
    to_model: |v| if v { 1.0 } else { 0.0 },
};

/// fmi2Get{Real,Integer,Boolean} / fmi3Get{Float64,Int32,Boolean}: `nvalues`
/// values for `nvr` value references (FMI 2.0 passes `nvr` for both).
///
/// # Safety
/// `vr` points to `nvr` value references, `values` to `nvalues` writable values.
pub unsafe fn get_values<T>(
    inst: &Instance,
    func: &str,
    codec: &Codec<T>,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    nvalues: usize,
) -> Status {
    match (slice(vr, nvr), slice_mut(values, nvalues)) {
        (Some(vrs), Some(out)) => {
            inst.get(func, vrs, codec.kind, out, codec.from_model, codec.time_vr0)
        }
        _ => inst.error(&format!("{func}: NULL argument")),
    }
}

/// fmi2Set{Real,Integer,Boolean} / fmi3Set{Float64,Int32,Boolean}, as
/// [`get_values`].
///
/// # Safety
/// `vr` points to `nvr` value references, `values` to `nvalues` values.
pub unsafe fn set_values<T: Copy>(
    inst: &mut Instance,
    func: &str,
    codec: &Codec<T>,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    nvalues: usize,
) -> Status {
    match (slice(vr, nvr), slice(values, nvalues)) {
        (Some(vrs), Some(vals)) if vals.len() == vrs.len() => {
            inst.set(func, vrs, codec.kind, |k| (codec.to_model)(vals[k]))
        }
        (Some(_), Some(_)) => inst.error(&format!(
            "{func}: nValues differs from nValueReferences (the model has no arrays)"
        )),
        _ => inst.error(&format!("{func}: NULL argument")),
    }
}

/// Get or set of a type the models have no variables of: no value reference
/// is valid; `why` says so in the message.
///
/// # Safety
/// `vr` points to `nvr` value references.
pub unsafe fn no_variables(
    inst: &Instance,
    func: &str,
    vr: *const u32,
    nvr: usize,
    why: &str,
) -> Status {
    match slice(vr, nvr) {
        Some([]) => Status::Ok,
        Some(vrs) => inst.error(&format!(
            "{func}: invalid value reference {} ({why})",
            vrs[0]
        )),
        None => inst.error(&format!("{func}: NULL argument")),
    }
}

/// A status query (FMI 2.0 §4.2.3): write `value` to `out`, or log why the
/// kind asked for is not available.
///
/// # Safety
/// `out` is NULL or writable.
pub unsafe fn status_query<T>(
    inst: &Instance,
    func: &str,
    out: *mut T,
    value: Result<T, String>,
) -> Status {
    match (out.as_mut(), value) {
        (Some(o), Ok(v)) => {
            *o = v;
            Status::Ok
        }
        (Some(_), Err(msg)) => inst.error(&msg),
        (None, _) => inst.error(&format!("{func}: NULL argument")),
    }
}

/// Write an optional output argument (NULL: the host does not want it).
///
/// # Safety
/// `p` is NULL or writable.
pub unsafe fn put<T>(p: *mut T, v: T) {
    if let Some(p) = p.as_mut() {
        *p = v;
    }
}

/// Entry points the FMUs do not support, all with one message `why`:
/// `fname(args)` becomes `fname(instance: $handle, args) -> c_uint`, which
/// logs "`fname`: `why`" and returns the error status.
macro_rules! unsupported_fns {
    ($handle:ty, $why:literal; $( $fname:ident ( $($arg:ident : $t:ty),* ) ; )*) => { $(
        #[no_mangle]
        pub unsafe extern "C" fn $fname(instance: $handle $(, $arg: $t)*) -> ::std::ffi::c_uint {
            $( let _ = $arg; )*
            $crate::glue::unsupported(instance, stringify!($fname), concat!(stringify!($fname), ": ", $why))
        }
    )* };
}
pub(crate) use unsupported_fns;

/// Get/set functions of value types the models have none of:
/// `fname(args)` becomes `fname(instance: $handle, vr, nvr, args) -> c_uint`
/// (see [`no_variables`]).
macro_rules! no_variable_fns {
    ($handle:ty, $why:literal; $( $fname:ident ( $($arg:ident : $t:ty),* ) ; )*) => { $(
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: $handle,
            valueReferences: *const u32,
            nValueReferences: usize
            $(, $arg: $t)*
        ) -> ::std::ffi::c_uint {
            $( let _ = $arg; )*
            $crate::glue::entry(instance, stringify!($fname), |inst| {
                $crate::glue::no_variables(inst, stringify!($fname), valueReferences, nValueReferences, $why)
            })
        }
    )* };
}
pub(crate) use no_variable_fns;

/// Entry points that take only the instance and call one [`Instance`]
/// method with the function's name (for the log): `fname => method`.
macro_rules! instance_fns {
    ($handle:ty; $( $fname:ident => $method:ident ; )*) => { $(
        #[no_mangle]
        pub unsafe extern "C" fn $fname(instance: $handle) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($fname), |inst| {
                inst.$method(stringify!($fname))
            })
        }
    )* };
}
pub(crate) use instance_fns;

/// The Model Exchange getters of one vector each (states, derivatives, event
/// indicators, nominals; both versions): `fname => |info, model| vector`.
macro_rules! me_vector_fns {
    ($handle:ty; $( $fname:ident => $what:expr ; )*) => { $(
        #[no_mangle]
        pub unsafe extern "C" fn $fname(instance: $handle, out: *mut f64, n: usize) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($fname), |inst| match $crate::glue::slice_mut(out, n) {
                Some(o) => inst.get_vector(stringify!($fname), o, $what),
                None => inst.error(concat!(stringify!($fname), ": NULL argument")),
            })
        }
    )* };
}
pub(crate) use me_vector_fns;
