//! Timing laws s(τ) for point-to-point motions and ramps: polynomials that rise from 0 to 1 on
//! τ ∈ [0, 1] with vanishing end derivatives.
//!
//! - nonic `s = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹`: derivatives 1–4 vanish at both ends, so a
//!   path timed by it is C⁴ and the torques of the elastic-joint laws (which need x_d⁽⁴⁾) are
//!   continuous (docs/scenarios: "Timing law nonic");
//! - quintic `s = 10τ³ − 15τ⁴ + 6τ⁵`: derivatives 1–2 vanish at both ends (C² paths).
//!
//! Both are symmetric (`s(1 − τ) = 1 − s(τ)`), so `∫₀¹ s dτ = ½`; [`TimingLaw::integral`] gives
//! the antiderivative, used for phase ramps whose *rate* follows the law.
use serde::{Deserialize, Serialize};

/// A timing law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TimingLaw {
    Nonic,
    Quintic,
}

const NONIC: [f64; 10] = [0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0];
const QUINTIC: [f64; 10] = [0.0, 0.0, 0.0, 10.0, -15.0, 6.0, 0.0, 0.0, 0.0, 0.0];

/// k-th derivative of the polynomial Σ a_j τʲ at τ (Horner on the differentiated coefficients).
fn poly_derivative(coefficients: &[f64; 10], k: usize, tau: f64) -> f64 {
    let mut value = 0.0;
    for j in (k..coefficients.len()).rev() {
        // j!/(j−k)!
        let mut factor = 1.0;
        for i in 0..k {
            factor *= (j - i) as f64;
        }
        value = value * tau + coefficients[j] * factor;
    }
    value
}

impl TimingLaw {
    fn coefficients(self) -> &'static [f64; 10] {
        match self {
            TimingLaw::Nonic => &NONIC,
            TimingLaw::Quintic => &QUINTIC,
        }
    }

    /// `[s, s′, s″, s‴, s⁗]` with respect to τ, τ clamped to [0, 1] (outside: s = 0 or 1, derivatives 0).
    pub fn eval(self, tau: f64) -> [f64; 5] {
        if tau <= 0.0 {
            return [0.0; 5];
        }
        if tau >= 1.0 {
            return [1.0, 0.0, 0.0, 0.0, 0.0];
        }
        let a = self.coefficients();
        std::array::from_fn(|k| poly_derivative(a, k, tau))
    }

    /// `[s, ṡ, s̈, s⃛, s⁗]` with respect to time t for τ = t / duration (duration > 0).
    pub fn profile(self, t: f64, duration: f64) -> [f64; 5] {
        let d = self.eval(t / duration);
        let mut scale = 1.0;
        std::array::from_fn(|k| {
            let value = d[k] * scale;
            scale /= duration;
            value
        })
    }

    /// `∫₀^τ s(u) du`, τ clamped to [0, 1] below and continued linearly (s = 1) above.
    pub fn integral(self, tau: f64) -> f64 {
        if tau <= 0.0 {
            return 0.0;
        }
        if tau >= 1.0 {
            return 0.5 + (tau - 1.0);
        }
        let a = self.coefficients();
        let mut value = 0.0;
        for j in (0..a.len()).rev() {
            value = value * tau + a[j] / (j + 1) as f64;
        }
        value * tau
    }

    /// The highest derivative order that vanishes at both ends (4 for the nonic, 2 for the quintic).
    pub fn smoothness(self) -> usize {
        match self {
            TimingLaw::Nonic => 4,
            TimingLaw::Quintic => 2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_conditions() {
        for law in [TimingLaw::Nonic, TimingLaw::Quintic] {
            let a = law.coefficients();
            assert!(poly_derivative(a, 0, 0.0).abs() < 1e-12);
            assert!((poly_derivative(a, 0, 1.0) - 1.0).abs() < 1e-12);
            for k in 1..=law.smoothness() {
                assert!(poly_derivative(a, k, 0.0).abs() < 1e-9, "{law:?} s^({k})(0)");
                assert!(poly_derivative(a, k, 1.0).abs() < 1e-9, "{law:?} s^({k})(1)");
            }
            assert!((law.integral(1.0) - 0.5).abs() < 1e-12);
            assert!((law.eval(0.3)[0] + law.eval(0.7)[0] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        for law in [TimingLaw::Nonic, TimingLaw::Quintic] {
            let t = 0.37;
            let dt = 1e-5;
            let p = law.profile(t, 2.0);
            let pp = law.profile(t + dt, 2.0);
            let pm = law.profile(t - dt, 2.0);
            for k in 0..4 {
                let fd = (pp[k] - pm[k]) / (2.0 * dt);
                assert!((fd - p[k + 1]).abs() < 1e-6 * (1.0 + p[k + 1].abs()), "{law:?} k={k}: {fd} vs {}", p[k + 1]);
            }
            let fd = (law.integral(0.4 + dt) - law.integral(0.4 - dt)) / (2.0 * dt);
            assert!((fd - law.eval(0.4)[0]).abs() < 1e-8);
        }
    }
}
