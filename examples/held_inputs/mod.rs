//! A controller unit driven as a Gauss–Seidel master drives it, at h = 1 ms, from its default
//! start with the first link moving (0.1 rad/s, so that the law does real work) and every input
//! held: the inputs are marked set before each output refresh. Shared by the controller
//! benchmark (`benches/controller_step.rs`), the instruction-count driver
//! (`examples/profile_controllers.rs`) and the allocation test (`tests/controller_allocations.rs`).
#![allow(dead_code)]
use flexarm::units::input_delay::InputGroups;
use flexarm::units::{LogEntry, ModelSpec, Unit, Values, compensation, hybrid, impact};

pub const STEP: f64 = 1e-3;

pub struct HeldInputs<U: Unit> {
    unit: U,
    values: Values,
    inputs: Vec<u32>,
    tau: Vec<u32>,
    log: Vec<LogEntry>,
    steps: usize,
}

impl<U: Unit> HeldInputs<U> {
    /// The unit initialized from `spec`'s start values with input_delay_steps = 0 (inputs
    /// current) and the first link's rate `rate_vr` set to 0.1 rad/s.
    pub fn start(spec: &ModelSpec, groups: &InputGroups, delay_vr: u32, rate_vr: u32, tau: &[u32]) -> Self {
        let mut values = spec.start_values();
        values.set(delay_vr, 0.0);
        let mut unit = U::new();
        let mut log = Vec::with_capacity(16);
        unit.initialize(&mut values, 0.0, &mut log).expect("the unit initializes from its start values");
        values.set(rate_vr, 0.1);
        log.clear();
        let inputs = groups.0.iter().flat_map(|range| range.clone()).collect();
        Self { unit, values, inputs, tau: tau.to_vec(), log, steps: 0 }
    }

    /// One communication step: inputs marked set, update_outputs, doStep. The log holds this
    /// step's entries only (its storage is kept).
    pub fn step(&mut self) {
        let t = self.steps as f64 * STEP;
        self.log.clear();
        self.unit.inputs_set(&self.inputs);
        self.unit.update_outputs(&mut self.values, t, &mut self.log).expect("update_outputs");
        self.unit.step(&mut self.values, t, STEP, &mut self.log).expect("doStep");
        self.steps += 1;
    }

    /// The sum of the torques the last step output.
    pub fn torque_sum(&self) -> f64 {
        self.tau.iter().map(|&vr| self.values.get(vr)).sum()
    }

    pub fn log(&self) -> &[LogEntry] {
        &self.log
    }
}

pub fn hybrid() -> HeldInputs<hybrid::HybridCartesianJoint<3>> {
    let (spec, l) = hybrid::build(3);
    HeldInputs::start(&spec, &l.input_groups, l.input_delay_steps, l.dq[0], &l.tau)
}

pub fn compensation() -> HeldInputs<compensation::FlexCompensation<3>> {
    let (spec, l) = compensation::build(3);
    HeldInputs::start(&spec, &l.input_groups, l.input_delay_steps, l.dq[0], &l.tau)
}

pub fn impact() -> HeldInputs<impact::ImpactImpedance<3>> {
    let (spec, l) = impact::build(3);
    HeldInputs::start(&spec, &l.input_groups, l.input_delay_steps, l.dq[0], &l.tau)
}
