//! Forward kinematics of the planar arm: points on links, Jacobians and their rates.
use crate::math::portable;
use super::ArmParams;
use crate::math::Scalar;
use nalgebra::{Matrix2xX, SMatrix, SVector, Vector2};

/// Absolute link angles θ_i = q_1 + … + q_i.
pub fn absolute_angles<T: Scalar, const N: usize>(q: &SVector<T, N>) -> SVector<T, N> {
    let mut theta = *q;
    for i in 1..N {
        theta[i] = theta[i - 1] + q[i];
    }
    theta
}

/// Unit vectors along each link, (cos θ_i, sin θ_i).
pub(crate) fn directions<T: Scalar, const N: usize>(q: &SVector<T, N>) -> [Vector2<T>; N] {
    let theta = absolute_angles(q);
    std::array::from_fn(|i| {
        let (sin, cos) = portable::sin_cos(theta[i]);
        Vector2::new(cos, sin)
    })
}

/// `v k` for a constant k: two products by an f64, which on a jet scale each part (a product
/// by `c::<T>(k)` would multiply the zero parts too, for the same values).
#[inline]
pub(crate) fn scaled<T: Scalar>(v: &Vector2<T>, k: f64) -> Vector2<T> {
    Vector2::new(v.x * k, v.y * k)
}

/// One configuration q of the arm, as its link directions: their sines and cosines dominate
/// the cost of every kinematic quantity, so a caller that needs several of them at the same q
/// computes them once here. Each method does the same operations as the free function of the
/// same name (which builds a `Pose` for one use), so the results are the same to the bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<T: Scalar, const N: usize> {
    /// (cos θ_i, sin θ_i), θ_i = q_1 + … + q_i.
    pub directions: [Vector2<T>; N],
}

impl<T: Scalar, const N: usize> Pose<T, N> {
    pub fn new(q: &SVector<T, N>) -> Self {
        Self { directions: directions(q) }
    }

    /// Position of the point at distance `s` along link `link` (0-based).
    pub fn point(&self, arm: &ArmParams<N>, link: usize, s: f64) -> Vector2<T> {
        let e = &self.directions;
        let mut p = Vector2::zeros();
        for j in 0..link {
            p += scaled(&e[j], arm.length[j]);
        }
        p + scaled(&e[link], s)
    }

    /// Jacobian ∂p/∂q of the point at distance `s` along link `link`.
    pub fn point_jacobian(&self, arm: &ArmParams<N>, link: usize, s: f64) -> SMatrix<T, 2, N> {
        let e = &self.directions;
        let mut jac = SMatrix::<T, 2, N>::zeros();
        // Column k collects the perpendicular of every segment from joint k to the point.
        let mut column = scaled(&Vector2::new(-e[link].y, e[link].x), s);
        for k in (0..=link).rev() {
            if k < link {
                column += scaled(&Vector2::new(-e[k].y, e[k].x), arm.length[k]);
            }
            jac.set_column(k, &column);
        }
        jac
    }

    /// The velocity-product acceleration J̇ q̇ of the point at distance `s` along link `link`,
    /// from the absolute link rates `omega` (of [`absolute_angles`] of q̇).
    pub fn point_bias_acceleration(&self, arm: &ArmParams<N>, omega: &SVector<T, N>, link: usize, s: f64) -> Vector2<T> {
        let e = &self.directions;
        let mut a = -e[link] * (omega[link] * omega[link] * s);
        for j in 0..link {
            a -= e[j] * (omega[j] * omega[j] * arm.length[j]);
        }
        a
    }

    /// Tip position Λ(q).
    pub fn tip(&self, arm: &ArmParams<N>) -> Vector2<T> {
        self.point(arm, N - 1, arm.length[N - 1])
    }

    /// Tip Jacobian J(q) = ∂Λ/∂q (2×N).
    pub fn jacobian(&self, arm: &ArmParams<N>) -> SMatrix<T, 2, N> {
        self.point_jacobian(arm, N - 1, arm.length[N - 1])
    }

    /// J̇(q, q̇) (2×N): column k is Σ_{j≥k} l_j ω_j (−cos θ_j, −sin θ_j), ω_j the absolute rate.
    pub fn jacobian_rate(&self, arm: &ArmParams<N>, dq: &SVector<T, N>) -> SMatrix<T, 2, N> {
        let e = &self.directions;
        let omega = absolute_angles(dq);
        let mut jac = SMatrix::<T, 2, N>::zeros();
        let mut column = Vector2::zeros();
        for k in (0..N).rev() {
            column -= e[k] * (omega[k] * arm.length[k]);
            jac.set_column(k, &column);
        }
        jac
    }

    /// J̇ q̇ at the tip.
    pub fn tip_bias_acceleration(&self, arm: &ArmParams<N>, dq: &SVector<T, N>) -> Vector2<T> {
        self.point_bias_acceleration(arm, &absolute_angles(dq), N - 1, arm.length[N - 1])
    }
}

/// Position of the point at distance `s` along link `link` (0-based).
pub fn point<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>, link: usize, s: f64) -> Vector2<T> {
    Pose::new(q).point(arm, link, s)
}

/// Jacobian ∂p/∂q of the point at distance `s` along link `link`.
pub fn point_jacobian<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>, link: usize, s: f64) -> SMatrix<T, 2, N> {
    Pose::new(q).point_jacobian(arm, link, s)
}

/// The velocity-product acceleration J̇ q̇ of the point at distance `s` along link `link`.
pub fn point_bias_acceleration<T: Scalar, const N: usize>(
    arm: &ArmParams<N>,
    q: &SVector<T, N>,
    dq: &SVector<T, N>,
    link: usize,
    s: f64,
) -> Vector2<T> {
    Pose::new(q).point_bias_acceleration(arm, &absolute_angles(dq), link, s)
}

/// Tip position Λ(q).
pub fn tip<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> Vector2<T> {
    Pose::new(q).tip(arm)
}

/// Tip Jacobian J(q) = ∂Λ/∂q (2×N).
pub fn jacobian<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>) -> SMatrix<T, 2, N> {
    Pose::new(q).jacobian(arm)
}

/// J̇(q, q̇) (2×N): column k is Σ_{j≥k} l_j ω_j (−cos θ_j, −sin θ_j), ω_j the absolute rate.
pub fn jacobian_rate<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>, dq: &SVector<T, N>) -> SMatrix<T, 2, N> {
    Pose::new(q).jacobian_rate(arm, dq)
}

/// J̇ q̇ at the tip.
pub fn tip_bias_acceleration<T: Scalar, const N: usize>(arm: &ArmParams<N>, q: &SVector<T, N>, dq: &SVector<T, N>) -> Vector2<T> {
    Pose::new(q).tip_bias_acceleration(arm, dq)
}

/// Positions of the joints and the tip (N+1 points, the base first), for drawing the arm.
pub fn joint_positions<const N: usize>(arm: &ArmParams<N>, q: &SVector<f64, N>) -> Matrix2xX<f64> {
    let mut points = Matrix2xX::zeros(N + 1);
    for i in 0..N {
        let p = point(arm, q, i, arm.length[i]);
        points.set_column(i + 1, &p);
    }
    points
}
