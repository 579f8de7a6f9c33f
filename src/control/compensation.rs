//! Chapter 6: redundancy resolved to compensate for joint flexibility, for an N-joint arm whose
//! joints are each rigid or elastic (s elastic joints, r = N − M degrees of redundancy for a
//! task of M coordinates).
//!
//! The law is written once against [`TaskArm`]: `CompensationLaw<N, M, A>` runs on the planar
//! arm (`A = ArmParams<N>`, the tip position, M = 2: the defaults, the FlexCompensation unit)
//! and on a spatial arm (`SpatialArm<N>`, the tip position, M = 3;
//! `tests/spatial_compensation.rs`). The proofs below are written for the planar arm; the
//! formulas are those of any task.
//!
//! # The law (thesis 6.4–6.6, as read here)
//! With `e_x = x_d − Λ(q_l)`, `ė_x = ẋ_d − J q̇_l` and the resolved acceleration
//! `a = J⁺(ẍ_d + β_v ė_x + β_p e_x − J̇ q̇_l) + N ξ`, `N = I − J⁺J = P Pᵀ`, `ξ = P ξ_p`:
//! - rigid joints (6.4.1): `τ_l1 = [D11+D_mr D12] a + C_1 + G_1` (+ the model's friction of the
//!   driven shaft, zero on the thesis arm);
//! - elastic joints (6.4.2): `q_md = K_t⁻¹{[D21 D22] a + C_2 + G_2} + q_l2`;
//! - motor law (6.4.5, [`MotorLaw::Compensate`]): `τ_m = D_mf(q̈_md + K_vm(q̇_md − q̇_m) + K_pm(q_md − q_m))`,
//!   or the cancel-spring baseline (6.4.4, [`MotorLaw::CancelSpring`]): the same `+ K_t(q_m − q_l2)`
//!   (+ the model's motor friction in both).
//!
//! D is the arm's [`arm::mass_matrix`]: the links plus the rotor inertia D_mr of each rigid
//! joint on its diagonal (6.3.1). D_mr sits only on the diagonal of the rigid rows, so the
//! elastic rows `[D21 D22]` are the same with or without it, and `τ_l1` contains it.
//!
//! ## Indirect approach (6.4.15–6.4.18, 6.5.5) — [`Compensation::Indirect`]
//! With `A = [D21 D22] P` (s×r), 6.4.7 reads `q_md = q_md° + K_t⁻¹ A ξ_p`. The controller state γ
//! (s×1) obeys `γ̈ + K_vm γ̇ + K_pm γ = D_mf⁻¹ K_t (q_m − q_l2)` (6.4.18) and ξ_p solves
//! `A ξ_p = K_t γ` (6.5.1) in the damped least-squares sense (6.5.3):
//! - r ≥ s (6.6.1–6.6.3): `ξ_p = Aᵀ(αI + AAᵀ)⁻¹ K_t γ` (= `(αI + AᵀA)⁻¹Aᵀ K_t γ` of 6.5.5),
//!   `h = √det(AAᵀ)`; for r > s the remaining freedom (6.6.2) `+ (I − A_d⁺A) σ` with
//!   `σ = Pᵀ ξ_2`, ξ_2 the secondary criterion ([`Secondary`]: 0, or `−λ q − κ q̇`, the
//!   joint-range gradient of 5.8.1 with a damping of the remaining self-motion);
//! - r < s (6.6.4–6.6.5): `ξ_p = (αI + AᵀA)⁻¹Aᵀ K_t γ`, h = the smallest singular value of A;
//! - `α = α₀(1 − h/h₀)` for h < h₀, else 0 (2.3.14). A floor [`DAMPING_FLOOR`] is always added
//!   so that α₀ = 0 with A = 0 gives ξ_p = 0 instead of 0/0.
//!
//! Then q_md is 6.4.2 with ξ = P ξ_p, i.e. `q_md° + K_t⁻¹ A ξ_p`, which equals 6.4.16
//! (`q_md° + γ`) when A has full row rank and α = 0, and stays exactly `q_md°` when A = 0
//! (the thesis arm, below): the compensation then changes nothing.
//!
//! What it does (6.8, continuous time, exact model): with 6.4.5 the motor error
//! `e_m = q_md − q_m` obeys `ë_m + K_vm ė_m + K_pm e_m = D_mf⁻¹K_t(q_m − q_l2)`, the same
//! equation as γ, so e_m = γ from rest. The link equations then give
//! `q̈_l = a − D⁻¹[0; K_t γ]` and `ë_x + β_v ė_x + β_p e_x = J D⁻¹[0; K_t γ]` (6.8.2), and the
//! torsion `K_t(q_m − q_l2) = T° + A ξ_p − K_t γ` with `T° = [D21 D22] J⁺(ẍ_d + β_v ė_x + β_p e_x − J̇ q̇_l) + C_2 + G_2`.
//! Without compensation (ξ = 0) the filtered torsion K_t γ is subtracted from T°; the
//! self-motion cancels that term (A ξ_p = K_t γ), so the motor follows q_md° and the torsion is
//! T° — the expression of the cancel-spring baseline 6.4.4, which has e_m → 0. Whatever the
//! scheme gains on the torsion it gains through the self-motion's effect on the state (q, q̇)
//! at which T° is taken; on S6-line-midmass that is 9 % against ξ = 0 with 6.4.5 and 20 %
//! against ξ = 0 with 6.4.4 (tests below).
//!
//! ## Direct approach (6.4.6–6.4.14) — [`Compensation::Direct`]
//! The controller states are ξ_p and ξ̇_p. Inserting `q_md = q_md° + K_t⁻¹ A ξ_p` and its two
//! exact time derivatives into 6.4.5 gives `τ_m = D_mf(q̈_md° + K_vm(q̇_md° − q̇_m) + K_pm(q_md° − q_m)) + T_N`
//! (6.4.8) with `T_N = Ψ₁ ξ̈_p + Ψ₂ ξ̇_p + Ψ₃ ξ_p` and, as read here,
//! - `Ψ₁ = D_mf K_t⁻¹ A`,
//! - `Ψ₂ = D_mf K_t⁻¹ (2Ȧ + K_vm A)`,
//! - `Ψ₃ = D_mf K_t⁻¹ (Ä + K_vm Ȧ + K_pm A)`,
//!
//! and requiring `T_N = Γ` (6.4.13–6.4.14) with `Γ = K_t(q_m − q_l2)`. Differences from the OCR:
//! (i) the OCR's 6.4.13 prints `Γ = K_t(q_l2 − q_m)`; the sign here is the one of 6.4.4 and
//! 6.4.18 (T_N must supply the spring torque that 6.4.4 adds, or the motor would not track
//! q_md°), and it makes the direct approach coincide with the indirect one when A is
//! invertible (then `A ξ_p = K_t γ` solves both); (ii) 6.4.10–6.4.12 are written for ξ with the
//! projector's rate approximated by `−J⁺J̇` (`Ω₂ = 2K_t⁻¹([Ḋ21 Ḋ22] − [D21 D22]J⁺J̇) + K_vm K_t⁻¹[D21 D22]`);
//! in the coordinates ξ_p the same expansion is exact with `Ȧ = d/dt([D21 D22] P)` and `Ä`,
//! obtained here on a second-order jet of q through the same code (Ψ_i = D_mf Ω_i P with the
//! exact rates). ξ̈_p is solved with the same DLS as γ (6.5, last paragraph): multiplying by
//! `K_t D_mf⁻¹` (diagonal),
//! `ξ̈_p = A_d⁺(K_t D_mf⁻¹ Γ − (2Ȧ + K_vm A) ξ̇_p − (Ä + K_vm Ȧ + K_pm A) ξ_p) + (I − A_d⁺A)(K_pm(σ − ξ_p) − K_vm ξ̇_p)`.
//! The last term is this project's addition: the DLS leaves the part of ξ_p in A's (near) null
//! space without dynamics; this drives it to σ (0, or the secondary criterion for r > s) with
//! the motor gains. It vanishes where A has full column rank and α = 0.
//!
//! ## The thesis arm cannot compensate (a proof) and the second algorithmic singularity
//! Only link N's centre of mass c_N (at s along link N, inertia I_N) moves with q_N, so the
//! last row of D is `D_N· = m_N (∂c_N/∂q_N)ᵀ J_cN + I_N 1ᵀ` with `∂c_N/∂q_N = s e_N⊥` (e_N⊥ ⟂ link N)
//! and `J_cN = J − (l_N − s) e_N⊥ 1ᵀ` (the tip Jacobian minus the rest of link N, which turns at
//! θ̇_N = 1ᵀq̇). Hence `D_N· = m_N s e_N⊥ᵀ J + (I_N − m_N s (l_N − s)) 1ᵀ`, and since JP = 0,
//! `A_N = D_N· P = (I_N − m_N s(l_N − s)) 1ᵀP`. For a point mass at the tip (s = l_N, I_N = 0) the
//! row is `m_N (∂p_N/∂q_N)ᵀ J`, a combination of J's rows, and A ≡ 0: self-motion cannot change
//! that joint's torque, and the scheme does nothing on the thesis' own arm (S6-line). With the
//! mass at mid-link (S6-line-midmass) `A_3 = −m₃ l₃²/4 · 1ᵀP`. `1ᵀp` is the rate of link N's
//! angle in the self-motion; it vanishes only if the self-motion keeps link N still, i.e. the
//! joint-N point fixed, i.e. the two-link chain before it moves with both ends fixed: sin q₂ = 0
//! (for N = 3). So A ∝ sin q₂ — a second algorithmic singularity besides A ≡ 0; the DLS handles it.
//!
//! ## Exact higher derivatives (6.7)
//! q̈_l and q_l⁽³⁾ of the model depend on the controller's own rigid-joint torque τ_l1 and its
//! rate (6.7.1–6.7.4). τ_l1 depends on (q_l, q̇_l, x_d … ẍ_d, γ) — not on q̈_l — so:
//! 1. τ_l1 on f64, then `q̈_l = D⁻¹([τ_l1; K_t(q_m − q_l2)] − C − G)` through [`arm::accelerations`];
//! 2. τ_l1 on first-order jets of (q_l, q̇_l), (q̇_l, q̈_l), x_d…x_d⁽³⁾, (γ, γ̇), and the same
//!    forward dynamics on those jets give τ̇_l1 and q_l⁽³⁾ exactly;
//! 3. q_md on second-order jets (q_l, q̇_l, q̈_l), (q̇_l, q̈_l, q_l⁽³⁾), x_d…x_d⁽⁴⁾,
//!    (γ, γ̇, γ̈) gives q̇_md and q̈_md, as in chapter 5 (γ̈ from 6.4.18 at the measured torsion;
//!    direct approach: (ξ_p, ξ̇_p, ξ̈_p)).
//!
//! No finite differences anywhere. The model has no spring damping (its rate would need q̈_m,
//! which depends on τ_m itself): the law treats q̈_m as 0 there.
//!
//! ## Singularities
//! - J: below the manipulability `w = √det(JJᵀ) < w₀` ([`JacobianDamping`]: relative to the
//!   model's reach R, w₀ = 0.35/9 R^M and α₀ = 0.01/9 R², so on the 3 m thesis arm
//!   w₀ = 0.35 m², α₀ = 0.01 m²; k_s = 20/s) J⁺ is replaced by the DLS `Jᵀ(JJᵀ + α_J I)⁻¹`
//!   (2.3.11) with `α_J = α₀(1 − w²/w₀²)²` and N by `I − J*J`, and the resolved acceleration
//!   gets the self-motion damping `−k_s(1 − w²/w₀²)² (I − J*J) q̇_l`; the command reports it
//!   ([`CompensationCommand::jacobian_damped`]). The weight is 2.3.14 made smooth: a
//!   polynomial in J at the singularity (w itself has an infinite rate there, which the jets
//!   would carry into q̈_md) and C¹ at w₀, so the jets stay exact. S6-line and
//!   S6-line-midmass stay above w₀ (w ≥ 0.38 m²).
//!
//!   Why this region and the self-motion damping: with ξ = 0 (and A ≡ 0 on the S6 arm, so the
//!   compensation adds none) nothing removes self-motion velocity, and as the arm stretches the
//!   joint rate that unbends it turns into self-motion. Driven from (2, 0) to (2.9999, 0),
//!   |N q̇_l| grew to 4 rad/s by t = 1.65 s, the arm swung through the stretched pose and
//!   whirled round its small self-motion loop, and |τ| reached 1e19 N·m (the controller's
//!   DOPRI5 then gave up) with w never below 0.12: at w₀ = 0.05 the DLS never acted. Entered
//!   at w₀ = 0.35 the DLS alone bounds |τ| (4.0e3 N·m) but the arm keeps whirling (0.45 rad/s
//!   3 s after the reference stopped); with the self-motion damping it comes to rest
//!   (1.6e-3 rad/s) and |τ| stays below 3.1e3 N·m. A wider region would do better (w₀ = 1,
//!   α₀ = 0.1: 160 N·m) but would change the S6 runs. The thresholds scale with the reach so
//!   that an arm of another size gets the same region in proportion: an arm scaled by s has
//!   its w scaled by s^M and JJᵀ by s².
//! - A: the DLS above.
//!
//! The damping of A has a kink at h = h₀ (α continuous, α̇ not) and, through h = ‖A‖ for
//! s = 1, at A = 0; the derivatives are exact on either side. At A = 0 the jump of α̇ only
//! reaches ξ̈_p, which enters q̈_md multiplied by A, so τ stays continuous there.
//!
//! ## The null-space basis along a run
//! P comes from [`projector_basis`] (Gram–Schmidt on N·R) with the reference R kept in the
//! controller state: for fixed R it is a smooth function of q, so its jets are exact. After a
//! step, R is renewed (set to the current P) when the Gram–Schmidt pivots fall below
//! [`Options::rebase_below`]; P's value does not change then, only its in-null-space rotation
//! rate. The indirect law's ξ = Pξ_p is independent of the basis (P → PQ leaves it unchanged),
//! so only the diagnostics A, ξ_p and the direct approach's states depend on it; those states
//! are transformed at a renewal so that ξ = Pξ_p and ξ̇ stay continuous.
//!
//! ## Integration of the controller states ([`CompensationLaw::advance`])
//! Over a communication step the master holds τ. The states (γ, γ̇) or (ξ_p, ξ̇_p) are
//! integrated by the project's DOPRI5 ([`crate::solver`]) together with a prediction of the
//! plant by the controller's own model under that held τ ([`InStep::Predicted`], default): the
//! torsion driving 6.4.18 and the Ψ of the direct approach are then those the plant goes
//! through, and with an exact model the states are exact; holding the measured state
//! ([`InStep::Held`]) instead makes γ's forcing piecewise constant, an O(h) error. The
//! reference x_d enters neither ODE (6.4.18 and 6.4.14 contain only the arm's state), so the
//! Taylor extrapolation of x_d used inside the chapter-5 generator's step
//! ([`super::hybrid::extrapolate`]) has nothing to act on here.
use crate::arm::drive::JointDrive;
use crate::arm::task::TaskArm;
use crate::arm::{ArmParams, ArmState, DynamicsTerms};
use crate::math::jets::{jet1, jet2};
use crate::math::linalg::{Basis, automatic_damping, cholesky_factor, cholesky_solve, damped_least_squares, determinant, projector_basis, symmetric_eigenvalues};
use crate::math::{Scalar, c};
use crate::solver::{Dopri5, RhsError, SolverError, SolverOptions};
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual2_64, Dual64};
use serde::{Deserialize, Serialize};

/// Always added to the DLS damping of A, so that the solve is defined when α₀ = 0 and A = 0
/// (then ξ_p = 0); negligible against AAᵀ (kg²·m⁴) wherever the compensation acts.
pub const DAMPING_FLOOR: f64 = 1e-12;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    pub beta_p: f64,
    pub beta_v: f64,
    pub k_pm: f64,
    pub k_vm: f64,
}

impl Gains {
    /// Thesis §6.9: β_p = 700, β_v = 135, K_pm = 730, K_vm = 90.
    pub const THESIS: Gains = Gains { beta_p: 700.0, beta_v: 135.0, k_pm: 730.0, k_vm: 90.0 };
}

/// How ξ is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Compensation {
    /// ξ = 0 (minimum-norm joint acceleration); γ is still integrated, as a diagnostic.
    Off,
    /// γ from 6.4.18, ξ_p from the DLS of 6.5.5.
    Indirect,
    /// ξ_p from the differential equation 6.4.14.
    Direct,
}

/// The motor law of the elastic joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotorLaw {
    /// 6.4.5: no spring term; the self-motion is meant to cancel the torsion.
    Compensate,
    /// 6.4.4: `+ K_t(q_m − q_l2)` cancels the spring torque (baseline).
    CancelSpring,
}

/// The remaining redundancy for r > s (σ of 6.6.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Secondary {
    /// σ = 0: the minimum-norm ξ_p.
    Zero,
    /// `σ = Pᵀ(−λ q − κ q̇)`: the joint-range criterion (5.8.1) plus a damping κ of the
    /// remaining self-motion. Some damping is needed in practice: with σ = 0 (or κ = 0) nothing
    /// acts on the self-motion that leaves the torsion unchanged, and on the N = 4 test path
    /// (one elastic joint, r = 2) it grows until the arm folds up.
    SelfMotion { lambda: f64, damping: f64 },
}

/// What the controller assumes about the plant inside a communication step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InStep {
    /// The measured state at the step's start, held.
    Held,
    /// The controller's model integrated under the held torque.
    Predicted,
}

/// Automatic damping `α = α₀(1 − h/h₀)` for h < h₀, else 0 (2.3.14). Absolute, unlike the
/// kinematic region's: h measures A, an inertia (kg·m², to the power s for r ≥ s), which the
/// reach alone does not scale; the thesis' α₀ = 0.25, h₀ = 0.5 suit arms of its 10 kg, 1 m links.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AutoDamping {
    pub alpha0: f64,
    pub h0: f64,
}

/// Near kinematic singularities, w = √det(JJᵀ) < w₀: the DLS of J with
/// `α_J = α₀(1 − w²/w₀²)²`, and the self-motion damping `−k_s (1 − w²/w₀²)² (I − J*J) q̇` in
/// the resolved acceleration (`self_motion` = k_s, 1/s). The thresholds are relative to the
/// model's reach R ([`TaskArm::reach`]), so that one default serves arms of any size and a
/// task in the plane or in space, as the chapter-5 law's ([`crate::math::linalg::RelativeDamping`]):
/// `w₀ = (w0_relative · R)^M` (w^(1/M), the geometric mean of J's singular values, below a
/// fraction of the reach) and `α₀ = alpha0_relative · R²` (α is added to JJᵀ, m²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JacobianDamping {
    pub alpha0_relative: f64,
    pub w0_relative: f64,
    pub self_motion: f64,
}

impl JacobianDamping {
    /// (w₀, α₀) of an arm of reach `reach` and task dimension `m`.
    pub fn thresholds(&self, reach: f64, m: usize) -> (f64, f64) {
        ((self.w0_relative * reach).powi(m as i32), self.alpha0_relative * reach * reach)
    }
}

/// Default kinematic singular region w < (0.1972 R)^M (0.1972 = √0.35 / 3), α₀ = 0.01/9 R²,
/// self-motion damping 20/s: on the thesis arm (R = 3 m, M = 2) exactly w < 0.35 m² and
/// α₀ = 0.01 m², the values these were sized with (S6-line and S6-line-midmass stay above
/// 0.38 m²).
pub const DEFAULT_JACOBIAN_DAMPING: JacobianDamping = JacobianDamping { alpha0_relative: 0.01 / 9.0, w0_relative: 0.19720265943665385, self_motion: 20.0 };

/// Default tolerances of the in-step integration. Along a closed loop one DOPRI5 step spans the
/// 1 ms communication step at this tolerance as at 1e-10/1e-12 (S6-line-midmass: the indirect
/// law and both baselines are bit-identical at either, 4.5e-11 relative in τ from a run at
/// 1e-12/1e-14; the direct approach 2.0e-8 against 3.9e-10); where the predicted plant moves
/// violently (inputs held while the law drives the motors hard) it needs 2 steps (13
/// evaluations) instead of 5 (31).
/// The states are angles of order 1e-2 rad (γ follows the torsion), so atol = 1e-10 is the
/// same relative accuracy on them as rtol on the predicted arm
/// (`tests/rust_master.rs::the_compensation_in_step_tolerance_is_converged`).
pub const DEFAULT_RTOL: f64 = 1e-8;
pub const DEFAULT_ATOL: f64 = 1e-10;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    pub compensation: Compensation,
    pub motor_law: MotorLaw,
    /// Damping of the solve for ξ_p (thesis: α₀ = 0.25, h₀ = 0.5).
    pub damping: AutoDamping,
    pub jacobian_damping: JacobianDamping,
    pub secondary: Secondary,
    pub in_step: InStep,
    /// The null-space reference is renewed after a step when the Gram–Schmidt conditioning
    /// falls below this (in [0, 1); 0.9: after the null space turned by about 25°).
    pub rebase_below: f64,
    /// Tolerances of the DOPRI5 that advances the controller states (with the prediction of
    /// the plant, [`InStep::Predicted`]); default [`DEFAULT_RTOL`], [`DEFAULT_ATOL`].
    pub solver: SolverOptions,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            compensation: Compensation::Indirect,
            motor_law: MotorLaw::Compensate,
            damping: AutoDamping { alpha0: 0.25, h0: 0.5 },
            jacobian_damping: DEFAULT_JACOBIAN_DAMPING,
            secondary: Secondary::Zero,
            in_step: InStep::Predicted,
            rebase_below: 0.9,
            solver: SolverOptions { rtol: DEFAULT_RTOL, atol: DEFAULT_ATOL, ..SolverOptions::default() },
        }
    }
}

/// Why the law could not produce a command or advance.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum LawError {
    #[error("singular configuration: {0}")]
    Singular(&'static str),
    #[error("non-finite result: {0}")]
    NonFinite(&'static str),
    #[error("integrating the controller states failed: {0}")]
    Solver(SolverError),
}

/// The law with its own copy of the arm model (which joints are elastic, K_t = stiffness,
/// D_mf, D_mr = motor_inertia): planar (`A = ArmParams<N>`, a task of M = 2) or spatial
/// (`SpatialArm<N>`, the tip position, M = 3); the formulas are the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompensationLaw<const N: usize, const M: usize = 2, A = ArmParams<N>> {
    pub model: A,
    pub gains: Gains,
    pub options: Options,
}

/// The controller's state between communication points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompensationState<const N: usize> {
    /// γ and γ̇ (6.4.18), indexed by joint (0 for rigid joints). Off/Indirect.
    pub gamma: SVector<f64, N>,
    pub dgamma: SVector<f64, N>,
    /// ξ_p and ξ̇_p (6.4.14), entries 0..r. Direct.
    pub xi_p: SVector<f64, N>,
    pub dxi_p: SVector<f64, N>,
    /// Reference for the null-space basis (columns 0..r).
    pub basis_reference: SMatrix<f64, N, N>,
    /// The DOPRI5 with its step-size memory.
    pub integrator: Dopri5,
}

/// Everything the law produces at one instant. Per-joint vectors hold values at the elastic
/// joints (q_md, γ, torsion) or the rigid ones (τ_l1) and 0 elsewhere; ξ_p entries 0..r; the
/// coupling A is padded to N×N (rows: elastic joints, columns 0..r).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompensationCommand<const N: usize, const M: usize = 2> {
    /// τ_l1 at the rigid joints, τ_m at the elastic ones.
    pub tau: SVector<f64, N>,
    pub e_x: SVector<f64, M>,
    pub tau_rigid: SVector<f64, N>,
    pub dtau_rigid: SVector<f64, N>,
    pub q_md: SVector<f64, N>,
    pub dq_md: SVector<f64, N>,
    pub d2q_md: SVector<f64, N>,
    /// Model link acceleration (6.7.1) and its rate (6.7.3) at the measured state.
    pub ddq_l: SVector<f64, N>,
    pub d3q_l: SVector<f64, N>,
    pub gamma: SVector<f64, N>,
    pub dgamma: SVector<f64, N>,
    pub d2gamma: SVector<f64, N>,
    pub xi_p: SVector<f64, N>,
    pub dxi_p: SVector<f64, N>,
    pub d2xi_p: SVector<f64, N>,
    /// ξ = P ξ_p, the null-space term of the resolved acceleration.
    pub xi: SVector<f64, N>,
    /// A = [D21 D22] P.
    pub coupling: SMatrix<f64, N, N>,
    /// α of the solve for ξ_p, and the measure h it was computed from.
    pub damping: f64,
    pub measure: f64,
    /// q_m − q_l at the elastic joints.
    pub torsion: SVector<f64, N>,
    /// √det(JJᵀ) (m^M), the damping of J (m², added to JJᵀ), and whether J was damped (near a
    /// kinematic singularity).
    pub manipulability: f64,
    pub jacobian_damping: f64,
    pub jacobian_damped: bool,
    /// P (columns 0..r) and its Gram–Schmidt conditioning against the reference.
    pub basis: SMatrix<f64, N, N>,
    pub basis_conditioning: f64,
}

/// The null-space part of the law's input.
#[derive(Clone, Copy, Debug)]
enum NullInput<T: Scalar, const N: usize> {
    /// ξ = 0.
    Zero,
    /// γ (indirect): ξ_p from the DLS.
    Gamma(SVector<T, N>),
    /// ξ_p itself (direct).
    Coordinates(SVector<T, N>),
}

/// The kinematic quantities of the null space at one configuration: all that the basis P needs.
#[derive(Clone, Copy, Debug)]
struct NullSpace<T: Scalar, const N: usize, const M: usize> {
    jacobian: SMatrix<T, M, N>,
    /// J⁺, or its DLS near a singularity, and `I − J⁺J` (`I − J*J`).
    inverse: SMatrix<T, N, M>,
    projector: SMatrix<T, N, N>,
    manipulability: T,
    jacobian_damping: T,
    /// Gain of the self-motion damping: k_s(1 − w²/w₀²)² inside the region, 0 outside.
    self_motion_damping: T,
    basis: Basis<T, N>,
}

/// The null space at one configuration with its inertial coupling A = [D21 D22] P.
#[derive(Clone, Copy, Debug)]
struct Coupling<T: Scalar, const N: usize, const M: usize> {
    null: NullSpace<T, N, M>,
    coupling: SMatrix<T, N, N>,
    measure: T,
    damping: T,
}

/// The law's terms at one instant, on any scalar.
#[derive(Clone, Copy, Debug)]
struct Resolved<T: Scalar, const N: usize, const M: usize> {
    coupling: Coupling<T, N, M>,
    xi_p: SVector<T, N>,
    tau_rigid: SVector<T, N>,
    q_md: SVector<T, N>,
    /// The model's D, C, G at the (q, q̇) of the law.
    terms: DynamicsTerms<T, N>,
}

impl<const N: usize> CompensationLaw<N> {
    /// S6-line: the thesis arm with joints 1…N−1 rigid (D_mr = 1) and joint N elastic
    /// (K_t = 100, D_mf = 1), thesis gains, indirect compensation with law 6.4.5.
    pub fn thesis() -> Self {
        let mut model = ArmParams::<N>::thesis();
        for i in 0..N - 1 {
            model.elastic[i] = false;
        }
        Self::with_model(model)
    }
}

impl<const N: usize, const M: usize, A: TaskArm<N, M>> CompensationLaw<N, M, A> {
    /// The thesis' gains and the default options on `model`.
    pub fn with_model(model: A) -> Self {
        Self { model, gains: Gains::THESIS, options: Options::default() }
    }

    /// Degrees of redundancy r = N − M and number of elastic joints s.
    pub fn redundancy(&self) -> usize {
        N.saturating_sub(M)
    }

    pub fn flexible_joints(&self) -> usize {
        (0..N).filter(|&i| self.model.drive(i).elastic).count()
    }

    fn drives(&self) -> [JointDrive; N] {
        std::array::from_fn(|i| self.model.drive(i))
    }

    /// The kinematic singular region of this model: (w₀ in m^M, α₀ in m²).
    pub fn jacobian_thresholds(&self) -> (f64, f64) {
        self.options.jacobian_damping.thresholds(self.model.reach(), M)
    }

    /// Checks the parameters; the error names the offending one.
    pub fn validate(&self) -> Result<(), String> {
        self.model.validate("model.")?;
        let nonneg = |name: &str, v: f64| if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(format!("{name} = {v} is invalid: it must be finite and >= 0")) };
        let g = &self.gains;
        nonneg("beta_p", g.beta_p)?;
        nonneg("beta_v", g.beta_v)?;
        nonneg("K_pm", g.k_pm)?;
        nonneg("K_vm", g.k_vm)?;
        let o = &self.options;
        nonneg("alpha0", o.damping.alpha0)?;
        nonneg("h0", o.damping.h0)?;
        nonneg("jacobian.alpha0", o.jacobian_damping.alpha0_relative)?;
        nonneg("jacobian.w0", o.jacobian_damping.w0_relative)?;
        if let Secondary::SelfMotion { lambda, damping } = o.secondary {
            nonneg("lambda", lambda)?;
            nonneg("secondary.damping", damping)?;
        }
        if !(o.rebase_below >= 0.0 && o.rebase_below < 1.0) {
            return Err(format!("rebase_below = {} is invalid: it must be in [0, 1)", o.rebase_below));
        }
        o.solver.validate().map_err(|e| format!("the in-step integration (solver.rtol = {}, solver.atol = {}): {e}", o.solver.rtol, o.solver.atol))?;
        if N <= M {
            return Err(format!("the law needs redundancy: {N} joints for a task of {M} coordinates leave none"));
        }
        Ok(())
    }

    /// The state at rest at the start: γ = γ̇ = 0, ξ_p = ξ̇_p = 0, the basis at q.
    pub fn initial_state(&self, q: &SVector<f64, N>) -> Result<CompensationState<N>, LawError> {
        let mut state = CompensationState {
            gamma: SVector::zeros(),
            dgamma: SVector::zeros(),
            xi_p: SVector::zeros(),
            dxi_p: SVector::zeros(),
            basis_reference: SMatrix::zeros(),
            integrator: Dopri5::new(self.options.solver),
        };
        state.basis_reference = self.null_basis::<f64>(q, None)?.basis;
        Ok(state)
    }

    /// J, its (damped) inverse, the null-space basis P, A = [D21 D22] P, h and α at q.
    fn coupling<T: Scalar>(&self, q: &SVector<T, N>, reference: Option<&SMatrix<f64, N, N>>) -> Result<Coupling<T, N, M>, LawError> {
        let pose = self.model.pose(q);
        self.coupling_at(&pose, &self.model.mass_matrix(&pose), reference)
    }

    /// J, its (damped) inverse, I − J⁺J and the null-space basis P at a pose (no inertia).
    fn null_space_at<T: Scalar>(&self, pose: &A::Pose<T>, reference: Option<&SMatrix<f64, N, N>>) -> Result<NullSpace<T, N, M>, LawError> {
        let jacobian = self.model.jacobian(pose);
        let det = determinant(&(jacobian * jacobian.transpose()));
        let (w0, alpha0) = self.jacobian_thresholds();
        // α_J = α₀(1 − w²/w₀²)², a polynomial in J: √det has an infinite rate at the
        // singularity, which the jets would carry into q̈_md. The self-motion damping has the
        // same weight.
        let region = if det.re() < w0 * w0 {
            let factor = T::one() - det / c::<T>(w0 * w0);
            factor * factor
        } else {
            T::zero()
        };
        let (jacobian_damping, self_motion_damping) = (region * c::<T>(alpha0), region * c::<T>(self.options.jacobian_damping.self_motion));
        let w = guarded_sqrt(det);
        let inverse = damped_least_squares(&jacobian, jacobian_damping)
            .ok_or(LawError::Singular("J Jᵀ is singular and the Jacobian damping is off (jacobian_damping.alpha0 = 0)"))?;
        let projector = SMatrix::<T, N, N>::identity() - inverse * jacobian;
        let basis = projector_basis(&projector, self.redundancy(), reference);
        Ok(NullSpace { jacobian, inverse, projector, manipulability: w, jacobian_damping, self_motion_damping, basis })
    }

    /// The null-space basis P at q, continued from `reference`.
    fn null_basis<T: Scalar>(&self, q: &SVector<T, N>, reference: Option<&SMatrix<f64, N, N>>) -> Result<Basis<T, N>, LawError> {
        Ok(self.null_space_at(&self.model.pose(q), reference)?.basis)
    }

    /// [`Self::coupling`] at the pose of q, whose inertia matrix is `mass`.
    fn coupling_at<T: Scalar>(&self, pose: &A::Pose<T>, mass: &SMatrix<T, N, N>, reference: Option<&SMatrix<f64, N, N>>) -> Result<Coupling<T, N, M>, LawError> {
        let null = self.null_space_at(pose, reference)?;
        let r = self.redundancy();
        let dp = mass * null.basis.basis;
        let elastic = self.drives().map(|d| d.elastic);
        let coupling = SMatrix::<T, N, N>::from_fn(|i, j| if elastic[i] && j < r { dp[(i, j)] } else { T::zero() });
        let s = self.flexible_joints();
        let measure = if s == 0 || r == 0 {
            T::zero()
        } else if r >= s {
            // det(AAᵀ) on the elastic block; the rigid rows contribute an identity.
            let mut m = coupling * coupling.transpose();
            for i in (0..N).filter(|&i| !elastic[i]) {
                m[(i, i)] = T::one();
            }
            // √det = Π L_ii of its Cholesky factor; a singular AAᵀ has h = 0.
            match cholesky_factor(&m, N) {
                Some((l, _)) => {
                    let product = (0..N).fold(T::one(), |acc, i| acc * l[(i, i)]);
                    if product.re() > 1e-100 { product } else { T::zero() }
                }
                None => T::zero(),
            }
        } else {
            let eig = symmetric_eigenvalues(&(coupling.transpose() * coupling), r);
            let smallest = (0..r).map(|k| eig[k]).fold(None, |best: Option<T>, x| match best {
                Some(b) if b.re() <= x.re() => Some(b),
                _ => Some(x),
            });
            guarded_sqrt(smallest.unwrap_or(T::zero()))
        };
        let damping = automatic_damping(measure, self.options.damping.alpha0, self.options.damping.h0);
        Ok(Coupling { null, coupling, measure, damping })
    }

    /// The damped least-squares solution x (entries 0..r) of `A x = rhs` (rhs at the elastic
    /// rows): `Aᵀ(αI + AAᵀ)⁻¹ rhs` for r ≥ s, `(αI + AᵀA)⁻¹Aᵀ rhs` for r < s.
    fn damped_solve<T: Scalar>(&self, a: &SMatrix<T, N, N>, damping: T, rhs: &SVector<T, N>) -> Result<SVector<T, N>, LawError> {
        let elastic = self.drives().map(|d| d.elastic);
        let (r, s) = (self.redundancy(), self.flexible_joints());
        let alpha = damping + c::<T>(DAMPING_FLOOR);
        let rhs = SVector::<T, N>::from_fn(|i, _| if elastic[i] { rhs[i] } else { T::zero() });
        let fail = LawError::NonFinite("the damped least-squares matrix of A is not positive definite");
        if r >= s {
            let mut m = a * a.transpose();
            for i in 0..N {
                m[(i, i)] += if elastic[i] { alpha } else { T::one() };
            }
            Ok(a.transpose() * cholesky_solve(&m, &rhs).ok_or(fail)?)
        } else {
            let mut m = a.transpose() * a;
            for j in 0..N {
                m[(j, j)] += if j < r { alpha } else { T::one() };
            }
            Ok(cholesky_solve(&m, &(a.transpose() * rhs)).ok_or(fail)?)
        }
    }

    /// σ of 6.6.2 in the basis' coordinates (entries 0..r); 0 unless r > s.
    fn secondary<T: Scalar>(&self, q: &SVector<T, N>, dq: &SVector<T, N>, basis: &SMatrix<T, N, N>) -> SVector<T, N> {
        match self.options.secondary {
            Secondary::SelfMotion { lambda, damping } if self.redundancy() > self.flexible_joints() => {
                basis.transpose() * (q * c::<T>(-lambda) - dq * c::<T>(damping))
            }
            _ => SVector::zeros(),
        }
    }

    /// 6.4.1 and 6.4.2 with ξ = P ξ_p: τ_l1, q_md and the quantities they come from.
    fn resolve<T: Scalar>(
        &self,
        q: &SVector<T, N>,
        dq: &SVector<T, N>,
        xd: &[SVector<T, M>; 3],
        null: NullInput<T, N>,
        reference: &SMatrix<f64, N, N>,
    ) -> Result<Resolved<T, N, M>, LawError> {
        let model = &self.model;
        let pose = model.pose(q);
        let terms = model.terms(&pose, dq);
        let cp = self.coupling_at(&pose, &terms.mass, Some(reference))?;
        let p = &cp.null.basis.basis;
        let drives = self.drives();
        let xi_p = match null {
            NullInput::Zero => SVector::zeros(),
            NullInput::Coordinates(x) => x,
            NullInput::Gamma(gamma) => {
                let rhs = SVector::<T, N>::from_fn(|i, _| gamma[i] * c::<T>(drives[i].stiffness));
                let mut xi_p = self.damped_solve(&cp.coupling, cp.damping, &rhs)?;
                if self.redundancy() > self.flexible_joints() {
                    let sigma = self.secondary(q, dq, p);
                    xi_p += sigma - self.damped_solve(&cp.coupling, cp.damping, &(cp.coupling * sigma))?;
                }
                xi_p
            }
        };
        let g = &self.gains;
        let e = xd[0] - model.tip(&pose);
        let de = xd[1] - cp.null.jacobian * dq;
        let task = xd[2] + de * c::<T>(g.beta_v) + e * c::<T>(g.beta_p) - model.tip_bias_acceleration(&pose, dq);
        let mut accel = cp.null.inverse * task + p * xi_p;
        if cp.null.self_motion_damping.re() > 0.0 {
            accel -= cp.null.projector * dq * cp.null.self_motion_damping;
        }
        let torque = terms.mass * accel + terms.bias + terms.gravity;
        let coulomb_velocity = model.coulomb_velocity();
        let friction = SVector::<T, N>::from_fn(|i, _| drives[i].smooth_friction_of(dq[i], coulomb_velocity));
        let tau_rigid = SVector::from_fn(|i, _| if drives[i].elastic { T::zero() } else { torque[i] + friction[i] });
        let q_md = SVector::from_fn(|i, _| if drives[i].elastic { torque[i] / c::<T>(drives[i].stiffness) + q[i] } else { T::zero() });
        Ok(Resolved { coupling: cp, xi_p, tau_rigid, q_md, terms })
    }

    /// The model's link acceleration under the rigid-joint torque (6.7.1); the elastic joints'
    /// motor torques do not enter the link side. `terms` are the model's at (state.q, state.dq).
    fn link_acceleration<T: Scalar>(&self, terms: &DynamicsTerms<T, N>, state: &ArmState<T, N>, tau_rigid: &SVector<T, N>) -> Result<SVector<T, N>, LawError> {
        terms
            .accelerations_with(&self.drives(), self.model.coulomb_velocity(), state, tau_rigid, None)
            .map(|(ddq, _)| ddq)
            .ok_or(LawError::Singular("the model's inertia matrix is not positive definite"))
    }

    /// γ̈ from 6.4.18 at the torsion q_m − q_l.
    fn gamma_acceleration(&self, q: &SVector<f64, N>, qm: &SVector<f64, N>, gamma: &SVector<f64, N>, dgamma: &SVector<f64, N>) -> SVector<f64, N> {
        let drives = self.drives();
        let g = &self.gains;
        SVector::from_fn(|i, _| {
            let d = &drives[i];
            if d.elastic { d.stiffness / d.motor_inertia * (qm[i] - q[i]) - g.k_vm * dgamma[i] - g.k_pm * gamma[i] } else { 0.0 }
        })
    }

    /// ξ̈_p of the direct approach (6.4.14 solved by the DLS, see the module doc) at the
    /// link state (q, q̇, q̈) and motor angles q_m.
    fn direct_acceleration(
        &self,
        jets: [&SVector<f64, N>; 3],
        qm: &SVector<f64, N>,
        xi_p: &SVector<f64, N>,
        dxi_p: &SVector<f64, N>,
        reference: &SMatrix<f64, N, N>,
    ) -> Result<SVector<f64, N>, LawError> {
        let cp = self.coupling::<Dual2_64>(&jet2(jets), Some(reference))?;
        let a = cp.coupling.map(|x| x.re);
        let da = cp.coupling.map(|x| x.v1);
        let d2a = cp.coupling.map(|x| x.v2);
        let damping = cp.damping.re;
        let (drives, g) = (self.drives(), &self.gains);
        let q = jets[0];
        let forcing = SVector::<f64, N>::from_fn(|i, _| {
            let d = &drives[i];
            if d.elastic { d.stiffness.powi(2) / d.motor_inertia * (qm[i] - q[i]) } else { 0.0 }
        });
        let rhs = forcing - (da * 2.0 + a * g.k_vm) * dxi_p - (d2a + da * g.k_vm + a * g.k_pm) * xi_p;
        let particular = self.damped_solve(&a, damping, &rhs)?;
        let sigma = self.secondary(q, jets[1], &cp.null.basis.basis.map(|x| x.re));
        let drive = (sigma - xi_p) * g.k_pm - dxi_p * g.k_vm;
        let homogeneous = drive - self.damped_solve(&a, damping, &(a * drive))?;
        Ok(particular + homogeneous)
    }

    /// The law at one instant: the controller state, the measured plant state and the
    /// reference `xd = [x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`.
    pub fn command(&self, state: &CompensationState<N>, meas: &ArmState<f64, N>, xd: &[SVector<f64, M>; 5]) -> Result<CompensationCommand<N, M>, LawError> {
        let reference = &state.basis_reference;
        let compensation = self.options.compensation;
        let d2gamma = self.gamma_acceleration(&meas.q, &meas.qm, &state.gamma, &state.dgamma);
        let zero = SVector::<f64, N>::zeros();

        // 1. τ_l1 and q̈_l on f64.
        let null0 = match compensation {
            Compensation::Off => NullInput::Zero,
            Compensation::Indirect => NullInput::Gamma(state.gamma),
            Compensation::Direct => NullInput::Coordinates(state.xi_p),
        };
        let r0 = self.resolve(&meas.q, &meas.dq, &[xd[0], xd[1], xd[2]], null0, reference)?;
        let ddq = self.link_acceleration(&r0.terms, meas, &r0.tau_rigid)?;
        let d2xi_p = match compensation {
            Compensation::Direct => self.direct_acceleration([&meas.q, &meas.dq, &ddq], &meas.qm, &state.xi_p, &state.dxi_p, reference)?,
            _ => zero,
        };

        // 2. τ̇_l1 and q_l⁽³⁾ on first-order jets, through the same code.
        let null1 = match compensation {
            Compensation::Off => NullInput::Zero,
            Compensation::Indirect => NullInput::Gamma(jet1(&state.gamma, &state.dgamma)),
            Compensation::Direct => NullInput::Coordinates(jet1(&state.xi_p, &state.dxi_p)),
        };
        let x1: [SVector<Dual64, M>; 3] = std::array::from_fn(|k| jet1(&xd[k], &xd[k + 1]));
        let (q1, dq1) = (jet1(&meas.q, &meas.dq), jet1(&meas.dq, &ddq));
        let r1 = self.resolve(&q1, &dq1, &x1, null1, reference)?;
        let state1 = ArmState { q: q1, dq: dq1, qm: jet1(&meas.qm, &meas.dqm), dqm: jet1(&meas.dqm, &zero) };
        let d3q = self.link_acceleration(&r1.terms, &state1, &r1.tau_rigid)?.map(|x| x.eps);

        // 3. q_md, q̇_md, q̈_md on second-order jets.
        let null2 = match compensation {
            Compensation::Off => NullInput::Zero,
            Compensation::Indirect => NullInput::Gamma(jet2([&state.gamma, &state.dgamma, &d2gamma])),
            Compensation::Direct => NullInput::Coordinates(jet2([&state.xi_p, &state.dxi_p, &d2xi_p])),
        };
        let x2: [SVector<Dual2_64, M>; 3] = std::array::from_fn(|k| jet2([&xd[k], &xd[k + 1], &xd[k + 2]]));
        let r2 = self.resolve(&jet2([&meas.q, &meas.dq, &ddq]), &jet2([&meas.dq, &ddq, &d3q]), &x2, null2, reference)?;
        let (q_md, dq_md, d2q_md) = (r2.q_md.map(|x| x.re), r2.q_md.map(|x| x.v1), r2.q_md.map(|x| x.v2));

        let (drives, g) = (self.drives(), &self.gains);
        let coulomb_velocity = self.model.coulomb_velocity();
        let tau = SVector::<f64, N>::from_fn(|i, _| {
            let d = &drives[i];
            if !d.elastic {
                return r0.tau_rigid[i];
            }
            let motor_friction = d.smooth_friction_of(meas.dqm[i], coulomb_velocity);
            let tracking = d.motor_inertia * (d2q_md[i] + g.k_vm * (dq_md[i] - meas.dqm[i]) + g.k_pm * (q_md[i] - meas.qm[i])) + motor_friction;
            match self.options.motor_law {
                MotorLaw::Compensate => tracking,
                MotorLaw::CancelSpring => tracking + d.stiffness * (meas.qm[i] - meas.q[i]),
            }
        });
        if !tau.iter().chain(d2q_md.iter()).all(|x: &f64| x.is_finite()) {
            return Err(LawError::NonFinite("the torque"));
        }
        let cp = &r0.coupling;
        let (gamma, dgamma, d2gamma) = match compensation {
            Compensation::Direct => (zero, zero, zero),
            _ => (state.gamma, state.dgamma, d2gamma),
        };
        let (w0, _) = self.jacobian_thresholds();
        Ok(CompensationCommand {
            tau,
            e_x: xd[0] - self.model.tip(&self.model.pose(&meas.q)),
            tau_rigid: r0.tau_rigid,
            dtau_rigid: r1.tau_rigid.map(|x| x.eps),
            q_md,
            dq_md,
            d2q_md,
            ddq_l: ddq,
            d3q_l: d3q,
            gamma,
            dgamma,
            d2gamma,
            xi_p: r0.xi_p,
            dxi_p: r1.xi_p.map(|x| x.eps),
            d2xi_p: r2.xi_p.map(|x| x.v2),
            xi: cp.null.basis.basis * r0.xi_p,
            coupling: cp.coupling,
            damping: cp.damping,
            measure: cp.measure,
            torsion: SVector::from_fn(|i, _| if drives[i].elastic { meas.qm[i] - meas.q[i] } else { 0.0 }),
            manipulability: cp.null.manipulability,
            jacobian_damping: cp.null.jacobian_damping,
            jacobian_damped: cp.null.manipulability < w0,
            basis: cp.null.basis.basis,
            basis_conditioning: cp.null.basis.conditioning,
        })
    }

    /// Advances the controller state over a communication step `dt` during which the plant
    /// receives the held torque `tau` (the command at the step's start), starting from the
    /// measured state `meas` (see the module doc for what happens inside the step).
    pub fn advance(&self, state: &CompensationState<N>, meas: &ArmState<f64, N>, tau: &SVector<f64, N>, dt: f64) -> Result<CompensationState<N>, LawError> {
        let direct = self.options.compensation == Compensation::Direct;
        let predicted = self.options.in_step == InStep::Predicted;
        let reference = state.basis_reference;
        // The model's accelerations at every stage: D, C, G by the model's recursions and a
        // Cholesky solve (for the planar arm at small N cheaper than the O(N) kernel
        // `arm::fast`; the same model as the dense one, to rounding).
        let model_accel = |s: &ArmState<f64, N>| self.model.accelerations(&self.model.pose(&s.q), s, tau);
        let held_accel = model_accel(meas).ok_or(LawError::Singular("the model's inertia matrix is not positive definite"))?;
        let (z, dz) = if direct { (state.xi_p, state.dxi_p) } else { (state.gamma, state.dgamma) };
        let columns = [meas.q, meas.dq, meas.qm, meas.dqm, z, dz];
        let mut y = SMatrix::<f64, N, 6>::from_fn(|i, k| columns[k][i]);
        let rhs = |_t: f64, y: &SMatrix<f64, N, 6>| -> Result<SMatrix<f64, N, 6>, RhsError> {
            let col = |k: usize| y.column(k).into_owned();
            let (s, (ddq, ddqm)) = if predicted {
                let s = ArmState { q: col(0), dq: col(1), qm: col(2), dqm: col(3) };
                let accel = model_accel(&s).ok_or(RhsError("the model's inertia matrix is not positive definite"))?;
                (s, accel)
            } else {
                (*meas, held_accel)
            };
            let (z, dz) = (col(4), col(5));
            let d2z = if direct {
                self.direct_acceleration([&s.q, &s.dq, &ddq], &s.qm, &z, &dz, &reference)
                    .map_err(|_| RhsError("the direct approach's ξ̈_p could not be solved"))?
            } else {
                self.gamma_acceleration(&s.q, &s.qm, &z, &dz)
            };
            let zero = SVector::<f64, N>::zeros();
            let rates = if predicted { [s.dq, ddq, s.dqm, ddqm, dz, d2z] } else { [zero, zero, zero, zero, dz, d2z] };
            Ok(SMatrix::from_fn(|i, k| rates[k][i]))
        };
        let mut integrator = state.integrator.clone();
        integrator.options = self.options.solver;
        integrator.integrate(rhs, 0.0, &mut y, dt).map_err(LawError::Solver)?;

        let mut next = state.clone();
        next.integrator = integrator;
        let (z, dz) = (y.column(4).into_owned(), y.column(5).into_owned());
        if direct {
            (next.xi_p, next.dxi_p) = (z, dz);
        } else {
            (next.gamma, next.dgamma) = (z, dz);
        }
        // Renew the null-space reference at the end of the step if it has gone out of date.
        let (q_end, dq_end) = (y.column(0).into_owned(), y.column(1).into_owned());
        // The check needs the basis only (on f64); its rates only if the direct approach's
        // states are transformed.
        let current = self.null_basis(&q_end, Some(&reference))?;
        if current.conditioning < self.options.rebase_below {
            let renewed_reference = current.basis;
            if direct {
                let end_pose = self.model.pose(&jet1(&q_end, &dq_end));
                let old = self.null_space_at::<Dual64>(&end_pose, Some(&reference))?.basis;
                let new = self.null_space_at::<Dual64>(&end_pose, Some(&renewed_reference))?.basis;
                // Keep ξ = Pξ_p and ξ̇ = Ṗξ_p + Pξ̇_p continuous.
                let (p_old, dp_old) = (old.basis.map(|x| x.re), old.basis.map(|x| x.eps));
                let (p_new, dp_new) = (new.basis.map(|x| x.re), new.basis.map(|x| x.eps));
                let xi = p_old * next.xi_p;
                let dxi = dp_old * next.xi_p + p_old * next.dxi_p;
                next.xi_p = p_new.transpose() * xi;
                next.dxi_p = p_new.transpose() * (dxi - dp_new * next.xi_p);
            }
            next.basis_reference = renewed_reference;
        }
        if !(next.gamma.iter().chain(next.dgamma.iter()).chain(next.xi_p.iter()).chain(next.dxi_p.iter()).all(|x| x.is_finite())) {
            return Err(LawError::NonFinite("the controller state"));
        }
        Ok(next)
    }
}

/// √x, and a constant 0 (no infinite rate on jets) for x ≤ 0 or below roundoff.
fn guarded_sqrt<T: Scalar>(x: T) -> T {
    if x.re() > 1e-200 { x.sqrt() } else { T::zero() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm;
    use crate::control::trajectory::Path;
    use crate::math::timing::TimingLaw;
    use nalgebra::Vector2;

    fn deg<const N: usize>(v: [f64; N]) -> SVector<f64, N> {
        SVector::from_fn(|i, _| v[i].to_radians())
    }

    /// The S6 arm: joints 1, 2 rigid (D_mr = 1), joint 3 elastic (K_t = 100, D_mf = 1), link 3's
    /// mass at `com3` from joint 3 (1: the thesis arm, 0.5: midmass).
    fn s6_arm(com3: f64) -> ArmParams<3> {
        let mut arm = ArmParams::<3>::thesis();
        arm.elastic = SVector::from([false, false, true]);
        arm.com[2] = com3;
        arm
    }

    fn law_for<const N: usize>(model: &ArmParams<N>, compensation: Compensation, motor_law: MotorLaw) -> CompensationLaw<N> {
        CompensationLaw { model: model.clone(), gains: Gains::THESIS, options: Options { compensation, motor_law, ..Options::default() } }
    }

    fn s6_path() -> Path<2> {
        Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(0.0, -1.0), duration: 4.0, law: TimingLaw::Nonic }
    }

    /// Plant right-hand side under a held torque: (q̇, q̈, q̇_m, q̈_m).
    fn plant_rhs<const N: usize>(arm: &ArmParams<N>, s: &ArmState<f64, N>, tau: &SVector<f64, N>) -> ArmState<f64, N> {
        let (ddq, ddqm) = arm::accelerations(arm, s, tau, &Vector2::zeros()).unwrap();
        ArmState { q: s.dq, dq: ddq, qm: s.dqm, dqm: ddqm }
    }

    fn axpy<const N: usize>(s: &ArmState<f64, N>, k: &ArmState<f64, N>, h: f64) -> ArmState<f64, N> {
        ArmState { q: s.q + k.q * h, dq: s.dq + k.dq * h, qm: s.qm + k.qm * h, dqm: s.dqm + k.dqm * h }
    }

    /// Classical RK4 step of the plant with the torque held.
    fn plant_step<const N: usize>(arm: &ArmParams<N>, s: &ArmState<f64, N>, tau: &SVector<f64, N>, h: f64) -> ArmState<f64, N> {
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

    #[derive(Debug)]
    struct Figures<const N: usize> {
        max_ex: f64,
        final_ex: f64,
        /// max |q_m − q_l| over the elastic joints (rad).
        max_torsion: f64,
        max_coupling: f64,
        max_tau: f64,
        max_motor_error: f64,
        max_damping: f64,
        min_manipulability: f64,
        jacobian_damped: bool,
        links: Vec<SVector<f64, N>>,
    }

    impl<const N: usize> Figures<N> {
        fn print(&self, name: &str) {
            eprintln!(
                "{name}: max|e_x| {:.3e} m, final {:.3e} m, max|q_m − q_l| {:.4}° ({:.4e} rad), max|A| {:.4}, max α {:.3}, max|τ| {:.1} N·m, max|q_md − q_m| {:.3e} rad, min w {:.3} m², J damped: {}",
                self.max_ex,
                self.final_ex,
                self.max_torsion.to_degrees(),
                self.max_torsion,
                self.max_coupling,
                self.max_damping,
                self.max_tau,
                self.max_motor_error,
                self.min_manipulability,
                self.jacobian_damped
            );
        }

        fn max_link_difference(&self, other: &Self) -> f64 {
            self.links.iter().zip(&other.links).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max)
        }
    }

    /// Master loop of scenarios.md: the plant at rest on the path, the torque read at t_k and
    /// held over [t_k, t_k + h] (plant: 4 RK4 substeps), then the controller advanced.
    fn run_zoh<const N: usize>(law: &CompensationLaw<N>, plant: &ArmParams<N>, path: &Path<2>, q0: &SVector<f64, N>, t_end: f64, h: f64) -> Figures<N> {
        let mut s = ArmState { q: *q0, dq: SVector::zeros(), qm: *q0, dqm: SVector::zeros() };
        let mut state = law.initial_state(q0).unwrap();
        let steps = (t_end / h).round() as usize;
        let mut f = Figures {
            max_ex: 0.0,
            final_ex: 0.0,
            max_torsion: 0.0,
            max_coupling: 0.0,
            max_tau: 0.0,
            max_motor_error: 0.0,
            max_damping: 0.0,
            min_manipulability: f64::INFINITY,
            jacobian_damped: false,
            links: Vec::with_capacity(steps + 1),
        };
        for k in 0..=steps {
            let t = k as f64 * h;
            let cmd = law.command(&state, &s, &path.sample(t)).unwrap_or_else(|e| panic!("t = {t}: {e}"));
            f.max_ex = f.max_ex.max(cmd.e_x.norm());
            f.final_ex = cmd.e_x.norm();
            f.max_torsion = f.max_torsion.max(cmd.torsion.amax());
            f.max_coupling = f.max_coupling.max(cmd.coupling.amax());
            f.max_tau = f.max_tau.max(cmd.tau.amax());
            f.max_damping = f.max_damping.max(cmd.damping);
            f.jacobian_damped |= cmd.jacobian_damped;
            f.min_manipulability = f.min_manipulability.min(cmd.manipulability);
            let motor_error = SVector::<f64, N>::from_fn(|i, _| if plant.elastic[i] { cmd.q_md[i] - s.qm[i] } else { 0.0 });
            f.max_motor_error = f.max_motor_error.max(motor_error.amax());
            f.links.push(s.q);
            if k == steps {
                break;
            }
            let start = s;
            for _ in 0..4 {
                s = plant_step(plant, &s, &cmd.tau, h / 4.0);
            }
            state = law.advance(&state, &start, &cmd.tau, h).unwrap_or_else(|e| panic!("t = {t}: {e}"));
        }
        f
    }

    /// The plant and controller states after running the ZOH loop to `t0`.
    fn state_at<const N: usize>(law: &CompensationLaw<N>, path: &Path<2>, q0: &SVector<f64, N>, t0: f64, h: f64) -> (ArmState<f64, N>, CompensationState<N>) {
        let mut s = ArmState { q: *q0, dq: SVector::zeros(), qm: *q0, dqm: SVector::zeros() };
        let mut state = law.initial_state(q0).unwrap();
        for k in 0..(t0 / h).round() as usize {
            let cmd = law.command(&state, &s, &path.sample(k as f64 * h)).unwrap();
            let start = s;
            for _ in 0..4 {
                s = plant_step(&law.model, &s, &cmd.tau, h / 4.0);
            }
            state = law.advance(&state, &start, &cmd.tau, h).unwrap();
        }
        (s, state)
    }

    /// Every derivative the law uses against central differences of its f64 evaluation along
    /// the true continuous closed loop (plant = model, law evaluated at every instant, the
    /// controller states integrated with it) through (s0, c0) at t0; returns the relative
    /// errors for the two steps δ (the second half the first) with the quantities' names.
    fn central_difference_errors<const N: usize>(
        law: &CompensationLaw<N>,
        path: &Path<2>,
        s0: &ArmState<f64, N>,
        c0: &CompensationState<N>,
        t0: f64,
        deltas: [f64; 2],
    ) -> (Vec<&'static str>, [Vec<f64>; 2]) {
        let direct = law.options.compensation == Compensation::Direct;
        type X<const N: usize> = (ArmState<f64, N>, SVector<f64, N>, SVector<f64, N>);
        let controller = |x: &X<N>| {
            let mut c = c0.clone();
            if direct {
                (c.xi_p, c.dxi_p) = (x.1, x.2);
            } else {
                (c.gamma, c.dgamma) = (x.1, x.2);
            }
            c
        };
        let command = |t: f64, x: &X<N>| law.command(&controller(x), &x.0, &path.sample(t)).unwrap();
        let rhs = |t: f64, x: &X<N>| -> X<N> {
            let cmd = command(t, x);
            (plant_rhs(&law.model, &x.0, &cmd.tau), x.2, if direct { cmd.d2xi_p } else { cmd.d2gamma })
        };
        let add = |x: &X<N>, k: &X<N>, h: f64| -> X<N> { (axpy(&x.0, &k.0, h), x.1 + k.1 * h, x.2 + k.2 * h) };
        let advance = |x0: &X<N>, dt: f64| -> X<N> {
            crate::solver::rk4_on(x0, t0, dt, 200, &rhs, &add)
        };
        let x0: X<N> = if direct { (*s0, c0.xi_p, c0.dxi_p) } else { (*s0, c0.gamma, c0.dgamma) };
        let at = command(t0, &x0);
        let names = vec!["q̈_l", "q_l⁽³⁾", "τ̇_l1", "q̇_md", "q̈_md", "ξ̇_p", "ξ̈_p", "γ̈ / ξ̈_p state"];
        let mut errors = [Vec::new(), Vec::new()];
        for (slot, delta) in deltas.into_iter().enumerate() {
            let (xp, xm) = (advance(&x0, delta), advance(&x0, -delta));
            let (cp, cm) = (command(t0 + delta, &xp), command(t0 - delta, &xm));
            let rel = |plus: &SVector<f64, N>, minus: &SVector<f64, N>, exact: &SVector<f64, N>| ((plus - minus) / (2.0 * delta) - exact).amax() / exact.amax();
            errors[slot] = vec![
                rel(&xp.0.dq, &xm.0.dq, &at.ddq_l),
                rel(&cp.ddq_l, &cm.ddq_l, &at.d3q_l),
                rel(&cp.tau_rigid, &cm.tau_rigid, &at.dtau_rigid),
                rel(&cp.q_md, &cm.q_md, &at.dq_md),
                rel(&cp.dq_md, &cm.dq_md, &at.d2q_md),
                rel(&cp.xi_p, &cm.xi_p, &at.dxi_p),
                rel(&cp.dxi_p, &cm.dxi_p, &at.d2xi_p),
                rel(&xp.2, &xm.2, if direct { &at.d2xi_p } else { &at.d2gamma }),
            ];
        }
        (names, errors)
    }

    fn assert_second_order(case: &str, names: &[&str], errors: &[Vec<f64>; 2]) {
        for (k, name) in names.iter().enumerate() {
            let (coarse, fine) = (errors[0][k], errors[1][k]);
            eprintln!("{case}: {name}: relative error {coarse:.2e} (δ), {fine:.2e} (δ/2), ratio {:.2}", coarse / fine);
            assert!(fine < 1e-4, "{case}: {name}: relative error {fine:e}");
            let ratio = coarse / fine;
            assert!(ratio > 3.5 && ratio < 4.5, "{case}: {name}: error ratio {ratio} (∝ δ² expected), {errors:?}");
        }
    }

    #[test]
    fn jets_match_central_differences_indirect() {
        let law = law_for(&s6_arm(0.5), Compensation::Indirect, MotorLaw::Compensate);
        let path = s6_path();
        let q0 = deg([60.0, -120.0, 60.0]);
        for t0 in [1.2, 2.5] {
            let (s0, c0) = state_at(&law, &path, &q0, t0, 1e-3);
            let cmd = law.command(&c0, &s0, &path.sample(t0)).unwrap();
            eprintln!("t0 = {t0}: h = {:.3}, α = {:.3}, ξ_p = {:.3e}", cmd.measure, cmd.damping, cmd.xi_p[0]);
            // Away from the kink of α at h = h₀, with the DLS active at t0 = 1.2.
            assert!((cmd.measure - 0.5).abs() > 0.02 && !cmd.jacobian_damped);
            let (names, errors) = central_difference_errors(&law, &path, &s0, &c0, t0, [2e-4, 1e-4]);
            assert_second_order(&format!("indirect, midmass, t0 = {t0}"), &names, &errors);
        }
    }

    /// r > s: N = 4, joints 1–3 rigid (D_mr = 1), joint 4 elastic, 10 kg at mid-link everywhere.
    fn four_joint_arm() -> ArmParams<4> {
        let mut arm = ArmParams::<4>::thesis();
        arm.elastic = SVector::from([false, false, false, true]);
        arm.com = SVector::repeat(0.5);
        arm
    }

    /// Its path: from q = [60, −90, 30, −60]° (tip (2.866, −0.5)) straight to (1.0, −1.5), nonic over 4 s.
    fn four_joint_path() -> (SVector<f64, 4>, Path<2>) {
        let q0 = deg([60.0, -90.0, 30.0, -60.0]);
        let start = arm::tip(&four_joint_arm(), &q0);
        (q0, Path::Line { start, end: Vector2::new(1.0, -1.5), duration: 4.0, law: TimingLaw::Nonic })
    }

    /// r < s: N = 3, joint 1 rigid, joints 2 and 3 elastic, link 3's mass at mid-link.
    fn two_elastic_arm() -> ArmParams<3> {
        let mut arm = s6_arm(0.5);
        arm.elastic = SVector::from([false, true, true]);
        arm
    }

    #[test]
    fn jets_match_central_differences_more_redundancy() {
        let arm = four_joint_arm();
        let (q0, path) = four_joint_path();
        let law = law_for(&arm, Compensation::Indirect, MotorLaw::Compensate);
        for t0 in [0.3, 0.8] {
            let (s0, c0) = state_at(&law, &path, &q0, t0, 1e-3);
            let cmd = law.command(&c0, &s0, &path.sample(t0)).unwrap();
            eprintln!("t0 = {t0}: h = {:.3}, α = {:.3}, ξ_p = {:?}", cmd.measure, cmd.damping, cmd.xi_p.as_slice());
            let (names, errors) = central_difference_errors(&law, &path, &s0, &c0, t0, [2e-4, 1e-4]);
            assert_second_order(&format!("indirect, N = 4, t0 = {t0}"), &names, &errors);
        }
    }
    #[test]
    fn jets_match_central_differences_direct_and_fewer_redundancies() {
        let path = s6_path();
        let q0 = deg([60.0, -120.0, 60.0]);
        let direct = law_for(&s6_arm(0.5), Compensation::Direct, MotorLaw::Compensate);
        let (s0, c0) = state_at(&direct, &path, &q0, 1.2, 1e-3);
        let (names, errors) = central_difference_errors(&direct, &path, &s0, &c0, 1.2, [2e-4, 1e-4]);
        assert_second_order("direct, midmass, t0 = 1.2", &names, &errors);
        let few = law_for(&two_elastic_arm(), Compensation::Indirect, MotorLaw::Compensate);
        let (s0, c0) = state_at(&few, &path, &q0, 1.2, 1e-3);
        let cmd = few.command(&c0, &s0, &path.sample(1.2)).unwrap();
        assert!((cmd.measure - 0.5).abs() > 0.02, "h = {}", cmd.measure);
        let (names, errors) = central_difference_errors(&few, &path, &s0, &c0, 1.2, [2e-4, 1e-4]);
        assert_second_order("indirect, r < s, t0 = 1.2", &names, &errors);
        // r = 2 < s = 3 (N = 4, joints 2–4 elastic): h from the Jacobi eigenvalues on jets.
        let mut arm = four_joint_arm();
        arm.elastic = SVector::from([false, true, true, true]);
        let (q4, path4) = four_joint_path();
        let mut three = law_for(&arm, Compensation::Indirect, MotorLaw::Compensate);
        three.options.damping.h0 = 0.8;
        let (s0, c0) = state_at(&three, &path4, &q4, 1.5, 1e-3);
        let cmd = three.command(&c0, &s0, &path4.sample(1.5)).unwrap();
        eprintln!("r = 2 < s = 3 at t0 = 1.5: h = {:.3} (smallest singular value of A), α = {:.3}", cmd.measure, cmd.damping);
        assert!(cmd.damping > 0.0 && (cmd.measure - 0.8).abs() > 0.02);
        let (names, errors) = central_difference_errors(&three, &path4, &s0, &c0, 1.5, [8e-4, 4e-4]);
        assert_second_order("indirect, r = 2 < s = 3, t0 = 1.5", &names, &errors);
        // r > s with the secondary criterion (it depends on q̇, so it enters every jet).
        let mut more = law_for(&four_joint_arm(), Compensation::Indirect, MotorLaw::Compensate);
        more.options.secondary = Secondary::SelfMotion { lambda: 0.5, damping: 5.0 };
        let (q4, path4) = four_joint_path();
        let (s0, c0) = state_at(&more, &path4, &q4, 1.0, 1e-3);
        let (names, errors) = central_difference_errors(&more, &path4, &s0, &c0, 1.0, [2e-4, 1e-4]);
        assert_second_order("indirect, r > s, secondary criterion, t0 = 1.0", &names, &errors);
    }

    #[test]
    fn direct_approach_obeys_its_differential_equation() {
        // Where A has full rank and α = 0, ξ_p from 6.4.14 makes y = K_t⁻¹ A ξ_p obey
        // ÿ + K_vm ẏ + K_pm y = D_mf⁻¹ K_t (q_m − q_l) (T_N = Γ). y from the f64 outputs A and
        // ξ_p, its rates by central differences along the continuous closed loop.
        let law = law_for(&s6_arm(0.5), Compensation::Direct, MotorLaw::Compensate);
        let path = s6_path();
        let t0 = 1.2;
        let (s0, c0) = state_at(&law, &path, &deg([60.0, -120.0, 60.0]), t0, 1e-3);
        type X = (ArmState<f64, 3>, SVector<f64, 3>, SVector<f64, 3>);
        let command = |t: f64, x: &X| {
            let mut c = c0.clone();
            (c.xi_p, c.dxi_p) = (x.1, x.2);
            law.command(&c, &x.0, &path.sample(t)).unwrap()
        };
        let rhs = |t: f64, x: &X| -> X {
            let cmd = command(t, x);
            (plant_rhs(&law.model, &x.0, &cmd.tau), x.2, cmd.d2xi_p)
        };
        let add = |x: &X, k: &X, h: f64| -> X { (axpy(&x.0, &k.0, h), x.1 + k.1 * h, x.2 + k.2 * h) };
        let integrate = |dt: f64| -> X {
            let x0: X = (s0, c0.xi_p, c0.dxi_p);
            crate::solver::rk4_on(&x0, t0, dt, 100, &rhs, &add)
        };
        let y = |t: f64, x: &X| {
            let cmd = command(t, x);
            ((cmd.coupling * cmd.xi_p)[2] / law.model.stiffness[2], cmd)
        };
        let delta = 1e-3;
        let (y0, c) = y(t0, &(s0, c0.xi_p, c0.dxi_p));
        assert!(c.damping == 0.0 && c.measure > 0.6, "h = {}", c.measure);
        let (yp, _) = y(t0 + delta, &integrate(delta));
        let (ym, _) = y(t0 - delta, &integrate(-delta));
        let g = &law.gains;
        let lhs = (yp - 2.0 * y0 + ym) / (delta * delta) + g.k_vm * (yp - ym) / (2.0 * delta) + g.k_pm * y0;
        let forcing = law.model.stiffness[2] / law.model.motor_inertia[2] * c.torsion[2];
        eprintln!("direct approach: ÿ + K_vm ẏ + K_pm y = {lhs:.6e}, D_mf⁻¹K_t(q_m − q_l) = {forcing:.6e}");
        assert!((lhs - forcing).abs() < 1e-5 * forcing.abs(), "{lhs} vs {forcing}");
    }

    #[test]
    fn s6_line_thesis_arm() {
        let arm = s6_arm(1.0);
        let (path, q0) = (s6_path(), deg([60.0, -120.0, 60.0]));
        let run = |c, m| run_zoh(&law_for(&arm, c, m), &arm, &path, &q0, 6.0, 1e-3);
        let compensated = run(Compensation::Indirect, MotorLaw::Compensate);
        let plain = run(Compensation::Off, MotorLaw::Compensate);
        let cancel = run(Compensation::Off, MotorLaw::CancelSpring);
        let compensated_cancel = run(Compensation::Indirect, MotorLaw::CancelSpring);
        compensated.print("S6-line, compensation + 6.4.5");
        plain.print("S6-line, ξ = 0 + 6.4.5");
        cancel.print("S6-line, ξ = 0 + 6.4.4");
        compensated_cancel.print("S6-line, compensation + 6.4.4");
        let same = compensated.max_link_difference(&plain);
        let same_cancel = compensated_cancel.max_link_difference(&cancel);
        eprintln!("S6-line: max|A| {:.2e}; compensated − ξ = 0 runs: {same:.2e} rad (6.4.5), {same_cancel:.2e} rad (6.4.4)", compensated.max_coupling);
        assert!(compensated.max_coupling <= 1e-9, "max|A| = {}", compensated.max_coupling);
        assert!(same <= 1e-9 && same_cancel <= 1e-9, "{same}, {same_cancel}");
        assert!(cancel.max_ex <= 5e-6, "max|e_x| with 6.4.4 = {}", cancel.max_ex);
        assert!(!compensated.jacobian_damped);
    }

    #[test]
    fn s6_line_midmass() {
        let arm = s6_arm(0.5);
        let (path, q0) = (s6_path(), deg([60.0, -120.0, 60.0]));
        let run = |c, m| run_zoh(&law_for(&arm, c, m), &arm, &path, &q0, 6.0, 1e-3);
        let compensated = run(Compensation::Indirect, MotorLaw::Compensate);
        let plain = run(Compensation::Off, MotorLaw::Compensate);
        let cancel = run(Compensation::Off, MotorLaw::CancelSpring);
        let direct = run(Compensation::Direct, MotorLaw::Compensate);
        compensated.print("S6-line-midmass, compensation + 6.4.5");
        plain.print("S6-line-midmass, ξ = 0 + 6.4.5");
        cancel.print("S6-line-midmass, ξ = 0 + 6.4.4");
        direct.print("S6-line-midmass, direct approach + 6.4.5");
        let lower = |than: &Figures<3>, by: &Figures<3>| 1.0 - by.max_torsion / than.max_torsion;
        eprintln!(
            "S6-line-midmass: peak torsion lowered by {:.1} % against ξ = 0 + 6.4.5, by {:.1} % against ξ = 0 + 6.4.4; direct approach: by {:.1} % against ξ = 0 + 6.4.5",
            100.0 * lower(&plain, &compensated),
            100.0 * lower(&cancel, &compensated),
            100.0 * lower(&plain, &direct)
        );
        assert!(compensated.max_coupling >= 0.5, "max|A| = {}", compensated.max_coupling);
        assert!(lower(&plain, &compensated) >= 0.08);
        assert!(lower(&cancel, &compensated) >= 0.18);
        assert!(compensated.max_ex <= 1e-3, "max|e_x| = {}", compensated.max_ex);
        assert!(direct.max_torsion < plain.max_torsion);
        // The path crosses the algorithmic singularity A = 0 (α reaches α₀) without harm.
        assert!(compensated.max_damping > 0.2);
    }

    #[test]
    fn more_redundancy_than_flexibility() {
        let arm = four_joint_arm();
        let (q0, path) = four_joint_path();
        let mut law = law_for(&arm, Compensation::Indirect, MotorLaw::Compensate);
        law.options.secondary = Secondary::SelfMotion { lambda: 0.0, damping: 5.0 };
        let compensated = run_zoh(&law, &arm, &path, &q0, 6.0, 1e-3);
        let plain = run_zoh(&law_for(&arm, Compensation::Off, MotorLaw::Compensate), &arm, &path, &q0, 6.0, 1e-3);
        compensated.print("r > s (N = 4, joint 4 elastic), compensation + self-motion damping 5/s + 6.4.5");
        plain.print("r > s (N = 4, joint 4 elastic), ξ = 0 + 6.4.5");
        assert!(compensated.max_ex <= 1e-3, "max|e_x| = {}", compensated.max_ex);
        assert!(compensated.final_ex <= 1e-4 && !compensated.jacobian_damped);
    }

    #[test]
    fn less_redundancy_than_flexibility() {
        let arm = two_elastic_arm();
        let (path, q0) = (s6_path(), deg([60.0, -120.0, 60.0]));
        let compensated = run_zoh(&law_for(&arm, Compensation::Indirect, MotorLaw::Compensate), &arm, &path, &q0, 6.0, 1e-3);
        let plain = run_zoh(&law_for(&arm, Compensation::Off, MotorLaw::Compensate), &arm, &path, &q0, 6.0, 1e-3);
        compensated.print("r < s (joints 2, 3 elastic, midmass), compensation + 6.4.5");
        plain.print("r < s (joints 2, 3 elastic, midmass), ξ = 0 + 6.4.5");
        assert!(compensated.max_ex <= 1e-3, "max|e_x| = {}", compensated.max_ex);
        assert!(compensated.max_coupling >= 0.5 && compensated.final_ex <= 1e-6);
    }

    /// Joint angles from a fixed linear congruential sequence, in (−π, π).
    fn configurations<const N: usize>(count: usize) -> Vec<SVector<f64, N>> {
        let mut next = crate::math::test_sequence(0x2545_f491_4f6c_dd1d);
        (0..count).map(|_| SVector::from_fn(|_, _| next() * std::f64::consts::PI)).collect()
    }

    #[test]
    fn coupling_vanishes_with_a_tip_mass_and_follows_sin_q2() {
        // Thesis arm (point masses at the link ends): A ≡ 0, for N = 3 and for N = 5 with the
        // last joint elastic; outside the kinematic singular region, where P spans the null
        // space of J (inside it, the range of the damped I − J*J).
        let thesis = law_for(&s6_arm(1.0), Compensation::Indirect, MotorLaw::Compensate);
        let five = CompensationLaw::<5>::thesis();
        let mut worst: f64 = 0.0;
        let w0 = thesis.jacobian_thresholds().0;
        for q in configurations::<3>(200) {
            if let Some(cp) = thesis.coupling::<f64>(&q, None).ok().filter(|cp| cp.null.manipulability >= w0) {
                worst = worst.max(cp.coupling.amax());
            }
        }
        let w0_five = five.jacobian_thresholds().0;
        for q in configurations::<5>(200) {
            if let Some(cp) = five.coupling::<f64>(&q, None).ok().filter(|cp| cp.null.manipulability >= w0_five) {
                worst = worst.max(cp.coupling.amax());
            }
        }
        assert!(worst < 1e-12, "max|A| on the thesis arm = {worst}");
        // Mass m at s along link 3 with inertia I: |A| = |I − m s(l − s)| l₁ l₂ |sin q₂| / ‖J_x × J_y‖,
        // J written out here from the link angles.
        let mut arm = s6_arm(0.3);
        arm.inertia[2] = 0.4;
        let law = law_for(&arm, Compensation::Indirect, MotorLaw::Compensate);
        for q in configurations::<3>(200) {
            let theta = [q[0], q[0] + q[1], q[0] + q[1] + q[2]];
            let row = |f: fn(f64) -> f64, sign: f64| -> [f64; 3] { std::array::from_fn(|k| (k..3).map(|j| sign * f(theta[j])).sum()) };
            let (jx, jy) = (row(f64::sin, -1.0), row(f64::cos, 1.0));
            let cross = [jx[1] * jy[2] - jx[2] * jy[1], jx[2] * jy[0] - jx[0] * jy[2], jx[0] * jy[1] - jx[1] * jy[0]];
            let norm = cross.iter().map(|x| x * x).sum::<f64>().sqrt();
            // ‖J_x × J_y‖ is the manipulability w.
            if norm < w0 {
                continue;
            }
            let expected = (0.4 - 10.0 * 0.3 * 0.7_f64).abs() * q[1].sin().abs() / norm;
            let a = law.coupling::<f64>(&q, None).unwrap().coupling[(2, 0)];
            assert!((a.abs() - expected).abs() < 1e-12, "q = {q:?}: |A| = {}, expected {expected}", a.abs());
        }
        // So A = 0 at q₂ = 0 whatever the other angles: the second algorithmic singularity.
        let a = law.coupling::<f64>(&SVector::from([0.7, 0.0, -1.1]), None).unwrap().coupling;
        assert!(a.amax() < 1e-14);
    }

    #[test]
    fn kinematic_singularity_is_bounded_and_reported() {
        // Towards the stretched arm (q₂ = q₃ = ε → 0) with a 1 cm tip error partly along the
        // singular (radial) direction: the damped law stays bounded and says so; the
        // undamped one grows without bound.
        let law = law_for(&s6_arm(0.5), Compensation::Indirect, MotorLaw::Compensate);
        let undamped = CompensationLaw { options: Options { jacobian_damping: JacobianDamping { alpha0_relative: 0.0, self_motion: 0.0, ..DEFAULT_JACOBIAN_DAMPING }, ..law.options }, ..law.clone() };
        let mut state = law.initial_state(&deg([60.0, -120.0, 60.0])).unwrap();
        state.gamma[2] = 0.01;
        let at = |eps: f64| {
            let q = SVector::from([0.3, eps, -eps]);
            let tip = arm::tip(&law.model, &q);
            let radial = tip / tip.norm();
            let xd = [tip + (Vector2::new(-radial.y, radial.x) - radial) * 0.01, Vector2::zeros(), Vector2::zeros(), Vector2::zeros(), Vector2::zeros()];
            (ArmState { q, dq: SVector::from([0.1, -0.2, 0.1]), qm: q + SVector::from([0.0, 0.0, 0.01]), dqm: SVector::zeros() }, xd)
        };
        let mut largest: f64 = 0.0;
        let (s, xd) = at(1e-2);
        let reference = law.command(&state, &s, &xd).unwrap().tau.amax();
        for eps in [1e-3, 1e-5, 1e-8, 0.0] {
            let (s, xd) = at(eps);
            let cmd = law.command(&state, &s, &xd).unwrap();
            assert!(cmd.jacobian_damped, "ε = {eps}: w = {}", cmd.manipulability);
            largest = largest.max(cmd.tau.amax());
            let plain = undamped.command(&state, &s, &xd).map(|c| c.tau.amax());
            eprintln!("ε = {eps:e}: w = {:.2e} m², α_J = {:.2e}, |τ| = {:.1} N·m damped, {plain:?} undamped", cmd.manipulability, cmd.jacobian_damping, cmd.tau.amax());
            // Undamped: 1/ε growth, and at ε = 0 either a singular JJᵀ or a roundoff-sized one.
            if eps <= 1e-5 {
                assert!(plain.is_err() || plain.unwrap() > 1e3 * reference, "{plain:?}");
            }
        }
        eprintln!("|τ| at ε = 1e-2: {reference:.1} N·m, largest closer in: {largest:.1} N·m");
        assert!(largest < 3.0 * reference);
        // Far from singularities nothing is damped.
        let meas = ArmState { q: deg([60.0, -120.0, 60.0]), dq: SVector::zeros(), qm: deg([60.0, -120.0, 60.0]), dqm: SVector::zeros() };
        let cmd = law.command(&state, &meas, &s6_path().sample(0.0)).unwrap();
        assert!(!cmd.jacobian_damped && cmd.jacobian_damping == 0.0);
    }

    #[test]
    fn no_damping_at_zero_coupling_gives_no_nan() {
        // Thesis arm: A = 0 (exactly 0 in f64 at this configuration, roundoff elsewhere), α₀ = 0.
        let mut law = law_for(&s6_arm(1.0), Compensation::Indirect, MotorLaw::Compensate);
        law.options.damping.alpha0 = 0.0;
        let q = deg([60.0, -120.0, 60.0]);
        let mut state = law.initial_state(&q).unwrap();
        (state.gamma[2], state.dgamma[2]) = (0.02, -0.1);
        let meas = ArmState { q, dq: SVector::from([0.1, -0.2, 0.3]), qm: q + SVector::from([0.0, 0.0, 0.01]), dqm: SVector::from([0.1, -0.2, 0.2]) };
        let cmd = law.command(&state, &meas, &s6_path().sample(1.0)).unwrap();
        assert!(cmd.damping == 0.0 && cmd.xi_p.iter().all(|x| x.is_finite() && x.abs() < 1e-6), "ξ_p = {:?}", cmd.xi_p);
        assert!(cmd.tau.iter().chain(cmd.d2q_md.iter()).all(|x| x.is_finite()));
        let next = law.advance(&state, &meas, &cmd.tau, 1e-3).unwrap();
        assert!(next.gamma.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn advance_predicts_the_plant_under_the_held_torque() {
        // One communication step from a moving state: γ from `advance` against an independent
        // fine RK4 of the plant with γ under the held τ. Held measurements are O(h) worse.
        let law = law_for(&s6_arm(0.5), Compensation::Indirect, MotorLaw::Compensate);
        let path = s6_path();
        let (s0, c0) = state_at(&law, &path, &deg([60.0, -120.0, 60.0]), 1.0, 1e-3);
        let cmd = law.command(&c0, &s0, &path.sample(1.0)).unwrap();
        let h = 1e-3;
        let (mut s, mut gamma, mut dgamma) = (s0, c0.gamma[2], c0.dgamma[2]);
        let n = 1000;
        let g = &law.gains;
        let f = |s: &ArmState<f64, 3>, gamma: f64, dgamma: f64| {
            (plant_rhs(&law.model, s, &cmd.tau), dgamma, 100.0 * (s.qm[2] - s.q[2]) - g.k_vm * dgamma - g.k_pm * gamma)
        };
        for _ in 0..n {
            let dt = h / n as f64;
            let (k1, a1, b1) = f(&s, gamma, dgamma);
            let (k2, a2, b2) = f(&axpy(&s, &k1, dt / 2.0), gamma + a1 * dt / 2.0, dgamma + b1 * dt / 2.0);
            let (k3, a3, b3) = f(&axpy(&s, &k2, dt / 2.0), gamma + a2 * dt / 2.0, dgamma + b2 * dt / 2.0);
            let (k4, a4, b4) = f(&axpy(&s, &k3, dt), gamma + a3 * dt, dgamma + b3 * dt);
            for (k, w) in [(k1, 1.0), (k2, 2.0), (k3, 2.0), (k4, 1.0)] {
                s = axpy(&s, &k, w * dt / 6.0);
            }
            gamma += (a1 + 2.0 * a2 + 2.0 * a3 + a4) * dt / 6.0;
            dgamma += (b1 + 2.0 * b2 + 2.0 * b3 + b4) * dt / 6.0;
        }
        let predicted = law.advance(&c0, &s0, &cmd.tau, h).unwrap();
        let held = CompensationLaw { options: Options { in_step: InStep::Held, ..law.options }, ..law.clone() }.advance(&c0, &s0, &cmd.tau, h).unwrap();
        let (e_pred, e_held) = ((predicted.dgamma[2] - dgamma).abs(), (held.dgamma[2] - dgamma).abs());
        eprintln!("one step: γ̇ error predicted {e_pred:.2e}, held {e_held:.2e} (γ̇ = {dgamma:.4e}, Δγ̇ over the step {:.2e})", dgamma - c0.dgamma[2]);
        assert!((predicted.gamma[2] - gamma).abs() < 1e-13 && e_pred < 1e-11, "{} vs {gamma}, {e_pred}", predicted.gamma[2]);
        assert!(e_held > 100.0 * e_pred);
    }

    #[test]
    fn validation_and_state_roundtrip() {
        let law = CompensationLaw::<3>::thesis();
        assert!(law.validate().is_ok());
        assert_eq!(law.redundancy(), 1);
        assert_eq!(law.flexible_joints(), 1);
        let bad = CompensationLaw { gains: Gains { k_pm: -1.0, ..Gains::THESIS }, ..law.clone() };
        assert!(bad.validate().unwrap_err().contains("K_pm"));
        let mut bad = law.clone();
        bad.model.stiffness[2] = 0.0;
        assert!(bad.validate().unwrap_err().contains("model.joint[3].stiffness"));
        let mut bad = law.clone();
        bad.options.rebase_below = 1.0;
        assert!(bad.validate().unwrap_err().contains("rebase_below"));
        assert!(CompensationLaw::<2>::thesis().validate().unwrap_err().contains("redundancy"));
        let q0 = deg([60.0, -120.0, 60.0]);
        let mut state = law.initial_state(&q0).unwrap();
        let meas = ArmState { q: q0, dq: SVector::zeros(), qm: q0, dqm: SVector::zeros() };
        let xd = s6_path().sample(0.0);
        let cmd = law.command(&state, &meas, &xd).unwrap();
        // At rest on the path with relaxed springs: no torque.
        assert!(cmd.tau.amax() < 1e-12, "τ = {:?}", cmd.tau);
        state = law.advance(&state, &meas, &cmd.tau, 1e-3).unwrap();
        let bytes = postcard::to_allocvec(&state).unwrap();
        let back: CompensationState<3> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back, state);
        let bytes = postcard::to_allocvec(&law).unwrap();
        assert_eq!(postcard::from_bytes::<CompensationLaw<3>>(&bytes).unwrap(), law);
    }
}
