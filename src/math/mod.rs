//! Numeric foundations shared by the model and the laws.
//!
//! Everything in `arm` and `control` is generic over [`Scalar`], so the same code runs on
//! plain `f64` and on num-dual's dual numbers: a `Dual3_64` whose parts are a quantity's value
//! and its first three time derivatives is a truncated Taylor series in time (a *jet*), and
//! arithmetic on it propagates the derivatives exactly (chain rule / Faà di Bruno).
pub mod jets;
pub mod linalg;
pub mod timing;

use nalgebra::RealField;
use num_dual::DualNum;

/// A real number or a dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + RealField + Copy + Send + Sync {}
impl<T: DualNum<Primitive = f64> + RealField + Copy + Send + Sync> Scalar for T {}

/// Lift a constant into any scalar type.
#[inline]
pub fn c<T: Scalar>(value: f64) -> T {
    T::from(value)
}
