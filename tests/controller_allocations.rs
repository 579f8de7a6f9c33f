//! The controllers' communication step (update_outputs + doStep, as a Gauss–Seidel master
//! drives it) allocates nothing once running: their jets, decompositions and integrations use
//! fixed-size storage.
use flexarm::units::input_delay::InputGroups;
use flexarm::units::{ModelSpec, Unit, Values, compensation, hybrid, impact};

#[path = "common/counting_allocator.rs"]
mod counting_allocator;
use counting_allocator::allocations;

/// Allocations in `steps` communication steps of h = 1 ms after `warm_up` ones, the first link
/// moving (so that the laws do real work) and the inputs set before every output refresh.
fn step_allocations<U: Unit>(spec: ModelSpec, groups: &InputGroups, rate_vr: u32, warm_up: usize, steps: usize) -> usize {
    let inputs: Vec<u32> = groups.0.iter().flat_map(|range| range.clone()).collect();
    let mut values: Values = spec.start_values();
    let mut unit = U::new();
    let mut log = Vec::with_capacity(16);
    unit.initialize(&mut values, 0.0, &mut log).unwrap();
    values.set(rate_vr, 0.1);
    let mut count = 0;
    for k in 0..warm_up + steps {
        let t = k as f64 * 1e-3;
        let before = allocations();
        unit.inputs_set(&inputs);
        unit.update_outputs(&mut values, t, &mut log).unwrap();
        unit.step(&mut values, t, 1e-3, &mut log).unwrap();
        if k >= warm_up {
            count += allocations() - before;
        }
        assert!(log.is_empty(), "unexpected log entries: {log:?}");
    }
    count
}

#[test]
fn controller_steps_do_not_allocate() {
    let (spec, l) = hybrid::build(3);
    let n = step_allocations::<hybrid::HybridCartesianJoint<3>>(spec, &l.input_groups, l.dq[0], 10, 200);
    assert_eq!(n, 0, "HybridCartesianJoint allocated {n} times in 200 steps");
    let (spec, l) = compensation::build(3);
    let n = step_allocations::<compensation::FlexCompensation<3>>(spec, &l.input_groups, l.dq[0], 10, 200);
    assert_eq!(n, 0, "FlexCompensation allocated {n} times in 200 steps");
    let (spec, l) = impact::build(3);
    let n = step_allocations::<impact::ImpactImpedance<3>>(spec, &l.input_groups, l.dq[0], 10, 200);
    assert_eq!(n, 0, "ImpactImpedance allocated {n} times in 200 steps");
}
