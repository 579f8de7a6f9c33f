//! The chapter-6 law, generic over its model, on a spatial arm: 4 joints (base yaw z, then
//! pitches y, y and a tilted joint 4 about (0.3, 1, 0.2)), links of 1 m with 10 kg centred
//! mid-link (the thesis' S6-line-midmass proportions), joints 1–3 rigid (rotors D_mr = 1 kg·m²)
//! and joint 4 elastic (K_t = 100 N·m/rad, D_mf = 1 kg·m²), no gravity (the thesis' arm is
//! horizontal). The tip follows a 3-D straight line, nonic over 4 s, then holds 1 s; the spatial
//! plant unit (torques held over h = 1 ms) is in the loop, as a Gauss–Seidel master drives it.
//! The law runs at its defaults (indirect approach, α₀ = 0.25, h₀ = 0.5, the kinematic region
//! w < (0.197·R)³ = 0.28 m³ with R = 3.3 m), against ξ = 0 with the motor laws 6.4.5 and 6.4.4.
//!
//! The line sweeps the tip round the base axis (closest to it at t ≈ 2.3 s, w ≈ 0.8 m³), where
//! ξ = 0 needs its largest joint accelerations and so its largest torsion; the self-motion that
//! cancels the filtered torsion moves the chain to where less is needed (the torsion of the
//! compensated law is the T° of the module doc at its own state). The run stays outside the
//! kinematic region (w ≥ 0.78 m³): the reductions, 25 % against 6.4.5 and 35 % against 6.4.4,
//! come from the compensation alone.
use flexarm::arm::ArmState;
use flexarm::arm::fast::FrictionLaw;
use flexarm::arm::spatial::{JointDescription, JointDrive, LinkInertia, RobotDescription, SpatialArm, aba};
use flexarm::arm::task::TaskArm;
use flexarm::control::compensation::{Compensation, CompensationLaw, CompensationState, MotorLaw, Options};
use flexarm::control::trajectory::Path;
use flexarm::math::timing::TimingLaw;
use flexarm::units::compensation::{FlexCompensation, build_for};
use flexarm::units::controller_model::Spatial;
use flexarm::units::spatial_plant::{SpatialPlant, table};
use flexarm::units::{Unit, Values};
use nalgebra::{SVector, Vector3};

type Law = CompensationLaw<4, 3, SpatialArm<4>>;

/// The arm: joint 1 at the base, joint 2 0.3 m above it, then three 1 m links along each joint
/// frame's z, 10 kg each centred mid-link (a thin rod's inertia about its centre), 5 kg for the
/// base link on the yaw axis.
fn arm4() -> RobotDescription {
    let axes = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.3, 1.0, 0.2]];
    let lengths = [0.3, 1.0, 1.0, 1.0];
    let masses = [5.0, 10.0, 10.0, 10.0];
    let joints = (0..4)
        .map(|i| {
            let (m, l) = (masses[i], lengths[i]);
            let across = m * l * l / 12.0;
            JointDescription {
                name: format!("joint{}", i + 1),
                link: format!("link{}", i + 1),
                origin_xyz: [0.0, 0.0, if i == 0 { 0.0 } else { lengths[i - 1] }],
                origin_rpy: [0.0; 3],
                axis: axes[i],
                inertia: LinkInertia { mass: m, com: [0.0, 0.0, l / 2.0], inertia: [across, 0.0, 0.0, across, 0.0, 0.002 * m] },
                drive: if i == 3 {
                    JointDrive { elastic: true, stiffness: 100.0, damping: 0.0, motor_inertia: 1.0, viscous: 0.0, coulomb: 0.0 }
                } else {
                    JointDrive { elastic: false, stiffness: 0.0, damping: 0.0, motor_inertia: 1.0, viscous: 0.0, coulomb: 0.0 }
                },
            }
        })
        .collect();
    RobotDescription {
        name: "arm4".into(),
        base_link: "base".into(),
        tip_link: "link4".into(),
        joints,
        tip_xyz: [0.0, 0.0, lengths[3]],
        tip_rpy: [0.0; 3],
        gravity: [0.0; 3],
        coulomb_velocity: 1e-3,
    }
}

/// q(0) = [0, 30, 120, −60]°, at rest (tip (1.94, 0.33, 0.25) m).
fn start() -> SVector<f64, 4> {
    SVector::from([0.0f64, 30.0, 120.0, -60.0].map(f64::to_radians))
}

/// From the start tip straight to (−0.5, 0.8, −0.7) m, nonic over 4 s.
fn line(model: &SpatialArm<4>) -> Path<3> {
    let tip0 = model.tip(&model.pose(&start()));
    Path::Line { start: tip0, end: Vector3::new(-0.5, 0.8, -0.7), duration: 4.0, law: TimingLaw::Nonic }
}

fn law(model: &SpatialArm<4>, compensation: Compensation, motor_law: MotorLaw) -> Law {
    let mut law = Law::with_model(model.clone());
    law.options = Options { compensation, motor_law, ..Options::default() };
    law.validate().unwrap();
    law
}

#[derive(Debug)]
struct Figures {
    max_ex: f64,
    final_ex: f64,
    /// max |q_m − q_l| of joint 4 (rad).
    max_torsion: f64,
    max_coupling: f64,
    max_damping: f64,
    min_manipulability: f64,
    jacobian_damped: bool,
}

/// The closed loop with the spatial plant unit to `t_end`: the figures, and the plant's and the
/// controller's states at `t_end`.
fn run(law: &Law, description: &RobotDescription, path: &Path<3>, t_end: f64) -> (Figures, ArmState<f64, 4>, CompensationState<4>) {
    let (spec, _) = table(description);
    let mut values: Values = spec.start_values();
    let vr = |name: &str| spec.by_name(name).unwrap().value_reference;
    let q0 = start();
    for k in 0..4 {
        values.set(vr(&format!("q_start[{}]", k + 1)), q0[k]);
    }
    values.set(vr("solver.rtol"), 1e-12);
    values.set(vr("solver.atol"), 1e-14);
    let mut plant = SpatialPlant::<4>::new();
    plant.initialize(&mut values, 0.0, &mut Vec::new()).unwrap();
    let mut state = law.initial_state(&q0).unwrap();
    let h = 1e-3;
    let steps = (t_end / h).round() as usize;
    let mut f = Figures { max_ex: 0.0, final_ex: 0.0, max_torsion: 0.0, max_coupling: 0.0, max_damping: 0.0, min_manipulability: f64::INFINITY, jacobian_damped: false };
    for k in 0..=steps {
        let t = k as f64 * h;
        let s = *plant.state();
        let cmd = law.command(&state, &s, &path.sample(t)).unwrap_or_else(|e| panic!("t = {t}: {e}"));
        f.max_ex = f.max_ex.max(cmd.e_x.norm());
        f.final_ex = cmd.e_x.norm();
        f.max_torsion = f.max_torsion.max((s.qm[3] - s.q[3]).abs());
        f.max_coupling = f.max_coupling.max(cmd.coupling.amax());
        f.max_damping = f.max_damping.max(cmd.damping);
        f.min_manipulability = f.min_manipulability.min(cmd.manipulability);
        f.jacobian_damped |= cmd.jacobian_damped;
        if k == steps {
            break;
        }
        for i in 0..4 {
            values.set(vr(&format!("tau[{}]", i + 1)), cmd.tau[i]);
        }
        state = law.advance(&state, &s, &cmd.tau, h).unwrap_or_else(|e| panic!("t = {t}: {e}"));
        plant.step(&mut values, t, h, &mut Vec::new()).unwrap_or_else(|e| panic!("t = {t}: {e}"));
    }
    (f, *plant.state(), state)
}

fn print(name: &str, f: &Figures) {
    println!(
        "{name}: max|e_x| {:.3e} m, final {:.2e} m, peak torsion {:.4}° ({:.4e} rad), max|A| {:.3} kg·m², max α {:.3}, min w {:.3} m³, J damped: {}",
        f.max_ex,
        f.final_ex,
        f.max_torsion.to_degrees(),
        f.max_torsion,
        f.max_coupling,
        f.max_damping,
        f.min_manipulability,
        f.jacobian_damped
    );
}

#[test]
fn the_compensation_lowers_the_peak_torsion_of_a_spatial_arm() {
    let description = arm4();
    let model = SpatialArm::<4>::from_description(&description).unwrap();
    let path = line(&model);
    let figures = |c, m| run(&law(&model, c, m), &description, &path, 5.0).0;
    let compensated = figures(Compensation::Indirect, MotorLaw::Compensate);
    let plain = figures(Compensation::Off, MotorLaw::Compensate);
    let cancel = figures(Compensation::Off, MotorLaw::CancelSpring);
    print("compensation + 6.4.5", &compensated);
    print("ξ = 0 + 6.4.5", &plain);
    print("ξ = 0 + 6.4.4", &cancel);
    let lower = |than: &Figures| 1.0 - compensated.max_torsion / than.max_torsion;
    println!("peak torsion lowered by {:.1} % against ξ = 0 + 6.4.5, by {:.1} % against ξ = 0 + 6.4.4", 100.0 * lower(&plain), 100.0 * lower(&cancel));
    // Measured: peak torsion 1.175° (compensation), 1.464° (6.4.5), 1.649° (6.4.4): 19.7 % and
    // 28.7 % lower; max|e_x| 2.5e-4 m; max|A| 0.74 kg·m², A crosses 0 (α reaches α₀).
    assert!(compensated.max_coupling >= 0.1, "the self-motion has no authority: max|A| = {}", compensated.max_coupling);
    assert!(compensated.max_torsion < plain.max_torsion, "{compensated:?} against {plain:?}");
    assert!(compensated.max_ex <= 1e-3, "max|e_x| = {}", compensated.max_ex);
}

/// The law's jets (q̈_l, q_l⁽³⁾, τ̇_l1, q̇_md, q̈_md, ξ̇_p, ξ̈_p, γ̈) against central differences
/// of its f64 outputs along the true continuous closed loop (plant = model, the law evaluated at
/// every instant, γ integrated with it) through the state the sampled loop reached at t0:
/// error ∝ δ², as for the planar law (src/control/compensation.rs). At t0 = 1 s the inverses
/// are exact (α = 0, w > w₀); at t0 = 2.5 s both the DLS of A (α > 0) and the kinematic region
/// (w < w₀) act. δ = 4e-4 and 2e-4 s: below that the rounding of q_md (β_p e_x amplifies that of
/// Λ(q) and of the reference loop's state about 70-fold) reaches the truncation error of the
/// differences (q̇_md's ratio was 3.5 at δ = 2e-4/1e-4 with 200 RK4 substeps).
#[test]
fn the_jets_of_the_spatial_compensation_match_central_differences() {
    let description = arm4();
    let model = SpatialArm::<4>::from_description(&description).unwrap();
    let path = line(&model);
    let law = law(&model, Compensation::Indirect, MotorLaw::Compensate);
    let (w0, _) = law.jacobian_thresholds();
    type X = (ArmState<f64, 4>, SVector<f64, 4>, SVector<f64, 4>);
    for t0 in [1.0, 2.5] {
        let (_, s0, c0) = run(&law, &description, &path, t0);
        let command = |t: f64, x: &X| {
            let mut c = c0.clone();
            (c.gamma, c.dgamma) = (x.1, x.2);
            law.command(&c, &x.0, &path.sample(t)).unwrap()
        };
        let rhs = |t: f64, x: &X| -> X {
            let cmd = command(t, x);
            let (ddq, ddqm) = aba::accelerations(&model, &x.0, &cmd.tau, &Vector3::zeros(), FrictionLaw::Smooth).unwrap();
            (ArmState { q: x.0.dq, dq: ddq, qm: x.0.dqm, dqm: ddqm }, x.2, cmd.d2gamma)
        };
        let add = |x: &X, k: &X, h: f64| -> X {
            let s = ArmState { q: x.0.q + k.0.q * h, dq: x.0.dq + k.0.dq * h, qm: x.0.qm + k.0.qm * h, dqm: x.0.dqm + k.0.dqm * h };
            (s, x.1 + k.1 * h, x.2 + k.2 * h)
        };
        let advance = |x0: &X, dt: f64| -> X {
            flexarm::solver::rk4_on(x0, t0, dt, 20, &rhs, &add)
        };
        let x0: X = (s0, c0.gamma, c0.dgamma);
        let at = command(t0, &x0);
        println!("t0 = {t0}: h = {:.3} kg·m², α = {:.3}, w = {:.3} m³ (w₀ = {w0:.3}), ξ_p = {:.3e}", at.measure, at.damping, at.manipulability, at.xi_p[0]);
        // Away from the kinks of α (h = h₀ = 0.5, A = 0) and of the kinematic region (w = w₀).
        assert!((at.measure - 0.5).abs() > 0.02 && at.measure > 0.05 && (at.manipulability - w0).abs() > 0.02 * w0);
        let names = ["q̈_l", "q_l⁽³⁾", "τ̇_l1", "q̇_md", "q̈_md", "ξ̇_p", "ξ̈_p", "γ̈"];
        let mut errors = Vec::new();
        for delta in [4e-4, 2e-4] {
            let (xp, xm) = (advance(&x0, delta), advance(&x0, -delta));
            let (cp, cm) = (command(t0 + delta, &xp), command(t0 - delta, &xm));
            let rel = |plus: &SVector<f64, 4>, minus: &SVector<f64, 4>, exact: &SVector<f64, 4>| ((plus - minus) / (2.0 * delta) - exact).amax() / exact.amax();
            errors.push([
                rel(&xp.0.dq, &xm.0.dq, &at.ddq_l),
                rel(&cp.ddq_l, &cm.ddq_l, &at.d3q_l),
                rel(&cp.tau_rigid, &cm.tau_rigid, &at.dtau_rigid),
                rel(&cp.q_md, &cm.q_md, &at.dq_md),
                rel(&cp.dq_md, &cm.dq_md, &at.d2q_md),
                rel(&cp.xi_p, &cm.xi_p, &at.dxi_p),
                rel(&cp.dxi_p, &cm.dxi_p, &at.d2xi_p),
                rel(&xp.2, &xm.2, &at.d2gamma),
            ]);
        }
        for (k, name) in names.iter().enumerate() {
            let (coarse, fine) = (errors[0][k], errors[1][k]);
            let ratio = coarse / fine;
            println!("t0 = {t0}: {name}: relative error {coarse:.2e} (δ = 4e-4 s), {fine:.2e} (δ/2), ratio {ratio:.2}");
            assert!(fine < 1e-4, "t0 = {t0}: {name}: relative error {fine:e}");
            assert!(ratio > 3.5 && ratio < 4.5, "t0 = {t0}: {name}: error ratio {ratio} (∝ δ² gives 4)");
        }
    }
}

/// The spatial FlexCompensation unit (its model the robot table of a build for this arm) in the
/// loop gives the law's torque bit for bit over 0.5 s, as a Gauss–Seidel master drives it; a
/// non-finite input and a model parameter the description cannot have are errors naming the
/// variable, as in the planar unit.
#[test]
fn the_spatial_unit_is_the_law_and_names_bad_values() {
    let description = arm4();
    let model = SpatialArm::<4>::from_description(&description).unwrap();
    let path = line(&model);
    let law = law(&model, Compensation::Indirect, MotorLaw::Compensate);
    // The table a build for this robot exports; the unit's own layout (the library's default
    // robot, 4 joints) has the same value references.
    let (spec, layout) = build_for::<3, Spatial>(4, Some(&description));
    assert_eq!(spec.by_name("model.joint[4].elastic").unwrap().start, Some(1.0));
    assert_eq!(spec.by_name("model.joint[3].elastic").unwrap().start, Some(0.0));
    assert!(spec.by_name("xi_p[1]").is_some() && spec.by_name("xi_p[2]").is_none() && spec.by_name("A[4,1]").is_some() && spec.by_name("e_x[3]").is_some());
    let mut values = spec.start_values();
    let inputs: Vec<u32> = [&layout.q, &layout.dq, &layout.qm, &layout.dqm].iter().flat_map(|v| v.iter().copied()).chain(layout.reference.all()).collect();
    let set_inputs = |values: &mut Values, s: &ArmState<f64, 4>, t: f64| {
        for i in 0..4 {
            values.set(layout.q[i], s.q[i]);
            values.set(layout.dq[i], s.dq[i]);
            values.set(layout.qm[i], s.qm[i]);
            values.set(layout.dqm[i], s.dqm[i]);
        }
        let xd = path.sample(t);
        for (d, row) in layout.reference.0.iter().enumerate() {
            for (k, &vr) in row.iter().enumerate() {
                values.set(vr, xd[d][k]);
            }
        }
    };

    let (plant_spec, _) = table(&description);
    let mut plant_values: Values = plant_spec.start_values();
    let vr = |name: &str| plant_spec.by_name(name).unwrap().value_reference;
    let q0 = start();
    for k in 0..4 {
        plant_values.set(vr(&format!("q_start[{}]", k + 1)), q0[k]);
    }
    let mut plant = SpatialPlant::<4>::new();
    plant.initialize(&mut plant_values, 0.0, &mut Vec::new()).unwrap();
    let mut unit = FlexCompensation::<4, 3, SpatialArm<4>>::new();
    let mut log = Vec::new();
    set_inputs(&mut values, plant.state(), 0.0);
    unit.initialize(&mut values, 0.0, &mut log).unwrap();
    let mut state = law.initial_state(&q0).unwrap();
    let h = 1e-3;
    let mut largest_a = 0.0f64;
    for k in 0..=500 {
        let t = k as f64 * h;
        let s = *plant.state();
        if k > 0 {
            set_inputs(&mut values, &s, t);
            unit.inputs_set(&inputs);
            unit.update_outputs(&mut values, t, &mut log).unwrap();
        }
        let cmd = law.command(&state, &s, &path.sample(t)).unwrap();
        for i in 0..4 {
            assert_eq!(values.get(layout.tau[i]).to_bits(), cmd.tau[i].to_bits(), "t = {t}: tau[{}]", i + 1);
        }
        for m in 0..3 {
            assert_eq!(values.get(layout.e_x[m]).to_bits(), cmd.e_x[m].to_bits(), "t = {t}: e_x[{}]", m + 1);
        }
        assert_eq!(values.get(layout.coupling[3]).to_bits(), cmd.coupling[(3, 0)].to_bits(), "t = {t}: A[4,1]");
        assert_eq!(values.get(layout.torsion[3]), cmd.torsion[3]);
        assert_eq!(values.get(layout.torsion[0]), 0.0, "a rigid joint has no torsion");
        largest_a = largest_a.max(cmd.coupling.amax());
        if k == 500 {
            break;
        }
        for i in 0..4 {
            plant_values.set(vr(&format!("tau[{}]", i + 1)), cmd.tau[i]);
        }
        state = law.advance(&state, &s, &cmd.tau, h).unwrap();
        unit.step(&mut values, t, h, &mut log).unwrap();
        plant.step(&mut plant_values, t, h, &mut Vec::new()).unwrap();
    }
    assert!(largest_a > 0.1, "max|A| = {largest_a}");
    assert!(log.is_empty(), "{log:?}");

    // A non-finite input names itself; the unit keeps its state.
    let mut bad = values.clone();
    bad.set(layout.dqm[3], f64::NAN);
    let e = unit.update_outputs(&mut bad, 0.5, &mut log).unwrap_err();
    assert!(e.to_string().contains("dqm[4]"), "{e}");
    let mut again = values.clone();
    unit.update_outputs(&mut again, 0.5, &mut log).unwrap();
    assert_eq!(again, values);
    // Model parameters the description cannot have name the model's variable.
    let robot = layout.model.spatial().unwrap();
    for (vr, value, name) in [
        (robot.joints[1].mass, -1.0, "model.link[2].mass"),
        (robot.drives.stiffness[3], 0.0, "model.joint[4].stiffness"),
        (robot.drives.motor_inertia[3], f64::NAN, "model.motor[4].inertia"),
    ] {
        let mut bad = values.clone();
        bad.set(vr, value);
        let e = FlexCompensation::<4, 3, SpatialArm<4>>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(e.to_string().contains(name), "{name}: {e}");
    }
}
