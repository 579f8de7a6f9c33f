//! The joint-space inertia matrix M(q) of the spatial arm by the composite-rigid-body algorithm
//! (Featherstone table 6.2), generic over the scalar: the rigid bodies alone, as
//! [`super::rnea`] (no rotors).
use super::kinematics::{hat, joint_rotation, lift3, lift_vector, mul_constant_vector, mul_matrix, mul_vector};
use super::model::SpatialArm;
use crate::math::Scalar;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// M(q).
pub fn mass_matrix<T: Scalar, const N: usize>(arm: &SpatialArm<N>, q: &SVector<T, N>) -> SMatrix<T, N, N> {
    let rotation: [Matrix3<T>; N] = std::array::from_fn(|i| joint_rotation(&arm.joints[i], q[i]));
    // Composite inertias (mass, first moment, rotational inertia about the frame's origin).
    let mut mass = [0.0f64; N];
    let mut moment = [Vector3::<T>::zeros(); N];
    let mut rotational = [Matrix3::<T>::zeros(); N];
    for i in 0..N {
        let body = &arm.joints[i].body;
        mass[i] = body.mass;
        moment[i] = lift_vector::<T>(&body.first_moment);
        rotational[i] = lift3::<T>(&body.rotational);
    }
    let mut matrix = SMatrix::<T, N, N>::zeros();
    for i in (0..N).rev() {
        let axis = lift_vector::<T>(&arm.joints[i].axis);
        // F = I_c s = (I_O a, a × h).
        let (mut n, mut f) = (mul_constant_vector(&rotational[i], &arm.joints[i].axis), axis.cross(&moment[i]));
        matrix[(i, i)] = axis.dot(&n);
        let mut j = i;
        while j > 0 {
            let (r, p) = (&rotation[j], lift_vector::<T>(&arm.joints[j].origin.translation));
            f = mul_vector(r, &f);
            n = mul_vector(r, &n) + p.cross(&f);
            j -= 1;
            let entry = lift_vector::<T>(&arm.joints[j].axis).dot(&n);
            matrix[(i, j)] = entry;
            matrix[(j, i)] = entry;
        }
        if i > 0 {
            // Move the composite body to the parent's frame: rotate, then shift the origin by p:
            // h' = h + m p, I' = I − (ĥ p̂ + p̂ ĥ) − m p̂ p̂.
            let (r, p) = (&rotation[i], lift_vector::<T>(&arm.joints[i].origin.translation));
            let h = mul_vector(r, &moment[i]);
            let inertia = mul_matrix(&mul_matrix(r, &rotational[i]), &r.transpose());
            let (h_hat, p_hat) = (hat(&h), hat(&p));
            let m = T::from(mass[i]);
            mass[i - 1] += mass[i];
            moment[i - 1] += h + p * m;
            rotational[i - 1] += inertia - (mul_matrix(&h_hat, &p_hat) + mul_matrix(&p_hat, &h_hat)) - mul_matrix(&p_hat, &p_hat) * m;
        }
    }
    matrix
}
