//! FlexArm's doStep through the C ABI, as a master sees it, against a hand-written C closed form
//! of the same arm behind the same FMI calls at the same tolerance (benches/abi/closed_form.c).
//! This bench unpacks the built FMU's binary (`$FLEXARM_DIST/FlexArm.fmu`, default `dist/`;
//! build it first with `cargo run --release -p fmu_build -- --out dist`), compiles the baseline
//! and a small C master (benches/abi/harness.c) with `cc`, and runs them; one process loads both
//! binaries and times them in interleaved batches.
mod common;
use flexarm::units::plant;
use std::path::{Path, PathBuf};
use std::process::Command;

fn run(command: &mut Command) -> String {
    let output = command.output().unwrap_or_else(|e| panic!("{command:?}: {e}"));
    assert!(output.status.success(), "{command:?} failed:\n{}", String::from_utf8_lossy(&output.stderr));
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dist = std::env::var_os("FLEXARM_DIST").map(PathBuf::from).unwrap_or_else(|| root.join("dist"));
    let fmu = dist.join("FlexArm.fmu");
    if !fmu.exists() {
        eprintln!("fmi_abi: {} not found; build the FMUs first (cargo run --release -p fmu_build -- --out dist)", fmu.display());
        return;
    }
    let work = root.join("target/bench-abi");
    std::fs::create_dir_all(&work).expect("target/bench-abi");
    run(Command::new("unzip").args(["-o", "-q"]).arg(&fmu).args(["binaries/linux64/FlexArm.so", "modelDescription.xml", "-d"]).arg(&work));
    let description = std::fs::read_to_string(work.join("modelDescription.xml")).expect("modelDescription.xml");
    let guid = description.split("guid=\"").nth(1).and_then(|rest| rest.split('"').next()).expect("guid in modelDescription.xml");
    let baseline = work.join("closed_form.so");
    let harness = work.join("harness");
    run(Command::new("cc").args(["-O2", "-shared", "-fPIC", "-o"]).arg(&baseline).arg(root.join("benches/abi/closed_form.c")).arg("-lm"));
    run(Command::new("cc").args(["-O2", "-o"]).arg(&harness).arg(root.join("benches/abi/harness.c")).args(["-ldl", "-lm"]));

    let layout = plant::layout(3);
    let mut flexarm_vrs: Vec<u32> = layout.start.dq_start.clone();
    flexarm_vrs.extend(&layout.tau);
    for outputs in [&layout.q, &layout.dq, &layout.qm, &layout.dqm] {
        flexarm_vrs.extend(outputs);
    }
    let baseline_vrs: Vec<u32> = (0..18).collect();
    let mut command = Command::new(&harness);
    command.arg(work.join("binaries/linux64/FlexArm.so")).arg(guid).args(flexarm_vrs.iter().map(u32::to_string));
    command.arg(&baseline).arg("closed-form").args(baseline_vrs.iter().map(u32::to_string));
    let output = run(&mut command);
    let fields: Vec<f64> = output.split_whitespace().map(|f| f.parse().expect("harness output")).collect();
    let (flexarm, closed, difference) = (fields[0], fields[1], fields[2]);
    println!("## Plant doStep through the C ABI (SetReal τ, DoStep 1 ms, GetReal 12), N = 3, rtol 1e-10 (load {})", common::load());
    println!("| FlexArm.so (µs) | C closed form (µs) | ratio | state difference after 1 s |");
    println!("|---:|---:|---:|---:|");
    println!("| {:.3} | {:.3} | {:.2}× | {difference:.1e} |", flexarm / 1e3, closed / 1e3, flexarm / closed);
}
