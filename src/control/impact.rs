//! Chapter 4: augmented simplified impedance control of a rigid redundant arm for impact.
//!
//! - Objective (4.6.2), the normalized impulsive force along the surface normal n:
//!   `L(q) = 1 / (nᵀ J D⁻¹ Jᵀ n)` (kg; the arm's effective mass along n at the tip).
//! - Augmentation (4.4.1): `z = N_e ∂L/∂q`, N_e (r×N, r = N − M) orthonormal rows spanning the
//!   null space of J; `y = [x; z]`, `J_a = [J; ∂z/∂q]` (N×N), `z_d = 0`: the self-motion is
//!   steered to the stationary points of L along the self-motion manifold.
//! - Inertia: `W = J_a D⁻¹ J_aᵀ`, `M = ρ W⁻¹` (ρ = 1: the arm's own inertia, 4.3.7).
//! - Law, one formula for both cases (4.3.6 with M = ρ W⁻¹, the printed J q̈ read as J̇_a q̇):
//!   `τ = (1/ρ) J_aᵀ(B ė + K e) + C + G + F_f + D J_a⁻¹(ÿ_d − J̇_a q̇) + (1/ρ − 1) Jᵀ F_ext`,
//!   `e = y_d − y`, `ė = ẏ_d − J_a q̇`. With ρ = 1 the contact-force term vanishes and this is the
//!   simplified law (4.6.3); with ρ ≠ 1 it is the conventional impedance baseline, which needs the
//!   measured contact force F_ext (the force of the workpiece on the tip). On the model the
//!   closed loop is `M (ÿ − ÿ_d) + B (ẏ − ẏ_d) + K (y − y_d) = [F_ext; 0]`.
//! - Damping: `B = 2 M^½ (M^-½ K M^-½)^½ M^½`, every mode critically damped ((M⁻¹B)² = 4 M⁻¹K),
//!   recomputed at each call. It is the matrix geometric mean `2 (M # K)`, symmetric in M and K,
//!   and is evaluated as `2 K^½ (K^-½ M K^-½)^½ K^½`: K is a fixed positive diagonal, so this stays
//!   finite where M degenerates at a singularity. `scale_with_rho`: K and B both scaled by ρ
//!   (B ∝ ρ); otherwise K fixed (B ∝ √ρ).
//!
//! One law, any arm: [`ImpactLaw`] is generic over its model `A: TaskArm<N, M>` and the task
//! dimension M (the planar arm's tip, M = 2, by default; a spatial arm's tip position, M = 3);
//! the surface normal, the contact force and the reference are M-vectors.
//!
//! Derivatives, exact and from the one generic model ([`TaskArm`]): z is the s-derivative of
//! `H(q, s) = L(q + s N_e(q)ᵀ)` at s = 0, so one evaluation of H on num-dual's `HyperHyperDual64`
//! with `q = q₀ + e_i ε₁ + q̇ ε₂`, `s = ε₃` yields L, ∂L/∂q_i, z (ε₃), the entry `∂z/∂q_i` of J_a
//! (ε₁ε₃) and its time derivative, the entry of J̇_a (ε₁ε₂ε₃): third derivatives of the kinematics
//! and of D⁻¹ (through its Cholesky factor) without a derivative formula written by hand. In
//! num-dual 0.15 only the single-level types over f64 implement nalgebra's `RealField` (and so
//! [`crate::math::Scalar`]): `Dual`, `Dual2`, `Dual3`, `HyperDual`, `HyperHyperDual` and their
//! vector forms; nested `Dual<Dual<f64>>` do not (the impl requires the inner type to be a float).
//! The trick above needs no nesting. ∂L/∂q and ∂²L/∂q² themselves come from `HyperDual64`.
//!
//! The null rows: for N = 3 in the plane (r = 1), N_e is the unit null vector of J
//! (`null_vector_2x3`), its sign taken from the previous call ([`ImpactState`]) so that z and
//! J_a stay continuous. For any r ≥ 1 it is [`null_space_rows`]: the previous rows projected onto
//! the new null space and orthonormalised (equal to the above for r = 1); for r > 1 the basis is
//! not unique, and this choice rotates it as little as possible from call to call; the set z = 0
//! is the same for every basis. N = M has no redundancy: y = x and J_a = J (plain simplified
//! impedance control).
//!
//! Singularities: where J_a is (near) singular (on the thesis circle near (1, 0)) the law uses
//! the damped inverse `J_aᵀ(J_a J_aᵀ + αI)⁻¹` (2.3.11) in place of J_a⁻¹, also inside M, with α
//! fixed or automatic (2.3.14) `α = α₀(1 − σ_min/σ₀)` for σ_min(J_a) < σ₀, and reports it
//! ([`ImpactCommand::damped`]). α and σ₀ are given relative to the arm's reach R
//! ([`TaskArm::reach`]): α in R² (it is added to J_a J_aᵀ, whose task block is in m²), σ₀ in R (a
//! singular value of the task rows is a length), so that one default serves a 1 m arm and the
//! 3 m thesis arm. A rank-deficient J (the arm stretched) has no null space: error.
//!
//! The controller model must be rigid (the chapter's assumption); its rotor inertias add to D.
//!
//! On the thesis' floor (n = (0, 1)) z = 0 holds link 3 parallel to the floor, the minimum of L
//! over the self-motion (L = 10 kg, the tip mass, on the rigid thesis arm); the start pose
//! [90, −90, 0]° already satisfies it, and the S4 circle reaches (2, 0) with α ≈ 0, not at the
//! thesis' 10°–15°, which is near the minimum (L(15°) ≈ 10.35–10.44 kg); see examples/s4_alpha.py.
use crate::math::portable;
use crate::arm::task::TaskArm;
use crate::arm::ArmParams;
use crate::math::linalg::{automatic_damping, cholesky_solve, damped_least_squares, initial_null_space_rows, null_space_rows, singular_value_range, symmetric_sqrt};
use crate::math::{Scalar, c};
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual64, HyperDual64, HyperHyperDual64};
use serde::{Deserialize, Serialize};

/// How J_a⁻¹ is replaced by the damped inverse `J_aᵀ(J_a J_aᵀ + αI)⁻¹`; α and σ₀ relative to
/// the reach R of the law's model (α = value·R², σ₀ = value·R).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Damping {
    /// A constant α ≥ 0 (relative, times R²); α = 0 is the exact inverse (an error where J_a is
    /// singular).
    Fixed(f64),
    /// 2.3.14 with the smallest singular value h = σ_min(J_a): `α = α₀(1 − h/σ₀)` for h < σ₀,
    /// else 0 (the exact inverse); `alpha0` relative (times R²), `sigma0` relative (times R).
    Automatic { alpha0: f64, sigma0: f64 },
}

impl Damping {
    /// α₀ = 1e-3 m², σ₀ = 0.05 m on the 3 m thesis arm: on the thesis circle σ_min(J_a) stays
    /// above 0.06 except near (1, 0).
    pub const THESIS: Damping = Damping::Automatic { alpha0: 1e-3 / 9.0, sigma0: 0.05 / 3.0 };
}

/// Impedance gains: the diagonal stiffness K of y = [x; z] and the mass ratio ρ of M = ρ W⁻¹.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactGains<const N: usize> {
    /// `K = diag(stiffness)`: N/m for the M tip rows; for each z row (z in kg/rad) the unit
    /// that makes `J_aᵀ K e` a torque, N·m·rad³/kg².
    pub stiffness: SVector<f64, N>,
    /// ρ = 1: the simplified law; ρ ≠ 1: the conventional impedance baseline.
    pub rho: f64,
    /// Scale K (and so B) by ρ; otherwise K stays fixed.
    pub scale_with_rho: bool,
}

impl<const N: usize> ImpactGains<N> {
    /// Thesis §4.7: K = diag(1000, 1000, 28.1) (28.1 for every z row when N > 3), ρ = 1.
    pub fn thesis() -> Self {
        Self::thesis_for_task(2)
    }

    /// The thesis' gains for a task of `task_dimension` rows: 1000 N/m on each, 28.1 on each z row.
    pub fn thesis_for_task(task_dimension: usize) -> Self {
        Self { stiffness: SVector::from_fn(|i, _| if i < task_dimension { 1000.0 } else { 28.1 }), rho: 1.0, scale_with_rho: false }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactOptions<const M: usize = 2> {
    /// Normal of the expected contact surface (any length ≠ 0; used normalised), pointing out
    /// of the workpiece: (0, 1) for the floor y ≤ 0.
    pub normal: SVector<f64, M>,
    pub damping: Damping,
}

/// The law with its own copy of the arm model: planar (`A = ArmParams<N>`, a task of M = 2) or
/// spatial (`SpatialArm<N>`, the tip position, M = 3); the formulas are the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactLaw<const N: usize, const M: usize = 2, A = ArmParams<N>> {
    pub model: A,
    pub gains: ImpactGains<N>,
    pub options: ImpactOptions<M>,
}

/// What the law carries from call to call: the null rows N_e of the previous call, which fix
/// the sign (r = 1) or orientation of the next ones. Rows M+1…N (1-based) of the matrix hold
/// N_e; rows 1–M are zero. `None` before the first call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImpactState<const N: usize, const M: usize = 2> {
    pub null_rows: Option<SMatrix<f64, N, N>>,
}

/// The augmented kinematics at one configuration and rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Augmented<const N: usize, const M: usize = 2> {
    /// `y = [x; z]`.
    pub y: SVector<f64, N>,
    pub jac: SMatrix<f64, N, N>,
    pub jac_rate: SMatrix<f64, N, N>,
    /// L(q) (kg) and ∂L/∂q.
    pub impulse_mass: f64,
    pub impulse_mass_gradient: SVector<f64, N>,
    /// N_e in rows M+1…N, as in [`ImpactState`].
    pub null_rows: SMatrix<f64, N, N>,
}

/// What the law produces at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactCommand<const N: usize, const M: usize = 2> {
    pub tau: SVector<f64, N>,
    /// `y = [x; z]` and `ẏ = J_a q̇`; z is `y[M..]` (one entry for the planar N = 3).
    pub y: SVector<f64, N>,
    pub dy: SVector<f64, N>,
    /// `e = y_d − y` with `z_d = 0`.
    pub error: SVector<f64, N>,
    /// L(q) = 1/(nᵀ J D⁻¹ Jᵀ n) (kg) and ∂L/∂q.
    pub impulse_mass: f64,
    pub impulse_mass_gradient: SVector<f64, N>,
    /// Angle between the last link (towards the tip) and the surface, deg: `asin(−u·n)`, > 0 when
    /// the link points into the surface (its joint on the free side), 0 when parallel.
    pub contact_angle: f64,
    /// σ_max/σ_min of J_a (finite: σ_min is floored at the smallest positive f64) and σ_min.
    pub condition: f64,
    pub sigma_min: f64,
    /// The α of the damped inverse (absolute; 0: exact) and whether it was used (the unit warns then).
    pub damping_factor: f64,
    pub damped: bool,
    pub jac_aug: SMatrix<f64, N, N>,
    pub jac_aug_rate: SMatrix<f64, N, N>,
    /// Desired inertia M = ρ W⁻¹ (damped where flagged) and the critical damping B.
    pub inertia: SMatrix<f64, N, N>,
    pub damping_matrix: SMatrix<f64, N, N>,
    /// The accelerations this τ gives on the law's own model with the measured F_ext:
    /// q̈ = D⁻¹(τ − C − G − F_f + Jᵀ F_ext) and ÿ = J_a q̈ + J̇_a q̇.
    pub ddq: SVector<f64, N>,
    pub ddy: SVector<f64, N>,
    /// The state for the next call ([`ImpactLaw::command`] is pure: keep it once the instant is
    /// accepted, e.g. at the end of a communication step).
    pub state: ImpactState<N, M>,
}

impl<const N: usize, const M: usize> ImpactCommand<N, M> {
    /// The augmentation z = N_e ∂L/∂q (empty for N = M).
    pub fn z(&self) -> &[f64] {
        &self.y.as_slice()[M..]
    }
}

/// Number of augmentation rows r = N − M.
const fn redundancy(n: usize, m: usize) -> usize {
    n.saturating_sub(m)
}

/// N_e from rows 0..r (as [`null_space_rows`] has them) to rows M..N (as the state and
/// J_a have them).
fn embed<const N: usize, const M: usize>(rows: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    SMatrix::from_fn(|i, k| if i >= M { rows[(i - M, k)] } else { 0.0 })
}

/// The inverse of [`embed`].
fn extract<const N: usize, const M: usize>(embedded: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    SMatrix::from_fn(|i, k| if i < redundancy(N, M) { embedded[(i + M, k)] } else { 0.0 })
}

/// "(x, y, …)" of a vector, for error messages.
fn components<const M: usize>(v: &SVector<f64, M>) -> String {
    let parts: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("({})", parts.join(", "))
}

impl<const N: usize> ImpactLaw<N> {
    /// The thesis' chapter-4 setting: rigid thesis arm, K = diag(1000, 1000, 28.1), ρ = 1,
    /// the floor's normal (0, 1), automatic damping.
    pub fn thesis() -> Self {
        Self::with_model(ArmParams::thesis_rigid(), SVector::<f64, 2>::new(0.0, 1.0))
    }
}

impl<const N: usize, const M: usize, A: TaskArm<N, M>> ImpactLaw<N, M, A> {
    /// The thesis' gains (1000 N/m on the task rows, 28.1 on each z row, ρ = 1) and damping on
    /// `model`, for a surface of normal `normal`.
    pub fn with_model(model: A, normal: SVector<f64, M>) -> Self {
        Self { model, gains: ImpactGains::thesis_for_task(M), options: ImpactOptions { normal, damping: Damping::THESIS } }
    }

    /// Checks the law's parameters; errors name them (model ones after `model.`).
    pub fn validate(&self) -> Result<(), String> {
        if N < M {
            return Err(format!("the arm needs at least {M} joints (has {N})"));
        }
        if let Some(k) = (0..N).find(|&i| self.model.drive(i).elastic) {
            return Err(format!("model.joint[{}].elastic must be false: the chapter-4 law models a rigid arm", k + 1));
        }
        self.model.validate("model.")?;
        for (i, &k) in self.gains.stiffness.iter().enumerate() {
            if !(k > 0.0 && k.is_finite()) {
                return Err(format!("K[{}] = {k} is invalid: it must be finite and > 0", i + 1));
            }
        }
        let rho = self.gains.rho;
        if !(rho > 0.0 && rho.is_finite()) {
            return Err(format!("rho = {rho} is invalid: it must be finite and > 0"));
        }
        let n = self.options.normal;
        if !(n.iter().all(|x| x.is_finite()) && n.norm() > 0.0) {
            return Err(format!("normal = {} is invalid: it must be finite and not zero", components(&n)));
        }
        match self.options.damping {
            Damping::Fixed(alpha) if !(alpha >= 0.0 && alpha.is_finite()) => {
                Err(format!("damping = {alpha} is invalid: it must be finite and >= 0"))
            }
            Damping::Automatic { alpha0, sigma0 } if !(alpha0 >= 0.0 && alpha0.is_finite() && sigma0 > 0.0 && sigma0.is_finite()) => {
                Err(format!("automatic damping alpha0 = {alpha0}, sigma0 = {sigma0} is invalid: alpha0 must be finite and >= 0, sigma0 finite and > 0"))
            }
            _ => Ok(()),
        }
    }

    fn unit_normal<T: Scalar>(&self) -> SVector<T, M> {
        let n = self.options.normal / self.options.normal.norm();
        n.map(c::<T>)
    }

    /// L(q) = 1/(nᵀ J D⁻¹ Jᵀ n) (4.6.2). `None` if D is not positive definite or the tip cannot
    /// move along n (L infinite).
    pub fn impulse_mass<T: Scalar>(&self, q: &SVector<T, N>) -> Option<T> {
        let pose = self.model.pose(q);
        let v = self.model.jacobian(&pose).transpose() * self.unit_normal::<T>();
        let mobility = v.dot(&cholesky_solve(&self.model.mass_matrix(&pose), &v)?);
        (mobility.re() > 0.0).then(|| T::one() / mobility)
    }

    /// L, ∂L/∂q and ∂²L/∂q² on hyper-dual numbers (N(N+1)/2 evaluations of L).
    pub fn impulse_mass_derivatives(&self, q: &SVector<f64, N>) -> Result<(f64, SVector<f64, N>, SMatrix<f64, N, N>), String> {
        let mut value = 0.0;
        let mut gradient = SVector::zeros();
        let mut hessian = SMatrix::zeros();
        for i in 0..N {
            for j in i..N {
                let point = SVector::<HyperDual64, N>::from_fn(|k, _| {
                    HyperDual64::new(q[k], if k == i { 1.0 } else { 0.0 }, if k == j { 1.0 } else { 0.0 }, 0.0)
                });
                let l = self.impulse_mass(&point).ok_or_else(|| self.singular_objective(q))?;
                value = l.re;
                gradient[i] = l.eps1;
                hessian[(i, j)] = l.eps1eps2;
                hessian[(j, i)] = l.eps1eps2;
            }
        }
        Ok((value, gradient, hessian))
    }

    fn singular_objective(&self, q: &SVector<f64, N>) -> String {
        format!("L = 1/(nᵀ J D⁻¹ Jᵀ n) is undefined at q = {:?}: the tip cannot move along the normal, or D is singular", q.as_slice())
    }

    fn not_finite(&self, what: &str, q: &SVector<f64, N>) -> String {
        format!("{what} is not finite at q = {:?}: the controller's model (model.*) overflows there", q.as_slice())
    }

    fn kinematic_singularity(&self, q: &SVector<f64, N>) -> String {
        format!(
            "kinematic singularity at q = {:?}: J has lost rank, its null space (the self-motion) is undefined \
             (or q moved too far since the previous call for the null rows to be continued)",
            q.as_slice()
        )
    }

    fn jacobian<T: Scalar>(&self, q: &SVector<T, N>) -> SMatrix<T, M, N> {
        self.model.jacobian(&self.model.pose(q))
    }

    /// N_e(q) continued from `reference` (rows 0..r).
    fn null_rows<T: Scalar>(&self, q: &SVector<T, N>, reference: &SMatrix<f64, N, N>) -> Result<SMatrix<T, N, N>, String> {
        null_space_rows(&self.jacobian(q), reference, redundancy(N, M)).ok_or_else(|| self.kinematic_singularity(&q.map(|x| x.re())))
    }

    /// `L(q + s v)`; with v = N_e,row(q)ᵀ this is `H(q, s)`, whose s-derivative at s = 0 is z_row
    /// (see the module doc).
    fn impulse_mass_along<T: Scalar>(&self, q: &SVector<T, N>, v: &SVector<T, N>, s: T) -> Result<T, String> {
        self.impulse_mass(&(q + v * s)).ok_or_else(|| self.singular_objective(&q.map(|x| x.re())))
    }

    /// The null rows to continue from (rows 0..r): the state's, or a deterministic start.
    fn reference(&self, state: &ImpactState<N, M>, q: &SVector<f64, N>) -> Result<SMatrix<f64, N, N>, String> {
        match &state.null_rows {
            Some(rows) => Ok(extract::<N, M>(rows)),
            None => initial_null_space_rows(&self.jacobian(q)).ok_or_else(|| self.kinematic_singularity(q)),
        }
    }

    /// y, J_a and J̇_a at (q, q̇), with N_e continued from `state`.
    pub fn augmented(&self, state: &ImpactState<N, M>, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> Result<Augmented<N, M>, String> {
        let reference = self.reference(state, q)?;
        let pose = self.model.pose(q);
        let jac = self.model.jacobian(&pose);
        let rows = null_space_rows(&jac, &reference, redundancy(N, M)).ok_or_else(|| self.kinematic_singularity(q))?;
        let tip = self.model.tip(&pose);
        let jac_rate = self.model.jacobian_rate(&pose, dq);

        let mut y = SVector::<f64, N>::zeros();
        let mut jac_aug = SMatrix::<f64, N, N>::zeros();
        let mut jac_aug_rate = SMatrix::<f64, N, N>::zeros();
        for k in 0..M {
            y[k] = tip[k];
            jac_aug.set_row(k, &jac.row(k));
            jac_aug_rate.set_row(k, &jac_rate.row(k));
        }
        let s = HyperHyperDual64::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..N {
            // N_e(q) does not depend on s: its derivatives along e_i (ε₁) and q̇ (ε₂) on
            // hyper-dual numbers, a third of the work of the same on hyper-hyper-duals, then
            // lifted with zero ε₃ parts; once for all rows.
            let unit = |k: usize| if k == i { 1.0 } else { 0.0 };
            let point = SVector::<HyperDual64, N>::from_fn(|k, _| HyperDual64::new(q[k], unit(k), dq[k], 0.0));
            let rows = self.null_rows(&point, &reference)?;
            let lifted = rows.map(|x| HyperHyperDual64::new(x.re, x.eps1, x.eps2, 0.0, x.eps1eps2, 0.0, 0.0, 0.0));
            let point = SVector::<HyperHyperDual64, N>::from_fn(|k, _| HyperHyperDual64::new(q[k], unit(k), dq[k], 0.0, 0.0, 0.0, 0.0, 0.0));
            for row in 0..redundancy(N, M) {
                let h = self.impulse_mass_along(&point, &lifted.row(row).transpose(), s)?;
                y[M + row] = h.eps3;
                jac_aug[(M + row, i)] = h.eps1eps3;
                jac_aug_rate[(M + row, i)] = h.eps1eps2eps3;
            }
        }

        let mut impulse_mass = 0.0;
        let mut gradient = SVector::zeros();
        for i in 0..N {
            let point = SVector::<Dual64, N>::from_fn(|k, _| Dual64::new(q[k], if k == i { 1.0 } else { 0.0 }));
            let l = self.impulse_mass(&point).ok_or_else(|| self.singular_objective(q))?;
            impulse_mass = l.re;
            gradient[i] = l.eps;
        }
        Ok(Augmented { y, jac: jac_aug, jac_rate: jac_aug_rate, impulse_mass, impulse_mass_gradient: gradient, null_rows: embed::<N, M>(&rows) })
    }

    /// `B = 2 K^½ (K^-½ M K^-½)^½ K^½` for the diagonal K: every mode of
    /// `M ë + B ė + K e = 0` critically damped; `None` if M is not finite.
    pub fn critical_damping(inertia: &SMatrix<f64, N, N>, stiffness: &SVector<f64, N>) -> Option<SMatrix<f64, N, N>> {
        let root = stiffness.map(f64::sqrt);
        let scaled = SMatrix::<f64, N, N>::from_fn(|i, k| inertia[(i, k)] / (root[i] * root[k]));
        let middle = symmetric_sqrt(&scaled)?;
        Some(SMatrix::from_fn(|i, k| 2.0 * root[i] * middle[(i, k)] * root[k]))
    }

    /// The stiffness in use: K, or ρK with `scale_with_rho`.
    pub fn effective_stiffness(&self) -> SVector<f64, N> {
        if self.gains.scale_with_rho { self.gains.stiffness * self.gains.rho } else { self.gains.stiffness }
    }

    /// The absolute α of the damped inverse at the smallest singular value `sigma_min` of J_a:
    /// the relative settings times R² (α) and R (σ₀), R the model's reach.
    pub fn damping_factor(&self, sigma_min: f64) -> f64 {
        let reach = self.model.reach();
        match self.options.damping {
            Damping::Fixed(alpha) => alpha * (reach * reach),
            Damping::Automatic { alpha0, sigma0 } => automatic_damping(sigma_min, alpha0 * (reach * reach), sigma0 * reach),
        }
    }

    /// The law at one instant: measured (q, q̇), measured contact force F_ext (on the tip, from
    /// the workpiece; it enters only for ρ ≠ 1) and the tip reference `xd = [x_d, ẋ_d, ẍ_d]`.
    pub fn command(
        &self,
        state: &ImpactState<N, M>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        contact_force: &SVector<f64, M>,
        xd: &[SVector<f64, M>; 3],
    ) -> Result<ImpactCommand<N, M>, String> {
        let inputs = q.iter().chain(dq.iter()).chain(contact_force.iter()).chain(xd.iter().flat_map(|v| v.iter()));
        if !inputs.into_iter().all(|x| x.is_finite()) {
            return Err("an input of the impact law (q, dq, contact force or reference) is not finite".into());
        }
        let aug = self.augmented(state, q, dq)?;
        let (jac_a, jac_a_rate) = (aug.jac, aug.jac_rate);

        let (sigma_min, sigma_max) = singular_value_range(&jac_a).ok_or_else(|| self.not_finite("the augmented Jacobian J_a", q))?;
        let condition = sigma_max / sigma_min.max(f64::MIN_POSITIVE);
        let alpha = self.damping_factor(sigma_min);
        let inverse = if alpha > 0.0 { damped_least_squares(&jac_a, alpha) } else { jac_a.try_inverse() }.ok_or_else(|| {
            format!("the augmented Jacobian J_a is singular at q = {:?} and the damping is 0", q.as_slice())
        })?;

        let model = &self.model;
        let pose = model.pose(q);
        let terms = model.terms(&pose, dq);
        let d = terms.mass;
        let friction = SVector::<f64, N>::from_fn(|i, _| model.drive(i).smooth_friction_of(dq[i], model.coulomb_velocity()));
        let nonlinear = terms.bias + terms.gravity + friction;
        let rho = self.gains.rho;
        let inertia = inverse.transpose() * d * inverse * rho;
        let stiffness = self.effective_stiffness();
        let damping_matrix = Self::critical_damping(&inertia, &stiffness).ok_or_else(|| self.not_finite("the task-space inertia", q))?;

        let lift = |v: &SVector<f64, M>| SVector::<f64, N>::from_fn(|i, _| if i < M { v[i] } else { 0.0 });
        let dy = jac_a * dq;
        let error = lift(&xd[0]) - aug.y;
        let rate_error = lift(&xd[1]) - dy;
        let feedforward = lift(&xd[2]) - jac_a_rate * dq;
        // J: the first M rows of J_a.
        let jac = SMatrix::<f64, M, N>::from_fn(|i, k| jac_a[(i, k)]);
        let tau = jac_a.transpose() * (damping_matrix * rate_error + SMatrix::from_diagonal(&stiffness) * error) / rho
            + nonlinear
            + d * inverse * feedforward
            + jac.transpose() * contact_force * (1.0 / rho - 1.0);
        if !tau.iter().all(|x| x.is_finite()) {
            return Err(format!("the torque is not finite at q = {:?}, dq = {:?}", q.as_slice(), dq.as_slice()));
        }

        let ddq = cholesky_solve(&d, &(tau - nonlinear + jac.transpose() * contact_force))
            .ok_or_else(|| format!("the model's inertia matrix is not positive definite at q = {:?}", q.as_slice()))?;
        let ddy = jac_a * ddq + jac_a_rate * dq;

        let link = model.tip_link_direction(&pose);
        let normal = self.unit_normal::<f64>();
        // u·n summed from the first term, as the planar cos·n_x + sin·n_y.
        let mut dot = link[0] * normal[0];
        for k in 1..M {
            dot += link[k] * normal[k];
        }
        let contact_angle = portable::asin((-dot).clamp(-1.0, 1.0)).to_degrees();

        Ok(ImpactCommand {
            tau,
            y: aug.y,
            dy,
            error,
            impulse_mass: aug.impulse_mass,
            impulse_mass_gradient: aug.impulse_mass_gradient,
            contact_angle,
            condition,
            sigma_min,
            damping_factor: alpha,
            damped: alpha > 0.0,
            jac_aug: jac_a,
            jac_aug_rate: jac_a_rate,
            inertia,
            damping_matrix,
            ddq,
            ddy,
            state: ImpactState { null_rows: Some(aug.null_rows) },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{self, ArmState};
    use crate::control::trajectory::Path;
    use crate::math::linalg::null_vector_2x3;
    use nalgebra::{Vector2, Vector3, Vector4};
    use std::f64::consts::PI;

    fn deg(v: [f64; 3]) -> Vector3<f64> {
        Vector3::from_fn(|i, _| v[i].to_radians())
    }

    /// The thesis arm with the tip at (2, 0) and link 3 at `alpha` (deg) to the floor, joint 3
    /// above it, elbow up (q₂ < 0) or down: plane geometry, independent of the arm module.
    fn floor_contact(alpha: f64, elbow_up: bool) -> Vector3<f64> {
        let theta3 = -alpha.to_radians();
        let wrist = Vector2::new(2.0 - theta3.cos(), -theta3.sin());
        let q2 = ((wrist.norm_squared() - 2.0) / 2.0).acos() * if elbow_up { -1.0 } else { 1.0 };
        let q1 = wrist.y.atan2(wrist.x) - q2.sin().atan2(1.0 + q2.cos());
        Vector3::new(q1, q2, theta3 - q1 - q2)
    }

    /// An ordinary configuration and rate, away from every singularity.
    fn sample() -> (Vector3<f64>, Vector3<f64>) {
        (deg([70.0, -80.0, -25.0]), Vector3::new(0.4, -0.7, 0.3))
    }

    /// Relative max-norm error of `a` against `b`.
    fn rel<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
        (a - b).amax() / b.amax().max(1e-300)
    }

    /// Checks that an error measured at δ and δ/2 is small and falls as δ².
    fn assert_second_order(name: &str, errors: [f64; 2], limit: f64) {
        eprintln!("{name}: relative error {:.2e} at δ, {:.2e} at δ/2", errors[0], errors[1]);
        assert!(errors[1] < limit, "{name}: error {errors:?}");
        let ratio = errors[0] / errors[1];
        assert!(ratio > 3.5 && ratio < 4.5, "{name}: error ratio {ratio} for δ → δ/2, {errors:?}");
    }

    #[test]
    fn impulse_mass_derivatives_match_central_differences() {
        let law = ImpactLaw::<3>::thesis();
        let (q, _) = sample();
        let (value, gradient, hessian) = law.impulse_mass_derivatives(&q).unwrap();
        let l = |q: &Vector3<f64>| law.impulse_mass(q).unwrap();
        assert!((value - l(&q)).abs() < 1e-14 * value);
        let mut errors = [[0.0; 2]; 2];
        for (n, delta) in [2e-3, 1e-3].into_iter().enumerate() {
            let e = |i: usize| Vector3::from_fn(|k, _| if k == i { delta } else { 0.0 });
            let fd_gradient = Vector3::from_fn(|i, _| (l(&(q + e(i))) - l(&(q - e(i)))) / (2.0 * delta));
            let fd_hessian = nalgebra::Matrix3::from_fn(|i, j| {
                (l(&(q + e(i) + e(j))) - l(&(q + e(i) - e(j))) - l(&(q - e(i) + e(j))) + l(&(q - e(i) - e(j)))) / (4.0 * delta * delta)
            });
            errors[0][n] = rel(&fd_gradient, &gradient);
            errors[1][n] = rel(&fd_hessian, &hessian);
        }
        assert_second_order("dL/dq", errors[0], 1e-5);
        assert_second_order("d2L/dq2", errors[1], 1e-5);
        assert!((hessian - hessian.transpose()).amax() < 1e-12 * hessian.amax());
    }

    #[test]
    fn z_is_the_null_row_times_the_gradient() {
        let law = ImpactLaw::<3>::thesis();
        let (q, dq) = sample();
        let state = ImpactState::default();
        let aug = law.augmented(&state, &q, &dq).unwrap();
        // Independent: N_e from the cross product of J's rows, ∂L/∂q by central differences.
        let reference = aug.null_rows.row(2).transpose();
        let n_e = null_vector_2x3(&arm::jacobian(&law.model, &q), Some(&reference)).unwrap();
        assert!((n_e - reference).amax() < 1e-14);
        let h = 1e-5;
        let e = |i: usize| Vector3::from_fn(|k, _| if k == i { h } else { 0.0 });
        let gradient = Vector3::from_fn(|i, _| (law.impulse_mass(&(q + e(i))).unwrap() - law.impulse_mass(&(q - e(i))).unwrap()) / (2.0 * h));
        assert!((aug.y[2] - n_e.dot(&gradient)).abs() < 1e-8 * gradient.norm(), "z = {} vs {}", aug.y[2], n_e.dot(&gradient));
        assert!((aug.impulse_mass_gradient - gradient).amax() < 1e-8 * gradient.amax());
        assert!((aug.y.xy() - arm::tip(&law.model, &q)).amax() == 0.0);
    }

    /// J_a against central differences of y(q), and J̇_a against central differences of J_a
    /// along q̇, both with the null rows continued from the same state.
    fn check_augmented_jacobians<const N: usize>(law: &ImpactLaw<N>, q: &SVector<f64, N>, dq: &SVector<f64, N>) {
        let state = ImpactState { null_rows: Some(law.augmented(&ImpactState::default(), q, dq).unwrap().null_rows) };
        let aug = law.augmented(&state, q, dq).unwrap();
        let at = |q: &SVector<f64, N>| law.augmented(&state, q, dq).unwrap();
        let mut errors = [[0.0; 2]; 2];
        for (n, delta) in [2e-3, 1e-3].into_iter().enumerate() {
            let e = |i: usize| SVector::<f64, N>::from_fn(|k, _| if k == i { delta } else { 0.0 });
            let fd_jac = SMatrix::<f64, N, N>::from_fn(|r, i| (at(&(q + e(i))).y[r] - at(&(q - e(i))).y[r]) / (2.0 * delta));
            let fd_rate = (at(&(q + dq * delta)).jac - at(&(q - dq * delta)).jac) / (2.0 * delta);
            errors[0][n] = rel(&fd_jac, &aug.jac);
            errors[1][n] = rel(&fd_rate, &aug.jac_rate);
        }
        assert_second_order("J_a", errors[0], 1e-5);
        assert_second_order("dJ_a/dt", errors[1], 1e-5);
        // The augmentation rows are what nalgebra-free reasoning says they are: rows of J_a q̇ = ẏ.
        let fd_dy = (at(&(q + dq * 1e-6)).y - at(&(q - dq * 1e-6)).y) / 2e-6;
        assert!((aug.jac * dq - fd_dy).amax() < 1e-7 * fd_dy.amax());
    }

    #[test]
    fn augmented_jacobian_and_rate_match_central_differences() {
        let (q, dq) = sample();
        check_augmented_jacobians(&ImpactLaw::<3>::thesis(), &q, &dq);
        // N = 4 (r = 2): the generic null basis, COM inside the links, rotor inertia, friction-free.
        let mut law = ImpactLaw::<4>::thesis();
        law.model.com = Vector4::new(0.5, 0.6, 0.4, 1.0);
        law.model.inertia = Vector4::new(0.3, 0.2, 0.1, 0.05);
        law.model.motor_inertia = Vector4::new(0.5, 0.4, 0.3, 0.2);
        law.options.normal = Vector2::new(0.3, 1.0);
        check_augmented_jacobians(&law, &Vector4::new(1.1, -0.9, -0.6, -0.4), &Vector4::new(0.4, -0.7, 0.3, 0.5));
    }

    #[test]
    fn null_rows_keep_their_sign_along_a_run() {
        let law = ImpactLaw::<3>::thesis();
        let (q0, dq) = sample();
        let mut state = ImpactState::default();
        let mut previous: Option<Vector3<f64>> = None;
        for k in 0..400 {
            let q = q0 + dq * (k as f64 * 0.01);
            let aug = law.augmented(&state, &q, &dq).unwrap();
            let row = aug.null_rows.row(2).transpose();
            assert!((arm::jacobian(&law.model, &q) * row).amax() < 1e-14);
            if let Some(p) = previous {
                assert!(row.dot(&p) > 0.99, "step {k}: the null row flipped");
            }
            previous = Some(row);
            state.null_rows = Some(aug.null_rows);
        }
        // The law is the same with the other sign (K diagonal, z_d = 0), to rounding: the rows
        // continued from the flipped ones are their negatives to a few ulps.
        let xd = [Vector2::new(1.2, 0.9), Vector2::new(0.1, -0.2), Vector2::new(0.0, 0.3)];
        let a = law.command(&ImpactState::default(), &q0, &dq, &Vector2::zeros(), &xd).unwrap();
        let flipped = ImpactState { null_rows: a.state.null_rows.map(|m| -m) };
        let b = law.command(&flipped, &q0, &dq, &Vector2::zeros(), &xd).unwrap();
        assert!((a.y[2] + b.y[2]).abs() <= 8.0 * f64::EPSILON * a.y[2].abs() && (a.tau - b.tau).amax() < 1e-9 * a.tau.amax());
    }

    #[test]
    fn critical_damping_of_every_mode() {
        let law = ImpactLaw::<3>::thesis();
        let (q, dq) = sample();
        let xd = [Vector2::new(1.2, 0.9), Vector2::zeros(), Vector2::zeros()];
        let cmd = law.command(&ImpactState::default(), &q, &dq, &Vector2::zeros(), &xd).unwrap();
        assert!(!cmd.damped);
        let (m, b, k) = (cmd.inertia, cmd.damping_matrix, SMatrix::from_diagonal(&law.gains.stiffness));
        // M = W⁻¹ = (J_a D⁻¹ J_aᵀ)⁻¹.
        let w = cmd.jac_aug * arm::mass_matrix(&law.model, &q).try_inverse().unwrap() * cmd.jac_aug.transpose();
        assert!(rel(&(w * m), &nalgebra::Matrix3::identity()) < 1e-10);
        // (M⁻¹B)² = 4 M⁻¹K: each eigenmode of M ë + B ė + K e = 0 has a double real root.
        let mb = m.try_inverse().unwrap() * b;
        assert!(rel(&(mb * mb), &(m.try_inverse().unwrap() * k * 4.0)) < 1e-9);
        // The formula as written, 2 M^½ (M^-½ K M^-½)^½ M^½.
        let root = symmetric_sqrt(&m).unwrap();
        let inv_root = root.try_inverse().unwrap();
        let written = root * symmetric_sqrt(&(inv_root * k * inv_root)).unwrap() * root * 2.0;
        assert!(rel(&written, &b) < 1e-9);
        // ρ: K fixed gives B ∝ √ρ; K and B scaled give B ∝ ρ.
        for (scale, power) in [(false, 0.5), (true, 1.0)] {
            let heavy = ImpactLaw { gains: ImpactGains { rho: 4.0, scale_with_rho: scale, ..law.gains }, ..law.clone() };
            let c4 = heavy.command(&ImpactState::default(), &q, &dq, &Vector2::zeros(), &xd).unwrap();
            assert!(rel(&c4.inertia, &(m * 4.0)) < 1e-12);
            assert!(rel(&c4.damping_matrix, &(b * 4f64.powf(power))) < 1e-9);
        }
    }

    /// Continuous closed loop on the law's own model with the contact force applied to the
    /// plant too: q̈ and ÿ that the law reports against central differences of q̇ and ẏ along
    /// the trajectory, and the target impedance M(ÿ − ÿ_d) + B(ẏ − ẏ_d) + K(y − y_d) = [F_ext; 0].
    fn check_closed_loop(law: &ImpactLaw<3>, force: Vector2<f64>) {
        let path = Path::circle(Vector2::new(1.5, 0.5), 0.5 * 2f64.sqrt(), 1.0, -PI / 4.0, 10.0);
        let xd = |t: f64| {
            let s = path.sample(t);
            [s[0], s[1], s[2]]
        };
        let t0 = 0.3;
        let (q0, dq0) = (deg([80.0, -85.0, -10.0]), Vector3::new(0.3, -0.2, 0.4));
        let start = law.command(&ImpactState::default(), &q0, &dq0, &force, &xd(t0)).unwrap().state;
        let command = |t: f64, q: &Vector3<f64>, dq: &Vector3<f64>| law.command(&start, q, dq, &force, &xd(t)).unwrap();
        let rhs = |t: f64, x: &(Vector3<f64>, Vector3<f64>)| {
            let cmd = command(t, &x.0, &x.1);
            let plant = ArmState { q: x.0, dq: x.1, qm: x.0, dqm: x.1 };
            (x.1, arm::accelerations(&law.model, &plant, &cmd.tau, &force).unwrap().0)
        };
        let advance = |dt: f64| {
            let steps = 100;
            let h = dt / steps as f64;
            let mut x = (q0, dq0);
            for i in 0..steps {
                let t = t0 + i as f64 * h;
                let add = |x: &(Vector3<f64>, Vector3<f64>), k: &(Vector3<f64>, Vector3<f64>), s: f64| (x.0 + k.0 * s, x.1 + k.1 * s);
                let k1 = rhs(t, &x);
                let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
                let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
                let k4 = rhs(t + h, &add(&x, &k3, h));
                x = (x.0 + (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (h / 6.0), x.1 + (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (h / 6.0));
            }
            x
        };
        let c0 = command(t0, &q0, &dq0);
        let mut errors = [[0.0; 2]; 2];
        let mut fd_ddy = Vector3::zeros();
        for (n, delta) in [4e-4, 2e-4].into_iter().enumerate() {
            let (plus, minus) = (advance(delta), advance(-delta));
            let (cp, cm) = (command(t0 + delta, &plus.0, &plus.1), command(t0 - delta, &minus.0, &minus.1));
            let fd_ddq = (plus.1 - minus.1) / (2.0 * delta);
            fd_ddy = (cp.dy - cm.dy) / (2.0 * delta);
            errors[0][n] = rel(&fd_ddq, &c0.ddq);
            errors[1][n] = rel(&fd_ddy, &c0.ddy);
        }
        assert_second_order("ddq", errors[0], 1e-5);
        assert_second_order("ddy", errors[1], 1e-5);
        assert!(!c0.damped);
        let lift = |v: Vector2<f64>| Vector3::new(v.x, v.y, 0.0);
        let r = xd(t0);
        let stiffness = SMatrix::from_diagonal(&law.effective_stiffness());
        let residual = c0.inertia * (fd_ddy - lift(r[2])) + c0.damping_matrix * (c0.dy - lift(r[1])) - stiffness * c0.error;
        assert!((residual - lift(force)).amax() < 1e-4 * (c0.inertia * fd_ddy).amax(), "impedance residual {residual:?}");
    }

    #[test]
    fn closed_loop_accelerations_match_central_differences() {
        check_closed_loop(&ImpactLaw::thesis(), Vector2::zeros());
        // ρ = 1 cancels the contact force; the baselines feel it through M = ρ W⁻¹.
        check_closed_loop(&ImpactLaw::thesis(), Vector2::new(-20.0, 150.0));
        for scale_with_rho in [false, true] {
            let mut law = ImpactLaw::thesis();
            law.gains = ImpactGains { rho: 5.0, scale_with_rho, ..law.gains };
            check_closed_loop(&law, Vector2::new(-20.0, 150.0));
        }
    }

    #[test]
    fn impulse_mass_at_the_floor_contact() {
        let law = ImpactLaw::<3>::thesis();
        let xd = [Vector2::new(2.0, 0.0), Vector2::zeros(), Vector2::zeros()];
        for elbow_up in [true, false] {
            let at = |alpha: f64| {
                let q = floor_contact(alpha, elbow_up);
                assert!((arm::tip(&law.model, &q) - xd[0]).amax() < 1e-14);
                law.command(&ImpactState::default(), &q, &Vector3::zeros(), &Vector2::zeros(), &xd).unwrap()
            };
            let flat = at(0.0);
            assert!((flat.impulse_mass - 10.0).abs() < 1e-12, "L(0) = {}", flat.impulse_mass);
            // α = 0 is stationary on the self-motion: z = 0 there.
            assert!(flat.y[2].abs() < 1e-12, "z(0) = {}", flat.y[2]);
            assert!(flat.contact_angle.abs() < 1e-12);
            let (l10, l15) = (at(10.0).impulse_mass, at(15.0).impulse_mass);
            eprintln!("elbow {}: L(0) = {:.6}, L(10°) = {l10:.4}, L(15°) = {l15:.4} kg", if elbow_up { "up" } else { "down" }, flat.impulse_mass);
            assert!((10.1..=10.2).contains(&l10) && (10.3..=10.5).contains(&l15));
            assert!((at(15.0).contact_angle - 15.0).abs() < 1e-9);
            // The minimum over the self-motion (|α| up to the reach limit 75.5°) is at α = 0,
            // and z changes sign there.
            let scan: Vec<(f64, f64)> = (-750..=750).map(|k| k as f64 * 0.1).map(|a| (a, at(a).impulse_mass)).collect();
            let (alpha_min, l_min) = scan.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            assert!(alpha_min == 0.0 && l_min >= 10.0 - 1e-12, "minimum {l_min} at {alpha_min}");
            assert!(at(-1.0).y[2] * at(1.0).y[2] < 0.0);
        }
    }

    /// Rigid plant under a zero-order hold, RK4 with 4 substeps per communication step.
    fn zoh_step(arm: &ArmParams<3>, q: &Vector3<f64>, dq: &Vector3<f64>, tau: &Vector3<f64>, h: f64) -> (Vector3<f64>, Vector3<f64>) {
        let f = |q: &Vector3<f64>, dq: &Vector3<f64>| {
            let s = ArmState { q: *q, dq: *dq, qm: *q, dqm: *dq };
            (*dq, arm::accelerations(arm, &s, tau, &Vector2::zeros()).unwrap().0)
        };
        let (mut q, mut dq) = (*q, *dq);
        let hs = h / 4.0;
        for _ in 0..4 {
            let k1 = f(&q, &dq);
            let k2 = f(&(q + k1.0 * (hs / 2.0)), &(dq + k1.1 * (hs / 2.0)));
            let k3 = f(&(q + k2.0 * (hs / 2.0)), &(dq + k2.1 * (hs / 2.0)));
            let k4 = f(&(q + k3.0 * hs), &(dq + k3.1 * hs));
            q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (hs / 6.0);
            dq += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (hs / 6.0);
        }
        (q, dq)
    }

    /// S4 without the floor: the thesis circle (4.7.2) from q = [90, −90, 0]° at rest (the path
    /// starts at the tip, (2, 1), with ẏ_d = (0.5, −0.5) m/s), ρ = 1, ZOH at h = 1 ms.
    #[test]
    fn s4_circle_in_free_space() {
        let law = ImpactLaw::<3>::thesis();
        let path = Path::circle(Vector2::new(1.5, 0.5), 0.5 * 2f64.sqrt(), 1.0, -PI / 4.0, 10.0);
        let h = 1e-3;
        let (mut q, mut dq) = (deg([90.0, -90.0, 0.0]), Vector3::zeros());
        let mut state = ImpactState::default();
        let (mut max_ex_2s, mut max_z_2s, mut z_2s, mut ex_2s) = (0.0f64, 0.0f64, 0.0, 0.0);
        let (mut max_ex_late, mut max_tau_late, mut min_sigma) = (0.0f64, 0.0f64, f64::INFINITY);
        let (mut contact_angle, mut contact_l) = (f64::NAN, f64::NAN);
        let mut damped_at: Vec<f64> = Vec::new();
        for k in 0..=4000 {
            let t = k as f64 * h;
            let s = path.sample(t);
            let cmd = law.command(&state, &q, &dq, &Vector2::zeros(), &[s[0], s[1], s[2]]).unwrap();
            assert!(cmd.tau.iter().chain(cmd.y.iter()).chain([cmd.condition, cmd.impulse_mass].iter()).all(|x| x.is_finite()), "t = {t}");
            let ex = cmd.error.xy().norm();
            if k <= 2000 {
                max_ex_2s = max_ex_2s.max(ex);
                max_z_2s = max_z_2s.max(cmd.y[2].abs());
                (z_2s, ex_2s) = (cmd.y[2], ex);
            } else {
                max_ex_late = max_ex_late.max(ex);
            }
            if t >= 0.5 {
                max_tau_late = max_tau_late.max(cmd.tau.amax());
            }
            if k == 1571 {
                // t ≈ π/2: the desired tip is at the floor contact (2, 0).
                (contact_angle, contact_l) = (cmd.contact_angle, cmd.impulse_mass);
            }
            min_sigma = min_sigma.min(cmd.sigma_min);
            if cmd.damped {
                damped_at.push(t);
            }
            state = cmd.state;
            (q, dq) = zoh_step(&law.model, &q, &dq, &cmd.tau, h);
        }
        let (first, last) = (damped_at.first().copied().unwrap_or(f64::NAN), damped_at.last().copied().unwrap_or(f64::NAN));
        eprintln!(
            "S4 free space, h = 1 ms: max |e_x| {max_ex_2s:.3e} m over 0–2 s, |e_x(2 s)| {ex_2s:.3e}; max |z| {max_z_2s:.3e}, z(2 s) {z_2s:+.3e}; \
             at t = π/2: α {contact_angle:+.4}°, L {contact_l:.5} kg; 2–4 s: max |e_x| {max_ex_late:.3e}, min σ_min(J_a) {min_sigma:.2e}, \
             damped on [{first:.3}, {last:.3}] s; max |τ| after 0.5 s {max_tau_late:.1} N·m"
        );
        assert!(max_ex_2s < 0.05 && ex_2s < 1e-4, "tracking: max {max_ex_2s}, at 2 s {ex_2s}");
        assert!(z_2s.abs() < 0.01 * max_z_2s, "z: max {max_z_2s}, at 2 s {z_2s}");
        // z = 0 keeps link 3 parallel to the floor: the minimum L = 10 kg at the contact point.
        assert!(contact_angle.abs() < 0.1 && (contact_l - 10.0).abs() < 1e-3, "α {contact_angle}, L {contact_l}");
        // The J_a singularity near (1, 0) (t ≈ π): damped, finite, and tracking recovers.
        assert!(q.iter().chain(dq.iter()).all(|x| x.is_finite()));
        assert!(first > 2.9 && last < 3.4 && min_sigma < 1e-3, "damped on [{first}, {last}], min σ {min_sigma}");
        assert!(max_ex_late < 1e-3 && max_tau_late < 50.0, "after 2 s: max |e_x| {max_ex_late}, max |τ| {max_tau_late}");
    }

    /// Any N: the target impedance holds on the model (from the law's own q̈), with z empty for
    /// N = 2 and five null rows for N = 7.
    fn check_impedance_identity<const N: usize>(q: SVector<f64, N>) {
        let mut law = ImpactLaw::<N>::thesis();
        law.gains.rho = 3.0;
        let dq = SVector::<f64, N>::from_fn(|i, _| 0.2 * (i as f64 + 1.0).sin());
        let force = Vector2::new(5.0, 40.0);
        let xd = [arm::tip(&law.model, &q) + Vector2::new(0.01, -0.02), Vector2::new(0.1, 0.2), Vector2::new(-0.3, 0.1)];
        let cmd = law.command(&ImpactState::default(), &q, &dq, &force, &xd).unwrap();
        assert_eq!(cmd.z().len(), N - 2);
        let lift = |v: Vector2<f64>| SVector::<f64, N>::from_fn(|i, _| if i < 2 { v[i] } else { 0.0 });
        let residual = cmd.inertia * (cmd.ddy - lift(xd[2])) + cmd.damping_matrix * (cmd.dy - lift(xd[1])) - SMatrix::from_diagonal(&law.gains.stiffness) * cmd.error;
        assert!(!cmd.damped && (residual - lift(force)).amax() < 1e-8 * cmd.tau.amax().max(1.0), "N = {N}: residual {residual:?}");
    }

    #[test]
    fn target_impedance_for_other_arm_sizes() {
        check_impedance_identity(nalgebra::Vector2::new(0.6, 1.2));
        check_impedance_identity(Vector4::new(1.1, -0.9, -0.6, -0.4));
        check_impedance_identity(SVector::<f64, 7>::from_fn(|i, _| [0.9, -0.5, -0.4, 0.3, -0.6, 0.5, -0.3][i]));
    }

    #[test]
    fn validation_names_the_parameter() {
        let mut law = ImpactLaw::<3>::thesis();
        assert!(law.validate().is_ok());
        law.model.elastic[1] = true;
        assert!(law.validate().unwrap_err().contains("model.joint[2].elastic"));
        let mut law = ImpactLaw::<3>::thesis();
        law.gains.rho = 0.0;
        assert!(law.validate().unwrap_err().contains("rho"));
        let mut law = ImpactLaw::<3>::thesis();
        law.options.normal = Vector2::zeros();
        assert!(law.validate().unwrap_err().contains("normal"));
        let mut law = ImpactLaw::<3>::thesis();
        law.gains.stiffness[2] = -1.0;
        assert!(law.validate().unwrap_err().contains("K[3]"));
        let mut law = ImpactLaw::<3>::thesis();
        law.options.damping = Damping::Automatic { alpha0: 1e-3, sigma0: 0.0 };
        assert!(law.validate().unwrap_err().contains("sigma0"));
        // Stretched arm: no null space, a clear error rather than NaN.
        let err = ImpactLaw::<3>::thesis()
            .command(&ImpactState::default(), &Vector3::zeros(), &Vector3::zeros(), &Vector2::zeros(), &[Vector2::new(3.0, 0.0), Vector2::zeros(), Vector2::zeros()])
            .unwrap_err();
        assert!(err.contains("singularity"), "{err}");
        let err = ImpactLaw::<3>::thesis()
            .command(&ImpactState::default(), &deg([90.0, -90.0, 0.0]), &Vector3::new(0.0, f64::NAN, 0.0), &Vector2::zeros(), &[Vector2::new(2.0, 1.0), Vector2::zeros(), Vector2::zeros()])
            .unwrap_err();
        assert!(err.contains("not finite"), "{err}");
    }
}
