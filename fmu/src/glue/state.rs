//! FMU state: get, set, free and (de)serialise a snapshot of an instance
//! (FMI 2.0 §2.1.8 "Getting and Setting the Complete FMU State"; the FMI 3.0
//! functions of the same names). The C-side functions take the FMU state as
//! the `void*` both versions define it as.

use std::ffi::c_void;

use rotorsim_model::cosim::{Causality, CosimModel, Fnv128};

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

    /// A snapshot in a mode of the other interface (step mode for Model
    /// Exchange; event or continuous-time mode for co-simulation) would leave
    /// this instance in a mode it has no calls for: refused.
    fn check_interface(&self, mode: Mode) -> Result<(), String> {
        let (state_me, this) = match mode {
            Mode::Step => (false, "Model Exchange"),
            Mode::Event | Mode::Continuous => (true, "co-simulation"),
            _ => return Ok(()),
        };
        if state_me == self.me {
            return Ok(());
        }
        Err(format!(
            "the FMU state is of a {} instance ({mode:?} mode), and this one is {this}",
            if state_me {
                "Model Exchange"
            } else {
                "co-simulation"
            }
        ))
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

    /// Serialized snapshot: a small glue header, then the model's bytes, then
    /// a 128-bit FNV-1a checksum of both (little-endian), so that a blob
    /// changed on its way back is refused instead of restored.
    pub fn serialize(s: &Snapshot) -> Vec<u8> {
        let header = (
            s.mode as u8,
            s.start_time,
            s.stop_time,
            s.terminated_by_model,
            s.last_successful_time,
            s.model.info().token(),
        );
        let mut bytes = bincode::serialize(&(header, s.model.save())).expect("snapshot serialises");
        let sum = checksum(&bytes);
        bytes.extend_from_slice(&sum.to_le_bytes());
        bytes
    }

    /// The snapshot of a serialized state. Refused: a blob whose checksum does
    /// not match, one of another model, and one whose parameters or inputs are
    /// not values `set` would take (not finite, out of range: the blob's
    /// values are checked as the host's are).
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Box<Snapshot>, String> {
        type Header = (u8, f64, Option<f64>, bool, f64, String);
        let bad = |what: &str| format!("bad serialized FMU state: {what}");
        let split = bytes
            .len()
            .checked_sub(16)
            .ok_or_else(|| bad("too short"))?;
        let (body, sum) = bytes.split_at(split);
        let sum = u128::from_le_bytes(sum.try_into().expect("16 bytes"));
        if sum != checksum(body) {
            return Err(bad("its checksum does not match (the bytes were changed)"));
        }
        let (
            (mode, start_time, stop_time, terminated_by_model, last_successful_time, token),
            model_bytes,
        ): (Header, Vec<u8>) = bincode::deserialize(body).map_err(|e| bad(&e.to_string()))?;
        if token != self.model.info().token() {
            return Err("the serialized FMU state belongs to another model".into());
        }
        let mode = Mode::ALL
            .get(mode as usize)
            .copied()
            .ok_or("bad serialized FMU state: mode")?;
        self.check_interface(mode)?;
        let mut model = self.model.boxed_clone();
        model.load(&model_bytes)?;
        let info = model.info();
        for (i, v) in info.vars.iter().enumerate() {
            if matches!(v.causality, Causality::Parameter | Causality::Input) {
                v.check(model.get(i)).map_err(|e| bad(&e))?;
            }
        }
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

fn checksum(bytes: &[u8]) -> u128 {
    let mut h = Fnv128::new();
    h.eat(bytes);
    h.finish()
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
        Some(s) => match inst.check_interface(s.mode) {
            Ok(()) => {
                inst.restore(s);
                Status::Ok
            }
            Err(e) => inst.error(&format!("{func}: {e}")),
        },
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

#[cfg(test)]
mod tests {
    use std::ffi::CString;

    use rotorsim_model::cosim::MODELS;

    use super::super::Logger;
    use super::*;

    fn instance(model: usize, fmi2: bool) -> Box<Instance> {
        instance_of(model, fmi2, false)
    }

    fn instance_of(model: usize, fmi2: bool, me: bool) -> Box<Instance> {
        let token = CString::new((MODELS[model].info)().token()).unwrap();
        let logger = if fmi2 {
            Logger::Fmi2 {
                cb: None,
                env: std::ptr::null_mut(),
            }
        } else {
            Logger::Fmi3 {
                cb: None,
                env: std::ptr::null_mut(),
            }
        };
        Instance::new(c"inst".as_ptr(), token.as_ptr(), logger, false, me).expect("instance")
    }

    /// A serialized state whose bytes changed is refused (one flipped byte in
    /// the middle was restored as it came), and so is one that decodes but holds
    /// a parameter `set` would refuse (a NaN mass was restored, and the plant
    /// then sat still with status OK).
    #[test]
    fn a_changed_serialized_state_is_refused() {
        for (model, entry) in MODELS.iter().enumerate() {
            let inst = instance(model, false);
            let bytes = Instance::serialize(&inst.snapshot());
            assert!(inst.deserialize(&bytes).is_ok(), "{}", entry.name);
            let mut flipped = bytes.clone();
            flipped[bytes.len() / 2] ^= 0x10;
            let Err(e) = inst.deserialize(&flipped) else {
                panic!("accepted")
            };
            assert!(e.contains("checksum"), "{}: {e}", entry.name);
            assert!(inst.deserialize(&bytes[..bytes.len() - 1]).is_err());
        }
        // QuadrotorPlant with its mass replaced by NaN, checksum recomputed
        let inst = instance(1, true);
        let info = inst.model.info();
        let mass = info.vars[info.index_of("mass").unwrap()].start;
        let mut bytes = Instance::serialize(&inst.snapshot());
        bytes.truncate(bytes.len() - 16);
        let at = bytes
            .windows(8)
            .position(|w| w == mass.to_le_bytes())
            .expect("the mass is in the state");
        bytes[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        let sum = checksum(&bytes);
        bytes.extend_from_slice(&sum.to_le_bytes());
        let Err(e) = inst.deserialize(&bytes) else {
            panic!("accepted")
        };
        assert!(e.contains("mass") && e.contains("finite"), "{e}");
    }

    /// A state taken in step mode does not go into a Model Exchange instance,
    /// nor one taken in event or continuous-time mode into a co-simulation
    /// instance (both were restored with status OK, and every later call of the
    /// instance was then an illegal call sequence); taken before
    /// initialisation, it goes into either.
    #[test]
    fn a_state_of_the_other_interface_is_refused() {
        for (model, entry) in MODELS.iter().enumerate() {
            if (entry.info)().me.is_none() {
                continue;
            }
            let mut cs = instance_of(model, true, false);
            let mut me = instance_of(model, true, true);
            let fresh = cs.snapshot();
            assert!(me.check_interface(fresh.mode).is_ok());
            for inst in [&mut cs, &mut me] {
                assert_eq!(inst.enter_initialization("init", 0.0, None), Status::Ok);
                assert_eq!(inst.exit_initialization("init"), Status::Ok);
            }
            assert_eq!(me.enter_continuous_time_mode("cont"), Status::Ok);
            for (from, to) in [(&cs, &me), (&me, &cs)] {
                let snap = from.snapshot();
                let e = to.check_interface(snap.mode).unwrap_err();
                assert!(e.contains("is of a"), "{}: {e}", entry.name);
                let bytes = Instance::serialize(&snap);
                assert_eq!(to.deserialize(&bytes).err(), Some(e));
                assert!(from.deserialize(&bytes).is_ok());
            }
            let (cs_mode, me_mode) = (cs.mode, me.mode);
            let s = me.snapshot();
            let p = Box::into_raw(s) as *mut c_void;
            // SAFETY: p is a state this library handed out; freed below
            unsafe {
                assert_eq!(set_state(&mut cs, "set", p), Status::Error);
                drop_slot(p);
            }
            assert_eq!((cs.mode, me.mode), (cs_mode, me_mode), "nothing moved");
        }
    }
}
