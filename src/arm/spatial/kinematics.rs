//! Forward kinematics of the spatial arm, generic over the scalar: the joint frames in the
//! base, the tip placement and the tip's Jacobian, and (for f64) the tip's motion and the
//! mechanical energy.
use super::model::{SpatialArm, SpatialJoint, axis_rotation};
use crate::arm::ArmState;
use crate::math::{Scalar, c, portable};
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3};

/// A constant matrix or vector in the scalar `T`.
#[inline]
pub(crate) fn lift3<T: Scalar>(m: &Matrix3<f64>) -> Matrix3<T> {
    m.map(c::<T>)
}

#[inline]
pub(crate) fn lift_vector<T: Scalar>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(c::<T>)
}

/// `a v`, `a b` and their forms with a constant factor, written out in nalgebra's order (column
/// by column, `(a₀v₀ + a₁v₁) + a₂v₂`), so that f64 results are the same to the bit: nalgebra's
/// generic product forms `α·a·v + β·y` entry by entry, three products of jets where one does,
/// and a lifted constant multiplies jets by jets where a number would do (on third-order jets
/// this was two thirds of the chapter-4 law's time on a 7-joint arm).
#[inline]
pub(crate) fn mul_vector<T: Scalar>(a: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::from_fn(|i, _| a[(i, 0)] * v[0] + a[(i, 1)] * v[1] + a[(i, 2)] * v[2])
}

#[inline]
pub(crate) fn mul_constant_vector<T: Scalar>(a: &Matrix3<T>, v: &Vector3<f64>) -> Vector3<T> {
    Vector3::from_fn(|i, _| a[(i, 0)] * v[0] + a[(i, 1)] * v[1] + a[(i, 2)] * v[2])
}

#[inline]
pub(crate) fn mul_matrix<T: Scalar>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)])
}

#[inline]
pub(crate) fn mul_constant_matrix<T: Scalar>(a: &Matrix3<T>, b: &Matrix3<f64>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)])
}

/// `a b` for a constant `a`.
#[inline]
pub(crate) fn constant_mul_matrix<T: Scalar>(a: &Matrix3<f64>, b: &Matrix3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| b[(0, j)] * a[(i, 0)] + b[(1, j)] * a[(i, 1)] + b[(2, j)] * a[(i, 2)])
}

/// The cross-product matrix p̂ (p̂ x = p × x).
#[inline]
pub fn hat<T: Scalar>(p: &Vector3<T>) -> Matrix3<T> {
    Matrix3::new(T::zero(), -p.z, p.y, p.z, T::zero(), -p.x, -p.y, p.x, T::zero())
}

/// The joint's rotation from its frame to the previous one at angle `q`: R_origin · Rot(axis, q).
#[inline]
pub fn joint_rotation<T: Scalar>(joint: &SpatialJoint, q: T) -> Matrix3<T> {
    let (sin, cos) = portable::sin_cos(q);
    constant_mul_matrix(&joint.origin.rotation, &axis_rotation(&joint.axis, sin, cos))
}

/// Every joint frame in the base: rotation (the frame's axes in base coordinates) and origin.
#[derive(Clone, Copy, Debug)]
pub struct Frames<T: Scalar, const N: usize> {
    pub rotation: [Matrix3<T>; N],
    pub origin: [Vector3<T>; N],
}

impl<T: Scalar, const N: usize> Frames<T, N> {
    pub fn new(arm: &SpatialArm<N>, q: &SVector<T, N>) -> Self {
        let mut rotation = [Matrix3::<T>::identity(); N];
        let mut origin = [Vector3::<T>::zeros(); N];
        let (mut r, mut p) = (Matrix3::<T>::identity(), Vector3::<T>::zeros());
        for i in 0..N {
            let joint = &arm.joints[i];
            p += mul_constant_vector(&r, &joint.origin.translation);
            r = mul_matrix(&r, &joint_rotation(joint, q[i]));
            rotation[i] = r;
            origin[i] = p;
        }
        Frames { rotation, origin }
    }

    /// The tip frame in the base: (position, rotation).
    pub fn tip(&self, arm: &SpatialArm<N>) -> (Vector3<T>, Matrix3<T>) {
        let (r, p) = (&self.rotation[N - 1], &self.origin[N - 1]);
        (p + mul_constant_vector(r, &arm.tip.translation), mul_constant_matrix(r, &arm.tip.rotation))
    }

    /// Joint i's axis in base coordinates.
    #[inline]
    pub fn axis(&self, arm: &SpatialArm<N>, i: usize) -> Vector3<T> {
        mul_constant_vector(&self.rotation[i], &arm.joints[i].axis)
    }

    /// The tip's Jacobian in base coordinates at the tip point (Pinocchio's
    /// LOCAL_WORLD_ALIGNED): rows 0–2 the tip point's velocity, rows 3–5 the angular velocity.
    pub fn tip_jacobian(&self, arm: &SpatialArm<N>) -> SMatrix<T, 6, N> {
        let (tip, _) = self.tip(arm);
        let mut jacobian = SMatrix::<T, 6, N>::zeros();
        for i in 0..N {
            let axis = self.axis(arm, i);
            let linear = axis.cross(&(tip - self.origin[i]));
            for k in 0..3 {
                jacobian[(k, i)] = linear[k];
                jacobian[(k + 3, i)] = axis[k];
            }
        }
        jacobian
    }
}

/// The tip's motion: position, orientation (unit quaternion, w ≥ 0), velocity and angular
/// velocity, all in base coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipMotion {
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
}

/// Position and velocity of the tip point alone (the contact force needs them at every stage).
pub fn tip_point_motion<const N: usize>(arm: &SpatialArm<N>, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> (Vector3<f64>, Vector3<f64>) {
    let (position, velocity, _, _) = outward_motion(arm, q, dq);
    (position, velocity)
}

/// See [`TipMotion`].
pub fn tip_motion<const N: usize>(arm: &SpatialArm<N>, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> TipMotion {
    let (position, velocity, rotation, angular_velocity) = outward_motion(arm, q, dq);
    // Shepperd's branches, square roots only (portable, no iteration).
    let mut orientation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rotation));
    if orientation.w < 0.0 {
        orientation = UnitQuaternion::new_unchecked(-orientation.into_inner());
    }
    TipMotion { position, orientation, velocity, angular_velocity }
}

/// One outward pass of each frame's angular velocity and origin velocity: the tip point's
/// position and velocity, the tip frame's rotation and its angular velocity.
fn outward_motion<const N: usize>(arm: &SpatialArm<N>, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> (Vector3<f64>, Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let (mut r, mut p) = (Matrix3::<f64>::identity(), Vector3::<f64>::zeros());
    let (mut omega, mut velocity) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
    for i in 0..N {
        let joint = &arm.joints[i];
        let offset = r * joint.origin.translation;
        velocity += omega.cross(&offset);
        p += offset;
        r *= joint_rotation(joint, q[i]);
        omega += r * (joint.axis * dq[i]);
    }
    let offset = r * arm.tip.translation;
    (p + offset, velocity + omega.cross(&offset), r * arm.tip.rotation, omega)
}

/// Mechanical energy: kinetic (links and rotors), gravity potential and springs.
pub fn energy<const N: usize>(arm: &SpatialArm<N>, state: &ArmState<f64, N>) -> f64 {
    let (mut omega, mut velocity) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros()); // body frame
    let (mut r, mut p) = (Matrix3::<f64>::identity(), Vector3::<f64>::zeros());
    let mut energy = 0.0;
    for i in 0..N {
        let joint = &arm.joints[i];
        let rotation = joint_rotation(joint, state.q[i]);
        velocity = rotation.tr_mul(&(velocity + omega.cross(&joint.origin.translation)));
        omega = rotation.tr_mul(&omega) + joint.axis * state.dq[i];
        p += r * joint.origin.translation;
        r *= rotation;
        let body = &joint.body;
        // ½ vᵀ I v with I = [[I_O, ĥ], [ĥᵀ, m]]: ½ ωᵀ I_O ω + ω·(h × v) + ½ m |v|².
        energy += 0.5 * omega.dot(&(body.rotational * omega)) + omega.dot(&body.first_moment.cross(&velocity)) + 0.5 * body.mass * velocity.norm_squared();
        energy -= arm.gravity.dot(&(p * body.mass + r * body.first_moment));
        let drive = &joint.drive;
        if drive.elastic {
            energy += 0.5 * (drive.motor_inertia * state.dqm[i] * state.dqm[i] + drive.stiffness * (state.qm[i] - state.q[i]).powi(2));
        } else {
            energy += 0.5 * drive.motor_inertia * state.dq[i] * state.dq[i];
        }
    }
    energy
}
