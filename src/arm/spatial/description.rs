//! What a robot description (a URDF and its robot file) says about a serial chain, as plain
//! numbers: the start values of the spatial plant's parameters. `fmu_build` fills it (the only
//! code that reads URDF); the library built for that robot embeds it (`FLEXARM_ROBOT`, see
//! `build.rs`) so that its variable table, and so its GUID, is the one `fmu_build` packs.
pub use crate::arm::drive::JointDrive;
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
    /// A planar arm as a spatial one: joint axes along z, links along each joint frame's x, the
    /// plane's gravity in x and y. Each link's rotational inertia becomes that of a thin disc in
    /// the plane (I/2, I/2, I), which moves only about z here.
    pub fn from_planar<const N: usize>(arm: &crate::arm::ArmParams<N>) -> Self {
        let joints = (0..N)
            .map(|i| {
                let k = i + 1;
                let inertia = arm.inertia[i];
                JointDescription {
                    name: format!("joint{k}"),
                    link: format!("link{k}"),
                    origin_xyz: [if i == 0 { 0.0 } else { arm.length[i - 1] }, 0.0, 0.0],
                    origin_rpy: [0.0; 3],
                    axis: [0.0, 0.0, 1.0],
                    inertia: LinkInertia { mass: arm.mass[i], com: [arm.com[i], 0.0, 0.0], inertia: [0.5 * inertia, 0.0, 0.0, 0.5 * inertia, 0.0, inertia] },
                    drive: arm.drive(i),
                }
            })
            .collect();
        RobotDescription {
            name: "planar".into(),
            base_link: "base".into(),
            tip_link: format!("link{N}"),
            joints,
            tip_xyz: [arm.length[N - 1], 0.0, 0.0],
            tip_rpy: [0.0; 3],
            gravity: [arm.gravity.x, arm.gravity.y, 0.0],
            coulomb_velocity: arm.coulomb_velocity,
        }
    }

    /// The compact binary form the library embeds (exact for every f64).
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_stdvec(self).expect("a robot description always serialises")
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        postcard::from_bytes(bytes).map_err(|e| format!("not a robot description: {e}"))
    }
}
