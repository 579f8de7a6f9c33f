//! The chapter-5 law, generic over its model, on a spatial arm: a 7-joint arm with every joint
//! elastic (the thesis' drives, K = 100 N·m/rad, D_m = 1 kg·m²), under gravity, started in static
//! equilibrium, its tip on a 3-D circle (radius 0.1 m, 4 s, ξ = 0); the spatial plant unit
//! (torques held over h = 1 ms) in the loop, as a Gauss–Seidel master drives it.
//!
//! Measured while writing it: with 20× stiffer springs on lighter rotors (K = 2000, D_m = 0.1,
//! 141 rad/s) the held torque costs 1.3e-3 m of tracking at h = 1 ms and 1.3e-4 m at 0.1 ms (∝ h);
//! and an absolute singular region of h₀ = 1 m³ (the planar default for the 3 m thesis arm) held
//! this arm (sqrt det JJᵀ ≈ 0.3–0.5 m³) in damped least squares throughout (6.8e-3 m); the region
//! relative to the reach (h^(1/3) < R/3) does not.
use flexarm::arm::ArmState;
use flexarm::arm::spatial::{JointDescription, JointDrive, LinkInertia, RobotDescription, SpatialArm};
use flexarm::arm::task::TaskArm;
use flexarm::control::hybrid::{Criterion, HybridLaw, Mode, integrate_generator};
use flexarm::control::trajectory::Path;
use flexarm::math::timing::TimingLaw;
use flexarm::units::spatial_plant::{SpatialPlant, table};
use flexarm::units::{Unit, Values};
use nalgebra::{SVector, Vector3};

/// A 7-joint arm of the Panda's proportions: 0.3 m links, axes alternating z, y, 2 kg each.
fn arm7() -> RobotDescription {
    let joints = (0..7)
        .map(|i| JointDescription {
            name: format!("joint{}", i + 1),
            link: format!("link{}", i + 1),
            origin_xyz: [0.0, 0.0, if i == 0 { 0.1 } else { 0.3 }],
            origin_rpy: [0.0; 3],
            axis: if i % 2 == 0 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] },
            inertia: LinkInertia { mass: 2.0, com: [0.0, 0.0, 0.15], inertia: [0.02, 0.0, 0.0, 0.02, 0.0, 0.004] },
            drive: JointDrive { elastic: true, stiffness: 100.0, damping: 0.0, motor_inertia: 1.0, viscous: 0.0, coulomb: 0.0 },
        })
        .collect();
    RobotDescription {
        name: "arm7".into(),
        base_link: "base".into(),
        tip_link: "link7".into(),
        joints,
        tip_xyz: [0.0, 0.0, 0.1],
        tip_rpy: [0.0; 3],
        gravity: [0.0, 0.0, -9.81],
        coulomb_velocity: 1e-3,
    }
}

struct Run {
    max_error: f64,
    final_error: f64,
    /// |N (q_l − q_ld)| at the end: the link-side self-motion error.
    final_null_space_error: f64,
}

fn run(mode: Mode) -> Run {
    let robot = arm7();
    let model = SpatialArm::<7>::from_description(&robot).unwrap();
    let (spec, _) = table(&robot);
    let mut values: Values = spec.start_values();
    let vr = |name: &str| spec.by_name(name).unwrap().value_reference;
    let q0 = SVector::<f64, 7>::from_column_slice(&[0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]);
    for k in 0..7 {
        values.set(vr(&format!("q_start[{}]", k + 1)), q0[k]);
    }
    values.set(vr("qm_start_static"), 1.0);
    values.set(vr("solver.rtol"), 1e-12);
    values.set(vr("solver.atol"), 1e-14);
    let mut plant = SpatialPlant::<7>::new();
    plant.initialize(&mut values, 0.0, &mut Vec::new()).unwrap();

    let mut law = HybridLaw::<7, 3, SpatialArm<7>>::with_model(model.clone());
    law.criterion = Criterion::MinimumAcceleration;
    law.mode = mode;
    // The default singular region, relative to the reach (R = 1.9 m: h < (R/3)³ = 0.25 m³),
    // stays below this arm's manipulability on the run: the exact pseudo-inverse.
    let tip0 = model.tip(&model.pose(&q0));
    let (normal, start_direction) = (Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0));
    let radius = 0.1;
    let path = Path::<3>::circle_3d(tip0 - start_direction * radius, &normal, radius, &start_direction, 1.0, 4.0, 1.0, TimingLaw::Nonic).unwrap();
    let (mut q_ld, mut dq_ld) = (q0, SVector::<f64, 7>::zeros());
    let h = 1e-3;
    let steps = 5000;
    let (mut max_error, mut error) = (0.0f64, 0.0);
    for k in 0..=steps {
        let t = k as f64 * h;
        let s = plant.state();
        let meas = ArmState { q: s.q, dq: s.dq, qm: s.qm, dqm: s.dqm };
        let xd = path.sample(t);
        let cmd = law.command(&meas, &q_ld, &dq_ld, &xd).expect("the law at a regular pose");
        error = cmd.e_x.norm();
        max_error = max_error.max(error);
        if k == steps {
            break;
        }
        for i in 0..7 {
            values.set(vr(&format!("tau[{}]", i + 1)), cmd.tau[i]);
        }
        let next = integrate_generator(&law, &q_ld, &dq_ld, &xd, h, 1, Some((cmd.ddq_ld, cmd.manipulability_ld))).unwrap();
        (q_ld, dq_ld) = (next.q_ld, next.dq_ld);
        plant.step(&mut values, t, h, &mut Vec::new()).unwrap();
    }
    let q = plant.state().q;
    let jac = model.jacobian(&model.pose(&q));
    let pinv = jac.transpose() * (jac * jac.transpose()).try_inverse().unwrap();
    let null_space = (nalgebra::SMatrix::<f64, 7, 7>::identity() - pinv * jac) * (q - q_ld);
    Run { max_error, final_error: error, final_null_space_error: null_space.norm() }
}

#[test]
fn the_hybrid_law_tracks_a_circle_in_space_on_an_elastic_seven_joint_arm() {
    let hybrid = run(Mode::Hybrid);
    let naive = run(Mode::Naive);
    println!(
        "hybrid: max |e_x| {:.2e} m, final {:.2e} m, null-space error {:.2e} rad; naive: max |e_x| {:.2e} m, null-space error {:.2e} rad",
        hybrid.max_error, hybrid.final_error, hybrid.final_null_space_error, naive.max_error, naive.final_null_space_error
    );
    // Measured: hybrid 7.9e-6 m, final 1.3e-6 m, null-space 2.2e-5 rad; naive null-space 1.3e-2 rad.
    assert!(hybrid.max_error < 1e-5 && hybrid.final_error < 1e-5, "hybrid tracking");
    assert!(hybrid.final_null_space_error < 1e-4, "hybrid self-motion");
    assert!(naive.final_null_space_error > 100.0 * hybrid.final_null_space_error, "the naive law's link-side drift (thesis ch. 5)");
}

/// On the spatial model the law's jets (q̇_md, q̈_md, q_l⁽³⁾, q̈_ld) agree with central
/// differences along the true trajectory of the continuous closed loop (plant + generator under
/// the law), with an error ∝ δ², as the planar law's do (src/control/hybrid.rs).
#[test]
fn the_jets_of_the_spatial_law_match_central_differences() {
    let errors = jet_errors(&arm7());
    println!("relative differences at δ = 2e-4 and 1e-4: {errors:?}");
    check_jet_errors(&errors);
}

/// The same on arm7 with joints 2, 4 and 6 rigid (their rotors on the links): the rigid joints'
/// torques are the link level's, so q_l⁽³⁾ carries their rate; q_md, q̇_md, q̈_md are 0 there.
#[test]
fn the_jets_of_the_spatial_law_match_central_differences_with_mixed_joints() {
    let mut robot = arm7();
    for i in [1, 3, 5] {
        robot.joints[i].drive = JointDrive { elastic: false, stiffness: 0.0, motor_inertia: 0.5, ..robot.joints[i].drive };
    }
    let errors = jet_errors(&robot);
    println!("mixed joints: relative differences at δ = 2e-4 and 1e-4: {errors:?}");
    check_jet_errors(&errors);
}

fn check_jet_errors(errors: &[[f64; 4]]) {
    for k in 0..4 {
        let ratio = errors[0][k] / errors[1][k];
        assert!(errors[1][k] < 1e-4, "quantity {k}: {errors:?}");
        assert!((3.0..5.0).contains(&ratio), "quantity {k}: error ratio {ratio} (δ² gives 4): {errors:?}");
    }
}

/// The relative differences between the jets and central differences at δ = 2e-4 and 1e-4:
/// q̇_md, q̈_md, q_l⁽³⁾, q̈_ld.
fn jet_errors(robot: &RobotDescription) -> Vec<[f64; 4]> {
    use flexarm::arm::fast::FrictionLaw;
    use flexarm::arm::spatial::aba;
    let model = SpatialArm::<7>::from_description(robot).unwrap();
    let mut law = HybridLaw::<7, 3, SpatialArm<7>>::with_model(model.clone());
    law.criterion = Criterion::JointRange { lambda: 0.2 };
    let q0 = SVector::<f64, 7>::from_column_slice(&[0.1, 0.6, -0.1, -1.2, 0.2, 0.9, 0.1]);
    let tip0 = model.tip(&model.pose(&q0));
    let path = Path::<3>::circle_3d(tip0 - Vector3::new(0.0, 0.0, 0.1), &Vector3::new(1.0, 0.0, 0.0), 0.1, &Vector3::new(0.0, 0.0, 1.0), 1.0, 4.0, 1.0, TimingLaw::Nonic).unwrap();
    let t0 = 1.5;
    let gravity = flexarm::arm::spatial::rnea::gravity_torques(&model, &q0);
    let wiggle = SVector::<f64, 7>::from_column_slice(&[0.03, -0.02, 0.05, 0.01, -0.04, 0.02, 0.03]);
    let mut s0 = ArmState { q: q0, dq: wiggle * 3.0, qm: q0 + gravity / 100.0 + wiggle * 0.1, dqm: wiggle * 2.0 };
    // A rigid joint's motor is its link.
    for i in (0..7).filter(|&i| !robot.joints[i].drive.elastic) {
        (s0.qm[i], s0.dqm[i]) = (s0.q[i], s0.dq[i]);
    }
    let (q_ld0, dq_ld0) = (q0 + wiggle * 0.05, wiggle * 2.5);
    type X = (ArmState<f64, 7>, SVector<f64, 7>, SVector<f64, 7>);
    let rhs = |t: f64, x: &X| -> X {
        let cmd = law.command(&x.0, &x.1, &x.2, &path.sample(t)).unwrap();
        let (ddq, ddqm) = aba::accelerations(&model, &x.0, &cmd.tau, &Vector3::zeros(), FrictionLaw::Smooth).unwrap();
        (ArmState { q: x.0.dq, dq: ddq, qm: x.0.dqm, dqm: ddqm }, x.2, cmd.ddq_ld)
    };
    let add = |x: &X, k: &X, h: f64| -> X {
        let s = ArmState { q: x.0.q + k.0.q * h, dq: x.0.dq + k.0.dq * h, qm: x.0.qm + k.0.qm * h, dqm: x.0.dqm + k.0.dqm * h };
        (s, x.1 + k.1 * h, x.2 + k.2 * h)
    };
    let advance = |x0: &X, dt: f64| -> X {
        flexarm::solver::rk4_on(x0, t0, dt, 100, &rhs, &add)
    };
    let x0: X = (s0, q_ld0, dq_ld0);
    let c0 = law.command(&x0.0, &x0.1, &x0.2, &path.sample(t0)).unwrap();
    let mut errors = Vec::new();
    for delta in [2e-4, 1e-4] {
        let (xp, xm) = (advance(&x0, delta), advance(&x0, -delta));
        let cp = law.command(&xp.0, &xp.1, &xp.2, &path.sample(t0 + delta)).unwrap();
        let cm = law.command(&xm.0, &xm.1, &xm.2, &path.sample(t0 - delta)).unwrap();
        let fd = |a: &SVector<f64, 7>, b: &SVector<f64, 7>| (a - b) / (2.0 * delta);
        errors.push([
            (fd(&cp.q_md, &cm.q_md) - c0.dq_md).amax() / c0.dq_md.amax(),
            (fd(&cp.dq_md, &cm.dq_md) - c0.d2q_md).amax() / c0.d2q_md.amax(),
            (fd(&cp.ddq_l, &cm.ddq_l) - c0.d3q_l).amax() / c0.d3q_l.amax(),
            (fd(&xp.2, &xm.2) - c0.ddq_ld).amax() / c0.ddq_ld.amax(),
        ]);
    }
    errors
}

/// The controllers' prediction of old inputs (`control::delay::predict_arm`) runs on the spatial
/// model too: across 10 ms it lands where the spatial plant does.
#[test]
fn the_prediction_of_old_inputs_runs_on_the_spatial_model() {
    let robot = arm7();
    let model = SpatialArm::<7>::from_description(&robot).unwrap();
    let (spec, _) = table(&robot);
    let mut values: Values = spec.start_values();
    let vr = |name: &str| spec.by_name(name).unwrap().value_reference;
    let tau = SVector::<f64, 7>::from_column_slice(&[2.0, -30.0, 1.0, 10.0, -0.5, 2.0, 0.1]);
    for k in 0..7 {
        values.set(vr(&format!("q_start[{}]", k + 1)), [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0][k]);
        values.set(vr(&format!("tau[{}]", k + 1)), tau[k]);
    }
    values.set(vr("solver.rtol"), 1e-12);
    values.set(vr("solver.atol"), 1e-14);
    let mut plant = SpatialPlant::<7>::new();
    plant.initialize(&mut values, 0.0, &mut Vec::new()).unwrap();
    let start = *plant.state();
    plant.step(&mut values, 0.0, 0.01, &mut Vec::new()).unwrap();
    let predicted = flexarm::control::delay::predict_arm(&model, &start, &tau, 0.01, 10).unwrap();
    let moved = (plant.state().q - start.q).amax();
    let error = (predicted.q - plant.state().q).amax().max((predicted.dqm - plant.state().dqm).amax());
    println!("10 ms: the joints moved {moved:.2e} rad, prediction off by {error:.1e}");
    assert!(moved > 1e-4 && error < 1e-9);
}
