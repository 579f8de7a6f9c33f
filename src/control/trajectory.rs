//! Desired tip paths x_d(t) in D dimensions (D = 2 for the planar arm, D = 3 for a spatial one)
//! with their first four time derivatives, exact (analytic).
//!
//! - [`Path::Line`]: `x_d = a + (b − a) s(t/T)` with a timing law s (nonic or quintic);
//! - [`Path::Orbit`]: an ellipse `x_d = c + (r₁ cos φ, r₂ sin φ)` in the plane through c parallel
//!   to the base's xy plane (in 3-D `x_d = c + (r₁ cos φ, r₂ sin φ, 0)`), with the [`Phase`]
//!   `φ = φ₀ + σ θ(t)` (σ = −1 clockwise), whose travelled phase θ has a rate that ramps up over
//!   `ramp` with the timing law, stays at ω = 2π·loops/(T − ramp) and ramps down over the last
//!   `ramp` (S5-ellipse). With `ramp = 0` the rate is ω throughout: the circle (4.7.2) is an orbit
//!   with r₁ = r₂, `x_d = c + r (cos(ωt + ψ), −sin(ωt + ψ))`;
//! - [`Path::Tilted`]: the same orbit in any plane, `x_d = c + a₁ cos φ + a₂ sin φ` with a₁ ⟂ a₂:
//!   the circle in space `x_d = c + r (u cos φ + v sin φ)`, v = n × u ([`Path::circle_3d`]).
//!
//! Before t = 0 the path holds its start, after t = T its end (derivatives 0).
//! Derivatives of cos φ(t), sin φ(t) follow Faà di Bruno's formula to 4th order.
use crate::math::portable;
use crate::math::timing::TimingLaw;
use nalgebra::{SVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// `[x, ẋ, ẍ, x⃛, x⁗]` of a D-dimensional path at one instant.
pub type PathJet<const D: usize> = [SVector<f64, D>; 5];

/// The phase φ(t) = φ₀ + σ θ(t) of an orbit: θ's rate ramps up over `ramp` with the timing law,
/// stays at `rate` and ramps down over the last `ramp` of `duration`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// φ at t = 0 (rad).
    pub start_angle: f64,
    /// +1 counter-clockwise, −1 clockwise.
    pub direction: f64,
    /// Constant phase rate between the ramps (rad/s, ≥ 0).
    pub rate: f64,
    pub ramp: f64,
    pub duration: f64,
    pub law: TimingLaw,
}

/// A path in D dimensions (D ≥ 2; the orbits' base plane is spanned by the first two axes).
// The fields of `Phase` follow `semi_axes` in the order the planar orbit always serialised
// them (postcard writes a nested struct as its fields): saved FMU states keep their format.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Path<const D: usize> {
    Line { start: SVector<f64, D>, end: SVector<f64, D>, duration: f64, law: TimingLaw },
    /// `x_d = c + (r₁ cos φ, r₂ sin φ[, 0])`: parallel to the base's xy plane.
    Orbit { center: SVector<f64, D>, semi_axes: Vector2<f64>, phase: Phase },
    /// `x_d = c + a₁ cos φ + a₂ sin φ`, the axes a₁ ⟂ a₂ spanning the orbit's plane.
    Tilted { center: SVector<f64, D>, axes: [SVector<f64, D>; 2], phase: Phase },
}

/// Why [`circle_frame`] cannot build a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The normal is zero or not finite.
    Normal,
    /// The start direction is zero, not finite, or (within 1e-6 rad) parallel to the normal.
    StartDirection,
}

/// `v / |v|`, or `None` for a zero or non-finite v (scaled first: no overflow or underflow).
fn unit(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let scale = v.amax();
    if !(v.iter().all(|x| x.is_finite()) && scale > 0.0) {
        return None;
    }
    let w = v / scale;
    Some(w / w.norm())
}

/// The frame `(n, u, v)` of a circle in space: n the unit normal, u the unit direction from
/// the centre to the start point (the part of `start_direction` orthogonal to n), v = n × u.
pub fn circle_frame(normal: &Vector3<f64>, start_direction: &Vector3<f64>) -> Result<[Vector3<f64>; 3], FrameError> {
    let n = unit(normal).ok_or(FrameError::Normal)?;
    let d = unit(start_direction).ok_or(FrameError::StartDirection)?;
    let w = d - n * n.dot(&d);
    // |w| is the sine of the angle between d and the normal.
    if !(w.norm() > 1e-6) {
        return Err(FrameError::StartDirection);
    }
    let u = w / w.norm();
    Ok([n, u, n.cross(&u)])
}

impl Phase {
    /// The ramped phase of an orbit: `loops` turns in `duration`, rate ramps of length `ramp`.
    pub fn ramped(start_angle: f64, clockwise: bool, loops: f64, duration: f64, ramp: f64, law: TimingLaw) -> Self {
        let rate = 2.0 * std::f64::consts::PI * loops / (duration - ramp);
        Phase { start_angle, direction: if clockwise { -1.0 } else { 1.0 }, rate, ramp, duration, law }
    }

    fn validate(&self) -> Result<(), String> {
        let Phase { start_angle, rate, ramp, duration, .. } = *self;
        finite("start angle", start_angle)?;
        if !(duration > 0.0 && duration.is_finite()) {
            return Err(format!("duration = {duration} must be finite and > 0"));
        }
        if !(ramp >= 0.0 && 2.0 * ramp <= duration) {
            return Err(format!("ramp = {ramp} must be >= 0 and at most half the duration ({duration})"));
        }
        if !(rate.is_finite() && rate >= 0.0) {
            return Err(format!("phase rate = {rate} must be finite and >= 0 (check loops, omega)"));
        }
        Ok(())
    }

    /// The jets `[cos φ, …]`, `[sin φ, …]` (time derivatives 0–4) at time t.
    fn cos_sin(&self, t: f64) -> ([f64; 5], [f64; 5]) {
        let theta = travelled_phase(t, self.rate, self.ramp, self.duration, self.law);
        let phi: [f64; 5] = std::array::from_fn(|k| if k == 0 { self.start_angle + self.direction * theta[0] } else { self.direction * theta[k] });
        let (sin_phi, cos_phi) = portable::sin_cos(phi[0]);
        (compose(cos_phi, -sin_phi, &phi), compose(sin_phi, cos_phi, &phi))
    }
}

fn finite(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() { Ok(()) } else { Err(format!("{name} = {v} must be finite")) }
}

fn finite_vector<const N: usize>(name: &str, v: &SVector<f64, N>) -> Result<(), String> {
    (0..N).try_for_each(|k| finite(&format!("{name}[{}]", k + 1), v[k]))
}

impl<const D: usize> Path<D> {
    /// The S5-ellipse orbit: `loops` turns in `duration`, rate ramps of length `ramp`.
    pub fn ellipse(
        center: SVector<f64, D>,
        semi_axes: Vector2<f64>,
        start_angle: f64,
        clockwise: bool,
        loops: f64,
        duration: f64,
        ramp: f64,
        law: TimingLaw,
    ) -> Self {
        Path::Orbit { center, semi_axes, phase: Phase::ramped(start_angle, clockwise, loops, duration, ramp, law) }
    }

    /// The circle (4.7.2): `x = c + r(cos(ωt + ψ), −sin(ωt + ψ))` for t ∈ [0, duration].
    pub fn circle(center: SVector<f64, D>, radius: f64, omega: f64, phase: f64, duration: f64) -> Self {
        // φ = −(ωt + ψ): start angle −ψ, clockwise for ω > 0.
        Path::Orbit {
            center,
            semi_axes: Vector2::new(radius, radius),
            phase: Phase { start_angle: -phase, direction: -omega.signum(), rate: omega.abs(), ramp: 0.0, duration, law: TimingLaw::Nonic },
        }
    }

    /// Checks the parameters; the error names the offending quantity.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            Path::Line { start, end, duration, .. } => {
                for k in 0..D {
                    finite(&format!("line.start[{}]", k + 1), start[k])?;
                    finite(&format!("line.end[{}]", k + 1), end[k])?;
                }
                if !(*duration > 0.0 && duration.is_finite()) {
                    return Err(format!("duration = {duration} must be finite and > 0"));
                }
            }
            Path::Orbit { center, semi_axes, phase } => {
                finite_vector("center", center)?;
                finite_vector("semi_axis", semi_axes)?;
                phase.validate()?;
            }
            Path::Tilted { center, axes, phase } => {
                finite_vector("center", center)?;
                finite_vector("axis 1", &axes[0])?;
                finite_vector("axis 2", &axes[1])?;
                phase.validate()?;
            }
        }
        Ok(())
    }

    /// The path's duration T (it holds afterwards).
    pub fn duration(&self) -> f64 {
        match self {
            Path::Line { duration, .. } => *duration,
            Path::Orbit { phase, .. } | Path::Tilted { phase, .. } => phase.duration,
        }
    }

    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]` at time t.
    pub fn sample(&self, t: f64) -> PathJet<D> {
        match self {
            Path::Line { start, end, duration, law } => {
                let s = law.profile(t, *duration);
                let d = end - start;
                std::array::from_fn(|k| if k == 0 { start + d * s[0] } else { d * s[k] })
            }
            Path::Orbit { center, semi_axes, phase } => {
                let (cos, sin) = phase.cos_sin(t);
                std::array::from_fn(|k| {
                    let mut v = SVector::<f64, D>::zeros();
                    v[0] = semi_axes.x * cos[k];
                    v[1] = semi_axes.y * sin[k];
                    if k == 0 { center + v } else { v }
                })
            }
            Path::Tilted { center, axes, phase } => {
                let (cos, sin) = phase.cos_sin(t);
                std::array::from_fn(|k| {
                    let v = axes[0] * cos[k] + axes[1] * sin[k];
                    if k == 0 { center + v } else { v }
                })
            }
        }
    }
}

impl Path<3> {
    /// The circle in space `x = c + r(u cos φ + v sin φ)` with the frame of [`circle_frame`]
    /// (n the unit normal, u towards the start point, v = n × u: counter-clockwise about n) and
    /// the ramped phase of [`Path::ellipse`] from φ = 0.
    pub fn circle_3d(
        center: Vector3<f64>,
        normal: &Vector3<f64>,
        radius: f64,
        start_direction: &Vector3<f64>,
        loops: f64,
        duration: f64,
        ramp: f64,
        law: TimingLaw,
    ) -> Result<Self, FrameError> {
        let [_, u, v] = circle_frame(normal, start_direction)?;
        Ok(Path::Tilted { center, axes: [u * radius, v * radius], phase: Phase::ramped(0.0, false, loops, duration, ramp, law) })
    }
}

/// `[θ, θ̇, θ̈, θ⃛, θ⁗]` of the travelled phase with ramped rate.
fn travelled_phase(t: f64, rate: f64, ramp: f64, duration: f64, law: TimingLaw) -> [f64; 5] {
    let total = rate * (duration - ramp);
    // At t = 0 itself the formula holds: without a ramp the phase already turns at ω there
    // (the circle 4.7.2 starts moving), with a ramp its rate starts from 0.
    if t < 0.0 {
        return [0.0; 5];
    }
    if t >= duration {
        return [total, 0.0, 0.0, 0.0, 0.0];
    }
    if ramp > 0.0 && t < ramp {
        let u = t / ramp;
        let s = law.eval(u);
        return [rate * ramp * law.integral(u), rate * s[0], rate * s[1] / ramp, rate * s[2] / ramp.powi(2), rate * s[3] / ramp.powi(3)];
    }
    if ramp > 0.0 && t > duration - ramp {
        let u = (duration - t) / ramp;
        let s = law.eval(u);
        return [total - rate * ramp * law.integral(u), rate * s[0], -rate * s[1] / ramp, rate * s[2] / ramp.powi(2), -rate * s[3] / ramp.powi(3)];
    }
    [rate * (0.5 * ramp + (t - ramp)), rate, 0.0, 0.0, 0.0]
}

/// Time derivatives 0–4 of f(φ(t)) where f is cos or sin, given f(φ) and f′(φ) (f″ = −f, f‴ = −f′).
fn compose(f0: f64, f1: f64, phi: &[f64; 5]) -> [f64; 5] {
    let (f2, f3, f4) = (-f0, -f1, f0);
    let [_, p1, p2, p3, p4] = *phi;
    [
        f0,
        f1 * p1,
        f2 * p1 * p1 + f1 * p2,
        f3 * p1.powi(3) + 3.0 * f2 * p1 * p2 + f1 * p3,
        f4 * p1.powi(4) + 6.0 * f3 * p1 * p1 * p2 + f2 * (3.0 * p2 * p2 + 4.0 * p1 * p3) + f1 * p4,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn s5_line() -> Path<2> {
        Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(1.0, 0.5), duration: 4.0, law: TimingLaw::Nonic }
    }
    fn s5_ellipse() -> Path<2> {
        Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic)
    }
    /// A line through space (every component moves).
    fn line_3d() -> Path<3> {
        Path::Line { start: Vector3::new(0.4, -0.3, 1.2), end: Vector3::new(-0.2, 0.5, 0.7), duration: 3.0, law: TimingLaw::Nonic }
    }
    /// A tilted circle: normal (1, 2, 2)/3, start direction not orthogonal to it.
    const CENTER: Vector3<f64> = Vector3::new(0.3, -0.2, 1.1);
    const NORMAL: Vector3<f64> = Vector3::new(1.0, 2.0, 2.0);
    const START: Vector3<f64> = Vector3::new(0.0, 0.0, 5.0);
    fn circle_3d(law: TimingLaw) -> Path<3> {
        Path::circle_3d(CENTER, &NORMAL, 0.4, &START, 1.5, 6.0, 1.5, law).unwrap()
    }

    /// Central differences of derivative k reproduce derivative k+1, with an error ∝ δ².
    fn check_derivatives<const D: usize>(path: &Path<D>, times: &[f64]) {
        for &t in times {
            let x = path.sample(t);
            let mut errors = [[0.0; 4]; 2];
            for (n, delta) in [1e-3, 5e-4].into_iter().enumerate() {
                let (xp, xm) = (path.sample(t + delta), path.sample(t - delta));
                for k in 0..4 {
                    errors[n][k] = ((xp[k] - xm[k]) / (2.0 * delta) - x[k + 1]).norm();
                }
            }
            for k in 0..4 {
                let scale = 1.0 + x[k + 1].norm();
                assert!(errors[1][k] < 1e-4 * scale, "t={t} k={k}: {:?}", errors);
                // Quadratic convergence (when the error is above round-off).
                if errors[0][k] > 1e-9 * scale {
                    let ratio = errors[0][k] / errors[1][k];
                    assert!(ratio > 3.5 && ratio < 4.5, "t={t} k={k}: ratio {ratio}");
                }
            }
        }
    }

    /// Central differences with step 1e-5 of derivative k match derivative k+1 within 1e-6,
    /// relative to its size (at least 1).
    fn check_derivatives_fine<const D: usize>(path: &Path<D>, times: &[f64]) {
        let delta = 1e-5;
        for &t in times {
            let (x, xp, xm) = (path.sample(t), path.sample(t + delta), path.sample(t - delta));
            for k in 0..4 {
                let error = ((xp[k] - xm[k]) / (2.0 * delta) - x[k + 1]).norm();
                assert!(error <= 1e-6 * x[k + 1].norm().max(1.0), "t={t} k={k}: error {error:e}, |x^({})| = {:e}", k + 1, x[k + 1].norm());
            }
        }
    }

    #[test]
    fn line_jets() {
        let p = s5_line();
        check_derivatives(&p, &[0.3, 1.7, 2.0, 3.9]);
        let end = p.sample(5.0);
        assert_eq!(end[0], Vector2::new(1.0, 0.5));
        assert!(end[1..].iter().all(|v| v.norm() == 0.0));
        // C⁴ at the ends: derivatives vanish continuously.
        let near = p.sample(1e-5);
        assert!(near[4].norm() < 1e-3);
    }

    #[test]
    fn ellipse_jets_and_geometry() {
        let p = s5_ellipse();
        check_derivatives(&p, &[0.4, 0.99, 1.3, 5.0, 9.2, 9.8]);
        let start = p.sample(0.0);
        assert!((start[0] - Vector2::new(2.0, 0.0)).norm() < 1e-15);
        let end = p.sample(10.0);
        assert!((end[0] - Vector2::new(2.0, 0.0)).norm() < 1e-12);
        // Clockwise: just after the start the tip moves down.
        assert!(p.sample(0.5)[1].y < 0.0);
        // Constant rate 4π/9 between the ramps: speed along the ellipse at φ = ... check phase rate.
        let Path::Orbit { phase, .. } = p else { unreachable!() };
        assert!((phase.rate - 4.0 * PI / 9.0).abs() < 1e-12);
        // Continuity of every derivative at the ramp joins.
        for t in [1.0, 9.0] {
            let (a, b) = (p.sample(t - 1e-9), p.sample(t + 1e-9));
            for k in 0..5 {
                assert!((a[k] - b[k]).norm() < 1e-5, "t={t} k={k}");
            }
        }
    }

    #[test]
    fn circle_matches_4_7_2() {
        let r = 0.5 * 2f64.sqrt();
        let p = Path::circle(Vector2::new(1.5, 0.5), r, 1.0, -PI / 4.0, 2.8);
        for t in [0.0, 0.7, 2.1] {
            let x = p.sample(t)[0];
            let y1 = 1.5 + r * (t - PI / 4.0).cos();
            let y2 = 0.5 - r * (t - PI / 4.0).sin();
            assert!((x - Vector2::new(y1, y2)).norm() < 1e-14);
        }
        assert!((p.sample(0.0)[0] - Vector2::new(2.0, 1.0)).norm() < 1e-14);
        // The derivatives of the formula at t = 0: ẏ = rω(−sin(−π/4), −cos(−π/4)).
        let start = p.sample(0.0);
        let expected = Vector2::new(-r * (-PI / 4.0).sin(), -r * (-PI / 4.0).cos());
        assert!((start[1] - expected).norm() < 1e-14, "{:?}", start[1]);
        assert!((start[2] - Vector2::new(-r * (-PI / 4.0).cos(), r * (-PI / 4.0).sin())).norm() < 1e-14);
        check_derivatives(&p, &[0.5, 1.5]);
    }

    #[test]
    fn line_3d_jets_and_rests() {
        let p = line_3d();
        check_derivatives(&p, &[0.2, 1.1, 1.5, 2.9]);
        check_derivatives_fine(&p, &[0.05, 0.2, 0.7, 1.1, 1.5, 2.3, 2.9, 2.97]);
        assert_eq!(p.sample(0.0)[0], Vector3::new(0.4, -0.3, 1.2));
        assert!((p.sample(3.0)[0] - Vector3::new(-0.2, 0.5, 0.7)).norm() < 1e-15);
        for t in [-1.0, 0.0, 3.0, 4.0] {
            assert!(p.sample(t)[1..].iter().all(|v| v.norm() == 0.0), "t={t}");
        }
        // Halfway (s(½) = ½ for both laws) the tip is at the midpoint.
        let mid = p.sample(1.5)[0];
        assert!((mid - Vector3::new(0.1, 0.1, 0.95)).norm() < 1e-15, "{mid:?}");
    }

    #[test]
    fn circle_3d_jets_geometry_and_rests() {
        let n = Vector3::new(1.0, 2.0, 2.0) / 3.0;
        let d = Vector3::new(0.0, 0.0, 1.0);
        let u = (d - n * n.dot(&d)).normalize();
        let v = n.cross(&u);
        for law in [TimingLaw::Nonic, TimingLaw::Quintic] {
            let p = circle_3d(law);
            // In the ramps, near their joins and at constant rate.
            let times = [0.05, 0.4, 1.2, 1.6, 2.0, 3.0, 4.4, 4.6, 5.1, 5.9];
            check_derivatives(&p, &times);
            check_derivatives_fine(&p, &times);
            // At the joins derivatives 0–4 are continuous (the quintic's 4th is not: its θ⁗ jumps).
            for t in [1.5, 4.5] {
                let (a, b) = (p.sample(t - 1e-9), p.sample(t + 1e-9));
                let continuous = if law == TimingLaw::Nonic { 5 } else { 4 };
                for k in 0..continuous {
                    assert!((a[k] - b[k]).norm() < 1e-5, "t={t} k={k}");
                }
            }
            // Start point c + r u, at rest; after 1.5 turns c − r u, at rest.
            let start = p.sample(0.0);
            assert!((start[0] - (CENTER + u * 0.4)).norm() < 1e-15, "{:?}", start[0]);
            let end = p.sample(6.0);
            assert!((end[0] - (CENTER - u * 0.4)).norm() < 1e-14, "{:?}", end[0]);
            for jet in [start, end, p.sample(-0.5), p.sample(7.0)] {
                assert!(jet[1..].iter().all(|x| x.norm() == 0.0), "{jet:?}");
            }
            for k in 0..=60 {
                let t = 0.1 * k as f64;
                let jet = p.sample(t);
                let offset = jet[0] - CENTER;
                assert!((offset.norm() - 0.4).abs() < 1e-15, "t={t}: radius {}", offset.norm());
                assert!(offset.dot(&n).abs() < 1e-15, "t={t}: out of the plane by {}", offset.dot(&n));
                // Every derivative stays in the plane ⟂ n.
                assert!(jet[1..].iter().all(|x| x.dot(&n).abs() < 1e-15 * (1.0 + x.norm())), "t={t}");
                // Counter-clockwise about n while moving.
                if t > 0.0 && t < 6.0 {
                    assert!(offset.cross(&jet[1]).dot(&n) > 0.0, "t={t}");
                }
            }
            // A quarter turn into the motion the tip is at c + r v (φ = π/2).
            let Path::Tilted { phase, .. } = p else { unreachable!() };
            assert!((phase.rate - 3.0 * PI / 4.5).abs() < 1e-15);
            let quarter = 1.5 + (PI / 2.0 - phase.rate * 0.75) / phase.rate;
            assert!((p.sample(quarter)[0] - (CENTER + v * 0.4)).norm() < 1e-14);
        }
    }

    #[test]
    fn circle_frame_normalises_and_refuses() {
        let [n, u, v] = circle_frame(&NORMAL, &START).unwrap();
        for (a, b, dot) in [(n, n, 1.0), (u, u, 1.0), (v, v, 1.0), (n, u, 0.0), (n, v, 0.0), (u, v, 0.0)] {
            assert!((a.dot(&b) - dot).abs() < 1e-15);
        }
        assert!((n - NORMAL / 3.0).norm() < 1e-16);
        // The scale of the inputs does not matter (their squares would under- or overflow).
        for scale in [1e-300, 1e-200, 1e300] {
            let [n2, u2, _] = circle_frame(&(NORMAL * scale), &(START * scale)).unwrap();
            assert!((n2 - n).norm() < 1e-15 && (u2 - u).norm() < 1e-15, "scale {scale}");
        }
        assert_eq!(circle_frame(&Vector3::zeros(), &START), Err(FrameError::Normal));
        assert_eq!(circle_frame(&Vector3::new(0.0, f64::NAN, 1.0), &START), Err(FrameError::Normal));
        assert_eq!(circle_frame(&Vector3::new(0.0, f64::INFINITY, 1.0), &START), Err(FrameError::Normal));
        assert_eq!(circle_frame(&NORMAL, &Vector3::zeros()), Err(FrameError::StartDirection));
        assert_eq!(circle_frame(&NORMAL, &(NORMAL * -2.0)), Err(FrameError::StartDirection));
        assert_eq!(circle_frame(&NORMAL, &(NORMAL + Vector3::new(1e-8, 0.0, 0.0))), Err(FrameError::StartDirection));
        assert!(circle_frame(&NORMAL, &(NORMAL + Vector3::new(1e-4, 0.0, 0.0))).is_ok());
    }

    /// The planar shapes in 3-D: x, y bit for bit those of the plane, z the centre's (derivatives 0).
    #[test]
    fn planar_shapes_in_space_keep_their_bits() {
        let law = TimingLaw::Quintic;
        let pairs: [(Path<2>, Path<3>); 3] = [
            (
                Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(1.0, 0.5), duration: 4.0, law },
                Path::Line { start: Vector3::new(2.0, 0.0, 0.7), end: Vector3::new(1.0, 0.5, 0.7), duration: 4.0, law },
            ),
            (s5_ellipse(), Path::ellipse(Vector3::new(1.6, 0.0, 0.7), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic)),
            (Path::circle(Vector2::new(1.5, 0.5), 0.7, 1.0, -PI / 4.0, 2.8), Path::circle(Vector3::new(1.5, 0.5, 0.7), 0.7, 1.0, -PI / 4.0, 2.8)),
        ];
        for (planar, spatial) in &pairs {
            check_derivatives(spatial, &[0.3, 1.3, 2.5]);
            for k in 0..=120 {
                let t = 0.1 * k as f64 - 0.5;
                let (a, b) = (planar.sample(t), spatial.sample(t));
                for d in 0..5 {
                    assert_eq!([a[d].x.to_bits(), a[d].y.to_bits()], [b[d].x.to_bits(), b[d].y.to_bits()], "t={t} d={d}");
                    assert_eq!(b[d].z, if d == 0 { 0.7 } else { 0.0 }, "t={t} d={d}");
                }
            }
        }
    }

    /// A saved planar state keeps its bytes: the orbit serialises as it did before its phase
    /// became a struct of its own (centre, semi-axes, then the phase's fields).
    #[test]
    fn planar_orbit_serialises_as_before() {
        #[derive(Serialize)]
        #[allow(dead_code)]
        enum Before {
            Line { start: Vector2<f64>, end: Vector2<f64>, duration: f64, law: TimingLaw },
            Orbit { center: Vector2<f64>, semi_axes: Vector2<f64>, start_angle: f64, direction: f64, rate: f64, ramp: f64, duration: f64, law: TimingLaw },
        }
        let Path::Orbit { center, semi_axes, phase } = s5_ellipse() else { unreachable!() };
        let Phase { start_angle, direction, rate, ramp, duration, law } = phase;
        let before = Before::Orbit { center, semi_axes, start_angle, direction, rate, ramp, duration, law };
        assert_eq!(postcard::to_allocvec(&s5_ellipse()).unwrap(), postcard::to_allocvec(&before).unwrap());
        let before = Before::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(1.0, 0.5), duration: 4.0, law: TimingLaw::Nonic };
        assert_eq!(postcard::to_allocvec(&s5_line()).unwrap(), postcard::to_allocvec(&before).unwrap());
    }
}
