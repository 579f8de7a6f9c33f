//! One FMU instance: the state machine, logging, time keeping and the get/set dispatch over a
//! type-erased [`Unit`]. Nothing here is `extern "C"`; `abi.rs` adapts these methods to C.
// `!(x > y)` on floats is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::ffi::{CStr, CString};
use std::fmt::Display;
use std::sync::Arc;

use fmi_sys::fmi2 as sys;
use serde::{Deserialize, Serialize};

use super::state::{State, mask};
use super::{Entry, Status};
use crate::units::{Causality, Kind, LogEntry, Unit, UnitError, Values, Variability, Variable};

/// Object-safe face of a [`Unit`], so that instances of every unit share one C ABI.
pub(crate) trait DynUnit: Send {
    fn initialize(&mut self, values: &mut Values, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError>;
    fn update_outputs(&mut self, values: &mut Values, time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError>;
    fn inputs_set(&mut self, value_references: &[u32]);
    fn parameters_changed(&mut self, values: &Values) -> Result<(), UnitError>;
    fn step(&mut self, values: &mut Values, time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError>;
    fn clone_box(&self) -> Box<dyn DynUnit>;
    fn to_bytes(&self) -> Result<Vec<u8>, postcard::Error>;
    /// A unit of the same type decoded from `to_bytes` output.
    fn decode_same(&self, bytes: &[u8]) -> Result<Box<dyn DynUnit>, postcard::Error>;
}

impl<U: Unit> DynUnit for U {
    fn initialize(&mut self, values: &mut Values, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        Unit::initialize(self, values, start_time, log)
    }
    fn update_outputs(&mut self, values: &mut Values, time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        Unit::update_outputs(self, values, time, log)
    }
    fn inputs_set(&mut self, value_references: &[u32]) {
        Unit::inputs_set(self, value_references)
    }
    fn parameters_changed(&mut self, values: &Values) -> Result<(), UnitError> {
        Unit::parameters_changed(self, values)
    }
    fn step(&mut self, values: &mut Values, time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        Unit::step(self, values, time, step_size, log)
    }
    fn clone_box(&self) -> Box<dyn DynUnit> {
        Box::new(self.clone())
    }
    fn to_bytes(&self) -> Result<Vec<u8>, postcard::Error> {
        postcard::to_allocvec(self)
    }
    fn decode_same(&self, bytes: &[u8]) -> Result<Box<dyn DynUnit>, postcard::Error> {
        Ok(Box::new(postcard::from_bytes::<U>(bytes)?))
    }
}

pub(crate) fn make_unit<U: Unit>() -> Box<dyn DynUnit> {
    Box::new(U::new())
}

/// Communication time without drift, kept as the start time and the time elapsed since it.
/// The elapsed time is what the units see ([`Unit`]'s `time`): while every step has the same
/// size it is `n·h` (one rounding), otherwise a Neumaier-compensated sum of the steps; either
/// way it is summed from the step sizes alone, so an experiment started at t₀ hands the units
/// the same numbers, bit for bit, as one started at 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Clock {
    start: f64,
    steps: u64,
    /// The size of every step so far, while they are all equal.
    uniform: Option<f64>,
    /// The sum of the steps (from 0, not from `start`) and its compensation.
    sum: f64,
    compensation: f64,
}

impl Clock {
    pub fn new(start: f64) -> Self {
        Clock { start, steps: 0, uniform: None, sum: 0.0, compensation: 0.0 }
    }
    /// The experiment's start time (fmi2SetupExperiment).
    pub fn start(&self) -> f64 {
        self.start
    }
    /// The time since the start.
    pub fn elapsed(&self) -> f64 {
        match self.uniform {
            Some(h) if self.steps > 0 => self.steps as f64 * h,
            _ => self.sum + self.compensation,
        }
    }
    /// The communication time the master sees.
    pub fn time(&self) -> f64 {
        self.start + self.elapsed()
    }
    /// The clock after a step of `h` from now, without committing it.
    pub fn advanced(&self, h: f64) -> Clock {
        let mut next = *self;
        let t = next.sum + h;
        next.compensation += if next.sum.abs() >= h.abs() { (next.sum - t) + h } else { (h - t) + next.sum };
        next.sum = t;
        next.uniform = match (self.steps, self.uniform) {
            (0, _) => Some(h),
            (_, Some(u)) if u == h => Some(u),
            _ => None,
        };
        next.steps += 1;
        next
    }
}

/// Everything an FMU state (fmi2GetFMUstate) must capture.
pub(crate) struct Core {
    pub unit: Box<dyn DynUnit>,
    pub values: Values,
    pub clock: Clock,
    /// Inputs changed since outputs were last computed (direct feedthrough).
    pub dirty: bool,
    /// Variables the master has set since instantiation or reset (a tolerance from
    /// fmi2SetupExperiment does not override a tolerance parameter set explicitly).
    pub set_by_master: Vec<bool>,
    pub state: State,
    /// Status of the last fmi2DoStep, for fmi2GetStatus(fmi2DoStepStatus).
    pub last_step_status: Status,
}

impl Clone for Core {
    fn clone(&self) -> Self {
        Core {
            unit: self.unit.clone_box(),
            values: self.values.clone(),
            clock: self.clock,
            dirty: self.dirty,
            set_by_master: self.set_by_master.clone(),
            state: self.state,
            last_step_status: self.last_step_status,
        }
    }
}

/// A saved FMU state; the C side sees it as an opaque `fmi2FMUstate`.
pub(crate) struct Snapshot {
    magic: u64,
    /// The unit's description, shared with the instance that made the snapshot.
    pub entry: Arc<Entry>,
    pub core: Core,
}

/// What the getters and setters check for one variable on every call, derived once from the
/// table (the full [`Variable`] is looked up only to report a refused access).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Access {
    pub kind: Kind,
    /// Computed by the unit (outputs, calculated parameters, locals): a read refreshes them.
    pub computed: bool,
    /// A parameter (setting it in Step Mode is tuning).
    pub parameter: bool,
    /// The states (mask) in which it may be set.
    pub settable: u16,
}

impl Access {
    pub fn of(variable: &Variable) -> Self {
        Self {
            kind: variable.kind,
            computed: matches!(variable.causality, Causality::Output | Causality::CalculatedParameter | Causality::Local),
            parameter: variable.causality == Causality::Parameter,
            settable: settable_states(variable),
        }
    }
}

/// The states in which `variable` may be set.
fn settable_states(variable: &Variable) -> u16 {
    match (variable.causality, variable.variability) {
        (_, Variability::Constant) => 0,
        (Causality::Parameter, Variability::Fixed) => mask::INSTANTIATED | mask::INIT,
        (Causality::Parameter, _) | (Causality::Input, _) => mask::SET,
        _ => 0,
    }
}

const SNAPSHOT_MAGIC: u64 = 0x666c_6578_7374_6174; // "flexstat"

impl Snapshot {
    /// The snapshot behind an `fmi2FMUstate`, if it looks like one of ours.
    ///
    /// # Safety
    /// `p` must be null or a pointer handed out by this library and not yet freed.
    pub unsafe fn from_ptr<'a>(p: sys::fmi2FMUstate) -> Option<&'a mut Snapshot> {
        let p = p as *mut Snapshot;
        if p.is_null() || !p.is_aligned() {
            return None;
        }
        // SAFETY: guaranteed by the caller; the magic guards against misuse.
        let snapshot = unsafe { &mut *p };
        (snapshot.magic == SNAPSHOT_MAGIC).then_some(snapshot)
    }

    pub fn invalidate(&mut self) {
        self.magic = 0;
    }
}

/// Magic bytes and format version of serialised FMU states.
const STATE_MAGIC: &[u8; 8] = b"FLXARMS\0";
/// Version 2: the body is followed by a checksum, so a damaged state is refused as a whole
/// instead of decoding into plausible but wrong values. Version 3: which variables the master set.
/// Version 4: the clock sums the time elapsed since the start; the plant keeps the start time.
const STATE_FORMAT: u32 = 4;
const CHECKSUM_BYTES: usize = 8;

/// FNV-1a, 64 bit: detects accidental damage (not an authentication code).
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |hash, &byte| (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// The pointer-free form of a snapshot (everything but the header).
#[derive(Serialize, Deserialize)]
struct SerialSnapshot {
    guid: String,
    unit: Vec<u8>,
    values: Vec<f64>,
    clock: Clock,
    dirty: bool,
    set_by_master: Vec<bool>,
    state: State,
    last_step_status: Status,
}

/// Logging settings: which of the spec's categories are enabled.
struct Logging {
    enabled: Vec<bool>,
    /// Cached "logAll enabled", checked on the hot path before any formatting.
    all: bool,
}

const MAGIC: u64 = 0x666c_6578_6172_6d32; // "flexarm2": detects foreign/freed pointers

pub(crate) struct Component {
    magic: u64,
    pub entry: Arc<Entry>,
    name: CString,
    logger: sys::fmi2CallbackLogger,
    environment: sys::fmi2ComponentEnvironment,
    logging: Logging,
    pub core: Core,
    /// Experiment settings from fmi2SetupExperiment (start time is in the clock).
    stop_time: Option<f64>,
    /// Reused buffer: steps run on a copy of the values, committed only on success.
    scratch: Values,
    log_buffer: Vec<LogEntry>,
    /// In Initialization Mode: every value as it will be after fmi2ExitInitializationMode,
    /// from a dry run on a copy of the unit; recomputed after every set.
    init_preview: Option<Values>,
    /// A warning was reported during the current call: it returns fmi2Warning.
    warned: std::cell::Cell<bool>,
}

// The raw pointers are the master's logger and environment; FMI requires them to be usable from
// whichever thread calls into the instance.
unsafe impl Send for Component {}

pub(crate) type Fmi2Result<T = ()> = Result<T, Status>;

impl Component {
    pub fn new(entry: Arc<Entry>, name: CString, functions: &sys::fmi2CallbackFunctions, logging_on: bool) -> Box<Self> {
        let mut c = Box::new(Component {
            magic: MAGIC,
            logging: Logging { enabled: vec![false; entry.categories.len()], all: false },
            core: Self::fresh_core(&entry, 0.0),
            entry,
            name,
            logger: functions.logger,
            environment: functions.componentEnvironment,
            stop_time: None,
            scratch: Values(Vec::new()),
            log_buffer: Vec::new(),
            init_preview: None,
            warned: std::cell::Cell::new(false),
        });
        // loggingOn at instantiation enables every category (as fmi2SetDebugLogging(true, 0, NULL)).
        c.logging.enabled.iter_mut().for_each(|e| *e = logging_on);
        c.refresh_log_all();
        c
    }

    fn fresh_core(entry: &Entry, start: f64) -> Core {
        Core {
            unit: (entry.make)(),
            values: entry.spec.start_values(),
            clock: Clock::new(start),
            dirty: false,
            set_by_master: vec![false; entry.spec.variables.len()],
            state: State::Instantiated,
            last_step_status: sys::fmi2Status_fmi2OK,
        }
    }

    /// The component behind a C handle, if it looks like one of ours.
    ///
    /// # Safety
    /// `c` must be null or a pointer returned by fmi2Instantiate and not yet freed.
    pub unsafe fn from_ptr<'a>(c: sys::fmi2Component) -> Option<&'a mut Component> {
        let c = c as *mut Component;
        if c.is_null() || !c.is_aligned() {
            return None;
        }
        // SAFETY: the caller guarantees a live instance; the magic guards against misuse.
        let component = unsafe { &mut *c };
        (component.magic == MAGIC).then_some(component)
    }

    pub fn invalidate(&mut self) {
        self.magic = 0;
    }

    pub fn state(&self) -> State {
        self.core.state
    }

    pub fn time(&self) -> f64 {
        self.core.clock.time()
    }

    // ---------------------------------------------------------------- logging

    fn refresh_log_all(&mut self) {
        self.logging.all = self.category_enabled("logAll");
    }

    fn category_enabled(&self, category: &str) -> bool {
        self.entry
            .categories
            .iter()
            .position(|c| c.as_bytes() == category.as_bytes())
            .is_some_and(|i| self.logging.enabled[i])
    }

    fn emit(&self, status: Status, category: &CStr, message: &str) {
        emit(self.logger, self.environment, &self.name, status, category, message);
    }

    /// Errors are logged whatever the debug-logging settings (FMI 2.0 allows it).
    pub fn error(&self, message: impl Display) {
        self.emit(sys::fmi2Status_fmi2Error, c"logStatusError", &message.to_string());
    }

    /// Logged when logStatusWarning is enabled; the call returns fmi2Warning either way.
    pub fn warning(&self, message: impl Display) {
        self.warned.set(true);
        if self.category_enabled("logStatusWarning") {
            self.emit(sys::fmi2Status_fmi2Warning, c"logStatusWarning", &message.to_string());
        }
    }

    /// Starts a call: no warning reported yet.
    pub fn begin_call(&self) {
        self.warned.set(false);
    }

    /// fmi2Warning if the call reported a warning, else fmi2OK.
    pub fn success_status(&self) -> Status {
        if self.warned.get() { sys::fmi2Status_fmi2Warning } else { sys::fmi2Status_fmi2OK }
    }

    /// Trace a call in category logAll; the message is only built when that is enabled.
    #[inline]
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.logging.all {
            self.emit(sys::fmi2Status_fmi2OK, c"logAll", &message());
        }
    }

    fn flush_unit_log(&mut self) {
        if self.log_buffer.is_empty() {
            return;
        }
        let entries = std::mem::take(&mut self.log_buffer);
        for entry in &entries {
            if entry.category == "logStatusWarning" {
                self.warned.set(true);
            }
            if self.category_enabled(entry.category) {
                let category = CString::new(entry.category).unwrap_or_else(|_| c"logEvents".into());
                let status = if entry.category == "logStatusWarning" { sys::fmi2Status_fmi2Warning } else { sys::fmi2Status_fmi2OK };
                self.emit(status, &category, &entry.message);
            }
        }
        // Keep the allocation for the next step.
        self.log_buffer = entries;
        self.log_buffer.clear();
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&CStr]) -> Fmi2Result {
        if categories.is_empty() {
            self.logging.enabled.iter_mut().for_each(|e| *e = on);
        } else {
            let mut indices = Vec::with_capacity(categories.len());
            for category in categories {
                match self.entry.categories.iter().position(|c| c.as_c_str() == *category) {
                    Some(i) => indices.push(i),
                    None => {
                        self.error(format!(
                            "fmi2SetDebugLogging: unknown log category \"{}\"",
                            category.to_string_lossy()
                        ));
                        return Err(sys::fmi2Status_fmi2Error);
                    }
                }
            }
            for i in indices {
                self.logging.enabled[i] = on;
            }
        }
        self.refresh_log_all();
        Ok(())
    }

    // ---------------------------------------------------------------- life cycle

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Fmi2Result {
        if !start.is_finite() {
            self.error(format!("fmi2SetupExperiment: start time {start} is not finite"));
            return Err(sys::fmi2Status_fmi2Error);
        }
        if let Some(stop) = stop
            && !(stop >= start)
        {
            self.error(format!("fmi2SetupExperiment: stop time {stop} is before start time {start}"));
            return Err(sys::fmi2Status_fmi2Error);
        }
        if let Some(tolerance) = tolerance {
            if !(tolerance > 0.0 && tolerance.is_finite()) {
                self.warning(format!("fmi2SetupExperiment: tolerance {tolerance} ignored"));
            } else if let Some(vr) = self.entry.spec.tolerance_parameter
                && !self.core.set_by_master[vr as usize]
            {
                // The master's tolerance stands for the unit's own, unless that was set explicitly.
                self.core.values.set(vr, tolerance);
                self.init_preview = None;
            }
        }
        self.core.clock = Clock::new(start);
        self.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Fmi2Result {
        self.core.state = State::InitializationMode;
        self.init_preview = None;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Fmi2Result {
        let (start, elapsed) = (self.core.clock.start(), self.core.clock.elapsed());
        let core = &mut self.core;
        let result = core
            .unit
            .initialize(&mut core.values, start, &mut self.log_buffer)
            .and_then(|()| core.unit.update_outputs(&mut core.values, elapsed, &mut self.log_buffer));
        self.flush_unit_log();
        self.init_preview = None;
        match result {
            Ok(()) => {
                self.core.dirty = false;
                self.core.state = State::StepComplete;
                Ok(())
            }
            Err(e) => {
                self.error(format!("fmi2ExitInitializationMode: {e}"));
                self.core.state = State::Error;
                Err(sys::fmi2Status_fmi2Error)
            }
        }
    }

    pub fn terminate(&mut self) -> Fmi2Result {
        self.core.state = State::Terminated;
        Ok(())
    }

    /// Back to Instantiated with the start values (logging settings are kept).
    pub fn reset(&mut self) -> Fmi2Result {
        self.core = Self::fresh_core(&self.entry, 0.0);
        self.stop_time = None;
        self.init_preview = None;
        Ok(())
    }

    // ---------------------------------------------------------------- get / set

    fn variable(&self, function: &str, vr: u32, kind: Kind) -> Fmi2Result<&Variable> {
        let Some(variable) = self.entry.spec.variable(vr) else {
            self.error(format!("{function}: unknown value reference {vr}"));
            return Err(sys::fmi2Status_fmi2Error);
        };
        if variable.kind != kind {
            self.error(format!(
                "{function}: variable {} (vr {vr}) is {}, not {}",
                variable.name,
                kind_name(variable.kind),
                kind_name(kind)
            ));
            return Err(sys::fmi2Status_fmi2Error);
        }
        Ok(variable)
    }

    /// Outputs reflect the current inputs before they are read (direct feedthrough).
    fn refresh_outputs(&mut self, function: &str) -> Fmi2Result {
        if !self.core.dirty || self.core.state != State::StepComplete {
            return Ok(());
        }
        let elapsed = self.core.clock.elapsed();
        let core = &mut self.core;
        let result = core.unit.update_outputs(&mut core.values, elapsed, &mut self.log_buffer);
        self.flush_unit_log();
        match result {
            Ok(()) => {
                self.core.dirty = false;
                Ok(())
            }
            Err(e) => {
                self.error(format!("{function}: {e}"));
                Err(sys::fmi2Status_fmi2Error)
            }
        }
    }

    /// In Initialization Mode, the values the unit will have after fmi2ExitInitializationMode
    /// for the current parameters and inputs: initialization run on copies, so nothing changes.
    fn preview_initialization(&mut self, function: &str) -> Fmi2Result<&Values> {
        if self.init_preview.is_none() {
            let (start, elapsed) = (self.core.clock.start(), self.core.clock.elapsed());
            let mut unit = self.core.unit.clone_box();
            let mut values = self.core.values.clone();
            let result = unit
                .initialize(&mut values, start, &mut self.log_buffer)
                .and_then(|()| unit.update_outputs(&mut values, elapsed, &mut self.log_buffer));
            self.flush_unit_log();
            if let Err(e) = result {
                self.error(format!("{function} in Initialization Mode: the outputs cannot be computed: {e}"));
                return Err(sys::fmi2Status_fmi2Error);
            }
            self.init_preview = Some(values);
        }
        Ok(self.init_preview.as_ref().expect("computed above"))
    }

    /// Reads `vrs` of kind `kind` into `out` (converted by `convert`).
    pub fn get<T>(&mut self, function: &str, kind: Kind, vrs: &[u32], out: &mut [T], convert: impl Fn(f64) -> T) -> Fmi2Result {
        let mut any_computed = false;
        for &vr in vrs {
            match self.entry.access.get(vr as usize) {
                Some(access) if access.kind == kind => any_computed |= access.computed,
                // Unknown or of another kind: the full lookup reports it.
                _ => {
                    self.variable(function, vr, kind)?;
                }
            }
        }
        // Parameters and inputs read back as set, whatever the state of the computed values.
        let values = if !any_computed {
            &self.core.values
        } else if self.core.state == State::InitializationMode {
            self.preview_initialization(function)?
        } else {
            self.refresh_outputs(function)?;
            &self.core.values
        };
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = convert(values.get(vr));
        }
        Ok(())
    }

    /// Whether `variable` may be set in the current state.
    fn settable(&self, function: &str, variable: &Variable) -> Fmi2Result {
        let state = self.core.state;
        if state.allowed(settable_states(variable)) {
            return Ok(());
        }
        let why = match (variable.causality, variable.variability) {
            (_, Variability::Constant) => "is a constant".to_string(),
            (Causality::Parameter, Variability::Fixed) => {
                format!("is a fixed parameter, settable only before fmi2ExitInitializationMode (state {})", state.name())
            }
            (Causality::Parameter, _) | (Causality::Input, _) => format!("cannot be set in state {}", state.name()),
            (causality, _) => format!("has causality {} and cannot be set", causality_name(causality)),
        };
        self.error(format!("{function}: variable {} (vr {}) {why}", variable.name, variable.value_reference));
        Err(sys::fmi2Status_fmi2Error)
    }

    /// Writes `values` to `vrs` after checking all of them (all or nothing).
    pub fn set<T: Copy>(&mut self, function: &str, kind: Kind, vrs: &[u32], values: &[T], convert: impl Fn(T) -> f64) -> Fmi2Result {
        let mut tuning = false;
        let state = self.core.state;
        for &vr in vrs {
            match self.entry.access.get(vr as usize) {
                Some(access) if access.kind == kind && state.allowed(access.settable) => {
                    tuning |= access.parameter && state == State::StepComplete;
                }
                // Unknown, of another kind or not settable now: the full checks report it.
                _ => {
                    let variable = self.variable(function, vr, kind)?;
                    self.settable(function, variable)?;
                }
            }
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // Tunable parameters in Step Mode: the unit re-reads them; a refused value changes nothing.
        let previous = tuning.then(|| self.core.values.clone());
        for (&vr, &value) in vrs.iter().zip(values) {
            self.core.values.set(vr, convert(value));
            self.core.set_by_master[vr as usize] = true;
        }
        if let Some(previous) = previous
            && let Err(e) = self.core.unit.parameters_changed(&self.core.values)
        {
            self.core.values = previous;
            self.error(format!("{function}: {e}"));
            return Err(sys::fmi2Status_fmi2Error);
        }
        self.core.unit.inputs_set(vrs);
        self.core.dirty = true;
        self.init_preview = None;
        Ok(())
    }

    // ---------------------------------------------------------------- stepping

    pub fn do_step(&mut self, current: f64, h: f64) -> Fmi2Result {
        let time = self.time();
        if !current.is_finite() || (current - time).abs() > 1e-9 * time.abs().max(1.0) + 1e-300 {
            self.error(format!(
                "fmi2DoStep: currentCommunicationPoint {current:?} does not match the instance time {time:?}"
            ));
            return Err(sys::fmi2Status_fmi2Error);
        }
        if !(h > 0.0) || !h.is_finite() {
            self.error(format!("fmi2DoStep: communicationStepSize {h:?} must be positive and finite"));
            return Err(sys::fmi2Status_fmi2Error);
        }
        let next = self.core.clock.advanced(h);
        if let Some(stop) = self.stop_time
            && next.time() > stop + 1e-9 * stop.abs().max(1.0)
        {
            self.warning(format!("fmi2DoStep: stepping past the stop time {stop:?}"));
        }
        // Step on a copy so that a failing (or panicking) unit leaves the last good values.
        self.scratch.0.clone_from(&self.core.values.0);
        // The units count time from the experiment's start (see Clock).
        let elapsed = self.core.clock.elapsed();
        let result = self.core.unit.step(&mut self.scratch, elapsed, h, &mut self.log_buffer);
        self.flush_unit_log();
        let status = match result {
            Ok(()) => {
                std::mem::swap(&mut self.scratch, &mut self.core.values);
                self.core.clock = next;
                // Outputs with direct feedthrough are computed lazily, from the inputs the
                // master sets next, so a step never evaluates them with stale inputs.
                self.core.dirty = true;
                Ok(())
            }
            Err(UnitError::Discard(message)) => {
                self.emit(sys::fmi2Status_fmi2Discard, c"logStatusDiscard", &format!("fmi2DoStep: step discarded: {message}"));
                Err(sys::fmi2Status_fmi2Discard)
            }
            Err(UnitError::Error(message)) => {
                self.error(format!("fmi2DoStep: {message}"));
                self.core.state = State::Error;
                Err(sys::fmi2Status_fmi2Error)
            }
        };
        self.core.last_step_status = status.err().unwrap_or(sys::fmi2Status_fmi2OK);
        status
    }

    // ---------------------------------------------------------------- FMU states

    pub fn snapshot(&self) -> Snapshot {
        Snapshot { magic: SNAPSHOT_MAGIC, entry: Arc::clone(&self.entry), core: self.core.clone() }
    }

    pub fn check_snapshot(&self, function: &str, snapshot: &Snapshot) -> Fmi2Result {
        if snapshot.entry.guid != self.entry.guid {
            self.error(format!("{function}: the FMU state belongs to another model ({})", snapshot.entry.guid));
            return Err(sys::fmi2Status_fmi2Error);
        }
        Ok(())
    }

    pub fn restore(&mut self, snapshot: &Snapshot) {
        self.core = snapshot.core.clone();
        self.init_preview = None;
    }

    pub fn serialize(&self, snapshot: &Snapshot) -> Fmi2Result<Vec<u8>> {
        let unit = snapshot.core.unit.to_bytes().map_err(|e| {
            self.error(format!("fmi2SerializeFMUstate: cannot encode the unit: {e}"));
            sys::fmi2Status_fmi2Error
        })?;
        let body = SerialSnapshot {
            guid: snapshot.entry.guid.clone(),
            unit,
            values: snapshot.core.values.0.clone(),
            clock: snapshot.core.clock,
            dirty: snapshot.core.dirty,
            set_by_master: snapshot.core.set_by_master.clone(),
            state: snapshot.core.state,
            last_step_status: snapshot.core.last_step_status,
        };
        let mut bytes = Vec::with_capacity(256);
        bytes.extend_from_slice(STATE_MAGIC);
        bytes.extend_from_slice(&STATE_FORMAT.to_le_bytes());
        postcard::to_io(&body, &mut bytes).map_err(|e| {
            self.error(format!("fmi2SerializeFMUstate: cannot encode the state: {e}"));
            sys::fmi2Status_fmi2Error
        })?;
        let sum = checksum(&bytes[STATE_MAGIC.len() + 4..]);
        bytes.extend_from_slice(&sum.to_le_bytes());
        Ok(bytes)
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Fmi2Result<Snapshot> {
        const F: &str = "fmi2DeSerializeFMUstate";
        let fail = |why: String| {
            self.error(format!("{F}: {why}"));
            sys::fmi2Status_fmi2Error
        };
        let header = STATE_MAGIC.len() + 4;
        if bytes.len() < header || &bytes[..STATE_MAGIC.len()] != STATE_MAGIC {
            return Err(fail("not a flexarm FMU state (bad magic bytes)".into()));
        }
        let mut version = [0u8; 4];
        version.copy_from_slice(&bytes[STATE_MAGIC.len()..header]);
        let version = u32::from_le_bytes(version);
        if version != STATE_FORMAT {
            return Err(fail(format!("state format version {version}, expected {STATE_FORMAT}")));
        }
        if bytes.len() < header + CHECKSUM_BYTES {
            return Err(fail("truncated state".into()));
        }
        let (payload, stored) = bytes[header..].split_at(bytes.len() - header - CHECKSUM_BYTES);
        let mut sum = [0u8; CHECKSUM_BYTES];
        sum.copy_from_slice(stored);
        if u64::from_le_bytes(sum) != checksum(payload) {
            return Err(fail("corrupt state (checksum mismatch)".into()));
        }
        let body: SerialSnapshot = postcard::from_bytes(payload).map_err(|e| fail(format!("corrupt state: {e}")))?;
        if body.guid != self.entry.guid {
            return Err(fail(format!("state of model {}, this is {}", body.guid, self.entry.guid)));
        }
        if body.values.len() != self.entry.spec.variables.len() || body.set_by_master.len() != body.values.len() {
            return Err(fail(format!(
                "state holds {} values, the model has {}",
                body.values.len(),
                self.entry.spec.variables.len()
            )));
        }
        // Only states fmi2GetFMUstate can capture (not StartAndEnd, not Fatal).
        if !body.state.allowed(super::state::mask::FMU_STATE) {
            return Err(fail(format!("state {} cannot be restored", body.state.name())));
        }
        // fmi2GetStatus hands this back to the master: it must be an fmi2Status.
        if !(sys::fmi2Status_fmi2OK..=sys::fmi2Status_fmi2Pending).contains(&body.last_step_status) {
            return Err(fail(format!("corrupt state: last step status {}", body.last_step_status)));
        }
        if !body.clock.time().is_finite() {
            return Err(fail(format!("corrupt state: time {}", body.clock.time())));
        }
        let unit = self.core.unit.decode_same(&body.unit).map_err(|e| fail(format!("corrupt unit state: {e}")))?;
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            entry: Arc::clone(&self.entry),
            core: Core {
                unit,
                values: Values(body.values),
                clock: body.clock,
                dirty: body.dirty,
                set_by_master: body.set_by_master,
                state: body.state,
                last_step_status: body.last_step_status,
            },
        })
    }
}

/// Calls the master's logger with the message as its format string, every `%` doubled, and no
/// further arguments: a variadic logger prints it verbatim, and so does a master whose logger
/// takes the format string as the message (a `"%s"` format would reach it as "%s").
pub(crate) fn emit(
    logger: sys::fmi2CallbackLogger,
    environment: sys::fmi2ComponentEnvironment,
    name: &CStr,
    status: Status,
    category: &CStr,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let message = CString::new(message.replace('\0', "?").replace('%', "%%")).unwrap_or_default();
    // SAFETY: the logger was supplied by the master for this purpose; all strings are
    // NUL-terminated and outlive the call; the format has no conversions left.
    unsafe { logger(environment, name.as_ptr(), status, category.as_ptr(), message.as_ptr()) };
}

fn kind_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "Real",
        Kind::Integer => "Integer",
        Kind::Boolean => "Boolean",
    }
}

pub(crate) fn causality_name(causality: Causality) -> &'static str {
    match causality {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

pub(crate) fn variability_name(variability: Variability) -> &'static str {
    match variability {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

#[cfg(test)]
mod tests {
    use super::Clock;

    #[test]
    fn uniform_steps_do_not_drift() {
        let mut c = Clock::new(0.0);
        for _ in 0..1_000_000 {
            c = c.advanced(1e-3);
        }
        assert_eq!(c.time(), 1000.0);
    }

    #[test]
    fn mixed_steps_are_compensated() {
        let mut c = Clock::new(0.0);
        let mut naive = 0.0f64;
        for i in 0..1_000_000 {
            let h = if i % 2 == 0 { 1e-3 } else { 3e-3 };
            c = c.advanced(h);
            naive += h;
        }
        assert!((c.time() - 2000.0).abs() <= 1e-12 * 2000.0, "{}", c.time());
        assert!((naive - 2000.0).abs() > (c.time() - 2000.0).abs());
    }

    #[test]
    fn elapsed_time_does_not_depend_on_the_start() {
        for steps in [[1e-3; 4], [1e-3, 3e-3, 1e-3, 0.1]] {
            let (mut from_zero, mut from_start) = (Clock::new(0.0), Clock::new(100.0));
            for h in steps {
                from_zero = from_zero.advanced(h);
                from_start = from_start.advanced(h);
                assert_eq!(from_start.elapsed().to_bits(), from_zero.elapsed().to_bits());
                assert_eq!(from_zero.time().to_bits(), from_zero.elapsed().to_bits());
                assert_eq!(from_start.time(), 100.0 + from_zero.elapsed());
            }
        }
        assert_eq!(Clock::new(-3.5).start(), -3.5);
        assert_eq!(Clock::new(-3.5).time(), -3.5);
    }
}
