//! D(q), C(q, q̇) and G(q) of the planar chain by recursions over composite bodies, generic
//! over the scalar, for the controllers' jets: the same quantities as the dense
//! [`Pose::dynamics_terms`] (the oracle of the tests) with no link Jacobian formed.
//!
//! With p_k the position of joint k, d_k = l_k e_k the segment from joint k to joint k+1,
//! r_k = s_k e_k the centre of mass of link k from its joint, and for the links k… beyond joint
//! k their mass M_k, first moment h_k = Σ_{i≥k} m_i (c_i − p_k) and inertia about the joint
//! Φ_k = Σ_{i≥k} (m_i |c_i − p_k|² + I_i):
//! - composite bodies (inward): `h_k = m_k r_k + h_{k+1} + M_{k+1} d_k`,
//!   `Φ_k = I_k + m_k s_k² + Φ_{k+1} + 2 d_k·h_{k+1} + M_{k+1} l_k²`;
//!   `D_kk = Φ_k` (+ the rotor of a rigid joint), `D_jk = Φ_k + (p_k − p_j)·h_k` for j < k
//!   (link i ≥ k moves with both joints: D_jk = Σ m_i (c_i − p_j)·(c_i − p_k) + I_i);
//! - gravity: `G_k = −h_k × g` (the moment of the weights beyond joint k about it);
//! - velocity products (Newton–Euler at q̈ = 0): outward, the centripetal acceleration of each
//!   centre of mass `a_k = a_{p,k} − ω_k² r_k` with `a_{p,k+1} = a_{p,k} − ω_k² d_k`; inward,
//!   the force `F_k = m_k a_k + F_{k+1}` and its moment `C_k = r_k × m_k a_k + C_{k+1} + d_k × F_{k+1}`.
//!
//! O(N²) for D (its N² entries) and O(N) for C and G, against O(N³) for the dense sums; the
//! values agree to rounding (the tests ask 1e-12 of the largest entry, on f64 and on jets).
use super::kinematics::scaled;
use super::{ArmParams, ArmState, DynamicsTerms, Pose};
use crate::math::Scalar;
use nalgebra::{SMatrix, SVector, Vector2};

/// The planar cross product a × b = a_x b_y − a_y b_x.
#[inline]
fn cross<T: Scalar>(a: &Vector2<T>, b: &Vector2<T>) -> T {
    a.x * b.y - a.y * b.x
}

impl<T: Scalar, const N: usize> Pose<T, N> {
    /// D (with the rigid joints' rotors), C and G by the recursions of the module doc.
    pub fn recursive_terms(&self, arm: &ArmParams<N>, dq: &SVector<T, N>) -> DynamicsTerms<T, N> {
        self.composite(arm, Some(dq))
    }

    /// The link and motor accelerations of [`super::accelerations`] with D, C, G from these
    /// recursions (the controllers' models); this pose must be that of `state.q`.
    pub fn recursive_accelerations(
        &self,
        arm: &ArmParams<N>,
        state: &ArmState<T, N>,
        tau: &SVector<T, N>,
        tip_force: Option<&Vector2<T>>,
    ) -> Option<(SVector<T, N>, SVector<T, N>)> {
        self.accelerations_from(&self.recursive_terms(arm, &state.dq), arm, state, tau, tip_force)
    }

    /// D alone (with the rigid joints' rotors), by composite bodies.
    pub fn recursive_mass_matrix(&self, arm: &ArmParams<N>) -> SMatrix<T, N, N> {
        self.composite(arm, None).mass
    }

    /// D and G, and C if the rates `dq` are given (else 0).
    fn composite(&self, arm: &ArmParams<N>, dq: Option<&SVector<T, N>>) -> DynamicsTerms<T, N> {
        let e = &self.directions;
        let segment: [Vector2<T>; N] = std::array::from_fn(|k| scaled(&e[k], arm.length[k]));
        // Outward: m_k a_k, the centripetal force of each centre of mass.
        let mut force = [Vector2::<T>::zeros(); N];
        if let Some(dq) = dq {
            let (mut omega, mut joint_acceleration) = (T::zero(), Vector2::<T>::zeros());
            for k in 0..N {
                omega += dq[k];
                let omega2 = omega * omega;
                force[k] = scaled(&(joint_acceleration - scaled(&e[k], arm.com[k]) * omega2), arm.mass[k]);
                joint_acceleration -= segment[k] * omega2;
            }
        }
        // Inward: composite bodies and the Newton–Euler moments.
        let mut mass = SMatrix::<T, N, N>::zeros();
        let (mut bias, mut gravity) = (SVector::<T, N>::zeros(), SVector::<T, N>::zeros());
        let (mut outer_mass, mut outer_moment, mut outer_inertia) = (0.0, Vector2::<T>::zeros(), T::zero());
        let (mut outer_force, mut outer_torque) = (Vector2::<T>::zeros(), T::zero());
        let with_gravity = arm.gravity != Vector2::zeros();
        for k in (0..N).rev() {
            let (m, s, l) = (arm.mass[k], arm.com[k], arm.length[k]);
            let centre = scaled(&e[k], s);
            if dq.is_some() {
                outer_torque = cross(&centre, &force[k]) + outer_torque + cross(&segment[k], &outer_force);
                outer_force = force[k] + outer_force;
            }
            outer_inertia = outer_inertia + segment[k].dot(&outer_moment) * 2.0 + (arm.inertia[k] + m * s * s + outer_mass * l * l);
            outer_moment = scaled(&centre, m) + outer_moment + scaled(&segment[k], outer_mass);
            outer_mass += m;
            bias[k] = outer_torque;
            if with_gravity {
                gravity[k] = -(outer_moment.x * arm.gravity.y - outer_moment.y * arm.gravity.x);
            }
            mass[(k, k)] = if arm.elastic[k] { outer_inertia } else { outer_inertia + arm.motor_inertia[k] };
            // Row k, columns j < k are filled below from Φ_k = D_kk without the rotor.
            let phi = outer_inertia;
            let mut offset = Vector2::<T>::zeros();
            for j in (0..k).rev() {
                offset += segment[j];
                let entry = phi + offset.dot(&outer_moment);
                mass[(j, k)] = entry;
                mass[(k, j)] = entry;
            }
        }
        DynamicsTerms { mass, bias, gravity }
    }
}
