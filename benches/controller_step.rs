//! Cost of one controller communication step as the master loop drives it: update_outputs
//! (τ from the inputs, exact jets) + doStep, at h = 1 ms.
//! - Held inputs: each controller from its default start with the first link moving, the same
//!   inputs at every step. The law then fights a measured state that never responds, which makes
//!   FlexCompensation's in-step prediction of the plant violent (5 DOPRI5 steps per 1 ms).
//! - Along its scenario: the inputs each controller received in its scenario's closed loop
//!   (S5-line hybrid, S6-line-midmass compensation, S4-impact ρ = 1), recorded through the Rust
//!   master on the built FMUs (`$FLEXARM_DIST`, default `dist/`) and replayed into the unit, which
//!   then computes the very torques of that run (checked bit for bit); only the controller's
//!   calls are timed.
//! - HybridCartesianJoint for a Gauss–Seidel master (inputs current) and for a Jacobi master with
//!   input_delay_steps = 1 (the measured state is first predicted across the step by RK4 of the
//!   model).
//!
//! Prints the medians over many repetitions.
#[path = "../examples/master/mod.rs"]
#[allow(dead_code)]
mod master;
#[path = "../examples/held_inputs/mod.rs"]
mod held_inputs;
use held_inputs::HeldInputs;

use flexarm::units::hybrid::{HybridCartesianJoint, Layout, build};
use flexarm::units::{Causality, Kind, ModelSpec, Unit, Values};
use std::path::{Path, PathBuf};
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

/// Median (ns) of update_outputs + doStep of a controller under held inputs
/// ([`held_inputs`]), over 20,000 steps.
fn measure_unit<U: Unit>(mut driver: HeldInputs<U>) -> f64 {
    let mut samples = Vec::with_capacity(20000);
    let mut sink = 0.0;
    for _ in 0..20000 {
        let start = Instant::now();
        driver.step();
        samples.push(start.elapsed().as_nanos() as f64);
        sink += driver.torque_sum();
    }
    std::hint::black_box(sink);
    median(&mut samples).0
}

/// The scenario `family`'s `case` in the Rust master on the built FMUs, recording the
/// controller's Real inputs and its torque at every point: (input value references of `spec`,
/// one row of inputs per point, one row of torques per point, the controller's start values).
struct Recorded {
    inputs: Vec<u32>,
    rows: Vec<Vec<f64>>,
    torques: Vec<Vec<f64>>,
    start: Vec<(u32, f64)>,
}

/// `folder`: the FMUs of `<dist>/<folder>` (a URDF build's), "" for the planar ones.
fn record_from(spec: &ModelSpec, family: &str, case: &str, tau: &[u32], folder: &str, own: bool) -> Recorded {
    use master::cosim::{Master, Method};
    use master::scenario::Scenario;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dist = dist().join(folder);
    let scenario = Scenario::from_file(&root.join("examples/scenarios").join(format!("{family}.toml"))).expect("scenario loads");
    let inputs: Vec<&flexarm::units::Variable> = spec.variables.iter().filter(|v| v.causality == Causality::Input && v.kind == Kind::Real).collect();
    let names: Vec<String> = inputs.iter().map(|v| format!("ctrl.{}", v.name)).chain(tau.iter().map(|&vr| format!("ctrl.{}", spec.variables[vr as usize].name))).collect();
    let names = if own { names } else { names[..inputs.len()].iter().cloned().chain(names[..tau.len()].iter().cloned()).collect() };
    let master = Master::load(&scenario, &dist, case, Method::GaussSeidel, None, None)
        .unwrap_or_else(|e| panic!("{family} {case}: {e} (build the FMUs into {} first: ./dev bench does)", dist.display()));
    let run = master.run(&names).expect("closed-loop run");
    let width = names.len();
    let rows: Vec<Vec<f64>> = run.values.chunks(width).map(|row| row[..inputs.len()].to_vec()).collect();
    let torques = run.values.chunks(width).map(|row| row[inputs.len()..].to_vec()).collect();
    // The FMU's value references are the unit's (one variable table for both).
    let start = if own { master.start_values("ctrl").expect("the scenario has a ctrl unit") } else { Vec::new() };
    Recorded { inputs: inputs.iter().map(|v| v.value_reference).collect(), rows, torques, start }
}

fn dist() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::env::var_os("FLEXARM_DIST").map(PathBuf::from).unwrap_or_else(|| root.join("dist"))
}

/// Median (ns) of update_outputs + doStep of a controller fed the inputs of its closed-loop
/// run, point by point, as a Gauss–Seidel master sets them; also whether it reproduced that
/// run's torques exactly (it must: same inputs, same state, same code).
fn replay<U: Unit>(spec: ModelSpec, delay_vr: u32, tau: &[u32], family: &str, case: &str) -> (f64, bool) {
    replay_from::<U>(spec, delay_vr, tau, family, case, "", true)
}

/// [`replay`] on the FMUs of `<dist>/<folder>`; `own` = false: `U` is not the scenario's
/// controller but takes the same inputs (its defaults, not the scenario's start values; its
/// torques are its own, so "reproduced" is false).
fn replay_from<U: Unit>(spec: ModelSpec, delay_vr: u32, tau: &[u32], family: &str, case: &str, folder: &str, own: bool) -> (f64, bool) {
    let recorded = record_from(&spec, family, case, tau, folder, own);
    let h = 1e-3;
    let mut samples = Vec::new();
    let mut identical = true;
    for _ in 0..3 {
        let mut values: Values = spec.start_values();
        for &(vr, x) in &recorded.start {
            values.set(vr, x);
        }
        values.set(delay_vr, 0.0);
        let set_inputs = |values: &mut Values, row: &[f64]| {
            for (&vr, &x) in recorded.inputs.iter().zip(row) {
                values.set(vr, x);
            }
        };
        set_inputs(&mut values, &recorded.rows[0]);
        let mut unit = U::new();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        for (k, (row, torque)) in recorded.rows.iter().zip(&recorded.torques).enumerate() {
            let t = k as f64 * h;
            set_inputs(&mut values, row);
            let start = Instant::now();
            unit.inputs_set(&recorded.inputs);
            unit.update_outputs(&mut values, t, &mut log).unwrap();
            if k + 1 < recorded.rows.len() {
                unit.step(&mut values, t, h, &mut log).unwrap();
            }
            samples.push(start.elapsed().as_nanos() as f64);
            identical &= tau.iter().zip(torque).all(|(&vr, &x)| values.get(vr).to_bits() == x.to_bits());
            log.clear();
        }
    }
    (median(&mut samples).0, identical)
}

fn main() {
    use flexarm::units::{compensation, impact};
    println!("## Controller update_outputs + doStep, N = 3, h = 1 ms, Gauss-Seidel, held inputs (load {})", common::load());
    println!("| controller | median (µs) | target (µs) |");
    println!("|---|---:|---:|");
    let hybrid = measure_unit(held_inputs::hybrid());
    println!("| HybridCartesianJoint | {:.2} | 1.5 |", hybrid / 1e3);
    let flex = measure_unit(held_inputs::compensation());
    println!("| FlexCompensation | {:.2} | 5 |", flex / 1e3);
    let impact = measure_unit(held_inputs::impact());
    println!("| ImpactImpedance | {:.2} | 5 |", impact / 1e3);
    println!();
    println!("## The same, fed the inputs of each controller's scenario run (load {})", common::load());
    println!("| controller | scenario | median (µs) | target (µs) | torques of the closed loop reproduced |");
    println!("|---|---|---:|---:|---|");
    let (spec, l) = build(3);
    let (hybrid, same) = replay::<HybridCartesianJoint<3>>(spec, l.input_delay_steps, &l.tau, "s5_line", "hybrid");
    println!("| HybridCartesianJoint | S5-line hybrid | {:.2} | 1.5 | {} |", hybrid / 1e3, if same { "bit for bit" } else { "NO" });
    let (spec, l) = compensation::build(3);
    let (flex, same) = replay::<compensation::FlexCompensation<3>>(spec, l.input_delay_steps, &l.tau, "s6_line_midmass", "compensation");
    println!("| FlexCompensation | S6-line-midmass compensation | {:.2} | 5 | {} |", flex / 1e3, if same { "bit for bit" } else { "NO" });
    let (spec, l) = impact::build(3);
    let (impact, same) = replay::<impact::ImpactImpedance<3>>(spec, l.input_delay_steps, &l.tau, "s4_impact", "rho1_k1e5");
    println!("| ImpactImpedance | S4-impact ρ = 1, k = 1e5 | {:.2} | 5 | {} |", impact / 1e3, if same { "bit for bit" } else { "NO" });
    println!();
    spatial();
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

/// The spatial controllers of the arm7 build (`<dist>/arm7`, 7 joints, tip position m = 3), fed
/// their S5-space inputs; the unit is built here for the robot of that build (its `robot.bin`).
fn spatial() {
    use flexarm::arm::spatial::{RobotDescription, SpatialArm};
    use flexarm::units::controller_model::Spatial;
    use flexarm::units::hybrid::build_for;
    let bin = dist().join("arm7").join("robot.bin");
    let Ok(bytes) = std::fs::read(&bin) else {
        println!("(no {}: build arm7 for the spatial controllers, ./dev bench does)", bin.display());
        return;
    };
    let robot = RobotDescription::from_bytes(&bytes).expect("a robot description");
    println!("## Spatial controllers, arm7 (N = 7, m = 3), fed their scenario's inputs, Gauss-Seidel (load {})", common::load());
    println!("| controller | scenario | median (µs) | target (µs) | torques of the closed loop reproduced |");
    println!("|---|---|---:|---:|---|");
    let (spec, l) = build_for::<3, Spatial>(7, Some(&robot));
    let (hybrid, same) = replay_from::<HybridCartesianJoint<7, 3, SpatialArm<7>>>(spec, l.input_delay_steps, &l.tau, "s5_space", "hybrid", "arm7", true);
    println!("| HybridCartesianJoint | S5-space hybrid | {:.2} | 10 | {} |", hybrid / 1e3, if same { "bit for bit" } else { "NO" });
    let (spec, l) = flexarm::units::compensation::build_for::<3, Spatial>(7, Some(&robot));
    let (flex, _) = replay_from::<flexarm::units::compensation::FlexCompensation<7, 3, SpatialArm<7>>>(spec, l.input_delay_steps, &l.tau, "s5_space", "hybrid", "arm7", false);
    println!("| FlexCompensation | S5-space's inputs (the hybrid run's) | {:.2} | 25 | (another law) |", flex / 1e3);
}
