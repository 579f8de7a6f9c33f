//! The `input_delay_steps` parameter and the bookkeeping behind it, for every controller unit
//! with direct feedthrough (see [`crate::control::delay`] for the prediction itself).
//!
//! A unit splits its inputs into groups (e.g. the arm's measurements, the reference), forwards
//! [`crate::units::Unit::inputs_set`] to [`InputGroups::note`] and tells its [`InputAge`] about
//! every completed step; [`InputAge::lag`] then says, per group, how old the inputs are.
use super::checks::item;
use super::{Enumeration, TableBuilder, UnitError, Values};
use crate::control::delay::{InputAge, InputDelay, TorqueHold};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The parameter's name (SSP files set it for Jacobi masters).
pub const NAME: &str = "input_delay_steps";

/// How auto mode decides, for the units' documentation.
pub const RULE: &str = "input_delay_steps says how old the inputs are when the outputs are read after a doStep: \
    0 = current (a Gauss–Seidel master sets the inputs between the doStep and the read, as examples/_scenario.py does); \
    1 = one communication step old (a Jacobi master such as libcosim or fmpy's SSP runner sets the inputs, steps every \
    unit, then reads the outputs, so an output read at t_{k+1} would otherwise be computed from the inputs of t_k); \
    -1 = auto (default), decided per input group: a group the master set (any of its inputs) since the last doStep \
    is current, one it did not set since then (after at least one doStep) is one step old, by the size of that step. Before the first \
    doStep the inputs are always current, and at doStep itself they are taken as those of the step's start (both kinds \
    of master set them before it). Old inputs are predicted to the current time: the measured arm state by integrating \
    the controller's model (model.*) over the lag under the torque the plant held over it (the first output the \
    controller computed after the step before: what a Gauss–Seidel master reads after setting the inputs and a \
    Jacobi master right after the step; later reads do not reach the plant before the next step), by RK4 with substeps of at most generator.max_step; the reference by the Taylor polynomial of its jet.";

/// The enumeration type of `input_delay_steps`.
pub fn enumeration() -> Enumeration {
    Enumeration::new(
        "InputDelay",
        "How old a controller's inputs are when its outputs are read after doStep",
        &[
            ("auto", -1, "per input group: set since the last doStep = current, else one step old"),
            ("current", 0, "the master sets the inputs between doStep and the read (Gauss–Seidel)"),
            ("one_step", 1, "the inputs are those of the last step's start (Jacobi: libcosim, fmpy SSP)"),
        ],
    )
}

/// The parameter `input_delay_steps`, default auto.
pub fn add_parameter(b: &mut TableBuilder) -> u32 {
    b.enumeration_parameter(NAME, &enumeration(), -1, "Age of the inputs when outputs are read after doStep; old inputs are predicted to the current time").vr()
}

pub fn read(values: &Values, vr: u32) -> Result<InputDelay, UnitError> {
    Ok(match item(values, vr, NAME, &enumeration())? {
        -1 => InputDelay::Auto,
        0 => InputDelay::Current,
        _ => InputDelay::OneStep,
    })
}

/// The parameter that chooses the torque handed out for the master's zero-order hold.
pub const HOLD_NAME: &str = "torque_hold";

/// The enumeration type of `torque_hold`.
pub fn hold_enumeration() -> Enumeration {
    Enumeration::new(
        "TorqueHold",
        "Which torque a controller hands the master to hold over the coming communication step",
        &[
            ("step_start", 0, "the law's torque at the communication point (the sampled law: tracking error ∝ h)"),
            ("mid_step", 1, "the law's torque extrapolated to the middle of the coming step, τ_k + (τ_k − τ_{k−1})/2 from the law's values at the last two step starts (equal steps assumed): the step's average to O(h²), tracking error ∝ h²; a reference one step old (Jacobi) is shifted with its next derivative estimated from the last two steps"),
        ],
    )
}

/// The parameter `torque_hold`, default step_start.
pub fn add_hold_parameter(b: &mut TableBuilder) -> u32 {
    b.enumeration_parameter(HOLD_NAME, &hold_enumeration(), 0, "Torque handed out for the master's zero-order hold over a step: the law's at the step's start, or extrapolated to the step's middle").vr()
}

pub fn read_hold(values: &Values, vr: u32) -> Result<TorqueHold, UnitError> {
    Ok(match item(values, vr, HOLD_NAME, &hold_enumeration())? {
        0 => TorqueHold::StepStart,
        _ => TorqueHold::MidStep,
    })
}

/// Largest RK4 substep of the prediction of one-step-old measurements (in the units without a
/// step parameter of their own).
pub const PREDICTION_STEP: f64 = 2.5e-4;

/// Substeps of at most [`PREDICTION_STEP`] across `lag`; a lag needing more than 100,000 is an
/// error, never a hang.
pub fn prediction_substeps(lag: f64) -> Result<usize, UnitError> {
    let n = (lag / PREDICTION_STEP).ceil();
    if !(n <= 100_000.0) {
        return Err(UnitError::Error(format!("an input lag of {lag} s needs more than 100000 prediction substeps")));
    }
    Ok((n as usize).max(1))
}

/// The unit's input groups as value-reference ranges (group g = the g-th range).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputGroups(pub Vec<Range<u32>>);

impl InputGroups {
    /// Groups of consecutive value references, one list per group.
    pub fn new(groups: &[&[u32]]) -> Self {
        assert!(groups.len() <= 32, "at most 32 input groups");
        InputGroups(
            groups
                .iter()
                .map(|vrs| {
                    let start = vrs.iter().copied().min().unwrap_or(0);
                    let range = start..start + vrs.len() as u32;
                    assert!(vrs.iter().all(|vr| range.contains(vr)), "input group {vrs:?} is not consecutive");
                    range
                })
                .collect(),
        )
    }

    /// Marks in `age` every group one of `value_references` belongs to.
    pub fn note(&self, age: &mut InputAge, value_references: &[u32]) {
        // Masters set groups as runs of value references: the group of the previous one first.
        let mut last: Option<usize> = None;
        for vr in value_references {
            if last.is_some_and(|group| self.0[group].contains(vr)) {
                continue;
            }
            if let Some(group) = self.0.iter().position(|range| range.contains(vr)) {
                age.note_set(group);
                last = Some(group);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_and_parameter() {
        let groups = InputGroups::new(&[&[4, 5, 6], &[10, 11]]);
        let mut age = InputAge::default();
        age.stepped(1e-3);
        groups.note(&mut age, &[0, 3, 7, 12]);
        assert_eq!((age.lag(InputDelay::Auto, 0), age.lag(InputDelay::Auto, 1)), (Some(1e-3), Some(1e-3)), "no member set");
        groups.note(&mut age, &[11]);
        assert_eq!((age.lag(InputDelay::Auto, 0), age.lag(InputDelay::Auto, 1)), (Some(1e-3), None));
        groups.note(&mut age, &[6, 0]);
        assert_eq!(age.lag(InputDelay::Auto, 0), None);

        let mut b = TableBuilder::new();
        let vr = add_parameter(&mut b);
        let variables = b.finish();
        assert_eq!(variables[0].start, Some(-1.0));
        assert_eq!(variables[0].enumeration, Some(enumeration()));
        let mut values = Values(vec![-1.0]);
        assert_eq!(read(&values, vr), Ok(InputDelay::Auto));
        values.set(vr, 1.0);
        assert_eq!(read(&values, vr), Ok(InputDelay::OneStep));
        values.set(vr, 2.0);
        assert!(read(&values, vr).unwrap_err().to_string().contains("input_delay_steps = 2"));
    }

    #[test]
    #[should_panic(expected = "not consecutive")]
    fn groups_must_be_consecutive() {
        InputGroups::new(&[&[1, 3]]);
    }
}
