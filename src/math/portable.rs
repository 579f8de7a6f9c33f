//! Transcendental functions that give the same bits on every platform.
//!
//! `f64::sin` and friends call the C library of the platform the FMU runs on (glibc, the
//! Windows CRT, Apple's libm), and those differ in the last bit for some arguments. Over a
//! closed-loop run such differences grow, so a study moved from Linux to Windows or a Mac would
//! not give the same trajectories. Every transcendental function in the model and the laws goes
//! through here instead: the values come from the `libm` crate (Rust's port of musl's libm,
//! pure Rust, the same code on every target), and IEEE arithmetic, which Rust never contracts or
//! reorders, does the rest.
//!
//! On a jet `x = x₀ + d` (d the derivative parts, real part 0) the value at `x₀` comes from
//! `libm` and the derivative parts from an addition theorem: `sin x = sin x₀ cos d + cos x₀ sin d`,
//! `exp x = exp x₀ · exp d`. num-dual evaluates `cos d`, `sin d` and `exp d` at 0, where every
//! libm is exact (cos 0 = 1, sin 0 = 0, exp 0 = 1), so the result is the same exact truncated
//! Taylor series num-dual would give, with no platform-dependent bit in it.
use std::any::TypeId;

use super::Scalar;

/// Plain `f64` (no derivative parts): the functions return the `libm` value itself.
#[inline(always)]
fn is_plain<T: 'static>() -> bool {
    TypeId::of::<T>() == TypeId::of::<f64>()
}

/// The derivative parts of `x` (its real part set to 0).
#[inline(always)]
fn derivative_parts<T: Scalar>(x: T) -> T {
    x - T::from(x.re())
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos<T: Scalar>(x: T) -> (T, T) {
    let (sin, cos) = libm::sincos(x.re());
    if is_plain::<T>() {
        return (T::from(sin), T::from(cos));
    }
    // Products with the plain numbers sin x₀, cos x₀ scale the jets (no jet products).
    let (sin_d, cos_d) = derivative_parts(x).sin_cos();
    (cos_d * sin + sin_d * cos, cos_d * cos - sin_d * sin)
}

#[inline]
pub fn exp<T: Scalar>(x: T) -> T {
    let value = libm::exp(x.re());
    if is_plain::<T>() { T::from(value) } else { derivative_parts(x).exp() * value }
}

/// `x^y` for plain numbers (the step-size control of the integrator).
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// `atan2(y, x)` for plain numbers (roll, pitch, yaw of a rotation).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `tanh x` for plain numbers (smoothed friction); jets use [`super::tanh`], built on [`exp`].
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

#[cfg(test)]
mod tests {
    use num_dual::{Dual3_64, DualNum, HyperDual64};

    /// The addition theorems give num-dual's own jets (which use the platform's libm) to the
    /// rounding of a few operations.
    #[test]
    fn jets_equal_num_dual_own_to_rounding() {
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * (1.0 + b.abs());
        for x0 in [-7.3, -1.0, -1e-9, 0.0, 0.3, 1.5707963267948966, 2.9, 41.0] {
            let jet = Dual3_64::new(x0, 0.7, -1.3, 2.1);
            for (ours, theirs) in [(super::sin_cos(jet).0, jet.sin()), (super::sin_cos(jet).1, jet.cos()), (super::exp(jet * 0.1), (jet * 0.1).exp())] {
                for (a, b) in [(ours.re, theirs.re), (ours.v1, theirs.v1), (ours.v2, theirs.v2), (ours.v3, theirs.v3)] {
                    assert!(close(a, b), "{x0}: {ours:?} against {theirs:?}");
                }
            }
            let hyper = HyperDual64::new(x0, 0.4, -0.8, 1.9);
            let (ours, theirs) = (super::sin_cos(hyper), hyper.sin_cos());
            for (a, b) in [(ours.0.re, theirs.0.re), (ours.0.eps1, theirs.0.eps1), (ours.0.eps2, theirs.0.eps2), (ours.0.eps1eps2, theirs.0.eps1eps2)] {
                assert!(close(a, b), "{x0}: {ours:?} against {theirs:?}");
            }
            for (a, b) in [(ours.1.re, theirs.1.re), (ours.1.eps1, theirs.1.eps1), (ours.1.eps2, theirs.1.eps2), (ours.1.eps1eps2, theirs.1.eps1eps2)] {
                assert!(close(a, b), "{x0}: {ours:?} against {theirs:?}");
            }
        }
    }

    /// On plain numbers the value is libm's, bit for bit (no `+ 0·cos 0` on the way).
    #[test]
    fn plain_numbers_are_libm_values() {
        for x in [-3.0f64, -0.0, 0.0, 1e-300, 0.5, 100.0] {
            assert_eq!(super::exp(x).to_bits(), libm::exp(x).to_bits());
            assert_eq!(super::sin_cos(x).0.to_bits(), libm::sin(x).to_bits());
            assert_eq!(super::sin_cos(x).1.to_bits(), libm::cos(x).to_bits());
        }
    }

    /// The model and the laws call no platform libm: every `.sin()`, `.exp()`, … in the code the
    /// FMUs are built from (not its unit tests) goes through this module. `sqrt`, `abs` and the
    /// like are exact in IEEE arithmetic and stay.
    #[test]
    fn no_platform_transcendentals_in_the_fmu_code() {
        let banned = [".sin(", ".cos(", ".tan(", ".sin_cos(", ".exp(", ".exp2(", ".exp_m1(", ".ln(", ".ln_1p(", ".log(", ".log2(", ".log10(",
            ".powf(", ".atan(", ".atan2(", ".asin(", ".acos(", ".sinh(", ".cosh(", ".tanh(", ".hypot(", ".cbrt("];
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut offences = Vec::new();
        let mut stack = vec![root];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if path.extension().is_none_or(|e| e != "rs") || path.ends_with("math/portable.rs") {
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                // Each file's unit tests come last, in a `#[cfg(test)] mod`.
                let code = text.split("#[cfg(test)]\nmod ").next().and_then(|c| c.split("#[cfg(test)]\npub(crate) mod ").next()).unwrap_or("");
                for (number, line) in code.lines().enumerate() {
                    let line = line.split("//").next().unwrap_or("");
                    if banned.iter().any(|b| line.contains(b)) {
                        offences.push(format!("{}:{}: {}", path.display(), number + 1, line.trim()));
                    }
                }
            }
        }
        assert!(offences.is_empty(), "platform libm calls (use math::portable):\n{}", offences.join("\n"));
    }
}
