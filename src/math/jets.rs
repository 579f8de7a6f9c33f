//! Time jets: a quantity and its first derivatives, as num-dual numbers.
use nalgebra::SVector;
use num_dual::{Dual2_64, Dual3_64, Dual64};

/// The jet (x, ẋ) of a vector.
pub fn jet1<const N: usize>(value: &SVector<f64, N>, rate: &SVector<f64, N>) -> SVector<Dual64, N> {
    SVector::from_fn(|i, _| Dual64::new(value[i], rate[i]))
}

/// The jet (x, ẋ, ẍ) of a vector.
pub fn jet2<const N: usize>(d: [&SVector<f64, N>; 3]) -> SVector<Dual2_64, N> {
    SVector::from_fn(|i, _| Dual2_64::new(d[0][i], d[1][i], d[2][i]))
}

/// The jet (x, ẋ, ẍ, x⃛) of a vector.
pub fn jet3<const N: usize>(d: [&SVector<f64, N>; 4]) -> SVector<Dual3_64, N> {
    SVector::from_fn(|i, _| Dual3_64::new(d[0][i], d[1][i], d[2][i], d[3][i]))
}
