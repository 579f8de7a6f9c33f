//! The redundancy-resolution toolbox of the thesis' chapter 2, generic over [`Scalar`] so that
//! the laws evaluate it on f64 and on time jets alike.
//!
//! - pseudo-inverse (2.3.7) `J⁺ = Jᵀ(JJᵀ)⁻¹` of a full-row-rank M×N Jacobian;
//! - weighted pseudo-inverse (2.3.9) `J⁺_W = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹`;
//! - null-space projector (2.3.10) `N = I − J⁺J`;
//! - damped least squares (2.3.11) `J* = Jᵀ(JJᵀ + αI)⁻¹` with a fixed damping α, or the automatic
//!   damping (2.3.14) `α = α₀(1 − h/h₀)` for h < h₀, else 0, with the manipulability
//!   `h = sqrt(det(JJᵀ))`;
//! - the pseudo-inverse that gives way to the automatically damped one inside the singular
//!   region h < h₀ ([`AutomaticDamping`]);
//! - the unit null vector of a 2×3 Jacobian (r = 1 in the plane), `±(J₁ × J₂)/‖J₁ × J₂‖`.
use super::Scalar;
use nalgebra::{SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// `J⁺ = Jᵀ(JJᵀ)⁻¹`; `None` when JJᵀ is singular (J loses rank).
pub fn pseudo_inverse<T: Scalar, const M: usize, const N: usize>(jac: &SMatrix<T, M, N>) -> Option<SMatrix<T, N, M>> {
    let jt = jac.transpose();
    (jac * jt).try_inverse().map(|inv| jt * inv)
}

/// `J⁺_W = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹` for a positive definite weight W (2.3.9).
pub fn weighted_pseudo_inverse<T: Scalar, const M: usize, const N: usize>(
    jac: &SMatrix<T, M, N>,
    weight: &SMatrix<T, N, N>,
) -> Option<SMatrix<T, N, M>> {
    let w_inv = weight.try_inverse()?;
    let wjt = w_inv * jac.transpose();
    (jac * wjt).try_inverse().map(|inv| wjt * inv)
}

/// `N = I − J⁺J` for a given pseudo-inverse (any generalised inverse with J J⁺ = I).
pub fn null_space_projector<T: Scalar, const M: usize, const N: usize>(
    jac: &SMatrix<T, M, N>,
    pinv: &SMatrix<T, N, M>,
) -> SMatrix<T, N, N> {
    SMatrix::<T, N, N>::identity() - pinv * jac
}

/// Damped least-squares inverse `Jᵀ(JJᵀ + αI)⁻¹` (2.3.11); α = 0 gives the pseudo-inverse.
pub fn damped_least_squares<T: Scalar, const M: usize, const N: usize>(
    jac: &SMatrix<T, M, N>,
    alpha: T,
) -> Option<SMatrix<T, N, M>> {
    let jt = jac.transpose();
    (jac * jt + SMatrix::<T, M, M>::identity() * alpha).try_inverse().map(|inv| jt * inv)
}

/// Manipulability `sqrt(det(JJᵀ))` of a planar-task (2×N) Jacobian.
pub fn manipulability<T: Scalar, const N: usize>(jac: &SMatrix<T, 2, N>) -> T {
    let det = (jac * jac.transpose()).determinant();
    if det > T::zero() { det.sqrt() } else { T::zero() }
}

/// Automatic damping (2.3.14): `α₀(1 − h/h₀)` inside the singular region h < h₀, else 0.
pub fn automatic_damping<T: Scalar>(h: T, alpha0: f64, h0: f64) -> T {
    if h < T::from(h0) { (T::one() - h / T::from(h0)) * T::from(alpha0) } else { T::zero() }
}

/// The singular region of a planar-task Jacobian and the damping inside it (2.3.14): where the
/// manipulability h = sqrt(det(JJᵀ)) is below `h0` the inverse is the damped least-squares one
/// with α = α₀(1 − h/h₀); elsewhere the exact pseudo-inverse. α is continuous at h = h₀.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AutomaticDamping {
    pub h0: f64,
    pub alpha0: f64,
}

impl AutomaticDamping {
    /// `J⁺` (h ≥ h₀) or `Jᵀ(JJᵀ + αI)⁻¹` (h < h₀), and h, all from the real part of J. On jets
    /// α enters as a constant: h = σ₁|σ₂| is not differentiable where J loses rank, and α̇ would
    /// make the jets jump there and at h = h₀; without it the result is continuous in J
    /// everywhere, and its jets are exact outside the region. `None` only if the matrix to
    /// invert is singular (h₀ = 0 or α₀ = 0 at an exact singularity) or not finite.
    pub fn inverse<T: Scalar, const N: usize>(&self, jac: &SMatrix<T, 2, N>) -> Option<(SMatrix<T, N, 2>, f64)> {
        let h = manipulability(&jac.map(|x| x.re()));
        if h >= self.h0 {
            pseudo_inverse(jac).map(|p| (p, h))
        } else {
            damped_least_squares(jac, T::from(automatic_damping(h, self.alpha0, self.h0))).map(|p| (p, h))
        }
    }
}

/// Gradient-projection term (2.3.10): `N ξ`.
pub fn project<T: Scalar, const N: usize>(projector: &SMatrix<T, N, N>, xi: &SVector<T, N>) -> SVector<T, N> {
    projector * xi
}

/// Unit null vector of a 2×3 matrix: the normalised cross product of its rows. `reference`
/// fixes the sign (the result has a non-negative dot product with it), to keep it continuous
/// along a run; `None` at a singularity.
pub fn null_vector_2x3<T: Scalar>(jac: &SMatrix<T, 2, 3>, reference: Option<&Vector3<f64>>) -> Option<Vector3<T>> {
    let a = Vector3::new(jac[(0, 0)], jac[(0, 1)], jac[(0, 2)]);
    let b = Vector3::new(jac[(1, 0)], jac[(1, 1)], jac[(1, 2)]);
    let n = a.cross(&b);
    let norm = n.norm();
    if norm.re() <= 1e-300 {
        return None;
    }
    let mut n = n / norm;
    if let Some(r) = reference {
        let dot = n[0].re() * r[0] + n[1].re() * r[1] + n[2].re() * r[2];
        if dot < 0.0 {
            n = -n;
        }
    }
    Some(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2x3;
    use num_dual::Dual64;

    fn sample() -> Matrix2x3<f64> {
        Matrix2x3::new(-0.3, 0.8, 1.1, 1.7, -0.2, 0.4)
    }

    #[test]
    fn pseudo_inverse_properties() {
        let j = sample();
        let p = pseudo_inverse(&j).unwrap();
        assert!((j * p - nalgebra::Matrix2::identity()).norm() < 1e-12);
        let n = null_space_projector(&j, &p);
        assert!((j * n).norm() < 1e-12);
        assert!((n * n - n).norm() < 1e-12);
        assert!((n - n.transpose()).norm() < 1e-12);
        let v = null_vector_2x3(&j, None).unwrap();
        assert!((n - v * v.transpose()).norm() < 1e-12);
        let w = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 2.0, 3.0));
        let pw = weighted_pseudo_inverse(&j, &w).unwrap();
        assert!((j * pw - nalgebra::Matrix2::identity()).norm() < 1e-12);
        let d = damped_least_squares(&j, 0.0).unwrap();
        assert!((d - p).norm() < 1e-12);
        assert!(manipulability(&j) > 0.0);
        assert_eq!(automatic_damping(0.6f64, 0.25, 0.5), 0.0);
        assert!((automatic_damping(0.25f64, 0.25, 0.5) - 0.125).abs() < 1e-15);
    }

    #[test]
    fn automatic_damping_outside_and_inside_the_region() {
        let damping = AutomaticDamping { h0: 0.1, alpha0: 0.04 };
        // Outside: exactly the pseudo-inverse.
        let j = sample();
        let (p, h) = damping.inverse(&j).unwrap();
        assert_eq!(p, pseudo_inverse(&j).unwrap());
        assert!((h - (j * j.transpose()).determinant().sqrt()).abs() < 1e-15);
        // A stretched planar arm (rows −Σ sin, Σ cos of the absolute angles, all 0): rank 1.
        let stretched = Matrix2x3::new(0.0, 0.0, 0.0, 3.0, 2.0, 1.0);
        assert!(pseudo_inverse(&stretched).is_none());
        let (d, h) = damping.inverse(&stretched).unwrap();
        assert_eq!(h, 0.0);
        assert_eq!(d, damped_least_squares(&stretched, 0.04).unwrap());
        assert!(d.iter().all(|x: &f64| x.is_finite()));
        // Near it, the pseudo-inverse grows as 1/σ_min, the damped one stays bounded
        // (by 1/(2√α) along the weak direction).
        let near = Matrix2x3::new(-1e-6, -1e-6, -1e-6, 3.0, 2.0, 1.0);
        let (d, h) = damping.inverse(&near).unwrap();
        assert!(h < 1e-5);
        assert!(pseudo_inverse(&near).unwrap().norm() > 1e5);
        assert!(d.norm() < 1.0, "{d}");
        // Continuous at the boundary h = h₀: α → 0.
        let scale = |s: f64| Matrix2x3::new(-0.1 * s, 0.05 * s, 0.02 * s, 3.0, 2.0, 1.0);
        let boundary = {
            // h is linear in s for this family: h(s) = s · h(1).
            let h1 = manipulability(&scale(1.0));
            0.1 / h1
        };
        let (inside, hi) = damping.inverse(&scale(boundary * (1.0 - 1e-9))).unwrap();
        let (outside, ho) = damping.inverse(&scale(boundary * (1.0 + 1e-9))).unwrap();
        assert!(hi < 0.1 && ho >= 0.1);
        assert!((inside - outside).norm() < 1e-6 * outside.norm(), "{inside} vs {outside}");
    }

    #[test]
    fn pseudo_inverse_on_duals_is_differentiable() {
        // d/ds of J⁺(J0 + s J1) at s = 0 against a central difference.
        let j0 = sample();
        let j1 = Matrix2x3::new(0.2, -0.1, 0.3, 0.05, 0.4, -0.6);
        let jd = j0.map(Dual64::from) + j1.map(|x| Dual64::new(0.0, x));
        let pd = pseudo_inverse(&jd).unwrap();
        let h = 1e-6;
        let fd = (pseudo_inverse(&(j0 + j1 * h)).unwrap() - pseudo_inverse(&(j0 - j1 * h)).unwrap()) / (2.0 * h);
        assert!((pd.map(|x| x.eps) - fd).norm() < 1e-8);
    }
}
