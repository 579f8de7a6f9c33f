//! What a control law needs of its arm model, planar or spatial, generic over the scalar: the
//! tip task x = Λ(q) of dimension M (2 for the planar arm, 3 for a spatial arm's tip position),
//! its Jacobian and velocity-product acceleration J̇q̇, the dynamics terms D (with the rigid
//! joints' rotors), C and G, and each joint's drive. The laws are written once against this
//! trait; [`ArmParams`] (M = 2) and [`SpatialArm`] (M = 3) implement it.
use super::drive::JointDrive;
use super::spatial::kinematics::Frames;
use super::spatial::{SpatialArm, crba, rnea};
use super::{ArmParams, ArmState, DynamicsTerms, Pose};
use crate::math::Scalar;
use crate::math::linalg::{cholesky_factor, cholesky_solve_factored};
use nalgebra::{SMatrix, SVector, Vector3};
use num_dual::Dual64;

/// An arm model as a law sees it.
pub trait TaskArm<const N: usize, const M: usize>: Clone + std::fmt::Debug + PartialEq + Send + Sync + 'static {
    /// What the model computes once per configuration and reuses (frames, link directions).
    type Pose<T: Scalar>;
    fn pose<T: Scalar>(&self, q: &SVector<T, N>) -> Self::Pose<T>;
    /// Λ(q).
    fn tip<T: Scalar>(&self, pose: &Self::Pose<T>) -> SVector<T, M>;
    /// J(q) = ∂Λ/∂q.
    fn jacobian<T: Scalar>(&self, pose: &Self::Pose<T>) -> SMatrix<T, M, N>;
    /// J̇(q, q̇) q̇.
    fn tip_bias_acceleration<T: Scalar>(&self, pose: &Self::Pose<T>, dq: &SVector<T, N>) -> SVector<T, M>;
    /// D (with the rigid joints' rotors), C(q, q̇) and G(q).
    fn terms<T: Scalar>(&self, pose: &Self::Pose<T>, dq: &SVector<T, N>) -> DynamicsTerms<T, N>;
    /// D alone (with the rigid joints' rotors): the same values as `terms(pose, q̇).mass`.
    fn mass_matrix<T: Scalar>(&self, pose: &Self::Pose<T>) -> SMatrix<T, N, N> {
        self.terms(pose, &SVector::zeros()).mass
    }
    /// J̇(q, q̇) (M×N), whose product with q̇ is [`Self::tip_bias_acceleration`].
    fn jacobian_rate<T: Scalar>(&self, pose: &Self::Pose<T>, dq: &SVector<T, N>) -> SMatrix<T, M, N>;
    /// The unit direction of the last link, from the last joint's axis to the tip (planar:
    /// (cos θ_N, sin θ_N)): the chapter-4 law reports its angle to the surface.
    fn tip_link_direction(&self, pose: &Self::Pose<f64>) -> SVector<f64, M>;
    fn drive(&self, i: usize) -> JointDrive;
    /// The stick band of the smoothed Coulomb friction.
    fn coulomb_velocity(&self) -> f64;
    /// The arm's reach R (m): the length of its kinematic chain from the first joint to the
    /// tip, stretched out. The laws' singular-region thresholds are relative to it (a
    /// manipulability √det(JJᵀ) in R^M, a damping added to JJᵀ in R²), so that one default
    /// serves a 0.8 m arm and a 3 m arm.
    fn reach(&self) -> f64;
    /// Checks the numbers a law reads (by default the drives and the stick band); the error
    /// names the parameter after `prefix`, in the FMUs' naming.
    fn validate(&self, prefix: &str) -> Result<(), String> {
        for i in 0..N {
            self.drive(i).validate(prefix, i + 1)?;
        }
        let v = self.coulomb_velocity();
        if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("{prefix}friction.coulomb_velocity = {v} is invalid: it must be finite and > 0")) }
    }

    /// Link and motor accelerations under the motor torques `tau` (no tip force), with the
    /// smooth friction of the laws' models ([`DynamicsTerms::accelerations_with`]).
    fn accelerations<T: Scalar>(&self, pose: &Self::Pose<T>, state: &ArmState<T, N>, tau: &SVector<T, N>) -> Option<(SVector<T, N>, SVector<T, N>)> {
        self.accelerations_with_force(pose, state, tau, None)
    }

    /// As [`Self::accelerations`], with a force on the tip (`None`: a free tip), entering as Jᵀ F.
    fn accelerations_with_force<T: Scalar>(&self, pose: &Self::Pose<T>, state: &ArmState<T, N>, tau: &SVector<T, N>, tip_force: Option<&SVector<T, M>>) -> Option<(SVector<T, N>, SVector<T, N>)> {
        let drives: [JointDrive; N] = std::array::from_fn(|i| self.drive(i));
        let tip_torque = tip_force.map(|force| self.jacobian(pose).transpose() * force);
        self.terms(pose, &state.dq).accelerations_with(&drives, self.coulomb_velocity(), state, tau, tip_torque.as_ref())
    }

    /// `D q̈ + C + G` (D with the rigid joints' rotors): the link torques that give the
    /// accelerations `ddq`.
    fn inverse_dynamics<T: Scalar>(&self, pose: &Self::Pose<T>, dq: &SVector<T, N>, ddq: &SVector<T, N>) -> SVector<T, N> {
        let terms = self.terms(pose, dq);
        terms.mass * ddq + terms.bias + terms.gravity
    }

    /// q̈_l (5.7.4) and its rate q_l⁽³⁾ (5.7.5) along the motion (q̇, q̈, q̇_m, q̈_m) of `state`,
    /// under the motor torques `tau` (they reach the links of the rigid joints only: an elastic
    /// joint's link feels its spring), whose rate τ̇ is
    /// `torque_rate(q̈)`, asked once q̈ is known (a law's torque on a rigid joint depends on the
    /// measured rates, whose own rate is q̈). By default [`Self::accelerations`] on f64, then on
    /// first-order jets.
    fn driven_link_motion(
        &self,
        state: &ArmState<f64, N>,
        ddqm: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        torque_rate: impl FnOnce(&SVector<f64, N>) -> Option<SVector<f64, N>>,
    ) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        let (ddq, _) = self.accelerations(&self.pose(&state.q), state, tau)?;
        let dtau = torque_rate(&ddq)?;
        let jet = |v: &SVector<f64, N>, rate: &SVector<f64, N>| SVector::<Dual64, N>::from_fn(|i, _| Dual64::new(v[i], rate[i]));
        let moving = ArmState { q: jet(&state.q, &state.dq), dq: jet(&state.dq, &ddq), qm: jet(&state.qm, &state.dqm), dqm: jet(&state.dqm, ddqm) };
        let d3q = self.accelerations(&self.pose(&moving.q), &moving, &jet(tau, &dtau))?.0.map(|x| x.eps);
        Some((ddq, d3q))
    }
}

impl<const N: usize> TaskArm<N, 2> for ArmParams<N> {
    type Pose<T: Scalar> = Pose<T, N>;

    fn pose<T: Scalar>(&self, q: &SVector<T, N>) -> Pose<T, N> {
        Pose::new(q)
    }

    fn tip<T: Scalar>(&self, pose: &Pose<T, N>) -> SVector<T, 2> {
        pose.tip(self)
    }

    fn jacobian<T: Scalar>(&self, pose: &Pose<T, N>) -> SMatrix<T, 2, N> {
        pose.jacobian(self)
    }

    fn tip_bias_acceleration<T: Scalar>(&self, pose: &Pose<T, N>, dq: &SVector<T, N>) -> SVector<T, 2> {
        pose.tip_bias_acceleration(self, dq)
    }

    fn terms<T: Scalar>(&self, pose: &Pose<T, N>, dq: &SVector<T, N>) -> DynamicsTerms<T, N> {
        pose.recursive_terms(self, dq)
    }

    fn mass_matrix<T: Scalar>(&self, pose: &Pose<T, N>) -> SMatrix<T, N, N> {
        pose.recursive_mass_matrix(self)
    }

    fn jacobian_rate<T: Scalar>(&self, pose: &Pose<T, N>, dq: &SVector<T, N>) -> SMatrix<T, 2, N> {
        pose.jacobian_rate(self, dq)
    }

    fn tip_link_direction(&self, pose: &Pose<f64, N>) -> SVector<f64, 2> {
        pose.directions[N - 1]
    }

    fn drive(&self, i: usize) -> JointDrive {
        ArmParams::drive(self, i)
    }

    fn coulomb_velocity(&self) -> f64 {
        self.coulomb_velocity
    }

    /// Σ link lengths.
    fn reach(&self) -> f64 {
        self.length.iter().sum()
    }

    /// Every number of the planar arm ([`ArmParams::validate`]).
    fn validate(&self, prefix: &str) -> Result<(), String> {
        ArmParams::validate(self, prefix)
    }
}

/// A spatial arm's configuration: its joint frames, and the angles the recursions start from.
#[derive(Clone, Copy, Debug)]
pub struct SpatialPose<T: Scalar, const N: usize> {
    pub frames: Frames<T, N>,
    pub q: SVector<T, N>,
}

impl<const N: usize> TaskArm<N, 3> for SpatialArm<N> {
    type Pose<T: Scalar> = SpatialPose<T, N>;

    fn pose<T: Scalar>(&self, q: &SVector<T, N>) -> SpatialPose<T, N> {
        SpatialPose { frames: Frames::new(self, q), q: *q }
    }

    fn tip<T: Scalar>(&self, pose: &SpatialPose<T, N>) -> Vector3<T> {
        pose.frames.tip(self).0
    }

    fn jacobian<T: Scalar>(&self, pose: &SpatialPose<T, N>) -> SMatrix<T, 3, N> {
        pose.frames.tip_jacobian(self).fixed_rows::<3>(0).into_owned()
    }

    /// `Σ_j q̇_j J̇_j`, the columns of [`spatial_jacobian_rate_columns`] (the same operations).
    fn tip_bias_acceleration<T: Scalar>(&self, pose: &SpatialPose<T, N>, dq: &SVector<T, N>) -> Vector3<T> {
        let columns = spatial_jacobian_rate_columns(self, &pose.frames, dq);
        let mut acceleration = Vector3::<T>::zeros();
        for j in 0..N {
            acceleration += columns[j] * dq[j];
        }
        acceleration
    }

    fn terms<T: Scalar>(&self, pose: &SpatialPose<T, N>, dq: &SVector<T, N>) -> DynamicsTerms<T, N> {
        let gravity = rnea::gravity_torques(self, &pose.q);
        let bias = rnea::velocity_torques(self, &pose.q, dq);
        DynamicsTerms { mass: self.mass_matrix(pose), bias, gravity }
    }

    fn mass_matrix<T: Scalar>(&self, pose: &SpatialPose<T, N>) -> SMatrix<T, N, N> {
        self.mass_matrix_at(&pose.q)
    }

    /// One Newton–Euler pass, and the rigid joints' rotors: no inertia matrix.
    fn inverse_dynamics<T: Scalar>(&self, pose: &SpatialPose<T, N>, dq: &SVector<T, N>, ddq: &SVector<T, N>) -> SVector<T, N> {
        self.inverse_dynamics_at(&pose.q, dq, ddq)
    }

    fn jacobian_rate<T: Scalar>(&self, pose: &SpatialPose<T, N>, dq: &SVector<T, N>) -> SMatrix<T, 3, N> {
        SMatrix::from_columns(&spatial_jacobian_rate_columns(self, &pose.frames, dq))
    }

    /// From the last joint's origin (on its axis) to the tip point; along the last joint's axis
    /// where the two coincide.
    fn tip_link_direction(&self, pose: &SpatialPose<f64, N>) -> Vector3<f64> {
        let (tip, _) = pose.frames.tip(self);
        let link = tip - pose.frames.origin[N - 1];
        let length = link.norm();
        if length > 0.0 { link / length } else { pose.frames.axis(self, N - 1) }
    }

    /// The spatial model is checked where it is built ([`SpatialArm::from_description`]); here
    /// what a law may have changed since: the masses, the drives and the friction band.
    fn validate(&self, prefix: &str) -> Result<(), String> {
        for (i, joint) in self.joints.iter().enumerate() {
            let mass = joint.body.mass;
            if !(mass > 0.0 && mass.is_finite()) {
                return Err(format!("{prefix}link[{}].mass = {mass} is invalid: it must be finite and > 0", i + 1));
            }
            joint.drive.validate(prefix, i + 1)?;
        }
        let band = self.coulomb_velocity;
        if !(band > 0.0 && band.is_finite()) {
            return Err(format!("{prefix}friction.coulomb_velocity = {band} is invalid: it must be finite and > 0"));
        }
        Ok(())
    }

    /// D factored once for q̈ and q⁽³⁾, C + G by one Newton–Euler pass, and the rate from
    /// differentiating `D q̈ + C + G = u` along the motion: `D q⁽³⁾ = u̇ − (∂/∂q (D q̈ + C + G) q̇
    /// + ∂C/∂q̇ q̈)`, the bracket by one Newton–Euler pass on first-order jets at q⁽³⁾ = 0 — a pass
    /// and a solve instead of the whole forward dynamics on jets.
    fn driven_link_motion(
        &self,
        state: &ArmState<f64, N>,
        ddqm: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        torque_rate: impl FnOnce(&SVector<f64, N>) -> Option<SVector<f64, N>>,
    ) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        let (l, inverse_diagonal) = cholesky_factor(&self.mass_matrix_at(&state.q), N)?;
        let link_torque = SVector::<f64, N>::from_fn(|i, _| self.driven_link_torque(i, tau[i], state.q[i], state.dq[i], state.qm[i], state.dqm[i]));
        let ddq = cholesky_solve_factored(&l, &inverse_diagonal, &(link_torque - rnea::bias_torques(self, &state.q, &state.dq)));
        let dtau = torque_rate(&ddq)?;
        let jet = |v: &SVector<f64, N>, rate: &SVector<f64, N>| SVector::<Dual64, N>::from_fn(|i, _| Dual64::new(v[i], rate[i]));
        let (q, dq, qm, dqm, tau) = (jet(&state.q, &state.dq), jet(&state.dq, &ddq), jet(&state.qm, &state.dqm), jet(&state.dqm, ddqm), jet(tau, &dtau));
        let link_torque_rate = SVector::<f64, N>::from_fn(|i, _| self.driven_link_torque(i, tau[i], q[i], dq[i], qm[i], dqm[i]).eps);
        let moving = self.inverse_dynamics_at(&q, &dq, &ddq.map(Dual64::from_re));
        Some((ddq, cholesky_solve_factored(&l, &inverse_diagonal, &(link_torque_rate - moving.map(|x| x.eps)))))
    }

    fn drive(&self, i: usize) -> JointDrive {
        self.joints[i].drive
    }

    fn coulomb_velocity(&self) -> f64 {
        self.coulomb_velocity
    }

    /// The distances between successive joint origins (the first joint's placement in the
    /// base does not count) and from the last joint to the tip frame: the chain stretched out.
    fn reach(&self) -> f64 {
        self.joints.iter().skip(1).map(|joint| joint.origin.translation.norm()).sum::<f64>() + self.tip.translation.norm()
    }
}

impl<const N: usize> SpatialArm<N> {
    /// D(q) with the rigid joints' rotors (no frames needed).
    fn mass_matrix_at<T: Scalar>(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        let mut mass = crba::mass_matrix(self, q);
        for i in (0..N).filter(|&i| !self.joints[i].drive.elastic) {
            mass[(i, i)] += T::from(self.joints[i].drive.motor_inertia);
        }
        mass
    }

    /// `D q̈ + C + G` with the rigid joints' rotors, by one Newton–Euler pass.
    fn inverse_dynamics_at<T: Scalar>(&self, q: &SVector<T, N>, dq: &SVector<T, N>, ddq: &SVector<T, N>) -> SVector<T, N> {
        let mut torque = rnea::inverse_dynamics(self, q, dq, ddq);
        for i in (0..N).filter(|&i| !self.joints[i].drive.elastic) {
            torque[i] += ddq[i] * T::from(self.joints[i].drive.motor_inertia);
        }
        torque
    }

    /// Joint i's link-side torque under the motor torque `tau`: the spring of an elastic joint,
    /// `tau` less the (smoothed) friction for a rigid one.
    fn driven_link_torque<T: Scalar>(&self, i: usize, tau: T, q: T, dq: T, qm: T, dqm: T) -> T {
        let drive = &self.joints[i].drive;
        if drive.elastic { drive.spring_torque_of(q, dq, qm, dqm) } else { tau - drive.smooth_friction_of(dq, self.coulomb_velocity) }
    }
}

/// The columns `J̇_j = ż_j × (p − o_j) + z_j × (ṗ − ȯ_j)` of the spatial tip's J̇, with z_j joint
/// j's axis in the base (ż_j = ω_j × z_j), o_j its origin and p the tip point, from one outward
/// pass of the frames' angular and origin velocities.
fn spatial_jacobian_rate_columns<T: Scalar, const N: usize>(arm: &SpatialArm<N>, frames: &Frames<T, N>, dq: &SVector<T, N>) -> [Vector3<T>; N] {
    let (tip, _) = frames.tip(arm);
    let mut omega = [Vector3::<T>::zeros(); N];
    let mut origin_velocity = [Vector3::<T>::zeros(); N];
    let (mut w, mut v) = (Vector3::<T>::zeros(), Vector3::<T>::zeros());
    for j in 0..N {
        if j > 0 {
            v += w.cross(&(frames.origin[j] - frames.origin[j - 1]));
        }
        w += frames.axis(arm, j) * dq[j];
        omega[j] = w;
        origin_velocity[j] = v;
    }
    let tip_velocity = v + w.cross(&(tip - frames.origin[N - 1]));
    std::array::from_fn(|j| {
        let axis = frames.axis(arm, j);
        let axis_rate = omega[j].cross(&axis);
        axis_rate.cross(&(tip - frames.origin[j])) + axis.cross(&(tip_velocity - origin_velocity[j]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::spatial::RobotDescription;
    use crate::math::test_sequence;
    use nalgebra::Vector2;
    use num_dual::Dual64;

    /// The thesis arm seen through both models: the same task, Jacobian, J̇q̇ and D, C, G.
    #[test]
    fn the_planar_and_the_spatial_model_agree_on_a_planar_arm() {
        let mut next = test_sequence(23);
        let mut planar = ArmParams::<4>::thesis();
        planar.gravity = Vector2::new(1.0, -9.81);
        planar.elastic[1] = false;
        planar.motor_inertia[1] = 0.3;
        planar.inertia = SVector::repeat(0.2);
        planar.com = SVector::repeat(0.4);
        let spatial = SpatialArm::<4>::from_description(&RobotDescription::from_planar(&planar)).unwrap();
        for _ in 0..50 {
            let q = SVector::<f64, 4>::from_fn(|_, _| 3.0 * next());
            let dq = SVector::<f64, 4>::from_fn(|_, _| 2.0 * next());
            let (p, s) = (planar.pose(&q), spatial.pose(&q));
            let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() < 1e-12 * (1.0 + a.abs()), "{what}: {a} against {b}");
            let (tp, ts) = (planar.tip(&p), spatial.tip(&s));
            let (jp, js) = (planar.jacobian(&p), spatial.jacobian(&s));
            let (bp, bs) = (planar.tip_bias_acceleration(&p, &dq), spatial.tip_bias_acceleration(&s, &dq));
            for k in 0..2 {
                close(tp[k], ts[k], "tip");
                close(bp[k], bs[k], "J̇q̇");
                for i in 0..4 {
                    close(jp[(k, i)], js[(k, i)], "J");
                }
            }
            assert!(ts.z.abs() < 1e-15 && bs.z.abs() < 1e-12 && js.row(2).amax() < 1e-15);
            let (rp, rs) = (planar.jacobian_rate(&p, &dq), spatial.jacobian_rate(&s, &dq));
            let (up, us) = (planar.tip_link_direction(&p), spatial.tip_link_direction(&s));
            for k in 0..2 {
                close(up[k], us[k], "last link");
                for i in 0..4 {
                    close(rp[(k, i)], rs[(k, i)], "J̇");
                }
            }
            let (mp, ms) = (planar.mass_matrix(&p), spatial.mass_matrix(&s));
            let (dp, ds) = (planar.terms(&p, &dq), spatial.terms(&s, &dq));
            for i in 0..4 {
                close(dp.bias[i], ds.bias[i], "C");
                close(dp.gravity[i], ds.gravity[i], "G");
                for j in 0..4 {
                    close(dp.mass[(i, j)], ds.mass[(i, j)], "D");
                    assert!(mp[(i, j)] == dp.mass[(i, j)] && ms[(i, j)] == ds.mass[(i, j)], "D alone is the D of the terms");
                }
            }
        }
    }

    /// J̇ of a 3-D arm is the time derivative of J along q + t q̇ (jets), and J̇q̇ its product with q̇.
    #[test]
    fn the_spatial_bias_acceleration_is_the_rate_of_the_jacobian() {
        let mut next = test_sequence(29);
        let mut robot = RobotDescription::from_planar(&ArmParams::<5>::thesis());
        for joint in &mut robot.joints {
            joint.axis = [next(), next(), 1.0];
            joint.origin_rpy = [next(), next(), next()];
        }
        let arm = SpatialArm::<5>::from_description(&robot).unwrap();
        let q = SVector::<f64, 5>::from_fn(|_, _| 2.0 * next());
        let dq = SVector::<f64, 5>::from_fn(|_, _| next());
        let jet = SVector::<Dual64, 5>::from_fn(|i, _| Dual64::new(q[i], dq[i]));
        let jacobian_rate = arm.jacobian(&arm.pose(&jet)).map(|x| x.eps);
        let rate = jacobian_rate * dq;
        let bias = arm.tip_bias_acceleration(&arm.pose(&q), &dq);
        assert!((rate - bias).amax() < 1e-12 * (1.0 + bias.amax()), "{rate} against {bias}");
        let columns = arm.jacobian_rate(&arm.pose(&q), &dq);
        assert!((columns - jacobian_rate).amax() < 1e-12 * (1.0 + jacobian_rate.amax()), "{columns} against {jacobian_rate}");
        // And on jets itself, as the laws take it: its real part is the f64 value.
        let on_jets = arm.tip_bias_acceleration(&arm.pose(&jet), &dq.map(|v| Dual64::new(v, 0.0)));
        assert!((on_jets.map(|x| x.re) - bias).amax() < 1e-14);
    }
}
