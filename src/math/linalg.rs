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
//! - the unit null vector of a 2×3 Jacobian (r = 1 in the plane), `±(J₁ × J₂)/‖J₁ × J₂‖`, and an
//!   orthonormal null-space basis of any M×N Jacobian that follows a reference basis
//!   ([`null_space_rows`], rows, Cholesky of `R N Rᵀ`);
//! - the same for a 2×n Jacobian as a fixed-size, allocation-free padded N×N matrix P
//!   (columns 0..n−2), `PPᵀ = I − J⁺J`, by Gram–Schmidt on the columns of `N R` for a reference
//!   basis R, also for a damped projector `I − J*J` near singularities ([`null_space_basis`],
//!   [`projector_basis`]; used by the chapter-6 law on jets);
//! - eigenvalues of a small symmetric matrix by cyclic Jacobi rotations, differentiable on jets
//!   (for the smallest singular value of a tall matrix, [`symmetric_eigenvalues`]);
//! - the square root of a symmetric positive semi-definite matrix.
use super::{Scalar, c};
use nalgebra::{SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// `J⁺ = Jᵀ(JJᵀ)⁻¹`; `None` when JJᵀ is singular (J loses rank).
pub fn pseudo_inverse<T: Scalar, const M: usize, const N: usize>(jac: &SMatrix<T, M, N>) -> Option<SMatrix<T, N, M>> {
    let jt = jac.transpose();
    (jac * jt).try_inverse().map(|inv| jt * inv)
}

/// The solution of `A x = b` for a symmetric positive definite A by its Cholesky factor,
/// fixed size, on any scalar: `None` unless every pivot's real part is > 0 (nalgebra's test).
/// Written out for the small systems of the laws (inertia matrices, damped least squares),
/// where nalgebra's general factorisation and solve cost several times the arithmetic.
pub fn cholesky_solve<T: Scalar, const N: usize>(a: &SMatrix<T, N, N>, b: &SVector<T, N>) -> Option<SVector<T, N>> {
    let (l, inverse_diagonal) = cholesky_factor(a, N)?;
    Some(cholesky_solve_factored(&l, &inverse_diagonal, b))
}

/// `A x = b` by the factor of [`cholesky_factor`] (for several right-hand sides).
pub fn cholesky_solve_factored<T: Scalar, const N: usize>(l: &SMatrix<T, N, N>, inverse_diagonal: &SVector<T, N>, b: &SVector<T, N>) -> SVector<T, N> {
    // L y = b, then Lᵀ x = y.
    let mut x = *b;
    forward_substitute(l, inverse_diagonal, &mut x, 0, N);
    for i in (0..N).rev() {
        let mut sum = x[i];
        for k in i + 1..N {
            sum -= l[(k, i)] * x[k];
        }
        x[i] = sum * inverse_diagonal[i];
    }
    x
}

/// The Cholesky factor L (lower triangle) of the leading `size`×`size` block of a symmetric
/// positive definite matrix, of which only the lower triangle is read, and the reciprocals of
/// L's diagonal; `None` unless every pivot's real part is > 0.
pub fn cholesky_factor<T: Scalar, const N: usize>(a: &SMatrix<T, N, N>, size: usize) -> Option<(SMatrix<T, N, N>, SVector<T, N>)> {
    let mut l = SMatrix::<T, N, N>::zeros();
    let mut inverse_diagonal = SVector::<T, N>::zeros();
    for j in 0..size {
        let mut pivot = a[(j, j)];
        for k in 0..j {
            pivot -= l[(j, k)] * l[(j, k)];
        }
        if !(pivot.re() > 0.0) {
            return None;
        }
        let root = pivot.sqrt();
        let inverse = T::one() / root;
        l[(j, j)] = root;
        inverse_diagonal[j] = inverse;
        for i in j + 1..size {
            let mut sum = a[(i, j)];
            for k in 0..j {
                sum -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = sum * inverse;
        }
    }
    Some((l, inverse_diagonal))
}

/// `L y = x` for y, in place on the leading `size` entries of column `column` of x, with L and
/// the reciprocals of its diagonal from [`cholesky_factor`].
fn forward_substitute<T: Scalar, const N: usize, const C: usize>(
    l: &SMatrix<T, N, N>,
    inverse_diagonal: &SVector<T, N>,
    x: &mut SMatrix<T, N, C>,
    column: usize,
    size: usize,
) {
    for i in 0..size {
        let mut sum = x[(i, column)];
        for k in 0..i {
            sum -= l[(i, k)] * x[(k, column)];
        }
        x[(i, column)] = sum * inverse_diagonal[i];
    }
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

/// The determinant of a small square matrix on any scalar (jets: its exact derivatives), for
/// any fixed size without nalgebra's dimension bounds: nalgebra's own closed forms for 1 to 3
/// (the same operations, so the same bits), and Gaussian elimination with partial pivoting
/// beyond (pivots chosen on the real parts, so on jets the choice is frozen and the result
/// stays differentiable).
pub fn determinant<T: Scalar, const M: usize>(m: &SMatrix<T, M, M>) -> T {
    match M {
        0 => T::one(),
        1 => m[(0, 0)],
        2 => m[(0, 0)] * m[(1, 1)] - m[(1, 0)] * m[(0, 1)],
        3 => {
            let minor_m12_m23 = m[(1, 1)] * m[(2, 2)] - m[(2, 1)] * m[(1, 2)];
            let minor_m11_m23 = m[(1, 0)] * m[(2, 2)] - m[(2, 0)] * m[(1, 2)];
            let minor_m11_m22 = m[(1, 0)] * m[(2, 1)] - m[(2, 0)] * m[(1, 1)];
            m[(0, 0)] * minor_m12_m23 - m[(0, 1)] * minor_m11_m23 + m[(0, 2)] * minor_m11_m22
        }
        _ => {
            let mut a = *m;
            let mut det = T::one();
            for k in 0..M {
                let pivot = (k..M).max_by(|&i, &j| a[(i, k)].re().abs().total_cmp(&a[(j, k)].re().abs())).unwrap_or(k);
                if a[(pivot, k)].re() == 0.0 {
                    return T::zero();
                }
                if pivot != k {
                    a.swap_rows(pivot, k);
                    det = -det;
                }
                det *= a[(k, k)];
                for i in k + 1..M {
                    let factor = a[(i, k)] / a[(k, k)];
                    for j in k..M {
                        let update = factor * a[(k, j)];
                        a[(i, j)] -= update;
                    }
                }
            }
            det
        }
    }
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
    pub fn inverse<T: Scalar, const M: usize, const N: usize>(&self, jac: &SMatrix<T, M, N>) -> Option<(SMatrix<T, N, M>, f64)> {
        // J Jᵀ once for h and the inverse: its real part is the product of J's real part (the
        // same operations), so h is `manipulability(J.re)` and the inverses those of
        // `pseudo_inverse` and `damped_least_squares`.
        let jt = jac.transpose();
        let mut jjt = jac * jt;
        let det = determinant(&jjt.map(|x| x.re()));
        let h = if det > 0.0 { det.sqrt() } else { 0.0 };
        if h < self.h0 {
            jjt += SMatrix::<T, M, M>::identity() * T::from(automatic_damping(h, self.alpha0, self.h0));
        }
        jjt.try_inverse().map(|inv| (jt * inv, h))
    }
}

/// [`AutomaticDamping`] relative to an arm's reach R, for a task of dimension M: the singular
/// region is `h^(1/M) < h0·R` (the geometric mean of J's singular values below a fraction of the
/// reach, i.e. `h < (h0·R)^M`) and the damping at the singular point `alpha0·R²` (it is added to
/// JJᵀ, whose entries are lengths squared). So one default serves arms of any size and a task in
/// the plane or in space; for the thesis arm (R = 3 m, M = 2) h0 = 1/3 is the region h < 1 m².
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RelativeDamping {
    pub h0: f64,
    pub alpha0: f64,
}

impl RelativeDamping {
    /// The absolute region and damping for an arm of reach `reach` (m) and a task of `m` dimensions.
    pub fn for_reach(&self, reach: f64, m: usize) -> AutomaticDamping {
        AutomaticDamping { h0: (self.h0 * reach).powi(m as i32), alpha0: self.alpha0 * reach * reach }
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

/// An orthonormal basis of the range of a rank-`rank` projector, padded to N×N: columns
/// `0..rank` hold the basis, the others are zero (const generics cannot spell N − 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Basis<T: Scalar, const N: usize> {
    pub basis: SMatrix<T, N, N>,
    pub rank: usize,
    /// The smallest Gram–Schmidt pivot ‖(I − Σ p pᵀ) N r_j‖ of the reference columns, in
    /// [0, 1]: 1 when the reference spans the range, small when the reference is out of date
    /// (then some columns came from the coordinate axes instead, and the basis may jump).
    /// 1 without a reference.
    pub conditioning: f64,
}

/// Below this Gram–Schmidt pivot a reference column is useless: the coordinate axes take over.
const USELESS_PIVOT: f64 = 1e-6;

/// Orthonormal basis of the range of a (nearly) symmetric projector `projector` of rank `rank`
/// (e.g. `N = I − J⁺J`, rank n − m), by Gram–Schmidt (two passes, "twice is enough") on the
/// columns of `projector · R`.
///
/// - With a reference R (N×N, columns `0..rank` orthonormal, typically the previous basis):
///   P is a smooth function of the projector for this fixed R, and column j stays on the side
///   of r_j (its dot product with r_j is positive), so signs and ordering continue along a
///   run. If R is the range itself, P = R.
/// - Without one, or for a reference column nearly orthogonal to what is left of the range:
///   the coordinate axis e_k with the largest residual is taken (pivoting decided on the real
///   parts, so on jets the choice is frozen and the result stays differentiable), its sign
///   chosen against the reference column if there is one.
///
/// Every operation is a smooth function of the entries, so on dual numbers the derivative of
/// the basis is exact.
pub fn projector_basis<T: Scalar, const N: usize>(
    projector: &SMatrix<T, N, N>,
    rank: usize,
    reference: Option<&SMatrix<f64, N, N>>,
) -> Basis<T, N> {
    let rank = rank.min(N);
    let mut basis = SMatrix::<T, N, N>::zeros();
    let mut conditioning: f64 = 1.0;
    let mut used_axis = [false; N];
    let orthogonalize = |basis: &SMatrix<T, N, N>, count: usize, mut v: SVector<T, N>| {
        for _pass in 0..2 {
            for i in 0..count {
                let p = basis.column(i);
                let dot = p.dot(&v);
                v -= p * dot;
            }
        }
        v
    };
    for j in 0..rank {
        let mut candidate = None;
        if let Some(r) = reference {
            let rj = SVector::<T, N>::from_fn(|i, _| T::from(r[(i, j)]));
            let v = orthogonalize(&basis, j, projector * rj);
            let norm = v.norm();
            conditioning = conditioning.min(norm.re());
            if norm.re() > USELESS_PIVOT {
                candidate = Some(v / norm);
            }
        }
        let column = match candidate {
            Some(c) => c,
            None => {
                // The coordinate axis with the largest residual in the range.
                let mut best: Option<(usize, SVector<T, N>, f64)> = None;
                for k in (0..N).filter(|&k| !used_axis[k]) {
                    let v = orthogonalize(&basis, j, projector.column(k).into_owned());
                    let norm = v.norm().re();
                    if best.as_ref().is_none_or(|b| norm > b.2) {
                        best = Some((k, v, norm));
                    }
                }
                let Some((k, v, norm)) = best else { break };
                used_axis[k] = true;
                if norm <= 0.0 {
                    break;
                }
                let mut c = v / v.norm();
                if let Some(r) = reference {
                    let dot: f64 = (0..N).map(|i| c[i].re() * r[(i, j)]).sum();
                    if dot < 0.0 {
                        c = -c;
                    }
                }
                c
            }
        };
        basis.set_column(j, &column);
    }
    Basis { basis, rank, conditioning }
}

/// Orthonormal basis P (first n − 2 columns of the padded result) of the null space of a
/// full-rank 2×n Jacobian: `JP = 0`, `PᵀP = I`, `PPᵀ = I − J⁺J`. `reference` as in
/// [`projector_basis`]; `None` if JJᵀ is singular.
pub fn null_space_basis<T: Scalar, const N: usize>(jac: &SMatrix<T, 2, N>, reference: Option<&SMatrix<f64, N, N>>) -> Option<Basis<T, N>> {
    let pinv = pseudo_inverse(jac)?;
    Some(projector_basis(&null_space_projector(jac, &pinv), N.saturating_sub(2), reference))
}

/// The same basis as an N×R matrix, R = N − 2 checked at compile time.
pub fn null_space_basis_fixed<T: Scalar, const N: usize, const R: usize>(
    jac: &SMatrix<T, 2, N>,
    reference: Option<&SMatrix<f64, N, R>>,
) -> Option<SMatrix<T, N, R>> {
    const { assert!(R + 2 == N, "a 2×N Jacobian has a null space of dimension N − 2") };
    let padded = reference.map(|r| SMatrix::<f64, N, N>::from_fn(|i, j| if j < R { r[(i, j)] } else { 0.0 }));
    let basis = null_space_basis(jac, padded.as_ref())?;
    Some(basis.basis.fixed_columns::<R>(0).into_owned())
}

/// Eigenvalues of the symmetric leading `size`×`size` block of `m` (entries `0..size` of the
/// result, unsorted; the rest 0), by cyclic Jacobi rotations. Each rotation is a smooth function
/// of the entries (the tangent `t = a_pq / (d + sgn(d)√(d² + a_pq²))`, d = (a_qq − a_pp)/2, is
/// applied even when a_pq vanishes, so that the jet parts of the off-diagonal are annihilated
/// too), so on dual numbers the iteration converges to the exact derivatives of simple
/// eigenvalues.
pub fn symmetric_eigenvalues<T: Scalar, const N: usize>(m: &SMatrix<T, N, N>, size: usize) -> SVector<T, N> {
    let size = size.min(N);
    let mut a = *m;
    let scale: f64 = (0..size).flat_map(|i| (0..size).map(move |j| (i, j))).map(|(i, j)| a[(i, j)].re().abs()).fold(0.0, f64::max);
    for sweep in 0..30 {
        let off: f64 = (0..size).flat_map(|i| (0..i).map(move |j| (i, j))).map(|(i, j)| a[(i, j)].re().powi(2)).sum();
        // The real part converges quadratically; two more sweeps settle the jet parts.
        if sweep > 0 && off.sqrt() <= 1e-300 + 1e-17 * scale {
            for _ in 0..2 {
                jacobi_sweep(&mut a, size);
            }
            break;
        }
        jacobi_sweep(&mut a, size);
    }
    SVector::from_fn(|i, _| if i < size { a[(i, i)] } else { T::zero() })
}

fn jacobi_sweep<T: Scalar, const N: usize>(a: &mut SMatrix<T, N, N>, size: usize) {
    for p in 0..size {
        for q in p + 1..size {
            let apq = a[(p, q)];
            let d = (a[(q, q)] - a[(p, p)]) * T::from(0.5);
            if apq.re() == 0.0 && d.re() == 0.0 {
                // A degenerate pair: its eigenvalues are not differentiable anyway.
                continue;
            }
            let root = (d * d + apq * apq).sqrt();
            let t = if d.re() >= 0.0 { apq / (d + root) } else { apq / (d - root) };
            let cos = T::one() / (T::one() + t * t).sqrt();
            let sin = t * cos;
            // A ← Gᵀ A G with the rotation G in the (p, q) plane, on the leading block.
            rotate_columns(a, p, q, cos, sin, size);
            rotate_rows(a, p, q, cos, sin, size);
        }
    }
}

/// Orthonormal rows spanning the null space of an M×N Jacobian of full row rank, continued from
/// `reference` (its rows 0..`rank`, rank = N − M, near the wanted ones; the result is in the
/// same rows of an N×N matrix, the others zero): `L⁻¹ R N` with `N = I − J⁺J` the null-space
/// projector and `L Lᵀ = R N Rᵀ` (Cholesky), i.e. the projection of the reference
/// rows onto the null space, orthonormalised in order (Gram–Schmidt). A smooth function of J
/// while `R N Rᵀ` stays positive definite; for r = 1 it is the unit null vector with the sign of
/// the reference. Given the previous result as reference it returns it unchanged at the same J,
/// which keeps the basis continuous along a run. `None` if J loses rank or the reference is
/// orthogonal to the null space.
/// Fixed-size and allocation-free: R N is formed as `R − (R Jᵀ)(J Jᵀ)⁻¹ J`, which needs neither
/// J⁺ nor the N×N projector; the Gram matrix is factored and solved on its rank×rank block
/// by the Cholesky factorisation of [`cholesky_solve`].
pub fn null_space_rows<T: Scalar, const M: usize, const N: usize>(
    jac: &SMatrix<T, M, N>,
    reference: &SMatrix<f64, N, N>,
    rank: usize,
) -> Option<SMatrix<T, N, N>> {
    let rank = rank.min(N);
    let jt = jac.transpose();
    let inverse = (jac * jt).try_inverse()?;
    let mut rows = SMatrix::<T, N, N>::zeros();
    for i in 0..rank {
        let row = SMatrix::<T, 1, N>::from_fn(|_, k| c::<T>(reference[(i, k)]));
        let projected = row - row * jt * inverse * jac;
        rows.set_row(i, &projected);
    }
    // The Gram matrix R N Rᵀ (its lower triangle), its Cholesky factor L, and L⁻¹ (R N)
    // column by column.
    let mut gram = SMatrix::<T, N, N>::zeros();
    for j in 0..rank {
        for i in j..rank {
            gram[(i, j)] = rows.row(i).dot(&rows.row(j));
        }
    }
    let (lower, inverse_diagonal) = cholesky_factor(&gram, rank)?;
    for column in 0..N {
        forward_substitute(&lower, &inverse_diagonal, &mut rows, column, rank);
    }
    Some(rows)
}

/// An orthonormal basis (rows) of the null space of an M×N Jacobian: the eigenvectors of the
/// projector `I − J⁺J` with eigenvalue 1, each signed so that its largest entry is positive.
/// A deterministic start for [`null_space_rows`], in its rows 0..N − M (the others zero); `None`
/// if J loses rank.
pub fn initial_null_space_rows<const M: usize, const N: usize>(jac: &SMatrix<f64, M, N>) -> Option<SMatrix<f64, N, N>> {
    let pinv = pseudo_inverse(jac)?;
    let (eigenvalues, eigenvectors) = symmetric_eigen(&null_space_projector(jac, &pinv))?;
    let mut columns: Vec<usize> = (0..N).filter(|&k| eigenvalues[k] > 0.5).collect();
    columns.sort_by(|&a, &b| eigenvalues[b].total_cmp(&eigenvalues[a]).then(a.cmp(&b)));
    if columns.len() != N - M {
        return None;
    }
    Some(SMatrix::<f64, N, N>::from_fn(|row, k| {
        let Some(&column) = columns.get(row) else { return 0.0 };
        let v = eigenvectors.column(column);
        let largest = v.iter().copied().fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
        v[k] * largest.signum()
    }))
}

/// Jacobi sweeps allowed to the decompositions below. Cyclic Jacobi converges quadratically
/// (a few sweeps for N ≤ 10); the cap only bounds the work for input that never settles, which
/// is then an error instead of a hang (a fuzzed NaN J_a once hung nalgebra's SVD).
const JACOBI_SWEEPS: usize = 60;

/// The largest |entry| of a finite matrix (None if an entry is not finite): the decompositions
/// work on the matrix divided by it, so that squares of huge entries do not overflow.
fn finite_scale<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Option<f64> {
    m.iter().try_fold(0.0f64, |scale, x| x.is_finite().then(|| scale.max(x.abs())))
}

/// The smallest and largest singular values of a matrix (of its min(M, N) singular values);
/// `None` if an entry is not finite or the iteration does not settle. One-sided Jacobi
/// (Hestenes) on the columns of the taller of m and mᵀ: fixed size and allocation-free, and accurate to rounding relative
/// to each singular value, small ones included.
pub fn singular_value_range<const M: usize, const N: usize>(m: &SMatrix<f64, M, N>) -> Option<(f64, f64)> {
    if M < N {
        // Orthogonalise the shorter side: N > M columns in M dimensions never all settle.
        return singular_value_range(&m.transpose());
    }
    let scale = finite_scale(m)?;
    if scale == 0.0 || M.min(N) == 0 {
        return Some((0.0, 0.0));
    }
    let mut a = m / scale;
    // Columns count as orthogonal within the rounding of their dot product (below it a
    // rotation no longer lowers the cosine; LAPACK's one-sided Jacobi takes √M ε).
    let tolerance = 2.0 * M.max(2) as f64 * f64::EPSILON;
    let settled = cyclic_sweeps(N, |p, q| {
        let (alpha, beta) = (a.column(p).norm_squared(), a.column(q).norm_squared());
        let gamma = a.column(p).dot(&a.column(q));
        if gamma == 0.0 || gamma.abs() <= tolerance * (alpha * beta).sqrt() {
            return false;
        }
        let (cos, sin) = jacobi_rotation(alpha, beta, gamma);
        rotate_columns(&mut a, p, q, cos, sin, M);
        true
    });
    if !settled {
        return None;
    }
    // The column norms are the singular values (M ≥ N).
    let mut values: [f64; N] = std::array::from_fn(|j| a.column(j).norm());
    values.sort_by(|x, y| y.total_cmp(x));
    Some((values[N - 1] * scale, values[0] * scale))
}

/// Cyclic Jacobi sweeps over the pairs p < q of 0..n, each handed to `rotate` (which says
/// whether it rotated), until a sweep rotates none: `false` if [`JACOBI_SWEEPS`] do not settle.
fn cyclic_sweeps(n: usize, mut rotate: impl FnMut(usize, usize) -> bool) -> bool {
    for _sweep in 0..JACOBI_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                rotated |= rotate(p, q);
            }
        }
        if !rotated {
            return true;
        }
    }
    false
}

/// Columns p, q of `m` ← (c·col_p − s·col_q, s·col_p + c·col_q) in rows 0..`rows`: `m G` for
/// the plane rotation G.
#[inline]
fn rotate_columns<T: Scalar, const R: usize, const C: usize>(m: &mut SMatrix<T, R, C>, p: usize, q: usize, cos: T, sin: T, rows: usize) {
    for k in 0..rows {
        let (x, y) = (m[(k, p)], m[(k, q)]);
        m[(k, p)] = x * cos - y * sin;
        m[(k, q)] = x * sin + y * cos;
    }
}

/// Rows p, q of `m` rotated as [`rotate_columns`] rotates columns, in columns 0..`columns`: `Gᵀ m`.
#[inline]
fn rotate_rows<T: Scalar, const R: usize, const C: usize>(m: &mut SMatrix<T, R, C>, p: usize, q: usize, cos: T, sin: T, columns: usize) {
    for k in 0..columns {
        let (x, y) = (m[(p, k)], m[(q, k)]);
        m[(p, k)] = x * cos - y * sin;
        m[(q, k)] = x * sin + y * cos;
    }
}

/// The rotation (cos, sin) that zeroes the off-diagonal entry `gamma` of the symmetric 2×2
/// matrix [[alpha, gamma], [gamma, beta]] (applied as x' = c x − s y, y' = s x + c y).
#[inline]
fn jacobi_rotation(alpha: f64, beta: f64, gamma: f64) -> (f64, f64) {
    let zeta = (beta - alpha) / (2.0 * gamma);
    // t = sgn(ζ)/(|ζ| + √(1 + ζ²)), the smaller root; 1/(2ζ) where ζ² would overflow.
    let t = if zeta.abs() > 1e150 { 0.5 / zeta } else { zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt()) };
    let cos = 1.0 / (1.0 + t * t).sqrt();
    (cos, cos * t)
}

/// Eigenvalues and orthonormal eigenvectors (columns) of a symmetric matrix (its symmetric
/// part) by cyclic Jacobi rotations, fixed size and allocation-free; `None` if an entry is not
/// finite or the iteration does not settle.
pub fn symmetric_eigen<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<(SVector<f64, N>, SMatrix<f64, N, N>)> {
    let scale = finite_scale(m)?;
    let mut vectors = SMatrix::<f64, N, N>::identity();
    if scale == 0.0 {
        return Some((SVector::zeros(), vectors));
    }
    let mut a = (m / scale + m.transpose() / scale) * 0.5;
    // An off-diagonal entry is negligible within the rounding of its diagonal pair or, the
    // matrix being scaled to entries ≤ 1, of the whole (semi-definite matrices have zero pairs).
    let tolerance = 2.0 * N.max(2) as f64 * f64::EPSILON;
    let settled = cyclic_sweeps(N, |p, q| {
        let gamma = a[(p, q)];
        if gamma.abs() <= tolerance * ((a[(p, p)] * a[(q, q)]).abs().sqrt() + f64::EPSILON) {
            return false;
        }
        let (cos, sin) = jacobi_rotation(a[(p, p)], a[(q, q)], gamma);
        // A ← Gᵀ A G and V ← V G with G the rotation in the (p, q) plane.
        rotate_columns(&mut a, p, q, cos, sin, N);
        rotate_rows(&mut a, p, q, cos, sin, N);
        a[(p, q)] = 0.0;
        a[(q, p)] = 0.0;
        rotate_columns(&mut vectors, p, q, cos, sin, N);
        true
    });
    settled.then(|| (SVector::from_fn(|i, _| a[(i, i)] * scale), vectors))
}

/// The symmetric positive semi-definite square root of a symmetric matrix (negative eigenvalues,
/// from round-off, are taken as 0); `None` if an entry is not finite or the decomposition does
/// not settle.
pub fn symmetric_sqrt<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let (values, vectors) = symmetric_eigen(m)?;
    let root = values.map(|l| l.max(0.0).sqrt());
    // V diag(√λ) Vᵀ, each entry once for both halves so that the result is exactly symmetric.
    let mut result = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        for k in i..N {
            let entry: f64 = (0..N).map(|j| vectors[(i, j)] * root[j] * vectors[(k, j)]).sum();
            result[(i, k)] = entry;
            result[(k, i)] = entry;
        }
    }
    Some(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2x3;
    use num_dual::{Dual2_64, Dual64};

    fn sample() -> Matrix2x3<f64> {
        Matrix2x3::new(-0.3, 0.8, 1.1, 1.7, -0.2, 0.4)
    }

    /// Our determinant is nalgebra's, bit for bit up to 3×3 (its closed forms), and close beyond.
    #[test]
    fn the_determinant_is_nalgebras() {
        let mut next = crate::math::test_sequence(31);
        for _ in 0..100 {
            let m2 = nalgebra::Matrix2::<f64>::from_fn(|_, _| next());
            let m3 = nalgebra::Matrix3::<f64>::from_fn(|_, _| next());
            let m5 = nalgebra::SMatrix::<f64, 5, 5>::from_fn(|_, _| next());
            assert_eq!(super::determinant(&m2).to_bits(), m2.determinant().to_bits());
            assert_eq!(super::determinant(&m3).to_bits(), m3.determinant().to_bits());
            assert!((super::determinant(&m5) - m5.determinant()).abs() < 1e-13 * (1.0 + m5.determinant().abs()));
        }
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

    /// The written-out Cholesky solve against nalgebra's on random symmetric positive definite
    /// systems (f64 and jets), and None for an indefinite or non-finite matrix.
    #[test]
    fn cholesky_solve_matches_nalgebra() {
        let mut next = crate::math::test_sequence(3);
        for _ in 0..50 {
            let g = SMatrix::<f64, 4, 4>::from_fn(|_, _| next());
            let a = g * g.transpose() + SMatrix::<f64, 4, 4>::identity() * 0.1;
            let b = SVector::<f64, 4>::from_fn(|_, _| next());
            let x = cholesky_solve(&a, &b).unwrap();
            let expected = a.cholesky().unwrap().solve(&b);
            assert!((x - expected).amax() <= 1e-12 * expected.amax().max(1.0), "{x} vs {expected}");
            let jet = a.map(|v| Dual2_64::new(v, 0.1 * v, -0.05 * v * v));
            let rhs = b.map(|v| Dual2_64::new(v, 1.0 - v, 0.3));
            let (xj, ej) = (cholesky_solve(&jet, &rhs).unwrap(), jet.cholesky().unwrap().solve(&rhs));
            for i in 0..4 {
                let scale = ej.iter().fold(1.0f64, |m, v| m.max(v.re.abs()).max(v.v1.abs()).max(v.v2.abs()));
                assert!((xj[i].re - ej[i].re).abs() <= 1e-12 * scale && (xj[i].v1 - ej[i].v1).abs() <= 1e-12 * scale && (xj[i].v2 - ej[i].v2).abs() <= 1e-11 * scale);
            }
        }
        let indefinite = nalgebra::Matrix2::new(1.0, 2.0, 2.0, 1.0);
        assert!(cholesky_solve(&indefinite, &nalgebra::Vector2::new(1.0, 0.0)).is_none());
        let nan = nalgebra::Matrix2::new(f64::NAN, 0.0, 0.0, 1.0);
        assert!(cholesky_solve(&nan, &nalgebra::Vector2::new(1.0, 0.0)).is_none());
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

    /// The fixed-size rows agree with the plain nalgebra formulation `L⁻¹ R N` (N = I − J⁺J;
    /// products, Cholesky and triangular solve on dynamic matrices), on f64 and on jets, for
    /// r = 1, 2, 3.
    #[test]
    fn padded_null_space_rows_match_the_nalgebra_ones() {
        use nalgebra::{Const, Dyn, OMatrix};
        fn nalgebra_rows<T: Scalar, const N: usize>(jac: &SMatrix<T, 2, N>, reference: &OMatrix<f64, Dyn, Const<N>>) -> OMatrix<T, Dyn, Const<N>> {
            let pinv = jac.transpose() * (jac * jac.transpose()).try_inverse().unwrap();
            let projected = reference.map(c::<T>) * (SMatrix::<T, N, N>::identity() - pinv * jac);
            let gram = &projected * projected.transpose();
            gram.cholesky().unwrap().unpack().solve_lower_triangular(&projected).unwrap()
        }
        fn check<const N: usize>(jac: SMatrix<f64, 2, N>) {
            let padded = initial_null_space_rows(&jac).unwrap().map(|x| x + 0.05);
            let reference = OMatrix::<f64, Dyn, Const<N>>::from_fn(N - 2, |i, k| padded[(i, k)]);
            let rows = null_space_rows(&jac, &padded, N - 2).unwrap();
            let expected = nalgebra_rows(&jac, &reference);
            for i in 0..N {
                for k in 0..N {
                    let want = if i < N - 2 { expected[(i, k)] } else { 0.0 };
                    assert!((rows[(i, k)] - want).abs() <= 1e-14, "N = {N}, entry ({i}, {k}): {} vs {want}", rows[(i, k)]);
                }
            }
            let jet = jac.map(|x| Dual2_64::new(x, 0.3 * x - 0.1, 0.7 - x * x));
            let (rows, expected) = (null_space_rows(&jet, &padded, N - 2).unwrap(), nalgebra_rows(&jet, &reference));
            for i in 0..N - 2 {
                for k in 0..N {
                    let (a, b) = (rows[(i, k)], expected[(i, k)]);
                    let close = (a.re - b.re).abs() <= 1e-14 && (a.v1 - b.v1).abs() <= 1e-13 && (a.v2 - b.v2).abs() <= 1e-12;
                    assert!(close, "N = {N}, jet entry ({i}, {k}): {a} vs {b}");
                }
            }
        }
        check(sample());
        check(SMatrix::<f64, 2, 4>::new(0.3, -1.2, 0.8, 0.1, 1.1, 0.4, -0.6, 0.9));
        check(SMatrix::<f64, 2, 5>::new(0.3, -1.2, 0.8, 0.1, 0.5, 1.1, 0.4, -0.6, 0.9, -0.2));
    }

    #[test]
    fn null_space_rows_are_an_orthonormal_continued_basis() {
        // r = 1: the unit null vector of null_vector_2x3, with the reference's sign.
        let j = sample();
        let start = initial_null_space_rows(&j).unwrap();
        assert!(start.rows(1, 2).iter().all(|&x| x == 0.0), "one row: {start}");
        let flipped = -start;
        for reference in [&start, &flipped] {
            let rows = null_space_rows(&j, reference, 1).unwrap();
            let r = Vector3::new(reference[(0, 0)], reference[(0, 1)], reference[(0, 2)]);
            let expected = null_vector_2x3(&j, Some(&r)).unwrap();
            assert!((rows.row(0).transpose() - expected).norm() < 1e-14);
        }
        // r = 3 (2×5): orthonormal rows in the null space; a fixed point given itself.
        let j5 = SMatrix::<f64, 2, 5>::new(0.3, -1.2, 0.8, 0.1, 0.5, 1.1, 0.4, -0.6, 0.9, -0.2);
        let start = initial_null_space_rows(&j5).unwrap();
        let continued = null_space_rows(&j5, &start, 3).unwrap();
        assert!(continued.rows(3, 2).iter().all(|&x| x == 0.0), "three rows: {continued}");
        let rows = continued.fixed_rows::<3>(0).into_owned();
        assert!((j5 * rows.transpose()).norm() < 1e-14);
        assert!((rows * rows.transpose() - nalgebra::Matrix3::<f64>::identity()).norm() < 1e-14);
        assert!((rows - start.fixed_rows::<3>(0)).norm() < 1e-13);
        // A nearby Jacobian: the continued basis stays close to the reference.
        let moved = null_space_rows(&(j5 + SMatrix::<f64, 2, 5>::repeat(1e-4)), &continued, 3).unwrap().fixed_rows::<3>(0).into_owned();
        assert!((moved - rows).norm() < 1e-3);
    }

    /// The fixed-size Jacobi SVD range and eigen-decomposition against nalgebra's (dynamic-size)
    /// SVD and symmetric eigen-decomposition, on pseudo-random matrices of several shapes, some
    /// nearly singular.
    #[test]
    fn jacobi_decompositions_match_nalgebra() {
        let mut next = crate::math::test_sequence(7);
        fn check_svd<const M: usize, const N: usize>(m: SMatrix<f64, M, N>) {
            let values = nalgebra::DMatrix::from_column_slice(M, N, m.as_slice()).singular_values();
            let (low, high) = singular_value_range(&m).unwrap();
            assert!((high - values.max()).abs() <= 1e-14 * values.max(), "{M}×{N}: σ_max {high} vs {}", values.max());
            assert!((low - values.min()).abs() <= 1e-14 * values.max(), "{M}×{N}: σ_min {low} vs {}", values.min());
        }
        for trial in 0..20 {
            let mut a = SMatrix::<f64, 3, 3>::from_fn(|_, _| next());
            if trial % 4 == 0 {
                // Nearly singular: the third column almost a combination of the others.
                let combination = a.column(0) * 0.3 - a.column(1) * 1.7;
                a.set_column(2, &(combination + nalgebra::Vector3::new(1e-9, -2e-9, 5e-10)));
            }
            check_svd(a);
            check_svd(SMatrix::<f64, 4, 4>::from_fn(|_, _| next()));
            check_svd(SMatrix::<f64, 2, 5>::from_fn(|_, _| next()));
            check_svd(SMatrix::<f64, 5, 2>::from_fn(|_, _| next()));
            let b = SMatrix::<f64, 4, 4>::from_fn(|_, _| next());
            let symmetric = if trial % 3 == 0 { b.column(0) * b.column(0).transpose() } else { b + b.transpose() };
            let (values, vectors) = symmetric_eigen(&symmetric).unwrap();
            assert!((vectors.transpose() * vectors - SMatrix::<f64, 4, 4>::identity()).amax() < 1e-14);
            assert!((vectors * SMatrix::from_diagonal(&values) * vectors.transpose() - symmetric).amax() < 1e-14 * symmetric.amax().max(1.0));
            let mut ours: Vec<f64> = values.iter().copied().collect();
            let mut reference: Vec<f64> = nalgebra::DMatrix::from_column_slice(4, 4, symmetric.as_slice()).symmetric_eigen().eigenvalues.iter().copied().collect();
            ours.sort_by(f64::total_cmp);
            reference.sort_by(f64::total_cmp);
            for (x, y) in ours.iter().zip(&reference) {
                assert!((x - y).abs() <= 1e-14 * symmetric.amax(), "eigenvalues {ours:?} vs {reference:?}");
            }
        }
    }

    #[test]
    fn decompositions_of_non_finite_matrices_fail_instead_of_hanging() {
        // nalgebra's unbounded iterations never converge on these (found by fuzzing ImpactImpedance).
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut a = nalgebra::Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0);
            a[(1, 2)] = bad;
            assert!(singular_value_range(&a).is_none());
            assert!(symmetric_sqrt(&a).is_none());
            let mut j = SMatrix::<f64, 2, 3>::new(0.3, -1.2, 0.8, 1.1, 0.4, -0.6);
            j[(0, 1)] = bad;
            assert!(initial_null_space_rows(&j).is_none());
        }
        // Huge but finite entries still decompose.
        let huge = nalgebra::Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0) * 1e300;
        let (low, high) = singular_value_range(&huge).unwrap();
        assert!(low.is_finite() && high.is_finite() && low > 0.0);
    }

    #[test]
    fn symmetric_square_root() {
        let a = nalgebra::Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0);
        let (low, high) = singular_value_range(&a).unwrap();
        let eigenvalues = a.symmetric_eigen().eigenvalues;
        assert!((low - eigenvalues.min()).abs() < 1e-14 && (high - eigenvalues.max()).abs() < 1e-14);
        let root = symmetric_sqrt(&a).unwrap();
        assert!((root * root - a).norm() < 1e-13);
        assert!((root - root.transpose()).norm() < 1e-15);
        assert!(root.symmetric_eigen().eigenvalues.min() > 0.0);
        // Semi-definite: the zero eigenvalue stays.
        let v = nalgebra::Vector3::new(1.0, -2.0, 0.5);
        let singular = v * v.transpose();
        let error = (symmetric_sqrt(&singular).unwrap() - singular / v.norm()).norm();
        // Round-off eigenvalues ~1e-16 of the null directions become ~1e-8 under the square root.
        assert!(error < 1e-7, "{error}");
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

    /// A 2×N Jacobian of a generic planar arm at q, on any scalar.
    fn arm_jacobian<T: Scalar, const N: usize>(q: &SVector<T, N>) -> SMatrix<T, 2, N> {
        let lengths = [1.0, 0.8, 1.2, 0.7, 0.9, 1.1, 0.6];
        let mut theta = T::zero();
        let mut angles = [T::zero(); N];
        for i in 0..N {
            theta += q[i];
            angles[i] = theta;
        }
        SMatrix::from_fn(|row, k| {
            let mut sum = T::zero();
            for j in k..N {
                let l = T::from(lengths[j % lengths.len()]);
                sum += if row == 0 { -angles[j].sin() * l } else { angles[j].cos() * l };
            }
            sum
        })
    }

    fn check_basis<const N: usize>(q: SVector<f64, N>) {
        let j = arm_jacobian(&q);
        let r = N - 2;
        let b = null_space_basis(&j, None).unwrap();
        let p = b.basis;
        assert_eq!(b.rank, r);
        let n = null_space_projector(&j, &pseudo_inverse(&j).unwrap());
        assert!((j * p).norm() < 1e-13, "JP = {}", (j * p).norm());
        let ptp = p.transpose() * p;
        for a in 0..N {
            for c in 0..N {
                let expected = if a == c && a < r { 1.0 } else { 0.0 };
                assert!((ptp[(a, c)] - expected).abs() < 1e-13, "PᵀP[{a},{c}] = {}", ptp[(a, c)]);
            }
        }
        assert!((p * p.transpose() - n).norm() < 1e-13, "PPᵀ − N = {}", (p * p.transpose() - n).norm());
        // With itself as reference the basis is reproduced exactly (continuity along a run).
        let again = null_space_basis(&j, Some(&p)).unwrap();
        assert!((again.basis - p).norm() < 1e-13);
        assert!((again.conditioning - 1.0).abs() < 1e-12);
    }

    #[test]
    fn null_space_basis_properties() {
        check_basis(nalgebra::Vector3::new(0.4, -1.1, 0.9));
        check_basis(nalgebra::Vector4::new(0.4, -1.1, 0.9, 0.3));
        check_basis(SVector::<f64, 5>::from_column_slice(&[1.0, -0.4, 0.7, -1.3, 0.2]));
        check_basis(SVector::<f64, 7>::from_column_slice(&[0.3, 0.5, -0.7, 1.1, -0.2, 0.4, -0.9]));
        // r = 1: ± the normalised cross product of J's rows.
        let j = sample();
        let p = null_space_basis(&j, None).unwrap().basis.column(0).into_owned();
        let v = null_vector_2x3(&j, None).unwrap();
        assert!((p.dot(&v).abs() - 1.0).abs() < 1e-13);
        let fixed: SMatrix<f64, 3, 1> = null_space_basis_fixed(&j, None).unwrap();
        assert!((fixed.column(0) - p).norm() < 1e-15);
    }

    #[test]
    fn null_space_basis_follows_its_reference() {
        // Along a path q(s) with the previous basis as reference, the columns move
        // continuously: consecutive bases differ by O(Δs), never by a sign flip or a swap.
        let q0 = SVector::<f64, 5>::from_column_slice(&[1.0, -0.4, 0.7, -1.3, 0.2]);
        let dir = SVector::<f64, 5>::from_column_slice(&[0.3, 0.8, -0.5, 0.4, -0.9]);
        let mut previous = null_space_basis(&arm_jacobian(&q0), None).unwrap().basis;
        for k in 1..=400 {
            let q = q0 + dir * (k as f64 * 0.01);
            let b = null_space_basis(&arm_jacobian(&q), Some(&previous)).unwrap();
            assert!((b.basis - previous).norm() < 0.1, "step {k}: jump {}", (b.basis - previous).norm());
            assert!(b.conditioning > 0.99);
            previous = b.basis;
        }
    }

    #[test]
    fn null_space_basis_derivative_matches_central_differences() {
        // d/ds P(q0 + s v) with a fixed reference, on duals, against central differences.
        let q0 = SVector::<f64, 5>::from_column_slice(&[1.0, -0.4, 0.7, -1.3, 0.2]);
        let v = SVector::<f64, 5>::from_column_slice(&[0.3, 0.8, -0.5, 0.4, -0.9]);
        let reference = null_space_basis(&arm_jacobian(&(q0 - v * 0.05)), None).unwrap().basis;
        let at = |s: f64| null_space_basis(&arm_jacobian(&(q0 + v * s)), Some(&reference)).unwrap().basis;
        let qd = SVector::<Dual64, 5>::from_fn(|i, _| Dual64::new(q0[i], v[i]));
        let pd = null_space_basis(&arm_jacobian(&qd), Some(&reference)).unwrap().basis.map(|x| x.eps);
        let mut errors = Vec::new();
        for h in [2e-4, 1e-4] {
            let fd = (at(h) - at(-h)) / (2.0 * h);
            errors.push((pd - fd).norm());
        }
        assert!(errors[1] < 1e-7, "{errors:?}");
        let ratio = errors[0] / errors[1];
        assert!(ratio > 3.5 && ratio < 4.5, "error ratio {ratio} (∝ h² expected), {errors:?}");
        // Second derivative on a second-order jet.
        let q2 = SVector::<num_dual::Dual2_64, 5>::from_fn(|i, _| num_dual::Dual2_64::new(q0[i], v[i], 0.0));
        let p2 = null_space_basis(&arm_jacobian(&q2), Some(&reference)).unwrap().basis.map(|x| x.v2);
        let h = 1e-3;
        let fd2 = (at(h) - at(0.0) * 2.0 + at(-h)) / (h * h);
        assert!((p2 - fd2).norm() < 1e-4, "{}", (p2 - fd2).norm());
    }

    #[test]
    fn jacobi_eigenvalues_and_their_derivatives() {
        let m0 = nalgebra::Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.7, 0.5, -0.7, 1.0);
        let m1 = nalgebra::Matrix3::new(0.3, -0.2, 0.1, -0.2, 0.5, 0.4, 0.1, 0.4, -0.6);
        let eig = |s: f64| {
            let mut e: Vec<f64> = symmetric_eigenvalues(&(m0 + m1 * s), 3).iter().copied().collect();
            e.sort_by(f64::total_cmp);
            e
        };
        let mut reference: Vec<f64> = (m0).symmetric_eigenvalues().iter().copied().collect();
        reference.sort_by(f64::total_cmp);
        for (a, b) in eig(0.0).iter().zip(&reference) {
            assert!((a - b).abs() < 1e-13);
        }
        // Smallest eigenvalue's derivative on duals against central differences.
        let md = m0.map(Dual64::from) + m1.map(|x| Dual64::new(0.0, x));
        let ed = symmetric_eigenvalues(&md, 3);
        let smallest = (0..3).min_by(|&a, &b| ed[a].re.total_cmp(&ed[b].re)).unwrap();
        let h = 1e-5;
        let fd = (eig(h)[0] - eig(-h)[0]) / (2.0 * h);
        assert!((ed[smallest].eps - fd).abs() < 1e-8, "{} vs {fd}", ed[smallest].eps);
        // The leading block only.
        let two = symmetric_eigenvalues(&m0, 2);
        let mut lead: Vec<f64> = vec![two[0], two[1]];
        lead.sort_by(f64::total_cmp);
        let exact = nalgebra::Matrix2::new(4.0, 1.0, 1.0, 3.0).symmetric_eigenvalues();
        let mut exact: Vec<f64> = exact.iter().copied().collect();
        exact.sort_by(f64::total_cmp);
        assert!((lead[0] - exact[0]).abs() < 1e-13 && (lead[1] - exact[1]).abs() < 1e-13 && two[2] == 0.0);
    }
}
