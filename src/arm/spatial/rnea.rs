//! Inverse dynamics of the spatial arm by the recursive Newton–Euler algorithm (Featherstone
//! table 5.1), generic over the scalar for the controllers' jets: the link-side joint torques
//! τ = M(q) q̈ + C(q, q̇) + G(q) of the rigid bodies (no rotors, no friction, no springs; the
//! drives add those). Gravity enters as an upward acceleration of the base.
use super::kinematics::{joint_rotation, lift3, lift_vector};
use super::model::SpatialArm;
use crate::math::Scalar;
use nalgebra::{SVector, Vector3};

/// τ = M q̈ + C + G.
pub fn inverse_dynamics<T: Scalar, const N: usize>(arm: &SpatialArm<N>, q: &SVector<T, N>, dq: &SVector<T, N>, ddq: &SVector<T, N>) -> SVector<T, N> {
    inverse_dynamics_with(arm, q, dq, ddq, true)
}

/// C(q, q̇) + G(q): the torques that hold the arm at zero acceleration.
pub fn bias_torques<T: Scalar, const N: usize>(arm: &SpatialArm<N>, q: &SVector<T, N>, dq: &SVector<T, N>) -> SVector<T, N> {
    inverse_dynamics_with(arm, q, dq, &SVector::zeros(), true)
}

/// C(q, q̇) alone: the velocity-product torques, without gravity.
pub fn velocity_torques<T: Scalar, const N: usize>(arm: &SpatialArm<N>, q: &SVector<T, N>, dq: &SVector<T, N>) -> SVector<T, N> {
    inverse_dynamics_with(arm, q, dq, &SVector::zeros(), false)
}

/// G(q).
pub fn gravity_torques<T: Scalar, const N: usize>(arm: &SpatialArm<N>, q: &SVector<T, N>) -> SVector<T, N> {
    inverse_dynamics_with(arm, q, &SVector::zeros(), &SVector::zeros(), true)
}

fn inverse_dynamics_with<T: Scalar, const N: usize>(arm: &SpatialArm<N>, q: &SVector<T, N>, dq: &SVector<T, N>, ddq: &SVector<T, N>, gravity: bool) -> SVector<T, N> {
    let mut rotation = [nalgebra::Matrix3::<T>::identity(); N];
    let mut force = [(Vector3::<T>::zeros(), Vector3::<T>::zeros()); N];
    let (mut omega, mut velocity) = (Vector3::<T>::zeros(), Vector3::<T>::zeros());
    let mut alpha = Vector3::<T>::zeros();
    let mut acceleration = if gravity { -lift_vector::<T>(&arm.gravity) } else { Vector3::zeros() };
    for i in 0..N {
        let joint = &arm.joints[i];
        let r = joint_rotation(joint, q[i]);
        let p = lift_vector::<T>(&joint.origin.translation);
        let axis = lift_vector::<T>(&joint.axis);
        let (rate, joint_acceleration) = (axis * dq[i], axis * ddq[i]);
        let parent_omega = r.tr_mul(&omega);
        velocity = r.tr_mul(&(velocity + omega.cross(&p)));
        let parent_alpha = r.tr_mul(&alpha);
        acceleration = r.tr_mul(&(acceleration + alpha.cross(&p)));
        omega = parent_omega + rate;
        // a = X a_parent + s q̈ + v × s q̇.
        alpha = parent_alpha + joint_acceleration + omega.cross(&rate);
        acceleration += velocity.cross(&rate);
        let body = &joint.body;
        let (inertia, h, m) = (lift3::<T>(&body.rotational), lift_vector::<T>(&body.first_moment), T::from(body.mass));
        // f = I a + v ×* I v.
        let momentum = (inertia * omega + h.cross(&velocity), velocity * m - h.cross(&omega));
        let n = inertia * alpha + h.cross(&acceleration) + omega.cross(&momentum.0) + velocity.cross(&momentum.1);
        let f = acceleration * m - h.cross(&alpha) + omega.cross(&momentum.1);
        force[i] = (n, f);
        rotation[i] = r;
    }
    let mut tau = SVector::<T, N>::zeros();
    for i in (0..N).rev() {
        let (n, f) = force[i];
        tau[i] = lift_vector::<T>(&arm.joints[i].axis).dot(&n);
        if i > 0 {
            let r = &rotation[i];
            let f_parent = r * f;
            force[i - 1].0 += r * n + lift_vector::<T>(&arm.joints[i].origin.translation).cross(&f_parent);
            force[i - 1].1 += f_parent;
        }
    }
    tau
}
