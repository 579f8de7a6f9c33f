//! Dormand–Prince 5(4): explicit Runge–Kutta pair of orders 5 and 4 with local extrapolation
//! (the 5th-order solution is propagated), first-same-as-last (6 evaluations per step), a PI
//! step-size controller, and the 4th-order continuous extension used to locate events.
//!
//! Coefficients: J. R. Dormand, P. J. Prince, "A family of embedded Runge–Kutta formulae",
//! J. Comp. Appl. Math. 6 (1980); dense output and controller as in E. Hairer, S. P. Nørsett,
//! G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., II.4–II.6.
use crate::math::portable;
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

/// The state of an ODE: any fixed-size matrix (`SVector<f64, D>` is `State<D, 1>`).
pub type State<const R: usize, const C: usize> = SMatrix<f64, R, C>;

/// A failure reported by the right-hand side (e.g. a singular inertia matrix). Static text so
/// that reporting it does not allocate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RhsError(pub &'static str);

/// Why an integration call stopped before its end time. The state passed in is left unchanged.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SolverError {
    #[error("the right-hand side failed at t = {time}: {reason}")]
    Rhs { time: f64, reason: &'static str },
    #[error("more than {max_steps} steps needed before t = {time} (the step size was {step_size})")]
    TooManySteps { time: f64, step_size: f64, max_steps: usize },
    #[error("the step size {step_size} at t = {time} is below the smallest allowed step")]
    StepSizeUnderflow { time: f64, step_size: f64 },
    #[error("the solution became non-finite at t = {time} even with the smallest step")]
    NonFinite { time: f64 },
    #[error("invalid integration interval [{start}, {end}]")]
    InvalidInterval { start: f64, end: f64 },
    #[error("invalid solver options: {0}")]
    InvalidOptions(&'static str),
}

/// Tolerances and limits of the integrator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    /// Relative tolerance on each component.
    pub rtol: f64,
    /// Absolute tolerance on each component (same for all; the state mixes rad and rad/s).
    pub atol: f64,
    /// Attempted steps (accepted + rejected) allowed in one call.
    pub max_steps: usize,
    /// Smallest step the controller may choose (the final step to the end point may be shorter).
    pub min_step: f64,
    /// Largest step (`f64::INFINITY`: no limit).
    pub max_step: f64,
    /// Width of the time bracket to which an event is located.
    pub event_tolerance: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self { rtol: 1e-10, atol: 1e-12, max_steps: 100_000, min_step: 1e-14, max_step: f64::INFINITY, event_tolerance: 1e-12 }
    }
}

impl SolverOptions {
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |why| Err(SolverError::InvalidOptions(why));
        if !(self.rtol >= 0.0 && self.rtol.is_finite()) {
            return bad("rtol must be finite and >= 0");
        }
        if !(self.atol >= 0.0 && self.atol.is_finite()) {
            return bad("atol must be finite and >= 0");
        }
        if self.rtol == 0.0 && self.atol == 0.0 {
            return bad("rtol and atol cannot both be 0");
        }
        if self.max_steps == 0 {
            return bad("max_steps must be > 0");
        }
        if !(self.min_step >= 0.0 && self.min_step.is_finite()) {
            return bad("min_step must be finite and >= 0");
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return bad("max_step must be > 0");
        }
        if !(self.event_tolerance > 0.0 && self.event_tolerance.is_finite()) {
            return bad("event_tolerance must be finite and > 0");
        }
        Ok(())
    }
}

/// Which sign changes of the event function stop the integration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EventDirection {
    /// g goes from < 0 to >= 0.
    Rising,
    /// g goes from > 0 to <= 0 (e.g. a gap closing: contact onset).
    Falling,
    Either,
}

impl EventDirection {
    fn crossed(self, before: f64, after: f64) -> bool {
        let rising = before < 0.0 && after >= 0.0;
        let falling = before > 0.0 && after <= 0.0;
        match self {
            Self::Rising => rising,
            Self::Falling => falling,
            Self::Either => rising || falling,
        }
    }
}

/// What one call did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Where the call stopped: the end time, or the event time.
    pub time: f64,
    /// The located event time (the end of the bracket on the far side of the sign change,
    /// within `event_tolerance` of the root), if an event stopped the call.
    pub event: Option<f64>,
    pub accepted_steps: usize,
    pub rejected_steps: usize,
    pub rhs_evaluations: usize,
}

/// The DOPRI5 integrator. Owns the step-size memory that carries over between calls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dopri5 {
    pub options: SolverOptions,
    /// The step the controller proposes next (None: estimate it at the next call).
    next_step: Option<f64>,
    /// The previous accepted error norm, the memory of the PI controller.
    previous_error: f64,
}

// Butcher tableau (c, a) and the weights b of the 5th-order solution, which equal row 7 of a.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: b (5th order) minus b̂ (embedded 4th order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Continuous extension (Hairer–Wanner's `contd5`): the 4th-order interpolant's last term.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size controller (Hairer–Wanner II.4): safety factor, step change limits, PI exponents.
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
const BETA: f64 = 0.04;
const ALPHA: f64 = 0.2 - 0.75 * BETA;

/// One step's stages and results.
struct Trial<const R: usize, const C: usize> {
    y_new: State<R, C>,
    /// f(t + h, y_new): the next step's first stage (FSAL).
    k7: State<R, C>,
    k3: State<R, C>,
    k4: State<R, C>,
    k5: State<R, C>,
    k6: State<R, C>,
    error: f64,
}

/// The continuous extension over one accepted step [t, t + h].
struct Dense<const R: usize, const C: usize> {
    t: f64,
    h: f64,
    r: [State<R, C>; 5],
}

impl<const R: usize, const C: usize> Dense<R, C> {
    fn new(t: f64, h: f64, y: &State<R, C>, k1: &State<R, C>, trial: &Trial<R, C>) -> Self {
        let difference = trial.y_new - y;
        let r3 = k1 * h - difference;
        let r4 = difference - trial.k7 * h - r3;
        let r5 = (k1 * D1 + trial.k3 * D3 + trial.k4 * D4 + trial.k5 * D5 + trial.k6 * D6 + trial.k7 * D7) * h;
        Self { t, h, r: [*y, difference, r3, r4, r5] }
    }

    fn at(&self, time: f64) -> State<R, C> {
        let theta = (time - self.t) / self.h;
        let theta1 = 1.0 - theta;
        let [r1, r2, r3, r4, r5] = &self.r;
        r1 + (r2 + (r3 + (r4 + r5 * theta1) * theta) * theta1) * theta
    }
}

/// Weighted RMS norm of `e` with component scales atol + rtol·max(|a|, |b|).
fn error_norm<const R: usize, const C: usize>(options: &SolverOptions, e: &State<R, C>, a: &State<R, C>, b: &State<R, C>) -> f64 {
    let mut sum = 0.0;
    for i in 0..R * C {
        let scale = options.atol + options.rtol * a[i].abs().max(b[i].abs());
        sum += (e[i] / scale).powi(2);
    }
    (sum / (R * C) as f64).sqrt()
}

fn all_finite<const R: usize, const C: usize>(y: &State<R, C>) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Counts evaluations and turns RHS failures and non-finite derivatives into errors.
fn evaluate<const R: usize, const C: usize, F>(rhs: &mut F, t: f64, y: &State<R, C>, count: &mut usize) -> Result<State<R, C>, SolverError>
where
    F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
{
    *count += 1;
    rhs(t, y).map_err(|e| SolverError::Rhs { time: t, reason: e.0 })
}

/// One DOPRI5 step of size h from (t, y) with k1 = f(t, y).
fn attempt<const R: usize, const C: usize, F>(
    rhs: &mut F,
    options: &SolverOptions,
    t: f64,
    y: &State<R, C>,
    k1: &State<R, C>,
    h: f64,
    count: &mut usize,
) -> Result<Trial<R, C>, SolverError>
where
    F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
{
    let k2 = evaluate(rhs, t + C2 * h, &(y + k1 * (A21 * h)), count)?;
    let k3 = evaluate(rhs, t + C3 * h, &(y + (k1 * A31 + k2 * A32) * h), count)?;
    let k4 = evaluate(rhs, t + C4 * h, &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h), count)?;
    let k5 = evaluate(rhs, t + C5 * h, &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h), count)?;
    let k6 = evaluate(rhs, t + h, &(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h), count)?;
    let y_new = y + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
    let k7 = evaluate(rhs, t + h, &y_new, count)?;
    let local_error = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
    let mut error = error_norm(options, &local_error, y, &y_new);
    if !all_finite(&y_new) || !all_finite(&k7) {
        error = f64::NAN;
    }
    Ok(Trial { y_new, k7, k3, k4, k5, k6, error })
}

/// Locates the root of g on [a, b] (g(a) and g(b) of opposite signs, or g(b) = 0) on the dense
/// output with the Illinois variant of regula falsi. Returns the end of the final bracket on
/// b's side, where g has the sign it has after the crossing (or is 0).
fn locate_event<const R: usize, const C: usize, G>(
    event: &mut G,
    dense: &Dense<R, C>,
    mut a: f64,
    mut g_a: f64,
    mut b: f64,
    mut g_b: f64,
    tolerance: f64,
) -> f64
where
    G: FnMut(f64, &State<R, C>) -> f64,
{
    // Which end was replaced last, to halve the other end's value when one end sticks.
    let mut last_moved = 0i8;
    for iteration in 0..200 {
        if g_b == 0.0 || b - a <= tolerance {
            break;
        }
        let secant = b - g_b * (b - a) / (g_b - g_a);
        // Bisect now and then, and whenever the secant leaves the bracket, for guaranteed progress.
        let mid = if iteration % 8 == 7 || !(secant > a && secant < b) { 0.5 * (a + b) } else { secant };
        let g_mid = event(mid, &dense.at(mid));
        if !g_mid.is_finite() {
            // Fall back to the safe side: the crossing is no later than b.
            break;
        }
        if g_mid == 0.0 || (g_mid > 0.0) == (g_b > 0.0) {
            b = mid;
            g_b = g_mid;
            if last_moved == 1 {
                g_a *= 0.5;
            }
            last_moved = 1;
        } else {
            a = mid;
            g_a = g_mid;
            if last_moved == -1 {
                g_b *= 0.5;
            }
            last_moved = -1;
        }
    }
    b
}

impl Dopri5 {
    pub fn new(options: SolverOptions) -> Self {
        Self { options, next_step: None, previous_error: 1e-4 }
    }

    /// The step the next call will try first (None: it will be estimated).
    pub fn next_step(&self) -> Option<f64> {
        self.next_step
    }

    /// Forget the step-size memory (after a discontinuity, or new options).
    pub fn reset(&mut self) {
        self.next_step = None;
        self.previous_error = 1e-4;
    }

    /// Integrates y' = f(t, y) from `start` to exactly `end`, replacing `y` by y(end).
    /// On error `y` is unchanged.
    pub fn integrate<const R: usize, const C: usize, F>(&mut self, rhs: F, start: f64, y: &mut State<R, C>, end: f64) -> Result<StepReport, SolverError>
    where
        F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
    {
        self.run(rhs, None::<&mut fn(f64, &State<R, C>) -> f64>, EventDirection::Either, start, y, end, &mut None)
    }

    /// As [`Self::integrate`], handing the first-same-as-last stage across calls: `derivative`
    /// is f(start, y) if the caller knows it (it is then not evaluated again), and becomes
    /// f(end, y(end)) on success, the next call's first stage if it continues from `end` with
    /// the same right-hand side. The result is bit-identical to [`Self::integrate`]'s.
    pub fn integrate_with_derivative<const R: usize, const C: usize, F>(
        &mut self,
        rhs: F,
        start: f64,
        y: &mut State<R, C>,
        end: f64,
        derivative: &mut Option<State<R, C>>,
    ) -> Result<StepReport, SolverError>
    where
        F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
    {
        self.run(rhs, None::<&mut fn(f64, &State<R, C>) -> f64>, EventDirection::Either, start, y, end, derivative)
    }

    /// As [`Self::integrate`], but stops at the first sign change of `event(t, y)` in
    /// `direction` within an accepted step, located on the dense output; `y` becomes the
    /// interpolated state there and the report carries the event time. A pair of sign changes
    /// within one step goes unnoticed (bound the step with `max_step` if that matters).
    pub fn integrate_until_event<const R: usize, const C: usize, F, G>(
        &mut self,
        rhs: F,
        mut event: G,
        direction: EventDirection,
        start: f64,
        y: &mut State<R, C>,
        end: f64,
    ) -> Result<StepReport, SolverError>
    where
        F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
        G: FnMut(f64, &State<R, C>) -> f64,
    {
        self.run(rhs, Some(&mut event), direction, start, y, end, &mut None)
    }

    /// Hairer–Wanner's starting step: an explicit Euler probe makes the first local error
    /// roughly 0.01 in the tolerance norm.
    fn initial_step<const R: usize, const C: usize, F>(
        &self,
        rhs: &mut F,
        t: f64,
        y: &State<R, C>,
        f0: &State<R, C>,
        span: f64,
        count: &mut usize,
    ) -> Result<f64, SolverError>
    where
        F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
    {
        let options = &self.options;
        let d0 = error_norm(options, y, y, y);
        let d1 = error_norm(options, f0, y, y);
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 { 1e-6 } else { 0.01 * d0 / d1 };
        h0 = h0.min(options.max_step).min(span);
        let y1 = y + f0 * h0;
        let f1 = evaluate(rhs, t + h0, &y1, count)?;
        let d2 = error_norm(options, &(f1 - f0), y, y) / h0;
        let largest = d1.max(d2);
        let h1 = if largest.is_finite() && largest > 1e-15 { portable::powf(0.01 / largest, 0.2) } else { (h0 * 1e-3).max(1e-6) };
        Ok((100.0 * h0).min(h1).min(options.max_step))
    }

    fn run<const R: usize, const C: usize, F, G>(
        &mut self,
        mut rhs: F,
        mut event: Option<&mut G>,
        direction: EventDirection,
        start: f64,
        y_io: &mut State<R, C>,
        end: f64,
        derivative: &mut Option<State<R, C>>,
    ) -> Result<StepReport, SolverError>
    where
        F: FnMut(f64, &State<R, C>) -> Result<State<R, C>, RhsError>,
        G: FnMut(f64, &State<R, C>) -> f64,
    {
        let known_derivative = derivative.take();
        self.options.validate()?;
        if !(start.is_finite() && end.is_finite() && end >= start) {
            return Err(SolverError::InvalidInterval { start, end });
        }
        let mut report = StepReport { time: start, ..StepReport::default() };
        if end == start {
            return Ok(report);
        }
        if !all_finite(y_io) {
            return Err(SolverError::NonFinite { time: start });
        }
        let options = self.options;
        let mut t = start;
        let mut y = *y_io;
        let mut k1 = match known_derivative {
            Some(k1) => k1,
            None => evaluate(&mut rhs, t, &y, &mut report.rhs_evaluations)?,
        };
        if !all_finite(&k1) {
            return Err(SolverError::NonFinite { time: t });
        }
        let mut g_before = match event.as_mut() {
            Some(g) => g(t, &y),
            None => 0.0,
        };
        let mut h = match self.next_step {
            Some(h) if h > 0.0 && h.is_finite() => h,
            _ => self.initial_step(&mut rhs, t, &y, &k1, end - t, &mut report.rhs_evaluations)?,
        };
        let mut previous_error = self.previous_error;
        let mut just_rejected = false;
        loop {
            if report.accepted_steps + report.rejected_steps >= options.max_steps {
                return Err(SolverError::TooManySteps { time: t, step_size: h, max_steps: options.max_steps });
            }
            let planned = h.min(options.max_step);
            let remaining = end - t;
            // Stretch the step a little rather than leave a sliver before the end point.
            let last = planned * 1.01 >= remaining;
            let step = if last { remaining } else { planned };
            let trial = attempt(&mut rhs, &options, t, &y, &k1, step, &mut report.rhs_evaluations)?;
            let error = trial.error;
            if error <= 1.0 {
                report.accepted_steps += 1;
                let growth = portable::powf(error, ALPHA) / portable::powf(previous_error, BETA);
                let factor = (growth / SAFETY).clamp(1.0 / MAX_FACTOR, 1.0 / MIN_FACTOR);
                let mut proposal = step / factor;
                if just_rejected {
                    proposal = proposal.min(step);
                }
                previous_error = error.max(1e-4);
                // A step shortened to hit the end says nothing against the planned size.
                let memory = if step < planned { proposal.max(planned) } else { proposal };
                let t_new = if last { end } else { t + step };

                if let Some(g) = event.as_mut() {
                    let g_after = g(t_new, &trial.y_new);
                    if direction.crossed(g_before, g_after) {
                        let dense = Dense::new(t, step, &y, &k1, &trial);
                        let t_event = locate_event(&mut **g, &dense, t, g_before, t_new, g_after, options.event_tolerance);
                        let y_event = if t_event == t_new { trial.y_new } else { dense.at(t_event) };
                        if !all_finite(&y_event) {
                            return Err(SolverError::NonFinite { time: t_event });
                        }
                        *y_io = y_event;
                        self.next_step = Some(memory);
                        self.previous_error = previous_error;
                        report.time = t_event;
                        report.event = Some(t_event);
                        return Ok(report);
                    }
                    g_before = g_after;
                }

                t = t_new;
                y = trial.y_new;
                k1 = trial.k7;
                just_rejected = false;
                self.next_step = Some(memory);
                self.previous_error = previous_error;
                if last {
                    *y_io = y;
                    *derivative = Some(k1);
                    report.time = end;
                    return Ok(report);
                }
                h = proposal;
            } else {
                report.rejected_steps += 1;
                just_rejected = true;
                let non_finite = !error.is_finite();
                h = if !non_finite {
                    step / (portable::powf(error, ALPHA) / SAFETY).min(1.0 / MIN_FACTOR)
                } else {
                    step * MIN_FACTOR
                };
                if h < options.min_step || t + h == t {
                    self.reset();
                    return Err(if non_finite {
                        SolverError::NonFinite { time: t }
                    } else {
                        SolverError::StepSizeUnderflow { time: t, step_size: h }
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SVector, Vector1, Vector2};

    /// Harmonic oscillator y'' = −y: y = (cos t, −sin t).
    fn oscillator(_t: f64, y: &Vector2<f64>) -> Result<Vector2<f64>, RhsError> {
        Ok(Vector2::new(y[1], -y[0]))
    }

    /// Integrates with n fixed DOPRI5 steps (no control) and returns the final state.
    fn fixed_steps<const D: usize>(
        rhs: fn(f64, &SVector<f64, D>) -> Result<SVector<f64, D>, RhsError>,
        y0: SVector<f64, D>,
        t_end: f64,
        n: usize,
    ) -> SVector<f64, D> {
        let options = SolverOptions::default();
        let h = t_end / n as f64;
        let mut rhs = rhs;
        let mut y = y0;
        let mut count = 0;
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = rhs(t, &y).unwrap();
            y = attempt(&mut rhs, &options, t, &y, &k1, h, &mut count).unwrap().y_new;
        }
        y
    }

    #[test]
    fn handing_the_last_stage_over_saves_one_evaluation_and_changes_nothing() {
        let mut plain = Dopri5::new(SolverOptions { rtol: 1e-9, atol: 1e-12, ..SolverOptions::default() });
        let mut handing = plain.clone();
        let (mut y_plain, mut y_handing) = (Vector2::new(1.0, 0.0), Vector2::new(1.0, 0.0));
        let mut derivative = None;
        let (mut plain_count, mut handing_count) = (0, 0);
        for k in 0..10 {
            let (start, end) = (0.1 * k as f64, 0.1 * (k + 1) as f64);
            plain_count += plain.integrate(oscillator, start, &mut y_plain, end).unwrap().rhs_evaluations;
            handing_count += handing.integrate_with_derivative(oscillator, start, &mut y_handing, end, &mut derivative).unwrap().rhs_evaluations;
            assert_eq!(y_plain, y_handing, "call {k}");
            assert_eq!(derivative, Some(oscillator(end, &y_handing).unwrap()));
        }
        assert_eq!(handing_count, plain_count - 9, "every call after the first skips its first stage");
    }

    #[test]
    fn fifth_order_global_convergence() {
        // y' = y·cos t, y(0) = 1: y = exp(sin t).
        fn f(t: f64, y: &Vector1<f64>) -> Result<Vector1<f64>, RhsError> {
            Ok(y * t.cos())
        }
        let exact = 3.0f64.sin().exp();
        let errors: Vec<f64> = [10, 20, 40, 80].iter().map(|&n| (fixed_steps(f, Vector1::new(1.0), 3.0, n)[0] - exact).abs()).collect();
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            println!("exp(sin t): observed global order {order:.3}");
            assert!((order - 5.0).abs() < 0.35, "observed order {order}, errors {errors:?}");
        }
        let osc: Vec<f64> = [20, 40, 80]
            .iter()
            .map(|&n| (fixed_steps(oscillator, Vector2::new(1.0, 0.0), 5.0, n) - Vector2::new(5.0f64.cos(), -5.0f64.sin())).norm())
            .collect();
        for pair in osc.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!((order - 5.0).abs() < 0.35, "observed order {order}, errors {osc:?}");
        }
    }

    #[test]
    fn dense_output_is_fourth_order() {
        // Interpolation error at mid-step shrinks like h^5 (local error of a 4th-order interpolant).
        let options = SolverOptions::default();
        let mut errors = Vec::new();
        for h in [0.4, 0.2, 0.1, 0.05] {
            let y0 = Vector2::new(1.0, 0.0);
            let mut count = 0;
            let k1 = oscillator(0.0, &y0).unwrap();
            let trial = attempt(&mut oscillator, &options, 0.0, &y0, &k1, h, &mut count).unwrap();
            let dense = Dense::new(0.0, h, &y0, &k1, &trial);
            let mut worst = 0.0f64;
            for theta in [0.25, 0.5, 0.7] {
                let t = theta * h;
                worst = worst.max((dense.at(t) - Vector2::new(t.cos(), -t.sin())).norm());
            }
            // The ends reproduce the step.
            assert_eq!(dense.at(0.0), y0);
            assert!((dense.at(h) - trial.y_new).norm() < 1e-15);
            errors.push(worst);
        }
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!(order > 4.6, "interpolant local order {order}, errors {errors:?}");
        }
    }

    #[test]
    fn error_is_proportional_to_tolerance() {
        let mut previous = None;
        for tol in [1e-6, 1e-8, 1e-10] {
            let mut solver = Dopri5::new(SolverOptions { rtol: tol, atol: tol, ..SolverOptions::default() });
            let mut y = Vector2::new(1.0, 0.0);
            solver.integrate(oscillator, 0.0, &mut y, 20.0).unwrap();
            let error = (y - Vector2::new(20.0f64.cos(), -20.0f64.sin())).norm();
            assert!(error < 200.0 * tol, "tol {tol}: error {error}");
            if let Some(p) = previous {
                let ratio: f64 = p / error;
                // Two decades of tolerance give roughly two decades of error.
                assert!(ratio > 30.0 && ratio < 300.0, "ratio {ratio}");
            }
            previous = Some(error);
        }
    }

    #[test]
    fn end_point_is_hit_exactly_and_step_is_reused() {
        let mut solver = Dopri5::new(SolverOptions::default());
        let mut y = Vector2::new(1.0, 0.0);
        let mut t = 0.0;
        let mut evaluations = Vec::new();
        for k in 1..=1000 {
            let end = k as f64 * 1e-3;
            let report = solver.integrate(oscillator, t, &mut y, end).unwrap();
            assert_eq!(report.time.to_bits(), end.to_bits());
            evaluations.push(report.rhs_evaluations);
            t = end;
        }
        // After the first call (which estimates the step), each 1 ms call takes one step: 1 + 6 evaluations.
        assert!(evaluations[1..].iter().all(|&n| n == 7), "{:?}", &evaluations[..10]);
        assert!((y - Vector2::new(1.0f64.cos(), -1.0f64.sin())).norm() < 1e-9);
        // An awkward end point is still reached bit-exactly.
        let mut y = Vector2::new(1.0, 0.0);
        let report = Dopri5::new(SolverOptions::default()).integrate(oscillator, 0.1, &mut y, 0.1 + 1.0 / 3.0).unwrap();
        assert_eq!(report.time, 0.1 + 1.0 / 3.0);
    }

    #[test]
    fn failures_are_errors_and_leave_the_state_alone() {
        let mut solver = Dopri5::new(SolverOptions::default());
        let y0 = Vector2::new(1.0, 0.0);
        let mut y = y0;
        let failing = |t: f64, y: &Vector2<f64>| if t > 0.5 { Err(RhsError("broken")) } else { oscillator(t, y) };
        let result = solver.integrate(failing, 0.0, &mut y, 1.0);
        assert!(matches!(result, Err(SolverError::Rhs { reason: "broken", .. })), "{result:?}");
        assert_eq!(y, y0);
        // Blow-up y' = y², y(0) = 1 at t = 1: the step collapses.
        let mut y = Vector1::new(1.0);
        let result = Dopri5::new(SolverOptions::default()).integrate(|_, y: &Vector1<f64>| Ok(Vector1::new(y[0] * y[0])), 0.0, &mut y, 2.0);
        assert!(result.is_err(), "{result:?}");
        assert_eq!(y[0], 1.0);
        // NaN from the RHS.
        let mut y = Vector1::new(1.0);
        let result = Dopri5::new(SolverOptions::default()).integrate(|t, _: &Vector1<f64>| Ok(Vector1::new(if t > 0.3 { f64::NAN } else { 1.0 })), 0.0, &mut y, 1.0);
        assert!(matches!(result, Err(SolverError::NonFinite { .. }) | Err(SolverError::StepSizeUnderflow { .. })), "{result:?}");
        // Step budget.
        let mut y = Vector2::new(1.0, 0.0);
        let result = Dopri5::new(SolverOptions { max_steps: 3, ..SolverOptions::default() }).integrate(oscillator, 0.0, &mut y, 100.0);
        assert!(matches!(result, Err(SolverError::TooManySteps { .. })), "{result:?}");
        // Bad interval.
        assert!(Dopri5::new(SolverOptions::default()).integrate(oscillator, 1.0, &mut y, 0.0).is_err());
    }

    #[test]
    fn falling_ball_hits_the_floor_at_the_analytic_time() {
        // Height and velocity under gravity; the floor is g(y) = height.
        let gravity = 9.81;
        let (height, velocity) = (2.0, 1.5);
        let falling = |_t: f64, y: &Vector2<f64>| Ok(Vector2::new(y[1], -gravity));
        let impact = (velocity + (velocity * velocity + 2.0 * gravity * height).sqrt()) / gravity;
        let mut solver = Dopri5::new(SolverOptions::default());
        let mut y = Vector2::new(height, velocity);
        let report = solver.integrate_until_event(falling, |_t, y: &Vector2<f64>| y[0], EventDirection::Falling, 0.0, &mut y, 10.0).unwrap();
        let t_event = report.event.expect("the ball must hit the floor");
        println!("impact at {t_event}, analytic {impact}, error {:.2e}", t_event - impact);
        assert!((t_event - impact).abs() < 1e-11, "event {t_event} vs {impact}");
        assert!(y[0].abs() < 1e-10 && y[0] <= 1e-15, "height at the event {}", y[0]);
        assert!((y[1] - (velocity - gravity * impact)).abs() < 1e-9);
        // The rising direction ignores it; the call then reaches its end.
        let mut y = Vector2::new(height, velocity);
        let report = Dopri5::new(SolverOptions::default())
            .integrate_until_event(falling, |_t, y: &Vector2<f64>| y[0], EventDirection::Rising, 0.0, &mut y, 3.0)
            .unwrap();
        assert_eq!(report.event, None);
        assert_eq!(report.time, 3.0);
        // Restarting at the event does not report it again.
        let mut y = Vector2::new(0.0, -1.0);
        let report = solver.integrate_until_event(falling, |_t, y: &Vector2<f64>| y[0], EventDirection::Falling, t_event, &mut y, t_event + 0.1).unwrap();
        assert_eq!(report.event, None);
    }
}
