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

/// The jet `[x, ẋ, …, x⁽ᴷ⁻¹⁾]` at `t + dt` from the jet at `t`: each derivative's Taylor
/// polynomial through the highest one known, `x⁽ʲ⁾(t + dt) ≈ Σ_{i ≥ j} x⁽ⁱ⁾(t) dtⁱ⁻ʲ/(i − j)!`
/// (exact for a polynomial of degree < K; the error of derivative j is O(dtᴷ⁻ʲ)).
pub fn taylor_shift<const K: usize, const D: usize>(jet: &[SVector<f64, D>; K], dt: f64) -> [SVector<f64, D>; K] {
    // dtᵐ/m!, built by the recurrence so that the rounding is the same for every caller.
    let mut coefficient = [1.0f64; K];
    for m in 1..K {
        coefficient[m] = coefficient[m - 1] * dt / m as f64;
    }
    std::array::from_fn(|j| {
        let mut value = jet[j];
        for i in j + 1..K {
            value += jet[i] * coefficient[i - j];
        }
        value
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Exact for a polynomial of degree 4 given its full jet; the cut-off error of a degree-5
    /// term scales as dt^(5 − j).
    #[test]
    fn taylor_shift_of_polynomials() {
        // x(t) = (t⁴ − 2t³, 3t² + t⁴/4): jet at t = 0.5.
        let jet_at = |t: f64| -> [Vector2<f64>; 5] {
            [
                Vector2::new(t.powi(4) - 2.0 * t.powi(3), 3.0 * t * t + t.powi(4) / 4.0),
                Vector2::new(4.0 * t.powi(3) - 6.0 * t * t, 6.0 * t + t.powi(3)),
                Vector2::new(12.0 * t * t - 12.0 * t, 6.0 + 3.0 * t * t),
                Vector2::new(24.0 * t - 12.0, 6.0 * t),
                Vector2::new(24.0, 6.0),
            ]
        };
        let shifted = taylor_shift(&jet_at(0.5), 0.3);
        let exact = jet_at(0.8);
        for j in 0..5 {
            assert!((shifted[j] - exact[j]).norm() < 1e-13, "derivative {j}: {} vs {}", shifted[j], exact[j]);
        }
        // x = t⁵ shifted from t = 1 with its jet through x⁽⁴⁾: derivative j misses the term
        // 120·dt^(5−j)/(5−j)!, so its error falls as dt^(5−j).
        let quintic = |t: f64| [t.powi(5), 5.0 * t.powi(4), 20.0 * t.powi(3), 60.0 * t * t, 120.0 * t].map(SVector::<f64, 1>::new);
        for j in 0..5 {
            let errors: Vec<f64> = [1e-2, 5e-3].iter().map(|&dt| (taylor_shift(&quintic(1.0), dt)[j] - quintic(1.0 + dt)[j])[0].abs()).collect();
            let order = (errors[0] / errors[1]).log2();
            assert!((order - (5 - j) as f64).abs() < 0.05, "derivative {j}: order {order}");
        }
    }
}
