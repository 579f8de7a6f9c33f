//! The spatial arm's kernels: the articulated-body algorithm for the Panda (N = 7) against
//! Pinocchio's `aba`, timed in C++ in the same run on the same states (benches/pinocchio), and
//! the spatial plant's doStep for the elastic Panda. Prints medians and ratios; asserts nothing
//! about time.
//!
//! Needs FLEXARM_DIST (its panda/robot.bin, from `fmu_build --urdf`) and, for the Pinocchio
//! side, FLEXARM_ROBOT_DATA (example-robot-data's robots directory) and
//! target/pinocchio/aba_bench (benches/pinocchio/build.sh); `./dev bench` provides all three.
mod common;
use flexarm::arm::ArmState;
use flexarm::arm::fast::FrictionLaw;
use flexarm::arm::spatial::{JointDrive, RobotDescription, SpatialArm, aba};
use flexarm::units::spatial_plant::{SpatialPlant, table};
use flexarm::units::{Unit, Values};
use nalgebra::{SVector, Vector3};
use std::hint::black_box;
use std::path::PathBuf;

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// One state of the dump: q, v, τ and Pinocchio's q̈.
type DumpedState = [SVector<f64, 7>; 4];

/// Pinocchio's timing line and its states, or why there are none.
fn pinocchio(dump: &std::path::Path) -> Result<(f64, Vec<DumpedState>), String> {
    let data = std::env::var("FLEXARM_ROBOT_DATA").map_err(|_| "FLEXARM_ROBOT_DATA is not set")?;
    let program = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/pinocchio/aba_bench");
    let urdf = PathBuf::from(data).join("panda_description/urdf/panda.urdf");
    let run = std::process::Command::new(&program)
        .arg(&urdf)
        .args(["panda_hand", "--robot", "panda", "--dump"])
        .arg(dump)
        .output()
        .map_err(|e| format!("{}: {e} (benches/pinocchio/build.sh builds it)", program.display()))?;
    let text = String::from_utf8_lossy(&run.stdout);
    // "pinocchio aba panda N=7: 1456.3 ns per call"
    let ns = text
        .lines()
        .find_map(|line| line.split(": ").nth(1)?.strip_suffix(" ns per call")?.trim().parse::<f64>().ok())
        .ok_or_else(|| format!("unexpected output of aba_bench: {text}{}", String::from_utf8_lossy(&run.stderr)))?;
    let csv = std::fs::read_to_string(dump).map_err(|e| format!("{}: {e}", dump.display()))?;
    let states = csv
        .lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|t| t.parse().unwrap_or(f64::NAN)).collect();
            std::array::from_fn(|b| SVector::<f64, 7>::from_fn(|i, _| v[b * 7 + i]))
        })
        .collect();
    Ok((ns, states))
}

/// The thesis arm (N = 3, every joint elastic, gravity in its plane) through the planar kernel and
/// through the spatial one: what moving the planar FMUs onto the spatial code would cost.
fn planar_against_spatial() {
    use flexarm::arm::{ArmParams, fast};
    let mut arm = ArmParams::<3>::thesis();
    arm.gravity = nalgebra::Vector2::new(0.0, -9.81);
    let spatial = SpatialArm::<3>::from_description(&RobotDescription::from_planar(&arm)).expect("the thesis arm");
    let q = Vector3::new(1.0, -2.0, 1.0);
    let state = ArmState { q, dq: Vector3::new(0.2, -0.1, 0.3), qm: q.add_scalar(0.01), dqm: SVector::repeat(0.1) };
    let tau = Vector3::new(1.0, 0.5, -0.2);
    let (planar, _) = common::time_ns(201, 2000, || {
        black_box(fast::accelerations_with(black_box(&arm), black_box(&state), &tau, &nalgebra::Vector2::zeros(), FrictionLaw::StickSlip));
    });
    let (space, _) = common::time_ns(201, 2000, || {
        black_box(aba::accelerations(black_box(&spatial), black_box(&state), &tau, &Vector3::zeros(), FrictionLaw::StickSlip));
    });
    println!("## The thesis arm (N = 3) through the planar and the spatial kernel (load {})", common::load());
    println!("planar kernel {planar:.0} ns, spatial kernel {space:.0} ns: spatial / planar {:.2}× per evaluation", space / planar);
    println!();
}

fn main() {
    planar_against_spatial();
    let dist = PathBuf::from(std::env::var("FLEXARM_DIST").unwrap_or_else(|_| "dist".into()));
    let bytes = match std::fs::read(dist.join("panda/robot.bin")) {
        Ok(bytes) => bytes,
        Err(e) => {
            println!("## Spatial kernels: skipped ({}/panda/robot.bin: {e}; ./dev bench builds it)", dist.display());
            return;
        }
    };
    let panda = RobotDescription::from_bytes(&bytes).expect("a robot description");
    let mut rigid = panda.clone();
    for joint in &mut rigid.joints {
        joint.drive = JointDrive::RIGID;
    }
    let arm = SpatialArm::<7>::from_description(&rigid).expect("a valid Panda");
    println!("## Spatial articulated-body algorithm, Panda N = 7, all joints rigid (load {})", common::load());
    let dump = std::env::temp_dir().join(format!("flexarm-aba-{}.csv", std::process::id()));
    let (pinocchio_ns, states) = match pinocchio(&dump) {
        Ok(found) => (Some(found.0), found.1),
        Err(why) => {
            println!("Pinocchio side skipped: {why}");
            let state = [SVector::from(READY), SVector::repeat(0.5), SVector::repeat(1.0), SVector::zeros()];
            (None, vec![state])
        }
    };
    let _ = std::fs::remove_file(&dump);
    let mut worst = 0.0f64;
    let inputs: Vec<(ArmState<f64, 7>, SVector<f64, 7>)> = states.iter().map(|[q, v, tau, _]| (ArmState { q: *q, dq: *v, qm: *q, dqm: *v }, *tau)).collect();
    for ((state, tau), [_, _, _, expected]) in inputs.iter().zip(&states) {
        if let Some((ddq, _)) = aba::accelerations(&arm, state, tau, &Vector3::zeros(), FrictionLaw::StickSlip) {
            worst = worst.max((ddq - expected).abs().max() / expected.abs().max());
        }
    }
    let (ours, _) = common::time_ns(21, 1, || {
        for (state, tau) in &inputs {
            black_box(aba::accelerations(black_box(&arm), black_box(state), black_box(tau), &Vector3::zeros(), FrictionLaw::StickSlip));
        }
    });
    let ours = ours / inputs.len() as f64;
    match pinocchio_ns {
        Some(theirs) => {
            println!("| kernel | ns per call |");
            println!("|---|---:|");
            println!("| flexarm spatial aba | {ours:.0} |");
            println!("| Pinocchio aba (C++, g++ -O3) | {theirs:.0} |");
            println!("flexarm / Pinocchio: {:.2}× (target ≤ 1.5×, aim 1.0×), on the same {} states; largest difference of the accelerations {worst:.1e} of the largest", ours / theirs, inputs.len());
        }
        None => println!("flexarm spatial aba: {ours:.0} ns per call"),
    }

    // doStep of the elastic Panda (its robot file's drives), 1 ms: held at rest by the gravity
    // torques from the static start, and released from rest with relaxed springs (falling).
    println!();
    println!("## Spatial plant doStep, elastic Panda, h = 1 ms (load {})", common::load());
    let (spec, _) = table(&panda);
    for (case, falling) in [("held at rest (static start, τ = G(q))", false), ("falling (springs relaxed, τ = 0)", true)] {
        let mut values: Values = spec.start_values();
        let set = |values: &mut Values, name: &str, value: f64| values.set(spec.by_name(name).expect("a variable").value_reference, value);
        for (k, angle) in READY.iter().enumerate() {
            set(&mut values, &format!("q_start[{}]", k + 1), *angle);
        }
        set(&mut values, "qm_start_static", if falling { 0.0 } else { 1.0 });
        let mut plant = SpatialPlant::<7>::new();
        plant.initialize(&mut values, 0.0, &mut Vec::new()).expect("initialize");
        if !falling {
            let gravity = flexarm::arm::spatial::rnea::gravity_torques(plant.model(), &SVector::from(READY));
            for k in 0..7 {
                set(&mut values, &format!("tau[{}]", k + 1), gravity[k]);
            }
        }
        let mut time = 0.0;
        let steps = 2000;
        let clock = std::time::Instant::now();
        for _ in 0..steps {
            plant.step(&mut values, time, 1e-3, &mut Vec::new()).expect("step");
            time += 1e-3;
        }
        let per_step = clock.elapsed().as_secs_f64() / steps as f64 * 1e6;
        println!("{case}: {per_step:.2} µs per doStep over {steps} steps (2 s)");
    }
}
