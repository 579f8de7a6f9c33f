//! Classical 4th-order Runge–Kutta with a fixed number of equal steps: for the controllers'
//! short integrations inside one communication step (the chapter-5 generator, the prediction
//! of a lagged measurement), where the step is known to be small against the dynamics and a
//! deterministic cost matters more than error control. Nothing here allocates.
use super::dopri5::{RhsError, SolverError, State};

/// Integrates y' = f(t, y) from `start` to `end` in `steps` equal RK4 steps, replacing `y` by
/// the result. On error `y` is unchanged.
pub fn rk4<const R: usize, const C: usize, F>(rhs: F, start: f64, y: &mut State<R, C>, end: f64, steps: usize) -> Result<(), SolverError>
where
    F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
{
    rk4_with_first_slope(rhs, start, y, end, steps, None)
}

/// [`rk4`] with the first stage's slope f(start, y) given (a caller that has just evaluated it
/// saves one evaluation; it must be exactly that slope for the result to be `rk4`'s).
pub fn rk4_with_first_slope<const R: usize, const C: usize, F>(
    mut rhs: F,
    start: f64,
    y: &mut State<R, C>,
    end: f64,
    steps: usize,
    first_slope: Option<State<R, C>>,
) -> Result<(), SolverError>
where
    F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
{
    if !(start.is_finite() && end.is_finite() && end >= start) {
        return Err(SolverError::InvalidInterval { start, end });
    }
    if steps == 0 {
        return Err(SolverError::InvalidOptions("rk4 needs at least one step"));
    }
    let h = (end - start) / steps as f64;
    let mut f = |t: f64, y: &State<R, C>| rhs(t, y).map_err(|e| SolverError::Rhs { time: t, reason: e.0 });
    let mut x = *y;
    for k in 0..steps {
        let t = start + k as f64 * h;
        let k1 = match (k, first_slope) {
            (0, Some(slope)) => slope,
            _ => f(t, &x)?,
        };
        let k2 = f(t + h / 2.0, &(x + k1 * (h / 2.0)))?;
        let k3 = f(t + h / 2.0, &(x + k2 * (h / 2.0)))?;
        let k4 = f(t + h, &(x + k3 * h))?;
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        if !x.iter().all(|v| v.is_finite()) {
            return Err(SolverError::NonFinite { time: t + h });
        }
    }
    *y = x;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, Vector2};

    /// The harmonic oscillator over one period: error ∝ h⁴ (RK4's order).
    #[test]
    fn fourth_order_on_the_oscillator() {
        let rhs = |_t: f64, y: &Vector2<f64>| Ok(Vector2::new(y[1], -y[0]));
        let period = 2.0 * std::f64::consts::PI;
        let error = |steps| {
            let mut y = Vector2::new(1.0, 0.0);
            rk4(rhs, 0.0, &mut y, period, steps).unwrap();
            (y - Vector2::new(1.0, 0.0)).norm()
        };
        let (coarse, fine) = (error(50), error(100));
        assert!(fine < 1e-5, "{fine}");
        let ratio = coarse / fine;
        assert!(ratio > 14.0 && ratio < 18.0, "error ratio {ratio} for halved steps");
    }

    /// Time-dependent right-hand side and a matrix state: y' = t·I integrates exactly (RK4 is
    /// exact for polynomials in t of degree ≤ 3).
    #[test]
    fn exact_for_a_cubic_in_time() {
        let mut y = SMatrix::<f64, 2, 2>::zeros();
        rk4(|t, _y: &SMatrix<f64, 2, 2>| Ok(SMatrix::<f64, 2, 2>::identity() * (t * t * t)), 1.0, &mut y, 3.0, 3).unwrap();
        assert!((y[(0, 0)] - (81.0 - 1.0) / 4.0).abs() < 1e-12 && y[(0, 1)] == 0.0, "{y}");
    }

    #[test]
    fn failures_leave_the_state_unchanged() {
        let mut y = Vector2::new(1.0, 2.0);
        let e = rk4(|t, y: &Vector2<f64>| if t > 0.5 { Err(RhsError("singular")) } else { Ok(*y) }, 0.0, &mut y, 1.0, 4).unwrap_err();
        assert!(matches!(e, SolverError::Rhs { reason: "singular", .. }), "{e}");
        assert_eq!(y, Vector2::new(1.0, 2.0));
        assert!(rk4(|_, y: &Vector2<f64>| Ok(y * 1e300), 0.0, &mut y, 1.0, 1).is_err());
        assert_eq!(y, Vector2::new(1.0, 2.0));
        assert!(rk4(|_, y: &Vector2<f64>| Ok(*y), 0.0, &mut y, 1.0, 0).is_err());
        assert!(rk4(|_, y: &Vector2<f64>| Ok(*y), 1.0, &mut y, 0.0, 1).is_err());
    }
}

/// Classical RK4 over `steps` equal steps from `t0` to `t0 + span`, on any state the caller can
/// add to (`add(x, k, h)` = x + h·k): the reference closed loops of the laws' derivative checks,
/// whose states are tuples of an arm's state and a controller's.
pub fn rk4_on<X: Copy>(x0: &X, t0: f64, span: f64, steps: usize, rhs: impl Fn(f64, &X) -> X, add: impl Fn(&X, &X, f64) -> X) -> X {
    let h = span / steps as f64;
    let mut x = *x0;
    for i in 0..steps {
        let t = t0 + i as f64 * h;
        let k1 = rhs(t, &x);
        let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
        let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
        let k4 = rhs(t + h, &add(&x, &k3, h));
        x = add(&x, &k1, h / 6.0);
        x = add(&x, &k2, h / 3.0);
        x = add(&x, &k3, h / 3.0);
        x = add(&x, &k4, h / 6.0);
    }
    x
}
