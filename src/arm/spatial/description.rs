//! What a robot description (a URDF and its robot file) says about a serial chain, as plain
//! numbers: the start values of the spatial plant's parameters. `fmu_build` fills it (the only
//! code that reads URDF); the library built for that robot embeds it (`FLEXARM_ROBOT`, see
//! `build.rs`) so that its variable table, and so its GUID, is the one `fmu_build` packs.
use serde::{Deserialize, Serialize};

/// Mass properties of one moving link, with everything rigidly fixed to it merged in, in the
/// frame of the joint that moves it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkInertia {
    pub mass: f64,
    /// Centre of mass.
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, in the joint frame's axes: ixx, ixy, ixz, iyy, iyz, izz.
    pub inertia: [f64; 6],
}

/// The drive of one joint: rigid, or elastic with Spong's spring between motor and link, and
/// its friction. The URDF's `<dynamics damping friction>` gives `viscous` and `coulomb`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDrive {
    pub elastic: bool,
    /// Spring stiffness K [N·m/rad] (elastic joints).
    pub stiffness: f64,
    /// Damping of the spring, in parallel with it [N·m·s/rad] (elastic joints).
    pub damping: f64,
    /// Rotor inertia [kg·m²]: its own coordinate for an elastic joint, added to the link's for a rigid one.
    pub motor_inertia: f64,
    /// Viscous friction [N·m·s/rad], on the motor shaft (on the joint if rigid).
    pub viscous: f64,
    /// Coulomb friction torque [N·m], on the motor shaft (on the joint if rigid).
    pub coulomb: f64,
}

impl JointDrive {
    /// A rigid joint without rotor inertia or friction (the default of a robot file).
    pub const RIGID: JointDrive = JointDrive { elastic: false, stiffness: 0.0, damping: 0.0, motor_inertia: 0.0, viscous: 0.0, coulomb: 0.0 };
}

/// One moving (revolute or continuous) joint of the chain and the link it moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDescription {
    /// The URDF joint's name (for the documentation).
    pub name: String,
    /// The URDF name of the link it moves.
    pub link: String,
    /// Placement of the joint frame in the previous joint's frame (the base's for the first),
    /// at zero angle: URDF origin xyz [m] and rpy [rad] (fixed joints in between folded in).
    pub origin_xyz: [f64; 3],
    pub origin_rpy: [f64; 3],
    /// Unit rotation axis in the joint frame.
    pub axis: [f64; 3],
    pub inertia: LinkInertia,
    pub drive: JointDrive,
}

/// A serial chain from a base link to a tip link.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotDescription {
    /// The URDF robot's name.
    pub name: String,
    pub base_link: String,
    pub tip_link: String,
    pub joints: Vec<JointDescription>,
    /// Placement of the tip frame in the last joint's frame (the tip link's frame, moved by
    /// `--tip-offset` along its own axes).
    pub tip_xyz: [f64; 3],
    pub tip_rpy: [f64; 3],
    /// Gravity acceleration in the base frame [m/s²].
    pub gravity: [f64; 3],
    /// Stick band of the Coulomb friction [rad/s] (the robot file's `coulomb_velocity`).
    pub coulomb_velocity: f64,
}

impl RobotDescription {
    /// The compact binary form the library embeds (exact for every f64).
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_stdvec(self).expect("a robot description always serialises")
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        postcard::from_bytes(bytes).map_err(|e| format!("not a robot description: {e}"))
    }
}
