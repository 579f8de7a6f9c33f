//! The FMI 2.0 Co-Simulation state machine (FMI 2.0.x, section 4.2.4), reduced to the states a
//! synchronous slave can reach: no StepInProgress/StepCanceled (fmi2DoStep never returns
//! fmi2Pending), and a discarded step leaves the slave in StepComplete so that the master may
//! retry with a smaller step.
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u16)]
pub enum State {
    StartAndEnd = 1 << 0,
    Instantiated = 1 << 1,
    InitializationMode = 1 << 2,
    StepComplete = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
    Fatal = 1 << 6,
}

impl State {
    pub const fn bit(self) -> u16 {
        self as u16
    }
    pub const fn name(self) -> &'static str {
        match self {
            State::StartAndEnd => "StartAndEnd",
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }
    pub const fn allowed(self, mask: u16) -> bool {
        self.bit() & mask != 0
    }
}

/// Sets of states in which a function may be called.
pub mod mask {
    use super::State::*;
    pub const START_AND_END: u16 = StartAndEnd.bit();
    pub const INSTANTIATED: u16 = Instantiated.bit();
    pub const INIT: u16 = InitializationMode.bit();
    pub const STEP_COMPLETE: u16 = StepComplete.bit();
    pub const TERMINATED: u16 = Terminated.bit();
    pub const ERROR: u16 = Error.bit();
    /// Every state in which an instance exists and is usable (not Fatal).
    pub const ALIVE: u16 = INSTANTIATED | INIT | STEP_COMPLETE | TERMINATED | ERROR;

    pub const SET_DEBUG_LOGGING: u16 = ALIVE;
    pub const SETUP_EXPERIMENT: u16 = INSTANTIATED;
    pub const ENTER_INITIALIZATION_MODE: u16 = INSTANTIATED;
    pub const EXIT_INITIALIZATION_MODE: u16 = INIT;
    pub const TERMINATE: u16 = STEP_COMPLETE;
    pub const RESET: u16 = ALIVE;
    /// Getters: not in Instantiated (nothing is computed yet), still after an error so that
    /// the master can read the last good values.
    pub const GET: u16 = INIT | STEP_COMPLETE | TERMINATED | ERROR;
    /// Setters; which variables may be set in which state is checked per variable.
    pub const SET: u16 = INSTANTIATED | INIT | STEP_COMPLETE;
    pub const FMU_STATE: u16 = ALIVE;
    pub const DIRECTIONAL_DERIVATIVE: u16 = INIT | STEP_COMPLETE | TERMINATED | ERROR;
    pub const SET_REAL_INPUT_DERIVATIVES: u16 = INSTANTIATED | INIT | STEP_COMPLETE;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u16 = STEP_COMPLETE | TERMINATED | ERROR;
    pub const DO_STEP: u16 = STEP_COMPLETE;
    /// fmi2CancelStep is only legal in StepInProgress, which this slave never enters.
    pub const CANCEL_STEP: u16 = 0;
    pub const GET_STATUS: u16 = STEP_COMPLETE | TERMINATED;
}
