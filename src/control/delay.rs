//! Inputs that are one communication step old, and what a controller does about it.
//!
//! A Jacobi master (libcosim, fmpy's SSP runner) sets every input, steps every unit, then reads
//! the outputs, with no input set between the step and the read: a direct-feedthrough output
//! read at t_{k+1} is computed from the inputs of t_k. The torque then lags one step and the
//! tracking error grows ∝ h. A controller that knows how old its inputs are predicts them:
//! - measurements of the arm: integrate its own model under the torque it applied over the
//!   lag (the master held it, so the model sees what the arm saw) — [`predict_arm`];
//! - a reference given as a jet (x_d, ẋ_d, …): its Taylor polynomial — [`taylor_shift`].
//!
//! How old an input group is comes from [`InputAge`]: the chosen [`InputDelay`], or, in auto
//! mode, whether the master set the group since the last step.
use crate::arm::ArmState;
use crate::arm::task::TaskArm;
use crate::solver::{RhsError, SolverError, rk4};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

pub use crate::math::jets::taylor_shift;

/// How old the inputs are when outputs are computed after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InputDelay {
    /// The master sets the inputs between a step and the read (Gauss–Seidel): no prediction.
    Current,
    /// The inputs are those of the last step's start (Jacobi): predicted across that step.
    OneStep,
    /// Per input group: set since the last step → current; not set after at least one step
    /// → one step old (the last step's size).
    Auto,
}

/// Which torque a controller hands the master to hold over the coming step.
///
/// A master holds a unit's output constant over the step (zero-order hold), while the law's
/// torque moves along the step: held at the step's start it lags the law by h/2 on average, and
/// the tracking error it leaves is ∝ h. Extrapolated to the step's middle from the law's last two
/// values, τ_k + (τ_k − τ_{k−1})/2, it is the step's average to O(h²), and so is the error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TorqueHold {
    /// The law's torque at the communication point (the thesis' sampled law).
    StepStart,
    /// The law's torque extrapolated linearly to the middle of the coming step, taken as long as
    /// the last one; the step's start value until the law has been evaluated after a step. A
    /// reference one step old is then shifted with its next derivative estimated
    /// ([`ReferenceHistory`]), so that a Jacobi master's error is ∝ h² too.
    MidStep,
}

/// Which input groups the master set since the last step, and that step's size. Groups are
/// numbered by the unit (at most 32).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InputAge {
    set_since_step: u32,
    last_step: Option<f64>,
}

impl InputAge {
    /// The master wrote (some input of) `group`.
    pub fn note_set(&mut self, group: usize) {
        assert!(group < 32, "input group {group} out of range");
        self.set_since_step |= 1 << group;
    }

    /// A step of `step_size` was completed: every group becomes unset.
    pub fn stepped(&mut self, step_size: f64) {
        self.set_since_step = 0;
        self.last_step = Some(step_size);
    }

    /// How far behind the current time the inputs of `group` are (None: current). Before the
    /// first step they are current whatever the mode: there is nothing they could lag behind.
    pub fn lag(&self, delay: InputDelay, group: usize) -> Option<f64> {
        let h = self.last_step?;
        match delay {
            InputDelay::Current => None,
            InputDelay::OneStep => Some(h),
            InputDelay::Auto => (self.set_since_step & (1 << group) == 0).then_some(h),
        }
    }
}

/// What a controller unit remembers about the age of its inputs and the torque the plant held.
///
/// The torque held over a step is the first one computed after the step before it: what
/// either kind of master hands to the plant (a Gauss–Seidel master reads it after setting the
/// inputs, a Jacobi master right after the step). A later read, after the master has set the
/// inputs (a Jacobi master recording outputs), does not reach the plant before the next step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DelayState<const N: usize> {
    pub delay: InputDelay,
    pub age: InputAge,
    /// The torque held over the last step.
    pub held_tau: SVector<f64, N>,
    /// The first torque computed since the last step (or since initialization), as handed out.
    pub first_output: Option<SVector<f64, N>>,
    pub hold: TorqueHold,
    /// The law's torque behind `first_output`, and the one of the step before (for
    /// [`TorqueHold::MidStep`]; None where the torque came from no law).
    first_law: Option<SVector<f64, N>>,
    previous_law: Option<SVector<f64, N>>,
}

impl<const N: usize> DelayState<N> {
    pub fn new(delay: InputDelay, hold: TorqueHold) -> Self {
        Self { delay, age: InputAge::default(), held_tau: SVector::zeros(), first_output: None, hold, first_law: None, previous_law: None }
    }

    /// How old the inputs of `group` are (None: current).
    pub fn lag(&self, group: usize) -> Option<f64> {
        self.age.lag(self.delay, group)
    }

    /// The law gave `law_tau` for the outputs: the torque to hand out, by the hold.
    pub fn output(&mut self, law_tau: &SVector<f64, N>) -> SVector<f64, N> {
        let law_at_start = *self.first_law.get_or_insert(*law_tau);
        let tau = match (self.hold, self.previous_law) {
            // The slope from the last step's start to this one's, the same for every read in the step.
            (TorqueHold::MidStep, Some(previous)) => law_tau + (law_at_start - previous) * 0.5,
            _ => *law_tau,
        };
        self.first_output.get_or_insert(tau);
        tau
    }

    /// A torque that no law gave (a fallback) was handed out: the next extrapolation starts afresh.
    pub fn output_unheld(&mut self, tau: &SVector<f64, N>) {
        self.first_output.get_or_insert(*tau);
        self.first_law = None;
        self.previous_law = None;
    }

    /// The torque the plant holds over the step about to be taken (`last_output` if no output
    /// was computed since the last step).
    pub fn held_over_step(&self, last_output: SVector<f64, N>) -> SVector<f64, N> {
        self.first_output.unwrap_or(last_output)
    }

    /// A step of `step_size` under `held` was completed.
    pub fn stepped(&mut self, step_size: f64, held: SVector<f64, N>) {
        self.held_tau = held;
        self.first_output = None;
        self.previous_law = self.first_law.take();
        self.age.stepped(step_size);
    }
}

/// The reference jet's highest derivative at the last two doSteps. A reference one step old is
/// shifted by its Taylor polynomial, which lacks the next derivative: held at its old value, the
/// highest one is off by x⁽ᴷ⁾h, an error ∝ h in what the law feeds forward. The difference of the
/// last two estimates that next derivative, and the shift's error becomes ∝ h². Kept only with
/// [`TorqueHold::MidStep`] (`estimate_next`); otherwise the shift is the plain Taylor polynomial.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceHistory<const M: usize> {
    estimate_next: bool,
    last: Option<SVector<f64, M>>,
    before: Option<SVector<f64, M>>,
    step: f64,
}

impl<const M: usize> ReferenceHistory<M> {
    pub fn new(hold: TorqueHold) -> Self {
        Self { estimate_next: hold == TorqueHold::MidStep, ..Self::default() }
    }

    /// A doStep of `step_size` from the reference whose highest derivative is `top()` (asked
    /// only when the history is kept).
    pub fn stepped(&mut self, top: impl FnOnce() -> SVector<f64, M>, step_size: f64) {
        if self.estimate_next {
            self.before = self.last.replace(top());
            self.step = step_size;
        }
    }

    /// The jet `lag` later: its Taylor polynomial, plus the estimated next derivative's terms
    /// when the jet is the one of the last doStep (not set since).
    pub fn shift<const K: usize>(&self, jet: &[SVector<f64, M>; K], lag: f64) -> [SVector<f64, M>; K] {
        let mut shifted = taylor_shift(jet, lag);
        let same = |a: &SVector<f64, M>, b: &SVector<f64, M>| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits());
        if let (Some(last), Some(before)) = (self.last, self.before)
            && self.step > 0.0
            && same(&last, &jet[K - 1])
        {
            let next = (last - before) / self.step;
            // lagᵐ/m! for m = 1 … K.
            let mut coefficient = 1.0;
            for m in 1..=K {
                coefficient *= lag / m as f64;
                shifted[K - m] += next * coefficient;
            }
        }
        shifted
    }
}

/// The arm's state `dt` after `state`, by the model's forward dynamics (those of
/// [`crate::arm::accelerations`], from [`crate::arm::recursive`]'s D, C, G)
/// under the motor torques `tau` held over the interval (a master's zero-order hold), in `steps`
/// RK4 steps. No tip force: the model knows of none.
pub fn predict_arm<const N: usize, const M: usize, A: TaskArm<N, M>>(
    model: &A,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    dt: f64,
    steps: usize,
) -> Result<ArmState<f64, N>, SolverError> {
    predict_arm_with_force(model, state, tau, &SVector::zeros(), dt, steps)
}

/// As [`predict_arm`], with a tip force held over the interval too (a measured contact force).
pub fn predict_arm_with_force<const N: usize, const M: usize, A: TaskArm<N, M>>(
    model: &A,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &SVector<f64, M>,
    dt: f64,
    steps: usize,
) -> Result<ArmState<f64, N>, SolverError> {
    // Columns q, q̇, q_m, q̇_m.
    let unpack = |y: &SMatrix<f64, N, 4>| ArmState { q: y.column(0).into_owned(), dq: y.column(1).into_owned(), qm: y.column(2).into_owned(), dqm: y.column(3).into_owned() };
    let mut y = SMatrix::<f64, N, 4>::from_columns(&[state.q, state.dq, state.qm, state.dqm]);
    let free_tip = *tip_force == SVector::<f64, M>::zeros();
    let rhs = |_t: f64, y: &SMatrix<f64, N, 4>| {
        let s = unpack(y);
        // The model by its recursions (for the planar arm `arm::recursive`'s, the dense model's to rounding).
        let (ddq, ddqm) = model
            .accelerations_with_force(&model.pose(&s.q), &s, tau, (!free_tip).then_some(tip_force))
            .ok_or(RhsError("the model's inertia matrix is not positive definite"))?;
        Ok(SMatrix::<f64, N, 4>::from_columns(&[s.dq, ddq, s.dqm, ddqm]))
    };
    rk4(rhs, 0.0, &mut y, dt, steps)?;
    Ok(unpack(&y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{self, ArmParams};
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn age_by_mode() {
        let mut age = InputAge::default();
        for delay in [InputDelay::Current, InputDelay::OneStep, InputDelay::Auto] {
            assert_eq!(age.lag(delay, 0), None, "{delay:?} before any step");
        }
        age.note_set(1);
        age.stepped(2e-3);
        assert_eq!(age.lag(InputDelay::Current, 0), None);
        assert_eq!(age.lag(InputDelay::OneStep, 0), Some(2e-3));
        assert_eq!(age.lag(InputDelay::Auto, 0), Some(2e-3));
        assert_eq!(age.lag(InputDelay::Auto, 1), Some(2e-3), "a set before the step does not count");
        age.note_set(1);
        assert_eq!(age.lag(InputDelay::Auto, 1), None);
        assert_eq!(age.lag(InputDelay::Auto, 0), Some(2e-3));
        assert_eq!(age.lag(InputDelay::OneStep, 1), Some(2e-3), "one step means one step, set or not");
        age.stepped(1e-3);
        assert_eq!(age.lag(InputDelay::Auto, 1), Some(1e-3), "the last step's size");
    }

    /// Mid-step: for a torque linear in time the handed-out value is the law's at the middle of
    /// the coming step, for every read in the step; a step without a read starts afresh.
    #[test]
    fn mid_step_hold_of_a_ramp() {
        let law = |t: f64| Vector2::new(2.0 + 3.0 * t, -1.0 - 0.5 * t);
        let h = 1e-3;
        let mut state = DelayState::<2>::new(InputDelay::Current, TorqueHold::MidStep);
        assert_eq!(state.output(&law(0.0)), law(0.0), "no slope before a step");
        state.stepped(h, law(0.0));
        for k in 1..4 {
            let t = k as f64 * h;
            let first = state.output(&law(t));
            assert!((first - law(t + h / 2.0)).amax() < 1e-12, "{first} at step {k}");
            // A later read (other inputs) keeps the step's slope.
            let later = state.output(&(law(t) + Vector2::new(1.0, 0.0)));
            assert!((later - law(t + h / 2.0) - Vector2::new(1.0, 0.0)).amax() < 1e-12);
            assert_eq!(state.held_over_step(Vector2::zeros()), first, "the plant holds the first");
            state.stepped(h, first);
        }
        state.stepped(h, Vector2::zeros());
        let t = 5.0 * h;
        assert_eq!(state.output(&law(t)), law(t), "no read in the last step: no slope");
        let mut start = DelayState::<2>::new(InputDelay::Current, TorqueHold::StepStart);
        start.output(&law(0.0));
        start.stepped(h, law(0.0));
        assert_eq!(start.output(&law(h)), law(h));
    }

    /// A polynomial one degree above the jet's: the plain Taylor shift misses its top term, the
    /// shift with the estimated next derivative is exact (backward differences of a linear top
    /// derivative are exact), and only for the jet of the last doStep.
    #[test]
    fn reference_shift_with_the_next_derivative() {
        // x(t) = t⁵ (one coordinate) and 2 − t⁵ (the other), jet up to x⁽⁴⁾.
        let jet_at = |t: f64| -> [Vector2<f64>; 5] {
            let p = [t.powi(5), 5.0 * t.powi(4), 20.0 * t.powi(3), 60.0 * t * t, 120.0 * t];
            std::array::from_fn(|j| Vector2::new(p[j], if j == 0 { 2.0 - p[0] } else { -p[j] }))
        };
        let h = 1e-2;
        let mut history = ReferenceHistory::<2>::new(TorqueHold::MidStep);
        let mut plain_history = ReferenceHistory::<2>::new(TorqueHold::StepStart);
        for t in [0.3, 0.3 + h] {
            history.stepped(|| jet_at(t)[4], h);
            plain_history.stepped(|| unreachable!("no history kept for step_start"), h);
        }
        let old = jet_at(0.3 + h);
        let exact = jet_at(0.3 + 2.0 * h);
        let estimated = history.shift(&old, h);
        let plain = plain_history.shift(&old, h);
        for j in 0..5 {
            assert!((estimated[j] - exact[j]).amax() < 1e-12 * exact[j].amax().max(1.0), "x^({j})");
            // The missing term is x⁽⁵⁾ h^(5−j)/(5−j)! = 120 h^(5−j)/(5−j)!.
            let missing = 120.0 * h.powi(5 - j as i32) / (1..=5 - j).product::<usize>() as f64;
            assert!(((plain[j] - exact[j]).amax() / missing - 1.0).abs() < 1e-3, "the plain shift misses the top term at x^({j})");
        }
        assert_eq!(plain, taylor_shift(&old, h));
        // A jet that is not the last doStep's (the master set it since): no estimate.
        let fresh = jet_at(0.3 + 2.0 * h);
        assert_eq!(history.shift(&fresh, h), taylor_shift(&fresh, h));
    }

    /// Against an independent integration of the same arm: a fine explicit midpoint rule on the
    /// thesis arm's equations under a constant torque.
    #[test]
    fn prediction_follows_the_arm() {
        let model = ArmParams::<3>::thesis();
        let state = ArmState {
            q: Vector3::new(1.0, -2.0, 1.1),
            dq: Vector3::new(0.3, -0.2, 0.5),
            qm: Vector3::new(1.02, -2.01, 1.09),
            dqm: Vector3::new(0.25, -0.1, 0.6),
        };
        let tau = Vector3::new(3.0, -1.0, 0.5);
        let dt = 1e-3;
        let predicted = predict_arm(&model, &state, &tau, dt, 4).unwrap();
        let mut s = state;
        let n = 4000;
        let h = dt / n as f64;
        let derivative = |s: &ArmState<f64, 3>| {
            let (ddq, ddqm) = arm::accelerations(&model, s, &tau, &Vector2::zeros()).unwrap();
            ArmState { q: s.dq, dq: ddq, qm: s.dqm, dqm: ddqm }
        };
        let add = |s: &ArmState<f64, 3>, d: &ArmState<f64, 3>, h: f64| ArmState { q: s.q + d.q * h, dq: s.dq + d.dq * h, qm: s.qm + d.qm * h, dqm: s.dqm + d.dqm * h };
        for _ in 0..n {
            let mid = add(&s, &derivative(&s), h / 2.0);
            s = add(&s, &derivative(&mid), h);
        }
        let error = [(predicted.q - s.q).amax(), (predicted.dq - s.dq).amax(), (predicted.qm - s.qm).amax(), (predicted.dqm - s.dqm).amax()];
        assert!(error.iter().all(|&e| e < 1e-11), "{error:?}");
        // It moved: the prediction is not the identity.
        assert!((predicted.dqm - state.dqm).amax() > 1e-3);
    }
}
