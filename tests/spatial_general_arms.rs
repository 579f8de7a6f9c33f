//! S5-space's controller on other robots (issue 18, "general arms"): the spatial
//! HybridCartesianJoint unit with its `model.*` block set to the robot, the spatial FlexArm unit
//! with the same robot, the tip on S5-space's circle (radius 0.1 m in a vertical plane, 4 s,
//! ξ = −λq, λ = 0.2 s⁻²), under gravity from static equilibrium, torques held over h = 1 ms in a
//! Gauss–Seidel loop (inputs set, outputs read, then every unit stepped). Each tracks within
//! 2e-5 m: a 6-joint arm with every joint elastic and a 5-joint arm with mixed joints.
use flexarm::arm::spatial::{JointDescription, JointDrive, LinkInertia, RobotDescription, SpatialArm};
use flexarm::arm::task::TaskArm;
use flexarm::control::trajectory::Path;
use flexarm::math::timing::TimingLaw;
use flexarm::units::controller_model::Spatial;
use flexarm::units::hybrid::{HybridCartesianJoint, build_for};
use flexarm::units::spatial_plant::{SpatialPlant, table};
use flexarm::units::{ModelSpec, Unit, Values};
use nalgebra::{SVector, Vector3};

/// The thesis' soft drives (K = 100 N·m/rad, 1 kg·m² rotors), as arm7's.
const SOFT: JointDrive = JointDrive { elastic: true, stiffness: 100.0, damping: 0.0, motor_inertia: 1.0, viscous: 0.0, coulomb: 0.0 };

fn joint(i: usize, xyz: [f64; 3], axis: [f64; 3], mass: f64, com: [f64; 3], inertia: [f64; 6]) -> JointDescription {
    JointDescription {
        name: format!("joint{}", i + 1),
        link: format!("link{}", i + 1),
        origin_xyz: xyz,
        origin_rpy: [0.0; 3],
        axis,
        inertia: LinkInertia { mass, com, inertia },
        drive: SOFT,
    }
}

/// Drives ten times softer, on rotors ten times lighter (the same 10 rad/s), for the wrist: its
/// light links on the base's drives would ring at ~300 rad/s against the held torques.
const WRIST: JointDrive = JointDrive { stiffness: 10.0, motor_inertia: 0.1, ..SOFT };

fn robot(name: &str, joints: Vec<JointDescription>, tip_xyz: [f64; 3]) -> RobotDescription {
    RobotDescription {
        name: name.into(),
        base_link: "base".into(),
        tip_link: format!("link{}", joints.len()),
        joints,
        tip_xyz,
        tip_rpy: [0.0; 3],
        gravity: [0.0, 0.0, -9.81],
        coulomb_velocity: 1e-3,
    }
}

/// A 6-joint arm of a UR5's kinematic layout (shoulder pan z, shoulder lift, elbow and wrist 1
/// about y, wrist 2 about z, wrist 3 about y; upper arm 0.425 m, forearm 0.392 m), with assumed
/// lighter links (2.5, 2.5, 1.5, 0.8, 0.8, 0.3 kg) so that the soft drives hold it, the wrist on
/// [`WRIST`] drives: a position task of m = 3, r = 3. Measured with S5-space's settings (the
/// torque at mid-step): max |e_x| = 3.56e-6 m (1.45e-5 m with the torque of the step's start; on
/// the base's drives at the wrist too, 1.4e-4 m with that torque).
fn arm6() -> RobotDescription {
    let (z, y) = ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]);
    // A solid cylinder of radius 4 cm along the link's z.
    let rod = |mass: f64, length: f64| {
        let (across, along) = (mass * (3.0 * 0.04f64.powi(2) + length * length) / 12.0, mass * 0.04f64.powi(2) / 2.0);
        [across, 0.0, 0.0, across, 0.0, along]
    };
    robot(
        "arm6",
        vec![
            joint(0, [0.0, 0.0, 0.089], z, 2.5, [0.0, 0.0, 0.0], rod(2.5, 0.1)),
            joint(1, [0.0, 0.136, 0.0], y, 2.5, [0.0, 0.0, 0.2125], rod(2.5, 0.425)),
            joint(2, [0.0, -0.12, 0.425], y, 1.5, [0.0, 0.0, 0.196], rod(1.5, 0.392)),
            JointDescription { drive: WRIST, ..joint(3, [0.0, 0.0, 0.392], y, 0.8, [0.0, 0.093, 0.0], rod(0.8, 0.1)) },
            JointDescription { drive: WRIST, ..joint(4, [0.0, 0.093, 0.0], z, 0.8, [0.0, 0.0, 0.095], rod(0.8, 0.1)) },
            JointDescription { drive: WRIST, ..joint(5, [0.0, 0.0, 0.095], y, 0.3, [0.0, 0.04, 0.0], rod(0.3, 0.05)) },
        ],
        [0.0, 0.082, 0.0],
    )
}

/// A rigid drive: the motor on the link, its 0.5 kg·m² rotor added to the link's inertia.
const RIGID: JointDrive = JointDrive { elastic: false, stiffness: 0.0, damping: 0.0, motor_inertia: 0.5, viscous: 0.0, coulomb: 0.0 };

/// A 5-joint arm with mixed joints, of assumed proportions (no particular robot): base yaw
/// about z, shoulder and elbow pitch about y (upper arm 0.4 m, forearm 0.35 m), a forearm roll
/// about the forearm's z and a wrist pitch about y (0.1 m to the tip), links of 2.5, 2.5, 1.5,
/// 0.8 and 0.3 kg. Joints 1 (base yaw) and 4 (forearm roll) are rigid ([`RIGID`]): the law gives
/// them the link level's torque directly; the shoulder and elbow have the thesis' soft drives,
/// the wrist pitch [`WRIST`]'s. A position task of m = 3, r = 2.
///
/// Measured at h = 1 ms from the start below, 1.16e-7 m. With the torque of the step's start
/// instead of the mid-step one, a rigid joint's torque lags the law by h/2, and on a joint that
/// carries gravity (fast-changing T) against elastic neighbours that costs far more than on an
/// all-rigid or all-elastic arm: joints 1 and 4 rigid 9.7e-6 m, joints 2 and 4 (the shoulder)
/// 1.88e-4 m (1.88e-5 m at 0.1 ms: ∝ h), 3 and 4 (the elbow) 1.89e-4 m, 1 and 5 (the wrist pitch)
/// 4.7e-5 m; every joint elastic 1.2e-5 m, every joint rigid 3.9e-6 m. With the mid-step torque
/// the shoulder case tracks to 2.06e-6 m.
fn arm5_mixed() -> RobotDescription {
    let (z, y) = ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]);
    let rod = |mass: f64, length: f64| {
        let (across, along) = (mass * (3.0 * 0.04f64.powi(2) + length * length) / 12.0, mass * 0.04f64.powi(2) / 2.0);
        [across, 0.0, 0.0, across, 0.0, along]
    };
    robot(
        "arm5_mixed",
        vec![
            JointDescription { drive: RIGID, ..joint(0, [0.0, 0.0, 0.1], z, 2.5, [0.0, 0.0, 0.0], rod(2.5, 0.1)) },
            joint(1, [0.0, 0.1, 0.0], y, 2.5, [0.0, 0.0, 0.2], rod(2.5, 0.4)),
            joint(2, [0.0, -0.1, 0.4], y, 1.5, [0.0, 0.0, 0.175], rod(1.5, 0.35)),
            JointDescription { drive: RIGID, ..joint(3, [0.0, 0.0, 0.35], z, 0.8, [0.0, 0.0, 0.05], rod(0.8, 0.1)) },
            JointDescription { drive: WRIST, ..joint(4, [0.0, 0.0, 0.1], y, 0.3, [0.0, 0.0, 0.05], rod(0.3, 0.1)) },
        ],
        [0.0, 0.0, 0.1],
    )
}

fn vr(spec: &ModelSpec, name: &str) -> u32 {
    spec.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
}

/// Max |e_x| of S5-space's motion on `robot` from `q0`, and the run's smallest manipulability
/// against the controller's singular region.
fn s5_space_on<const N: usize>(robot: &RobotDescription, q0: [f64; N]) -> f64 {
    let model = SpatialArm::<N>::from_description(robot).unwrap();
    let q0 = SVector::<f64, N>::from(q0);
    let (plant_spec, _) = table(robot);
    let mut plant_values: Values = plant_spec.start_values();
    for k in 0..N {
        plant_values.set(vr(&plant_spec, &format!("q_start[{}]", k + 1)), q0[k]);
    }
    plant_values.set(vr(&plant_spec, "qm_start_static"), 1.0);
    plant_values.set(vr(&plant_spec, "solver.rtol"), 1e-11);
    plant_values.set(vr(&plant_spec, "solver.atol"), 1e-13);
    let mut plant = SpatialPlant::<N>::new();
    plant.initialize(&mut plant_values, 0.0, &mut Vec::new()).unwrap();

    // The controller's model is the robot: its table, built for it, starts at its numbers.
    let (ctrl_spec, _) = build_for::<3, Spatial>(N, Some(robot));
    let mut ctrl_values: Values = ctrl_spec.start_values();
    // S5-space's settings (examples/scenarios/s5_space.toml).
    for (name, value) in [("mode", 1.0), ("criterion", 2.0), ("lambda", 0.3), ("torque_hold", 1.0)] {
        ctrl_values.set(vr(&ctrl_spec, name), value);
    }
    let tip0 = model.tip(&model.pose(&q0));
    let (normal, up, radius) = (Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.1);
    let path = Path::<3>::circle_3d(tip0 - up * radius, &normal, radius, &up, 1.0, 4.0, 1.0, TimingLaw::Nonic).unwrap();
    let measured = ["q", "dq", "qm", "dqm"];
    let reference = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
    let inputs: Vec<u32> = measured
        .iter()
        .flat_map(|s| (1..=N).map(move |i| format!("{s}[{i}]")))
        .chain(reference.iter().flat_map(|s| (1..=3).map(move |k| format!("{s}[{k}]"))))
        .map(|name| vr(&ctrl_spec, &name))
        .collect();
    let plant_outputs: Vec<u32> = measured.iter().flat_map(|s| (1..=N).map(move |i| format!("{s}[{i}]"))).map(|name| vr(&plant_spec, &name)).collect();
    let tau: Vec<u32> = (1..=N).map(|i| vr(&ctrl_spec, &format!("tau[{i}]"))).collect();
    let plant_tau: Vec<u32> = (1..=N).map(|i| vr(&plant_spec, &format!("tau[{i}]"))).collect();
    let plant_tip: Vec<u32> = (1..=3).map(|k| vr(&plant_spec, &format!("tip[{k}]"))).collect();
    let set_inputs = |ctrl_values: &mut Values, plant_values: &Values, t: f64| {
        let jet = path.sample(t);
        for (j, &vr) in plant_outputs.iter().enumerate() {
            ctrl_values.set(inputs[j], plant_values.get(vr));
        }
        for d in 0..5 {
            for k in 0..3 {
                ctrl_values.set(inputs[4 * N + 3 * d + k], jet[d][k]);
            }
        }
    };
    set_inputs(&mut ctrl_values, &plant_values, 0.0);
    let mut ctrl = HybridCartesianJoint::<N, 3, SpatialArm<N>>::new();
    let mut log = Vec::new();
    ctrl.initialize(&mut ctrl_values, 0.0, &mut log).unwrap();
    let h = 1e-3;
    let mut max_error = 0.0f64;
    for k in 0..6000 {
        let t = k as f64 * h;
        let xd = path.sample(t)[0];
        let tip = Vector3::from_fn(|i, _| plant_values.get(plant_tip[i]));
        max_error = max_error.max((xd - tip).norm());
        for (i, &vr) in tau.iter().enumerate() {
            plant_values.set(plant_tau[i], ctrl_values.get(vr));
        }
        plant.step(&mut plant_values, t, h, &mut log).unwrap();
        ctrl.step(&mut ctrl_values, t, h, &mut log).unwrap();
        set_inputs(&mut ctrl_values, &plant_values, t + h);
        ctrl.inputs_set(&inputs);
        ctrl.update_outputs(&mut ctrl_values, t + h, &mut log).unwrap();
    }
    assert!(log.iter().all(|entry| entry.category != "logStatusWarning"), "{log:?}");
    max_error
}

#[test]
fn a_six_joint_arm_tracks_s5_spaces_circle() {
    let error = s5_space_on::<6>(&arm6(), [-0.2, -0.5, -1.2, 0.3, 1.8, 0.9]);
    println!("arm6: max |e_x| {error:.3e} m");
    assert!(error <= 2e-5, "max |e_x| = {error:e}");
}

/// The start is the joint-range optimum of its self-motion manifold (N q0 = 0, found by
/// descending ½|q|² along N): ξ = −λq then has no null-space part at t = 0, so the law's start
/// agrees with the static equilibrium. From a pose where it has one ([0.3, 0.5, 1.2, 0.4, 0.9]),
/// the rigid joints take the self-motion acceleration N ξ at once while the springs lag, which
/// with every joint elastic lies in the null space but here moves the tip: 8.9e-5 m (1.7e-5 m
/// at h = 0.1 ms, a transient of the continuous law).
#[test]
fn a_five_joint_arm_with_mixed_joints_tracks_s5_spaces_circle() {
    let robot = arm5_mixed();
    let q0 = [0.348692, 0.419410, 1.366285, 0.014469, 0.312906];
    let model = SpatialArm::<5>::from_description(&robot).unwrap();
    let jac = model.jacobian(&model.pose(&SVector::<f64, 5>::from(q0)));
    let h: f64 = (jac * jac.transpose()).determinant().sqrt();
    println!("arm5 (joints 1, 4 rigid): h^(1/3) = {:.3} m at the start, singular region below R/3 = {:.3} m", h.cbrt(), model.reach() / 3.0);
    let error = s5_space_on::<5>(&robot, q0);
    println!("arm5 (joints 1, 4 rigid): max |e_x| {error:.3e} m");
    assert!(error <= 2e-5, "max |e_x| = {error:e}");
}
