//! FMU state: get, set, free and (de)serialise a snapshot of an instance
//! (FMI 2.0 §2.1.8 "Getting and Setting the Complete FMU State"; the FMI 3.0
//! functions of the same names). The C-side functions take the FMU state as
//! the `void*` both versions define it as.

use std::ffi::c_void;

use rotorsim_model::cosim::CosimModel;

use super::entry::{slice, slice_mut};
use super::{Instance, Mode, Status};

/// A saved FMU state (FMI get/set/serialize FMU state).
pub struct Snapshot {
    model: Box<dyn CosimModel>,
    mode: Mode,
    start_time: f64,
    stop_time: Option<f64>,
    terminated_by_model: bool,
    last_successful_time: f64,
}

impl Instance {
    pub fn snapshot(&self) -> Box<Snapshot> {
        Box::new(Snapshot {
            model: self.model.boxed_clone(),
            mode: self.mode,
            start_time: self.start_time,
            stop_time: self.stop_time,
            terminated_by_model: self.terminated_by_model,
            last_successful_time: self.last_successful_time,
        })
    }

    pub fn restore(&mut self, s: &Snapshot) {
        self.model = s.model.boxed_clone();
        self.mode = s.mode;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.terminated_by_model = s.terminated_by_model;
        self.last_successful_time = s.last_successful_time;
        // what the restored model would report is already known to the host
        self.warned = self.model.warnings();
    }

    /// Serialized snapshot: a small glue header, then the model's bytes.
    pub fn serialize(s: &Snapshot) -> Vec<u8> {
        let header = (
            s.mode as u8,
            s.start_time,
            s.stop_time,
            s.terminated_by_model,
            s.last_successful_time,
            s.model.info().token(),
        );
        bincode::serialize(&(header, s.model.save())).expect("snapshot serialises")
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Box<Snapshot>, String> {
        type Header = (u8, f64, Option<f64>, bool, f64, String);
        let (
            (mode, start_time, stop_time, terminated_by_model, last_successful_time, token),
            model_bytes,
        ): (Header, Vec<u8>) =
            bincode::deserialize(bytes).map_err(|e| format!("bad serialized FMU state: {e}"))?;
        if token != self.model.info().token() {
            return Err("the serialized FMU state belongs to another model".into());
        }
        let mode = Mode::ALL
            .get(mode as usize)
            .copied()
            .ok_or("bad serialized FMU state: mode")?;
        let mut model = self.model.boxed_clone();
        model.load(&model_bytes)?;
        Ok(Box::new(Snapshot {
            model,
            mode,
            start_time,
            stop_time,
            terminated_by_model,
            last_successful_time,
        }))
    }
}

/// The snapshot behind an FMU state pointer (NULL: none).
///
/// # Safety
/// `s` is NULL or a state this library handed out and has not freed.
unsafe fn snapshot_ref<'a>(s: *mut c_void) -> Option<&'a Snapshot> {
    (s as *const Snapshot).as_ref()
}

/// Drop the snapshot `*slot` holds, if any.
///
/// # Safety
/// `*slot` is NULL or a state this library handed out and has not freed.
unsafe fn drop_slot(slot: *mut c_void) {
    if !slot.is_null() {
        drop(Box::from_raw(slot as *mut Snapshot));
    }
}

/// fmi2GetFMUstate / fmi3GetFMUState: a new snapshot in `*out` (an old one
/// there is freed first).
///
/// # Safety
/// `out` is NULL or points to NULL or to a state of this library.
pub unsafe fn get_state(inst: &Instance, func: &str, out: *mut *mut c_void) -> Status {
    if out.is_null() {
        inst.error(&format!("{func}: NULL argument"))
    } else {
        drop_slot(*out);
        *out = Box::into_raw(inst.snapshot()) as *mut c_void;
        Status::Ok
    }
}

/// fmi2SetFMUstate / fmi3SetFMUState.
///
/// # Safety
/// As [`snapshot_ref`].
pub unsafe fn set_state(inst: &mut Instance, func: &str, state: *mut c_void) -> Status {
    match snapshot_ref(state) {
        Some(s) => {
            inst.restore(s);
            Status::Ok
        }
        None => inst.error(&format!("{func}: NULL FMU state")),
    }
}

/// fmi2FreeFMUstate / fmi3FreeFMUState: frees `*slot` and sets it to NULL.
///
/// # Safety
/// `slot` is NULL or points to NULL or to a state of this library.
pub unsafe fn free_state(slot: *mut *mut c_void) -> Status {
    if !slot.is_null() && !(*slot).is_null() {
        drop_slot(*slot);
        *slot = std::ptr::null_mut();
    }
    Status::Ok
}

/// fmi2SerializedFMUstateSize / fmi3SerializedFMUStateSize.
///
/// # Safety
/// As [`snapshot_ref`]; `size` is NULL or writable.
pub unsafe fn state_size(
    inst: &Instance,
    func: &str,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    match (snapshot_ref(state), size.as_mut()) {
        (Some(s), Some(n)) => {
            *n = Instance::serialize(s).len();
            Status::Ok
        }
        _ => inst.error(&format!("{func}: NULL argument")),
    }
}

/// fmi2SerializeFMUstate / fmi3SerializeFMUState: `size` must be the size
/// the state needs.
///
/// # Safety
/// As [`snapshot_ref`]; `out` points to `size` writable bytes.
pub unsafe fn serialize_state(
    inst: &Instance,
    func: &str,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
) -> Status {
    match (snapshot_ref(state), slice_mut(out, size)) {
        (Some(s), Some(out)) => {
            let bytes = Instance::serialize(s);
            if bytes.len() != size {
                inst.error(&format!(
                    "{func}: size {size}, but the state needs {} bytes",
                    bytes.len()
                ))
            } else {
                out.copy_from_slice(&bytes);
                Status::Ok
            }
        }
        _ => inst.error(&format!("{func}: NULL argument")),
    }
}

/// fmi2DeSerializeFMUstate / fmi3DeserializeFMUState: a new snapshot in
/// `*out` (an old one there is freed first).
///
/// # Safety
/// `bytes` points to `size` bytes; `out` is NULL or points to NULL or to a
/// state of this library.
pub unsafe fn deserialize_state(
    inst: &Instance,
    func: &str,
    bytes: *const u8,
    size: usize,
    out: *mut *mut c_void,
) -> Status {
    match (slice(bytes, size), out.as_mut()) {
        (Some(bytes), Some(out)) => match inst.deserialize(bytes) {
            Ok(s) => {
                drop_slot(*out);
                *out = Box::into_raw(s) as *mut c_void;
                Status::Ok
            }
            Err(e) => inst.error(&format!("{func}: {e}")),
        },
        _ => inst.error(&format!("{func}: NULL argument")),
    }
}

/// The six FMU-state entry points of one FMI version (FMI 2.0 §2.1.8 and
/// their FMI 3.0 namesakes have the same signatures up to the type names):
/// `$handle` is the instance type, `$state` the FMU-state type, `$byte` the
/// byte type of the serialised form.
macro_rules! fmu_state_fns {
    ($handle:ty, $state:ty, $byte:ty;
     $get:ident, $set:ident, $free:ident, $size:ident, $ser:ident, $de:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            instance: $handle,
            FMUState: *mut $state,
        ) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($get), |inst| {
                $crate::glue::get_state(inst, stringify!($get), FMUState)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(instance: $handle, FMUState: $state) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($set), |inst| {
                $crate::glue::set_state(inst, stringify!($set), FMUState)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $free(
            instance: $handle,
            FMUState: *mut $state,
        ) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($free), |_| {
                $crate::glue::free_state(FMUState)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $size(
            instance: $handle,
            FMUState: $state,
            size: *mut usize,
        ) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($size), |inst| {
                $crate::glue::state_size(inst, stringify!($size), FMUState, size)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $ser(
            instance: $handle,
            FMUState: $state,
            serializedState: *mut $byte,
            size: usize,
        ) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($ser), |inst| {
                let out = serializedState as *mut u8;
                $crate::glue::serialize_state(inst, stringify!($ser), FMUState, out, size)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $de(
            instance: $handle,
            serializedState: *const $byte,
            size: usize,
            FMUState: *mut $state,
        ) -> ::std::ffi::c_uint {
            $crate::glue::entry(instance, stringify!($de), |inst| {
                let bytes = serializedState as *const u8;
                $crate::glue::deserialize_state(inst, stringify!($de), bytes, size, FMUState)
            })
        }
    };
}
pub(crate) use fmu_state_fns;
