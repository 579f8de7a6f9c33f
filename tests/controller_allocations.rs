//! The controllers' communication step (update_outputs + doStep, as a Gauss–Seidel master
//! drives it) allocates nothing once running: their jets, decompositions and integrations use
//! fixed-size storage.
use flexarm::units::Unit;

#[path = "common/counting_allocator.rs"]
mod counting_allocator;
use counting_allocator::allocations;

#[path = "../examples/held_inputs/mod.rs"]
mod held_inputs;
use held_inputs::HeldInputs;

/// Allocations in `steps` communication steps of h = 1 ms after `warm_up` ones, the first link
/// moving (so that the laws do real work) and the inputs set before every output refresh.
fn step_allocations<U: Unit>(mut driver: HeldInputs<U>, warm_up: usize, steps: usize) -> usize {
    let mut count = 0;
    for k in 0..warm_up + steps {
        let before = allocations();
        driver.step();
        if k >= warm_up {
            count += allocations() - before;
        }
        assert!(driver.log().is_empty(), "unexpected log entries: {:?}", driver.log());
    }
    count
}

#[test]
fn controller_steps_do_not_allocate() {
    let n = step_allocations(held_inputs::hybrid(), 10, 200);
    assert_eq!(n, 0, "HybridCartesianJoint allocated {n} times in 200 steps");
    let n = step_allocations(held_inputs::compensation(), 10, 200);
    assert_eq!(n, 0, "FlexCompensation allocated {n} times in 200 steps");
    let n = step_allocations(held_inputs::impact(), 10, 200);
    assert_eq!(n, 0, "ImpactImpedance allocated {n} times in 200 steps");
}
