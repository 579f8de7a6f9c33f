//! Tests of the arm model and the FlexArm plant unit: inertia matrix, an independent
//! Euler–Lagrange derivation, energy balance, a reference trajectory, FMU-state round trips and
//! the absence of allocations in doStep.
use flexarm::arm::{self, ArmParams, ArmState};
use flexarm::solver::{Dopri5, SolverOptions, State};
use flexarm::units::plant::{self, Plant, PlantLayout};
use flexarm::units::{Causality, Kind, Unit, UnitError, Values};
use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector2};
use num_dual::{Dual2_64, Dual64, DualNum, HyperDual64};
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// Allocation counting (the doStep tests).

#[path = "common/counting_allocator.rs"]
mod counting_allocator;
use counting_allocator::allocations;

// ---------------------------------------------------------------------------------------------
// Helpers.

/// SplitMix64: a small deterministic generator for random configurations.
struct Random(u64);

impl Random {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next()
    }
    fn vector<const N: usize>(&mut self, low: f64, high: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.uniform(low, high))
    }
}

fn deg(values: [f64; 3]) -> SVector<f64, 3> {
    SVector::from(values.map(|d| d * PI / 180.0))
}

/// Random physical parameters with the given joint pattern.
fn random_arm<const N: usize>(rng: &mut Random, elastic: [bool; N], gravity: bool) -> ArmParams<N> {
    let length = rng.vector::<N>(0.5, 1.5);
    ArmParams {
        length,
        mass: rng.vector(1.0, 10.0),
        com: SVector::from_fn(|i, _| length[i] * rng.uniform(-0.2, 1.2)),
        inertia: rng.vector(0.0, 1.0),
        elastic: SVector::from(elastic),
        stiffness: rng.vector(10.0, 200.0),
        spring_damping: rng.vector(0.0, 2.0),
        motor_inertia: rng.vector(0.1, 2.0),
        viscous: rng.vector(0.0, 1.0),
        coulomb: rng.vector(0.0, 1.0),
        coulomb_velocity: rng.uniform(0.05, 0.5),
        gravity: if gravity { Vector2::new(rng.uniform(-3.0, 3.0), -9.81) } else { Vector2::zeros() },
    }
}

/// Trial `trial` of a random-arm check: the joints elastic where `pattern` says, gravity if
/// `gravity`, and a random state of that arm.
fn random_trial<const N: usize>(rng: &mut Random, pattern: &dyn Fn(usize, usize) -> bool, trial: usize, gravity: bool) -> (ArmParams<N>, ArmState<f64, N>) {
    let arm = random_arm::<N>(rng, std::array::from_fn(|i| pattern(trial, i)), gravity);
    let state = random_state(rng, &arm);
    (arm, state)
}

fn random_state<const N: usize>(rng: &mut Random, arm: &ArmParams<N>) -> ArmState<f64, N> {
    let q = rng.vector::<N>(-PI, PI);
    let dq = rng.vector::<N>(-2.0, 2.0);
    let mut qm = q + rng.vector::<N>(-0.2, 0.2);
    let mut dqm = dq + rng.vector::<N>(-1.0, 1.0);
    for i in 0..N {
        if !arm.elastic[i] {
            qm[i] = q[i];
            dqm[i] = dq[i];
        }
    }
    ArmState { q, dq, qm, dqm }
}

/// Writes the parameters of `arm` and a start state into a plant's value table.
fn set_arm<const N: usize>(values: &mut Values, l: &PlantLayout, arm: &ArmParams<N>) {
    for i in 0..N {
        values.set(l.arm.length[i], arm.length[i]);
        values.set(l.arm.mass[i], arm.mass[i]);
        values.set(l.arm.com[i], arm.com[i]);
        values.set(l.arm.inertia[i], arm.inertia[i]);
        values.set(l.arm.elastic[i], if arm.elastic[i] { 1.0 } else { 0.0 });
        values.set(l.arm.stiffness[i], arm.stiffness[i]);
        values.set(l.arm.damping[i], arm.spring_damping[i]);
        values.set(l.arm.motor_inertia[i], arm.motor_inertia[i]);
        values.set(l.arm.viscous[i], arm.viscous[i]);
        values.set(l.arm.coulomb[i], arm.coulomb[i]);
    }
    values.set(l.arm.coulomb_velocity.unwrap(), arm.coulomb_velocity);
    values.set(l.arm.gravity.unwrap()[0], arm.gravity.x);
    values.set(l.arm.gravity.unwrap()[1], arm.gravity.y);
}

fn set_start<const N: usize>(values: &mut Values, l: &PlantLayout, state: &ArmState<f64, N>) {
    values.set(l.start.qm_start_relaxed, 0.0);
    for i in 0..N {
        values.set(l.start.q_start[i], state.q[i]);
        values.set(l.start.dq_start[i], state.dq[i]);
        values.set(l.start.qm_start[i], state.qm[i]);
        values.set(l.start.dqm_start[i], state.dqm[i]);
    }
}

fn set_tau<const N: usize>(values: &mut Values, l: &PlantLayout, tau: &SVector<f64, N>) {
    for i in 0..N {
        values.set(l.tau[i], tau[i]);
    }
}

/// A fresh plant and its start values, after `setup` edits the table, initialised at t = 0.
fn initialised<const N: usize>(setup: impl FnOnce(&mut Values, &PlantLayout)) -> (Plant<N>, Values) {
    let mut plant = <Plant<N> as Unit>::new();
    let mut values = <Plant<N> as Unit>::spec_for(N).start_values();
    setup(&mut values, &plant.layout().clone());
    plant.initialize(&mut values, 0.0, &mut Vec::new()).expect("initialize");
    (plant, values)
}

fn run<const N: usize>(plant: &mut Plant<N>, values: &mut Values, start: f64, step: f64, steps: usize) -> f64 {
    let mut log = Vec::new();
    let mut t = start;
    for k in 0..steps {
        plant.step(values, t, step, &mut log).expect("step");
        t = start + (k + 1) as f64 * step;
    }
    t
}

// ---------------------------------------------------------------------------------------------
// Inertia matrix.

fn check_inertia<const N: usize>(rng: &mut Random) {
    for trial in 0..50 {
        let elastic = std::array::from_fn(|i| (trial + i) % 3 != 0);
        let arm = random_arm::<N>(rng, elastic, false);
        let q = rng.vector::<N>(-PI, PI);
        let d = arm::mass_matrix(&arm, &q);
        let asymmetry = (d - d.transpose()).abs().max();
        assert!(asymmetry <= 1e-12 * d.abs().max(), "N = {N}: asymmetry {asymmetry}");
        assert!(d.cholesky().is_some(), "N = {N}: not positive definite at {q:?}");
        let smallest = DMatrix::from_fn(N, N, |r, c| d[(r, c)]).symmetric_eigenvalues().min();
        assert!(smallest > 0.0, "N = {N}: smallest eigenvalue {smallest}");
        // xᵀ D x is twice the kinetic energy of the links, computed from scratch.
        let dq = rng.vector::<N>(-1.0, 1.0);
        let state = ArmState { q, dq, qm: q, dqm: dq };
        let from_matrix = 0.5 * dq.dot(&(d * dq)) - rotor_energy_rigid(&arm, &dq);
        let from_scratch = lagrangian::<f64, N>(&arm, &state_coordinates(&state)) + potential_from_scratch(&arm, &state) - rotor_energy_all(&arm, &state);
        assert!((from_matrix - from_scratch).abs() <= 1e-10 * from_scratch.abs().max(1.0), "{from_matrix} vs {from_scratch}");
    }
}

fn rotor_energy_rigid<const N: usize>(arm: &ArmParams<N>, dq: &SVector<f64, N>) -> f64 {
    (0..N).filter(|&i| !arm.elastic[i]).map(|i| 0.5 * arm.motor_inertia[i] * dq[i] * dq[i]).sum()
}

fn rotor_energy_all<const N: usize>(arm: &ArmParams<N>, s: &ArmState<f64, N>) -> f64 {
    (0..N).map(|i| 0.5 * arm.motor_inertia[i] * if arm.elastic[i] { s.dqm[i] * s.dqm[i] } else { s.dq[i] * s.dq[i] }).sum()
}

fn potential_from_scratch<const N: usize>(arm: &ArmParams<N>, s: &ArmState<f64, N>) -> f64 {
    // V = −L + T; reuse the Lagrangian at zero velocity to get −V.
    let mut still = *s;
    still.dq = SVector::zeros();
    still.dqm = SVector::zeros();
    -lagrangian::<f64, N>(arm, &state_coordinates(&still))
}

#[test]
fn inertia_matrix_is_symmetric_positive_definite() {
    let mut rng = Random(1);
    check_inertia::<2>(&mut rng);
    check_inertia::<3>(&mut rng);
    check_inertia::<5>(&mut rng);
    check_inertia::<7>(&mut rng);
}

// ---------------------------------------------------------------------------------------------
// Independent Euler–Lagrange derivation.
//
// Coordinates z = (q_1..q_N, qm_1..qm_N, q̇_1..q̇_N, q̇m_1..q̇m_N). The Lagrangian is written
// from the centre-of-mass positions and velocities directly; the rigid joints' motor
// coordinates do not appear in it (their rotors turn with the joint) and are dropped.

fn state_coordinates<const N: usize>(s: &ArmState<f64, N>) -> Vec<f64> {
    s.q.iter().chain(s.qm.iter()).chain(s.dq.iter()).chain(s.dqm.iter()).copied().collect()
}

/// Centre of mass of each link and its velocity, from the joint angles and rates.
fn com_kinematics<D: DualNum<Primitive = f64> + Copy, const N: usize>(arm: &ArmParams<N>, q: &[D], dq: &[D]) -> Vec<([D; 2], [D; 2], D)> {
    let mut result = Vec::new();
    let mut theta = D::from(0.0);
    let mut omega = D::from(0.0);
    // Joint i's position and velocity.
    let mut joint = [D::from(0.0), D::from(0.0)];
    let mut joint_velocity = [D::from(0.0), D::from(0.0)];
    for i in 0..N {
        theta += q[i];
        omega += dq[i];
        let (s, c) = (theta.sin(), theta.cos());
        let com = [joint[0] + c * arm.com[i], joint[1] + s * arm.com[i]];
        let com_velocity = [joint_velocity[0] - s * omega * arm.com[i], joint_velocity[1] + c * omega * arm.com[i]];
        result.push((com, com_velocity, omega));
        joint = [joint[0] + c * arm.length[i], joint[1] + s * arm.length[i]];
        joint_velocity = [joint_velocity[0] - s * omega * arm.length[i], joint_velocity[1] + c * omega * arm.length[i]];
    }
    result
}

fn tip_from_scratch<D: DualNum<Primitive = f64> + Copy, const N: usize>(arm: &ArmParams<N>, q: &[D]) -> [D; 2] {
    let mut theta = D::from(0.0);
    let mut tip = [D::from(0.0), D::from(0.0)];
    for (angle, length) in q.iter().zip(arm.length.iter()) {
        theta += *angle;
        tip = [tip[0] + theta.cos() * *length, tip[1] + theta.sin() * *length];
    }
    tip
}

fn lagrangian<D: DualNum<Primitive = f64> + Copy, const N: usize>(arm: &ArmParams<N>, z: &[D]) -> D {
    let (q, qm, dq, dqm) = (&z[0..N], &z[N..2 * N], &z[2 * N..3 * N], &z[3 * N..4 * N]);
    let mut kinetic = D::from(0.0);
    let mut potential = D::from(0.0);
    for (i, (p, v, omega)) in com_kinematics::<D, N>(arm, q, dq).into_iter().enumerate() {
        kinetic += (v[0] * v[0] + v[1] * v[1]) * (0.5 * arm.mass[i]) + omega * omega * (0.5 * arm.inertia[i]);
        potential -= (p[0] * arm.gravity.x + p[1] * arm.gravity.y) * arm.mass[i];
        if arm.elastic[i] {
            kinetic += dqm[i] * dqm[i] * (0.5 * arm.motor_inertia[i]);
            let deflection = qm[i] - q[i];
            potential += deflection * deflection * (0.5 * arm.stiffness[i]);
        } else {
            kinetic += dq[i] * dq[i] * (0.5 * arm.motor_inertia[i]);
        }
    }
    kinetic - potential
}

fn friction_torque(viscous: f64, coulomb: f64, velocity_scale: f64, rate: f64) -> f64 {
    viscous * rate + coulomb * (rate / velocity_scale).tanh()
}

/// Which friction law: the controllers' smooth model (`arm::accelerations`) or the plant's
/// stick–slip law (`arm::stick_slip_accelerations`, `plant::state_derivative`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Law {
    Smooth,
    StickSlip,
}

/// The friction torque on joint `i`'s driven coordinate (the motor of an elastic joint, the
/// joint of a rigid one) under `law`, written out from the plant's documented equation.
fn friction_on<const N: usize>(law: Law, arm: &ArmParams<N>, i: usize, s: &ArmState<f64, N>, tau: &SVector<f64, N>) -> f64 {
    let (viscous, coulomb, band) = (arm.viscous[i], arm.coulomb[i], arm.coulomb_velocity);
    let rate = if arm.elastic[i] { s.dqm[i] } else { s.dq[i] };
    match law {
        Law::Smooth => friction_torque(viscous, coulomb, band, rate),
        Law::StickSlip if !arm.elastic[i] => viscous * rate + coulomb * (rate / band).max(-1.0).min(1.0),
        Law::StickSlip if rate.abs() >= band => viscous * rate + coulomb * rate.signum(),
        Law::StickSlip => {
            // Held: whatever up to `coulomb` leaves the motor decelerating as rate / 10 ms.
            let spring = arm.stiffness[i] * (s.qm[i] - s.q[i]) + arm.spring_damping[i] * (s.dqm[i] - s.dq[i]);
            let hold = tau[i] - spring - viscous * rate + arm.motor_inertia[i] * rate / 0.01;
            viscous * rate + hold.max(-coulomb).min(coulomb)
        }
    }
}

/// Accelerations (q̈, q̈m) from the Euler–Lagrange equations d/dt ∂L/∂ż − ∂L/∂z = Q.
fn euler_lagrange_accelerations<const N: usize>(
    law: Law,
    arm: &ArmParams<N>,
    s: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &Vector2<f64>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let z = state_coordinates(s);
    let dim = 4 * N;
    // second[(a, b)] = ∂²L/∂ż_a ∂z_b for the 2N velocities a; gradient[b] = ∂L/∂z_b.
    let mut second = DMatrix::<f64>::zeros(2 * N, dim);
    let mut gradient = DVector::<f64>::zeros(dim);
    for a in 0..2 * N {
        for b in 0..dim {
            let zd: Vec<HyperDual64> = (0..dim)
                .map(|k| HyperDual64::new(z[k], if k == 2 * N + a { 1.0 } else { 0.0 }, if k == b { 1.0 } else { 0.0 }, 0.0))
                .collect();
            let l = lagrangian::<HyperDual64, N>(arm, &zd);
            second[(a, b)] = l.eps1eps2;
            if a == 0 {
                gradient[b] = l.eps2;
            }
        }
    }
    // Generalised forces: motor torques, friction, spring damping, the tip force.
    let mut force = DVector::<f64>::zeros(2 * N);
    for i in 0..N {
        let qd: Vec<Dual64> = (0..N).map(|k| Dual64::new(s.q[k], if k == i { 1.0 } else { 0.0 })).collect();
        let tip = tip_from_scratch::<Dual64, N>(arm, &qd);
        force[i] += tip[0].eps * tip_force.x + tip[1].eps * tip_force.y;
        if arm.elastic[i] {
            let damping = arm.spring_damping[i] * (s.dqm[i] - s.dq[i]);
            force[i] += damping;
            force[N + i] += tau[i] - damping - friction_on(law, arm, i, s, tau);
        } else {
            force[i] += tau[i] - friction_on(law, arm, i, s, tau);
        }
    }
    let active: Vec<usize> = (0..2 * N).filter(|&a| a < N || arm.elastic[a - N]).collect();
    let n = active.len();
    let velocities = DVector::from_iterator(2 * N, z[2 * N..].iter().copied());
    let mass = DMatrix::from_fn(n, n, |r, c| second[(active[r], 2 * N + active[c])]);
    let rhs = DVector::from_fn(n, |r, _| {
        let a = active[r];
        let velocity_terms: f64 = (0..2 * N).map(|b| second[(a, b)] * velocities[b]).sum();
        force[a] + gradient[a] - velocity_terms
    });
    let accel = mass.lu().solve(&rhs).expect("EL mass matrix invertible");
    let mut ddq = SVector::<f64, N>::zeros();
    let mut ddqm = SVector::<f64, N>::zeros();
    for (r, &a) in active.iter().enumerate() {
        if a < N { ddq[a] = accel[r] } else { ddqm[a - N] = accel[r] }
    }
    for i in 0..N {
        if !arm.elastic[i] {
            ddqm[i] = ddq[i];
        }
    }
    (ddq, ddqm)
}

fn check_euler_lagrange<const N: usize>(rng: &mut Random, pattern: &dyn Fn(usize, usize) -> bool) -> f64 {
    let mut worst = 0.0f64;
    for trial in 0..20 {
        let (arm, mut state) = random_trial::<N>(rng, pattern, trial, trial % 2 == 0);
        let elastic = arm.elastic;
        if trial % 4 == 1 {
            // Rates inside the friction's stick band, where the two laws differ most.
            state.dq *= 0.01;
            state.dqm *= 0.01;
        }
        let tau = rng.vector::<N>(-5.0, 5.0);
        let tip_force = if trial % 3 == 0 { Vector2::zeros() } else { Vector2::new(rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)) };
        for law in [Law::Smooth, Law::StickSlip] {
            let (ddq, ddqm) = match law {
                Law::Smooth => arm::accelerations(&arm, &state, &tau, &tip_force),
                Law::StickSlip => arm::stick_slip_accelerations(&arm, &state, &tau, &tip_force),
            }
            .expect("model accelerations");
            let (ddq_el, ddqm_el) = euler_lagrange_accelerations(law, &arm, &state, &tau, &tip_force);
            let scale = ddq_el.abs().max().max(ddqm_el.abs().max()).max(1.0);
            let error = (ddq - ddq_el).abs().max().max((ddqm - ddqm_el).abs().max()) / scale;
            // README quotes 7e-14; asserted within 10x of it.
            assert!(error < 7e-13, "{law:?}, N = {N}, elastic {elastic:?}: q̈ {ddq:?} vs {ddq_el:?}, q̈m {ddqm:?} vs {ddqm_el:?}");
            worst = worst.max(error);
        }
    }
    worst
}

#[test]
fn equations_of_motion_match_euler_lagrange() {
    let mut rng = Random(2);
    let all_elastic = |_: usize, _: usize| true;
    let all_rigid = |_: usize, _: usize| false;
    let mixed = |trial: usize, i: usize| (trial + i).is_multiple_of(2);
    let mut worst = 0.0f64;
    for pattern in [&all_elastic as &dyn Fn(usize, usize) -> bool, &all_rigid, &mixed] {
        worst = worst.max(check_euler_lagrange::<2>(&mut rng, pattern));
        worst = worst.max(check_euler_lagrange::<3>(&mut rng, pattern));
        worst = worst.max(check_euler_lagrange::<5>(&mut rng, pattern));
        worst = worst.max(check_euler_lagrange::<7>(&mut rng, pattern));
    }
    println!("largest relative difference to the Euler-Lagrange accelerations: {worst:.3e}");
}

/// The O(N) kernel against the dense model, 20 random arms and states per pattern. Two measures:
/// - the difference of the accelerations relative to the largest one, ≤ 1e-12. Beyond a
///   condition number κ(D) of 10³ the dense Cholesky solve itself loses digits (its forward error
///   grows as ε κ), so there the bound is 1e-15 κ, which is still 1e-12 at κ = 10³;
/// - the residual of the kernel's q̈ in the dense equations D q̈ = τ_link − C − G + Jᵀ F,
///   relative to their terms, ≤ 1e-12 at any κ (a backward error, free of the conditioning).
///
/// Returns the largest relative difference.
fn check_fast_kernel<const N: usize>(rng: &mut Random, pattern: &dyn Fn(usize, usize) -> bool) -> f64 {
    let mut worst = 0.0f64;
    for trial in 0..20 {
        // Gravity and a tip force in most trials; some without, to cover the zero paths.
        let (arm, state) = random_trial::<N>(rng, pattern, trial, trial % 4 != 0);
        let elastic = arm.elastic;
        let tau = rng.vector::<N>(-5.0, 5.0);
        let tip_force = if trial % 5 == 0 { Vector2::zeros() } else { Vector2::new(rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)) };
        let (ddq, ddqm) = arm::accelerations(&arm, &state, &tau, &tip_force).expect("dense accelerations");
        let (ddq_fast, ddqm_fast) = arm::fast::accelerations(&arm, &state, &tau, &tip_force).expect("fast accelerations");

        let d = arm::mass_matrix(&arm, &state.q);
        let eigenvalues = DMatrix::from_fn(N, N, |r, k| d[(r, k)]).symmetric_eigenvalues();
        let kappa = eigenvalues.max() / eigenvalues.min();
        let scale = ddq.abs().max().max(ddqm.abs().max());
        let error = (ddq - ddq_fast).abs().max().max((ddqm - ddqm_fast).abs().max()) / scale;
        let bound = 1e-12 * (kappa / 1e3).max(1.0);
        assert!(error <= bound, "N = {N}, elastic {elastic:?}, κ = {kappa:.2e}: relative difference {error:.3e} > {bound:.1e}\n q̈ {ddq:?}\n vs {ddq_fast:?}");
        // The plant's stick–slip law, O(N) against dense, by the same bound.
        let (ddq_ss, ddqm_ss) = arm::stick_slip_accelerations(&arm, &state, &tau, &tip_force).expect("dense stick-slip");
        let (ddq_ss_fast, ddqm_ss_fast) = arm::fast::plant_accelerations(&arm, &state, &tau, &tip_force).expect("fast stick-slip");
        let scale_ss = ddq_ss.abs().max().max(ddqm_ss.abs().max());
        let error_ss = (ddq_ss - ddq_ss_fast).abs().max().max((ddqm_ss - ddqm_ss_fast).abs().max()) / scale_ss;
        assert!(error_ss <= bound, "N = {N}, stick-slip: relative difference {error_ss:.3e} > {bound:.1e}");
        worst = worst.max(error_ss);

        let spring = arm::spring_torques(&arm, &state);
        let joint_friction = arm::friction(&arm, &state.dq);
        let link_torque = SVector::<f64, N>::from_fn(|i, _| if elastic[i] { spring[i] } else { tau[i] - joint_friction[i] });
        let forces = link_torque - arm::bias_forces(&arm, &state.q, &state.dq) - arm::gravity_forces(&arm, &state.q)
            + arm::jacobian(&arm, &state.q).transpose() * tip_force;
        let residual = (d * ddq_fast - forces).abs().max() / (d.abs().max() * ddq_fast.abs().max() + forces.abs().max());
        assert!(residual <= 1e-12, "N = {N}, elastic {elastic:?}: relative residual {residual:.3e} of the kernel's q̈ in the dense equations");

        // The one-pass outputs against the dense model's.
        let outputs = arm::fast::tip_and_energy(&arm, &state);
        let energy = arm::energy(&arm, &state);
        let reach: f64 = arm.length.sum();
        assert!((outputs.energy - energy).abs() <= 1e-12 * energy.abs().max(1.0), "N = {N}: energy {} against {energy}", outputs.energy);
        assert!((outputs.tip - arm::tip(&arm, &state.q)).norm() <= 1e-13 * reach, "N = {N}: tip");
        let tip_velocity = arm::jacobian(&arm, &state.q) * state.dq;
        assert!((outputs.tip_velocity - tip_velocity).norm() <= 1e-13 * reach * state.dq.abs().sum(), "N = {N}: tip velocity");
        worst = worst.max(error);
    }
    worst
}

/// The largest of `check::<N>(rng, pattern)` over the listed joint counts N.
macro_rules! worst_over_joints {
    ($check:ident, $rng:expr, $pattern:expr, $($n:literal),*) => {{
        let mut worst = 0.0f64;
        $(worst = worst.max($check::<$n>($rng, $pattern));)*
        worst
    }};
}

/// Which joints are elastic in trial `trial`: all, none, and a mix that varies with the trial.
const JOINT_PATTERNS: [fn(usize, usize) -> bool; 3] = [|_, _| true, |_, _| false, |trial, i| (trial * 7 + i * 3) % 5 < 2];

#[test]
fn fast_kernel_matches_the_dense_model() {
    let mut rng = Random(11);
    let mut worst = 0.0f64;
    for pattern in JOINT_PATTERNS {
        worst = worst.max(worst_over_joints!(
            check_fast_kernel, &mut rng, &pattern, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27,
            28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50
        ));
    }
    println!("largest relative difference, O(N) kernel against the dense model: {worst:.3e}");
}

/// The recursive D, C, G (`Pose::recursive_terms`, the controllers' jet kernel) against the dense
/// model's (`Pose::dynamics_terms`), 20 random arms and states per pattern, gravity in most: on
/// f64 and on second-order jets (q, q̇, q̈ random; every part of every entry), each entry within
/// 1e-12 of the largest of its kind and part. Returns the largest relative difference.
fn check_recursive_terms<const N: usize>(rng: &mut Random, pattern: &dyn Fn(usize, usize) -> bool) -> f64 {
    let mut worst = 0.0f64;
    for trial in 0..20 {
        let (arm, state) = random_trial::<N>(rng, pattern, trial, trial % 4 != 0);
        let elastic = arm.elastic;
        let (ddq, d3q) = (rng.vector::<N>(-3.0, 3.0), rng.vector::<N>(-5.0, 5.0));
        let q = SVector::<Dual2_64, N>::from_fn(|i, _| Dual2_64::new(state.q[i], state.dq[i], ddq[i]));
        let dq = SVector::<Dual2_64, N>::from_fn(|i, _| Dual2_64::new(state.dq[i], ddq[i], d3q[i]));
        let (pose, pose_jet) = (arm::Pose::new(&state.q), arm::Pose::new(&q));
        let (dense, fast) = (pose.dynamics_terms(&arm, &state.dq), pose.recursive_terms(&arm, &state.dq));
        let (dense_jet, fast_jet) = (pose_jet.dynamics_terms(&arm, &dq), pose_jet.recursive_terms(&arm, &dq));
        let mut compare = |what: &str, a: &[f64], b: &[f64]| {
            let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
            let error = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale;
            assert!(error <= 1e-12, "N = {N}, elastic {elastic:?}, gravity {:?}: {what} differs by {error:.3e} (relative)", arm.gravity);
            if scale > 1e-300 {
                worst = worst.max(error);
            }
        };
        compare("D", dense.mass.as_slice(), fast.mass.as_slice());
        compare("C", dense.bias.as_slice(), fast.bias.as_slice());
        compare("G", dense.gravity.as_slice(), fast.gravity.as_slice());
        type Part = fn(&Dual2_64) -> f64;
        for (name, part) in [("value", (|x| x.re) as Part), ("rate", |x| x.v1), ("second rate", |x| x.v2)] {
            let parts = |m: &[Dual2_64]| m.iter().map(part).collect::<Vec<f64>>();
            compare(&format!("D ({name})"), &parts(dense_jet.mass.as_slice()), &parts(fast_jet.mass.as_slice()));
            compare(&format!("C ({name})"), &parts(dense_jet.bias.as_slice()), &parts(fast_jet.bias.as_slice()));
            compare(&format!("G ({name})"), &parts(dense_jet.gravity.as_slice()), &parts(fast_jet.gravity.as_slice()));
        }
    }
    worst
}

#[test]
fn recursive_terms_match_the_dense_model() {
    let mut rng = Random(23);
    let mut worst = 0.0f64;
    for pattern in JOINT_PATTERNS {
        worst = worst.max(worst_over_joints!(check_recursive_terms, &mut rng, &pattern, 2, 3, 4, 5, 6, 7, 8, 9, 10));
    }
    println!("largest relative difference, recursive D, C, G against the dense model: {worst:.3e}");
}

// ---------------------------------------------------------------------------------------------
// Energy.

/// Relative energy drift over 10 s of the free arm (no torque, friction or damping) through
/// Plant::step with 1 ms steps.
fn energy_drift<const N: usize>(arm: &ArmParams<N>, start: &ArmState<f64, N>) -> f64 {
    let (mut plant, mut values) = initialised::<N>(|values, l| {
        set_arm(values, l, arm);
        set_start(values, l, start);
    });
    let l = plant.layout().clone();
    let e0 = values.get(l.energy);
    assert!((e0 - arm::energy(arm, start)).abs() <= 1e-12 * e0.abs());
    let mut worst = 0.0f64;
    let mut t = 0.0;
    for k in 0..10_000 {
        plant.step(&mut values, t, 1e-3, &mut Vec::new()).expect("step");
        t = (k + 1) as f64 * 1e-3;
        worst = worst.max((values.get(l.energy) - e0).abs() / e0.abs());
    }
    worst
}

fn conservative<const N: usize>(mut arm: ArmParams<N>) -> ArmParams<N> {
    arm.viscous = SVector::zeros();
    arm.coulomb = SVector::zeros();
    arm.spring_damping = SVector::zeros();
    arm
}

/// Relative energy drift over 10 s of the free arm from `start`, as given and then with
/// gravity, distributed masses and link inertias.
/// `limit` bounds the thesis arm's drift (the README quotes 2.7e-12 elastic and 2.6e-14 rigid;
/// the limits are 10x those); the variant with gravity is not quoted and keeps 1e-9.
fn assert_energy_conserved(arm: ArmParams<3>, start: ArmState<f64, 3>, label: &str, limit: f64) {
    let drift = energy_drift(&arm, &start);
    println!("{label} thesis arm, 10 s: relative energy drift {drift:.3e}");
    assert!(drift < limit, "drift {drift} over {limit}");

    let mut arm = arm;
    arm.gravity = Vector2::new(0.0, -9.81);
    arm.com = SVector::from([0.5, 0.4, 0.6]);
    arm.inertia = SVector::from([0.8, 0.5, 0.3]);
    let drift = energy_drift(&arm, &start);
    println!("{label} arm with gravity, 10 s: relative energy drift {drift:.3e}");
    assert!(drift < 1e-9, "drift {drift}");
}

#[test]
fn energy_is_conserved_by_the_free_elastic_arm() {
    let q = deg([60.0, -120.0, 60.0]);
    let start = ArmState { q, dq: SVector::from([0.3, -0.5, 0.8]), qm: q + SVector::from([0.05, -0.1, 0.07]), dqm: SVector::from([-0.2, 0.4, 0.1]) };
    assert_energy_conserved(conservative(ArmParams::<3>::thesis()), start, "elastic", 2.7e-11);
}

#[test]
fn energy_is_conserved_by_the_free_rigid_arm() {
    let q = deg([60.0, -120.0, 60.0]);
    let start = ArmState { q, dq: SVector::from([0.3, -0.5, 0.8]), qm: q, dqm: SVector::from([0.3, -0.5, 0.8]) };
    assert_energy_conserved(conservative(ArmParams::<3>::thesis().rigid()), start, "rigid", 2.6e-13);
}

/// dE/dt = Σ τ·ω_driven − Σ friction·ω_driven − Σ d (q̇m − q̇)², ω_driven the motor rate of an
/// elastic joint, the joint rate of a rigid one.
fn power_balance<const N: usize>(arm: &ArmParams<N>, s: &ArmState<f64, N>, tau: &SVector<f64, N>) -> f64 {
    let mut power = 0.0;
    for i in 0..N {
        let driven = if arm.elastic[i] { s.dqm[i] } else { s.dq[i] };
        power += (tau[i] - friction_on(Law::StickSlip, arm, i, s, tau)) * driven;
        if arm.elastic[i] {
            power -= arm.spring_damping[i] * (s.dqm[i] - s.dq[i]).powi(2);
        }
    }
    power
}

#[test]
fn energy_changes_at_the_rate_of_input_minus_friction_power() {
    let mut rng = Random(3);
    // Instantaneous: the derivative of E along the vector field, by central differences.
    for trial in 0..30 {
        let elastic = std::array::from_fn(|i| (trial + i) % 3 != 1);
        let arm = random_arm::<3>(&mut rng, elastic, trial % 2 == 0);
        let state = random_state(&mut rng, &arm);
        let tau = if trial % 2 == 0 { SVector::zeros() } else { rng.vector(-3.0, 3.0) };
        let y = plant::pack(&state);
        let f = plant::state_derivative(&arm, None, &y, &tau).unwrap();
        let delta = 1e-5;
        let energy_at = |y: &State<3, 4>| arm::energy(&arm, &plant::unpack(y));
        let rate = (energy_at(&(y + f * delta)) - energy_at(&(y - f * delta))) / (2.0 * delta);
        let expected = power_balance(&arm, &state, &tau);
        assert!((rate - expected).abs() < 1e-6 * expected.abs().max(1.0), "dE/dt {rate} vs power {expected}");
    }

    // Integrated through the plant: E(t) − E(0) = ∫ power dt (Simpson on the 1 ms grid).
    let mut arm = ArmParams::<3>::thesis();
    arm.elastic = SVector::from([true, false, true]);
    arm.viscous = SVector::from([0.3, 0.5, 0.2]);
    arm.coulomb = SVector::from([0.5, 0.2, 0.4]);
    arm.coulomb_velocity = 0.05;
    arm.spring_damping = SVector::from([0.5, 0.0, 1.0]);
    arm.gravity = Vector2::new(0.0, -9.81);
    let q = deg([60.0, -120.0, 60.0]);
    let start = ArmState { q, dq: SVector::from([0.3, -0.5, 0.8]), qm: q + SVector::from([0.05, 0.0, 0.07]), dqm: SVector::from([-0.2, -0.5, 0.1]) };
    let (mut plant, mut values) = initialised::<3>(|values, l| {
        set_arm(values, l, &arm);
        set_start(values, l, &start);
    });
    let l = plant.layout().clone();
    let zero = SVector::<f64, 3>::zeros();
    let e0 = values.get(l.energy);
    let mut powers = vec![power_balance(&arm, plant.state(), &zero)];
    let mut energies = vec![e0];
    let steps = 2000;
    let h = 1e-3;
    for k in 0..steps {
        plant.step(&mut values, k as f64 * h, h, &mut Vec::new()).unwrap();
        powers.push(power_balance(&arm, plant.state(), &zero));
        energies.push(values.get(l.energy));
    }
    assert!(energies.windows(2).all(|w| w[1] <= w[0] + 1e-12), "the energy must not increase without input");
    let simpson: f64 = (0..steps / 2).map(|j| h / 3.0 * (powers[2 * j] + 4.0 * powers[2 * j + 1] + powers[2 * j + 2])).sum();
    let change = energies[steps] - e0;
    println!("dissipated over 2 s: {change:.9} J, integral of the friction power {simpson:.9} J");
    assert!(change < -0.1, "the arm must lose energy: {change}");
    assert!((change - simpson).abs() < 1e-7 * change.abs(), "energy change {change} vs friction work {simpson}");
}

// ---------------------------------------------------------------------------------------------
// Reference trajectory.

#[test]
fn torque_driven_rigid_arm_integrates_as_rk4_does() {
    let arm = ArmParams::<3>::thesis().rigid();
    let q = deg([60.0, -120.0, 60.0]);
    let dq = SVector::from([0.1, -0.2, 0.3]);
    let tau = SVector::from([1.0, -2.0, 0.5]);
    let start = ArmState { q, dq, qm: q, dqm: dq };
    let (mut plant, mut values) = initialised::<3>(|values, l| {
        set_arm(values, l, &arm);
        values.set(l.start.qm_start_relaxed, 1.0);
        for i in 0..3 {
            values.set(l.start.q_start[i], q[i]);
            values.set(l.start.dq_start[i], dq[i]);
        }
        set_tau(values, l, &tau);
    });
    run(&mut plant, &mut values, 0.0, 1e-3, 1000);
    let l = plant.layout().clone();
    let q_plant = SVector::<f64, 3>::from_fn(|i, _| values.get(l.q[i]));
    // Rigid joints: the motor outputs are the link's, bit for bit.
    for i in 0..3 {
        assert_eq!(values.get(l.qm[i]).to_bits(), values.get(l.q[i]).to_bits());
        assert_eq!(values.get(l.dqm[i]).to_bits(), values.get(l.dq[i]).to_bits());
        assert_eq!(values.get(l.spring_torque[i]), 0.0);
    }

    // A check of the integration only (the same state_derivative, by classic RK4 at 1e-5 s):
    // the model's oracle is the Euler–Lagrange derivation above and SciPy in test_plant.py.
    let f = |y: &State<3, 4>| plant::state_derivative(&arm, None, y, &tau).unwrap();
    let mut y = plant::pack(&start);
    let h = 1e-5;
    for _ in 0..100_000 {
        let k1 = f(&y);
        let k2 = f(&(y + k1 * (h / 2.0)));
        let k3 = f(&(y + k2 * (h / 2.0)));
        let k4 = f(&(y + k3 * h));
        y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    let q_rk4: SVector<f64, 3> = y.column(0).into_owned();
    let error = (q_plant - q_rk4).abs().max();
    println!("rigid reference: final q = [{:?}, {:?}, {:?}] rad, |plant - RK4| = {error:.3e}", q_plant[0], q_plant[1], q_plant[2]);
    assert!(error < 1e-8, "plant {q_plant:?} vs RK4 {q_rk4:?}");
}

// ---------------------------------------------------------------------------------------------
// The unit: table, errors, state round trips, allocations.

#[test]
fn table_has_the_documented_variables() {
    for joints in [2, 3, 7] {
        let (spec, layout) = plant::table(joints);
        assert_eq!(spec.model_identifier, "FlexArm");
        assert_eq!(spec.model_name, "FlexArm");
        assert_eq!(layout.variable_count, spec.variables.len());
        for (index, v) in spec.variables.iter().enumerate() {
            assert_eq!(v.value_reference as usize, index);
            if v.causality == Causality::Output {
                assert_eq!(v.dependencies, Some(Vec::new()), "{} must not depend on an input", v.name);
            }
            let allowed = ["rad", "rad/s", "N.m", "m", "m/s", "kg", "kg.m2", "N.m/rad", "N.m.s/rad", "m/s2", "J", "1", "s", "N", "N/m", "s/m"];
            if let Some(unit) = v.unit {
                assert!(allowed.contains(&unit), "{}: unit {unit}", v.name);
            }
            // Importers show and convert units: every Real has one ("1" for pure numbers).
            assert!(v.kind != flexarm::units::Kind::Real || v.unit.is_some(), "{} has no unit", v.name);
        }
        let by = |name: &str| spec.by_name(name).unwrap_or_else(|| panic!("missing {name}"));
        for i in 1..=joints {
            for (name, unit, start) in [
                (format!("link[{i}].length"), Some("m"), Some(1.0)),
                (format!("link[{i}].mass"), Some("kg"), Some(10.0)),
                (format!("link[{i}].com"), Some("m"), Some(1.0)),
                (format!("link[{i}].inertia"), Some("kg.m2"), Some(0.0)),
                (format!("joint[{i}].elastic"), None, Some(1.0)),
                (format!("joint[{i}].stiffness"), Some("N.m/rad"), Some(100.0)),
                (format!("joint[{i}].damping"), Some("N.m.s/rad"), Some(0.0)),
                (format!("motor[{i}].inertia"), Some("kg.m2"), Some(1.0)),
                (format!("joint[{i}].viscous"), Some("N.m.s/rad"), Some(0.0)),
                (format!("joint[{i}].coulomb"), Some("N.m"), Some(0.0)),
                (format!("dq_start[{i}]"), Some("rad/s"), Some(0.0)),
                (format!("dqm_start[{i}]"), Some("rad/s"), Some(0.0)),
                (format!("tau[{i}]"), Some("N.m"), Some(0.0)),
                (format!("q[{i}]"), Some("rad"), None),
                (format!("dq[{i}]"), Some("rad/s"), None),
                (format!("qm[{i}]"), Some("rad"), None),
                (format!("dqm[{i}]"), Some("rad/s"), None),
                (format!("spring_torque[{i}]"), Some("N.m"), None),
            ] {
                let v = by(&name);
                assert_eq!((v.unit, v.start), (unit, start), "{name}");
            }
            assert_eq!(by(&format!("joint[{i}].elastic")).kind, Kind::Boolean);
            assert_eq!(by(&format!("tau[{i}]")).causality, Causality::Input);
            assert_eq!(by(&format!("q_start[{i}]")).display_unit, Some("deg"));
        }
        for name in ["friction.coulomb_velocity", "gravity[1]", "gravity[2]", "qm_start_relaxed", "solver.rtol", "solver.atol", "solver.max_steps", "tip[1]", "tip[2]", "tip_velocity[1]", "tip_velocity[2]", "energy"] {
            by(name);
        }
        assert_eq!(by("solver.max_steps").kind, Kind::Integer);
        assert_eq!(by("solver.rtol").start, Some(1e-10));
        assert_eq!(by("solver.atol").start, Some(1e-12));
        assert_eq!(by("friction.coulomb_velocity").start, Some(1e-3));
    }
    let spec = plant::spec(3);
    let start: Vec<f64> = (1..=3).map(|i| spec.by_name(&format!("q_start[{i}]")).unwrap().start.unwrap().to_degrees()).collect();
    for (a, b) in start.iter().zip([60.0, -120.0, 60.0]) {
        assert!((a - b).abs() < 1e-12);
    }
    assert_eq!(<Plant<3> as Unit>::spec_for(3), spec);
}

#[test]
fn initialization_writes_outputs_and_rejects_bad_values() {
    let (plant, values) = initialised::<3>(|_, _| {});
    let l = plant.layout().clone();
    // Thesis start, springs relaxed, at rest: the tip of a [60, −120, 60]° arm of 1 m links.
    let q = deg([60.0, -120.0, 60.0]);
    let tip = arm::tip(plant.params(), &q);
    assert!((values.get(l.tip[0]) - tip.x).abs() < 1e-15 && (values.get(l.tip[1]) - tip.y).abs() < 1e-15);
    assert!((values.get(l.tip[0]) - 2.0).abs() < 1e-12 && values.get(l.tip[1]).abs() < 1e-12);
    for i in 0..3 {
        assert_eq!(values.get(l.qm[i]), values.get(l.q[i]));
        assert_eq!(values.get(l.spring_torque[i]), 0.0);
    }
    assert_eq!(values.get(l.energy), 0.0);

    let error_of = |edit: &dyn Fn(&mut Values, &PlantLayout)| -> String {
        let mut plant = <Plant<3> as Unit>::new();
        let mut values = <Plant<3> as Unit>::spec_for(3).start_values();
        edit(&mut values, &plant.layout().clone());
        match plant.initialize(&mut values, 0.0, &mut Vec::new()) {
            Err(UnitError::Error(message)) => message,
            other => panic!("expected an error, got {other:?}"),
        }
    };
    assert_eq!(error_of(&|v, l| v.set(l.arm.length[1], -1.0)), "link[2].length = -1 is invalid: it must be finite and > 0");
    assert!(error_of(&|v, l| v.set(l.arm.stiffness[0], 0.0)).starts_with("joint[1].stiffness = 0"));
    assert!(error_of(&|v, l| v.set(l.start.q_start[2], f64::NAN)).starts_with("q_start[3] = NaN"));
    assert!(error_of(&|v, l| v.set(l.start.dq_start[0], f64::INFINITY)).starts_with("dq_start[1] = inf"));
    assert!(error_of(&|v, l| {
        v.set(l.start.qm_start_relaxed, 0.0);
        v.set(l.start.qm_start[1], f64::NAN)
    })
    .starts_with("qm_start[2] = NaN"));
    assert!(error_of(&|v, l| v.set(l.solver.rtol, -1.0)).starts_with("solver.rtol"));
    assert!(error_of(&|v, l| v.set(l.solver.max_steps, 0.0)).starts_with("solver.max_steps"));
    assert!(error_of(&|v, l| v.set(l.arm.gravity.unwrap()[1], f64::NAN)).starts_with("gravity[2]"));
    // qm_start of a rigid joint is ignored.
    let (plant, _) = initialised::<3>(|v, l| {
        v.set(l.start.qm_start_relaxed, 0.0);
        v.set(l.arm.elastic[1], 0.0);
        v.set(l.start.qm_start[1], f64::NAN);
        v.set(l.start.qm_start[0], 1.0);
    });
    assert_eq!(plant.state().qm[1], plant.state().q[1]);
    assert_eq!(plant.state().qm[0], 1.0);
    // A table of the wrong size.
    let mut plant = <Plant<3> as Unit>::new();
    let mut values = plant::spec(4).start_values();
    assert!(matches!(plant.initialize(&mut values, 0.0, &mut Vec::new()), Err(UnitError::Error(_))));
}

#[test]
fn failed_steps_leave_the_unit_unchanged() {
    let (mut plant, mut values) = initialised::<3>(|v, l| v.set(l.tau[0], 2.0));
    run(&mut plant, &mut values, 0.0, 1e-3, 10);
    let l = plant.layout().clone();
    let before = postcard::to_allocvec(&plant).unwrap();
    let values_before = values.clone();

    values.set(l.tau[1], f64::NAN);
    match plant.step(&mut values, 0.01, 1e-3, &mut Vec::new()) {
        Err(UnitError::Error(message)) => assert!(message.starts_with("tau[2] = NaN"), "{message}"),
        other => panic!("expected an error, got {other:?}"),
    }
    assert_eq!(postcard::to_allocvec(&plant).unwrap(), before);
    values.set(l.tau[1], 0.0);
    assert_eq!(values, values_before);

    // A step the integrator cannot finish within solver.max_steps: Discard, nothing changed.
    let (mut plant, mut values) = initialised::<3>(|v, l| {
        v.set(l.solver.max_steps, 5.0);
        v.set(l.tau[0], 2.0);
    });
    let before = postcard::to_allocvec(&plant).unwrap();
    let values_before = values.clone();
    assert!(matches!(plant.step(&mut values, 0.0, 10.0, &mut Vec::new()), Err(UnitError::Discard(_))));
    assert_eq!(postcard::to_allocvec(&plant).unwrap(), before);
    assert_eq!(values, values_before);
    // The same unit still steps normally.
    plant.step(&mut values, 0.0, 1e-3, &mut Vec::new()).unwrap();
}

#[test]
fn fmu_state_restores_bit_for_bit() {
    let (mut plant, mut values) = initialised::<3>(|v, l| {
        v.set(l.tau[0], 1.5);
        v.set(l.tau[2], -0.5);
        v.set(l.arm.gravity.unwrap()[1], -9.81);
        v.set(l.arm.elastic[1], 0.0);
        v.set(l.arm.viscous[0], 0.1);
        v.set(l.arm.coulomb[2], 0.3);
    });
    run(&mut plant, &mut values, 0.0, 1e-3, 123);
    let saved = postcard::to_allocvec(&plant).unwrap();
    let cloned = plant.clone();
    let saved_values = values.clone();
    let t = run(&mut plant, &mut values, 0.123, 1e-3, 200);

    let mut restored: Plant<3> = postcard::from_bytes(&saved).unwrap();
    let mut restored_values = saved_values.clone();
    run(&mut restored, &mut restored_values, 0.123, 1e-3, 200);
    let mut copy = cloned;
    let mut copy_values = saved_values;
    run(&mut copy, &mut copy_values, 0.123, 1e-3, 200);
    assert!(t > 0.3);
    let bits = |v: &Values| v.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&restored_values), bits(&values));
    assert_eq!(bits(&copy_values), bits(&values));
    assert_eq!(postcard::to_allocvec(&restored).unwrap(), postcard::to_allocvec(&plant).unwrap());
}

#[test]
fn do_step_does_not_allocate() {
    for rigid in [false, true] {
        let (mut plant, mut values) = initialised::<3>(|v, l| {
            v.set(l.tau[0], 1.0);
            v.set(l.tau[1], -2.0);
            v.set(l.arm.coulomb[1], 0.2);
            v.set(l.arm.gravity.unwrap()[1], -9.81);
            if rigid {
                for i in 0..3 {
                    v.set(l.arm.elastic[i], 0.0);
                }
            }
        });
        let mut log = Vec::new();
        plant.step(&mut values, 0.0, 1e-3, &mut log).unwrap();
        let before = allocations();
        let mut t = 1e-3;
        for _ in 0..500 {
            plant.step(&mut values, t, 1e-3, &mut log).unwrap();
            t += 1e-3;
        }
        let counted = allocations() - before;
        assert_eq!(counted, 0, "doStep allocated {counted} times (rigid: {rigid})");
    }
}

#[test]
fn seven_joint_plant_runs() {
    let (mut plant, mut values) = initialised::<7>(|v, l| {
        v.set(l.tau[0], 1.0);
        v.set(l.arm.elastic[3], 0.0);
    });
    let l = plant.layout().clone();
    let e0 = values.get(l.energy);
    assert_eq!(e0, 0.0);
    run(&mut plant, &mut values, 0.0, 1e-3, 100);
    assert!(values.get(l.energy) > 0.0, "the torque does work");
    // The default 7-joint start is not singular: J Jᵀ is invertible.
    let q = SVector::<f64, 7>::from_fn(|i, _| plant::default_start_angle(i));
    let j = arm::jacobian(plant.params(), &q);
    assert!((j * j.transpose()).determinant() > 1e-3);
}

/// Keep the solver's public API in use from outside the crate.
#[test]
fn solver_is_usable_on_its_own() {
    let mut solver = Dopri5::new(SolverOptions { rtol: 1e-12, atol: 1e-14, ..SolverOptions::default() });
    let mut y = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let report = solver.integrate(|_t, y: &SMatrix<f64, 1, 2>| Ok(SMatrix::<f64, 1, 2>::new(y[1], -y[0])), 0.0, &mut y, PI).unwrap();
    assert_eq!(report.time, PI);
    assert!((y[0] + 1.0).abs() < 1e-11 && y[1].abs() < 1e-11);
    assert!(solver.next_step().is_some());
}

#[test]
fn controller_and_trajectory_steps_do_not_allocate() {
    use flexarm::units::hybrid::{self, HybridCartesianJoint};
    use flexarm::units::trajectory::CartesianTrajectory;
    let (spec, layout) = hybrid::build(3);
    let mut values = spec.start_values();
    let mut controller = HybridCartesianJoint::<3>::new();
    let mut log = Vec::new();
    controller.initialize(&mut values, 0.0, &mut log).unwrap();
    // A moving reference and a deflected motor so that the law does real work.
    values.set(layout.xd[1][0], -0.2);
    values.set(layout.qm[1], values.get(layout.qm[1]) + 0.01);
    let mut trajectory = CartesianTrajectory::<2>::new();
    let mut path_values = CartesianTrajectory::<2>::spec_for(3).start_values();
    trajectory.initialize(&mut path_values, 0.0, &mut log).unwrap();

    let before = allocations();
    let h = 1e-3;
    for k in 0..500 {
        let t = k as f64 * h;
        controller.update_outputs(&mut values, t, &mut Vec::new()).unwrap();
        controller.step(&mut values, t, h, &mut log).unwrap();
        trajectory.update_outputs(&mut path_values, t, &mut Vec::new()).unwrap();
        trajectory.step(&mut path_values, t, h, &mut log).unwrap();
    }
    let counted = allocations() - before;
    assert_eq!(counted, 0, "controller/trajectory steps allocated {counted} times");
    assert!(values.get(layout.tau[0]).abs() > 0.0);
}

#[test]
fn ignored_motor_start_values_are_reported() {
    let mut plant = <Plant<3> as Unit>::new();
    let layout = plant.layout().clone();
    let mut values = <Plant<3> as Unit>::spec_for(3).start_values();
    let mut log = Vec::new();
    plant.initialize(&mut values, 0.0, &mut log).unwrap();
    assert!(log.is_empty(), "{log:?}");

    values.set(layout.start.qm_start[1], 0.3);
    plant.initialize(&mut values, 0.0, &mut log).unwrap();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].category, "logStatusWarning");
    assert!(log[0].message.contains("qm_start[2]"), "{}", log[0].message);
    // The spring still starts relaxed, as documented.
    assert_eq!(values.get(layout.qm[1]), values.get(layout.q[1]));

    log.clear();
    values.set(layout.start.qm_start_relaxed, 0.0);
    plant.initialize(&mut values, 0.0, &mut log).unwrap();
    assert!(log.is_empty());
    assert_eq!(values.get(layout.qm[1]), 0.3);
}

/// A doStep under the same torques as the last one reuses its final derivative as the first
/// stage: the trajectory must be bit-identical to one whose unit starts every step afresh (a
/// serialised and restored FMU state carries no such cache), torques held and changed alike.
#[test]
fn reusing_the_last_stage_changes_no_bit() {
    let setup = |values: &mut Values, l: &PlantLayout| {
        for (i, rate) in [0.3, -0.4, 0.5].into_iter().enumerate() {
            values.set(l.start.dq_start[i], rate);
        }
    };
    let (mut reusing, mut values) = initialised::<3>(setup);
    let (mut fresh, mut fresh_values) = initialised::<3>(setup);
    let l = reusing.layout().clone();
    let mut log = Vec::new();
    for k in 0..200 {
        // Held for 50 steps at a time, then changed.
        let torques = SVector::<f64, 3>::new(2.0, -1.0, 0.5) * (1.0 + (k / 50) as f64);
        set_tau(&mut values, &l, &torques);
        set_tau(&mut fresh_values, &l, &torques);
        let t = k as f64 * 1e-3;
        reusing.step(&mut values, t, 1e-3, &mut log).expect("step");
        fresh = postcard::from_bytes(&postcard::to_allocvec(&fresh).unwrap()).unwrap();
        fresh.step(&mut fresh_values, t, 1e-3, &mut log).expect("step");
        assert_eq!(reusing.state(), fresh.state(), "step {k}");
    }
}
