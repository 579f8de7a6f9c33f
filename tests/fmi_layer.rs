//! The FMI 2.0 CS layer tested through the packed FMUs, as a master would use them: through the
//! `fmi` crate, and through raw fmi-sys bindings where the `fmi` crate cannot express a call
//! (NULL pointers) or cannot cross threads (its `Instance` is not `Send`).
//!
//! The FMUs are built once per test run with `fmu_build` into `target/fmi-layer-test/` (its own
//! target directory, so that the outer `cargo test` lock is not needed); set
//! `FLEXARM_FMU_DIR=<dir with the .fmu files>` to test prebuilt FMUs instead.
//! The tests only use the variable tables (`flexarm::units::catalog(3)`), not unit internals.
mod common;
use common::fmu_dir;
use std::ffi::{CString, c_void};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, binding as sys};
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};
use flexarm::units::{Causality, Kind, ModelSpec, Variability};

// ---------------------------------------------------------------- building and loading


fn specs() -> Vec<ModelSpec> {
    flexarm::units::catalog(3)
}

fn fmu_path(spec: &ModelSpec) -> PathBuf {
    fmu_dir().join(format!("{}.fmu", spec.model_identifier))
}

fn import(spec: &ModelSpec) -> Fmi2Import {
    fmi::import::from_path(fmu_path(spec)).expect("import FMU")
}

// ---------------------------------------------------------------- log capture

/// Collects everything the FMUs log (the `fmi` crate forwards the FMI logger to `log`, with
/// the instance name as target).
struct Capture(Mutex<Vec<(String, String)>>);

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if let Ok(mut v) = self.0.lock() {
            v.push((record.target().to_string(), record.args().to_string()));
        }
    }
    fn flush(&self) {}
}

fn capture() -> &'static Capture {
    static CAPTURE: OnceLock<&'static Capture> = OnceLock::new();
    CAPTURE.get_or_init(|| {
        let capture: &'static Capture = Box::leak(Box::new(Capture(Mutex::new(Vec::new()))));
        let _ = log::set_logger(capture);
        log::set_max_level(log::LevelFilter::Trace);
        capture
    })
}

fn logged(instance: &str) -> Vec<String> {
    capture().0.lock().map(|v| v.iter().filter(|(t, _)| t == instance).map(|(_, m)| m.clone()).collect()).unwrap_or_default()
}

fn assert_logged(instance: &str, needle: &str) {
    let messages = logged(instance);
    assert!(messages.iter().any(|m| m.contains(needle)), "no log message containing {needle:?} for {instance}; got {messages:#?}");
}

// ---------------------------------------------------------------- helpers over the spec

struct Vars {
    inputs: Vec<(u32, f64)>,
    outputs: Vec<u32>,
    fixed_real_parameter: Option<u32>,
    any_real: u32,
}

fn vars(spec: &ModelSpec) -> Vars {
    let real = |c: Causality| spec.variables.iter().filter(move |v| v.kind == Kind::Real && v.causality == c);
    Vars {
        inputs: real(Causality::Input).map(|v| (v.value_reference, v.start.unwrap_or(0.0))).collect(),
        outputs: real(Causality::Output).map(|v| v.value_reference).collect(),
        fixed_real_parameter: real(Causality::Parameter).find(|v| v.variability == Variability::Fixed).map(|v| v.value_reference),
        any_real: spec.variables.iter().find(|v| v.kind == Kind::Real).map(|v| v.value_reference).expect("a Real variable"),
    }
}

/// Inputs for step k: start value plus a small, varying offset.
fn inputs_at(vars: &Vars, k: usize, scale: f64) -> Vec<f64> {
    vars.inputs.iter().enumerate().map(|(i, (_, start))| start + scale * (0.1 + 0.05 * i as f64) * ((k as f64) * 0.3).sin()).collect()
}

const H: f64 = 1e-3;

fn is_error<T>(r: Result<T, Fmi2Error>) -> bool {
    matches!(r, Err(Fmi2Error::Error))
}

fn start(instance: &mut InstanceCS) {
    FmiInstance::enter_initialization_mode(&mut *instance, None, 0.0, None).expect("enter initialization mode");
    FmiInstance::exit_initialization_mode(&mut *instance).expect("exit initialization mode");
}

/// Steps `n` times from `t0` applying inputs_at(k0 + k); returns the outputs after each step.
fn run(instance: &mut InstanceCS, vars: &Vars, t0: f64, k0: usize, n: usize, scale: f64) -> Vec<Vec<f64>> {
    let vrs: Vec<u32> = vars.inputs.iter().map(|(vr, _)| *vr).collect();
    let mut trace = Vec::new();
    let mut t = t0;
    for k in k0..k0 + n {
        instance.set_real(&vrs, &inputs_at(vars, k, scale)).expect("set inputs");
        instance.do_step(t, H, true).expect("do step");
        t += H;
        let mut out = vec![0.0; vars.outputs.len()];
        instance.get_real(&vars.outputs, &mut out).expect("get outputs");
        trace.push(out);
    }
    trace
}

fn bits(trace: &[Vec<f64>]) -> Vec<Vec<u64>> {
    trace.iter().map(|row| row.iter().map(|x| x.to_bits()).collect()).collect()
}

// ---------------------------------------------------------------- tests

#[test]
fn correct_call_sequence() {
    capture();
    for spec in specs() {
        let import = import(&spec);
        assert_eq!(import.model_description().guid, flexarm::fmi::guid(&spec));
        let v = vars(&spec);
        let mut instance = import.instantiate_cs("sequence", false, true).expect("instantiate");
        assert_eq!(Common::get_version(&instance), "2.0");
        assert_eq!(Common::get_types_platform(&instance), "default");
        FmiInstance::set_debug_logging(&mut instance, true, &["logAll"]).expect("set debug logging");
        // Start values and inputs may be set in Instantiated.
        let vrs: Vec<u32> = v.inputs.iter().map(|(vr, _)| *vr).collect();
        let starts: Vec<f64> = v.inputs.iter().map(|(_, s)| *s).collect();
        instance.set_real(&vrs, &starts).expect("set inputs in Instantiated");
        start(&mut instance);
        let trace = run(&mut instance, &v, 0.0, 0, 20, 1.0);
        assert!(trace.iter().flatten().all(|x| x.is_finite()));
        assert_eq!(instance.last_successful_time().expect("last successful time"), 20.0 * H);
        assert!(!instance.terminated().expect("terminated status"));
        // Variable step sizes are fine.
        instance.do_step(20.0 * H, 0.5 * H, true).expect("half step");
        instance.do_step(20.5 * H, 2.0 * H, true).expect("double step");
        FmiInstance::terminate(&mut instance).expect("terminate");
        let mut out = vec![0.0; v.outputs.len()];
        instance.get_real(&v.outputs, &mut out).expect("get after terminate");
        // Reset brings back Instantiated with start values; a second run is identical.
        FmiInstance::reset(&mut instance).expect("reset");
        start(&mut instance);
        assert_eq!(bits(&run(&mut instance, &v, 0.0, 0, 20, 1.0)), bits(&trace));
        assert_logged("sequence", "fmi2DoStep(t = 0.0, h = 0.001)");
    }
}

#[test]
fn illegal_calls_are_errors() {
    capture();
    for spec in specs() {
        let import = import(&spec);
        let v = vars(&spec);
        let mut instance = import.instantiate_cs("illegal", false, false).expect("instantiate");
        // Stepping before initialization.
        assert!(is_error(instance.do_step(0.0, H, true)));
        assert_logged("illegal", "fmi2DoStep: illegal call in state Instantiated");
        assert!(is_error(FmiInstance::exit_initialization_mode(&mut instance)));
        assert_logged("illegal", "fmi2ExitInitializationMode: illegal call in state Instantiated");
        let mut out = vec![0.0; 1];
        assert!(is_error(instance.get_real(&v.outputs[..1], &mut out)));
        assert_logged("illegal", "fmi2GetReal: illegal call in state Instantiated");
        assert!(is_error(FmiInstance::terminate(&mut instance)));
        // Unknown category.
        assert!(FmiInstance::set_debug_logging(&mut instance, true, &["noSuchCategory"]).is_err());
        assert_logged("illegal", "unknown log category \"noSuchCategory\"");

        start(&mut instance);
        assert!(is_error(FmiInstance::enter_initialization_mode(&mut instance, None, 0.0, None)));
        assert_logged("illegal", "fmi2SetupExperiment: illegal call in state StepComplete");
        // Setting an output.
        assert!(is_error(instance.set_real(&v.outputs[..1], &[1.0])));
        let name = &spec.variables[v.outputs[0] as usize].name;
        assert_logged("illegal", &format!("variable {name} (vr {}) has causality output", v.outputs[0]));
        // A fixed parameter after initialization.
        if let Some(p) = v.fixed_real_parameter {
            assert!(is_error(instance.set_real(&[p], &[1.0])));
            assert_logged("illegal", "is a fixed parameter");
        }
        // Type mismatch and unknown value reference.
        let mut b = [0];
        assert!(is_error(instance.get_boolean(&[v.any_real], &mut b)));
        let real_name = &spec.variables[v.any_real as usize].name;
        assert_logged("illegal", &format!("fmi2GetBoolean: variable {real_name} (vr {}) is Real, not Boolean", v.any_real));
        let unknown = spec.variables.len() as u32 + 7;
        assert!(is_error(instance.get_real(&[unknown], &mut out)));
        assert_logged("illegal", &format!("fmi2GetReal: unknown value reference {unknown}"));
        // Wrong communication point, bad step sizes.
        assert!(is_error(instance.do_step(0.5, H, true)));
        assert_logged("illegal", "does not match the instance time");
        for h in [0.0, -H, f64::NAN, f64::INFINITY] {
            assert!(is_error(instance.do_step(0.0, h, true)));
        }
        // Not supported / no asynchronous step.
        assert!(is_error(instance.cancel_step()));
        assert_logged("illegal", "fmi2CancelStep: illegal call in state StepComplete");
        // The instance is still usable after refused calls.
        assert_eq!(run(&mut instance, &v, 0.0, 0, 3, 1.0).len(), 3);
        FmiInstance::terminate(&mut instance).expect("terminate");
        assert!(is_error(instance.do_step(3.0 * H, H, true)));
        assert_logged("illegal", "fmi2DoStep: illegal call in state Terminated");
    }
}

#[test]
fn wrong_guid_is_refused() {
    capture();
    for spec in specs() {
        let import = import(&spec);
        let lib = import.archive_path().join(import.shared_lib_path(&spec.model_identifier).expect("library path"));
        let binding = unsafe { sys::Fmi2Binding::new(&lib) }.expect("load library");
        let callbacks = raw_callbacks();
        let name = c"badguid";
        let c = unsafe {
            binding.fmi2Instantiate(name.as_ptr(), sys::fmi2Type_fmi2CoSimulation, c"{00000000-0000-0000-0000-000000000000}".as_ptr(), c"".as_ptr(), &callbacks, 0, 0)
        };
        assert!(c.is_null());
        assert_logged("badguid", "matches no unit");
        let guid = CString::new(flexarm::fmi::guid(&spec)).expect("guid");
        let c = unsafe { binding.fmi2Instantiate(c"metype".as_ptr(), sys::fmi2Type_fmi2ModelExchange, guid.as_ptr(), c"".as_ptr(), &callbacks, 0, 0) };
        assert!(c.is_null());
        assert_logged("metype", "not fmi2CoSimulation");
        let mut no_alloc = raw_callbacks();
        no_alloc.allocateMemory = None;
        let c = unsafe { binding.fmi2Instantiate(c"noalloc".as_ptr(), sys::fmi2Type_fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), &no_alloc, 0, 0) };
        assert!(c.is_null());
        assert_logged("noalloc", "allocateMemory");
        let c = unsafe { binding.fmi2Instantiate(c"null".as_ptr(), sys::fmi2Type_fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), std::ptr::null(), 0, 0) };
        assert!(c.is_null());
        // NULL instance pointers are refused, never dereferenced.
        unsafe {
            assert_eq!(binding.fmi2DoStep(std::ptr::null_mut(), 0.0, H, 1), sys::fmi2Status_fmi2Error);
            binding.fmi2FreeInstance(std::ptr::null_mut());
        }
    }
}

#[test]
fn null_arrays_are_errors() {
    capture();
    for spec in specs() {
        let raw = Raw::load(&spec);
        let c = raw.instantiate("nulls");
        let b = &raw.binding;
        unsafe {
            assert_eq!(b.fmi2SetupExperiment(c.0, 0, 0.0, 0.0, 0, 0.0), sys::fmi2Status_fmi2OK);
            assert_eq!(b.fmi2EnterInitializationMode(c.0), sys::fmi2Status_fmi2OK);
            assert_eq!(b.fmi2ExitInitializationMode(c.0), sys::fmi2Status_fmi2OK);
            let vr = [0u32; 2];
            let mut out = [0.0; 2];
            assert_eq!(b.fmi2GetReal(c.0, std::ptr::null(), 2, out.as_mut_ptr()), sys::fmi2Status_fmi2Error);
            assert_eq!(b.fmi2GetReal(c.0, vr.as_ptr(), 2, std::ptr::null_mut()), sys::fmi2Status_fmi2Error);
            assert_eq!(b.fmi2SetReal(c.0, vr.as_ptr(), 1, std::ptr::null()), sys::fmi2Status_fmi2Error);
            assert_eq!(b.fmi2GetReal(c.0, std::ptr::null(), 0, std::ptr::null_mut()), sys::fmi2Status_fmi2OK);
            assert_eq!(b.fmi2GetFMUstate(c.0, std::ptr::null_mut()), sys::fmi2Status_fmi2Error);
            assert_eq!(b.fmi2SetFMUstate(c.0, std::ptr::null_mut()), sys::fmi2Status_fmi2Error);
            assert_eq!(b.fmi2SetDebugLogging(c.0, 1, 1, std::ptr::null()), sys::fmi2Status_fmi2Error);
            let mut x = [0.0; 1];
            assert_eq!(b.fmi2GetDerivatives(c.0, x.as_mut_ptr(), 1), sys::fmi2Status_fmi2Error);
            let mut status = sys::fmi2Status_fmi2Error;
            assert_eq!(b.fmi2GetStatus(c.0, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status), sys::fmi2Status_fmi2OK);
            assert_eq!(status, sys::fmi2Status_fmi2OK);
            assert_eq!(b.fmi2GetStatus(c.0, sys::fmi2StatusKind_fmi2DoStepStatus, std::ptr::null_mut()), sys::fmi2Status_fmi2Error);
        }
        assert_logged("nulls", "fmi2GetReal: vr is NULL");
        assert_logged("nulls", "fmi2GetDerivatives: not supported");
        raw.free(c);
    }
}

#[test]
fn two_instances_step_independently() {
    capture();
    for spec in specs() {
        let import = import(&spec);
        let v = vars(&spec);
        let mut reference = import.instantiate_cs("alone", false, false).expect("instantiate");
        start(&mut reference);
        let expected = run(&mut reference, &v, 0.0, 0, 30, 1.0);
        drop(reference);

        let mut a = import.instantiate_cs("a", false, false).expect("instantiate a");
        let mut b = import.instantiate_cs("b", false, false).expect("instantiate b");
        start(&mut a);
        start(&mut b);
        let mut got = Vec::new();
        for k in 0..30 {
            got.extend(run(&mut a, &v, k as f64 * H, k, 1, 1.0));
            // b gets different inputs, interleaved with a.
            run(&mut b, &v, k as f64 * H, k, 1, -2.0);
        }
        assert_eq!(bits(&got), bits(&expected));
    }
}

#[test]
fn instances_on_two_threads() {
    capture();
    for spec in specs() {
        let raw = Arc::new(Raw::load(&spec));
        let v = Arc::new(vars(&spec));
        let reference = raw.run_raw("thread-ref", &v, 200);
        let handles: Vec<_> = (0..2)
            .map(|i| {
                let (raw, v) = (raw.clone(), v.clone());
                std::thread::spawn(move || raw.run_raw(&format!("thread-{i}"), &v, 200))
            })
            .collect();
        for h in handles {
            assert_eq!(bits(&h.join().expect("thread")), bits(&reference));
        }
    }
}

#[test]
fn fmu_state_round_trip_is_bit_exact() {
    capture();
    for spec in specs() {
        let import = import(&spec);
        let v = vars(&spec);
        let mut instance = import.instantiate_cs("state", false, false).expect("instantiate");
        start(&mut instance);
        run(&mut instance, &v, 0.0, 0, 10, 1.0);
        let saved = instance.get_fmu_state().expect("get state");
        let continued = run(&mut instance, &v, 10.0 * H, 10, 15, 1.0);

        // Restore and continue: identical.
        instance.set_fmu_state(&saved).ok().expect("set state");
        assert_eq!(bits(&run(&mut instance, &v, 10.0 * H, 10, 15, 1.0)), bits(&continued));

        // Serialise, deserialise into another instance (even before its initialization).
        let bytes = instance.serialize_fmu_state(&saved).expect("serialize");
        assert_eq!(&bytes[..7], b"FLXARMS");
        let mut other = import.instantiate_cs("state-other", false, false).expect("instantiate other");
        let restored = other.deserialize_fmu_state(&bytes).expect("deserialize");
        other.set_fmu_state(&restored).ok().expect("set deserialized state");
        assert_eq!(bits(&run(&mut other, &v, 10.0 * H, 10, 15, 1.0)), bits(&continued));
        assert_eq!(other.serialize_fmu_state(&restored).expect("serialize again"), bytes);

        // Corrupt or truncated bytes are refused.
        let mut bad = bytes.clone();
        bad[0] ^= 0xff;
        assert!(other.deserialize_fmu_state(&bad).is_err());
        assert_logged("state-other", "bad magic bytes");
        assert!(other.deserialize_fmu_state(&bytes[..bytes.len() / 2]).is_err());
    }
}

// ---------------------------------------------------------------- raw bindings

struct Component(sys::fmi2Component);
// The FMU promises instances usable from any thread (one thread at a time).
unsafe impl Send for Component {}

unsafe extern "C" fn no_alloc(_: usize, _: usize) -> *mut c_void {
    std::ptr::null_mut()
}
unsafe extern "C" fn no_free(_: *mut c_void) {}

fn raw_callbacks() -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: Some(no_alloc),
        freeMemory: Some(no_free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// The FMU's library loaded once, usable from several threads.
struct Raw {
    _import: Fmi2Import,
    binding: sys::Fmi2Binding,
    guid: CString,
    callbacks: Box<sys::fmi2CallbackFunctions>,
}

// The binding is a table of function pointers; the callbacks are immutable.
unsafe impl Sync for Raw {}
unsafe impl Send for Raw {}

impl Raw {
    fn load(spec: &ModelSpec) -> Raw {
        let import = import(spec);
        let lib = import.archive_path().join(import.shared_lib_path(&spec.model_identifier).expect("library path"));
        let binding = unsafe { sys::Fmi2Binding::new(&lib) }.expect("load library");
        Raw { _import: import, binding, guid: CString::new(flexarm::fmi::guid(spec)).expect("guid"), callbacks: Box::new(raw_callbacks()) }
    }

    fn instantiate(&self, name: &str) -> Component {
        let name = CString::new(name).expect("name");
        let c = unsafe {
            self.binding.fmi2Instantiate(name.as_ptr(), sys::fmi2Type_fmi2CoSimulation, self.guid.as_ptr(), c"".as_ptr(), &*self.callbacks, 0, 0)
        };
        assert!(!c.is_null(), "instantiate {}", name.to_string_lossy());
        Component(c)
    }

    fn free(&self, c: Component) {
        unsafe { self.binding.fmi2FreeInstance(c.0) };
    }

    fn run_raw(&self, name: &str, v: &Vars, n: usize) -> Vec<Vec<f64>> {
        let c = self.instantiate(name);
        let b = &self.binding;
        let ok = sys::fmi2Status_fmi2OK;
        let vrs: Vec<u32> = v.inputs.iter().map(|(vr, _)| *vr).collect();
        let mut trace = Vec::new();
        unsafe {
            assert_eq!(b.fmi2SetupExperiment(c.0, 0, 0.0, 0.0, 0, 0.0), ok);
            assert_eq!(b.fmi2EnterInitializationMode(c.0), ok);
            assert_eq!(b.fmi2ExitInitializationMode(c.0), ok);
            let mut t = 0.0;
            for k in 0..n {
                let u = inputs_at(v, k, 1.0);
                assert_eq!(b.fmi2SetReal(c.0, vrs.as_ptr(), vrs.len(), u.as_ptr()), ok);
                assert_eq!(b.fmi2DoStep(c.0, t, H, 1), ok);
                t += H;
                let mut out = vec![0.0; v.outputs.len()];
                assert_eq!(b.fmi2GetReal(c.0, v.outputs.as_ptr(), out.len(), out.as_mut_ptr()), ok);
                trace.push(out);
            }
            assert_eq!(b.fmi2Terminate(c.0), ok);
        }
        self.free(c);
        trace
    }
}
