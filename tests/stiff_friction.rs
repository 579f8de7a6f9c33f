//! Stiff friction: Coulomb friction at the default `friction.coulomb_velocity` (1e-3 rad/s) on
//! the thesis arm and on a light one, integrated as the plant's doStep integrates it (its
//! `state_derivative`, its default solver options, one solver carried across 1 ms calls).
//! The cost is the number of right-hand-side evaluations the solver reports, against the
//! same arm without Coulomb friction left alone for the same 5 s.
//!
//! The smoothed law `coulomb·tanh(rate/coulomb_velocity)` failed both ways here: a torque of
//! 0.99·coulomb made a rigid joint creep at 2.6e-3 rad/s (vc·atanh 0.99), and a stuck motor of
//! 1e-3 kg·m² cost up to 60× the frictionless run. The plant now uses stick–slip friction
//! (`arm::stick_slip_accelerations`).
use flexarm::arm::{ArmParams, ArmState};
use flexarm::solver::{Dopri5, SolverOptions};
use flexarm::units::plant::{self, DEFAULT_ATOL, DEFAULT_MAX_STEP, DEFAULT_MAX_STEPS, DEFAULT_RTOL, pack, state_derivative, unpack};
use nalgebra::SVector;

const N: usize = 3;

struct Run {
    rhs_evaluations: usize,
    final_state: ArmState<f64, N>,
    max_rate_last_second: f64,
}

/// 5 s of 1 ms communication steps, as the plant's doStep takes them (one solver carried
/// across the calls, its step-size memory included).
fn run(arm: &ArmParams<N>, start: ArmState<f64, N>, tau: SVector<f64, N>) -> Result<Run, String> {
    let options = SolverOptions { rtol: DEFAULT_RTOL, atol: DEFAULT_ATOL, max_steps: DEFAULT_MAX_STEPS as usize, max_step: DEFAULT_MAX_STEP, ..SolverOptions::default() };
    let mut solver = Dopri5::new(options);
    let mut y = pack(&start);
    let mut rhs_evaluations = 0;
    let mut max_rate_last_second = 0.0f64;
    let h = 1e-3;
    for k in 0..5000 {
        let t = k as f64 * h;
        let report = solver
            .integrate(|_t, y| state_derivative(arm, None, y, &tau), t, &mut y, t + h)
            .map_err(|e| format!("t = {t}: {e}"))?;
        rhs_evaluations += report.rhs_evaluations;
        if k >= 4000 {
            let s = unpack(&y);
            max_rate_last_second = max_rate_last_second.max(s.dq.amax()).max(s.dqm.amax());
        }
    }
    Ok(Run { rhs_evaluations, final_state: unpack(&y), max_rate_last_second })
}

const DEFAULT_COULOMB_VELOCITY: f64 = 1e-3;

/// Links of 0.05 kg and rotors of 0.001 kg·m².
fn light_arm() -> ArmParams<N> {
    let mut arm = ArmParams::<N>::thesis();
    arm.mass = SVector::repeat(0.05);
    arm.motor_inertia = SVector::repeat(0.001);
    arm
}

/// The Coulomb torques: enough to stop 0.5 rad/s within about a second, scaled with the mass.
fn coulomb_of(arm: &ArmParams<N>) -> SVector<f64, N> {
    SVector::<f64, N>::new(100.0, 60.0, 20.0) * (arm.mass[0] / 10.0)
}

fn arms() -> Vec<(String, ArmParams<N>)> {
    let mut arms = Vec::new();
    for (name, base) in [("thesis", ArmParams::<N>::thesis()), ("light", light_arm())] {
        assert_eq!(base.coulomb_velocity, DEFAULT_COULOMB_VELOCITY);
        let rigid = base.clone().rigid();
        arms.push((format!("{name} rigid"), rigid));
        // Spring damping about critical for the arm's largest link inertia (m·(1² + 2² + 3²)),
        // so that the links settle and the springs stop driving the motors.
        let mut elastic = base;
        elastic.spring_damping = SVector::repeat(2.0 * (elastic.stiffness[0] * elastic.mass[0] * 14.0).sqrt());
        arms.push((format!("{name} elastic"), elastic));
    }
    arms
}

fn start(rate: f64) -> ArmState<f64, N> {
    let q = SVector::<f64, N>::from_fn(|i, _| plant::default_start_angle(i));
    ArmState { q, dq: SVector::repeat(rate), qm: q, dqm: SVector::repeat(rate) }
}

/// The rates the friction acts on: a rigid joint's, an elastic joint's motor.
fn friction_rates(arm: &ArmParams<N>, s: &ArmState<f64, N>) -> SVector<f64, N> {
    SVector::from_fn(|i, _| if arm.elastic[i] { s.dqm[i] } else { s.dq[i] })
}

fn check(name: &str, arm: &ArmParams<N>, start: ArmState<f64, N>, tau: SVector<f64, N>) {
    let mut with_friction = arm.clone();
    with_friction.coulomb = coulomb_of(arm);
    let run_with = run(&with_friction, start, tau).unwrap_or_else(|e| panic!("{name}: the step failed (a discard): {e}"));
    let run_without = run(arm, start, SVector::zeros()).unwrap_or_else(|e| panic!("{name} frictionless: {e}"));
    let rates = friction_rates(arm, &run_with.final_state);
    assert!(rates.amax() < 1e-3, "{name}: not stuck, rates {rates:?}");
    if !arm.elastic.iter().any(|&e| e) {
        assert!(run_with.max_rate_last_second < 1e-3, "{name}: moved at {} rad/s in the last second", run_with.max_rate_last_second);
    }
    let ratio = run_with.rhs_evaluations as f64 / run_without.rhs_evaluations as f64;
    eprintln!("{name}: {} RHS evaluations against {} without friction: {ratio:.2}x; final rates {:.2e}", run_with.rhs_evaluations, run_without.rhs_evaluations, rates.amax());
    assert!(ratio <= 20.0, "{name}: cost {ratio:.1}x the frictionless run");
}

#[test]
fn a_joint_coming_to_rest_sticks_at_the_default_coulomb_velocity() {
    for (name, arm) in arms() {
        check(&format!("{name}, from 0.5 rad/s"), &arm, start(0.5), SVector::zeros());
    }
}

#[test]
fn a_torque_just_under_breakaway_does_not_move_the_joint() {
    for (name, arm) in arms() {
        let tau = coulomb_of(&arm) * 0.99;
        check(&format!("{name}, 0.99 of breakaway"), &arm, start(0.0), tau);
    }
}

#[test]
fn a_torque_over_breakaway_moves_the_joint() {
    // The other side of the threshold: the same tests would pass for a law that never lets go.
    for (name, arm) in arms() {
        let mut with_friction = arm.clone();
        with_friction.coulomb = coulomb_of(&arm);
        let s = run(&with_friction, start(0.0), coulomb_of(&arm) * 1.2).unwrap().final_state;
        let rates = friction_rates(&arm, &s);
        assert!(rates.iter().any(|r| r.abs() > 1e-2), "{name}: 1.2 of breakaway did not move it: {rates:?}");
    }
}
