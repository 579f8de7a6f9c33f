//! Cost of one HybridCartesianJoint communication step as the master loop drives it:
//! update_outputs (τ from the inputs, exact jets) + step (RK4 of q_ld, 4 substeps at h = 1 ms),
//! for a Gauss–Seidel master (inputs current) and for a Jacobi master with
//! input_delay_steps = 1 (the measured state is first predicted across the step: RK4 of the
//! model, 4 substeps). Prints the medians over many repetitions.
use flexarm::units::hybrid::{HybridCartesianJoint, Layout, build};
use flexarm::units::{Unit, Values};
use std::time::Instant;
mod common;

fn median(samples: &mut [f64]) -> (f64, f64) {
    samples.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (samples[samples.len() / 2], samples[samples.len() * 9 / 10])
}

/// Median and p90 (ns) of update_outputs + step, and of update_outputs alone.
fn measure(delay: f64) -> ((f64, f64), (f64, f64), f64) {
    let (spec, layout): (_, Layout) = build(3);
    let mut values: Values = spec.start_values();
    values.set(layout.input_delay_steps, delay);
    let inputs: Vec<u32> = [&layout.q, &layout.dq, &layout.qm, &layout.dqm].iter().flat_map(|v| v.iter().copied()).chain(layout.xd.iter().flatten().copied()).collect();
    let mut unit = HybridCartesianJoint::<3>::new();
    let mut log = Vec::new();
    unit.initialize(&mut values, 0.0, &mut log).unwrap();
    // A moving reference and a perturbed measured state, so the law does real work.
    values.set(layout.xd[1][0], -0.2);
    values.set(layout.xd[2][1], 0.1);
    values.set(layout.dq[0], 0.1);
    values.set(layout.qm[1], values.get(layout.qm[1]) + 0.01);
    let h = 1e-3;
    let mut samples = Vec::with_capacity(20000);
    let mut sink = 0.0;
    // One step first, so that a Jacobi read has a step to predict across.
    unit.step(&mut values, 0.0, h, &mut log).unwrap();
    for k in 1..20000 {
        let t = k as f64 * h;
        let start = Instant::now();
        // Gauss–Seidel: the master sets the inputs after the step; Jacobi: only before the next.
        if delay == 0.0 {
            unit.inputs_set(&inputs);
        }
        unit.update_outputs(&mut values, t, &mut Vec::new()).unwrap();
        if delay != 0.0 {
            unit.inputs_set(&inputs);
        }
        unit.step(&mut values, t, h, &mut log).unwrap();
        samples.push(start.elapsed().as_nanos() as f64);
        sink += values.get(layout.tau[0]);
        if k % 1000 == 999 {
            unit.initialize(&mut values, 0.0, &mut log).unwrap();
            unit.step(&mut values, 0.0, h, &mut log).unwrap();
        }
    }
    let both = median(&mut samples);
    let mut only = Vec::with_capacity(20000);
    for k in 0..20000 {
        let start = Instant::now();
        unit.update_outputs(&mut values, k as f64 * h, &mut Vec::new()).unwrap();
        only.push(start.elapsed().as_nanos() as f64);
    }
    (both, median(&mut only), sink)
}

/// Median (ns) of update_outputs + doStep of any controller at h = 1 ms in a Gauss–Seidel
/// master (input_delay_steps = 0), from its default start with the first link moving.
fn measure_unit<U: Unit>(spec: flexarm::units::ModelSpec, inputs: Vec<u32>, delay_vr: u32, rate_vr: u32, tau_vr: u32) -> f64 {
    let mut values: Values = spec.start_values();
    values.set(delay_vr, 0.0);
    let mut unit = U::new();
    let mut log = Vec::new();
    unit.initialize(&mut values, 0.0, &mut log).unwrap();
    values.set(rate_vr, 0.1);
    let h = 1e-3;
    let mut samples = Vec::with_capacity(20000);
    let mut sink = 0.0;
    for k in 0..20000 {
        let t = k as f64 * h;
        let start = Instant::now();
        unit.inputs_set(&inputs);
        unit.update_outputs(&mut values, t, &mut Vec::new()).unwrap();
        unit.step(&mut values, t, h, &mut log).unwrap();
        samples.push(start.elapsed().as_nanos() as f64);
        sink += values.get(tau_vr);
        log.clear();
    }
    std::hint::black_box(sink);
    median(&mut samples).0
}

fn all_inputs(groups: &flexarm::units::input_delay::InputGroups) -> Vec<u32> {
    groups.0.iter().flat_map(|range| range.clone()).collect()
}

fn main() {
    use flexarm::units::{compensation, impact};
    println!("## Controller update_outputs + doStep, N = 3, h = 1 ms, Gauss-Seidel (load {})", common::load());
    println!("| controller | median (µs) | target (µs) |");
    println!("|---|---:|---:|");
    let (spec, l) = build(3);
    let hybrid = measure_unit::<HybridCartesianJoint<3>>(spec, all_inputs(&l.input_groups), l.input_delay_steps, l.dq[0], l.tau[0]);
    println!("| HybridCartesianJoint | {:.2} | 1.5 |", hybrid / 1e3);
    let (spec, l) = compensation::build(3);
    let flex = measure_unit::<compensation::FlexCompensation<3>>(spec, all_inputs(&l.input_groups), l.input_delay_steps, l.dq[0], l.tau[0]);
    println!("| FlexCompensation | {:.2} | 5 |", flex / 1e3);
    let (spec, l) = impact::build(3);
    let impact = measure_unit::<impact::ImpactImpedance<3>>(spec, all_inputs(&l.input_groups), l.input_delay_steps, l.dq[0], l.tau[0]);
    println!("| ImpactImpedance | {:.2} | 5 |", impact / 1e3);
    println!();
    for (delay, name) in [(0.0, "input_delay_steps = 0, Gauss-Seidel"), (1.0, "input_delay_steps = 1, Jacobi    ")] {
        let ((median, p90), (only, _), sink) = measure(delay);
        println!(
            "HybridCartesianJoint<3> (h = 1 ms, {name}): update_outputs + doStep median {:.2} us (p90 {:.2} us); update_outputs alone median {:.2} us [{sink:.1e}]",
            median / 1e3,
            p90 / 1e3,
            only / 1e3
        );
    }
}
