//! Cost of one FlexArm doStep of 1 ms (N = 3) through `Unit::step`, the integrator's work per
//! doStep (right-hand-side evaluations, steps), and a work–precision table.
//!
//! The state is the one of issue 11: the thesis arm all elastic, q = [60, −120, 60]°,
//! q̇ = [0.3, −0.4, 0.5] rad/s, τ = [2, −1, 0.5] N·m held, h = 1 ms.
//! Run with `cargo bench --bench plant_step` (or `./dev bench` for the whole suite).
mod common;
use flexarm::solver::{Dopri5, SolverOptions};
use flexarm::units::plant::{self, Plant, PlantLayout};
use flexarm::units::{Unit, Values};
use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;

const H: f64 = 1e-3;
const TAU: [f64; 3] = [2.0, -1.0, 0.5];

fn started(rigid: bool, rtol: f64, atol: f64) -> (Plant<3>, Values, PlantLayout) {
    let mut plant = <Plant<3> as Unit>::new();
    let mut values: Values = <Plant<3> as Unit>::spec_for(3).start_values();
    let layout = plant.layout().clone();
    let rates = [0.3, -0.4, 0.5];
    for i in 0..3 {
        if rigid {
            values.set(layout.arm.elastic[i], 0.0);
        }
        values.set(layout.start.dq_start[i], rates[i]);
        values.set(layout.tau[i], TAU[i]);
    }
    values.set(layout.solver.rtol, rtol);
    values.set(layout.solver.atol, atol);
    plant.initialize(&mut values, 0.0, &mut Vec::new()).expect("initialize");
    (plant, values, layout)
}

/// Median and p90 (µs) of single doSteps, the first 2000 skipped (step-size memory settles).
fn step_cost(rigid: bool, rtol: f64, changing_torque: bool) -> (f64, f64) {
    let (mut plant, mut values, layout) = started(rigid, rtol, rtol * 1e-2);
    let mut log = Vec::new();
    let mut samples = Vec::with_capacity(20_000);
    let mut t: f64 = 0.0;
    for k in 0..22_000 {
        if changing_torque {
            // Torques that change every step, as from a controller.
            let phase = t * 2.0;
            values.set(layout.tau[0], 20.0 * phase.sin());
            values.set(layout.tau[1], -10.0 * phase.cos());
            values.set(layout.tau[2], 5.0 * (0.5 * phase).sin());
        }
        let start = Instant::now();
        plant.step(black_box(&mut values), t, H, &mut log).expect("step");
        let elapsed = start.elapsed();
        if k >= 2_000 {
            samples.push(elapsed.as_secs_f64() * 1e6);
        }
        t += H;
        if k % 5000 == 4999 {
            // Stay near the start state (the arm drifts away under constant torques).
            (plant, values, _) = started(rigid, rtol, rtol * 1e-2);
            t = 0.0;
        }
    }
    samples.sort_by(f64::total_cmp);
    (samples[samples.len() / 2], samples[samples.len() * 9 / 10])
}

/// The integrator's work per 1 ms doStep over the first second: the same solver and
/// right-hand side that `Plant::step` runs, with the report it returns.
fn work_per_step(rtol: f64, torques_held: bool) -> (f64, f64, f64) {
    let (plant, _, _) = started(false, rtol, rtol * 1e-2);
    let arm = plant.params().clone();
    let mut y = plant::pack(plant.state());
    let tau = SVector::<f64, 3>::from(TAU);
    let mut solver = Dopri5::new(SolverOptions { rtol, atol: rtol * 1e-2, max_step: plant::DEFAULT_MAX_STEP, ..SolverOptions::default() });
    let (mut evaluations, mut accepted, mut rejected) = (0, 0, 0);
    let mut last_stage = None;
    let steps = 1000;
    for k in 0..steps {
        let t = k as f64 * H;
        // As FlexArm does: the last stage is handed over while the torques stay the same.
        let mut derivative = if torques_held { last_stage } else { None };
        let report = solver
            .integrate_with_derivative(|_t, y| plant::state_derivative(&arm, None, y, &tau), t, &mut y, t + H, &mut derivative)
            .expect("integrate");
        last_stage = derivative;
        evaluations += report.rhs_evaluations;
        accepted += report.accepted_steps;
        rejected += report.rejected_steps;
    }
    let per = |n: usize| n as f64 / steps as f64;
    (per(evaluations), per(accepted), per(rejected))
}

/// The plant's state at t = 1 s and the RHS evaluations it took, integrated in one doStep of
/// 1 s with the step cap lifted, so that the tolerance alone sets the steps. (At h = 1 ms the
/// default cap solver.max_step = 1 ms binds: one DOPRI5 step per doStep at every rtol here.)
fn one_second(rtol: f64, atol: f64) -> (SVector<f64, 12>, usize) {
    let (plant, _, _) = started(false, rtol, atol);
    let arm = plant.params().clone();
    let mut y = plant::pack(plant.state());
    let tau = SVector::<f64, 3>::from(TAU);
    let mut solver = Dopri5::new(SolverOptions { rtol, atol, max_step: 1.0, ..SolverOptions::default() });
    let report = solver.integrate(|_t, y| plant::state_derivative(&arm, None, y, &tau), 0.0, &mut y, 1.0).expect("integrate");
    (SVector::from_iterator(y.iter().copied()), report.rhs_evaluations)
}

/// The same second as 1000 doSteps of 1 ms through `Unit::step` (default step cap).
fn one_second_in_steps(rtol: f64, atol: f64) -> SVector<f64, 12> {
    let (mut plant, mut values, _) = started(false, rtol, atol);
    let mut log = Vec::new();
    for k in 0..1000 {
        plant.step(&mut values, k as f64 * H, H, &mut log).expect("step");
    }
    SVector::from_iterator(plant::pack(plant.state()).iter().copied())
}

fn main() {
    println!("## FlexArm doStep, N = 3, h = 1 ms, rtol 1e-10 (load {})", common::load());
    println!("| case | median (µs) | p90 (µs) |");
    println!("|---|---:|---:|");
    for (label, rigid, changing) in [("elastic, issue-11 state, τ held", false, false), ("elastic, τ changing every step", false, true), ("rigid, τ changing every step", true, true)] {
        let (median, p90) = step_cost(rigid, 1e-10, changing);
        println!("| {label} | {median:.2} | {p90:.2} |");
    }
    println!();
    for (held, label) in [(true, "τ held"), (false, "τ changed every step")] {
        let (evaluations, accepted, rejected) = work_per_step(1e-10, held);
        println!("Integrator work per doStep (rtol 1e-10, first second, {label}): {evaluations:.2} RHS evaluations, {accepted:.2} accepted and {rejected:.3} rejected steps");
    }

    println!("\n## Work–precision, FlexArm N = 3, t = 0…1 s (error: max over the state against rtol 1e-13; atol = rtol/100)");
    println!("| rtol | one 1 s step: error | RHS evals | time (µs) | 1000 doSteps of 1 ms: error |");
    println!("|---:|---:|---:|---:|---:|");
    let (reference, _) = one_second(1e-13, 1e-15);
    for exponent in 6..=12 {
        let rtol = 10f64.powi(-exponent);
        let (y, evaluations) = one_second(rtol, rtol * 1e-2);
        let (micros, _) = common::time_ns(21, 1, || {
            black_box(one_second(rtol, rtol * 1e-2));
        });
        let stepped = one_second_in_steps(rtol, rtol * 1e-2);
        println!(
            "| 1e-{exponent} | {:.2e} | {evaluations} | {:.1} | {:.2e} |",
            (y - reference).abs().max(),
            micros / 1e3,
            (stepped - reference).abs().max()
        );
    }
}
