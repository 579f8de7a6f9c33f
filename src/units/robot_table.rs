//! The block of a spatial arm's parameters in a unit's table: every number of the robot
//! description (joint placements and axes, link masses, centres of mass and inertia tensors,
//! the drives, gravity, the tip frame) as a parameter. The spatial plant has it bare
//! (`joint[1].origin.xyz[1]`, …) and each spatial controller as its own model
//! (`model.joint[1].origin.xyz[1]`, …), built and read back by one piece of code, so that a
//! mismatch study edits the controller's copy alone.
use super::arm_table::{ArmRole, ArmRow, ArmTable};
use super::{TableBuilder, UnitError, Values};
use crate::arm::ArmParams;
use crate::arm::spatial::{JointDescription, LinkInertia, RobotDescription, SpatialArm};

const AXES: [&str; 3] = ["x", "y", "z"];
const INERTIA_ENTRIES: [&str; 6] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];

/// Value references of one joint's geometry and its link's inertia.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JointLayout {
    pub origin_xyz: [u32; 3],
    pub origin_rpy: [u32; 3],
    pub axis: [u32; 3],
    pub mass: u32,
    pub com: [u32; 3],
    pub inertia: [u32; 6],
}

/// Value references of the block, and the description it was built from (its names; the numbers
/// are read back from the parameters).
#[derive(Clone, Debug, PartialEq)]
pub struct RobotTable {
    pub prefix: String,
    pub joints: Vec<JointLayout>,
    /// The drive rows (`joint[k].elastic`, …): the arm table's, with the robot's start values.
    pub drives: ArmTable,
    pub gravity: [u32; 3],
    pub tip_xyz: [u32; 3],
    pub tip_rpy: [u32; 3],
    pub robot: RobotDescription,
}

impl RobotTable {
    /// Adds the block for `robot`: geometry and inertia, the drive rows of `drive_rows` (rows the
    /// block lacks take [`ArmParams::thesis`]'s values when read: a model without friction),
    /// gravity, the tip frame.
    pub fn add(b: &mut TableBuilder, robot: &RobotDescription, prefix: &str, role: ArmRole, drive_rows: &[&[ArmRow]]) -> Self {
        let n = robot.joints.len();
        let whose = |what: String| match role {
            ArmRole::Plant => what,
            ArmRole::Model => format!("Controller model: {what}"),
        };
        let vector3 = |b: &mut TableBuilder, name: &str, unit: &'static str, start: [f64; 3], what: &str| -> [u32; 3] {
            std::array::from_fn(|k| b.parameter(format!("{prefix}{name}[{}]", k + 1), Some(unit), start[k], whose(format!("{what}, {}", AXES[k]))).vr())
        };
        let mut joints = Vec::with_capacity(n);
        for (i, joint) in robot.joints.iter().enumerate() {
            let k = i + 1;
            let previous = if i == 0 { format!("the base ({})", robot.base_link) } else { format!("joint {i}'s frame") };
            let JointDescription { name, link, origin_xyz, origin_rpy, axis, inertia: LinkInertia { mass, com, inertia }, .. } = joint;
            joints.push(JointLayout {
                origin_xyz: vector3(b, &format!("joint[{k}].origin.xyz"), "m", *origin_xyz, &format!("Origin of joint {k} (URDF {name}) in {previous} at zero angle")),
                origin_rpy: vector3(b, &format!("joint[{k}].origin.rpy"), "rad", *origin_rpy, &format!("Orientation of joint {k}'s frame in {previous}, roll-pitch-yaw (URDF convention R = Rz Ry Rx)")),
                axis: vector3(b, &format!("joint[{k}].axis"), "1", *axis, &format!("Rotation axis of joint {k} in its own frame (normalised)")),
                mass: b.parameter(format!("{prefix}link[{k}].mass"), Some("kg"), *mass, whose(format!("Mass of link {k} (URDF {link}, with everything rigidly fixed to it)"))).min(0.0).vr(),
                com: vector3(b, &format!("link[{k}].com"), "m", *com, &format!("Centre of mass of link {k} in joint {k}'s frame")),
                inertia: std::array::from_fn(|e| {
                    let what = format!("Inertia tensor of link {k} about its centre of mass, in joint {k}'s axes: {}", INERTIA_ENTRIES[e]);
                    b.parameter(format!("{prefix}link[{k}].inertia.{}", INERTIA_ENTRIES[e]), Some("kg.m2"), inertia[e], whose(what)).vr()
                }),
            });
        }
        let drive_start = |row: ArmRow, k: usize| -> Option<f64> {
            let d = robot.joints.get(k.wrapping_sub(1)).map(|j| j.drive);
            match (row, d) {
                (ArmRow::CoulombVelocity, _) => Some(robot.coulomb_velocity),
                (ArmRow::Elastic, Some(d)) => Some(if d.elastic { 1.0 } else { 0.0 }),
                (ArmRow::Stiffness, Some(d)) => Some(d.stiffness),
                (ArmRow::Damping, Some(d)) => Some(d.damping),
                (ArmRow::MotorInertia, Some(d)) => Some(d.motor_inertia),
                (ArmRow::Viscous, Some(d)) => Some(d.viscous),
                (ArmRow::Coulomb, Some(d)) => Some(d.coulomb),
                _ => None,
            }
        };
        let drives = ArmTable::add_with_starts(b, n, prefix, role, drive_rows, &drive_start);
        let gravity = vector3(b, "gravity", "m/s2", robot.gravity, "Gravity acceleration in the base frame");
        let tip_link = &robot.tip_link;
        let tip_xyz = vector3(b, "tip.origin.xyz", "m", robot.tip_xyz, &format!("Origin of the tip frame (URDF {tip_link}, with the tip offset) in joint {n}'s frame"));
        let tip_rpy = vector3(b, "tip.origin.rpy", "rad", robot.tip_rpy, &format!("Orientation of the tip frame in joint {n}'s frame, roll-pitch-yaw"));
        Self { prefix: prefix.into(), joints, drives, gravity, tip_xyz, tip_rpy, robot: robot.clone() }
    }

    /// The description the parameters now say (names from the table's robot). The drives'
    /// checks name their variables with the prefix.
    pub fn read_description<const N: usize>(&self, values: &Values) -> Result<RobotDescription, UnitError> {
        self.read_description_with::<N>(values, &|_| {})
    }

    /// As [`Self::read_description`], with `settle` applied to the drives as read (e.g. every
    /// joint rigid, for a block without the `elastic` rows).
    pub fn read_description_with<const N: usize>(&self, values: &Values, settle: &dyn Fn(&mut ArmParams<N>)) -> Result<RobotDescription, UnitError> {
        let vector3 = |vrs: &[u32; 3]| vrs.map(|vr| values.get(vr));
        let drives: ArmParams<N> = self.drives.read_with(values, settle)?;
        let mut robot = self.robot.clone();
        for (i, (joint, jl)) in robot.joints.iter_mut().zip(&self.joints).enumerate() {
            joint.origin_xyz = vector3(&jl.origin_xyz);
            joint.origin_rpy = vector3(&jl.origin_rpy);
            joint.axis = vector3(&jl.axis);
            joint.inertia = LinkInertia { mass: values.get(jl.mass), com: vector3(&jl.com), inertia: jl.inertia.map(|vr| values.get(vr)) };
            joint.drive = drives.drive(i);
        }
        robot.coulomb_velocity = drives.coulomb_velocity;
        robot.gravity = vector3(&self.gravity);
        robot.tip_xyz = vector3(&self.tip_xyz);
        robot.tip_rpy = vector3(&self.tip_rpy);
        Ok(robot)
    }

    /// The arm the parameters describe, validated; an error names the variable with the prefix.
    pub fn read<const N: usize>(&self, values: &Values) -> Result<SpatialArm<N>, UnitError> {
        self.read_with::<N>(values, &|_| {})
    }

    /// As [`Self::read`], with `settle` applied to the drives ([`Self::read_description_with`]).
    pub fn read_with<const N: usize>(&self, values: &Values, settle: &dyn Fn(&mut ArmParams<N>)) -> Result<SpatialArm<N>, UnitError> {
        SpatialArm::<N>::from_description(&self.read_description_with::<N>(values, settle)?).map_err(|e| UnitError::Error(format!("{}{e}", self.prefix)))
    }
}
