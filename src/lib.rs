//! flexarm: a redundant planar arm with elastic joints and the control laws of
//! Z. Lin, *Dynamic Control of Kinematically Redundant Manipulators* (Concordia, 1993),
//! packaged as FMI 2.0 Co-Simulation FMUs.
//!
//! Layers, each importing only the ones above it:
//! - [`math`]: scalar trait for f64 and time jets, linear-algebra helpers, timing laws;
//! - [`arm`]: the planar serial arm (kinematics, dynamics, elastic joints, friction, contact);
//! - [`solver`]: the adaptive ODE integrator used inside doStep;
//! - [`control`]: the thesis' control laws and desired trajectories, pure functions;
//! - [`units`]: one module per FMU: its variable table and its step, no FMI types;
//! - [`fmi`]: the only code that knows FMI 2.0: the exported C ABI, state machine, XML.
pub mod math;
pub mod arm;
pub mod solver;
pub mod control;
pub mod units;
pub mod fmi;

/// Number of joints the units of this library are compiled for (`FLEXARM_JOINTS`, default 3).
pub const JOINTS: usize = parse_joints(option_env!("FLEXARM_JOINTS"));

/// The robot this library was built for (`fmu_build --urdf`, through `FLEXARM_ROBOT`), or
/// `None` for the planar build.
pub fn embedded_robot() -> Option<arm::spatial::RobotDescription> {
    const BYTES: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/robot.bin"));
    if BYTES.is_empty() { None } else { arm::spatial::RobotDescription::from_bytes(BYTES).ok() }
}

const fn parse_joints(text: Option<&str>) -> usize {
    let Some(text) = text else { return 3 };
    let bytes = text.as_bytes();
    let mut value = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        assert!(bytes[i].is_ascii_digit(), "FLEXARM_JOINTS must be a number");
        value = value * 10 + (bytes[i] - b'0') as usize;
        i += 1;
    }
    assert!(value >= 2 && value <= 32, "FLEXARM_JOINTS must be between 2 and 32");
    value
}
