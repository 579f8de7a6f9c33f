//! Robustness of the FMI 2.0 Co-Simulation C ABI, calling the exported `fmi2*` functions
//! directly as Rust functions of the rlib (no FMU packing, no dlopen): error and discard
//! paths, bad arguments, NULL pointers, garbage FMU states, debug logging, panic containment
//! and a deterministic random call sequence checked against a model of the state machine.
//!
//! Every instance gets its own log (a `Mutex<Vec<Msg>>`) routed through the
//! componentEnvironment pointer, so tests running in parallel never see each other's messages.
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr;
use std::sync::Mutex;

use flexarm::fmi::abi::*;
use flexarm::units::{Causality, Kind, ModelSpec, Variability};
use fmi_sys::fmi2 as sys;

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const WARNING: sys::fmi2Status = sys::fmi2Status_fmi2Warning;
const DISCARD: sys::fmi2Status = sys::fmi2Status_fmi2Discard;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
const FATAL: sys::fmi2Status = sys::fmi2Status_fmi2Fatal;
const PENDING: sys::fmi2Status = sys::fmi2Status_fmi2Pending;

const PLANT: usize = 0;
const TRAJECTORY: usize = 1;
const HYBRID: usize = 2;

fn specs() -> &'static [ModelSpec] {
    static SPECS: std::sync::OnceLock<Vec<ModelSpec>> = std::sync::OnceLock::new();
    SPECS.get_or_init(|| flexarm::units::catalog(flexarm::JOINTS))
}

fn guid(unit: usize) -> CString {
    CString::new(flexarm::fmi::guid(&specs()[unit])).unwrap()
}

fn vr(unit: usize, name: &str) -> u32 {
    specs()[unit].by_name(name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
}

fn vrs_of(unit: usize, causality: Causality, kind: Kind) -> Vec<u32> {
    specs()[unit].variables.iter().filter(|v| v.causality == causality && v.kind == kind).map(|v| v.value_reference).collect()
}

// ---------------------------------------------------------------- per-instance log

#[derive(Clone, Debug)]
struct Msg {
    status: sys::fmi2Status,
    category: String,
    message: String,
    /// The format string exactly as the layer passed it.
    format: String,
}

#[derive(Default)]
struct Log(Mutex<Vec<Msg>>);

fn string(p: *const c_char) -> String {
    if p.is_null() { "<NULL>".into() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
}

/// The logger. The layer calls it with the message as the format string, every '%' doubled,
/// and no variadic argument, so it is declared non-variadic (C-variadic definitions are unstable
/// in Rust) and transmuted to the variadic `fmi2CallbackLogger` type. That is sound for this call
/// pattern on x86-64 System V (and AArch64 Linux): a variadic caller passes the named
/// arguments in the same registers as a non-variadic call. It must never unwind (extern "C").
unsafe extern "C" fn logger(
    env: sys::fmi2ComponentEnvironment,
    _instance: sys::fmi2String,
    status: sys::fmi2Status,
    category: sys::fmi2String,
    format: sys::fmi2String,
) {
    if env.is_null() {
        return;
    }
    let log = unsafe { &*(env as *const Log) };
    let format = string(format);
    let message = format.replace("%%", "%");
    if let Ok(mut v) = log.0.lock() {
        v.push(Msg { status, category: string(category), message, format });
    }
}

type PlainLogger = unsafe extern "C" fn(
    sys::fmi2ComponentEnvironment,
    sys::fmi2String,
    sys::fmi2Status,
    sys::fmi2String,
    sys::fmi2String,
);

fn variadic_logger() -> sys::fmi2CallbackLogger {
    // SAFETY: see `logger`; same ABI for the calls the layer makes.
    Some(unsafe { std::mem::transmute::<PlainLogger, unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String, ...)>(logger) })
}

unsafe extern "C" fn alloc(n: usize, size: usize) -> *mut c_void {
    unsafe { libc_calloc(n, size) }
}
unsafe extern "C" fn free(p: *mut c_void) {
    unsafe { libc_free(p) }
}
unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

fn callbacks(log: &Log) -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: variadic_logger(),
        allocateMemory: Some(alloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

// ---------------------------------------------------------------- instance helper

/// One instance with its own log; freed on drop.
struct Fmu {
    c: sys::fmi2Component,
    unit: usize,
    log: Box<Log>,
}

impl Fmu {
    fn new(unit: usize, logging_on: bool) -> Fmu {
        let log = Box::<Log>::default();
        let functions = callbacks(&log);
        let name = CString::new(format!("{}-test", specs()[unit].model_identifier)).unwrap();
        let c = unsafe {
            fmi2Instantiate(name.as_ptr(), sys::fmi2Type_fmi2CoSimulation, guid(unit).as_ptr(), c"file:///tmp".as_ptr(), &functions, 0, logging_on as i32)
        };
        assert!(!c.is_null(), "instantiate {}: {:?}", specs()[unit].model_identifier, log.0.lock().unwrap());
        Fmu { c, unit, log }
    }

    /// Instantiated, set up at t = 0, initialized: in StepComplete.
    fn started(unit: usize) -> Fmu {
        let f = Fmu::new(unit, false);
        f.start();
        f
    }

    fn start(&self) {
        assert_eq!(unsafe { fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) }, OK, "{:?}", self.messages());
        assert_eq!(unsafe { fmi2EnterInitializationMode(self.c) }, OK, "{:?}", self.messages());
        assert_eq!(unsafe { fmi2ExitInitializationMode(self.c) }, OK, "{:?}", self.messages());
    }

    fn messages(&self) -> Vec<Msg> {
        self.log.0.lock().unwrap().clone()
    }
    fn clear(&self) {
        self.log.0.lock().unwrap().clear();
    }
    /// Asserts that a message containing every needle was logged (since the last clear).
    fn assert_logged(&self, status: sys::fmi2Status, needles: &[&str]) {
        let m = self.messages();
        assert!(
            m.iter().any(|m| m.status == status && needles.iter().all(|n| m.message.contains(n))),
            "no message with status {status} containing {needles:?}; got {m:#?}"
        );
    }
    /// Asserts the last call returned `expected` and, for an error, logged a message with the needles.
    fn expect(&self, got: sys::fmi2Status, expected: sys::fmi2Status, needles: &[&str]) {
        assert_eq!(got, expected, "log: {:#?}", self.messages());
        if expected == ERROR {
            self.assert_logged(ERROR, needles);
        }
        self.clear();
    }

    fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, sys::fmi2Status> {
        let mut out = vec![f64::NAN; vrs.len()];
        match unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) } {
            OK => Ok(out),
            s => Err(s),
        }
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn set_integer(&self, vrs: &[u32], values: &[i32]) -> sys::fmi2Status {
        unsafe { fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn do_step(&self, t: f64, h: f64) -> sys::fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, 0) }
    }
    fn time(&self) -> f64 {
        let mut t = f64::NAN;
        assert_eq!(unsafe { fmi2GetRealStatus(self.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) }, OK, "{:?}", self.messages());
        t
    }
    fn outputs(&self) -> Vec<f64> {
        self.get_real(&vrs_of(self.unit, Causality::Output, Kind::Real)).expect("get outputs")
    }
    fn get_state(&self) -> sys::fmi2FMUstate {
        let mut s: sys::fmi2FMUstate = ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, OK, "{:?}", self.messages());
        assert!(!s.is_null());
        s
    }
    fn free_state(&self, mut s: sys::fmi2FMUstate) {
        assert_eq!(unsafe { fmi2FreeFMUstate(self.c, &mut s) }, OK, "{:?}", self.messages());
        assert!(s.is_null());
    }
    fn serialize(&self, s: sys::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut size) }, OK, "{:?}", self.messages());
        let mut bytes = vec![0u8; size];
        assert_eq!(unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut sys::fmi2Byte, size) }, OK);
        bytes
    }
    fn deserialize(&self, bytes: &[u8]) -> Result<sys::fmi2FMUstate, sys::fmi2Status> {
        let mut s: sys::fmi2FMUstate = ptr::null_mut();
        match unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len(), &mut s) } {
            OK => Ok(s),
            e => Err(e),
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

fn all_of(unit: usize, kind: Kind) -> Vec<u32> {
    specs()[unit].variables.iter().filter(|v| v.kind == kind).map(|v| v.value_reference).collect()
}

// ---------------------------------------------------------------- 1. unit error -> Error state

#[test]
fn unit_error_moves_to_error_state_and_keeps_last_good_values() {
    let f = Fmu::started(PLANT);
    let tau = vrs_of(PLANT, Causality::Input, Kind::Real);
    let mut t = 0.0;
    for k in 0..5 {
        assert_eq!(f.set_real(&tau, &vec![0.1 * k as f64; tau.len()]), OK);
        assert_eq!(f.do_step(t, 1e-3), OK);
        t += 1e-3;
    }
    let saved = f.get_state();
    let before = f.outputs();
    let time_before = f.time();
    let inputs_before = f.get_real(&tau).unwrap();

    let tau1 = vr(PLANT, "tau[1]");
    assert_eq!(f.set_real(&[tau1], &[f64::NAN]), OK);
    f.clear();
    f.expect(f.do_step(t, 1e-3), ERROR, &["tau[1]"]);

    // The last good values are still readable, bit for bit.
    let after = f.outputs();
    assert_eq!(before.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), after.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    // Everything that needs a working instance is refused.
    f.expect(f.do_step(t, 1e-3), ERROR, &["fmi2DoStep", "illegal call in state Error"]);
    f.expect(f.set_real(&[tau1], &[0.0]), ERROR, &["fmi2SetReal", "illegal call in state Error"]);
    f.expect(unsafe { fmi2Terminate(f.c) }, ERROR, &["illegal call in state Error"]);

    // FMU states still work: get one in Error, restore the one saved before the failure.
    let in_error = f.get_state();
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, saved) }, OK, "{:?}", f.messages());
    assert_eq!(f.time(), time_before);
    assert_eq!(f.get_real(&tau).unwrap(), inputs_before);
    assert_eq!(f.do_step(t, 1e-3), OK, "{:?}", f.messages());
    assert_eq!(f.time(), t + 1e-3);

    // Restoring the Error state puts the instance back in Error.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, in_error) }, OK);
    f.clear();
    f.expect(f.do_step(t, 1e-3), ERROR, &["illegal call in state Error"]);

    // fmi2Reset from Error: back to Instantiated, and a new run works.
    assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
    f.start();
    assert_eq!(f.do_step(0.0, 1e-3), OK, "{:?}", f.messages());
    f.free_state(saved);
    f.free_state(in_error);
}

#[test]
fn exit_initialization_error_names_the_parameter() {
    let f = Fmu::new(PLANT, false);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    assert_eq!(f.set_real(&[vr(PLANT, "solver.rtol")], &[-1.0]), OK);
    f.expect(unsafe { fmi2ExitInitializationMode(f.c) }, ERROR, &["solver.rtol"]);
    f.expect(f.do_step(0.0, 1e-3), ERROR, &["illegal call in state Error"]);
    assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
    f.start();
}

// ---------------------------------------------------------------- 2. discard

#[test]
fn discarded_step_leaves_state_and_time_unchanged() {
    let f = Fmu::new(PLANT, false);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    assert_eq!(f.set_integer(&[vr(PLANT, "solver.max_steps")], &[50]), OK);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, OK, "{:?}", f.messages());
    let tau = vrs_of(PLANT, Causality::Input, Kind::Real);
    assert_eq!(f.set_real(&tau, &vec![1.0; tau.len()]), OK);
    assert_eq!(f.do_step(0.0, 1e-3), OK, "{:?}", f.messages());
    let t = f.time();
    let before = f.outputs();
    let bytes_before = {
        let s = f.get_state();
        let b = f.serialize(s);
        f.free_state(s);
        b
    };
    f.clear();
    assert_eq!(f.do_step(t, 100.0), DISCARD, "{:?}", f.messages());
    f.assert_logged(DISCARD, &["fmi2DoStep", "discarded"]);
    let mut status = OK;
    assert_eq!(unsafe { fmi2GetStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status) }, OK);
    assert_eq!(status, DISCARD);
    assert_eq!(f.time(), t);
    assert_eq!(f.outputs(), before);
    // The whole FMU state is unchanged except the recorded status of the last step.
    let s = f.get_state();
    let bytes_after = f.serialize(s);
    f.free_state(s);
    assert_eq!(bytes_before.len(), bytes_after.len());
    // (the trailing 8 bytes are the checksum, which follows the status byte)
    let body = bytes_before.len() - 8;
    let changed = bytes_before[..body].iter().zip(&bytes_after[..body]).filter(|(a, b)| a != b).count();
    assert!(changed <= 1, "state changed by a discarded step");
    // A smaller step from the same time works.
    assert_eq!(f.do_step(t, 1e-3), OK, "{:?}", f.messages());
    assert_eq!(f.time(), t + 1e-3);
    assert_eq!(unsafe { fmi2GetStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status) }, OK);
    assert_eq!(status, OK);
}

// ---------------------------------------------------------------- 3. doStep arguments and time

#[test]
fn bad_do_step_arguments_are_errors() {
    let f = Fmu::started(TRAJECTORY);
    let mut t = 0.0;
    for _ in 0..1000 {
        assert_eq!(f.do_step(t, 1e-3), OK);
        t += 1e-3;
    }
    let now = f.time();
    assert_eq!(now, 1.0);
    f.expect(f.do_step(now + 1e-6, 1e-3), ERROR, &["currentCommunicationPoint"]);
    f.expect(f.do_step(now - 1e-6, 1e-3), ERROR, &["currentCommunicationPoint"]);
    f.expect(f.do_step(f64::NAN, 1e-3), ERROR, &["currentCommunicationPoint"]);
    f.expect(f.do_step(f64::INFINITY, 1e-3), ERROR, &["currentCommunicationPoint"]);
    for h in [0.0, -0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        f.expect(f.do_step(now, h), ERROR, &["communicationStepSize"]);
    }
    assert_eq!(f.time(), now, "a refused step must not move the time");
    // Within the tolerance (1e-12 relative) is accepted.
    assert_eq!(f.do_step(now * (1.0 + 1e-12), 1e-3), OK, "{:?}", f.messages());
    assert_eq!(f.do_step(f.time() * (1.0 - 1e-12), 1e-3), OK, "{:?}", f.messages());
    // Bad arguments do not break the instance (they are refused before anything changes).
    assert_eq!(f.do_step(f.time(), 1e-3), OK);
}

#[test]
fn a_million_uniform_steps_do_not_drift() {
    let f = Fmu::started(TRAJECTORY);
    for k in 0..1_000_000u32 {
        let s = f.do_step(k as f64 * 1e-3, 1e-3);
        if s != OK {
            panic!("step {k}: {s} {:?}", f.messages());
        }
    }
    assert!((f.time() - 1000.0).abs() <= 1e-9, "t = {:?}", f.time());
    // The master's exact time is accepted; one off by 1e-5 (10x the tolerance at t = 1000) is not.
    f.expect(f.do_step(1000.0 + 1e-5, 1e-3), ERROR, &["currentCommunicationPoint"]);
    assert_eq!(f.do_step(1000.0, 1e-3), OK);
}

// ---------------------------------------------------------------- 4. debug logging

fn set_debug_logging(f: &Fmu, on: bool, categories: &[&CStr]) -> sys::fmi2Status {
    let pointers: Vec<sys::fmi2String> = categories.iter().map(|c| c.as_ptr()).collect();
    unsafe { fmi2SetDebugLogging(f.c, on as i32, pointers.len(), if pointers.is_empty() { ptr::null() } else { pointers.as_ptr() }) }
}

fn log_all_count(f: &Fmu) -> usize {
    f.messages().iter().filter(|m| m.category == "logAll").count()
}

#[test]
fn debug_logging_categories() {
    let f = Fmu::new(PLANT, false);
    assert_eq!(log_all_count(&f), 0, "loggingOn = false must not trace fmi2Instantiate");
    f.expect(set_debug_logging(&f, true, &[c"logNoSuchThing"]), ERROR, &["logNoSuchThing"]);
    f.expect(set_debug_logging(&f, true, &[c"logAll", c"bogus"]), ERROR, &["bogus"]);
    // The refused call changed nothing: still no tracing.
    f.start();
    assert_eq!(log_all_count(&f), 0);

    assert_eq!(set_debug_logging(&f, true, &[c"logAll"]), OK);
    assert_eq!(f.do_step(0.0, 1e-3), OK);
    let _ = f.outputs();
    let m = f.messages();
    assert!(m.iter().any(|m| m.category == "logAll" && m.message.contains("fmi2DoStep")), "{m:#?}");
    assert!(m.iter().any(|m| m.category == "logAll" && m.message.contains("fmi2GetReal")), "{m:#?}");
    assert!(m.iter().filter(|m| m.category == "logAll").all(|m| m.status == OK));

    assert_eq!(set_debug_logging(&f, false, &[]), OK);
    f.clear(); // (the call that switches tracing off is itself still traced)
    assert_eq!(f.do_step(1e-3, 1e-3), OK);
    let _ = f.outputs();
    assert_eq!(log_all_count(&f), 0, "{:#?}", f.messages());
    // Errors are logged whatever the settings.
    f.expect(f.do_step(5.0, 1e-3), ERROR, &["currentCommunicationPoint"]);

    // loggingOn = true at instantiation enables everything.
    let g = Fmu::new(TRAJECTORY, true);
    assert!(g.messages().iter().any(|m| m.category == "logAll" && m.message.contains("fmi2Instantiate")), "{:#?}", g.messages());
    // NULL category pointer with n > 0.
    g.expect(unsafe { fmi2SetDebugLogging(g.c, 1, 1, ptr::null()) }, ERROR, &["categories"]);
    let null: [sys::fmi2String; 1] = [ptr::null()];
    g.expect(unsafe { fmi2SetDebugLogging(g.c, 1, 1, null.as_ptr()) }, ERROR, &["NULL"]);
}

/// A '%' in a message reaches the logger doubled in the format string (no conversion left for
/// a variadic logger to expand) and prints as one '%'.
#[test]
fn percent_signs_in_messages_are_escaped() {
    let f = Fmu::new(PLANT, false);
    f.expect(set_debug_logging(&f, true, &[c"log%s%d%n"]), ERROR, &["log%s%d%n"]);
    let f = Fmu::new(PLANT, false);
    assert_eq!(set_debug_logging(&f, true, &[c"log%s%d%n"]), ERROR);
    let m = f.messages();
    let refused = m.iter().find(|m| m.message.contains("log%s%d%n")).expect("logged");
    assert!(refused.format.contains("log%%s%%d%%n"), "format passed to the logger: {:?}", refused.format);
}

/// A condition worth a warning returns fmi2Warning from the call, logged or not.
#[test]
fn warnings_return_fmi2warning() {
    for logging_on in [false, true] {
        let f = Fmu::new(PLANT, logging_on);
        // A non-positive tolerance is ignored with a warning.
        let status = unsafe { fmi2SetupExperiment(f.c, 1, -1.0, 0.0, 0, 0.0) };
        assert_eq!(status, sys::fmi2Status_fmi2Warning, "{:#?}", f.messages());
        assert_eq!(f.messages().iter().any(|m| m.status == sys::fmi2Status_fmi2Warning), logging_on);
        // The next call starts clean.
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    }
}

/// fmi2SetupExperiment's tolerance sets solver.rtol of the units that integrate inside doStep
/// (the plant and FlexCompensation), unless the master set it; the others have none to set.
#[test]
fn setup_tolerance_sets_the_solver_tolerance_unless_set() {
    for unit in [PLANT, COMPENSATION] {
        let rtol = vr(unit, "solver.rtol");
        let f = Fmu::new(unit, false);
        assert_eq!(unsafe { fmi2SetupExperiment(f.c, 1, 1e-7, 0.0, 0, 0.0) }, OK);
        assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
        assert_eq!(f.get_real(&[rtol]).unwrap(), vec![1e-7]);
        let g = Fmu::new(unit, false);
        assert_eq!(g.set_real(&[rtol], &[1e-9]), OK);
        assert_eq!(unsafe { fmi2SetupExperiment(g.c, 1, 1e-7, 0.0, 0, 0.0) }, OK);
        assert_eq!(unsafe { fmi2EnterInitializationMode(g.c) }, OK);
        assert_eq!(g.get_real(&[rtol]).unwrap(), vec![1e-9]);
    }
}

// ---------------------------------------------------------------- 5. garbage FMU states

#[test]
fn deserializing_garbage_is_an_error_never_a_crash() {
    for unit in 0..specs().len() {
        let f = Fmu::started(unit);
        assert_eq!(f.do_step(0.0, 1e-3), OK);
        let s = f.get_state();
        let good = f.serialize(s);
        f.free_state(s);
        f.clear();

        // Sanity: the good bytes round-trip.
        let back = f.deserialize(&good).expect("good state");
        assert_eq!(f.serialize(back), good);
        f.free_state(back);

        let refused = |bytes: &[u8], needle: &str| {
            f.clear();
            let r = f.deserialize(bytes);
            assert!(matches!(r, Err(ERROR)), "{needle}: {r:?}");
            f.assert_logged(ERROR, &["fmi2DeSerializeFMUstate", needle]);
        };
        // Empty, with a NULL pointer and with a valid one.
        f.clear();
        let mut h: sys::fmi2FMUstate = ptr::null_mut();
        f.expect(unsafe { fmi2DeSerializeFMUstate(f.c, ptr::null(), 0, &mut h) }, ERROR, &["magic"]);
        refused(&[], "magic");
        // Every truncation.
        for n in 1..good.len() {
            refused(&good[..n], "");
        }
        let mut bad = good.clone();
        bad[0] ^= 0x20;
        refused(&bad, "magic");
        let mut bad = good.clone();
        bad[8] = 99;
        refused(&bad, "version 99");
        // A state of another unit.
        let other = Fmu::started((unit + 1) % specs().len());
        let s = other.get_state();
        let foreign = other.serialize(s);
        refused(&foreign, "state of model");
        // ... and the handle itself is refused too.
        f.clear();
        f.expect(unsafe { fmi2SetFMUstate(f.c, s) }, ERROR, &["another model"]);
        let mut size = 0;
        f.expect(unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut size) }, ERROR, &["another model"]);
        other.free_state(s);

        // Flipped bits: one per byte, rotating through the bit positions. The checksum must
        // refuse every one; should one decode, it must still be usable without crashing.
        let mut decoded = 0;
        for i in 0..good.len() {
            let mut bad = good.clone();
            bad[i] ^= 1 << (i % 8);
            f.clear();
            match f.deserialize(&bad) {
                Err(e) => {
                    assert_eq!(e, ERROR);
                    assert!(f.messages().iter().any(|m| m.status == ERROR && !m.message.is_empty()), "byte {i}: no message");
                }
                Ok(h) => {
                    decoded += 1;
                    exercise_state(&f, h);
                    f.free_state(h);
                    // Back to a sane instance for the next round.
                    assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
                    f.start();
                }
            }
        }
        assert_eq!(decoded, 0, "a damaged state was accepted");

        // Serialisation with too small a buffer, NULL buffer, NULL size.
        let s = f.get_state();
        let mut size = 0usize;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut size) }, OK);
        let mut buffer = vec![0u8; size];
        f.clear();
        f.expect(unsafe { fmi2SerializeFMUstate(f.c, s, buffer.as_mut_ptr() as *mut sys::fmi2Byte, size - 1) }, ERROR, &["buffer"]);
        f.expect(unsafe { fmi2SerializeFMUstate(f.c, s, buffer.as_mut_ptr() as *mut sys::fmi2Byte, 0) }, ERROR, &["buffer"]);
        f.expect(unsafe { fmi2SerializeFMUstate(f.c, s, ptr::null_mut(), size) }, ERROR, &["serializedState"]);
        f.expect(unsafe { fmi2SerializedFMUstateSize(f.c, s, ptr::null_mut()) }, ERROR, &["size"]);
        // A larger buffer is fine.
        let mut big = vec![0u8; size + 10];
        assert_eq!(unsafe { fmi2SerializeFMUstate(f.c, s, big.as_mut_ptr() as *mut sys::fmi2Byte, size + 10) }, OK);
        f.free_state(s);
    }
}

fn valid_status(s: sys::fmi2Status) -> bool {
    [OK, WARNING, DISCARD, ERROR, FATAL, PENDING].contains(&s)
}

/// Restores `h` and drives the instance a little; every status must be valid.
fn exercise_state(f: &Fmu, h: sys::fmi2FMUstate) {
    let s = unsafe { fmi2SetFMUstate(f.c, h) };
    assert!(s == OK || s == ERROR, "{s}");
    let mut t = f64::NAN;
    let _ = unsafe { fmi2GetRealStatus(f.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) };
    let mut status: sys::fmi2Status = 99;
    if unsafe { fmi2GetStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status) } == OK {
        assert!(valid_status(status), "fmi2GetStatus gave {status}");
    }
    for _ in 0..2 {
        let s = f.do_step(t, 1e-3);
        assert!(valid_status(s), "{s}");
        t += 1e-3;
    }
    let all = all_of(f.unit, Kind::Real);
    let mut out = vec![0.0; all.len()];
    let s = unsafe { fmi2GetReal(f.c, all.as_ptr(), all.len(), out.as_mut_ptr()) };
    assert!(valid_status(s));
    let mut again: sys::fmi2FMUstate = ptr::null_mut();
    if unsafe { fmi2GetFMUstate(f.c, &mut again) } == OK {
        f.free_state(again);
    }
}

// ---------------------------------------------------------------- 6. NULL and invalid pointers

#[test]
fn null_component_is_an_error_everywhere() {
    let n: sys::fmi2Component = ptr::null_mut();
    let vr = [0u32];
    let mut real = [0.0];
    let mut int = [0];
    let mut string: [sys::fmi2String; 1] = [ptr::null()];
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    let mut size = 0usize;
    let mut status = OK;
    let mut event = std::mem::MaybeUninit::<sys::fmi2EventInfo>::zeroed();
    unsafe {
        let results = [
            fmi2SetDebugLogging(n, 1, 0, ptr::null()),
            fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
            fmi2EnterInitializationMode(n),
            fmi2ExitInitializationMode(n),
            fmi2Terminate(n),
            fmi2Reset(n),
            fmi2GetReal(n, vr.as_ptr(), 1, real.as_mut_ptr()),
            fmi2GetInteger(n, vr.as_ptr(), 1, int.as_mut_ptr()),
            fmi2GetBoolean(n, vr.as_ptr(), 1, int.as_mut_ptr()),
            fmi2GetString(n, vr.as_ptr(), 1, string.as_mut_ptr()),
            fmi2SetReal(n, vr.as_ptr(), 1, real.as_ptr()),
            fmi2SetInteger(n, vr.as_ptr(), 1, int.as_ptr()),
            fmi2SetBoolean(n, vr.as_ptr(), 1, int.as_ptr()),
            fmi2SetString(n, vr.as_ptr(), 1, string.as_ptr()),
            fmi2GetFMUstate(n, &mut state),
            fmi2SetFMUstate(n, state),
            fmi2FreeFMUstate(n, &mut state),
            fmi2SerializedFMUstateSize(n, state, &mut size),
            fmi2SerializeFMUstate(n, state, ptr::null_mut(), 0),
            fmi2DeSerializeFMUstate(n, ptr::null(), 0, &mut state),
            fmi2GetDirectionalDerivative(n, vr.as_ptr(), 1, vr.as_ptr(), 1, real.as_ptr(), real.as_mut_ptr()),
            fmi2SetRealInputDerivatives(n, vr.as_ptr(), 1, int.as_ptr(), real.as_ptr()),
            fmi2GetRealOutputDerivatives(n, vr.as_ptr(), 1, int.as_ptr(), real.as_mut_ptr()),
            fmi2DoStep(n, 0.0, 1e-3, 0),
            fmi2CancelStep(n),
            fmi2GetStatus(n, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status),
            fmi2GetRealStatus(n, sys::fmi2StatusKind_fmi2LastSuccessfulTime, real.as_mut_ptr()),
            fmi2GetIntegerStatus(n, sys::fmi2StatusKind_fmi2DoStepStatus, int.as_mut_ptr()),
            fmi2GetBooleanStatus(n, sys::fmi2StatusKind_fmi2Terminated, int.as_mut_ptr()),
            fmi2GetStringStatus(n, sys::fmi2StatusKind_fmi2PendingStatus, string.as_mut_ptr()),
            fmi2EnterEventMode(n),
            fmi2NewDiscreteStates(n, event.as_mut_ptr()),
            fmi2EnterContinuousTimeMode(n),
            fmi2CompletedIntegratorStep(n, 0, int.as_mut_ptr(), int.as_mut_ptr()),
            fmi2SetTime(n, 0.0),
            fmi2SetContinuousStates(n, real.as_ptr(), 1),
            fmi2GetDerivatives(n, real.as_mut_ptr(), 1),
            fmi2GetEventIndicators(n, real.as_mut_ptr(), 1),
            fmi2GetContinuousStates(n, real.as_mut_ptr(), 1),
            fmi2GetNominalsOfContinuousStates(n, real.as_mut_ptr(), 1),
        ];
        for (i, s) in results.iter().enumerate() {
            assert_eq!(*s, ERROR, "function #{i} with a NULL component");
        }
        fmi2FreeInstance(n); // a no-op
        assert!(state.is_null());
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(), "default");
    }
}

#[test]
fn instantiate_refuses_null_arguments() {
    let log = Log::default();
    let good = callbacks(&log);
    let g = guid(PLANT);
    let inst = |name: *const c_char, ty: sys::fmi2Type, guid: *const c_char, functions: *const sys::fmi2CallbackFunctions| unsafe {
        fmi2Instantiate(name, ty, guid, ptr::null(), functions, 0, 0)
    };
    let cs = sys::fmi2Type_fmi2CoSimulation;
    let last = || log.0.lock().unwrap().last().cloned();
    assert!(inst(ptr::null(), cs, g.as_ptr(), &good).is_null());
    assert!(last().unwrap().message.contains("instanceName"));
    assert!(inst(c"".as_ptr(), cs, g.as_ptr(), &good).is_null());
    assert!(inst(c"x".as_ptr(), cs, ptr::null(), &good).is_null());
    assert!(last().unwrap().message.contains("fmuGUID"));
    assert!(inst(c"x".as_ptr(), cs, c"{not-a-guid}".as_ptr(), &good).is_null());
    assert!(last().unwrap().message.contains("{not-a-guid}"));
    assert!(inst(c"x".as_ptr(), sys::fmi2Type_fmi2ModelExchange, g.as_ptr(), &good).is_null());
    assert!(last().unwrap().message.contains("Co-Simulation"));
    assert!(inst(c"x".as_ptr(), cs, g.as_ptr(), ptr::null()).is_null());
    let mut no_logger = good;
    no_logger.logger = None;
    assert!(inst(c"x".as_ptr(), cs, g.as_ptr(), &no_logger).is_null());
    let mut no_alloc = good;
    no_alloc.allocateMemory = None;
    assert!(inst(c"x".as_ptr(), cs, g.as_ptr(), &no_alloc).is_null());
    assert!(last().unwrap().message.contains("allocateMemory"));
    assert!(log.0.lock().unwrap().iter().all(|m| m.status == ERROR));
    // The same arguments, valid, work.
    let c = inst(c"x".as_ptr(), cs, g.as_ptr(), &good);
    assert!(!c.is_null());
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn null_arrays_and_state_pointers_are_errors() {
    let f = Fmu::started(PLANT);
    let out = vrs_of(PLANT, Causality::Output, Kind::Real);
    let mut buf = vec![0.0; out.len()];
    let mut ints = vec![0; 1];
    unsafe {
        f.expect(fmi2GetReal(f.c, ptr::null(), 2, buf.as_mut_ptr()), ERROR, &["vr", "NULL"]);
        f.expect(fmi2GetReal(f.c, out.as_ptr(), out.len(), ptr::null_mut()), ERROR, &["value", "NULL"]);
        f.expect(fmi2SetReal(f.c, out.as_ptr(), 1, ptr::null()), ERROR, &["value", "NULL"]);
        f.expect(fmi2SetReal(f.c, ptr::null(), 1, buf.as_ptr()), ERROR, &["vr", "NULL"]);
        f.expect(fmi2GetInteger(f.c, ptr::null(), 1, ints.as_mut_ptr()), ERROR, &["vr"]);
        f.expect(fmi2SetBoolean(f.c, ptr::null(), 1, ints.as_ptr()), ERROR, &["vr"]);
        f.expect(fmi2GetString(f.c, out.as_ptr(), 1, ptr::null_mut()), ERROR, &["value"]);
        // nvr = 0 with NULL arrays is a valid no-op.
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(fmi2SetReal(f.c, ptr::null(), 0, ptr::null()), OK);
        // FMU-state pointers.
        f.expect(fmi2GetFMUstate(f.c, ptr::null_mut()), ERROR, &["FMUstate"]);
        f.expect(fmi2SetFMUstate(f.c, ptr::null_mut()), ERROR, &["FMUstate"]);
        f.expect(fmi2FreeFMUstate(f.c, ptr::null_mut()), ERROR, &["FMUstate"]);
        let mut null_state: sys::fmi2FMUstate = ptr::null_mut();
        assert_eq!(fmi2FreeFMUstate(f.c, &mut null_state), OK, "freeing a NULL state is a no-op");
        let mut size = 0usize;
        f.expect(fmi2SerializedFMUstateSize(f.c, ptr::null_mut(), &mut size), ERROR, &["FMUstate"]);
        f.expect(fmi2SerializeFMUstate(f.c, ptr::null_mut(), ptr::null_mut(), 0), ERROR, &["FMUstate"]);
        let s = f.get_state();
        let bytes = f.serialize(s);
        f.expect(fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len(), ptr::null_mut()), ERROR, &["FMUstate"]);
        f.expect(fmi2DeSerializeFMUstate(f.c, ptr::null(), bytes.len(), &mut null_state), ERROR, &["serializedState"]);
        // A pointer that is no FMU state (aligned, readable, wrong magic).
        let mut fake = [0u64; 64];
        let fake_state = fake.as_mut_ptr() as sys::fmi2FMUstate;
        f.expect(fmi2SetFMUstate(f.c, fake_state), ERROR, &["FMUstate"]);
        // Status queries with NULL results.
        f.expect(fmi2GetStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, ptr::null_mut()), ERROR, &["value"]);
        f.expect(fmi2GetRealStatus(f.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, ptr::null_mut()), ERROR, &["value"]);
        f.expect(fmi2GetBooleanStatus(f.c, sys::fmi2StatusKind_fmi2Terminated, ptr::null_mut()), ERROR, &["value"]);
        f.free_state(s);
    }
    // Nothing above broke the instance.
    assert_eq!(f.do_step(0.0, 1e-3), OK);
}

#[test]
fn wrong_references_types_and_causalities_name_the_variable() {
    let f = Fmu::started(PLANT);
    let real = vr(PLANT, "q[1]");
    let int = vr(PLANT, "solver.max_steps");
    let boolean = specs()[PLANT].variables.iter().find(|v| v.kind == Kind::Boolean).expect("a Boolean").clone();
    let fixed = specs()[PLANT]
        .variables
        .iter()
        .find(|v| v.causality == Causality::Parameter && v.variability == Variability::Fixed && v.kind == Kind::Real)
        .unwrap()
        .clone();
    let mut r = [0.0];
    let mut i = [0];
    unsafe {
        f.expect(fmi2GetReal(f.c, [999_999].as_ptr(), 1, r.as_mut_ptr()), ERROR, &["unknown value reference 999999"]);
        f.expect(fmi2SetReal(f.c, [vr(PLANT, "tau[1]"), 999_999].as_ptr(), 2, [0.0, 0.0].as_ptr()), ERROR, &["999999"]);
        f.expect(fmi2GetBoolean(f.c, [real].as_ptr(), 1, i.as_mut_ptr()), ERROR, &["q[1]", "Real", "not Boolean"]);
        f.expect(fmi2GetInteger(f.c, [real].as_ptr(), 1, i.as_mut_ptr()), ERROR, &["q[1]", "not Integer"]);
        f.expect(fmi2GetReal(f.c, [int].as_ptr(), 1, r.as_mut_ptr()), ERROR, &["solver.max_steps", "not Real"]);
        f.expect(fmi2SetInteger(f.c, [boolean.value_reference].as_ptr(), 1, [1].as_ptr()), ERROR, &[&boolean.name, "not Integer"]);
        f.expect(fmi2GetString(f.c, [real].as_ptr(), 1, [ptr::null()].as_mut_ptr()), ERROR, &["q[1]", "String"]);
        f.expect(fmi2SetString(f.c, [999_999].as_ptr(), 1, [c"x".as_ptr()].as_ptr()), ERROR, &["999999"]);
        // Outputs cannot be set; fixed parameters not after initialization.
        f.expect(fmi2SetReal(f.c, [real].as_ptr(), 1, [1.0].as_ptr()), ERROR, &["q[1]", "output"]);
        f.expect(fmi2SetReal(f.c, [fixed.value_reference].as_ptr(), 1, [1.0].as_ptr()), ERROR, &[&fixed.name, "fixed parameter"]);
        f.expect(fmi2SetInteger(f.c, [int].as_ptr(), 1, [7].as_ptr()), ERROR, &["solver.max_steps", "fixed"]);
    }
    // All or nothing: a good vr next to a bad one changes nothing.
    let tau1 = vr(PLANT, "tau[1]");
    assert_eq!(f.set_real(&[tau1], &[0.5]), OK);
    assert_eq!(f.set_real(&[tau1, real], &[9.0, 9.0]), ERROR);
    assert_eq!(f.get_real(&[tau1]).unwrap(), vec![0.5]);
}

// ---------------------------------------------------------------- 7. random call sequences

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }
}

/// The states the model of the state machine distinguishes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum M {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
}

struct Slot {
    fmu: Fmu,
    state: M,
    /// The instance time as the model knows it.
    time: f64,
    /// Whether a stop time was defined: a warning may then come back from fmi2DoStep.
    stop_defined: bool,
    /// Instantiated with loggingOn: its warnings reach the logger (the sequence never toggles
    /// logStatusWarning), so a warning's reason can be checked.
    warnings_logged: bool,
}

struct SavedState {
    unit: usize,
    handle: sys::fmi2FMUstate,
    state: M,
    time: f64,
}

const WILD: [f64; 14] = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, -1e-300, 1e300, -1e300, f64::MAX, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 3.0];

/// A value to set: mostly near the start value, sometimes wild. Knobs that trade accuracy for
/// work (solver limits, generator step) get only benign values, so that a run stays fast; the
/// step-size knob is exercised with wild values in `hybrid_tiny_generator_step_does_not_hang`.
fn random_value(rng: &mut XorShift, unit: usize, vr: u32) -> f64 {
    let v = &specs()[unit].variables[vr as usize];
    let start = v.start.unwrap_or(0.0);
    if v.name.starts_with("solver.") || v.name.contains("max_step") {
        return rng.pick(&[start, start, start * 2.0, start * 0.5]);
    }
    match rng.below(10) {
        0..=5 => start + (rng.below(1000) as f64 - 500.0) * 1e-3,
        6 => start,
        _ => rng.pick(&WILD),
    }
}

fn fmi_state(m: M) -> &'static str {
    match m {
        M::Instantiated => "Instantiated",
        M::Init => "InitializationMode",
        M::StepComplete => "StepComplete",
        M::Terminated => "Terminated",
        M::Error => "Error",
    }
}

/// Whether the layer lets `variable` be set in `state` (FMI 2.0 table, as the layer applies it).
fn settable(unit: usize, vr: u32, state: M) -> bool {
    let Some(v) = specs()[unit].variable(vr) else { return false };
    let before_init = matches!(state, M::Instantiated | M::Init);
    let set_state = matches!(state, M::Instantiated | M::Init | M::StepComplete);
    match (v.causality, v.variability) {
        (_, Variability::Constant) => false,
        (Causality::Parameter, Variability::Fixed) => before_init,
        (Causality::Parameter, _) | (Causality::Input, _) => set_state,
        _ => false,
    }
}

#[test]
fn random_call_sequences_follow_the_state_machine() {
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let mut slots: Vec<Option<Slot>> = (0..6).map(|_| None).collect();
    let mut saved: Vec<SavedState> = Vec::new();
    let mut bytes_pool: Vec<(usize, Vec<u8>, M, f64)> = Vec::new();
    let mut counts = [0usize; 16];
    // One instance per unit to free states whose instance may be gone (a state can only be
    // freed through an instance of its own unit).
    let spare: Vec<Fmu> = (0..3).map(|u| Fmu::new(u, false)).collect();
    let mut steps_ok = 0usize;

    for call in 0..20_000usize {
        let i = rng.below(slots.len());
        let Some(slot) = slots[i].as_mut() else {
            let unit = rng.below(3);
            let logging_on = rng.chance(10);
            let fmu = Fmu::new(unit, logging_on);
            slots[i] = Some(Slot { fmu, state: M::Instantiated, time: 0.0, stop_defined: false, warnings_logged: logging_on });
            continue;
        };
        let f = &slot.fmu;
        let unit = f.unit;
        let nvars = specs()[unit].variables.len() as u32;
        let ctx = |what: &str| format!("call {call}, slot {i}, {} in {:?}: {what}; log {:#?}", specs()[unit].model_identifier, slot.state, f.messages());
        // Weighted so that instances get far enough to simulate: mostly steps, get and set.
        const OPS: [usize; 32] = [0, 1, 2, 0, 1, 2, 3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 5, 5, 5, 6, 6, 7, 7, 8, 9, 10, 11, 12, 13, 14, 15, 5];
        let op = rng.pick(&OPS);
        counts[op] += 1;
        f.clear();
        match op {
            0 => {
                let (start, stop) = (rng.pick(&[0.0, 0.0, 1.0, -5.0, f64::NAN, 1e300]), rng.pick(&[10.0, 0.5, -10.0, f64::NAN]));
                let stop_defined = rng.chance(50);
                let (tolerance_defined, tolerance) = (rng.chance(50), rng.pick(&WILD));
                let s = unsafe { fmi2SetupExperiment(f.c, tolerance_defined as i32, tolerance, start, stop_defined as i32, stop) };
                let args_ok = start.is_finite() && (!stop_defined || stop >= start);
                // An unusable tolerance is ignored with a warning.
                let tolerance_ok = !tolerance_defined || (tolerance > 0.0 && tolerance.is_finite());
                let expected = match (slot.state == M::Instantiated && args_ok, tolerance_ok) {
                    (false, _) => ERROR,
                    (true, true) => OK,
                    (true, false) => sys::fmi2Status_fmi2Warning,
                };
                assert_eq!(s, expected, "{}", ctx("fmi2SetupExperiment"));
                if s != ERROR {
                    slot.time = start;
                    slot.stop_defined = stop_defined;
                }
            }
            1 => {
                let s = unsafe { fmi2EnterInitializationMode(f.c) };
                assert_eq!(s, if slot.state == M::Instantiated { OK } else { ERROR }, "{}", ctx("enter"));
                if s == OK {
                    slot.state = M::Init;
                }
            }
            2 => {
                let s = unsafe { fmi2ExitInitializationMode(f.c) };
                if slot.state == M::Init {
                    // fmi2Warning: e.g. motor start values that qm_start_relaxed ignores.
                    assert!(s == OK || s == WARNING || s == ERROR, "{}", ctx("exit"));
                    slot.state = if s == ERROR { M::Error } else { M::StepComplete };
                } else {
                    assert_eq!(s, ERROR, "{}", ctx("exit"));
                }
            }
            3 | 4 => {
                let t = if rng.chance(90) { slot.time } else { rng.pick(&[slot.time + 1e-3, f64::NAN, -1.0]) };
                let h = if rng.chance(90) { rng.pick(&[1e-3, 1e-3, 2e-3, 1e-4, 0.05]) } else { rng.pick(&[0.0, -1e-3, f64::NAN, f64::INFINITY, 1e-300]) };
                let s = f.do_step(t, h);
                assert!(valid_status(s), "{}", ctx("doStep"));
                let tol = 1e-9 * slot.time.abs().max(1.0);
                let args_ok = t.is_finite() && (t - slot.time).abs() <= tol && h > 0.0 && h.is_finite();
                if slot.state != M::StepComplete || !args_ok {
                    assert_eq!(s, ERROR, "{}", ctx(&format!("doStep({t}, {h}) must be refused")));
                    if slot.state != M::StepComplete {
                        f.assert_logged(ERROR, &["illegal call in state", fmi_state(slot.state)]);
                    }
                } else {
                    match s {
                        OK | WARNING => {
                            steps_ok += 1;
                            let now = f.time();
                            assert!((now - (slot.time + h)).abs() <= 1e-9 * now.abs().max(1.0), "{}", ctx(&format!("time {now}")));
                            // A random tunable value (damping.h0 raised, say) may put the generator in
                            // its singular region: that warning is the controller's documented one
                            // (its message is seen only where warnings are logged).
                            let singular = f.messages().iter().any(|m| m.status == WARNING && m.message.contains("near a singular configuration"));
                            assert!(s == OK || slot.stop_defined || singular || !slot.warnings_logged, "{}", ctx("warning without a stop time"));
                            slot.time = now;
                        }
                        DISCARD => assert_eq!(f.time(), slot.time, "{}", ctx("discard moved the time")),
                        ERROR => slot.state = M::Error,
                        _ => panic!("{}", ctx(&format!("doStep gave {s}"))),
                    }
                }
            }
            5 => {
                // Get of random (possibly invalid) references of a random type.
                let kind = rng.pick(&[Kind::Real, Kind::Integer, Kind::Boolean]);
                let n = rng.below(4);
                let vrs: Vec<u32> = (0..n).map(|_| if rng.chance(95) { rng.below(nvars as usize) as u32 } else { nvars + 7 }).collect();
                let valid = vrs.iter().all(|&vr| specs()[unit].variable(vr).is_some_and(|v| v.kind == kind));
                let mut r = vec![0.0; n];
                let mut x = vec![0; n];
                let s = unsafe {
                    match kind {
                        Kind::Real => fmi2GetReal(f.c, vrs.as_ptr(), n, r.as_mut_ptr()),
                        Kind::Integer => fmi2GetInteger(f.c, vrs.as_ptr(), n, x.as_mut_ptr()),
                        Kind::Boolean => fmi2GetBoolean(f.c, vrs.as_ptr(), n, x.as_mut_ptr()),
                    }
                };
                let state_ok = matches!(slot.state, M::Init | M::StepComplete | M::Terminated | M::Error);
                if !state_ok || !valid {
                    assert_eq!(s, ERROR, "{}", ctx("get must be refused"));
                } else if matches!(slot.state, M::StepComplete | M::Init)
                    && vrs.iter().any(|&vr| specs()[unit].variable(vr).is_some_and(|v| v.causality == Causality::Output))
                {
                    // Outputs are computed here (direct feedthrough; the initialization preview) and
                    // may fail on bad inputs or parameters; parameters and inputs read back always.
                    // fmi2Warning: a warning of the initialization preview (ignored start values).
                    assert!(s == OK || s == WARNING || s == ERROR, "{}", ctx("get"));
                    if s == ERROR {
                        assert!(f.messages().iter().any(|m| m.status == ERROR), "{}", ctx("silent error"));
                    }
                } else {
                    assert_eq!(s, OK, "{}", ctx("get"));
                }
            }
            6 | 7 => {
                // Set a random variable with a matching setter (sometimes a mismatching one).
                let vr = if rng.chance(97) { rng.below(nvars as usize) as u32 } else { nvars + 3 };
                let var_kind = specs()[unit].variable(vr).map(|v| v.kind).unwrap_or(Kind::Real);
                let kind = if rng.chance(90) { var_kind } else { rng.pick(&[Kind::Real, Kind::Integer, Kind::Boolean]) };
                let value = random_value(&mut rng, unit, vr.min(nvars - 1));
                // A tunable parameter set in Step Mode is validated by the unit, which may refuse
                // the value: fmi2Error naming the variable, and the old value stays.
                let tuning = kind == var_kind
                    && kind == Kind::Real
                    && slot.state == M::StepComplete
                    && specs()[unit].variable(vr).is_some_and(|v| v.causality == Causality::Parameter && v.variability == Variability::Tunable);
                let mut old = 0.0;
                if tuning {
                    assert_eq!(unsafe { fmi2GetReal(f.c, &vr, 1, &mut old) }, OK, "{}", ctx("read the tunable parameter"));
                }
                let s = unsafe {
                    match kind {
                        Kind::Real => fmi2SetReal(f.c, &vr, 1, &value),
                        Kind::Integer => fmi2SetInteger(f.c, &vr, 1, &(value as i32)),
                        Kind::Boolean => fmi2SetBoolean(f.c, &vr, 1, &((value != 0.0) as i32)),
                    }
                };
                if tuning && s == ERROR {
                    let name = &specs()[unit].variables[vr as usize].name;
                    assert!(f.messages().iter().any(|m| m.status == ERROR && m.message.contains(name.as_str())), "{}", ctx("refusal names the variable"));
                    let mut back = f64::NAN;
                    assert_eq!(unsafe { fmi2GetReal(f.c, &vr, 1, &mut back) }, OK);
                    assert_eq!(back.to_bits(), old.to_bits(), "{}", ctx("a refused tunable value must not stick"));
                } else {
                    let expected = if kind == var_kind && settable(unit, vr, slot.state) { OK } else { ERROR };
                    assert_eq!(s, expected, "{}", ctx(&format!("set vr {vr} = {value} as {kind:?}")));
                }
                if s == ERROR {
                    assert!(f.messages().iter().any(|m| m.status == ERROR && !m.message.is_empty()), "{}", ctx("no message"));
                }
            }
            8 => {
                let s = unsafe { fmi2Terminate(f.c) };
                assert_eq!(s, if slot.state == M::StepComplete { OK } else { ERROR }, "{}", ctx("terminate"));
                if s == OK {
                    slot.state = M::Terminated;
                }
            }
            9 => {
                assert_eq!(unsafe { fmi2Reset(f.c) }, OK, "{}", ctx("reset"));
                slot.state = M::Instantiated;
                slot.time = 0.0;
                slot.stop_defined = false;
            }
            10 => {
                let mut h: sys::fmi2FMUstate = ptr::null_mut();
                assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut h) }, OK, "{}", ctx("get state"));
                saved.push(SavedState { unit, handle: h, state: slot.state, time: slot.time });
                if saved.len() > 20 {
                    let mut old = saved.remove(0);
                    assert_eq!(unsafe { fmi2FreeFMUstate(spare[old.unit].c, &mut old.handle) }, OK, "{}", ctx("free state"));
                }
            }
            11 if !saved.is_empty() => {
                let k = rng.below(saved.len());
                let s = unsafe { fmi2SetFMUstate(f.c, saved[k].handle) };
                if saved[k].unit == unit {
                    assert_eq!(s, OK, "{}", ctx("set state"));
                    slot.state = saved[k].state;
                    slot.time = saved[k].time;
                    slot.stop_defined = true; // unknown: allow warnings
                } else {
                    assert_eq!(s, ERROR, "{}", ctx("state of another unit"));
                }
            }
            12 if !saved.is_empty() => {
                let k = rng.below(saved.len());
                let mut size = 0usize;
                let s = unsafe { fmi2SerializedFMUstateSize(f.c, saved[k].handle, &mut size) };
                if saved[k].unit != unit {
                    assert_eq!(s, ERROR, "{}", ctx("size of a foreign state"));
                    continue;
                }
                assert_eq!(s, OK, "{}", ctx("size"));
                let short = rng.chance(10) && size > 0;
                let mut bytes = vec![0u8; size];
                let n = if short { rng.below(size) } else { size };
                let s = unsafe { fmi2SerializeFMUstate(f.c, saved[k].handle, bytes.as_mut_ptr() as *mut sys::fmi2Byte, n) };
                assert_eq!(s, if short { ERROR } else { OK }, "{}", ctx("serialize"));
                if !short {
                    bytes_pool.push((unit, bytes, saved[k].state, saved[k].time));
                    if bytes_pool.len() > 20 {
                        bytes_pool.remove(0);
                    }
                }
            }
            13 if !bytes_pool.is_empty() => {
                let k = rng.below(bytes_pool.len());
                let (from, mut bytes, state, time) = bytes_pool[k].clone();
                let corrupt = rng.chance(20);
                if corrupt {
                    let at = rng.below(bytes.len());
                    bytes[at] ^= 1 << rng.below(8);
                }
                let mut h: sys::fmi2FMUstate = ptr::null_mut();
                let s = unsafe { fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len(), &mut h) };
                if from != unit {
                    assert_eq!(s, ERROR, "{}", ctx("deserialize a foreign state"));
                } else if corrupt {
                    assert!(s == OK || s == ERROR, "{}", ctx("deserialize corrupt"));
                    if s == OK {
                        assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut h) }, OK);
                    }
                } else {
                    assert_eq!(s, OK, "{}", ctx("deserialize"));
                    saved.push(SavedState { unit, handle: h, state, time });
                }
            }
            14 => {
                slots[i] = None; // fmi2FreeInstance in Drop
            }
            _ => {
                let on = rng.chance(50);
                let category = rng.pick(&[c"logAll", c"logStatusError", c"logStatusDiscard", c"logEvents", c"nope"]);
                // Only units with events (the plant's contact) declare logEvents.
                let declared = specs()[unit].log_categories.iter().any(|(name, _)| name.as_bytes() == category.to_bytes());
                let s = set_debug_logging(f, on, &[category]);
                assert_eq!(s, if declared { OK } else { ERROR }, "{}", ctx("set debug logging"));
            }
        }
    }
    // Free what is left (states through any instance of their unit, then instances).
    for mut s in saved {
        assert_eq!(unsafe { fmi2FreeFMUstate(spare[s.unit].c, &mut s.handle) }, OK);
    }
    assert!(steps_ok > 500, "the sequence must actually simulate: {steps_ok} good steps; op counts {counts:?}");
}

// ---------------------------------------------------------------- 8. panic containment
// No unit can be made to panic from outside any more (value-reference layouts are not part of
// saved states, and damaged states fail their checksum); the layer's catch_unwind is tested with
// a deliberately panicking unit in src/fmi/abi.rs.

/// Without a size limit, a tiny generator step made one doStep run ~1e297 substeps (a hang).
#[test]
fn hybrid_tiny_generator_step_does_not_hang() {
    let f = Fmu::new(HYBRID, false);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    assert_eq!(f.set_real(&[vr(HYBRID, "generator.max_step")], &[1e-300]), OK);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, OK, "{:?}", f.messages());
    let started = std::time::Instant::now();
    let s = f.do_step(0.0, 1e-3);
    assert!(started.elapsed().as_secs_f64() < 5.0, "doStep took {:?}", started.elapsed());
    assert!(s == DISCARD || s == ERROR, "{s}: {:?}", f.messages());
    f.assert_logged(s, &["generator.max_step"]);
    // With a huge communication step and the default generator step too.
    let g = Fmu::started(HYBRID);
    let started = std::time::Instant::now();
    let s = g.do_step(0.0, 1e300);
    assert!(started.elapsed().as_secs_f64() < 5.0, "doStep took {:?}", started.elapsed());
    assert!(valid_status(s));
}

// ---------------------------------------------------------------- call matrix from the standard

/// The states a Co-Simulation slave of this library can be in when a master calls it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
}

const STATES: [St; 5] = [St::Instantiated, St::Init, St::StepComplete, St::Terminated, St::Error];

/// FMI 2.0.4, section 4.2.4, the table "State Machine of Calling Sequence from Master to Slave",
/// columns instantiated, initializationMode, stepComplete, terminated, error, written out here
/// from the standard (not from the library's masks). Footnoted cells are allowed for the
/// variables the footnote names; the matrix calls them with such variables (for fmi2Set*: a
/// parameter with initial = exact before stepComplete, an input in stepComplete).
fn allowed_by_standard(function: &str, state: St) -> bool {
    use St::*;
    let states: &[St] = match function {
        "fmi2SetDebugLogging" => &[Instantiated, Init, StepComplete, Terminated, Error],
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[Init],
        "fmi2Terminate" => &[StepComplete],
        "fmi2Reset" => &[Instantiated, Init, StepComplete, Terminated, Error],
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" => &[Init, StepComplete, Terminated, Error],
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" => &[Instantiated, Init, StepComplete],
        "fmi2GetFMUstate" | "fmi2SetFMUstate" | "fmi2FreeFMUstate" | "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => &[Instantiated, Init, StepComplete, Terminated, Error],
        "fmi2GetDirectionalDerivative" => &[Init, StepComplete, Terminated, Error],
        "fmi2SetRealInputDerivatives" => &[Instantiated, Init, StepComplete],
        "fmi2GetRealOutputDerivatives" => &[StepComplete, Terminated, Error],
        "fmi2DoStep" => &[StepComplete],
        // Only in stepInProgress, which a slave that never returns fmi2Pending does not enter.
        "fmi2CancelStep" => &[],
        "fmi2GetStatus" | "fmi2GetRealStatus" | "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus" | "fmi2GetStringStatus" => {
            &[StepComplete, Terminated]
        }
        other => panic!("{other} is not in the table"),
    };
    states.contains(&state)
}

/// Functions this library declares unsupported (providesDirectionalDerivative = false,
/// maxOutputDerivativeOrder = 0, no Integer/String status): where the standard allows them
/// they are refused with "not supported", never with "illegal call".
const UNSUPPORTED: &[&str] =
    &["fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2GetIntegerStatus", "fmi2GetStringStatus"];

/// A fresh plant instance driven to `state` from outside, as a master would get there.
fn plant_in(state: St) -> Fmu {
    let f = Fmu::new(PLANT, false);
    let to_step_complete = |f: &Fmu| f.start();
    match state {
        St::Instantiated => {}
        St::Init => {
            assert_eq!(unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0) }, OK);
            assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
        }
        St::StepComplete => to_step_complete(&f),
        St::Terminated => {
            to_step_complete(&f);
            assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
        }
        St::Error => {
            to_step_complete(&f);
            // A torque of NaN makes the step fail for good: fmi2Error and the Error state.
            assert_eq!(f.set_real(&[vr(PLANT, "tau[1]")], &[f64::NAN]), OK);
            assert_eq!(f.do_step(0.0, 1e-3), ERROR);
        }
    }
    f.clear();
    f
}

/// Calls `function` with valid arguments on `f` (in `state`); returns its status.
fn call(f: &Fmu, function: &str, state: St) -> sys::fmi2Status {
    let parameter = vr(PLANT, "link[1].mass");
    let input = vr(PLANT, "tau[1]");
    let output = vr(PLANT, "q[1]");
    let integer = vr(PLANT, "solver.max_steps");
    let boolean = vr(PLANT, "qm_start_relaxed");
    let time = f64::from(0.0);
    // A real is set on a parameter before stepComplete and on an input after (the standard's footnotes).
    let settable_real = if matches!(state, St::StepComplete) { input } else { parameter };
    unsafe {
        match function {
            "fmi2SetDebugLogging" => fmi2SetDebugLogging(f.c, 0, 0, ptr::null()),
            "fmi2SetupExperiment" => fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => fmi2EnterInitializationMode(f.c),
            "fmi2ExitInitializationMode" => fmi2ExitInitializationMode(f.c),
            "fmi2Terminate" => fmi2Terminate(f.c),
            "fmi2Reset" => fmi2Reset(f.c),
            "fmi2GetReal" => {
                let mut v = 0.0;
                fmi2GetReal(f.c, &output, 1, &mut v)
            }
            "fmi2GetInteger" => {
                let mut v = 0;
                fmi2GetInteger(f.c, &integer, 1, &mut v)
            }
            "fmi2GetBoolean" => {
                let mut v = 0;
                fmi2GetBoolean(f.c, &boolean, 1, &mut v)
            }
            "fmi2SetReal" => fmi2SetReal(f.c, &settable_real, 1, &if settable_real == input { 0.5 } else { 10.0 }),
            "fmi2SetInteger" => fmi2SetInteger(f.c, &integer, 1, &100_000),
            "fmi2SetBoolean" => fmi2SetBoolean(f.c, &boolean, 1, &1),
            "fmi2GetFMUstate" => {
                let mut s: sys::fmi2FMUstate = ptr::null_mut();
                let status = fmi2GetFMUstate(f.c, &mut s);
                if !s.is_null() {
                    fmi2FreeFMUstate(f.c, &mut s);
                }
                status
            }
            "fmi2SetFMUstate" | "fmi2FreeFMUstate" | "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" | "fmi2DeSerializeFMUstate" => {
                // A state of this very instance, taken in this state (allowed wherever these are).
                let mut s: sys::fmi2FMUstate = ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(f.c, &mut s), OK, "{:#?}", f.messages());
                let mut size = 0usize;
                assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut size), OK);
                let mut bytes = vec![0u8; size];
                assert_eq!(fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr() as *mut sys::fmi2Byte, size), OK);
                f.clear();
                let status = match function {
                    "fmi2SetFMUstate" => fmi2SetFMUstate(f.c, s),
                    "fmi2FreeFMUstate" => {
                        let status = fmi2FreeFMUstate(f.c, &mut s);
                        s = ptr::null_mut();
                        status
                    }
                    "fmi2SerializedFMUstateSize" => fmi2SerializedFMUstateSize(f.c, s, &mut size),
                    "fmi2SerializeFMUstate" => fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr() as *mut sys::fmi2Byte, size),
                    _ => {
                        let mut back: sys::fmi2FMUstate = ptr::null_mut();
                        let status = fmi2DeSerializeFMUstate(f.c, bytes.as_ptr() as *const sys::fmi2Byte, size, &mut back);
                        if !back.is_null() {
                            fmi2FreeFMUstate(f.c, &mut back);
                        }
                        status
                    }
                };
                if !s.is_null() {
                    fmi2FreeFMUstate(f.c, &mut s);
                }
                status
            }
            "fmi2GetDirectionalDerivative" => {
                let (mut dv, seed) = (0.0, 1.0);
                fmi2GetDirectionalDerivative(f.c, &output, 1, &input, 1, &seed, &mut dv)
            }
            "fmi2SetRealInputDerivatives" => fmi2SetRealInputDerivatives(f.c, &input, 1, &1, &0.0),
            "fmi2GetRealOutputDerivatives" => {
                let mut v = 0.0;
                fmi2GetRealOutputDerivatives(f.c, &output, 1, &1, &mut v)
            }
            "fmi2DoStep" => fmi2DoStep(f.c, time, 1e-3, 1),
            "fmi2CancelStep" => fmi2CancelStep(f.c),
            "fmi2GetStatus" => {
                let mut v = 99;
                fmi2GetStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut v)
            }
            "fmi2GetRealStatus" => {
                let mut v = 0.0;
                fmi2GetRealStatus(f.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut v)
            }
            "fmi2GetIntegerStatus" => {
                let mut v = 0;
                fmi2GetIntegerStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut v)
            }
            "fmi2GetBooleanStatus" => {
                let mut v = 0;
                fmi2GetBooleanStatus(f.c, sys::fmi2StatusKind_fmi2Terminated, &mut v)
            }
            "fmi2GetStringStatus" => {
                let mut v: sys::fmi2String = ptr::null();
                fmi2GetStringStatus(f.c, sys::fmi2StatusKind_fmi2PendingStatus, &mut v)
            }
            other => panic!("no call for {other}"),
        }
    }
}

const MATRIX_FUNCTIONS: &[&str] = &[
    "fmi2SetDebugLogging",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

#[test]
fn every_function_in_every_state_follows_the_standard() {
    let mut mismatches = Vec::new();
    for &function in MATRIX_FUNCTIONS {
        for state in STATES {
            let f = plant_in(state);
            let status = call(&f, function, state);
            let log = f.messages();
            let illegal = log.iter().any(|m| m.message.contains("illegal call"));
            let expected_allowed = allowed_by_standard(function, state);
            // Footnote 6 admits only inputs and tunable parameters in stepComplete: the plant has
            // no Integer or Boolean one, so there the call is refused for the variable, not the state.
            let no_admitted_variable = state == St::StepComplete && matches!(function, "fmi2SetInteger" | "fmi2SetBoolean");
            let ok = match (expected_allowed, UNSUPPORTED.contains(&function) || no_admitted_variable) {
                // Allowed: it succeeds (fmi2Warning included) …
                (true, false) => status == OK || status == WARNING,
                // … or it is refused for its own reason (unsupported, no such status, a fixed
                // parameter), logged, and not as an illegal call.
                (true, true) => status == ERROR && !illegal && !log.is_empty(),
                (false, _) => status == ERROR && illegal,
            };
            if !ok {
                mismatches.push(format!("{function} in {state:?}: status {status}, allowed by the standard: {expected_allowed}, log {:?}", log.iter().map(|m| &m.message).collect::<Vec<_>>()));
            }
        }
    }
    assert!(mismatches.is_empty(), "{} calls disagree with FMI 2.0.4 section 4.2.4:\n{}", mismatches.len(), mismatches.join("\n"));
}

/// Terminate, Reset and FreeInstance in the orders a master may use them, after an error too:
/// each ends in a state from which a new run (or freeing) works.
#[test]
fn terminate_reset_and_free_in_every_order() {
    let fresh_run = |f: &Fmu| {
        f.start();
        assert_eq!(f.do_step(0.0, 1e-3), OK, "{:#?}", f.messages());
    };
    for start in [St::StepComplete, St::Error, St::Terminated, St::Init, St::Instantiated] {
        // Reset, then a whole new run.
        let f = plant_in(start);
        assert_eq!(unsafe { fmi2Reset(f.c) }, OK, "reset from {start:?}");
        fresh_run(&f);
        // Terminate where allowed, then reset and run again.
        let f = plant_in(start);
        let terminated = unsafe { fmi2Terminate(f.c) };
        assert_eq!(terminated == OK, start == St::StepComplete, "terminate from {start:?}");
        assert_eq!(unsafe { fmi2Terminate(f.c) }, ERROR, "a second terminate is illegal");
        assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
        fresh_run(&f);
        assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
        // Free without terminate (the Fmu's Drop), from every state.
        drop(plant_in(start));
    }
}

// ---------------------------------------------------------------- concurrency and determinism

const COMPENSATION: usize = 3;
const IMPACT: usize = 4;
const CONTROLLERS: [usize; 3] = [HYBRID, COMPENSATION, IMPACT];

#[test]
fn unit_indices_follow_the_catalog() {
    let names: Vec<&str> = specs().iter().map(|s| s.model_identifier.as_str()).collect();
    assert_eq!(names[PLANT], "FlexArm");
    assert_eq!(names[TRAJECTORY], "CartesianTrajectory");
    assert_eq!(names[HYBRID], "HybridCartesianJoint");
    assert_eq!(names[COMPENSATION], "FlexCompensation");
    assert_eq!(names[IMPACT], "ImpactImpedance");
}

/// The name of a variable of `unit` by value reference.
fn name_of(unit: usize, vr: u32) -> String {
    specs()[unit].variables.iter().find(|v| v.value_reference == vr).unwrap().name.clone()
}

/// A Gauss–Seidel closed loop trajectory → controller → plant, 300 steps of 1 ms, with a
/// constant torque disturbance `disturbance` (so that the runs differ from each other).
/// Returns the bits of every status and every output of all three units after every step.
fn closed_loop_bits(controller: usize, disturbance: f64) -> Vec<u64> {
    let trajectory = Fmu::started(TRAJECTORY);
    let ctrl = Fmu::started(controller);
    let plant = Fmu::started(PLANT);
    // Controller inputs by name from the plant's or the trajectory's outputs.
    let outputs = |unit: usize| vrs_of(unit, Causality::Output, Kind::Real);
    let mut wiring: Vec<(usize, u32, u32)> = Vec::new(); // (source unit, source vr, controller vr)
    for input in vrs_of(controller, Causality::Input, Kind::Real) {
        let name = name_of(controller, input);
        for source in [PLANT, TRAJECTORY] {
            if let Some(v) = specs()[source].by_name(&name) {
                if v.causality == Causality::Output {
                    wiring.push((source, v.value_reference, input));
                }
            }
        }
    }
    assert!(wiring.len() >= 10, "controller {controller}: only {} inputs wired", wiring.len());
    let tau_out: Vec<u32> = (1..=flexarm::JOINTS).map(|i| vr(controller, &format!("tau[{i}]"))).collect();
    let tau_in: Vec<u32> = (1..=flexarm::JOINTS).map(|i| vr(PLANT, &format!("tau[{i}]"))).collect();
    let mut bits = Vec::new();
    let h = 1e-3;
    for k in 0..300 {
        let t = k as f64 * h;
        for (source, from, to) in &wiring {
            let f = if *source == PLANT { &plant } else { &trajectory };
            let value = f.get_real(&[*from]).unwrap()[0];
            assert_eq!(ctrl.set_real(&[*to], &[value]), OK);
        }
        let mut tau = vec![0.0; tau_out.len()];
        let status = unsafe { fmi2GetReal(ctrl.c, tau_out.as_ptr(), tau_out.len(), tau.as_mut_ptr()) };
        assert!(status == OK || status == WARNING, "controller {controller} t = {t}: {status} {:?}", ctrl.messages());
        bits.push(status as u64);
        let tau: Vec<f64> = tau.iter().map(|x| x + disturbance).collect();
        assert_eq!(plant.set_real(&tau_in, &tau), OK);
        for f in [&trajectory, &ctrl, &plant] {
            let s = f.do_step(t, h);
            assert!(s == OK || s == WARNING, "{} t = {t}: {s} {:?}", specs()[f.unit].model_identifier, f.messages());
            bits.push(s as u64);
        }
        for (f, unit) in [(&trajectory, TRAJECTORY), (&ctrl, controller), (&plant, PLANT)] {
            bits.extend(f.get_real(&outputs(unit)).unwrap().iter().map(|x| x.to_bits()));
        }
    }
    bits
}

/// The scenario run by thread `i` of 8: every controller, different disturbances.
fn scenario(i: usize) -> (usize, f64) {
    (CONTROLLERS[i % CONTROLLERS.len()], 0.01 * i as f64)
}

#[test]
fn eight_threads_give_the_bits_of_eight_sequential_runs() {
    let sequential: Vec<Vec<u64>> = (0..8).map(|i| closed_loop_bits(scenario(i).0, scenario(i).1)).collect();
    let threads: Vec<_> = (0..8)
        .map(|i| {
            std::thread::spawn(move || {
                let (controller, disturbance) = scenario(i);
                closed_loop_bits(controller, disturbance)
            })
        })
        .collect();
    let parallel: Vec<Vec<u64>> = threads.into_iter().map(|t| t.join().expect("thread")).collect();
    for i in 0..8 {
        assert_eq!(sequential[i].len(), parallel[i].len());
        let first = sequential[i].iter().zip(&parallel[i]).position(|(a, b)| a != b);
        assert_eq!(first, None, "run {i} ({}) differs on threads", specs()[scenario(i).0].model_identifier);
    }
    // The runs really differ from each other (the comparison is not between constants).
    assert_ne!(sequential[0], sequential[3]);
}

#[test]
fn two_runs_of_a_scenario_are_bit_identical() {
    for controller in CONTROLLERS {
        assert_eq!(closed_loop_bits(controller, 0.0), closed_loop_bits(controller, 0.0), "{}", specs()[controller].model_identifier);
    }
}

// ---------------------------------------------------------------- forbidden parameters, every unit

/// Values no parameter may take: non-finite ones, and one step outside a declared bound.
fn forbidden_values(v: &flexarm::units::Variable) -> Vec<f64> {
    let mut bad = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    if let Some(min) = v.min.filter(|m| m.is_finite()) {
        bad.push(min - 1.0);
    }
    if let Some(max) = v.max.filter(|m| m.is_finite()) {
        bad.push(max + 1.0);
    }
    bad
}

/// Sets `value` on `name` in Initialization Mode; returns the status of the set or of
/// fmi2ExitInitializationMode, whichever refused it (OK if neither), and the instance.
fn initialize_with(unit: usize, settings: &[(&str, f64)]) -> (Fmu, sys::fmi2Status) {
    // Logging on, so that warnings are logged too.
    let f = Fmu::new(unit, true);
    assert_eq!(unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0) }, OK);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    for (name, value) in settings {
        let s = f.set_real(&[vr(unit, name)], &[*value]);
        if s != OK {
            return (f, s);
        }
    }
    let s = unsafe { fmi2ExitInitializationMode(f.c) };
    (f, s)
}

/// After a refused parameter: Reset, start again with the defaults, take a step.
fn assert_usable_after_reset(f: &Fmu) {
    assert_eq!(unsafe { fmi2Reset(f.c) }, OK, "{:?}", f.messages());
    f.start();
    let s = f.do_step(0.0, 1e-3);
    assert!(s == OK || s == WARNING, "{s}: {:?}", f.messages());
}

#[test]
fn every_forbidden_parameter_is_an_error_that_names_it() {
    for unit in 0..specs().len() {
        let mut refused = 0;
        for v in specs()[unit].variables.iter().filter(|v| v.causality == Causality::Parameter && v.kind == Kind::Real) {
            for bad in forbidden_values(v) {
                let (f, status) = initialize_with(unit, &[(&v.name, bad)]);
                // The plant ignores qm_start, dqm_start while qm_start_relaxed = 1 (the default) and says so
                // with a warning naming it; with qm_start_relaxed = 0 it is an error (below).
                let expected = if unit == PLANT && (v.name.starts_with("qm_start[") || v.name.starts_with("dqm_start[")) { WARNING } else { ERROR };
                assert_eq!(status, expected, "{} {} = {bad} was accepted", specs()[unit].model_identifier, v.name);
                f.assert_logged(expected, &[&v.name]);
                if expected == WARNING {
                    let f = Fmu::new(unit, false);
                    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
                    let relaxed = [vr(PLANT, "qm_start_relaxed")];
                    assert_eq!(unsafe { fmi2SetBoolean(f.c, relaxed.as_ptr(), 1, [0].as_ptr()) }, OK);
                    assert_eq!(f.set_real(&[v.value_reference], &[bad]), OK);
                    f.expect(unsafe { fmi2ExitInitializationMode(f.c) }, ERROR, &[&v.name]);
                    assert_usable_after_reset(&f);
                }
                assert_usable_after_reset(&f);
                refused += 1;
            }
        }
        assert!(refused >= 50, "{}: only {refused} cases", specs()[unit].model_identifier);
    }
}

#[test]
fn forbidden_physical_parameters_name_the_variable() {
    let cases: &[(usize, &[(&str, f64)], &str)] = &[
        (PLANT, &[("link[2].mass", -1.0)], "link[2].mass"),
        (PLANT, &[("link[1].length", 0.0)], "link[1].length"),
        (PLANT, &[("surface.normal[1]", 1.0), ("surface.normal[2]", 1.0)], "surface.normal"),
        (PLANT, &[("surface.normal[1]", 0.6), ("surface.normal[2]", 0.6)], "unit vector"),
        (TRAJECTORY, &[("duration", 0.0)], "duration"),
        (HYBRID, &[("beta_p", f64::NAN)], "beta_p"),
        (HYBRID, &[("model.link[3].length", 0.0)], "model.link[3].length"),
        (COMPENSATION, &[("model.link[1].mass", -10.0)], "model.link[1].mass"),
        (COMPENSATION, &[("lambda", f64::NAN)], "lambda"),
        (IMPACT, &[("surface.normal[1]", 0.0), ("surface.normal[2]", 2.0)], "surface.normal"),
        (IMPACT, &[("model.link[2].mass", -1.0)], "model.link[2].mass"),
    ];
    for (unit, settings, needle) in cases {
        let settings: Vec<(&str, f64)> = settings.iter().filter(|(name, _)| specs()[*unit].by_name(name).is_some()).copied().collect();
        let (f, status) = initialize_with(*unit, &settings);
        assert_eq!(status, ERROR, "{} {settings:?} was accepted", specs()[*unit].model_identifier);
        f.assert_logged(ERROR, &[needle]);
        assert_usable_after_reset(&f);
    }
}

#[test]
fn a_forbidden_tunable_parameter_in_step_mode_keeps_the_previous_value() {
    for unit in 0..specs().len() {
        let tunable: Vec<&flexarm::units::Variable> = specs()[unit]
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter && v.variability == Variability::Tunable && v.kind == Kind::Real)
            .collect();
        for v in tunable {
            let f = Fmu::started(unit);
            let before = f.get_real(&[v.value_reference]).unwrap();
            f.clear();
            let status = f.set_real(&[v.value_reference], &[f64::NAN]);
            assert_eq!(status, ERROR, "{} {} = NaN in Step Mode", specs()[unit].model_identifier, v.name);
            f.assert_logged(ERROR, &[&v.name]);
            assert_eq!(f.get_real(&[v.value_reference]).unwrap(), before, "{}", v.name);
            let s = f.do_step(0.0, 1e-3);
            assert!(s == OK || s == WARNING, "{} after a refused {}: {s} {:?}", specs()[unit].model_identifier, v.name, f.messages());
        }
    }
}

// ---------------------------------------------------------------- a failed step, every unit

#[test]
fn a_failed_step_keeps_the_last_good_state_retrievable() {
    for unit in 0..specs().len() {
        let name = &specs()[unit].model_identifier;
        let f = Fmu::started(unit);
        for k in 0..5 {
            let s = f.do_step(k as f64 * 1e-3, 1e-3);
            assert!(s == OK || s == WARNING, "{name}: {s}");
        }
        let t = f.time();
        let saved = f.get_state();
        let saved_bytes = f.serialize(saved);
        let before: Vec<u64> = f.outputs().iter().map(|x| x.to_bits()).collect();
        // A NaN input where the unit has one; the trajectory has none, so it gets a step it
        // cannot take instead (a negative size).
        let inputs = vrs_of(unit, Causality::Input, Kind::Real);
        f.clear();
        let failed = if let Some(&input) = inputs.first() {
            assert_eq!(f.set_real(&[input], &[f64::NAN]), OK);
            f.do_step(t, 1e-3)
        } else {
            f.do_step(t, -1e-3)
        };
        assert!(failed == ERROR || failed == DISCARD, "{name}: a failed step returned {failed}");
        assert!(f.messages().iter().any(|m| m.status == failed), "{name}: nothing logged");
        if failed == DISCARD {
            assert_eq!(f.time(), t, "{name}: the time moved");
        }
        // The last good state is still there: the one saved, bit for bit, restorable, steppable.
        let again = f.get_state();
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, saved) }, OK, "{name}: {:?}", f.messages());
        let restored = f.get_state();
        assert_eq!(f.serialize(restored), saved_bytes, "{name}");
        let after: Vec<u64> = f.outputs().iter().map(|x| x.to_bits()).collect();
        assert_eq!(after, before, "{name}: outputs after restoring");
        assert_eq!(f.time(), t, "{name}: time after restoring");
        let s = f.do_step(t, 1e-3);
        assert!(s == OK || s == WARNING, "{name} after restoring: {s} {:?}", f.messages());
        for h in [saved, again, restored] {
            f.free_state(h);
        }
    }
}

// ---------------------------------------------------------------- through the stretched singularity

/// Sets parameters by name in Initialization Mode, whatever their type.
fn set_by_name(f: &Fmu, settings: &[(&str, f64)]) {
    for (name, value) in settings {
        let v = specs()[f.unit].by_name(name).unwrap_or_else(|| panic!("no variable {name}"));
        let r = [v.value_reference];
        let s = match v.kind {
            Kind::Real => f.set_real(&r, &[*value]),
            Kind::Integer => f.set_integer(&r, &[*value as i32]),
            Kind::Boolean => unsafe { fmi2SetBoolean(f.c, r.as_ptr(), 1, [*value as i32].as_ptr()) },
        };
        assert_eq!(s, OK, "{name} = {value}: {:?}", f.messages());
    }
}

fn started_with(unit: usize, settings: &[(&str, f64)]) -> Fmu {
    let f = Fmu::new(unit, true);
    assert_eq!(unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0) }, OK);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    set_by_name(&f, settings);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, OK, "{:?}", f.messages());
    f
}

#[derive(Debug)]
struct SingularRun {
    max_abs_tau: f64,
    warnings: usize,
    steps: usize,
    final_tip_x: f64,
    /// The plant's largest link rate |q̇_i| at the end: the arm at rest, or still moving.
    final_rate: f64,
    /// The first refused call, if any.
    failure: Option<String>,
}

/// A Gauss–Seidel loop along the line from the tip's start (2, 0) to (`end_x`, 0) in 2 s,
/// then holding, `seconds` in all at h = 1 ms, with the controller's `ctrl_settings`.
fn through_the_singularity(controller: usize, end_x: f64, seconds: f64, ctrl_settings: &[(&str, f64)]) -> SingularRun {
    let rigid: &[(&str, f64)] = &[
        ("joint[1].elastic", 0.0), ("joint[2].elastic", 0.0), ("joint[3].elastic", 0.0),
        ("motor[1].inertia", 0.0), ("motor[2].inertia", 0.0), ("motor[3].inertia", 0.0),
    ];
    // ImpactImpedance is the chapter-4 law for the rigid arm without rotors, FlexCompensation
    // the chapter-6 one for joints 1, 2 rigid and 3 elastic (S6); HybridCartesianJoint drives
    // the default all-elastic thesis arm.
    let s6: &[(&str, f64)] = &[("joint[1].elastic", 0.0), ("joint[2].elastic", 0.0)];
    let plant = started_with(PLANT, match controller { IMPACT => rigid, COMPENSATION => s6, _ => &[] });
    let trajectory = started_with(TRAJECTORY, &[("shape", 1.0), ("duration", 2.0), ("line.start[1]", 2.0), ("line.start[2]", 0.0), ("line.end[1]", end_x), ("line.end[2]", 0.0)]);
    let mut settings: Vec<(&str, f64)> = ctrl_settings.to_vec();
    if controller == COMPENSATION {
        settings.extend([("model.joint[1].elastic", 0.0), ("model.joint[2].elastic", 0.0)]);
    }
    let ctrl = started_with(controller, &settings);
    let mut wiring: Vec<(usize, u32, u32)> = Vec::new();
    for input in vrs_of(controller, Causality::Input, Kind::Real) {
        let name = name_of(controller, input);
        for source in [PLANT, TRAJECTORY] {
            if let Some(v) = specs()[source].by_name(&name).filter(|v| v.causality == Causality::Output) {
                wiring.push((source, v.value_reference, input));
            }
        }
    }
    let tau_out: Vec<u32> = (1..=flexarm::JOINTS).map(|i| vr(controller, &format!("tau[{i}]"))).collect();
    let tau_in: Vec<u32> = (1..=flexarm::JOINTS).map(|i| vr(PLANT, &format!("tau[{i}]"))).collect();
    let h = 1e-3;
    let steps = (seconds / h).round() as usize;
    let mut run = SingularRun { max_abs_tau: 0.0, warnings: 0, steps: 0, final_tip_x: f64::NAN, final_rate: f64::NAN, failure: None };
    let name = &specs()[controller].model_identifier;
    for k in 0..steps {
        let t = k as f64 * h;
        for (source, from, to) in &wiring {
            let f = if *source == PLANT { &plant } else { &trajectory };
            assert_eq!(ctrl.set_real(&[*to], &f.get_real(&[*from]).unwrap()), OK);
        }
        let mut tau = vec![0.0; tau_out.len()];
        let status = unsafe { fmi2GetReal(ctrl.c, tau_out.as_ptr(), tau_out.len(), tau.as_mut_ptr()) };
        assert!(status == OK || status == WARNING, "{name} t = {t}: {status} {:?}", ctrl.messages());
        run.warnings += (status == WARNING) as usize;
        assert!(tau.iter().all(|x| x.is_finite()), "{name} t = {t}: tau = {tau:?}");
        run.max_abs_tau = tau.iter().fold(run.max_abs_tau, |m, x| m.max(x.abs()));
        assert_eq!(plant.set_real(&tau_in, &tau), OK);
        for f in [&trajectory, &ctrl, &plant] {
            let s = f.do_step(t, h);
            if !(s == OK || s == WARNING) {
                let last = f.messages().last().map(|m| m.message.clone()).unwrap_or_default();
                run.failure = Some(format!("{} at t = {t}: status {s}: {last}", specs()[f.unit].model_identifier));
                break;
            }
            run.warnings += (s == WARNING) as usize;
            f.clear();
        }
        if run.failure.is_some() {
            break;
        }
        run.steps += 1;
    }
    run.final_tip_x = plant.get_real(&[vr(PLANT, "tip[1]")]).unwrap()[0];
    let rates: Vec<u32> = (1..=flexarm::JOINTS).map(|i| vr(PLANT, &format!("dq[{i}]"))).collect();
    run.final_rate = plant.get_real(&rates).unwrap().iter().fold(0.0, |m: f64, x| m.max(x.abs()));
    run
}

/// The torque bound of the singularity tests (README, Verification): along a reachable line
/// into the stretched pose, and along one that leaves the workspace (the arm stays stretched
/// while the reference runs away from it).
const SINGULAR_TAU_LIMIT_REACHABLE: f64 = 1e4;
const SINGULAR_TAU_LIMIT_UNREACHABLE: f64 = 1e6;
/// 3 s after the reference stopped the arm is at rest, not whirling round its self-motion loop
/// (without the self-motion damping the chapter-5 and -6 controllers end at 0.15–7.5 rad/s).
const SINGULAR_FINAL_RATE_LIMIT: f64 = 0.1;

fn assert_passes_the_singularity(controller: usize, ctrl_settings: &[(&str, f64)]) {
    for (end_x, limit) in [(2.9999, SINGULAR_TAU_LIMIT_REACHABLE), (3.0, SINGULAR_TAU_LIMIT_REACHABLE), (3.2, SINGULAR_TAU_LIMIT_UNREACHABLE)] {
        let run = through_the_singularity(controller, end_x, 5.0, ctrl_settings);
        let name = &specs()[controller].model_identifier;
        eprintln!("{name} {ctrl_settings:?}, line to ({end_x}, 0): {run:?}");
        assert_eq!(run.failure, None, "{name}, line to ({end_x}, 0): the run stopped");
        assert_eq!(run.steps, 5000);
        assert!(run.max_abs_tau <= limit, "{name}, line to ({end_x}, 0): |tau| reached {:.3e} N.m", run.max_abs_tau);
        assert!(run.warnings > 0, "{name}, line to ({end_x}, 0): no warning at the singularity");
        assert!(run.final_tip_x > 2.98, "{name}, line to ({end_x}, 0): the tip ended at x = {}", run.final_tip_x);
        assert!(run.final_rate < SINGULAR_FINAL_RATE_LIMIT, "{name}, line to ({end_x}, 0): the arm still moves at {:.3e} rad/s", run.final_rate);
    }
}

#[test]
fn impact_impedance_passes_the_stretched_singularity() {
    assert_passes_the_singularity(IMPACT, &[]);
}

/// At the defaults: inside the singular region (h < (damping.h0·R)² = 1 m² on the thesis arm) the
/// damped least squares with α₀ = 0.1 m² and the self-motion damping of 20/s. Before the self-motion damping (issue 10),
/// at h₀ = 0.05, |τ| grew to 3e23 N·m with no warning and the plant discarded at t = 1.837 s:
/// the joint rate that unbends the arm stayed as self-motion and the arm whirled through the
/// stretched pose while h was still above 0.12.
#[test]
fn hybrid_with_default_damping_passes_the_stretched_singularity() {
    assert_passes_the_singularity(HYBRID, &[]);
}

/// The joint-range criterion of S5-ellipse (ξ = −λq, λ = 0.2): a potential for the self-motion,
/// still without damping of its own.
#[test]
fn hybrid_with_the_joint_range_criterion_passes_the_stretched_singularity() {
    assert_passes_the_singularity(HYBRID, &[("criterion", 2.0), ("lambda", 0.2)]);
}

/// At the defaults: inside the kinematic singular region (w < (jacobian.w0·R)² = 0.35 m² on this
/// 3 m arm) the damped J⁺
/// and the self-motion damping of 20/s. Before the self-motion damping (issue 10), at
/// w₀ = 0.05, |τ| grew to 1e19 N·m with no warning and the controller's integration discarded
/// at t = 1.842 s, for the same reason as in the chapter-5 controller.
#[test]
fn flex_compensation_with_default_damping_passes_the_stretched_singularity() {
    assert_passes_the_singularity(COMPENSATION, &[]);
}

/// With the region entered earlier than by default (w < 1 m² instead of 0.35 m², α₀ = 0.1 m²
/// instead of 0.01 m²; w₀ = (jacobian.w0·R)², α₀ = jacobian.alpha0·R², R = 3 m).
#[test]
fn flex_compensation_with_early_damping_passes_the_stretched_singularity() {
    assert_passes_the_singularity(COMPENSATION, &[("jacobian.w0", 1.0 / 3.0), ("jacobian.alpha0", 0.1 / 9.0)]);
}
