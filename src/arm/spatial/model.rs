//! The constant model of a spatial serial arm (Pinocchio's `Model`): for each joint its
//! placement in the previous joint's frame at zero angle, its axis, the rigid inertia of the
//! link it moves and its drive, then the tip frame and gravity. The algorithms (`aba`, `rnea`,
//! `crba`, `kinematics`) read it and keep their workspace on the stack.
//!
//! Frames: joint i's frame is fixed to the link it moves, with its origin on the axis, so that
//! a rotation by q_i about `axis` (in that frame) maps it from its zero-angle placement. Spatial
//! vectors are (angular, linear) pairs in a body's own frame, taken at its origin.
use super::description::{JointDrive, RobotDescription};
use crate::math::portable;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid transform: `rotation` holds the child frame's axes in parent coordinates (columns),
/// `translation` the child origin in parent coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Placement {
    pub const IDENTITY: Placement = Placement { rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), translation: Vector3::new(0.0, 0.0, 0.0) };

    /// URDF's `<origin xyz rpy>`: R = Rz(yaw) · Ry(pitch) · Rx(roll).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Placement { rotation: rotation_from_rpy(rpy), translation: Vector3::from(xyz) }
    }

    /// `self · other`: the placement of `other`'s child in `self`'s parent.
    pub fn then(&self, other: &Placement) -> Placement {
        Placement { rotation: self.rotation * other.rotation, translation: self.translation + self.rotation * other.translation }
    }
}

/// R = Rz(yaw) · Ry(pitch) · Rx(roll).
pub fn rotation_from_rpy([roll, pitch, yaw]: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = portable::sin_cos(roll);
    let (sp, cp) = portable::sin_cos(pitch);
    let (sy, cy) = portable::sin_cos(yaw);
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Roll, pitch, yaw of a rotation (the inverse of [`rotation_from_rpy`], pitch in [−π/2, π/2];
/// at pitch ±π/2, where only yaw ∓ roll is defined, roll is 0).
pub fn rpy_from_rotation(r: &Matrix3<f64>) -> [f64; 3] {
    let cos_pitch = (r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]).sqrt();
    let pitch = portable::atan2(-r[(2, 0)], cos_pitch);
    // Below 1e-8 roll and yaw apart drown in rounding (1e-16 / cos pitch), and taking roll 0
    // misplaces R by at most about cos pitch.
    if cos_pitch < 1e-8 {
        // With roll 0: R01 = −sin yaw, R11 = cos yaw.
        return [0.0, pitch, portable::atan2(-r[(0, 1)], r[(1, 1)])];
    }
    [portable::atan2(r[(2, 1)], r[(2, 2)]), pitch, portable::atan2(r[(1, 0)], r[(0, 0)])]
}

/// The inertia of a rigid body in a frame: mass, first moment h = m·c (c: centre of mass) and
/// the rotational inertia about the frame's origin, I_O = I_c + m(|c|² 1 − c cᵀ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidInertia {
    pub mass: f64,
    pub first_moment: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl RigidInertia {
    /// From the mass, the centre of mass and the inertia tensor about it.
    pub fn from_com(mass: f64, com: Vector3<f64>, com_inertia: Matrix3<f64>) -> Self {
        let shift = (Matrix3::identity() * com.norm_squared() - com * com.transpose()) * mass;
        RigidInertia { mass, first_moment: com * mass, rotational: com_inertia + shift }
    }
}

/// One moving joint and the link it moves.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialJoint {
    /// Placement in the previous joint's frame (the base's for the first) at zero angle.
    pub origin: Placement,
    /// Unit axis in the joint's own frame.
    pub axis: Vector3<f64>,
    pub body: RigidInertia,
    pub drive: JointDrive,
}

/// A spatial serial arm of N revolute joints (the constant model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialArm<const N: usize> {
    #[serde(with = "joint_array")]
    pub joints: [SpatialJoint; N],
    /// The tip frame in the last joint's frame.
    pub tip: Placement,
    /// Gravity acceleration in the base frame.
    pub gravity: Vector3<f64>,
    /// Stick band of the Coulomb friction (as the planar arm's `coulomb_velocity`).
    pub coulomb_velocity: f64,
}

impl<const N: usize> SpatialArm<N> {
    /// The model of a description, validated: an error names the parameter as the plant's
    /// table does (`link[2].mass`, `joint[3].axis`, …).
    pub fn from_description(robot: &RobotDescription) -> Result<Self, String> {
        if robot.joints.len() != N {
            return Err(format!("the robot {} has {} moving joints, this library is built for {N}", robot.name, robot.joints.len()));
        }
        let (joints, tip) = checked_model(robot)?;
        Ok(SpatialArm {
            joints: joints.try_into().map_err(|_| "one joint per joint".to_string())?,
            tip,
            gravity: Vector3::from(robot.gravity),
            coulomb_velocity: robot.coulomb_velocity,
        })
    }
}

impl RobotDescription {
    /// Checks what [`SpatialArm::from_description`] checks, for any number of joints.
    pub fn validate(&self) -> Result<(), String> {
        checked_model(self).map(|_| ())
    }
}

/// The joints and the tip frame of a description, every number checked.
fn checked_model(robot: &RobotDescription) -> Result<(Vec<SpatialJoint>, Placement), String> {
    let check = |ok: bool, name: String, rule: &str| if ok { Ok(()) } else { Err(format!("{name} is invalid: it must be {rule}")) };
    let finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
    let mut joints = Vec::with_capacity(robot.joints.len());
    for (i, j) in robot.joints.iter().enumerate() {
        let k = i + 1;
        check(finite(&j.origin_xyz) && finite(&j.origin_rpy), format!("joint[{k}].origin ({:?}, {:?})", j.origin_xyz, j.origin_rpy), "finite")?;
        let axis = Vector3::from(j.axis);
        check(finite(&j.axis) && axis.norm() > 0.0, format!("joint[{k}].axis = {:?}", j.axis), "finite and not zero")?;
        let m = &j.inertia;
        check(m.mass.is_finite() && m.mass > 0.0, format!("link[{k}].mass = {}", m.mass), "finite and > 0")?;
        check(finite(&m.com), format!("link[{k}].com = {:?}", m.com), "finite")?;
        let [xx, xy, xz, yy, yz, zz] = m.inertia;
        let tensor = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        check(finite(&m.inertia) && is_physical_inertia(&tensor), format!("link[{k}].inertia = {:?}", m.inertia), "positive semi-definite with principal moments obeying the triangle inequality")?;
        check_drive(&j.drive, k)?;
        joints.push(SpatialJoint {
            origin: Placement::from_xyz_rpy(j.origin_xyz, j.origin_rpy),
            axis: axis / axis.norm(),
            body: RigidInertia::from_com(m.mass, Vector3::from(m.com), tensor),
            drive: j.drive,
        });
    }
    check(finite(&robot.tip_xyz) && finite(&robot.tip_rpy), format!("tip.origin ({:?}, {:?})", robot.tip_xyz, robot.tip_rpy), "finite")?;
    check(finite(&robot.gravity), format!("gravity = {:?}", robot.gravity), "finite")?;
    check(robot.coulomb_velocity.is_finite() && robot.coulomb_velocity > 0.0, format!("friction.coulomb_velocity = {}", robot.coulomb_velocity), "finite and > 0")?;
    Ok((joints, Placement::from_xyz_rpy(robot.tip_xyz, robot.tip_rpy)))
}

/// The drive's numbers, as the planar arm checks them (`ArmParams::validate`).
pub(crate) fn check_drive(d: &JointDrive, k: usize) -> Result<(), String> {
    let rule = |ok: bool, name: &str, value: f64, rule: &str| if ok && value.is_finite() { Ok(()) } else { Err(format!("{name} = {value} is invalid: it must be {rule}")) };
    rule(d.viscous >= 0.0, &format!("joint[{k}].viscous"), d.viscous, "finite and >= 0")?;
    rule(d.coulomb >= 0.0, &format!("joint[{k}].coulomb"), d.coulomb, "finite and >= 0")?;
    rule(d.damping >= 0.0, &format!("joint[{k}].damping"), d.damping, "finite and >= 0")?;
    if d.elastic {
        rule(d.stiffness > 0.0, &format!("joint[{k}].stiffness"), d.stiffness, "finite and > 0 for an elastic joint")?;
        rule(d.motor_inertia > 0.0, &format!("motor[{k}].inertia"), d.motor_inertia, "finite and > 0 for an elastic joint")
    } else {
        rule(d.stiffness >= 0.0, &format!("joint[{k}].stiffness"), d.stiffness, "finite and >= 0")?;
        rule(d.motor_inertia >= 0.0, &format!("motor[{k}].inertia"), d.motor_inertia, "finite and >= 0")
    }
}

/// A tensor a rigid body can have: symmetric positive semi-definite with principal moments
/// obeying the triangle inequality (a point mass, all zero, is allowed). Sylvester's criterion
/// on the principal minors, with a tolerance relative to the trace.
pub fn is_physical_inertia(t: &Matrix3<f64>) -> bool {
    let scale = t.trace().abs().max(f64::MIN_POSITIVE);
    let tolerance = -1e-12 * scale;
    let minors_ok = [t[(0, 0)], t[(1, 1)], t[(2, 2)]].iter().all(|&d| d >= tolerance)
        && [(0, 1), (0, 2), (1, 2)].iter().all(|&(a, b)| t[(a, a)] * t[(b, b)] - t[(a, b)] * t[(b, a)] >= tolerance * scale)
        && t.determinant() >= tolerance * scale * scale;
    if !minors_ok || (t - t.transpose()).abs().max() > 1e-12 * scale {
        return false;
    }
    // Principal moments (eigenvalues): each at most the sum of the other two.
    let moments = t.symmetric_eigenvalues();
    let sum = moments.sum();
    moments.iter().all(|&m| m <= sum - m + 1e-12 * scale)
}

/// Rotation by `angle` about the unit `axis` (Rodrigues), from its sine and cosine.
#[inline]
pub fn axis_rotation<T: crate::math::Scalar>(axis: &Vector3<f64>, sin: T, cos: T) -> Matrix3<T> {
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let v = T::one() - cos;
    let (xs, ys, zs) = (sin * x, sin * y, sin * z);
    Matrix3::new(
        cos + v * (x * x),
        v * (x * y) - zs,
        v * (x * z) + ys,
        v * (x * y) + zs,
        cos + v * (y * y),
        v * (y * z) - xs,
        v * (x * z) - ys,
        v * (y * z) + xs,
        cos + v * (z * z),
    )
}

/// serde for `[SpatialJoint; N]` (serde derives arrays of a fixed length only), as a sequence.
mod joint_array {
    use super::SpatialJoint;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, const N: usize>(joints: &[SpatialJoint; N], serializer: S) -> Result<S::Ok, S::Error> {
        joints.as_slice().serialize(serializer)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(deserializer: D) -> Result<[SpatialJoint; N], D::Error> {
        let joints = Vec::<SpatialJoint>::deserialize(deserializer)?;
        let count = joints.len();
        joints.try_into().map_err(|_| serde::de::Error::invalid_length(count, &"one entry per joint"))
    }
}
