//! Cost of one FlexArm doStep of 1 ms (N = 3), elastic thesis arm and rigid arm, under torques.
//! A plain timing loop (harness = false): prints the median and the 90th percentile in µs.
//! Run with `cargo bench --bench plant_step`.
use flexarm::units::plant::Plant;
use flexarm::units::{Unit, Values};
use std::hint::black_box;
use std::time::Instant;

fn measure(label: &str, rigid: bool) {
    let mut plant = <Plant<3> as Unit>::new();
    let mut values: Values = <Plant<3> as Unit>::spec_for(3).start_values();
    let layout = plant.layout().clone();
    for i in 0..3 {
        if rigid {
            values.set(layout.arm.elastic[i], 0.0);
        }
    }
    plant.initialize(&mut values, 0.0, &mut Vec::new()).expect("initialize");
    let mut log = Vec::new();
    let h = 1e-3;
    let mut t: f64 = 0.0;
    let mut samples = Vec::with_capacity(20_000);
    for k in 0..22_000 {
        // Torques that change every step, as from a controller.
        let phase = t * 2.0;
        values.set(layout.tau[0], 20.0 * phase.sin());
        values.set(layout.tau[1], -10.0 * phase.cos());
        values.set(layout.tau[2], 5.0 * (0.5 * phase).sin());
        let start = Instant::now();
        plant.step(black_box(&mut values), t, h, &mut log).expect("step");
        let elapsed = start.elapsed();
        if k >= 2_000 {
            samples.push(elapsed.as_secs_f64() * 1e6);
        }
        t += h;
    }
    samples.sort_by(f64::total_cmp);
    let median = samples[samples.len() / 2];
    let p90 = samples[samples.len() * 9 / 10];
    println!("{label}: doStep(1 ms) median {median:.2} µs, p90 {p90:.2} µs over {} steps", samples.len());
}

fn main() {
    measure("FlexArm N=3 elastic (thesis arm)", false);
    measure("FlexArm N=3 rigid", true);
}
