//! Drives one controller unit through `steps` Gauss–Seidel communication steps (update_outputs +
//! doStep at h = 1 ms, as `benches/controller_step.rs` does), for instruction counts under
//! `valgrind --tool=callgrind`, which are repeatable on a shared machine where timings are not:
//! `cargo build --release --example profile_controllers`, then
//! `valgrind --tool=callgrind target/release/examples/profile_controllers hybrid 2000`.
//! Prints a checksum of the torques, so that a change of the results shows.
use flexarm::units::input_delay::InputGroups;
use flexarm::units::{ModelSpec, Unit, Values, compensation, hybrid, impact};

fn run<U: Unit>(spec: ModelSpec, groups: &InputGroups, delay_vr: u32, rate_vr: u32, tau_vr: &[u32], steps: usize) -> f64 {
    let inputs: Vec<u32> = groups.0.iter().flat_map(|range| range.clone()).collect();
    let mut values: Values = spec.start_values();
    values.set(delay_vr, 0.0);
    let mut unit = U::new();
    let mut log = Vec::new();
    unit.initialize(&mut values, 0.0, &mut log).unwrap();
    values.set(rate_vr, 0.1);
    let h = 1e-3;
    let mut checksum = 0.0;
    for k in 0..steps {
        let t = k as f64 * h;
        unit.inputs_set(&inputs);
        unit.update_outputs(&mut values, t, &mut Vec::new()).unwrap();
        unit.step(&mut values, t, h, &mut log).unwrap();
        checksum += tau_vr.iter().map(|&vr| values.get(vr)).sum::<f64>();
        log.clear();
    }
    checksum
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map(String::as_str).unwrap_or("hybrid");
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let checksum = match which {
        "hybrid" => {
            let (spec, l) = hybrid::build(3);
            run::<hybrid::HybridCartesianJoint<3>>(spec, &l.input_groups, l.input_delay_steps, l.dq[0], &l.tau, steps)
        }
        "compensation" => {
            let (spec, l) = compensation::build(3);
            run::<compensation::FlexCompensation<3>>(spec, &l.input_groups, l.input_delay_steps, l.dq[0], &l.tau, steps)
        }
        "impact" => {
            let (spec, l) = impact::build(3);
            run::<impact::ImpactImpedance<3>>(spec, &l.input_groups, l.input_delay_steps, l.dq[0], &l.tau, steps)
        }
        other => {
            eprintln!("unknown controller {other}: hybrid | compensation | impact");
            std::process::exit(2);
        }
    };
    println!("{which}: {steps} steps, torque checksum {checksum:.17e}");
}
