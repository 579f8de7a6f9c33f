//! The exported FMI 2.0 C functions. Each one catches panics, checks the state machine and its
//! pointer arguments, then calls into [`Component`]. Signatures are checked against the
//! fmi-sys typedefs at the bottom of this file.
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)] // the FMI 2.0 standard is the contract

use std::any::Any;
use std::ffi::CStr;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

use fmi_sys::fmi2 as sys;
use sys::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2EventInfo, fmi2FMUstate, fmi2Integer, fmi2Real,
    fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};

use super::instance::{Component, Fmi2Result, Snapshot, emit};
use super::state::{State, mask};
use super::{Status, find_entry};
use crate::units::Kind;

#[cfg(test)]
const OK: Status = sys::fmi2Status_fmi2OK;
const ERROR: Status = sys::fmi2Status_fmi2Error;
const FATAL: Status = sys::fmi2Status_fmi2Fatal;

fn panic_message(payload: &(dyn Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("unknown panic")
}

/// Runs `body` on the component behind `c` if `function` is allowed in its state; a panic puts
/// the instance in the Error state.
fn guarded(c: fmi2Component, function: &'static str, allowed: u16, body: impl FnOnce(&mut Component) -> Fmi2Result) -> Status {
    guarded_traced(c, function, allowed, || function.to_string(), body)
}

/// [`guarded`] with a logAll trace message built (only when enabled) by `describe`.
fn guarded_traced(
    c: fmi2Component,
    function: &'static str,
    allowed: u16,
    describe: impl FnOnce() -> String,
    body: impl FnOnce(&mut Component) -> Fmi2Result,
) -> Status {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI requires `c` to be a live instance from fmi2Instantiate (or NULL).
        let Some(component) = (unsafe { Component::from_ptr(c) }) else { return ERROR };
        let state = component.state();
        if !state.allowed(allowed) {
            component.error(format_args!("{function}: illegal call in state {}", state.name()));
            return ERROR;
        }
        component.begin_call();
        component.trace(describe);
        match body(component) {
            Ok(()) => component.success_status(),
            Err(status) => status,
        }
    }));
    result.unwrap_or_else(|payload| {
        let message = panic_message(payload.as_ref());
        let caught = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: as above; the panicking borrow has ended.
            if let Some(component) = unsafe { Component::from_ptr(c) } {
                component.error(format_args!("{function}: internal error (panic): {message}"));
                component.core.state = State::Error;
            }
        }));
        if caught.is_err() { FATAL } else { ERROR }
    })
}

/// A function this FMU does not implement: log why and return fmi2Error.
fn unsupported(c: fmi2Component, function: &'static str, why: &str) -> Status {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as in `guarded`.
        if let Some(component) = unsafe { Component::from_ptr(c) } {
            component.error(format_args!("{function}: not supported: {why}"));
        }
    }));
    ERROR
}

fn fail(component: &Component, message: impl std::fmt::Display) -> Status {
    component.error(message);
    ERROR
}

/// An input array of `n` elements; NULL is only accepted when `n == 0`.
unsafe fn input<'a, T>(component: &Component, function: &str, what: &str, p: *const T, n: usize) -> Fmi2Result<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() || !p.is_aligned() {
        return Err(fail(component, format_args!("{function}: {what} is NULL or misaligned with n = {n}")));
    }
    // SAFETY: the master passes `n` valid elements (FMI 2.0 calling convention).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// An output array of `n` elements; NULL is only accepted when `n == 0`.
unsafe fn output<'a, T>(component: &Component, function: &str, what: &str, p: *mut T, n: usize) -> Fmi2Result<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() || !p.is_aligned() {
        return Err(fail(component, format_args!("{function}: {what} is NULL or misaligned with n = {n}")));
    }
    // SAFETY: as in `input`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A single output value.
unsafe fn out_ref<'a, T>(component: &Component, function: &str, what: &str, p: *mut T) -> Fmi2Result<&'a mut T> {
    // SAFETY: as in `input`.
    unsafe { output(component, function, what, p, 1) }.map(|s| &mut s[0])
}

// ==================================================================== common functions

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const std::os::raw::c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetVersion() -> *const std::os::raw::c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> Status {
    const F: &str = "fmi2SetDebugLogging";
    guarded(c, F, mask::SET_DEBUG_LOGGING, |component| {
        // SAFETY: FMI passes nCategories category strings.
        let pointers = unsafe { input(component, F, "categories", categories, nCategories)? };
        let mut names = Vec::with_capacity(pointers.len());
        for &p in pointers {
            if p.is_null() {
                return Err(fail(component, format_args!("{F}: a category is NULL")));
            }
            // SAFETY: non-null, NUL-terminated by the FMI contract.
            names.push(unsafe { CStr::from_ptr(p) });
        }
        component.set_debug_logging(loggingOn != 0, &names)
    })
}

/// Reads a C string argument of fmi2Instantiate.
unsafe fn c_str<'a>(p: fmi2String) -> Option<&'a CStr> {
    // SAFETY: non-null, NUL-terminated by the FMI contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    const F: &str = "fmi2Instantiate";
    catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() || !functions.is_aligned() {
            return ptr::null_mut(); // nowhere to log
        }
        // SAFETY: non-null and aligned; the master owns it for the instance's lifetime, we copy.
        let functions = unsafe { *functions };
        let logger = functions.logger;
        if logger.is_none() {
            return ptr::null_mut();
        }
        // SAFETY: C strings from the master.
        let name = unsafe { c_str(instanceName) }.map(CStr::to_owned).unwrap_or_default();
        let refuse = |why: String| {
            emit(logger, functions.componentEnvironment, &name, ERROR, c"logStatusError", &format!("{F}: {why}"));
            ptr::null_mut()
        };
        if name.is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        if functions.allocateMemory.is_none() || functions.freeMemory.is_none() {
            return refuse("callback functions allocateMemory and freeMemory must not be NULL".into());
        }
        if fmuType != sys::fmi2Type_fmi2CoSimulation {
            return refuse(format!("fmuType {fmuType} is not fmi2CoSimulation: this FMU implements Co-Simulation only"));
        }
        // SAFETY: C string from the master.
        let Some(guid) = (unsafe { c_str(fmuGUID) }) else {
            return refuse("fmuGUID is NULL".into());
        };
        let guid = guid.to_string_lossy();
        let entry = match find_entry(&guid) {
            Ok(entry) => entry,
            Err(known) => {
                let known: Vec<String> = known.iter().map(|(id, guid)| format!("{id} {guid}")).collect();
                return refuse(format!(
                    "GUID {guid} matches no unit of this binary (compiled for {} joints: {}); rebuild the FMU",
                    crate::JOINTS,
                    known.join(", ")
                ));
            }
        };
        let component = Component::new(entry, name, &functions, loggingOn != 0);
        component.trace(|| format!("{F}: {} (GUID {guid})", component.entry.spec.model_identifier));
        Box::into_raw(component) as fmi2Component
    }))
    .unwrap_or(ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI passes an instance from fmi2Instantiate (or NULL, ignored).
        if let Some(component) = unsafe { Component::from_ptr(c) } {
            component.trace(|| "fmi2FreeInstance".to_string());
            component.invalidate();
            // SAFETY: the pointer came from Box::into_raw in fmi2Instantiate.
            drop(unsafe { Box::from_raw(c as *mut Component) });
        }
    }));
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> Status {
    guarded(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |component| {
        component.setup_experiment(
            (toleranceDefined != 0).then_some(tolerance),
            startTime,
            (stopTimeDefined != 0).then_some(stopTime),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> Status {
    guarded(c, "fmi2EnterInitializationMode", mask::ENTER_INITIALIZATION_MODE, Component::enter_initialization_mode)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> Status {
    guarded(c, "fmi2ExitInitializationMode", mask::EXIT_INITIALIZATION_MODE, Component::exit_initialization_mode)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> Status {
    guarded(c, "fmi2Terminate", mask::TERMINATE, Component::terminate)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> Status {
    guarded(c, "fmi2Reset", mask::RESET, Component::reset)
}

// ==================================================================== get / set

macro_rules! getter {
    ($name:ident, $t:ty, $kind:expr, $convert:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut $t) -> Status {
            const F: &str = stringify!($name);
            guarded(c, F, mask::GET, |component| {
                // SAFETY: FMI passes nvr value references and room for nvr values.
                let vrs = unsafe { input(component, F, "vr", vr, nvr)? };
                let out = unsafe { output(component, F, "value", value, nvr)? };
                component.get(F, $kind, vrs, out, $convert)
            })
        }
    };
}

macro_rules! setter {
    ($name:ident, $t:ty, $kind:expr, $convert:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const $t) -> Status {
            const F: &str = stringify!($name);
            guarded(c, F, mask::SET, |component| {
                // SAFETY: FMI passes nvr value references and nvr values.
                let vrs = unsafe { input(component, F, "vr", vr, nvr)? };
                let values = unsafe { input(component, F, "value", value, nvr)? };
                component.set(F, $kind, vrs, values, $convert)
            })
        }
    };
}

getter!(fmi2GetReal, fmi2Real, Kind::Real, |v| v);
getter!(fmi2GetInteger, fmi2Integer, Kind::Integer, |v| v as fmi2Integer);
getter!(fmi2GetBoolean, fmi2Boolean, Kind::Boolean, |v| (v != 0.0) as fmi2Boolean);
setter!(fmi2SetReal, fmi2Real, Kind::Real, |v: fmi2Real| v);
setter!(fmi2SetInteger, fmi2Integer, Kind::Integer, |v: fmi2Integer| v as f64);
setter!(fmi2SetBoolean, fmi2Boolean, Kind::Boolean, |v: fmi2Boolean| if v != 0 { 1.0 } else { 0.0 });

/// No unit has String variables: any value reference is unknown or of another type.
fn no_strings(component: &Component, function: &str, vrs: &[fmi2ValueReference]) -> Fmi2Result {
    match vrs.first() {
        None => Ok(()),
        Some(&vr) => Err(match component.entry.spec.variable(vr) {
            Some(v) => fail(component, format_args!("{function}: variable {} (vr {vr}) is not a String", v.name)),
            None => fail(component, format_args!("{function}: unknown value reference {vr} (this FMU has no String variables)")),
        }),
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> Status {
    const F: &str = "fmi2GetString";
    guarded(c, F, mask::GET, |component| {
        // SAFETY: as in the getters.
        let vrs = unsafe { input(component, F, "vr", vr, nvr)? };
        unsafe { output(component, F, "value", value, nvr)? };
        no_strings(component, F, vrs)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> Status {
    const F: &str = "fmi2SetString";
    guarded(c, F, mask::SET, |component| {
        // SAFETY: as in the setters.
        let vrs = unsafe { input(component, F, "vr", vr, nvr)? };
        unsafe { input(component, F, "value", value, nvr)? };
        no_strings(component, F, vrs)
    })
}

// ==================================================================== FMU states

/// The snapshot behind a state handle passed by the master.
fn snapshot_ref<'a>(component: &Component, function: &str, state: fmi2FMUstate) -> Fmi2Result<&'a mut Snapshot> {
    // SAFETY: FMI passes a state obtained from this instance (or NULL, refused).
    let snapshot = unsafe { Snapshot::from_ptr(state) }
        .ok_or_else(|| fail(component, format_args!("{function}: FMUstate is NULL or not a state of this FMU")))?;
    component.check_snapshot(function, snapshot)?;
    Ok(snapshot)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> Status {
    const F: &str = "fmi2GetFMUstate";
    guarded(c, F, mask::FMU_STATE, |component| {
        // SAFETY: FMI passes a pointer to a state handle.
        let slot = unsafe { out_ref(component, F, "FMUstate", FMUstate)? };
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(component.snapshot())) as fmi2FMUstate;
        } else {
            // A non-NULL handle is a previous state to be overwritten (FMI 2.0, 2.1.8).
            *snapshot_ref(component, F, *slot)? = component.snapshot();
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> Status {
    const F: &str = "fmi2SetFMUstate";
    guarded(c, F, mask::FMU_STATE, |component| {
        let snapshot = snapshot_ref(component, F, FMUstate)?;
        component.restore(snapshot);
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> Status {
    const F: &str = "fmi2FreeFMUstate";
    guarded(c, F, mask::FMU_STATE, |component| {
        // SAFETY: FMI passes a pointer to a state handle.
        let slot = unsafe { out_ref(component, F, "FMUstate", FMUstate)? };
        if slot.is_null() {
            return Ok(()); // nothing to free
        }
        snapshot_ref(component, F, *slot)?.invalidate();
        // SAFETY: the handle came from Box::into_raw in fmi2GetFMUstate/fmi2DeSerializeFMUstate.
        drop(unsafe { Box::from_raw(*slot as *mut Snapshot) });
        *slot = ptr::null_mut();
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    guarded(c, F, mask::FMU_STATE, |component| {
        // SAFETY: FMI passes a pointer to the size.
        let size = unsafe { out_ref(component, F, "size", size)? };
        let snapshot = snapshot_ref(component, F, FMUstate)?;
        *size = component.serialize(snapshot)?.len();
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize) -> Status {
    const F: &str = "fmi2SerializeFMUstate";
    guarded(c, F, mask::FMU_STATE, |component| {
        let snapshot = snapshot_ref(component, F, FMUstate)?;
        let bytes = component.serialize(snapshot)?;
        if size < bytes.len() {
            return Err(fail(component, format_args!("{F}: buffer of {size} bytes, the state needs {}", bytes.len())));
        }
        // SAFETY: FMI passes a buffer of `size` bytes.
        let buffer = unsafe { output(component, F, "serializedState", serializedState as *mut u8, size)? };
        buffer[..bytes.len()].copy_from_slice(&bytes);
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: fmi2Component, serializedState: *const fmi2Byte, size: usize, FMUstate: *mut fmi2FMUstate) -> Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    guarded(c, F, mask::FMU_STATE, |component| {
        // SAFETY: FMI passes `size` bytes and a pointer to a state handle.
        let bytes = unsafe { input(component, F, "serializedState", serializedState as *const u8, size)? };
        let slot = unsafe { out_ref(component, F, "FMUstate", FMUstate)? };
        let snapshot = component.deserialize(bytes)?;
        *slot = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    guarded(c, F, mask::DIRECTIONAL_DERIVATIVE, |component| {
        Err(fail(component, format_args!("{F}: not supported (providesDirectionalDerivative is false)")))
    })
}

// ==================================================================== co-simulation

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    guarded(c, F, mask::SET_REAL_INPUT_DERIVATIVES, |component| {
        Err(fail(component, format_args!("{F}: not supported (canInterpolateInputs is false)")))
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    guarded(c, F, mask::GET_REAL_OUTPUT_DERIVATIVES, |component| {
        Err(fail(component, format_args!("{F}: not supported (maxOutputDerivativeOrder is 0)")))
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> Status {
    let describe = || format!("fmi2DoStep(t = {currentCommunicationPoint:?}, h = {communicationStepSize:?})");
    guarded_traced(c, "fmi2DoStep", mask::DO_STEP, describe, |component| {
        component.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> Status {
    // Only legal in StepInProgress, which a synchronous slave never enters.
    guarded(c, "fmi2CancelStep", mask::CANCEL_STEP, |_| Err(ERROR))
}

fn status_kind_name(kind: fmi2StatusKind) -> &'static str {
    match kind {
        sys::fmi2StatusKind_fmi2DoStepStatus => "fmi2DoStepStatus",
        sys::fmi2StatusKind_fmi2PendingStatus => "fmi2PendingStatus",
        sys::fmi2StatusKind_fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
        sys::fmi2StatusKind_fmi2Terminated => "fmi2Terminated",
        _ => "an unknown status kind",
    }
}

fn wrong_kind(component: &Component, function: &str, kind: fmi2StatusKind) -> Status {
    fail(component, format_args!("{function}: {} cannot be queried with this function", status_kind_name(kind)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut Status) -> Status {
    const F: &str = "fmi2GetStatus";
    guarded(c, F, mask::GET_STATUS, |component| {
        // SAFETY: FMI passes a pointer to the result.
        let value = unsafe { out_ref(component, F, "value", value)? };
        match s {
            // Steps are synchronous: the status of the last fmi2DoStep.
            sys::fmi2StatusKind_fmi2DoStepStatus => *value = component.core.last_step_status,
            _ => return Err(wrong_kind(component, F, s)),
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> Status {
    const F: &str = "fmi2GetRealStatus";
    guarded(c, F, mask::GET_STATUS, |component| {
        // SAFETY: FMI passes a pointer to the result.
        let value = unsafe { out_ref(component, F, "value", value)? };
        match s {
            sys::fmi2StatusKind_fmi2LastSuccessfulTime => *value = component.time(),
            _ => return Err(wrong_kind(component, F, s)),
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, _value: *mut fmi2Integer) -> Status {
    const F: &str = "fmi2GetIntegerStatus";
    // FMI 2.0 defines no Integer status.
    guarded(c, F, mask::GET_STATUS, |component| Err(wrong_kind(component, F, s)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> Status {
    const F: &str = "fmi2GetBooleanStatus";
    guarded(c, F, mask::GET_STATUS, |component| {
        // SAFETY: FMI passes a pointer to the result.
        let value = unsafe { out_ref(component, F, "value", value)? };
        match s {
            // The slave never asks the master to end the simulation.
            sys::fmi2StatusKind_fmi2Terminated => *value = sys::fmi2False as fmi2Boolean,
            _ => return Err(wrong_kind(component, F, s)),
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, _value: *mut fmi2String) -> Status {
    const F: &str = "fmi2GetStringStatus";
    // fmi2PendingStatus only exists for asynchronous steps, which this slave does not do.
    guarded(c, F, mask::GET_STATUS, |component| {
        Err(fail(component, format_args!("{F}: {} not available: fmi2DoStep is synchronous", status_kind_name(s))))
    })
}

// ==================================================================== model exchange

macro_rules! model_exchange_only {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(c: fmi2Component $(, $arg: $t)*) -> Status {
                $(let _ = $arg;)*
                unsupported(c, stringify!($name), "Model Exchange function; this FMU implements Co-Simulation only")
            }
        )*
    };
}

model_exchange_only! {
    fmi2EnterEventMode();
    fmi2NewDiscreteStates(fmi2eventInfo: *mut fmi2EventInfo);
    fmi2EnterContinuousTimeMode();
    fmi2CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint: fmi2Boolean, enterEventMode: *mut fmi2Boolean, terminateSimulation: *mut fmi2Boolean);
    fmi2SetTime(time: fmi2Real);
    fmi2SetContinuousStates(x: *const fmi2Real, nx: usize);
    fmi2GetDerivatives(derivatives: *mut fmi2Real, nx: usize);
    fmi2GetEventIndicators(eventIndicators: *mut fmi2Real, ni: usize);
    fmi2GetContinuousStates(x: *mut fmi2Real, nx: usize);
    fmi2GetNominalsOfContinuousStates(x_nominal: *mut fmi2Real, nx: usize);
}

// ==================================================================== signature checks

/// Each exported function must have exactly the type of its fmi2Functions.h typedef.
macro_rules! check_signatures {
    ($($name:ident: $typedef:ident),* $(,)?) => {
        $(const _: sys::$typedef = Some($name);)*
    };
}

check_signatures! {
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2EnterEventMode: fmi2EnterEventModeTYPE,
    fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE,
    fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE,
    fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE,
    fmi2SetTime: fmi2SetTimeTYPE,
    fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE,
    fmi2GetDerivatives: fmi2GetDerivativesTYPE,
    fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE,
    fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE,
    fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
}

#[cfg(test)]
mod tests {
    //! Panic containment with a unit that panics on demand: no unit of the project can be made to
    //! panic from outside, so this one stands in for a bug.
    use super::*;
    use crate::units::{DefaultExperiment, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values};
    use serde::{Deserialize, Serialize};
    use std::sync::Mutex;
    use sys::{fmi2ComponentEnvironment, fmi2Status};

    #[derive(Clone, Serialize, Deserialize)]
    struct PanickingUnit;

    impl Unit for PanickingUnit {
        fn spec_for(_joints: usize) -> ModelSpec {
            let mut table = TableBuilder::new();
            table.input("u", None, 0.0, "a positive value makes the next step panic");
            table.output("y", None, "copy of u");
            ModelSpec {
                model_identifier: "Panicking".into(),
                model_name: "Panicking".into(),
                description: "test unit".into(),
                variables: table.finish(),
                default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, tolerance: 1e-6, step_size: 1e-3 },
                log_categories: crate::units::table::standard_log_categories(false),
                tolerance_parameter: None,
                doc: UnitDoc::default(),
            }
        }
        fn new() -> Self {
            PanickingUnit
        }
        fn initialize(&mut self, _: &mut Values, _: f64, _: &mut Vec<LogEntry>) -> Result<(), UnitError> {
            Ok(())
        }
        fn step(&mut self, values: &mut Values, _: f64, _: f64, _: &mut Vec<LogEntry>) -> Result<(), UnitError> {
            assert!(values.get(0) <= 0.0, "deliberate panic in a unit");
            values.set(1, values.get(0));
            Ok(())
        }
    }

    /// The messages of one test, reached through componentEnvironment.
    type Messages = Mutex<Vec<String>>;

    // The layer calls the logger with the message as its format string ('%' doubled) and no
    // further argument, so a logger without variadic arguments receives it whole.
    unsafe extern "C" fn record(
        environment: fmi2ComponentEnvironment,
        _instance: fmi2String,
        _status: fmi2Status,
        _category: fmi2String,
        format: fmi2String,
    ) {
        // SAFETY: the environment is the test's `Messages`, the format a C string from the layer.
        let messages = unsafe { &*(environment as *const Messages) };
        let text = unsafe { CStr::from_ptr(format) }.to_string_lossy().replace("%%", "%");
        messages.lock().unwrap().push(text);
    }

    unsafe extern "C" fn allocate(count: usize, size: usize) -> *mut std::ffi::c_void {
        unsafe { libc_calloc(count, size) }
    }
    unsafe extern "C" fn release(pointer: *mut std::ffi::c_void) {
        unsafe { libc_free(pointer) }
    }
    unsafe extern "C" {
        #[link_name = "calloc"]
        fn libc_calloc(count: usize, size: usize) -> *mut std::ffi::c_void;
        #[link_name = "free"]
        fn libc_free(pointer: *mut std::ffi::c_void);
    }

    #[test]
    fn a_panicking_unit_gives_an_error_and_the_error_state() {
        let entry = std::sync::Arc::new(super::super::Entry::of::<PanickingUnit>());
        let messages: Messages = Mutex::new(Vec::new());
        let functions = fmi2CallbackFunctions {
            // SAFETY: see `record`: same ABI for the calls without variadic arguments the layer makes.
            logger: Some(unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String),
                    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
                >(record)
            }),
            allocateMemory: Some(allocate),
            freeMemory: Some(release),
            stepFinished: None,
            componentEnvironment: &messages as *const Messages as fmi2ComponentEnvironment,
        };
        let component = Box::into_raw(Component::new(entry, c"panicking".into(), &functions, false)) as fmi2Component;
        unsafe {
            assert_eq!(fmi2SetupExperiment(component, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(component), OK);
            assert_eq!(fmi2ExitInitializationMode(component), OK);
            assert_eq!(fmi2DoStep(component, 0.0, 1e-3, 1), OK);
            let (u, y) = (0u32, 1u32);
            assert_eq!(fmi2SetReal(component, &u, 1, &2.0), OK);
            assert_eq!(fmi2DoStep(component, 1e-3, 1e-3, 1), ERROR, "a panic must come back as fmi2Error");
            assert!(messages.lock().unwrap().iter().any(|m| m.contains("panic")), "{:?}", messages.lock().unwrap());
            // Error state: no more steps, but the last good values can still be read.
            assert_eq!(fmi2DoStep(component, 1e-3, 1e-3, 1), ERROR);
            assert!(messages.lock().unwrap().iter().any(|m| m.contains("illegal call in state Error")));
            let mut value = f64::NAN;
            assert_eq!(fmi2GetReal(component, &y, 1, &mut value), OK);
            assert_eq!(value, 0.0);
            fmi2FreeInstance(component);
        }
    }
}
