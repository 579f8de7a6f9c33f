//! Dynamics of the arm with any mix of rigid and elastic joints (Spong's model, thesis 3.5.2):
//!
//! link side   `D(q) q̈ + C(q, q̇) + G(q) = τ_link + Jᵀ F_tip`
//! motor side  `D_m q̈_m + K (q_m − q) + d (q̇_m − q̇) + F_f(q̇_m) = τ`   (elastic joints)
//!
//! where `τ_link,i = K_i (q_m,i − q_i) + d_i (q̇_m,i − q̇_i)` for an elastic joint and
//! `τ_i − F_f,i(q̇_i)` for a rigid one, whose rotor inertia is added to `D_ii` (thesis 6.3.1).
//! `D`, `C` and `G` come from the Newton–Euler form Σ m Jᵀ a: `C = Σ m_i J_ciᵀ J̇_ci q̇`.
use super::{ArmParams, ArmState, kinematics::*};
use crate::math::{Scalar, c, tanh};
use nalgebra::{SMatrix, SVector, Vector2};

/// Link inertia matrix D(q) of the links alone (no rotors).
pub fn link_mass_matrix<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> SMatrix<T, N, N> {
    let mut d = SMatrix::<T, N, N>::zeros();
    // The link directions once for all links: their sines and cosines dominate the cost.
    let e = directions(q);
    for i in 0..N {
        let jc = point_jacobian_along(arm, &e, i, arm.com[i]);
        d += jc.transpose() * jc * c::<T>(arm.mass[i]);
        // Link i turns at θ̇_i = q̇_1 + … + q̇_i.
        let inertia = c::<T>(arm.inertia[i]);
        for r in 0..=i {
            for k in 0..=i {
                d[(r, k)] += inertia;
            }
        }
    }
    d
}

/// The inertia the link coordinates see: D(q) plus the rotor inertia of each rigid joint.
pub fn mass_matrix<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> SMatrix<T, N, N> {
    let mut d = link_mass_matrix(arm, q);
    for i in 0..N {
        if !arm.elastic[i] {
            d[(i, i)] += c::<T>(arm.motor_inertia[i]);
        }
    }
    d
}

/// Coriolis and centrifugal forces C(q, q̇).
pub fn bias_forces<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>, dq: &SVector<T, N>) -> SVector<T, N> {
    let mut bias = SVector::<T, N>::zeros();
    let (e, omega) = (directions(q), absolute_angles(dq));
    for i in 0..N {
        let jc = point_jacobian_along(arm, &e, i, arm.com[i]);
        let a = point_bias_acceleration_along(arm, &e, &omega, i, arm.com[i]);
        bias += jc.transpose() * a * c::<T>(arm.mass[i]);
    }
    bias
}

/// Gravity forces G(q) = ∂V/∂q with V = −Σ m_i g·p_ci.
pub fn gravity_forces<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> SVector<T, N> {
    let mut forces = SVector::<T, N>::zeros();
    if arm.gravity == Vector2::zeros() {
        return forces;
    }
    let g = Vector2::new(c::<T>(arm.gravity.x), c::<T>(arm.gravity.y));
    let e = directions(q);
    for i in 0..N {
        let jc = point_jacobian_along(arm, &e, i, arm.com[i]);
        forces -= jc.transpose() * g * c::<T>(arm.mass[i]);
    }
    forces
}

/// Viscous + smoothed Coulomb friction torque opposing `rate`, joint by joint.
pub fn friction<T: Scalar, const N: usize>(arm: &ArmParams<N>, rate: &SVector<T, N>) -> SVector<T, N> {
    SVector::from_fn(|i, _| {
        let coulomb = if arm.coulomb[i] == 0.0 { T::zero() } else { tanh(rate[i] / c::<T>(arm.coulomb_velocity)) * c::<T>(arm.coulomb[i]) };
        rate[i] * c::<T>(arm.viscous[i]) + coulomb
    })
}

/// Torque of each elastic joint's spring-damper on its link, K(q_m − q) + d(q̇_m − q̇); 0 if rigid.
pub fn spring_torques<T: Scalar, const N: usize>(arm: &ArmParams<N>, state: &ArmState<T, N>) -> SVector<T, N> {
    SVector::from_fn(|i, _| {
        if arm.elastic[i] {
            (state.qm[i] - state.q[i]) * c::<T>(arm.stiffness[i]) + (state.dqm[i] - state.dq[i]) * c::<T>(arm.spring_damping[i])
        } else {
            T::zero()
        }
    })
}

/// Link acceleration q̈ = D⁻¹(τ_link − C − G + Jᵀ F_tip) for a given link-side torque.
pub fn link_acceleration<T: Scalar, const N: usize>(
    arm: &ArmParams<N>,
    q: &SVector<T, N>,
    dq: &SVector<T, N>,
    link_torque: &SVector<T, N>,
    tip_force: &Vector2<T>,
) -> Option<SVector<T, N>> {
    let d = mass_matrix(arm, q);
    let rhs = link_torque - bias_forces(arm, q, dq) - gravity_forces(arm, q) + jacobian(arm, q).transpose() * tip_force;
    d.cholesky().map(|ch| ch.solve(&rhs))
}

/// Link and motor accelerations under motor torques `tau` and a force `tip_force` on the tip.
/// For a rigid joint the motor acceleration equals the link's. `None` if D is not positive definite.
pub fn accelerations<T: Scalar, const N: usize>(
    arm: &ArmParams<N>,
    state: &ArmState<T, N>,
    tau: &SVector<T, N>,
    tip_force: &Vector2<T>,
) -> Option<(SVector<T, N>, SVector<T, N>)> {
    let spring = spring_torques(arm, state);
    let joint_friction = friction(arm, &state.dq);
    let motor_friction = friction(arm, &state.dqm);
    let link_torque = SVector::from_fn(|i, _| if arm.elastic[i] { spring[i] } else { tau[i] - joint_friction[i] });
    let ddq = link_acceleration(arm, &state.q, &state.dq, &link_torque, tip_force)?;
    let ddqm = SVector::from_fn(|i, _| {
        if arm.elastic[i] {
            (tau[i] - spring[i] - motor_friction[i]) / c::<T>(arm.motor_inertia[i])
        } else {
            ddq[i]
        }
    });
    Some((ddq, ddqm))
}

/// Kinetic energy of links and rotors.
pub fn kinetic_energy<const N: usize>(arm: &ArmParams<N>, state: &ArmState<f64, N>) -> f64 {
    let link = 0.5 * state.dq.dot(&(mass_matrix(arm, &state.q) * state.dq));
    let rotors: f64 = (0..N).filter(|&i| arm.elastic[i]).map(|i| 0.5 * arm.motor_inertia[i] * state.dqm[i].powi(2)).sum();
    link + rotors
}

/// Potential energy: gravity plus the springs of the elastic joints.
pub fn potential_energy<const N: usize>(arm: &ArmParams<N>, state: &ArmState<f64, N>) -> f64 {
    let mut energy = 0.0;
    for i in 0..N {
        energy -= arm.mass[i] * arm.gravity.dot(&point(arm, &state.q, i, arm.com[i]));
        if arm.elastic[i] {
            energy += 0.5 * arm.stiffness[i] * (state.qm[i] - state.q[i]).powi(2);
        }
    }
    energy
}

/// Total mechanical energy.
pub fn energy<const N: usize>(arm: &ArmParams<N>, state: &ArmState<f64, N>) -> f64 {
    kinetic_energy(arm, state) + potential_energy(arm, state)
}
