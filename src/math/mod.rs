//! Numeric foundations shared by the model and the laws.
//!
//! Everything in `arm` and `control` is generic over [`Scalar`], so the same code runs on
//! plain `f64` and on num-dual's dual numbers: a `Dual3_64` whose parts are a quantity's value
//! and its first three time derivatives is a truncated Taylor series in time (a *jet*), and
//! arithmetic on it propagates the derivatives exactly (chain rule / Faà di Bruno).
pub mod jets;
pub mod linalg;
pub mod portable;
pub mod timing;

use nalgebra::RealField;
use num_dual::DualNum;

/// A real number or a dual number over `f64`.
/// `'static` lets [`portable`] tell plain `f64` from a jet at compile time.
pub trait Scalar: DualNum<Primitive = f64> + RealField + Copy + Send + Sync + 'static {}
impl<T: DualNum<Primitive = f64> + RealField + Copy + Send + Sync + 'static> Scalar for T {}

/// Lift a constant into any scalar type.
#[inline]
pub fn c<T: Scalar>(value: f64) -> T {
    T::from(value)
}

/// `tanh x` that stays finite on jets for any |x|: num-dual's tanh is sinh/cosh, whose rate
/// overflows to inf/inf = NaN beyond |x| ≈ 350 (a smoothed Coulomb friction reaches that at a
/// fraction of a rad/s). Evaluated as `(1 − e^{−2|x|})/(1 + e^{−2|x|})` with the sign of x.
pub fn tanh<T: Scalar>(x: T) -> T {
    let odd = |y: T| {
        let e = portable::exp(y * c::<T>(-2.0));
        (T::one() - e) / (T::one() + e)
    };
    if x.re() >= 0.0 { odd(x) } else { -odd(-x) }
}

/// A fixed pseudo-random sequence, uniform in [−1, 1), for the unit tests: a linear
/// congruential generator, so the tests need no random-number crate and every run is the same.
#[cfg(test)]
pub(crate) fn test_sequence(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use num_dual::{Dual2_64, DualNum};

    #[test]
    fn tanh_is_finite_and_exact_on_jets() {
        for x in [-800.0, -352.7, -3.0, -1e-3, 0.0, 2e-4, 0.7, 352.7, 1e4] {
            // x(t) = x + 1000 t + 5e5 t²: the jet (x, 1000, 1e6).
            let jet = super::tanh(Dual2_64::new(x, 1e3, 1e6));
            let t = f64::tanh(x);
            let d1 = 1e3 * (1.0 - t * t);
            let d2 = 1e6 * (1.0 - t * t) - 2.0 * t * (1.0 - t * t) * 1e6;
            assert!((jet.re - t).abs() < 1e-15 && (jet.v1 - d1).abs() < 1e-12 * (1.0 + d1.abs()) && (jet.v2 - d2).abs() < 1e-9 * (1.0 + d2.abs()), "{x}: {jet:?}");
        }
        // num-dual's own tanh overflows there (why this one exists).
        assert!(Dual2_64::new(352.7, 1e3, 1e6).tanh().v1.is_nan());
    }
}
