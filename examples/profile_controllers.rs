//! Drives one controller unit through `steps` Gauss–Seidel communication steps (update_outputs +
//! doStep at h = 1 ms, as `benches/controller_step.rs` does), for instruction counts under
//! `valgrind --tool=callgrind`, which are repeatable on a shared machine where timings are not:
//! `cargo build --release --example profile_controllers`, then
//! `valgrind --tool=callgrind target/release/examples/profile_controllers hybrid 2000`.
//! Prints a checksum of the torques, so that a change of the results shows.
#[path = "held_inputs/mod.rs"]
mod held_inputs;
use held_inputs::HeldInputs;

/// Sum of the torques over `steps` steps.
fn run<U: flexarm::units::Unit>(mut driver: HeldInputs<U>, steps: usize) -> f64 {
    (0..steps)
        .map(|_| {
            driver.step();
            driver.torque_sum()
        })
        .sum()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map(String::as_str).unwrap_or("hybrid");
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let checksum = match which {
        "hybrid" => run(held_inputs::hybrid(), steps),
        "compensation" => run(held_inputs::compensation(), steps),
        "impact" => run(held_inputs::impact(), steps),
        other => {
            eprintln!("unknown controller {other}: hybrid | compensation | impact");
            std::process::exit(2);
        }
    };
    println!("{which}: {steps} steps, torque checksum {checksum:.17e}");
}
