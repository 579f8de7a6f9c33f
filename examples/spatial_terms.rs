//! Prints the spatial model's dynamics terms for states read from stdin, so that an
//! independent library (Pinocchio, in tests/python/test_spatial.py) can check them.
//!
//! `spatial_terms ROBOT.bin [--rigid]` (ROBOT.bin: the description `fmu_build --urdf` writes
//! beside the FMUs). `--rigid` makes every joint rigid without rotor or friction. Each input line
//! is `q, dq, tau, ddq` (4N numbers, comma-separated); each output line is, comma-separated:
//! the plant's accelerations under tau (N), the Newton–Euler torques for ddq (N), the mass
//! matrix (N², row-major), the gravity torques (N), the tip position (3), its rotation (9,
//! row-major) and its Jacobian (6N, row-major, LOCAL_WORLD_ALIGNED).
use flexarm::arm::ArmState;
use flexarm::arm::fast::FrictionLaw;
use flexarm::arm::spatial::kinematics::Frames;
use flexarm::arm::spatial::{JointDrive, RobotDescription, SpatialArm, aba, crba, rnea};
use nalgebra::{SVector, Vector3};
use std::io::{BufRead, Write};

fn run<const N: usize>(robot: &RobotDescription) -> Result<(), String> {
    let arm = SpatialArm::<N>::from_description(robot)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for (number, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.map_err(|e| format!("stdin: {e}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let numbers: Vec<f64> = line.split(',').map(|t| t.trim().parse::<f64>().map_err(|e| format!("line {}: {t:?}: {e}", number + 1))).collect::<Result<_, _>>()?;
        if numbers.len() != 4 * N {
            return Err(format!("line {}: {} numbers, expected 4 × {N}", number + 1, numbers.len()));
        }
        let part = |k: usize| SVector::<f64, N>::from_fn(|i, _| numbers[k * N + i]);
        let (q, dq, tau, ddq) = (part(0), part(1), part(2), part(3));
        let state = ArmState { q, dq, qm: q, dqm: dq };
        let (acceleration, _) = aba::accelerations(&arm, &state, &tau, &Vector3::zeros(), FrictionLaw::StickSlip).ok_or("singular inertia")?;
        let torque = rnea::inverse_dynamics(&arm, &q, &dq, &ddq);
        let mass = crba::mass_matrix(&arm, &q);
        let gravity = rnea::gravity_torques(&arm, &q);
        let frames = Frames::new(&arm, &q);
        let (position, rotation) = frames.tip(&arm);
        let jacobian = frames.tip_jacobian(&arm);
        let mut fields: Vec<f64> = acceleration.iter().chain(torque.iter()).copied().collect();
        fields.extend(mass.transpose().iter()); // column-major storage: the transpose's is row-major
        fields.extend(gravity.iter());
        fields.extend(position.iter());
        fields.extend(rotation.transpose().iter());
        fields.extend(jacobian.transpose().iter());
        let text: Vec<String> = fields.iter().map(|v| format!("{v:?}")).collect();
        writeln!(out, "{}", text.join(",")).map_err(|e| format!("stdout: {e}"))?;
    }
    Ok(())
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = (|| {
        let path = args.first().ok_or("usage: spatial_terms ROBOT.bin [--rigid]")?;
        let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
        let mut robot = RobotDescription::from_bytes(&bytes)?;
        if args.iter().any(|a| a == "--rigid") {
            for joint in &mut robot.joints {
                joint.drive = JointDrive::RIGID;
            }
        }
        macro_rules! dispatch {
            ($($n:literal),*) => {
                match robot.joints.len() {
                    $($n => run::<$n>(&robot),)*
                    n => Err(format!("{n} joints: this program handles 2 to 10")),
                }
            };
        }
        dispatch!(2, 3, 4, 5, 6, 7, 8, 9, 10)
    })();
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("spatial_terms: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
