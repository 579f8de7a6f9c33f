//! Chapter 5: hybrid Cartesian–joint control of a redundant arm with elastic joints (the
//! thesis' arm has every joint elastic; any joint may be rigid, see below).
//!
//! Three nested loops (thesis §5.5.2):
//! - generator (5.5.4), integrated by the caller from `q_ld(0) = q_l(0)`, `q̇_ld(0) = 0`:
//!   `q̈_ld = J⁺(ẍ_d + β_v(ẋ_d − J q̇_ld) + β_p(x_d − Λ) − J̇ q̇_ld) + N ξ`, all at (q_ld, q̇_ld);
//! - link level (5.5.5), at the measured links (q_l, q̇_l), `e_x = x_d − Λ(q_l)`:
//!   `q_md = K⁻¹{D[J⁺(ẍ_d + β_v ė_x + β_p e_x − J̇ q̇_l) + N ξ + κ_v(q̇_ld − q̇_l) + κ_p(q_ld − q_l)] + C + G + K q_l}`;
//!   the naive law (5.5.2) is the same with κ_p = κ_v = 0;
//! - motor level (5.3.4): `τ = D_m(q̈_md + K_vm(q̇_md − q̇_m) + K_pm(q_md − q_m)) + K(q_m − q_l)`,
//!   so that `ë_m + K_vm ė_m + K_pm e_m = 0`, `e_m = q_md − q_m`.
//!
//! `q̇_md` and `q̈_md` are exact: the link acceleration (5.7.4) `q̈_l = D⁻¹(K(q_m − q_l) − C − G)`
//! is evaluated on f64, its rate (5.7.5) `q_l⁽³⁾` on a first-order jet of (q_l, q̇_l, q_m) through
//! the same model code; `q_ld⁽³⁾` is the generator on a first-order jet; then `q_md` itself is
//! evaluated on second-order jets of all its arguments. Every formula is written once, generic
//! over [`Scalar`].
//!
//! Rigid joints (the project's extension; the thesis' chapter 5 has every joint elastic). The
//! link level's bracket is the desired link torque `T = D a* + C + G`, a* the bracket of 5.5.5
//! and D with the rigid joints' rotors (6.3.1) ([`HybridLaw::desired_link_torque`]). An elastic
//! joint's spring is to deliver T_i: `q_md,i = q_l,i + T_i/K_i` and the motor law 5.3.4, as
//! above. A rigid joint's motor delivers it directly: `τ_i = T_i + F_i(q̇_l,i)`, F the model's
//! smooth friction (none in the unit's model), and its q_md, q̇_md, q̈_md are 0 (as
//! FlexCompensation has them). The model's q̈_l then has the rigid joints' link torques T_i
//! instead of 0, and q_l⁽³⁾ their rates Ṫ_i, which need q̈_l: in that order, T on f64, q̈_l
//! (5.7.4 with u_i = T_i), Ṫ on first-order jets of (q_l, q̇_l + q̈_l ε, q_ld, q̇_ld + q̈_ld ε,
//! x_d … x_d⁽³⁾), q_l⁽³⁾, then the q_md jets ([`TaskArm::driven_link_motion`]). With every
//! joint elastic the law evaluates exactly what it did before rigid joints were allowed.
//!
//! ξ: minimum joint acceleration (ξ = 0) or the joint-range criterion (5.8.1)
//! `ξ = −λ ∇(½ Σ q_i²) = −λ q`, at q_ld in the generator and at the measured q_l in q_md.
//!
//! The controller model ignores spring damping and friction (the thesis' model has neither):
//! with a spring damper, q_l⁽³⁾ would need q̈_m, which depends on τ itself.
//!
//! Singular configurations: where the manipulability h = sqrt(det(JJᵀ)) of the configuration at
//! hand (q_ld in the generator, q_l in the link level) is below h₀ = (`damping.h0`·R)^M, R the
//! model's reach (the region scales with the arm, [`RelativeDamping`]),
//! - J⁺ is replaced by the damped least-squares inverse with automatic damping (2.3.14), so that
//!   the torque stays bounded (the tip then tracks only approximately), and
//! - the self-motion is damped: ξ gets `−k_s (1 − h/h₀) q̇` (`self_motion_damping` k_s), at
//!   q̇_ld in the generator and q̇_l in the link level, so that both levels keep agreeing.
//!
//! Above h₀ the law is exactly the thesis'. Inside the region α and the damping gain are
//! constants for the jets, so q̇_md, q̈_md there omit their rates (see
//! [`AutomaticDamping::inverse`]): the torque stays continuous.
//!
//! Why the self-motion damping: the acceleration-level resolution with ξ = 0 (minimum joint
//! acceleration) or ξ = −λq never removes self-motion velocity, and the null space turns
//! fastest as the arm stretches, so the joint rate that unbends the arm ends up as self-motion.
//! Driven from (2, 0) towards the stretched (2.9999, 0), the generator's |N q̇_ld| grew from
//! 0.003 rad/s at t = 0.6 s to 7.6 rad/s at 1.73 s while the tip slowed down: the arm swung
//! through the stretched pose to the other elbow and whirled round the small self-motion loop
//! (its size ∝ √(3 − |x|)). J⁺ and its rates (∝ (|q̇|/σ_min)ᵏ) carry that into q_md and q̈_md,
//! and |τ| reached 3e23 N·m with h never below 0.12, so a region h < 0.05 was never entered.
//! Entered at h₀ = 1 the damped inverse alone bounds the torque (1.2e3 N·m) but the arm keeps
//! whirling (0.15 rad/s 3 s after the reference stopped); the self-motion damping brings it to
//! rest and |τ| below 200 N·m. The thesis runs stay above h₀ (h ≥ 1.44 on S5-line and
//! S5-ellipse), where the law is unchanged.
use crate::arm::task::TaskArm;
use crate::arm::{ArmParams, ArmState};
use crate::math::jets::taylor_shift;
use crate::math::linalg::{AutomaticDamping, RelativeDamping, automatic_damping};
use crate::math::{Scalar, c};
use crate::solver::{RhsError, rk4_with_first_slope};
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual2_64, Dual64};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    pub beta_p: f64,
    pub beta_v: f64,
    pub kappa_p: f64,
    pub kappa_v: f64,
    pub k_pm: f64,
    pub k_vm: f64,
}

impl Gains {
    /// Thesis §5.8: β_p = 200, β_v = 28.5, κ_p = 150, κ_v = 24.5, K_pm = 100, K_vm = 10.
    pub const THESIS: Gains = Gains { beta_p: 200.0, beta_v: 28.5, kappa_p: 150.0, kappa_v: 24.5, k_pm: 100.0, k_vm: 10.0 };
}

/// Redundancy resolution vector ξ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Criterion {
    /// ξ = 0: minimum-norm joint acceleration.
    MinimumAcceleration,
    /// ξ = −λ ∇(½ Σ q²) = −λ q (5.8.1).
    JointRange { lambda: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// 5.5.5 with the link-level feedback κ.
    Hybrid,
    /// 5.5.2: κ_p = κ_v = 0 (the generator still runs, for the link error).
    Naive,
}

/// The law with its own copy of the arm model: planar (`A = ArmParams<N>`, a task of M = 2) or
/// spatial (`SpatialArm<N>`, the tip position, M = 3); the formulas are the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HybridLaw<const N: usize, const M: usize = 2, A = ArmParams<N>> {
    pub model: A,
    pub gains: Gains,
    pub criterion: Criterion,
    pub mode: Mode,
    /// Singular region and damping of J⁺, at both levels, relative to the model's reach
    /// ([`Self::singular_region`] gives them in metres).
    pub damping: RelativeDamping,
    /// k_s (1/s): inside the singular region ξ gets `−k_s (1 − h/h₀) q̇`, at both levels.
    pub self_motion_damping: f64,
}

/// Default singular region, relative to the reach R: h^(1/M) < R/3, damping R²/90 at the
/// singular point. On the thesis arm (R = 3 m) that is a manipulability below 1 m² (the arm's is
/// 1.94 m² at its start pose, at least 1.44 m² on S5-line and S5-ellipse, and 0 stretched) and
/// a damping of 0.1 m² (J* then amplifies a task error by at most 1/(2√α) = 1.6 rad/m: with
/// 0.01 m², a reference that runs out of reach (to (3.2, 0)) pulls the generator to and fro
/// across the stretched pose at 9 rad/s and |τ| reaches 1e7 N·m).
pub const DEFAULT_DAMPING: RelativeDamping = RelativeDamping { h0: 1.0 / 3.0, alpha0: 0.1 / 9.0 };

/// Default self-motion damping k_s inside the singular region (1/s).
pub const DEFAULT_SELF_MOTION_DAMPING: f64 = 20.0;

/// What the law produces at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command<const N: usize, const M: usize = 2> {
    /// Motor torques: 5.3.4 for an elastic joint, `T_i` plus the model's friction for a rigid
    /// one. `q_md`, `dq_md`, `d2q_md` are 0 for a rigid joint.
    pub tau: SVector<f64, N>,
    pub e_x: SVector<f64, M>,
    pub q_md: SVector<f64, N>,
    pub dq_md: SVector<f64, N>,
    pub d2q_md: SVector<f64, N>,
    /// Generator output q̈_ld at the current controller state.
    pub ddq_ld: SVector<f64, N>,
    /// Model link acceleration (5.7.4) and its rate (5.7.5) at the measured state, under the
    /// rigid joints' torques (`tau`; none reaches an elastic joint's link).
    pub ddq_l: SVector<f64, N>,
    pub d3q_l: SVector<f64, N>,
    /// Manipulability sqrt(det(JJᵀ)) at the measured links (link level) and at q_ld (generator):
    /// below [`HybridLaw::singular_region`]'s h0 that level used the damped inverse.
    pub manipulability: f64,
    pub manipulability_ld: f64,
}

impl<const N: usize> HybridLaw<N> {
    pub fn thesis() -> Self {
        Self::with_model(ArmParams::thesis())
    }
}

impl<const N: usize, const M: usize, A: TaskArm<N, M>> HybridLaw<N, M, A> {
    /// The thesis' gains and defaults on `model`.
    pub fn with_model(model: A) -> Self {
        Self { model, gains: Gains::THESIS, criterion: Criterion::MinimumAcceleration, mode: Mode::Hybrid, damping: DEFAULT_DAMPING, self_motion_damping: DEFAULT_SELF_MOTION_DAMPING }
    }

    /// The singular region and damping of J⁺ in metres, for this model's reach.
    pub fn singular_region(&self) -> AutomaticDamping {
        self.damping.for_reach(self.model.reach(), M)
    }

    /// ξ(q).
    pub fn xi<T: Scalar>(&self, q: &SVector<T, N>) -> SVector<T, N> {
        match self.criterion {
            Criterion::MinimumAcceleration => SVector::zeros(),
            Criterion::JointRange { lambda } => q * c::<T>(-lambda),
        }
    }

    /// `J⁺(ẍ_d + β_v(ẋ_d − J q̇) + β_p(x_d − Λ(q)) − J̇ q̇) + N ξ(q)`: the resolved acceleration
    /// shared by the generator (at q_ld) and the link level (at q_l). `xd = [x_d, ẋ_d, ẍ_d]`.
    /// Also returns the manipulability at q; below the region's h₀, J⁺ was the damped inverse and
    /// ξ had the self-motion damping.
    pub fn resolved_acceleration<T: Scalar>(&self, q: &SVector<T, N>, dq: &SVector<T, N>, xd: &[SVector<T, M>; 3]) -> Option<(SVector<T, N>, f64)> {
        self.resolved_acceleration_at(&self.model.pose(q), q, dq, xd)
    }

    /// [`Self::resolved_acceleration`] at the pose of q.
    fn resolved_acceleration_at<T: Scalar>(&self, pose: &A::Pose<T>, q: &SVector<T, N>, dq: &SVector<T, N>, xd: &[SVector<T, M>; 3]) -> Option<(SVector<T, N>, f64)> {
        let jac = self.model.jacobian(pose);
        let region = self.singular_region();
        let (pinv, manipulability) = region.inverse(&jac)?;
        let e = xd[0] - self.model.tip(pose);
        let de = xd[1] - jac * dq;
        let task = xd[2] + de * c::<T>(self.gains.beta_v) + e * c::<T>(self.gains.beta_p) - self.model.tip_bias_acceleration(pose, dq);
        let accel = pinv * task;
        // (1 − h/h₀) inside the region, 0 outside: the weight of 2.3.14 with α₀ = 1.
        let self_motion = self.self_motion_damping * automatic_damping(manipulability, 1.0, region.h0);
        if self.criterion == Criterion::MinimumAcceleration && !(self_motion > 0.0) {
            // ξ = 0: no projector to build.
            return Some((accel, manipulability));
        }
        let mut xi = self.xi(q);
        if self_motion > 0.0 {
            xi -= dq * c::<T>(self_motion);
        }
        // N ξ = ξ − J⁺(J ξ): no N×N projector.
        Some((accel + xi - pinv * (jac * xi), manipulability))
    }

    /// Generator (5.5.4): q̈_ld.
    pub fn generator<T: Scalar>(&self, q_ld: &SVector<T, N>, dq_ld: &SVector<T, N>, xd: &[SVector<T, M>; 3]) -> Option<SVector<T, N>> {
        self.resolved_acceleration(q_ld, dq_ld, xd).map(|(accel, _)| accel)
    }

    /// Link level (5.5.5) / naive (5.5.2): q_md.
    pub fn desired_motor<T: Scalar>(
        &self,
        q: &SVector<T, N>,
        dq: &SVector<T, N>,
        q_ld: &SVector<T, N>,
        dq_ld: &SVector<T, N>,
        xd: &[SVector<T, M>; 3],
    ) -> Option<SVector<T, N>> {
        self.desired_motor_conditioned(q, dq, q_ld, dq_ld, xd).map(|(q_md, _)| q_md)
    }

    /// [`Self::desired_motor`] with the manipulability at q.
    fn desired_motor_conditioned<T: Scalar>(
        &self,
        q: &SVector<T, N>,
        dq: &SVector<T, N>,
        q_ld: &SVector<T, N>,
        dq_ld: &SVector<T, N>,
        xd: &[SVector<T, M>; 3],
    ) -> Option<(SVector<T, N>, f64)> {
        let (torque, manipulability) = self.desired_link_torque(q, dq, q_ld, dq_ld, xd)?;
        let q_md = SVector::from_fn(|i, _| {
            let drive = self.model.drive(i);
            if drive.elastic { torque[i] / c::<T>(drive.stiffness) + q[i] } else { T::zero() }
        });
        Some((q_md, manipulability))
    }

    /// The link level's desired link torque `T = D a* + C + G` (D with the rigid joints'
    /// rotors), a* the bracket of 5.5.5 (the naive 5.5.2 without κ), and the manipulability at
    /// q. An elastic joint's spring is to deliver it (q_md = q + T_i/K_i); a rigid joint's motor
    /// delivers it directly.
    pub fn desired_link_torque<T: Scalar>(
        &self,
        q: &SVector<T, N>,
        dq: &SVector<T, N>,
        q_ld: &SVector<T, N>,
        dq_ld: &SVector<T, N>,
        xd: &[SVector<T, M>; 3],
    ) -> Option<(SVector<T, N>, f64)> {
        let pose = self.model.pose(q);
        let (mut accel, manipulability) = self.resolved_acceleration_at(&pose, q, dq, xd)?;
        if self.mode == Mode::Hybrid {
            accel += (dq_ld - dq) * c::<T>(self.gains.kappa_v) + (q_ld - q) * c::<T>(self.gains.kappa_p);
        }
        Some((self.model.inverse_dynamics(&pose, dq, &accel), manipulability))
    }

    /// The motor torques of the rigid joints, `T_i` plus the model's (smooth) friction at the
    /// link rate q̇_i, so that the link feels T_i; 0 for an elastic joint.
    fn rigid_torques<T: Scalar>(&self, torque: &SVector<T, N>, dq: &SVector<T, N>) -> SVector<T, N> {
        let coulomb_velocity = self.model.coulomb_velocity();
        SVector::from_fn(|i, _| {
            let drive = self.model.drive(i);
            if drive.elastic { T::zero() } else { torque[i] + drive.smooth_friction_of(dq[i], coulomb_velocity) }
        })
    }

    /// Whether the model has a rigid joint.
    fn has_rigid_joint(&self) -> bool {
        (0..N).any(|i| !self.model.drive(i).elastic)
    }

    /// The whole law at one instant: measured state, controller state (q_ld, q̇_ld) and the
    /// reference `xd = [x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`. `None` at a singularity.
    pub fn command(&self, meas: &ArmState<f64, N>, q_ld: &SVector<f64, N>, dq_ld: &SVector<f64, N>, xd: &[SVector<f64, M>; 5]) -> Option<Command<N, M>> {
        let j1 = |v: &SVector<f64, N>, r: &SVector<f64, N>| SVector::<Dual64, N>::from_fn(|i, _| Dual64::new(v[i], r[i]));

        // Generator and its rate.
        let xd3 = [xd[0], xd[1], xd[2]];
        let (ddq_ld, manipulability_ld) = self.resolved_acceleration(q_ld, dq_ld, &xd3)?;
        let x1 = |k: usize| SVector::<Dual64, M>::from_fn(|a, _| Dual64::new(xd[k][a], xd[k + 1][a]));
        let d3q_ld = self.generator(&j1(q_ld, dq_ld), &j1(dq_ld, &ddq_ld), &[x1(0), x1(1), x1(2)])?.map(|x| x.eps);

        // 5.7.4 and 5.7.5: q̈_l on f64, q_l⁽³⁾ on the jet (q_l + q̇_l ε, q̇_l + q̈_l ε, q_m + q̇_m ε).
        // q̈_m does not enter: the model's springs have no damping. All joints elastic: no motor
        // torque reaches the links. A rigid joint's motor torque does: T_i (plus friction) from
        // the link level on f64 first, its rate on first-order jets once q̈_l is known.
        let (ddq, d3q, rigid_tau) = if self.has_rigid_joint() {
            let (torque, _) = self.desired_link_torque(&meas.q, &meas.dq, q_ld, dq_ld, &xd3)?;
            let rigid_tau = self.rigid_torques(&torque, &meas.dq);
            let torque_rate = |ddq: &SVector<f64, N>| {
                let dq1 = j1(&meas.dq, ddq);
                let (torque, _) = self.desired_link_torque(&j1(&meas.q, &meas.dq), &dq1, &j1(q_ld, dq_ld), &j1(dq_ld, &ddq_ld), &[x1(0), x1(1), x1(2)])?;
                Some(self.rigid_torques(&torque, &dq1).map(|x| x.eps))
            };
            let (ddq, d3q) = self.model.driven_link_motion(meas, &SVector::zeros(), &rigid_tau, torque_rate)?;
            (ddq, d3q, Some(rigid_tau))
        } else {
            let (ddq, d3q) = self.model.driven_link_motion(meas, &SVector::zeros(), &SVector::zeros(), |_| Some(SVector::zeros()))?;
            (ddq, d3q, None)
        };

        // q_md on second-order jets: (q_md, q̇_md, q̈_md).
        let j2 = |a: &SVector<f64, N>, b: &SVector<f64, N>, cc: &SVector<f64, N>| SVector::<Dual2_64, N>::from_fn(|i, _| Dual2_64::new(a[i], b[i], cc[i]));
        let x2 = |k: usize| SVector::<Dual2_64, M>::from_fn(|a, _| Dual2_64::new(xd[k][a], xd[k + 1][a], xd[k + 2][a]));
        let (q_md, manipulability) = self.desired_motor_conditioned(
            &j2(&meas.q, &meas.dq, &ddq),
            &j2(&meas.dq, &ddq, &d3q),
            &j2(q_ld, dq_ld, &ddq_ld),
            &j2(dq_ld, &ddq_ld, &d3q_ld),
            &[x2(0), x2(1), x2(2)],
        )?;
        let (q_md, dq_md, d2q_md) = (q_md.map(|x| x.re), q_md.map(|x| x.v1), q_md.map(|x| x.v2));

        let g = &self.gains;
        let tau = SVector::from_fn(|i, _| {
            let drive = self.model.drive(i);
            if let Some(rigid_tau) = rigid_tau.as_ref().filter(|_| !drive.elastic) {
                return rigid_tau[i];
            }
            drive.motor_inertia * (d2q_md[i] + g.k_vm * (dq_md[i] - meas.dqm[i]) + g.k_pm * (q_md[i] - meas.qm[i])) + drive.stiffness * (meas.qm[i] - meas.q[i])
        });
        let e_x = xd[0] - self.model.tip(&self.model.pose(&meas.q));
        Some(Command { tau, e_x, q_md, dq_md, d2q_md, ddq_ld, ddq_l: ddq, d3q_l: d3q, manipulability, manipulability_ld })
    }
}

/// The reference at `time + dt` from its jet at `time`: the Taylor polynomial of x_d up to x_d⁽⁴⁾
/// (x_d error O(dt⁵), ẋ_d O(dt⁴), ẍ_d O(dt³)). Used inside a communication step, where the
/// inputs are only known at its start.
pub fn extrapolate<const M: usize>(xd: &[SVector<f64, M>; 5], dt: f64) -> [SVector<f64, M>; 3] {
    let shifted = taylor_shift(xd, dt);
    [shifted[0], shifted[1], shifted[2]]
}

/// One integration of the generator over a communication step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneratorStep<const N: usize> {
    pub q_ld: SVector<f64, N>,
    pub dq_ld: SVector<f64, N>,
    /// The smallest manipulability at the stages: below the region's h₀ the damped inverse was used.
    pub min_manipulability: f64,
}

/// Advances the generator state (q_ld, q̇_ld) over `dt` with `substeps` classical RK4 steps
/// ([`crate::solver::rk4()`]), the reference extrapolated from its jet at the start
/// ([`extrapolate`]). `start`: the generator at the start if known, `(q̈_ld, manipulability)` of
/// [`HybridLaw::resolved_acceleration`] at (q_ld, q̇_ld, x_d … ẍ_d) — the command at the step's
/// start has just evaluated it (its `ddq_ld`, `manipulability_ld`), so the first RK4 stage need
/// not. `None` if the generator cannot be evaluated (non-finite values).
pub fn integrate_generator<const N: usize, const M: usize, A: TaskArm<N, M>>(
    law: &HybridLaw<N, M, A>,
    q_ld: &SVector<f64, N>,
    dq_ld: &SVector<f64, N>,
    xd: &[SVector<f64, M>; 5],
    dt: f64,
    substeps: usize,
    start: Option<(SVector<f64, N>, f64)>,
) -> Option<GeneratorStep<N>> {
    // Columns q_ld, q̇_ld.
    let mut y = SMatrix::<f64, N, 2>::from_columns(&[*q_ld, *dq_ld]);
    let mut min_manipulability = start.map_or(f64::INFINITY, |(_, manipulability)| manipulability);
    let first_slope = start.map(|(accel, _)| SMatrix::<f64, N, 2>::from_columns(&[*dq_ld, accel]));
    let rhs = |t: f64, y: &SMatrix<f64, N, 2>| {
        let (q, v) = (y.column(0).into_owned(), y.column(1).into_owned());
        let (accel, manipulability) = law.resolved_acceleration(&q, &v, &extrapolate(xd, t)).ok_or(RhsError("the generator's J Jᵀ is not invertible"))?;
        min_manipulability = min_manipulability.min(manipulability);
        Ok(SMatrix::<f64, N, 2>::from_columns(&[v, accel]))
    };
    rk4_with_first_slope(rhs, 0.0, &mut y, dt, substeps, first_slope).ok()?;
    Some(GeneratorStep { q_ld: y.column(0).into_owned(), dq_ld: y.column(1).into_owned(), min_manipulability })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::arm;
    use crate::control::trajectory::Path;
    use crate::math::timing::TimingLaw;
    use nalgebra::{Vector2, Vector3};

    pub fn deg(v: [f64; 3]) -> Vector3<f64> {
        Vector3::from_fn(|i, _| v[i].to_radians())
    }

    /// Plant right-hand side under a torque: (q̇, q̈, q̇_m, q̈_m).
    fn plant_rhs(arm: &ArmParams<3>, s: &ArmState<f64, 3>, tau: &Vector3<f64>) -> ArmState<f64, 3> {
        let (ddq, ddqm) = arm::accelerations(arm, s, tau, &Vector2::zeros()).unwrap();
        ArmState { q: s.dq, dq: ddq, qm: s.dqm, dqm: ddqm }
    }

    fn axpy(s: &ArmState<f64, 3>, k: &ArmState<f64, 3>, h: f64) -> ArmState<f64, 3> {
        ArmState { q: s.q + k.q * h, dq: s.dq + k.dq * h, qm: s.qm + k.qm * h, dqm: s.dqm + k.dqm * h }
    }

    /// RK4 step of the plant with torque held.
    fn plant_step(arm: &ArmParams<3>, s: &ArmState<f64, 3>, tau: &Vector3<f64>, h: f64) -> ArmState<f64, 3> {
        let k1 = plant_rhs(arm, s, tau);
        let k2 = plant_rhs(arm, &axpy(s, &k1, h / 2.0), tau);
        let k3 = plant_rhs(arm, &axpy(s, &k2, h / 2.0), tau);
        let k4 = plant_rhs(arm, &axpy(s, &k3, h), tau);
        let mut out = *s;
        for (k, w) in [(k1, 1.0), (k2, 2.0), (k3, 2.0), (k4, 1.0)] {
            out = axpy(&out, &k, w * h / 6.0);
        }
        out
    }

    pub struct Run {
        pub max_ex: f64,
        pub final_ex: f64,
        pub max_link: f64,
        pub final_link: f64,
        pub max_motor: f64,
        /// Smallest manipulability the law met (link level or generator).
        pub min_manipulability: f64,
    }

    impl Run {
        fn new() -> Self {
            Run { max_ex: 0.0, final_ex: 0.0, max_link: 0.0, final_link: 0.0, max_motor: 0.0, min_manipulability: f64::INFINITY }
        }

        /// Records the communication point with the true plant state `s` and the command that
        /// the plant will hold over the next step.
        fn record(&mut self, arm: &ArmParams<3>, s: &ArmState<f64, 3>, xd: &Vector2<f64>, q_ld: &Vector3<f64>, cmd: &Command<3>) {
            let ex = (xd - arm::tip(arm, &s.q)).norm();
            let el = (q_ld - s.q).amax();
            self.max_ex = self.max_ex.max(ex);
            self.max_link = self.max_link.max(el);
            self.max_motor = self.max_motor.max((cmd.q_md - s.qm).amax());
            self.final_ex = ex;
            self.final_link = el;
            self.min_manipulability = self.min_manipulability.min(cmd.manipulability).min(cmd.manipulability_ld);
        }
    }

    /// A Jacobi master (libcosim, fmpy's SSP runner): set every input, doStep every unit, read
    /// every output. The torque the plant holds over [t_k, t_{k+1}] was read right after the
    /// controller's step to t_k, while the controller's inputs were still the plant's state
    /// and the reference at t_{k−1}; the controller's own state q_ld is that of t_k. With
    /// `compensate` the controller predicts those inputs to t_k (its model under the torque it
    /// output for [t_{k−1}, t_k]; the reference's Taylor polynomial), as input_delay_steps = 1
    /// does. At t_0 the inputs are current (the master's initialization transfers them).
    pub fn run_jacobi(law: &HybridLaw<3>, path: &Path<2>, t_end: f64, h: f64, plant_substeps: usize, compensate: bool) -> Run {
        use crate::control::delay::predict_arm;
        let arm = ArmParams::<3>::thesis();
        let q0 = deg([60.0, -120.0, 60.0]);
        let mut s = ArmState { q: q0, dq: Vector3::zeros(), qm: q0, dqm: Vector3::zeros() };
        let (mut q_ld, mut dq_ld) = (q0, Vector3::zeros());
        let steps = (t_end / h).round() as usize;
        let sub = ((h / 2.5e-4).ceil() as usize).max(1);
        let mut run = Run::new();
        let mut cmd = law.command(&s, &q_ld, &dq_ld, &path.sample(0.0)).expect("law");
        for k in 0..=steps {
            let xd = path.sample(k as f64 * h);
            run.record(&arm, &s, &xd[0], &q_ld, &cmd);
            if k == steps {
                break;
            }
            // doStep: the plant under the torque it was given, the generator from the reference
            // the master set before the step (that of t_k).
            let (measured, held) = (s, cmd.tau);
            let hs = h / plant_substeps as f64;
            for _ in 0..plant_substeps {
                s = plant_step(&arm, &s, &held, hs);
            }
            let next = integrate_generator(law, &q_ld, &dq_ld, &xd, h, sub, None).unwrap();
            (q_ld, dq_ld) = (next.q_ld, next.dq_ld);
            // Read right after the step: the inputs are still those of t_k.
            let (inputs, reference) = if compensate {
                (predict_arm(&law.model, &measured, &held, h, sub).unwrap(), crate::math::jets::taylor_shift(&xd, h))
            } else {
                (measured, xd)
            };
            cmd = law.command(&inputs, &q_ld, &dq_ld, &reference).expect("law");
        }
        run
    }

    /// Master loop of scenarios.md with a zero-order hold of τ over the communication step h.
    pub fn run_zoh(law: &HybridLaw<3>, path: &Path<2>, t_end: f64, h: f64, plant_substeps: usize) -> Run {
        let arm = ArmParams::<3>::thesis();
        let q0 = deg([60.0, -120.0, 60.0]);
        let mut s = ArmState { q: q0, dq: Vector3::zeros(), qm: q0, dqm: Vector3::zeros() };
        let (mut q_ld, mut dq_ld) = (q0, Vector3::zeros());
        let steps = (t_end / h).round() as usize;
        let mut run = Run::new();
        for k in 0..=steps {
            let t = k as f64 * h;
            let xd = path.sample(t);
            let cmd = law.command(&s, &q_ld, &dq_ld, &xd).expect("law");
            run.record(&arm, &s, &xd[0], &q_ld, &cmd);
            if k == steps {
                break;
            }
            let hs = h / plant_substeps as f64;
            for _ in 0..plant_substeps {
                s = plant_step(&arm, &s, &cmd.tau, hs);
            }
            let sub = ((h / 2.5e-4).ceil() as usize).max(1);
            let next = integrate_generator(law, &q_ld, &dq_ld, &xd, h, sub, None).unwrap();
            (q_ld, dq_ld) = (next.q_ld, next.dq_ld);
        }
        run
    }

    fn s5_line() -> Path<2> {
        Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(1.0, 0.5), duration: 4.0, law: TimingLaw::Nonic }
    }

    fn sample_state() -> (ArmState<f64, 3>, Vector3<f64>, Vector3<f64>, [Vector2<f64>; 5]) {
        let s = ArmState {
            q: deg([55.0, -110.0, 70.0]),
            dq: Vector3::new(0.3, -0.5, 0.2),
            qm: deg([56.0, -111.0, 69.0]),
            dqm: Vector3::new(0.35, -0.45, 0.1),
        };
        let q_ld = deg([54.0, -108.0, 71.0]);
        let dq_ld = Vector3::new(0.25, -0.4, 0.3);
        let xd = Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic).sample(0.8);
        (s, q_ld, dq_ld, xd)
    }

    /// The jets agree with central differences along the true trajectory of the closed loop
    /// (plant + generator under the continuous law), with an error ∝ δ².
    #[test]
    fn jets_match_central_differences() {
        let law = HybridLaw { criterion: Criterion::JointRange { lambda: 0.2 }, ..HybridLaw::<3>::thesis() };
        check_jets(&law);
    }

    /// The same with joint 2 rigid (its 0.5 kg·m² rotor on the link): its torque is the link
    /// level's, so q_l⁽³⁾ carries its rate.
    #[test]
    fn jets_match_central_differences_with_a_rigid_joint() {
        let mut law = HybridLaw { criterion: Criterion::JointRange { lambda: 0.2 }, ..HybridLaw::<3>::thesis() };
        law.model.elastic[1] = false;
        law.model.motor_inertia[1] = 0.5;
        check_jets(&law);
    }

    fn check_jets(law: &HybridLaw<3>) {
        let path = Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic);
        let (mut s0, q_ld0, dq_ld0, _) = sample_state();
        // A rigid joint's motor is its link.
        for i in (0..3).filter(|&i| !law.model.elastic[i]) {
            (s0.qm[i], s0.dqm[i]) = (s0.q[i], s0.dq[i]);
        }
        let t0 = 0.8;
        // Continuous closed loop as one ODE in (plant, q_ld, q̇_ld), integrated by fine RK4 from t0.
        type X = (ArmState<f64, 3>, Vector3<f64>, Vector3<f64>);
        let rhs = |t: f64, x: &X| -> X {
            let xd = path.sample(t);
            let cmd = law.command(&x.0, &x.1, &x.2, &xd).unwrap();
            (plant_rhs(&law.model, &x.0, &cmd.tau), x.2, cmd.ddq_ld)
        };
        let add = |x: &X, k: &X, h: f64| -> X { (axpy(&x.0, &k.0, h), x.1 + k.1 * h, x.2 + k.2 * h) };
        let advance = |x0: &X, t0: f64, dt: f64| -> X {
            crate::solver::rk4_on(x0, t0, dt, 200, &rhs, &add)
        };
        let x0: X = (s0, q_ld0, dq_ld0);
        let c0 = law.command(&x0.0, &x0.1, &x0.2, &path.sample(t0)).unwrap();
        let mut errs = Vec::new();
        for delta in [2e-4, 1e-4] {
            let xp = advance(&x0, t0, delta);
            let xm = advance(&x0, t0, -delta);
            let cp = law.command(&xp.0, &xp.1, &xp.2, &path.sample(t0 + delta)).unwrap();
            let cm = law.command(&xm.0, &xm.1, &xm.2, &path.sample(t0 - delta)).unwrap();
            let fd = |a: &Vector3<f64>, b: &Vector3<f64>| (a - b) / (2.0 * delta);
            let e = [
                (fd(&cp.q_md, &cm.q_md) - c0.dq_md).amax() / c0.dq_md.amax(),
                (fd(&cp.dq_md, &cm.dq_md) - c0.d2q_md).amax() / c0.d2q_md.amax(),
                (fd(&cp.ddq_l, &cm.ddq_l) - c0.d3q_l).amax() / c0.d3q_l.amax(),
                (fd(&xp.2, &xm.2) - c0.ddq_ld).amax() / c0.ddq_ld.amax(),
                (fd(&cp.ddq_ld, &cm.ddq_ld) - {
                    // q_ld⁽³⁾ from the generator jet, recomputed here.
                    let j1 = |v: &Vector3<f64>, r: &Vector3<f64>| Vector3::<Dual64>::from_fn(|i, _| Dual64::new(v[i], r[i]));
                    let xd = path.sample(t0);
                    let x1 = |k: usize| Vector2::new(Dual64::new(xd[k].x, xd[k + 1].x), Dual64::new(xd[k].y, xd[k + 1].y));
                    law.generator(&j1(&q_ld0, &dq_ld0), &j1(&dq_ld0, &c0.ddq_ld), &[x1(0), x1(1), x1(2)]).unwrap().map(|x| x.eps)
                })
                .amax()
                    / c0.ddq_ld.amax().max(1.0),
            ];
            errs.push(e);
        }
        eprintln!("relative differences at δ = 2e-4 and 1e-4 (q̇_md, q̈_md, q_l⁽³⁾, q̈_ld, q_ld⁽³⁾), elastic {:?}: {errs:?}", law.model.elastic.as_slice());
        for k in 0..5 {
            assert!(errs[1][k] < 1e-3, "quantity {k}: {:?}", errs);
            let ratio = errs[0][k] / errs[1][k];
            assert!(ratio > 3.3 && ratio < 4.7, "quantity {k}: ratio {ratio}, {:?}", errs);
        }
    }

    #[test]
    fn motor_error_dynamics_in_a_continuous_run() {
        // Start with a motor offset and a motor rate error; under the continuous law (same model
        // in plant and controller) e_m obeys ë + K_vm ė + K_pm e = 0 exactly.
        let law = HybridLaw::<3>::thesis();
        let path = s5_line();
        let q0 = deg([60.0, -120.0, 60.0]);
        let mut x = (ArmState { q: q0, dq: Vector3::zeros(), qm: q0 + Vector3::new(0.01, -0.02, 0.015), dqm: Vector3::new(0.05, 0.0, -0.03) }, q0, Vector3::zeros());
        let rhs = |t: f64, x: &(ArmState<f64, 3>, Vector3<f64>, Vector3<f64>)| {
            let cmd = law.command(&x.0, &x.1, &x.2, &path.sample(t)).unwrap();
            ((plant_rhs(&law.model, &x.0, &cmd.tau), x.2, cmd.ddq_ld), cmd)
        };
        let add = |x: &(ArmState<f64, 3>, Vector3<f64>, Vector3<f64>), k: &(ArmState<f64, 3>, Vector3<f64>, Vector3<f64>), h: f64| {
            (axpy(&x.0, &k.0, h), x.1 + k.1 * h, x.2 + k.2 * h)
        };
        let (_, c0) = rhs(0.0, &x);
        let e0 = c0.q_md - x.0.qm;
        let de0 = c0.dq_md - x.0.dqm;
        // Analytic: ω_n = 10, ζ = 0.5.
        let (wn, zeta) = (10.0f64, 0.5f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let analytic = |t: f64| -> Vector3<f64> {
            let a = e0;
            let b = (de0 + e0 * (zeta * wn)) / wd;
            (a * (wd * t).cos() + b * (wd * t).sin()) * (-zeta * wn * t).exp()
        };
        let h = 1e-4;
        let mut worst: f64 = 0.0;
        for i in 0..10000 {
            let t = i as f64 * h;
            let (k1, c) = rhs(t, &x);
            worst = worst.max((c.q_md - x.0.qm - analytic(t)).amax());
            let (k2, _) = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
            let (k3, _) = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
            let (k4, _) = rhs(t + h, &add(&x, &k3, h));
            x = add(&x, &k1, h / 6.0);
            x = add(&x, &k2, h / 3.0);
            x = add(&x, &k3, h / 3.0);
            x = add(&x, &k4, h / 6.0);
        }
        assert!(worst < 1e-9, "max deviation of e_m from the analytic solution: {worst}");
    }

    #[test]
    fn s5_line_rust_loop() {
        let law = HybridLaw::<3>::thesis();
        let path = s5_line();
        let r = run_zoh(&law, &path, 6.0, 1e-3, 4);
        eprintln!("S5-line h=1ms: max|ex| {:.3e} final {:.3e} max link {:.3e} final link {:.3e} max motor {:.3e}", r.max_ex, r.final_ex, r.max_link, r.final_link, r.max_motor);
        assert!(r.max_ex <= 5e-6, "max |e_x| = {}", r.max_ex);
        assert!(r.final_ex <= 1e-8, "final |e_x| = {}", r.final_ex);
    }

    #[test]
    fn s5_line_error_falls_with_h() {
        let law = HybridLaw::<3>::thesis();
        let path = s5_line();
        let mut max = Vec::new();
        for h in [5e-3, 1e-3, 1e-4] {
            let r = run_zoh(&law, &path, 6.0, h, 4);
            eprintln!("S5-line h={h}: max|ex| {:.3e} final {:.3e}", r.max_ex, r.final_ex);
            max.push(r.max_ex);
        }
        assert!(max[0] <= 2e-5, "h = 5 ms: max |e_x| = {}", max[0]);
        let ratio = max[1] / max[2];
        assert!(ratio > 7.0 && ratio < 13.0, "1 ms / 0.1 ms error ratio {ratio}");
    }

    #[test]
    fn s5_ellipse_rust_loop() {
        let path = Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic);
        let hybrid = HybridLaw { criterion: Criterion::JointRange { lambda: 0.2 }, ..HybridLaw::<3>::thesis() };
        let naive = HybridLaw { mode: Mode::Naive, ..hybrid.clone() };
        let rh = run_zoh(&hybrid, &path, 12.0, 1e-3, 4);
        let rn = run_zoh(&naive, &path, 12.0, 1e-3, 4);
        for (name, r) in [("hybrid", &rh), ("naive", &rn)] {
            eprintln!("S5-ellipse {name}: max|ex| {:.3e} final {:.3e} max link {:.3e} final link {:.3e} max motor {:.3e}", r.max_ex, r.final_ex, r.max_link, r.final_link, r.max_motor);
        }
        assert!(rh.final_link <= 1e-6);
        assert!(rn.final_link >= 0.1);
        assert!(rh.max_ex <= 1e-4 && rn.max_ex <= 1e-4);
    }

    fn s5_ellipse() -> Path<2> {
        Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic)
    }

    /// Under a Jacobi master the one-step-old torque costs O(h) (the lead measured 1.44e-3 m
    /// for S5-line hybrid through libcosim); the prediction brings it back to the Gauss–Seidel
    /// figures (2.03e-6 m hybrid).
    #[test]
    fn jacobi_master_needs_the_prediction() {
        let hybrid = HybridLaw::<3>::thesis();
        let naive = HybridLaw { mode: Mode::Naive, ..hybrid.clone() };
        let lagged = run_jacobi(&hybrid, &s5_line(), 6.0, 1e-3, 4, false);
        let predicted = run_jacobi(&hybrid, &s5_line(), 6.0, 1e-3, 4, true);
        let predicted_naive = run_jacobi(&naive, &s5_line(), 6.0, 1e-3, 4, true);
        eprintln!(
            "S5-line Jacobi h=1ms: hybrid lagged {:.3e}, predicted {:.3e} (final {:.3e}), naive predicted {:.3e}",
            lagged.max_ex, predicted.max_ex, predicted.final_ex, predicted_naive.max_ex
        );
        assert!(lagged.max_ex >= 1e-4, "the lag should matter: max |e_x| = {}", lagged.max_ex);
        assert!(predicted.max_ex <= 1e-5, "hybrid with prediction: max |e_x| = {}", predicted.max_ex);
        assert!(predicted_naive.max_ex <= 5e-6, "naive with prediction: max |e_x| = {}", predicted_naive.max_ex);
        assert!(predicted.final_ex <= 1e-8, "final |e_x| = {}", predicted.final_ex);

        let ellipse = HybridLaw { criterion: Criterion::JointRange { lambda: 0.2 }, ..HybridLaw::<3>::thesis() };
        let predicted = run_jacobi(&ellipse, &s5_ellipse(), 12.0, 1e-3, 4, true);
        eprintln!("S5-ellipse Jacobi h=1ms: hybrid predicted {:.3e}, final link {:.3e}", predicted.max_ex, predicted.final_link);
        assert!(predicted.max_ex <= 2e-5, "S5-ellipse hybrid with prediction: max |e_x| = {}", predicted.max_ex);
        assert!(predicted.final_link <= 1e-6);
    }

    /// The figures of the report: Jacobi loop, h = 0.5, 1, 2 ms, with and without prediction,
    /// against the Gauss–Seidel loop. Without the prediction the error grows ∝ h (×700 for the
    /// hybrid law, whose stiff link loop κ feeds the old measurements back; ×3 for the naive
    /// law). With it a Jacobi master does about as well as a Gauss–Seidel one: the state
    /// prediction is exact to RK4's error (with the exact reference at t_k the two loops agree
    /// to 4 digits); what remains is the Taylor prediction of x_d⁽⁴⁾, off by h·x_d⁽⁵⁾, which is
    /// large in the ellipse's nonic phase-rate ramps (Jacobi 1.4 × Gauss–Seidel there).
    #[test]
    fn jacobi_table() {
        let line = HybridLaw::<3>::thesis();
        let ellipse = HybridLaw { criterion: Criterion::JointRange { lambda: 0.2 }, ..HybridLaw::<3>::thesis() };
        let cases = [("S5-line", s5_line(), line, 6.0), ("S5-ellipse", s5_ellipse(), ellipse, 12.0)];
        for (name, path, law, t_end) in cases {
            for mode in [Mode::Hybrid, Mode::Naive] {
                let law = HybridLaw { mode, ..law.clone() };
                let (mut lagged, mut predicted, mut gauss_seidel) = (Vec::new(), Vec::new(), Vec::new());
                for h in [5e-4, 1e-3, 2e-3] {
                    let a = run_jacobi(&law, &path, t_end, h, 4, false);
                    let b = run_jacobi(&law, &path, t_end, h, 4, true);
                    let g = run_zoh(&law, &path, t_end, h, 4);
                    eprintln!(
                        "{name} {mode:?} h={:.1}ms: Jacobi lagged {:.3e}, Jacobi predicted {:.3e}, Gauss-Seidel {:.3e}; min manipulability {:.3}",
                        h * 1e3, a.max_ex, b.max_ex, g.max_ex, b.min_manipulability.min(g.min_manipulability)
                    );
                    lagged.push(a.max_ex);
                    predicted.push(b.max_ex);
                    gauss_seidel.push(g.max_ex);
                }
                for k in 0..3 {
                    assert!(predicted[k] <= 1.5 * gauss_seidel[k], "{name} {mode:?}: Jacobi {predicted:?} vs Gauss-Seidel {gauss_seidel:?}");
                    assert!(lagged[k] >= 2.0 * predicted[k], "{name} {mode:?}: lagged {lagged:?} vs predicted {predicted:?}");
                }
                // Lagged: ∝ h.
                let ratio = lagged[2] / lagged[1];
                assert!(ratio > 1.6 && ratio < 2.4, "{name} {mode:?}: lagged error ratio {ratio} for doubled h");
            }
        }
    }

    /// The cause of the torques of 1e23 N·m through the stretched pose (issue 10): the generator
    /// alone (no plant), driven along S5-line's start towards the stretched (2.9999, 0) in 2 s.
    /// With the self-motion damping off, the joint rate that unbends the arm stays as
    /// self-motion: |N q̇_ld| grows to several rad/s while the tip comes to rest, and the arm
    /// whirls round its self-motion loop; with it, the generator comes to rest stretched.
    #[test]
    fn self_motion_damping_brings_the_generator_to_rest_when_stretched() {
        let path = Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(2.9999, 0.0), duration: 2.0, law: TimingLaw::Nonic };
        let run = |law: &HybridLaw<3>| {
            let (mut q, mut dq) = (deg([60.0, -120.0, 60.0]), Vector3::zeros());
            let (mut max_self_motion, mut max_rate): (f64, f64) = (0.0, 0.0);
            let h = 1e-3;
            for k in 0..4000 {
                let Some(next) = integrate_generator(law, &q, &dq, &path.sample(k as f64 * h), h, 4, None) else { return (f64::INFINITY, f64::INFINITY, dq) };
                (q, dq) = (next.q_ld, next.dq_ld);
                let jac = arm::jacobian(&law.model, &q);
                // The unit null vector of J: the self-motion direction (defined off the stretched pose).
                if let Some(n) = crate::math::linalg::null_vector_2x3(&jac, None) {
                    max_self_motion = max_self_motion.max(n.dot(&dq).abs());
                }
                max_rate = max_rate.max(dq.amax());
            }
            (max_self_motion, max_rate, dq)
        };
        let damped = run(&HybridLaw::<3>::thesis());
        let undamped = run(&HybridLaw { self_motion_damping: 0.0, ..HybridLaw::<3>::thesis() });
        let exact = run(&HybridLaw { damping: RelativeDamping { h0: 0.0, ..DEFAULT_DAMPING }, ..HybridLaw::<3>::thesis() });
        eprintln!("max |self-motion rate| / max |q̇_ld| / final |q̇_ld|: damped {:.3} / {:.3} / {:.2e} rad/s, without self-motion damping {:.3} / {:.3} / {:.2e}, exact law (no region) {:.3} / {:.3}",
            damped.0, damped.1, damped.2.amax(), undamped.0, undamped.1, undamped.2.amax(), exact.0, exact.1);
        // 2 s after the reference stopped: at rest with the damping (measured 0.012 rad/s),
        // still whirling without it (0.40 rad/s); the exact law's generator fails (1/σ).
        assert!(damped.2.amax() < 0.05, "{damped:?}");
        assert!(undamped.2.amax() > 0.2, "{undamped:?}");
        assert!(exact.1 > 5.0, "{exact:?}");
    }

    /// Outside the singular region the law is exactly the undamped one (h₀ = 0 never damps);
    /// inside, where J⁺ does not exist or explodes, the torque is finite and continuous.
    /// Handing the generator its value at the start (what the command at the step's start
    /// computed) gives the integration without it, to the bit; a wrong start shows.
    #[test]
    fn generator_from_its_start_is_the_same_integration() {
        let law = HybridLaw { criterion: Criterion::JointRange { lambda: 0.2 }, ..HybridLaw::<3>::thesis() };
        let (_, q_ld, dq_ld, xd) = sample_state();
        let start = law.resolved_acceleration(&q_ld, &dq_ld, &[xd[0], xd[1], xd[2]]).unwrap();
        let plain = integrate_generator(&law, &q_ld, &dq_ld, &xd, 1e-3, 4, None).unwrap();
        let given = integrate_generator(&law, &q_ld, &dq_ld, &xd, 1e-3, 4, Some(start)).unwrap();
        assert_eq!(plain, given);
        let wrong = integrate_generator(&law, &q_ld, &dq_ld, &xd, 1e-3, 4, Some((start.0 * 1.01, start.1))).unwrap();
        assert!(wrong.dq_ld != plain.dq_ld);
    }

    #[test]
    fn damping_acts_only_in_the_singular_region() {
        let law = HybridLaw::<3>::thesis();
        let undamped = HybridLaw { damping: RelativeDamping { h0: 0.0, ..DEFAULT_DAMPING }, ..law.clone() };
        let (s, q_ld, dq_ld, xd) = sample_state();
        let damped = law.command(&s, &q_ld, &dq_ld, &xd).unwrap();
        assert!(damped.manipulability > law.singular_region().h0 && damped.manipulability_ld > law.singular_region().h0);
        assert_eq!(damped, undamped.command(&s, &q_ld, &dq_ld, &xd).unwrap());
        // Just outside the region: a configuration of manipulability slightly above h₀ = 1,
        // folded back from the stretched arm; still the exact law.
        let bent = |q2: f64| ArmState { q: Vector3::new(0.0, q2, 0.0), dq: Vector3::new(0.01, -0.02, 0.0), qm: Vector3::new(0.0, q2, 0.0), dqm: Vector3::zeros() };
        let outside = bent(0.5);
        let c = law.command(&outside, &outside.q, &Vector3::zeros(), &xd).unwrap();
        assert!(c.manipulability > 1.0 && c.manipulability < 1.2, "{}", c.manipulability);
        assert_eq!(c, undamped.command(&outside, &outside.q, &Vector3::zeros(), &xd).unwrap());
        // Inside it, both the DLS and the self-motion damping act.
        let inside = bent(0.3);
        let c = law.command(&inside, &inside.q, &inside.dq, &xd).unwrap();
        let without_self_motion_damping = HybridLaw { self_motion_damping: 0.0, ..law.clone() }.command(&inside, &inside.q, &inside.dq, &xd).unwrap();
        assert!(c.manipulability < 1.0);
        assert_ne!(c.tau, undamped.command(&inside, &inside.q, &inside.dq, &xd).unwrap().tau);
        assert_ne!(c.tau, without_self_motion_damping.tau);
        // Stretched: J⁺ does not exist, the damped law is finite; nearly stretched: J⁺ explodes,
        // the damped torque stays close to the stretched one.
        let stretched = bent(0.0);
        assert!(undamped.command(&stretched, &stretched.q, &Vector3::zeros(), &xd).is_none());
        let at_singularity = law.command(&stretched, &stretched.q, &Vector3::zeros(), &xd).unwrap();
        assert_eq!(at_singularity.manipulability, 0.0);
        let nearly = bent(1e-8);
        let near = law.command(&nearly, &nearly.q, &Vector3::zeros(), &xd).unwrap();
        let exploding = undamped.command(&nearly, &nearly.q, &Vector3::zeros(), &xd).unwrap();
        assert!(at_singularity.tau.iter().all(|t| t.is_finite()));
        assert!((near.tau - at_singularity.tau).amax() <= 1e-4 * (1.0 + at_singularity.tau.amax()), "{} vs {}", near.tau, at_singularity.tau);
        assert!(exploding.tau.amax() > 1e3 * near.tau.amax(), "{} vs {}", exploding.tau, near.tau);
        eprintln!("stretched arm: damped tau {:?}, undamped at q2 = 1e-8: {:?}", near.tau.as_slice(), exploding.tau.as_slice());
    }
}
