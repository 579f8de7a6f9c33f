//! Desired tip paths x_d(t) with their first four time derivatives, exact (analytic).
//!
//! - [`Path::Line`]: `x_d = a + (b − a) s(t/T)` with a timing law s (nonic or quintic);
//! - [`Path::Orbit`]: an ellipse `x_d = c + (r₁ cos φ, r₂ sin φ)`, `φ = φ₀ + σ θ(t)` (σ = −1
//!   clockwise), whose travelled phase θ has a rate that ramps up over `ramp` with the timing law,
//!   stays at ω = 2π·loops/(T − ramp) and ramps down over the last `ramp` (S5-ellipse). With
//!   `ramp = 0` the rate is ω throughout: the circle (4.7.2) is an orbit with r₁ = r₂,
//!   `x_d = c + r (cos(ωt + ψ), −sin(ωt + ψ))`.
//!
//! Before t = 0 the path holds its start, after t = T its end (derivatives 0).
//! Derivatives of cos φ(t), sin φ(t) follow Faà di Bruno's formula to 4th order.
use crate::math::portable;
use crate::math::timing::TimingLaw;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// `[x, ẋ, ẍ, x⃛, x⁗]` of a 2-D path at one instant.
pub type PathJet = [Vector2<f64>; 5];

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Path {
    Line { start: Vector2<f64>, end: Vector2<f64>, duration: f64, law: TimingLaw },
    Orbit {
        center: Vector2<f64>,
        semi_axes: Vector2<f64>,
        /// φ at t = 0 (rad).
        start_angle: f64,
        /// +1 counter-clockwise, −1 clockwise.
        direction: f64,
        /// Constant phase rate between the ramps (rad/s, ≥ 0).
        rate: f64,
        ramp: f64,
        duration: f64,
        law: TimingLaw,
    },
}

impl Path {
    /// The S5-ellipse orbit: `loops` turns in `duration`, rate ramps of length `ramp`.
    pub fn ellipse(
        center: Vector2<f64>,
        semi_axes: Vector2<f64>,
        start_angle: f64,
        clockwise: bool,
        loops: f64,
        duration: f64,
        ramp: f64,
        law: TimingLaw,
    ) -> Self {
        let rate = 2.0 * std::f64::consts::PI * loops / (duration - ramp);
        Path::Orbit { center, semi_axes, start_angle, direction: if clockwise { -1.0 } else { 1.0 }, rate, ramp, duration, law }
    }

    /// The circle (4.7.2): `x = c + r(cos(ωt + ψ), −sin(ωt + ψ))` for t ∈ [0, duration].
    pub fn circle(center: Vector2<f64>, radius: f64, omega: f64, phase: f64, duration: f64) -> Self {
        // φ = −(ωt + ψ): start angle −ψ, clockwise for ω > 0.
        Path::Orbit {
            center,
            semi_axes: Vector2::new(radius, radius),
            start_angle: -phase,
            direction: -omega.signum(),
            rate: omega.abs(),
            ramp: 0.0,
            duration,
            law: TimingLaw::Nonic,
        }
    }

    /// Checks the parameters; the error names the offending quantity.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |name: &str, v: f64| if v.is_finite() { Ok(()) } else { Err(format!("{name} = {v} must be finite")) };
        match self {
            Path::Line { start, end, duration, .. } => {
                for k in 0..2 {
                    finite(&format!("line.start[{}]", k + 1), start[k])?;
                    finite(&format!("line.end[{}]", k + 1), end[k])?;
                }
                if !(*duration > 0.0 && duration.is_finite()) {
                    return Err(format!("duration = {duration} must be finite and > 0"));
                }
            }
            Path::Orbit { center, semi_axes, start_angle, rate, ramp, duration, .. } => {
                for k in 0..2 {
                    finite(&format!("center[{}]", k + 1), center[k])?;
                    finite(&format!("semi_axis[{}]", k + 1), semi_axes[k])?;
                }
                finite("start angle", *start_angle)?;
                if !(*duration > 0.0 && duration.is_finite()) {
                    return Err(format!("duration = {duration} must be finite and > 0"));
                }
                if !(*ramp >= 0.0 && 2.0 * ramp <= *duration) {
                    return Err(format!("ramp = {ramp} must be >= 0 and at most half the duration ({duration})"));
                }
                if !(rate.is_finite() && *rate >= 0.0) {
                    return Err(format!("phase rate = {rate} must be finite and >= 0 (check loops, omega)"));
                }
            }
        }
        Ok(())
    }

    /// The path's duration T (it holds afterwards).
    pub fn duration(&self) -> f64 {
        match self {
            Path::Line { duration, .. } | Path::Orbit { duration, .. } => *duration,
        }
    }

    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]` at time t.
    pub fn sample(&self, t: f64) -> PathJet {
        match self {
            Path::Line { start, end, duration, law } => {
                let s = law.profile(t, *duration);
                let d = end - start;
                std::array::from_fn(|k| if k == 0 { start + d * s[0] } else { d * s[k] })
            }
            Path::Orbit { center, semi_axes, start_angle, direction, rate, ramp, duration, law } => {
                let theta = travelled_phase(t, *rate, *ramp, *duration, *law);
                let phi: [f64; 5] = std::array::from_fn(|k| if k == 0 { start_angle + direction * theta[0] } else { direction * theta[k] });
                let (sin_phi, cos_phi) = portable::sin_cos(phi[0]);
                let cos = compose(cos_phi, -sin_phi, &phi);
                let sin = compose(sin_phi, cos_phi, &phi);
                std::array::from_fn(|k| {
                    let v = Vector2::new(semi_axes.x * cos[k], semi_axes.y * sin[k]);
                    if k == 0 { center + v } else { v }
                })
            }
        }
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

    fn s5_line() -> Path {
        Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(1.0, 0.5), duration: 4.0, law: TimingLaw::Nonic }
    }
    fn s5_ellipse() -> Path {
        Path::ellipse(Vector2::new(1.6, 0.0), Vector2::new(0.4, 0.25), 0.0, true, 2.0, 10.0, 1.0, TimingLaw::Nonic)
    }

    /// Central differences of derivative k reproduce derivative k+1, with an error ∝ δ².
    fn check_derivatives(path: &Path, times: &[f64]) {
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
        let Path::Orbit { rate, .. } = p else { unreachable!() };
        assert!((rate - 4.0 * PI / 9.0).abs() < 1e-12);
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
}
