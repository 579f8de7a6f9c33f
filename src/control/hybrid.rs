//! Chapter 5: hybrid Cartesian–joint control of a redundant arm whose joints are all elastic.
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
//! ξ: minimum joint acceleration (ξ = 0) or the joint-range criterion (5.8.1)
//! `ξ = −λ ∇(½ Σ q_i²) = −λ q`, at q_ld in the generator and at the measured q_l in q_md.
//!
//! The controller model ignores spring damping and friction (the thesis' model has neither):
//! with a spring damper, q_l⁽³⁾ would need q̈_m, which depends on τ itself.
use crate::arm::{self, ArmParams, ArmState};
use crate::math::linalg::{null_space_projector, pseudo_inverse};
use crate::math::{Scalar, c};
use nalgebra::{SVector, Vector2};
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

/// The law with its own copy of the arm model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HybridLaw<const N: usize> {
    pub model: ArmParams<N>,
    pub gains: Gains,
    pub criterion: Criterion,
    pub mode: Mode,
}

/// What the law produces at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command<const N: usize> {
    pub tau: SVector<f64, N>,
    pub e_x: Vector2<f64>,
    pub q_md: SVector<f64, N>,
    pub dq_md: SVector<f64, N>,
    pub d2q_md: SVector<f64, N>,
    /// Generator output q̈_ld at the current controller state.
    pub ddq_ld: SVector<f64, N>,
    /// Model link acceleration (5.7.4) and its rate (5.7.5) at the measured state.
    pub ddq_l: SVector<f64, N>,
    pub d3q_l: SVector<f64, N>,
}

impl<const N: usize> HybridLaw<N> {
    pub fn thesis() -> Self {
        Self { model: ArmParams::thesis(), gains: Gains::THESIS, criterion: Criterion::MinimumAcceleration, mode: Mode::Hybrid }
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
    pub fn resolved_acceleration<T: Scalar>(&self, q: &SVector<T, N>, dq: &SVector<T, N>, xd: &[Vector2<T>; 3]) -> Option<SVector<T, N>> {
        let jac = arm::jacobian(&self.model, q);
        let pinv = pseudo_inverse(&jac)?;
        let e = xd[0] - arm::tip(&self.model, q);
        let de = xd[1] - jac * dq;
        let task = xd[2] + de * c::<T>(self.gains.beta_v) + e * c::<T>(self.gains.beta_p) - arm::tip_bias_acceleration(&self.model, q, dq);
        Some(pinv * task + null_space_projector(&jac, &pinv) * self.xi(q))
    }

    /// Generator (5.5.4): q̈_ld.
    pub fn generator<T: Scalar>(&self, q_ld: &SVector<T, N>, dq_ld: &SVector<T, N>, xd: &[Vector2<T>; 3]) -> Option<SVector<T, N>> {
        self.resolved_acceleration(q_ld, dq_ld, xd)
    }

    /// Link level (5.5.5) / naive (5.5.2): q_md.
    pub fn desired_motor<T: Scalar>(
        &self,
        q: &SVector<T, N>,
        dq: &SVector<T, N>,
        q_ld: &SVector<T, N>,
        dq_ld: &SVector<T, N>,
        xd: &[Vector2<T>; 3],
    ) -> Option<SVector<T, N>> {
        let mut accel = self.resolved_acceleration(q, dq, xd)?;
        if self.mode == Mode::Hybrid {
            accel += (dq_ld - dq) * c::<T>(self.gains.kappa_v) + (q_ld - q) * c::<T>(self.gains.kappa_p);
        }
        let d = arm::mass_matrix(&self.model, q);
        let rhs = d * accel + arm::bias_forces(&self.model, q, dq) + arm::gravity_forces(&self.model, q);
        Some(SVector::from_fn(|i, _| rhs[i] / c::<T>(self.model.stiffness[i]) + q[i]))
    }

    /// Model link acceleration (5.7.4) `q̈_l = D⁻¹(K(q_m − q_l) − C − G)` through the arm's
    /// forward dynamics (motor torques and tip force zero: they do not enter the link side).
    pub fn link_acceleration<T: Scalar>(&self, q: &SVector<T, N>, dq: &SVector<T, N>, qm: &SVector<T, N>, dqm: &SVector<T, N>) -> Option<SVector<T, N>> {
        let state = ArmState { q: *q, dq: *dq, qm: *qm, dqm: *dqm };
        arm::accelerations(&self.model, &state, &SVector::zeros(), &Vector2::zeros()).map(|(ddq, _)| ddq)
    }

    /// The whole law at one instant: measured state, controller state (q_ld, q̇_ld) and the
    /// reference `xd = [x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`. `None` at a singularity.
    pub fn command(&self, meas: &ArmState<f64, N>, q_ld: &SVector<f64, N>, dq_ld: &SVector<f64, N>, xd: &[Vector2<f64>; 5]) -> Option<Command<N>> {
        // 5.7.4 and 5.7.5: q̈_l on f64, q_l⁽³⁾ on the jet (q_l + q̇_l ε, q̇_l + q̈_l ε, q_m + q̇_m ε).
        let ddq = self.link_acceleration(&meas.q, &meas.dq, &meas.qm, &meas.dqm)?;
        let j1 = |v: &SVector<f64, N>, r: &SVector<f64, N>| SVector::<Dual64, N>::from_fn(|i, _| Dual64::new(v[i], r[i]));
        let zero = SVector::<f64, N>::zeros();
        let d3q = self.link_acceleration(&j1(&meas.q, &meas.dq), &j1(&meas.dq, &ddq), &j1(&meas.qm, &meas.dqm), &j1(&meas.dqm, &zero))?.map(|x| x.eps);

        // Generator and its rate.
        let xd3 = [xd[0], xd[1], xd[2]];
        let ddq_ld = self.generator(q_ld, dq_ld, &xd3)?;
        let x1 = |k: usize| Vector2::new(Dual64::new(xd[k].x, xd[k + 1].x), Dual64::new(xd[k].y, xd[k + 1].y));
        let d3q_ld = self.generator(&j1(q_ld, dq_ld), &j1(dq_ld, &ddq_ld), &[x1(0), x1(1), x1(2)])?.map(|x| x.eps);

        // q_md on second-order jets: (q_md, q̇_md, q̈_md).
        let j2 = |a: &SVector<f64, N>, b: &SVector<f64, N>, cc: &SVector<f64, N>| SVector::<Dual2_64, N>::from_fn(|i, _| Dual2_64::new(a[i], b[i], cc[i]));
        let x2 = |k: usize| Vector2::new(Dual2_64::new(xd[k].x, xd[k + 1].x, xd[k + 2].x), Dual2_64::new(xd[k].y, xd[k + 1].y, xd[k + 2].y));
        let q_md = self.desired_motor(
            &j2(&meas.q, &meas.dq, &ddq),
            &j2(&meas.dq, &ddq, &d3q),
            &j2(q_ld, dq_ld, &ddq_ld),
            &j2(dq_ld, &ddq_ld, &d3q_ld),
            &[x2(0), x2(1), x2(2)],
        )?;
        let (q_md, dq_md, d2q_md) = (q_md.map(|x| x.re), q_md.map(|x| x.v1), q_md.map(|x| x.v2));

        let g = &self.gains;
        let tau = SVector::from_fn(|i, _| {
            self.model.motor_inertia[i] * (d2q_md[i] + g.k_vm * (dq_md[i] - meas.dqm[i]) + g.k_pm * (q_md[i] - meas.qm[i]))
                + self.model.stiffness[i] * (meas.qm[i] - meas.q[i])
        });
        let e_x = xd[0] - arm::tip(&self.model, &meas.q);
        Some(Command { tau, e_x, q_md, dq_md, d2q_md, ddq_ld, ddq_l: ddq, d3q_l: d3q })
    }
}

/// The reference at `time + dt` from its jet at `time`: the Taylor polynomial of x_d up to x_d⁽⁴⁾
/// (x_d error O(dt⁵), ẋ_d O(dt⁴), ẍ_d O(dt³)). Used inside a communication step, where the
/// inputs are only known at its start.
pub fn extrapolate(xd: &[Vector2<f64>; 5], dt: f64) -> [Vector2<f64>; 3] {
    let t2 = dt * dt / 2.0;
    let t3 = t2 * dt / 3.0;
    let t4 = t3 * dt / 4.0;
    [
        xd[0] + xd[1] * dt + xd[2] * t2 + xd[3] * t3 + xd[4] * t4,
        xd[1] + xd[2] * dt + xd[3] * t2 + xd[4] * t3,
        xd[2] + xd[3] * dt + xd[4] * t2,
    ]
}

/// Advances the generator state (q_ld, q̇_ld) over `dt` with `substeps` classical RK4 steps,
/// the reference extrapolated from its jet at the start ([`extrapolate`]).
pub fn integrate_generator<const N: usize>(
    law: &HybridLaw<N>,
    q_ld: &SVector<f64, N>,
    dq_ld: &SVector<f64, N>,
    xd: &[Vector2<f64>; 5],
    dt: f64,
    substeps: usize,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    let (mut q, mut v) = (*q_ld, *dq_ld);
    let h = dt / substeps as f64;
    let f = |t: f64, q: &SVector<f64, N>, v: &SVector<f64, N>| law.generator(q, v, &extrapolate(xd, t));
    for k in 0..substeps {
        let t = k as f64 * h;
        let a1 = f(t, &q, &v)?;
        let (q2, v2) = (q + v * (h / 2.0), v + a1 * (h / 2.0));
        let a2 = f(t + h / 2.0, &q2, &v2)?;
        let (q3, v3) = (q + v2 * (h / 2.0), v + a2 * (h / 2.0));
        let a3 = f(t + h / 2.0, &q3, &v3)?;
        let (q4, v4) = (q + v3 * h, v + a3 * h);
        let a4 = f(t + h, &q4, &v4)?;
        q += (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
    }
    Some((q, v))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::control::trajectory::Path;
    use crate::math::timing::TimingLaw;
    use nalgebra::Vector3;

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
    }

    /// Master loop of scenarios.md with a zero-order hold of τ over the communication step h.
    pub fn run_zoh(law: &HybridLaw<3>, path: &Path, t_end: f64, h: f64, plant_substeps: usize) -> Run {
        let arm = ArmParams::<3>::thesis();
        let q0 = deg([60.0, -120.0, 60.0]);
        let mut s = ArmState { q: q0, dq: Vector3::zeros(), qm: q0, dqm: Vector3::zeros() };
        let (mut q_ld, mut dq_ld) = (q0, Vector3::zeros());
        let steps = (t_end / h).round() as usize;
        let mut run = Run { max_ex: 0.0, final_ex: 0.0, max_link: 0.0, final_link: 0.0, max_motor: 0.0 };
        for k in 0..=steps {
            let t = k as f64 * h;
            let xd = path.sample(t);
            let cmd = law.command(&s, &q_ld, &dq_ld, &xd).expect("law");
            let ex = cmd.e_x.norm();
            let el = (q_ld - s.q).amax();
            run.max_ex = run.max_ex.max(ex);
            run.max_link = run.max_link.max(el);
            run.max_motor = run.max_motor.max((cmd.q_md - s.qm).amax());
            run.final_ex = ex;
            run.final_link = el;
            if k == steps {
                break;
            }
            let hs = h / plant_substeps as f64;
            for _ in 0..plant_substeps {
                s = plant_step(&arm, &s, &cmd.tau, hs);
            }
            let sub = ((h / 2.5e-4).ceil() as usize).max(1);
            (q_ld, dq_ld) = integrate_generator(law, &q_ld, &dq_ld, &xd, h, sub).unwrap();
        }
        run
    }

    fn s5_line() -> Path {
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
        let path = Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic);
        let (s0, q_ld0, dq_ld0, _) = sample_state();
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
            let n = 200;
            let h = dt / n as f64;
            let mut x = *x0;
            for i in 0..n {
                let t = t0 + i as f64 * h;
                let k1 = rhs(t, &x);
                let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
                let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
                let k4 = rhs(t + h, &add(&x, &k3, h));
                x = add(&x, &k1, h / 6.0);
                x = add(&x, &k2, h / 3.0);
                x = add(&x, &k3, h / 3.0);
                x = add(&x, &k4, h / 6.0);
            }
            x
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
}
