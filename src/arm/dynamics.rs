//! Dynamics of the arm with any mix of rigid and elastic joints (Spong's model, thesis 3.5.2):
//!
//! link side   `D(q) q̈ + C(q, q̇) + G(q) = τ_link + Jᵀ F_tip`
//! motor side  `D_m q̈_m + K (q_m − q) + d (q̇_m − q̇) + F_f(q̇_m) = τ`   (elastic joints)
//!
//! where `τ_link,i = K_i (q_m,i − q_i) + d_i (q̇_m,i − q̇_i)` for an elastic joint and
//! `τ_i − F_f,i(q̇_i)` for a rigid one, whose rotor inertia is added to `D_ii` (thesis 6.3.1).
//! `D`, `C` and `G` come from the Newton–Euler form Σ m Jᵀ a: `C = Σ m_i J_ciᵀ J̇_ci q̇`.
use super::drive::JointDrive;
use super::{ArmParams, ArmState, kinematics::*};
use crate::math::linalg::cholesky_solve;
use crate::math::{Scalar, c};
use nalgebra::{SMatrix, SVector, Vector2};

/// The inertia the link coordinates see: D(q) plus the rotor inertia of each rigid joint.
pub fn mass_matrix<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> SMatrix<T, N, N> {
    Pose::new(q).dynamics_terms(arm, &SVector::zeros()).mass
}

/// Coriolis and centrifugal forces C(q, q̇).
pub fn bias_forces<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>, dq: &SVector<T, N>) -> SVector<T, N> {
    Pose::new(q).dynamics_terms(arm, dq).bias
}

/// Gravity forces G(q) = ∂V/∂q with V = −Σ m_i g·p_ci.
pub fn gravity_forces<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> SVector<T, N> {
    Pose::new(q).dynamics_terms(arm, &SVector::zeros()).gravity
}

/// D (with the rigid joints' rotors), C and G at one configuration and rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicsTerms<T: Scalar, const N: usize> {
    pub mass: SMatrix<T, N, N>,
    pub bias: SVector<T, N>,
    pub gravity: SVector<T, N>,
}

/// The dense dynamics at a [`Pose`] (the free functions [`mass_matrix`], [`bias_forces`] and
/// [`gravity_forces`] take their parts).
impl<T: Scalar, const N: usize> Pose<T, N> {
    /// Adds link i's inertia, `m_i J_ciᵀ J_ci` and the rotational inertia, to `d`. Columns
    /// i+1… of J_ci are zero (joints beyond link i do not move it), so only the leading
    /// (i+1)×(i+1) block changes; its entries are formed as nalgebra forms `Jᵀ J m`
    /// (`(J_0r J_0k + J_1r J_1k) m`, left factors from column r), so the sums are the same.
    fn add_link_inertia(&self, arm: &ArmParams<N>, i: usize, jc: &SMatrix<T, 2, N>, d: &mut SMatrix<T, N, N>) {
        let mass = arm.mass[i];
        // Link i turns at θ̇_i = q̇_1 + … + q̇_i.
        let inertia = arm.inertia[i];
        for k in 0..=i {
            for r in 0..=i {
                d[(r, k)] += (jc[(0, r)] * jc[(0, k)] + jc[(1, r)] * jc[(1, k)]) * mass;
            }
        }
        for r in 0..=i {
            for k in 0..=i {
                d[(r, k)] += inertia;
            }
        }
    }

    /// `J_ciᵀ f · scale` for link i, entry r (zero beyond r = i), as nalgebra forms the product.
    #[inline]
    fn link_force(r: usize, jc: &SMatrix<T, 2, N>, f: &Vector2<T>, scale: f64) -> T {
        (jc[(0, r)] * f.x + jc[(1, r)] * f.y) * scale
    }

    /// D, C and G by the Newton–Euler sums, each link's centre-of-mass Jacobian built once for
    /// all three: the oracle of [`super::recursive`] and [`super::fast`].
    pub fn dynamics_terms(&self, arm: &ArmParams<N>, dq: &SVector<T, N>) -> DynamicsTerms<T, N> {
        let (mut mass, mut bias, mut gravity) = (SMatrix::<T, N, N>::zeros(), SVector::<T, N>::zeros(), SVector::<T, N>::zeros());
        let omega = absolute_angles(dq);
        let g = (arm.gravity != Vector2::zeros()).then(|| Vector2::new(c::<T>(arm.gravity.x), c::<T>(arm.gravity.y)));
        for i in 0..N {
            let jc = self.point_jacobian(arm, i, arm.com[i]);
            self.add_link_inertia(arm, i, &jc, &mut mass);
            let a = self.point_bias_acceleration(arm, &omega, i, arm.com[i]);
            for r in 0..=i {
                bias[r] += Self::link_force(r, &jc, &a, arm.mass[i]);
            }
            if let Some(g) = &g {
                for r in 0..=i {
                    gravity[r] -= Self::link_force(r, &jc, g, arm.mass[i]);
                }
            }
        }
        for i in (0..N).filter(|&i| !arm.elastic[i]) {
            mass[(i, i)] += arm.motor_inertia[i];
        }
        DynamicsTerms { mass, bias, gravity }
    }
}

/// Viscous + smoothed Coulomb friction torque opposing `rate`, joint by joint.
pub fn friction<T: Scalar, const N: usize>(arm: &ArmParams<N>, rate: &SVector<T, N>) -> SVector<T, N> {
    SVector::from_fn(|i, _| arm.drive(i).smooth_friction_of(rate[i], arm.coulomb_velocity))
}

/// Torque of each elastic joint's spring-damper on its link, K(q_m − q) + d(q̇_m − q̇); 0 if rigid.
pub fn spring_torques<T: Scalar, const N: usize>(arm: &ArmParams<N>, state: &ArmState<T, N>) -> SVector<T, N> {
    SVector::from_fn(|i, _| arm.drive(i).spring_torque_of(state.q[i], state.dq[i], state.qm[i], state.dqm[i]))
}

/// Link acceleration q̈ = D⁻¹(τ_link − C − G + Jᵀ F_tip) for a given link-side torque.
pub fn link_acceleration<T: Scalar, const N: usize>(
    arm: &ArmParams<N>,
    q: &SVector<T, N>,
    dq: &SVector<T, N>,
    link_torque: &SVector<T, N>,
    tip_force: &Vector2<T>,
) -> Option<SVector<T, N>> {
    let pose = Pose::new(q);
    pose.dynamics_terms(arm, dq).link_acceleration(link_torque, Some(&(pose.jacobian(arm).transpose() * tip_force)))
}

/// Link and motor accelerations under motor torques `tau` and a force `tip_force` on the tip.
/// For a rigid joint the motor acceleration equals the link's. `None` if D is not positive definite.
pub fn accelerations<T: Scalar, const N: usize>(
    arm: &ArmParams<N>,
    state: &ArmState<T, N>,
    tau: &SVector<T, N>,
    tip_force: &Vector2<T>,
) -> Option<(SVector<T, N>, SVector<T, N>)> {
    let pose = Pose::new(&state.q);
    pose.accelerations_from(&pose.dynamics_terms(arm, &state.dq), arm, state, tau, Some(tip_force))
}

impl<T: Scalar, const N: usize> Pose<T, N> {
    /// [`accelerations`] at this pose (that of `state.q`) from its D, C, G `terms` (at
    /// `state.dq`, by either kernel); the tip force (`None`: a free tip) enters as Jᵀ F.
    pub(crate) fn accelerations_from(
        &self,
        terms: &DynamicsTerms<T, N>,
        arm: &ArmParams<N>,
        state: &ArmState<T, N>,
        tau: &SVector<T, N>,
        tip_force: Option<&Vector2<T>>,
    ) -> Option<(SVector<T, N>, SVector<T, N>)> {
        let tip_torque = tip_force.map(|force| self.jacobian(arm).transpose() * force);
        terms.accelerations(arm, state, tau, tip_torque.as_ref())
    }
}

impl<T: Scalar, const N: usize> DynamicsTerms<T, N> {
    /// [`accelerations`] from these terms, which must be those of (`state.q`, `state.dq`),
    /// with the joint torque `tip_torque` = Jᵀ F of a force on the tip (`None`: a free tip).
    pub fn accelerations(
        &self,
        arm: &ArmParams<N>,
        state: &ArmState<T, N>,
        tau: &SVector<T, N>,
        tip_torque: Option<&SVector<T, N>>,
    ) -> Option<(SVector<T, N>, SVector<T, N>)> {
        let drives: [JointDrive; N] = std::array::from_fn(|i| arm.drive(i));
        self.accelerations_with(&drives, arm.coulomb_velocity, state, tau, tip_torque)
    }

    /// [`Self::accelerations`] for any arm, from its joints' drives and the Coulomb stick band.
    pub fn accelerations_with(
        &self,
        drives: &[JointDrive; N],
        coulomb_velocity: f64,
        state: &ArmState<T, N>,
        tau: &SVector<T, N>,
        tip_torque: Option<&SVector<T, N>>,
    ) -> Option<(SVector<T, N>, SVector<T, N>)> {
        let spring = SVector::<T, N>::from_fn(|i, _| drives[i].spring_torque_of(state.q[i], state.dq[i], state.qm[i], state.dqm[i]));
        let link_torque = SVector::from_fn(|i, _| if drives[i].elastic { spring[i] } else { tau[i] - drives[i].smooth_friction_of(state.dq[i], coulomb_velocity) });
        let ddq = self.link_acceleration(&link_torque, tip_torque)?;
        let ddqm = SVector::from_fn(|i, _| {
            let d = &drives[i];
            if d.elastic { (tau[i] - spring[i] - d.smooth_friction_of(state.dqm[i], coulomb_velocity)) / c::<T>(d.motor_inertia) } else { ddq[i] }
        });
        Some((ddq, ddqm))
    }

    /// `D⁻¹(τ_link − C − G + tip_torque)`; `None` if D is not positive definite.
    pub fn link_acceleration(&self, link_torque: &SVector<T, N>, tip_torque: Option<&SVector<T, N>>) -> Option<SVector<T, N>> {
        let mut rhs = link_torque - self.bias - self.gravity;
        if let Some(torque) = tip_torque {
            rhs += torque;
        }
        cholesky_solve(&self.mass, &rhs)
    }
}

pub use super::drive::STICK_RELAXATION_TIME;

/// The plant's friction for rigid joint i ([`super::drive::JointDrive::saturated_friction`]).
pub fn saturated_friction<const N: usize>(arm: &ArmParams<N>, i: usize, rate: f64) -> f64 {
    arm.drive(i).saturated_friction(rate, arm.coulomb_velocity)
}

/// Link and motor accelerations of the plant, with stick–slip friction on the motors of elastic
/// joints (a Karnopp model): while |q̇_m| < coulomb_velocity the Coulomb friction takes whatever
/// value up to `coulomb` holds the motor, leaving the residual rate to decay with
/// [`STICK_RELAXATION_TIME`]; at larger rates it is `coulomb·sign(q̇_m)`. A stuck motor is then no
/// stiffer than a free one, where the smoothed law (slope coulomb/coulomb_velocity over a rotor
/// inertia of 1e-3 kg·m²) made the explicit integrator take microsecond steps. Rigid joints use
/// [`saturated_friction`]. The controllers keep the smooth [`friction`] in their models: their
/// jets need a differentiable law.
pub fn stick_slip_accelerations<const N: usize>(
    arm: &ArmParams<N>,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &Vector2<f64>,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    let spring = spring_torques(arm, state);
    let link_torque = SVector::from_fn(|i, _| if arm.elastic[i] { spring[i] } else { tau[i] - saturated_friction(arm, i, state.dq[i]) });
    let ddq = link_acceleration(arm, &state.q, &state.dq, &link_torque, tip_force)?;
    let ddqm = SVector::from_fn(|i, _| if arm.elastic[i] { stick_slip_motor_acceleration(arm, i, tau[i], spring[i], state.dqm[i]) } else { ddq[i] });
    Some((ddq, ddqm))
}

/// The acceleration of the motor of elastic joint `i` under its torque, the spring torque on
/// the link and stick–slip friction at the motor `rate` (see [`stick_slip_accelerations`]).
#[inline]
pub fn stick_slip_motor_acceleration<const N: usize>(arm: &ArmParams<N>, i: usize, tau: f64, spring: f64, rate: f64) -> f64 {
    arm.drive(i).stick_slip_motor_acceleration(tau, spring, rate, arm.coulomb_velocity)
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
