//! The chapter-4 law, generic over its model, on a spatial arm: a rigid 7-joint arm of the
//! Panda's proportions under gravity (the law compensates it) strikes a horizontal table at
//! 0.5 m/s along its normal, the spatial plant unit (compliant plane, event-located contact,
//! torques held over h) in the loop as a Gauss–Seidel master drives it. Mirrors the planar S4
//! scenario (examples/scenarios/s4_impact.toml, examples/s4_impact.py, tests/python/test_ch4.py):
//! the same gains (K = 1000 N/m on the task rows, 28.1 on each z row), the same figures (the
//! first impact's peak from the plant's in-step maximum, the approach speed and L at the
//! sample before contact, v_n·√(k·L)), the same ρ baselines, and the law's exact derivatives
//! against central differences along the closed loop.
//!
//! Chosen while writing it: the self-motion manifold of a tip position is 4-dimensional here and
//! L varies over it by tens of per cent only near its minima; z = N_e ∂L/∂q → 0 steers to the
//! nearest stationary point of the chart, so a start far from a minimum (the Panda's "ready"
//! pose, L = 6.0 kg, where L is indefinite on the self-motion) runs through singular J_a and
//! diverges. The start below lies in a minimum's basin. The tool point is 6 cm off the flange
//! axis: on the axis, joint 7 turns the hand about it without moving the tip, L hardly depends
//! on it, and σ_min(J_a) sinks into the damped region while the wrist drifts.
use flexarm::arm::ArmState;
use flexarm::arm::fast::FrictionLaw;
use flexarm::arm::spatial::{JointDescription, JointDrive, LinkInertia, RobotDescription, SpatialArm, aba};
use flexarm::arm::task::TaskArm;
use flexarm::control::impact::{ImpactLaw, ImpactState};
use flexarm::math::timing::TimingLaw;
use flexarm::units::spatial_plant::{SpatialPlant, table};
use flexarm::units::{ModelSpec, Unit, Values};
use nalgebra::{SMatrix, SVector, Vector3};
use std::f64::consts::FRAC_PI_2;

type Law = ImpactLaw<7, 3, SpatialArm<7>>;

/// The Panda's joint placements, axes and link inertias (example-robot-data's panda.urdf), all
/// joints rigid with its robot file's assumed rotor inertias (0.5 kg·m² for the four large drives,
/// 0.2 for the small ones: in D), link 7 and the hand (0.73 kg) merged approximately, the tool
/// point 0.2104 m along the flange axis (the hand's TCP) and 0.06 m off it.
fn panda_like() -> RobotDescription {
    let placements: [([f64; 3], [f64; 3]); 7] = [
        ([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
        ([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
        ([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    ];
    let links: [(f64, [f64; 3], [f64; 6]); 7] = [
        (4.970684, [0.003875, 0.002081, -0.04762], [0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117]),
        (0.646926, [-0.003141, -0.02872, 0.003495], [0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995]),
        (3.228604, [0.027518, 0.039252, -0.066502], [0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083]),
        (3.587895, [-0.05317, 0.104419, 0.027454], [0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323]),
        (1.225946, [-0.011953, 0.041065, -0.038437], [0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627]),
        (1.666555, [0.060149, -0.014117, -0.010517], [0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433]),
        (1.465522, [0.0017, 0.0014, 0.0992], [0.0200, -0.000428, -0.001196, 0.0180, -0.000741, 0.0065]),
    ];
    let rotor = [0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2];
    let joints = (0..7)
        .map(|i| JointDescription {
            name: format!("joint{}", i + 1),
            link: format!("link{}", i + 1),
            origin_xyz: placements[i].0,
            origin_rpy: placements[i].1,
            axis: [0.0, 0.0, 1.0],
            inertia: LinkInertia { mass: links[i].0, com: links[i].1, inertia: links[i].2 },
            drive: JointDrive { motor_inertia: rotor[i], ..JointDrive::RIGID },
        })
        .collect();
    RobotDescription {
        name: "panda_like".into(),
        base_link: "base".into(),
        tip_link: "link7".into(),
        joints,
        tip_xyz: [0.06, 0.0, 0.2104],
        tip_rpy: [0.0; 3],
        gravity: [0.0, 0.0, -9.81],
        coulomb_velocity: 1e-3,
    }
}

/// The start, at rest: the tip at (0.50, −0.03, 0.61), L = 2.36 kg. Found by projected gradient
/// descent of L over the self-motion (a minimum of 2.26 kg for this tip) and a step back along
/// it; over the 0.15 m drop to the table the minimum falls to 2.19 kg.
const START: [f64; 7] = [0.23, -0.81, -0.21, -2.5, 0.06, 2.59, 0.45];
/// The reference holds the start tip for `HOLD`, then descends along −n, its speed ramped up
/// (nonic) over `RAMP` to `SPEED`, and goes on through the table, as the planar S4 circle does
/// through the floor.
const HOLD: f64 = 0.5;
const RAMP: f64 = 0.4;
const SPEED: f64 = 0.5;
/// The table is this far below the start tip: the reference meets it at HOLD + RAMP + 0.1 s = 1 s.
const DROP: f64 = 0.15;
const NORMAL: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);

fn reference(start: Vector3<f64>) -> impl Fn(f64) -> [Vector3<f64>; 3] {
    move |t: f64| {
        let depth = SPEED * RAMP * TimingLaw::Nonic.integral((t - HOLD) / RAMP);
        let s = TimingLaw::Nonic.profile(t - HOLD, RAMP);
        [start - NORMAL * depth, -NORMAL * (SPEED * s[0]), -NORMAL * (SPEED * s[1])]
    }
}

fn start() -> SVector<f64, 7> {
    SVector::from_column_slice(&START)
}

/// One strike and its figures.
#[derive(Debug)]
struct Strike {
    /// Largest contact force of the first impact (the plant's in-step maximum, from the step
    /// that touches through the one that separates).
    peak: f64,
    /// −n·ṗ and L at the sample before contact; L at the start.
    speed: f64,
    impulse_mass: f64,
    start_impulse_mass: f64,
    contact_time: f64,
    contact_angle: f64,
    /// Largest change of the null rows N_e between two calls (Frobenius norm), over the run.
    largest_null_row_step: f64,
    damped_steps: usize,
}

impl Strike {
    /// An undamped mass L meeting a spring k at speed v: F = v·√(k·L).
    fn estimate(&self, stiffness: f64) -> f64 {
        self.speed * (stiffness * self.impulse_mass).sqrt()
    }
}

fn vr(spec: &ModelSpec, name: &str) -> u32 {
    spec.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
}

fn strike(rho: f64, scale_with_rho: bool, stiffness: f64, h: f64) -> Strike {
    let robot = panda_like();
    let model = SpatialArm::<7>::from_description(&robot).unwrap();
    let q0 = start();
    let tip0 = model.tip(&model.pose(&q0));
    let (spec, _) = table(&robot);
    let mut values: Values = spec.start_values();
    for k in 0..7 {
        values.set(vr(&spec, &format!("q_start[{}]", k + 1)), q0[k]);
    }
    let table_point = tip0 - NORMAL * DROP;
    for k in 0..3 {
        values.set(vr(&spec, &format!("surface.point[{}]", k + 1)), table_point[k]);
        values.set(vr(&spec, &format!("surface.normal[{}]", k + 1)), NORMAL[k]);
    }
    for (name, value) in [("surface.enabled", 1.0), ("surface.stiffness", stiffness), ("surface.damping", 0.2), ("solver.rtol", 1e-10), ("solver.atol", 1e-12)] {
        values.set(vr(&spec, name), value);
    }
    let tau_vr: Vec<u32> = (1..=7).map(|k| vr(&spec, &format!("tau[{k}]"))).collect();
    let force_vr: Vec<u32> = (1..=3).map(|k| vr(&spec, &format!("contact_force[{k}]"))).collect();
    let (peak_vr, depth_vr, speed_vr) = (vr(&spec, "peak_contact_force"), vr(&spec, "penetration"), vr(&spec, "tip_velocity[3]"));
    let mut plant = SpatialPlant::<7>::new();
    plant.initialize(&mut values, 0.0, &mut Vec::new()).unwrap();

    let mut law = Law::with_model(model, NORMAL);
    law.gains.rho = rho;
    law.gains.scale_with_rho = scale_with_rho;
    let xd = reference(tip0);
    let mut state = ImpactState::default();
    let (mut start_impulse_mass, mut before) = (f64::NAN, (f64::NAN, f64::NAN, f64::NAN));
    let (mut contact, mut peak) = (None::<f64>, 0.0f64);
    let (mut largest_null_row_step, mut damped_steps) = (0.0f64, 0);
    let steps = ((HOLD + RAMP + 0.1 + 0.15) / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let s = *plant.state();
        let force = Vector3::from_fn(|i, _| values.get(force_vr[i]));
        let cmd = law.command(&state, &s.q, &s.dq, &force, &xd(t)).unwrap_or_else(|e| panic!("ρ = {rho}, t = {t}: {e}"));
        if k == 0 {
            start_impulse_mass = cmd.impulse_mass;
        }
        if let (Some(previous), Some(next)) = (state.null_rows, cmd.state.null_rows) {
            largest_null_row_step = largest_null_row_step.max((next - previous).norm());
        }
        damped_steps += usize::from(cmd.damped);
        state = cmd.state;
        if contact.is_none() {
            before = (-values.get(speed_vr), cmd.impulse_mass, cmd.contact_angle);
        }
        for (&vr, &tau) in tau_vr.iter().zip(cmd.tau.iter()) {
            values.set(vr, tau);
        }
        plant.step(&mut values, t, h, &mut Vec::new()).unwrap_or_else(|e| panic!("ρ = {rho}, t = {t}: {e}"));
        let inside = values.get(depth_vr) > 0.0;
        if contact.is_none() && inside {
            contact = Some(t + h);
        }
        if contact.is_some() {
            peak = peak.max(values.get(peak_vr));
            if !inside {
                break; // the first separation ends the first impact
            }
        }
    }
    let contact_time = contact.unwrap_or_else(|| panic!("ρ = {rho}: the tip never reached the table"));
    Strike { peak, speed: before.0, impulse_mass: before.1, start_impulse_mass, contact_time, contact_angle: before.2, largest_null_row_step, damped_steps }
}

/// ρ = 1 against v_n·√(kL) and the ρ baselines, at one table stiffness and step.
fn strikes(stiffness: f64, h: f64) {
    let simplified = strike(1.0, false, stiffness, h);
    let estimate = simplified.estimate(stiffness);
    println!(
        "k = {stiffness:.0e} N/m, h = {h:.0e} s, ρ = 1: peak {:.2} N, v_n·√(kL) {estimate:.2} N ({:+.2} %), v_n {:.4} m/s, L {:.4} kg at contact \
         (t = {:.4} s, last link at {:.1}° to the table) against {:.4} kg at the start; null rows moved at most {:.1e} per step, {} damped steps",
        simplified.peak,
        100.0 * (simplified.peak / estimate - 1.0),
        simplified.speed,
        simplified.impulse_mass,
        simplified.contact_time,
        simplified.contact_angle,
        simplified.start_impulse_mass,
        simplified.largest_null_row_step,
        simplified.damped_steps
    );
    assert!((simplified.speed - SPEED).abs() < 0.01 * SPEED, "approach speed {}", simplified.speed);
    assert!((simplified.peak / estimate - 1.0).abs() <= 0.05, "{simplified:?}");
    assert!(simplified.impulse_mass <= simplified.start_impulse_mass, "{simplified:?}");
    // The basis is continued, not recomputed: no jumps along the run.
    assert!(simplified.largest_null_row_step < 0.05, "{simplified:?}");
    for rho in [5.0, 10.0] {
        let scaled = strike(rho, true, stiffness, h);
        let fixed = strike(rho, false, stiffness, h);
        println!(
            "k = {stiffness:.0e} N/m, h = {h:.0e} s, ρ = {rho}: K, B scaled: peak {:.2} N ({:.2}× ρ = 1, √ρ = {:.2}); K fixed: peak {:.2} N ({:.2}×)",
            scaled.peak,
            scaled.peak / simplified.peak,
            rho.sqrt(),
            fixed.peak,
            fixed.peak / simplified.peak
        );
        assert!(scaled.peak >= 2.0 * simplified.peak, "ρ = {rho}, K and B scaled: {scaled:?} against {simplified:?}");
    }
}

#[test]
fn strikes_a_table_of_stiffness_1e5_at_1_ms() {
    strikes(1e5, 1e-3);
}

#[test]
fn strikes_a_table_of_stiffness_1e6_at_0_1_ms() {
    strikes(1e6, 1e-4);
}

/// Checks that an error measured at δ and δ/2 is small and falls as δ².
fn assert_second_order(name: &str, errors: [f64; 2], limit: f64) {
    let ratio = errors[0] / errors[1];
    println!("{name}: relative error {:.2e} at δ, {:.2e} at δ/2, ratio {ratio:.2}", errors[0], errors[1]);
    assert!(errors[1] < limit, "{name}: errors {errors:?}");
    assert!((3.0..5.0).contains(&ratio), "{name}: error ratio {ratio} for δ → δ/2 (δ² gives 4): {errors:?}");
}

fn relative<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / b.amax()
}

/// ∂L/∂q and ∂²L/∂q² (hyper-dual numbers through the spatial recursions), and with them J_a and
/// J̇_a (third derivatives, hyper-hyper-duals) and the law's q̈, against central differences
/// along the true trajectory of the continuous closed loop (law and articulated-body plant,
/// a constant tip force, ρ = 5 so that it enters), with an error ∝ δ²; the gradient and Hessian
/// also coordinate by coordinate at the start. The target impedance holds on the trajectory.
#[test]
fn the_derivatives_of_l_match_central_differences_along_the_closed_loop() {
    let model = SpatialArm::<7>::from_description(&panda_like()).unwrap();
    let mut law = Law::with_model(model.clone(), NORMAL);
    law.gains.rho = 5.0;
    let force = Vector3::new(4.0, -3.0, 30.0);
    let wiggle = SVector::<f64, 7>::from_column_slice(&[0.03, -0.02, 0.05, 0.01, -0.04, 0.02, 0.03]);
    let (q0, dq0) = (start() + wiggle, wiggle * 4.0);
    // Inside the descent's ramp, where the reference accelerates.
    let t0 = HOLD + 0.2;
    let xd = reference(model.tip(&model.pose(&start())) + Vector3::new(0.01, -0.02, 0.03) - NORMAL * (SPEED * RAMP * 0.25));
    let null_rows = ImpactState { null_rows: law.command(&ImpactState::default(), &q0, &dq0, &force, &xd(t0)).unwrap().state.null_rows };
    let command = |t: f64, q: &SVector<f64, 7>, dq: &SVector<f64, 7>| law.command(&null_rows, q, dq, &force, &xd(t)).unwrap();
    type X = (SVector<f64, 7>, SVector<f64, 7>);
    let rhs = |t: f64, x: &X| -> X {
        let tau = command(t, &x.0, &x.1).tau;
        let s = ArmState { q: x.0, dq: x.1, qm: x.0, dqm: x.1 };
        (x.1, aba::accelerations(&model, &s, &tau, &force, FrictionLaw::Smooth).unwrap().0)
    };
    let add = |x: &X, k: &X, h: f64| -> X { (x.0 + k.0 * h, x.1 + k.1 * h) };
    let advance = |dt: f64| -> X {
        flexarm::solver::rk4_on(&(q0, dq0), t0, dt, 100, &rhs, &add)
    };
    let c0 = command(t0, &q0, &dq0);
    assert!(!c0.damped, "σ_min(J_a) = {}", c0.sigma_min);
    let (l0, gradient, hessian) = law.impulse_mass_derivatives(&q0).unwrap();
    assert!((l0 - c0.impulse_mass).abs() < 1e-14 * l0 && (gradient - c0.impulse_mass_gradient).amax() < 1e-13 * gradient.amax());
    // Along the loop: d/dt L = ∂L/∂q q̇, d/dt ∂L/∂q = ∂²L/∂q² q̇, ẏ = J_a q̇, ÿ = J_a q̈ + J̇_a q̇.
    let names = ["dL/dq", "d2L/dq2", "J_a", "J_a q'' + dJ_a/dt q'", "q''"];
    let mut errors = [[0.0; 2]; 5];
    let mut fd_ddy = SVector::<f64, 7>::zeros();
    for (n, delta) in [2e-4, 1e-4].into_iter().enumerate() {
        let (plus, minus) = (advance(delta), advance(-delta));
        let (cp, cm) = (command(t0 + delta, &plus.0, &plus.1), command(t0 - delta, &minus.0, &minus.1));
        let rate = |a: &SVector<f64, 7>, b: &SVector<f64, 7>| (a - b) / (2.0 * delta);
        let l_rate = (cp.impulse_mass - cm.impulse_mass) / (2.0 * delta);
        let exact = gradient.dot(&dq0);
        errors[0][n] = (l_rate - exact).abs() / exact.abs();
        errors[1][n] = relative(&rate(&cp.impulse_mass_gradient, &cm.impulse_mass_gradient), &(hessian * dq0));
        errors[2][n] = relative(&rate(&cp.y, &cm.y), &c0.dy);
        fd_ddy = rate(&cp.dy, &cm.dy);
        errors[3][n] = relative(&fd_ddy, &c0.ddy);
        errors[4][n] = relative(&rate(&plus.1, &minus.1), &c0.ddq);
    }
    for (name, e) in names.iter().zip(errors) {
        assert_second_order(name, e, 1e-5);
    }
    // Coordinate by coordinate at q0.
    let l = |q: &SVector<f64, 7>| law.impulse_mass(q).unwrap();
    let mut coordinate_errors = [[0.0; 2]; 2];
    for (n, delta) in [2e-3, 1e-3].into_iter().enumerate() {
        let e = |i: usize| SVector::<f64, 7>::from_fn(|k, _| if k == i { delta } else { 0.0 });
        let fd_gradient = SVector::<f64, 7>::from_fn(|i, _| (l(&(q0 + e(i))) - l(&(q0 - e(i)))) / (2.0 * delta));
        let fd_hessian = SMatrix::<f64, 7, 7>::from_fn(|i, j| {
            (l(&(q0 + e(i) + e(j))) - l(&(q0 + e(i) - e(j))) - l(&(q0 - e(i) + e(j))) + l(&(q0 - e(i) - e(j)))) / (4.0 * delta * delta)
        });
        coordinate_errors[0][n] = relative(&fd_gradient, &gradient);
        coordinate_errors[1][n] = relative(&fd_hessian, &hessian);
    }
    assert_second_order("dL/dq by coordinates", coordinate_errors[0], 1e-5);
    assert_second_order("d2L/dq2 by coordinates", coordinate_errors[1], 1e-5);
    // M(ÿ − ÿ_d) + B(ẏ − ẏ_d) + K(y − y_d) = [F_ext; 0] (ρ = 5: M = 5 W⁻¹).
    let r = xd(t0);
    let lift = |v: Vector3<f64>| SVector::<f64, 7>::from_fn(|i, _| if i < 3 { v[i] } else { 0.0 });
    let stiffness = SMatrix::<f64, 7, 7>::from_diagonal(&law.effective_stiffness());
    let residual = c0.inertia * (fd_ddy - lift(r[2])) + c0.damping_matrix * (c0.dy - lift(r[1])) - stiffness * c0.error - lift(force);
    println!("impedance residual {:.2e} of {:.2e}", residual.amax(), (c0.inertia * fd_ddy).amax());
    assert!(residual.amax() < 1e-5 * (c0.inertia * fd_ddy).amax().max(force.amax()), "{residual}");
}
