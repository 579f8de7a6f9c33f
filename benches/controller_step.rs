//! Cost of one HybridCartesianJoint communication step as the master loop drives it:
//! update_outputs (τ from the inputs, exact jets) + step (RK4 of q_ld, 4 substeps at h = 1 ms).
//! Prints the median over many repetitions.
use flexarm::units::hybrid::{HybridCartesianJoint, build};
use flexarm::units::Unit;
use std::time::Instant;

fn main() {
    let (spec, layout) = build(3);
    let mut values = spec.start_values();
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
    for k in 0..20000 {
        let t = k as f64 * h;
        let start = Instant::now();
        unit.update_outputs(&mut values, t, &mut Vec::new()).unwrap();
        unit.step(&mut values, t, h, &mut log).unwrap();
        samples.push(start.elapsed().as_nanos() as f64);
        sink += values.get(layout.tau[0]);
        if k % 1000 == 999 {
            unit.initialize(&mut values, 0.0, &mut log).unwrap();
        }
    }
    samples.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let median = samples[samples.len() / 2];
    let p90 = samples[samples.len() * 9 / 10];
    // update_outputs alone.
    let mut only = Vec::with_capacity(20000);
    for k in 0..20000 {
        let start = Instant::now();
        unit.update_outputs(&mut values, k as f64 * h, &mut Vec::new()).unwrap();
        only.push(start.elapsed().as_nanos() as f64);
    }
    only.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "HybridCartesianJoint<3> (h = 1 ms): update_outputs + doStep median {:.2} us (p90 {:.2} us); update_outputs alone median {:.2} us [{sink:.1e}]",
        median / 1e3,
        p90 / 1e3,
        only[only.len() / 2] / 1e3
    );
}
