//! The spatial algorithms against each other and against the planar kernels (Pinocchio is the
//! independent oracle of tests/python/test_spatial.py).
use super::aba::accelerations;
use super::crba::mass_matrix;
use super::kinematics::{Frames, energy, tip_motion};
use super::rnea::{bias_torques, gravity_torques, inverse_dynamics};
use super::*;
use crate::arm::fast::{self, FrictionLaw};
use crate::arm::{ArmParams, ArmState};
use crate::math::test_sequence;
use nalgebra::{SVector, Vector2, Vector3};
use num_dual::Dual64;

/// A random 3-D arm: origins, axes, masses and inertias drawn from `next`.
fn random_robot<const N: usize>(next: &mut impl FnMut() -> f64, drive: impl Fn(usize) -> JointDrive) -> RobotDescription {
    let joints = (0..N)
        .map(|i| {
            let (a, b, c) = (next(), next(), next());
            // Principal moments within [0.1, 0.15]: each below the sum of the others; rotated.
            let d = [0.1 * (1.0 + 0.5 * a * a), 0.1 * (1.0 + 0.5 * b * b), 0.1 * (1.2 + 0.3 * c * c)];
            let r = model::rotation_from_rpy([next() * 3.0, next() * 1.5, next() * 3.0]);
            let t = r * nalgebra::Matrix3::from_diagonal(&Vector3::from(d)) * r.transpose();
            JointDescription {
                name: format!("j{i}"),
                link: format!("l{i}"),
                origin_xyz: [0.3 * next(), 0.3 * next(), 0.2 + 0.3 * next()],
                origin_rpy: [next() * 3.0, next() * 1.5, next() * 3.0],
                axis: [next(), next(), 1.0 + next().abs()],
                inertia: LinkInertia { mass: 1.0 + next().abs() * 3.0, com: [0.1 * next(), 0.1 * next(), 0.1 * next()], inertia: [t[(0, 0)], t[(0, 1)], t[(0, 2)], t[(1, 1)], t[(1, 2)], t[(2, 2)]] },
                drive: drive(i),
            }
        })
        .collect();
    RobotDescription {
        name: "random".into(),
        base_link: "base".into(),
        tip_link: "tip".into(),
        joints,
        tip_xyz: [0.1, -0.05, 0.2],
        tip_rpy: [0.3, -0.2, 0.5],
        gravity: [0.5, -1.0, -9.81],
        coulomb_velocity: 1e-3,
    }
}

fn random_vector<const N: usize>(next: &mut impl FnMut() -> f64, scale: f64) -> SVector<f64, N> {
    SVector::from_fn(|_, _| next() * scale)
}

fn relative_error<const R: usize, const C: usize>(a: &nalgebra::SMatrix<f64, R, C>, b: &nalgebra::SMatrix<f64, R, C>) -> f64 {
    (a - b).abs().max() / b.abs().max().max(1e-300)
}

#[test]
fn a_planar_arm_as_a_spatial_one_gives_the_planar_kernel() {
    fn check<const N: usize>(seed: u64) {
        let mut next = test_sequence(seed);
        let mut worst = 0.0f64;
        for trial in 0..200 {
            let mut arm = ArmParams::<N>::thesis();
            for i in 0..N {
                arm.elastic[i] = next() > -0.3;
                arm.length[i] = 0.5 + next().abs();
                arm.mass[i] = 1.0 + 5.0 * next().abs();
                arm.com[i] = arm.length[i] * next().abs();
                arm.inertia[i] = 0.2 * next().abs();
                arm.motor_inertia[i] = 0.1 + next().abs();
                arm.spring_damping[i] = next().abs();
                arm.viscous[i] = next().abs();
                arm.coulomb[i] = if trial % 2 == 0 { next().abs() } else { 0.0 };
            }
            arm.gravity = Vector2::new(next() * 3.0, -9.81);
            let spatial = SpatialArm::<N>::from_description(&RobotDescription::from_planar(&arm)).unwrap();
            let state = ArmState { q: random_vector(&mut next, 3.0), dq: random_vector(&mut next, 2.0), qm: random_vector(&mut next, 3.0), dqm: random_vector(&mut next, 2.0) };
            let tau = random_vector(&mut next, 20.0);
            let force = Vector2::new(next() * 30.0, next() * 30.0);
            for law in [FrictionLaw::Smooth, FrictionLaw::StickSlip] {
                let (ddq, ddqm) = fast::accelerations_with(&arm, &state, &tau, &force, law).unwrap();
                let (sddq, sddqm) = accelerations(&spatial, &state, &tau, &Vector3::new(force.x, force.y, 0.0), law).unwrap();
                worst = worst.max(relative_error(&sddq, &ddq)).max(relative_error(&sddqm, &ddqm));
            }
            let planar = fast::tip_and_energy(&arm, &state);
            let motion = tip_motion(&spatial, &state.q, &state.dq);
            assert!((motion.position.xy() - planar.tip).norm() < 1e-12 && motion.position.z.abs() < 1e-15);
            assert!((motion.velocity.xy() - planar.tip_velocity).norm() < 1e-11 * (1.0 + planar.tip_velocity.norm()));
            assert!((energy(&spatial, &state) - planar.energy).abs() < 1e-11 * (1.0 + planar.energy.abs()));
        }
        assert!(worst < 1e-11, "N = {N}: worst relative difference {worst:e}");
    }
    check::<3>(1);
    check::<4>(2);
    check::<7>(3);
}

/// Rigid joints without rotors or friction: the articulated-body accelerations are those that
/// the Newton–Euler torques and the composite-body mass matrix give.
#[test]
fn aba_rnea_and_crba_agree() {
    let mut next = test_sequence(7);
    let robot = random_robot::<7>(&mut next, |_| JointDrive::RIGID);
    let arm = SpatialArm::<7>::from_description(&robot).unwrap();
    for _ in 0..100 {
        let (q, dq, tau) = (random_vector::<7>(&mut next, 3.0), random_vector::<7>(&mut next, 2.0), random_vector::<7>(&mut next, 10.0));
        let state = ArmState { q, dq, qm: q, dqm: dq };
        let (ddq, _) = accelerations(&arm, &state, &tau, &Vector3::zeros(), FrictionLaw::StickSlip).unwrap();
        assert!(relative_error(&inverse_dynamics(&arm, &q, &dq, &ddq), &tau) < 1e-11);
        let m = mass_matrix(&arm, &q);
        assert!(relative_error(&m, &m.transpose()) == 0.0 && m.cholesky().is_some());
        let reconstructed = m * ddq + bias_torques(&arm, &q, &dq);
        assert!(relative_error(&reconstructed, &tau) < 1e-11);
        let g = gravity_torques(&arm, &q);
        assert!(relative_error(&(m * SVector::<f64, 7>::zeros() + g), &inverse_dynamics(&arm, &q, &SVector::zeros(), &SVector::zeros())) < 1e-14);
    }
}

/// The Jacobian against central differences of the tip placement, and the tip's velocity.
#[test]
fn the_tip_jacobian_is_the_derivative_of_the_tip_placement() {
    let mut next = test_sequence(11);
    let arm = SpatialArm::<5>::from_description(&random_robot::<5>(&mut next, |_| JointDrive::RIGID)).unwrap();
    let q = random_vector::<5>(&mut next, 3.0);
    let dq = random_vector::<5>(&mut next, 2.0);
    let jacobian = Frames::new(&arm, &q).tip_jacobian(&arm);
    let h = 1e-6;
    for i in 0..5 {
        let mut step = SVector::<f64, 5>::zeros();
        step[i] = h;
        let (p1, r1) = Frames::new(&arm, &(q + step)).tip(&arm);
        let (p0, r0) = Frames::new(&arm, &(q - step)).tip(&arm);
        let dp = (p1 - p0) / (2.0 * h);
        // Ṙ Rᵀ = ω̂.
        let (_, r) = Frames::new(&arm, &q).tip(&arm);
        let w = (r1 - r0) / (2.0 * h) * r.transpose();
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        for k in 0..3 {
            assert!((jacobian[(k, i)] - dp[k]).abs() < 1e-8, "linear row {k}, joint {i}");
            assert!((jacobian[(k + 3, i)] - omega[k]).abs() < 1e-8, "angular row {k}, joint {i}");
        }
    }
    let motion = tip_motion(&arm, &q, &dq);
    let twist = jacobian * dq;
    assert!((motion.velocity - twist.fixed_rows::<3>(0)).norm() < 1e-13 && (motion.angular_velocity - twist.fixed_rows::<3>(3)).norm() < 1e-13);
    let (p, r) = Frames::new(&arm, &q).tip(&arm);
    assert!((motion.position - p).norm() < 1e-15 && (motion.orientation.to_rotation_matrix().into_inner() - r).abs().max() < 1e-14);
}

/// On a jet (q + t q̇, q̇ + t q̈, …) the recursions give the exact time derivative: against
/// central differences of the f64 recursion.
#[test]
fn the_recursions_run_on_jets() {
    let mut next = test_sequence(13);
    let arm = SpatialArm::<4>::from_description(&random_robot::<4>(&mut next, |_| JointDrive::RIGID)).unwrap();
    let (q, dq, ddq) = (random_vector::<4>(&mut next, 2.0), random_vector::<4>(&mut next, 1.0), random_vector::<4>(&mut next, 1.0));
    let (dq_rate, ddq_rate) = (random_vector::<4>(&mut next, 1.0), random_vector::<4>(&mut next, 1.0));
    let jet = |v: &SVector<f64, 4>, r: &SVector<f64, 4>| SVector::<Dual64, 4>::from_fn(|i, _| Dual64::new(v[i], r[i]));
    let tau = inverse_dynamics(&arm, &jet(&q, &dq), &jet(&dq, &dq_rate), &jet(&ddq, &ddq_rate));
    let mass = mass_matrix(&arm, &jet(&q, &dq));
    let h = 1e-6;
    let at = |t: f64| (inverse_dynamics(&arm, &(q + dq * t), &(dq + dq_rate * t), &(ddq + ddq_rate * t)), mass_matrix(&arm, &(q + dq * t)));
    let ((tau1, m1), (tau0, m0)) = (at(h), at(-h));
    for i in 0..4 {
        assert!((tau[i].re - inverse_dynamics(&arm, &q, &dq, &ddq)[i]).abs() < 1e-13);
        assert!((tau[i].eps - (tau1[i] - tau0[i]) / (2.0 * h)).abs() < 1e-6 * (1.0 + tau[i].eps.abs()));
        for j in 0..4 {
            assert!((mass[(i, j)].eps - (m1[(i, j)] - m0[(i, j)]) / (2.0 * h)).abs() < 1e-7);
        }
    }
}

/// Without friction and damping the energy changes at the rate of the motors' work, τ·q̇_m.
#[test]
fn the_energy_changes_by_the_work_of_the_motors() {
    let mut next = test_sequence(17);
    let drive = |i: usize| if i.is_multiple_of(2) { JointDrive { elastic: true, stiffness: 300.0, damping: 0.0, motor_inertia: 0.2, viscous: 0.0, coulomb: 0.0 } } else { JointDrive { motor_inertia: 0.1, ..JointDrive::RIGID } };
    let arm = SpatialArm::<6>::from_description(&random_robot::<6>(&mut next, drive)).unwrap();
    for _ in 0..20 {
        let mut state = ArmState { q: random_vector::<6>(&mut next, 2.0), dq: random_vector::<6>(&mut next, 1.0), qm: random_vector::<6>(&mut next, 2.0), dqm: random_vector::<6>(&mut next, 1.0) };
        for i in (0..6).filter(|i| i % 2 == 1) {
            state.qm[i] = state.q[i];
            state.dqm[i] = state.dq[i];
        }
        let tau = random_vector::<6>(&mut next, 5.0);
        let (ddq, ddqm) = accelerations(&arm, &state, &tau, &Vector3::zeros(), FrictionLaw::StickSlip).unwrap();
        let h = 1e-6;
        let moved = |t: f64| ArmState { q: state.q + state.dq * t, dq: state.dq + ddq * t, qm: state.qm + state.dqm * t, dqm: state.dqm + ddqm * t };
        let rate = (energy(&arm, &moved(h)) - energy(&arm, &moved(-h))) / (2.0 * h);
        let power = tau.dot(&state.dqm);
        assert!((rate - power).abs() < 1e-6 * (1.0 + power.abs()), "dE/dt {rate} against τ·q̇_m {power}");
    }
}

#[test]
fn invalid_descriptions_name_the_parameter() {
    let mut next = test_sequence(19);
    let robot = random_robot::<3>(&mut next, |_| JointDrive::RIGID);
    let with = |change: &dyn Fn(&mut RobotDescription)| {
        let mut r = robot.clone();
        change(&mut r);
        SpatialArm::<3>::from_description(&r).unwrap_err()
    };
    assert!(with(&|r| r.joints[1].inertia.mass = -1.0).starts_with("link[2].mass"));
    assert!(with(&|r| r.joints[2].inertia.inertia = [1.0, 0.0, 0.0, 1.0, 0.0, 3.0]).starts_with("link[3].inertia"));
    assert!(with(&|r| r.joints[0].axis = [0.0; 3]).starts_with("joint[1].axis"));
    assert!(with(&|r| r.joints[0].drive = JointDrive { elastic: true, ..JointDrive::RIGID }).starts_with("joint[1].stiffness"));
    assert!(SpatialArm::<4>::from_description(&robot).unwrap_err().contains("3 moving joints"));
}
