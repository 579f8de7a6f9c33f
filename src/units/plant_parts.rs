//! What the planar and the spatial FlexArm share: the start-value and integrator blocks of
//! their tables, the workpiece surface's block, and the doStep integration with contact events.
use super::checks::{finite_nonneg, finite_positive, invalid};
use super::table::{TableBuilder, Values};
use super::{LogEntry, UnitError};
use crate::arm::{ArmState, Contact, Surface, drive::JointDrive};
use serde::{Deserialize, Serialize};
use crate::solver::{Dopri5, EventDirection, RhsError, SolverOptions, State};
use nalgebra::SVector;

/// Defaults of the solver parameters.
pub const DEFAULT_RTOL: f64 = 1e-10;
pub const DEFAULT_ATOL: f64 = 1e-12;
pub const DEFAULT_MAX_STEPS: i32 = 100_000;
/// Large enough not to cost anything in free motion at the usual communication steps.
pub const DEFAULT_MAX_STEP: f64 = 1e-3;
/// Most contact events located in one doStep before it is discarded (chattering).
const MAX_EVENTS_PER_STEP: usize = 1000;

const AXES: [&str; 3] = ["x", "y", "z"];

/// Value references of the start values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StartLayout {
    pub q_start: Vec<u32>,
    pub dq_start: Vec<u32>,
    pub qm_start_relaxed: u32,
    pub qm_start_static: u32,
    pub qm_start: Vec<u32>,
    pub dqm_start: Vec<u32>,
}

impl StartLayout {
    /// `angle` gives joint i's default start angle, `describe` the words for `q_start[k]`.
    pub fn add(b: &mut TableBuilder, n: usize, angle: &dyn Fn(usize) -> f64, describe: &dyn Fn(usize) -> String) -> Self {
        let per_joint = |b: &mut TableBuilder, add: &dyn Fn(&mut TableBuilder, usize) -> u32| -> Vec<u32> { (1..=n).map(|k| add(b, k)).collect() };
        let q_start = per_joint(b, &|b, k| b.parameter(format!("q_start[{k}]"), Some("rad"), angle(k - 1), describe(k)).display_unit("deg").vr());
        let dq_start = per_joint(b, &|b, k| b.parameter(format!("dq_start[{k}]"), Some("rad/s"), 0.0, format!("Initial rate of joint {k} (link side)")).display_unit("deg/s").vr());
        let qm_start_relaxed = b
            .boolean_parameter(
                "qm_start_relaxed",
                true,
                "true: every elastic joint starts with its spring relaxed (motor angle and rate equal to the link's; qm_start and dqm_start are ignored); false: the motors start at qm_start, dqm_start",
            )
            .vr();
        let qm_start_static = b
            .boolean_parameter(
                "qm_start_static",
                false,
                "true: every elastic joint's motor starts where its spring holds the link still under gravity, qm = q + G_i(q)/K_i, at the link's rate (overrides qm_start_relaxed and qm_start); the static start for an arm with gravity",
            )
            .vr();
        let qm_start = per_joint(b, &|b, k| {
            b.parameter(format!("qm_start[{k}]"), Some("rad"), angle(k - 1), format!("Initial motor angle of joint {k} (elastic joint, qm_start_relaxed = false)")).display_unit("deg").vr()
        });
        let dqm_start = per_joint(b, &|b, k| {
            b.parameter(format!("dqm_start[{k}]"), Some("rad/s"), 0.0, format!("Initial motor rate of joint {k} (elastic joint, qm_start_relaxed = false)")).display_unit("deg/s").vr()
        });
        StartLayout { q_start, dq_start, qm_start_relaxed, qm_start_static, qm_start, dqm_start }
    }

    /// The start state. `gravity_torques(q)` is needed only for `qm_start_static`: at rest an
    /// elastic joint's link side reads K (q_m − q) = G(q) (a rigid one needs its motor torque,
    /// which only a controller can supply).
    pub fn read<const N: usize>(&self, values: &Values, drives: &[JointDrive; N], gravity_torques: impl Fn(&SVector<f64, N>) -> SVector<f64, N>) -> Result<ArmState<f64, N>, UnitError> {
        let read = |vrs: &[u32], name: &str, needed: &dyn Fn(usize) -> bool| -> Result<SVector<f64, N>, UnitError> {
            let mut v = SVector::<f64, N>::zeros();
            for i in 0..N {
                v[i] = values.get(vrs[i]);
                if needed(i) && !v[i].is_finite() {
                    return Err(invalid(&format!("{name}[{}]", i + 1), v[i], "finite"));
                }
            }
            Ok(v)
        };
        let q = read(&self.q_start, "q_start", &|_| true)?;
        let dq = read(&self.dq_start, "dq_start", &|_| true)?;
        let static_start = values.flag(self.qm_start_static);
        let relaxed = values.flag(self.qm_start_relaxed) || static_start;
        let given = |i: usize| !relaxed && drives[i].elastic;
        let qm_given = read(&self.qm_start, "qm_start", &given)?;
        let dqm_given = read(&self.dqm_start, "dqm_start", &given)?;
        let hold = if static_start { gravity_torques(&q) } else { SVector::zeros() };
        let qm = SVector::from_fn(|i, _| if given(i) { qm_given[i] } else if drives[i].elastic { q[i] + hold[i] / drives[i].stiffness } else { q[i] });
        let dqm = SVector::from_fn(|i, _| if given(i) { dqm_given[i] } else { dq[i] });
        Ok(ArmState { q, dq, qm, dqm })
    }

    /// A motor start value set while `qm_start_relaxed` is true has no effect: say so rather
    /// than let the user believe the spring starts deflected. `angle` as given to [`Self::add`].
    pub fn warn_ignored_motor_start(&self, values: &Values, drives: &[JointDrive], angle: &dyn Fn(usize) -> f64, log: &mut Vec<LogEntry>) {
        if !values.flag(self.qm_start_relaxed) && !values.flag(self.qm_start_static) {
            return;
        }
        for i in (0..drives.len()).filter(|&i| drives[i].elastic) {
            if values.get(self.qm_start[i]) != angle(i) || values.get(self.dqm_start[i]) != 0.0 {
                log.push(LogEntry {
                    category: "logStatusWarning",
                    message: format!(
                        "qm_start[{k}] / dqm_start[{k}] are ignored because qm_start_relaxed or qm_start_static is true: motor {k} starts from the link's angle and rate",
                        k = i + 1
                    ),
                });
            }
        }
    }
}

/// Value references of the integrator's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SolverLayout {
    pub rtol: u32,
    pub atol: u32,
    pub max_steps: u32,
    pub max_step: u32,
}

impl SolverLayout {
    pub fn add(b: &mut TableBuilder) -> Self {
        let rtol = b.parameter("solver.rtol", Some("1"), DEFAULT_RTOL, "Relative tolerance of the DOPRI5 integrator inside doStep").min(0.0).vr();
        let atol = b.parameter("solver.atol", Some("1"), DEFAULT_ATOL, "Absolute tolerance of the integrator (on angles in rad and rates in rad/s alike)").min(0.0).vr();
        let max_steps = b
            .integer_parameter("solver.max_steps", DEFAULT_MAX_STEPS, "Most integrator steps (accepted + rejected) in one doStep; more makes the step fail (fmi2Discard)")
            .min(1.0)
            .vr();
        let max_step = b
            .parameter(
                "solver.max_step",
                Some("s"),
                DEFAULT_MAX_STEP,
                "Largest internal step: bounds how far the integrator looks between two checks of the contact, so that a touch and a release within one step are not missed",
            )
            .min(0.0)
            .vr();
        SolverLayout { rtol, atol, max_steps, max_step }
    }

    pub fn read(&self, values: &Values) -> Result<SolverOptions, UnitError> {
        let max_step = finite_positive(values, self.max_step, "solver.max_step")?;
        let rtol = finite_nonneg(values, self.rtol, "solver.rtol")?;
        let atol = finite_nonneg(values, self.atol, "solver.atol")?;
        let max_steps = values.get(self.max_steps);
        if rtol == 0.0 && atol == 0.0 {
            return Err(invalid("solver.atol", atol, "> 0 when solver.rtol = 0"));
        }
        if !(max_steps >= 1.0 && max_steps.fract() == 0.0 && max_steps <= i32::MAX as f64) {
            return Err(invalid("solver.max_steps", max_steps, "an integer >= 1"));
        }
        Ok(SolverOptions { rtol, atol, max_steps: max_steps as usize, max_step, ..SolverOptions::default() })
    }
}

/// Value references of the workpiece surface's parameters (a half-plane for D = 2, a
/// half-space for D = 3).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SurfaceLayout<const D: usize> {
    pub enabled: u32,
    pub point: [u32; D],
    pub normal: [u32; D],
    pub stiffness: u32,
    pub damping: u32,
    pub friction: u32,
    pub friction_velocity: u32,
}

impl<const D: usize> SurfaceLayout<D> {
    pub fn add(b: &mut TableBuilder) -> Self {
        let vector = |b: &mut TableBuilder, name: &str, start: &dyn Fn(usize) -> f64, unit: &'static str, what: &str| -> [u32; D] {
            std::array::from_fn(|k| b.parameter(format!("surface.{name}[{}]", k + 1), Some(unit), start(k), format!("{what}, {} component", AXES[k])).vr())
        };
        let (shape, up) = if D == 2 { ("half-plane", "y") } else { ("half-space", "z") };
        SurfaceLayout {
            enabled: b.boolean_parameter("surface.enabled", false, format!("A workpiece surface ({shape}) that the tip can touch (thesis ch. 4)")).vr(),
            point: vector(b, "point", &|_| 0.0, "m", "A point on the surface"),
            normal: vector(
                b,
                "normal",
                &|k| if k + 1 == D { 1.0 } else { 0.0 },
                "1",
                &format!("Unit normal of the surface, pointing out of the material into free space (default: the floor {up} <= 0)"),
            ),
            stiffness: b.parameter("surface.stiffness", Some("N/m"), 1e5, "Contact stiffness k of Hunt-Crossley's F_n = k d (1 + c d')").min(0.0).vr(),
            damping: b.parameter("surface.damping", Some("s/m"), 0.2, "Hunt-Crossley damping c; F_n is clamped at >= 0, so the surface never pulls").min(0.0).vr(),
            friction: b.parameter("surface.friction", Some("1"), 0.0, "Coulomb friction coefficient along the surface").min(0.0).vr(),
            friction_velocity: b
                .parameter("surface.friction_velocity", Some("m/s"), 1e-3, "Tangential speed of the tanh smoothing of the surface friction")
                .min(0.0)
                .vr(),
        }
    }

    /// The surface, `None` if disabled. Its parameters are validated either way: a forbidden
    /// value is an error whether or not the surface is used.
    pub fn read(&self, values: &Values) -> Result<Option<Surface<D>>, UnitError> {
        let vector = |vrs: &[u32; D]| SVector::<f64, D>::from_fn(|k, _| values.get(vrs[k]));
        let surface = Surface {
            point: vector(&self.point),
            normal: vector(&self.normal),
            stiffness: values.get(self.stiffness),
            damping: values.get(self.damping),
            friction: values.get(self.friction),
            friction_velocity: values.get(self.friction_velocity),
        };
        surface.validate("surface.").map_err(UnitError::Error)?;
        Ok(values.flag(self.enabled).then_some(surface))
    }
}

/// The checks a plant's doStep makes before it moves: initialized, a valid step, finite torques
/// (`tau[i]`, read from `vrs`); the torques.
pub fn step_torques<const N: usize>(initialized: bool, values: &Values, vrs: &[u32], (time, step_size, start_time): (f64, f64, f64)) -> Result<SVector<f64, N>, UnitError> {
    if !initialized {
        return Err(UnitError::Error("doStep before initialization".into()));
    }
    if !(step_size >= 0.0 && step_size.is_finite() && time.is_finite()) {
        return Err(UnitError::Error(format!("invalid communication step: t = {}, h = {step_size}", start_time + time)));
    }
    let mut tau = SVector::<f64, N>::zeros();
    for i in 0..N {
        tau[i] = values.get(vrs[i]);
        if !tau[i].is_finite() {
            return Err(UnitError::Error(format!("tau[{}] = {} is invalid: it must be finite", i + 1, tau[i])));
        }
    }
    Ok(tau)
}

/// The derivative of the state at the end of the last doStep under its torques (DOPRI5's last
/// stage), reused as the next step's first stage when the torques are the same bit for bit.
pub type LastStage<const N: usize> = Option<(SVector<f64, N>, State<N, 4>)>;

/// What a doStep changes: the state, the integrator's step-size memory, the contact flag,
/// the peak contact force and the cached last stage. Returned only for a step that succeeded,
/// so a failed one changes nothing.
pub struct Advanced<const N: usize> {
    pub y: State<N, 4>,
    pub solver: Dopri5,
    pub in_contact: bool,
    pub peak_force: f64,
    pub last_stage: LastStage<N>,
}

/// The contact seen by the integration: the penetration of a packed state and the magnitude of
/// the contact force there.
pub struct ContactWatch<'a, const N: usize> {
    pub penetration: &'a dyn Fn(&State<N, 4>) -> f64,
    pub force_magnitude: &'a dyn Fn(&State<N, 4>) -> f64,
}

/// Integrates the packed state (columns q, q̇, q_m, q̇_m) from `time` to `end` under the held
/// torques `tau`. Without a surface it reuses the last stage; with one it locates every contact
/// onset and separation as an event (logged with the absolute time `start_time + t`), restarts
/// the step control there, and tracks the peak contact force at the integrator's own steps.
#[allow(clippy::too_many_arguments)]
pub fn advance<const N: usize>(
    solver: &Dopri5,
    y: &State<N, 4>,
    in_contact: bool,
    last_stage: &LastStage<N>,
    tau: &SVector<f64, N>,
    (time, end, start_time): (f64, f64, f64),
    rhs: impl Fn(f64, &State<N, 4>) -> Result<State<N, 4>, RhsError>,
    contact: Option<ContactWatch<'_, N>>,
    log: &mut Vec<LogEntry>,
) -> Result<Advanced<N>, UnitError> {
    let absolute = |t: f64| start_time + t;
    let failed = |e: crate::solver::SolverError| UnitError::Discard(format!("the step from t = {} to {} failed: {e}", absolute(time), absolute(end)));
    let mut solver = solver.clone();
    let mut y = *y;
    let mut in_contact = in_contact;
    let Some(contact) = contact else {
        let same_torques = |held: &SVector<f64, N>| held.iter().zip(tau.iter()).all(|(a, b)| a.to_bits() == b.to_bits());
        let mut derivative = last_stage.filter(|(held, _)| same_torques(held)).map(|(_, k)| k);
        solver.integrate_with_derivative(rhs, time, &mut y, end, &mut derivative).map_err(failed)?;
        return Ok(Advanced { y, solver, in_contact, peak_force: 0.0, last_stage: derivative.map(|k| (*tau, k)) });
    };
    // The event function is evaluated at the end of every accepted internal step: there the
    // peak force is tracked too, at the integrator's own resolution.
    let mut peak_force = (contact.force_magnitude)(&y);
    let mut watch = |_t: f64, y: &State<N, 4>| {
        let d = (contact.penetration)(y);
        if d > 0.0 {
            peak_force = peak_force.max((contact.force_magnitude)(y));
        }
        d
    };
    let mut t = time;
    let mut events = 0;
    while t < end {
        let report = solver.integrate_until_event(&rhs, &mut watch, EventDirection::Either, t, &mut y, end).map_err(failed)?;
        let Some(at) = report.event else { break };
        events += 1;
        if events > MAX_EVENTS_PER_STEP {
            return Err(UnitError::Discard(format!(
                "more than {MAX_EVENTS_PER_STEP} contact events between t = {} and {} (chattering contact)",
                absolute(time),
                absolute(end)
            )));
        }
        let d = (contact.penetration)(&y);
        in_contact = if d != 0.0 { d > 0.0 } else { !in_contact };
        log.push(LogEntry {
            category: "logEvents",
            message: format!("t = {:.12}: contact {} (penetration {d:.3e} m)", absolute(at), if in_contact { "onset" } else { "separation" }),
        });
        // The force law changes its form at the crossing: restart the step control.
        solver.reset();
        t = at;
    }
    Ok(Advanced { y, solver, in_contact, peak_force, last_stage: None })
}

pub fn pack<const N: usize>(state: &ArmState<f64, N>) -> State<N, 4> {
    let mut y = State::<N, 4>::zeros();
    y.set_column(0, &state.q);
    y.set_column(1, &state.dq);
    y.set_column(2, &state.qm);
    y.set_column(3, &state.dqm);
    y
}

pub fn unpack<const N: usize>(y: &State<N, 4>) -> ArmState<f64, N> {
    ArmState { q: y.column(0).into_owned(), dq: y.column(1).into_owned(), qm: y.column(2).into_owned(), dqm: y.column(3).into_owned() }
}

/// The packed state's derivative from the link and motor accelerations: for a rigid joint
/// the motor's columns mirror the link's exactly, so that q_m = q, q̇_m = q̇ hold bit for bit.
#[inline]
pub fn packed_derivative<const N: usize>(state: &ArmState<f64, N>, elastic: impl Fn(usize) -> bool, link_acceleration: &SVector<f64, N>, motor_acceleration: &SVector<f64, N>) -> State<N, 4> {
    let mut derivative = State::<N, 4>::zeros();
    for i in 0..N {
        derivative[(i, 0)] = state.dq[i];
        derivative[(i, 1)] = link_acceleration[i];
        if elastic(i) {
            derivative[(i, 2)] = state.dqm[i];
            derivative[(i, 3)] = motor_acceleration[i];
        } else {
            derivative[(i, 2)] = state.dq[i];
            derivative[(i, 3)] = link_acceleration[i];
        }
    }
    derivative
}

/// The mechanics a plant integrates, planar (the tip in a plane, D = 2) or spatial (D = 3).
pub trait Mechanism<const N: usize, const D: usize>: Clone + std::fmt::Debug + Send + 'static {
    fn drives(&self) -> [JointDrive; N];
    /// Joint i is elastic (asked at every stage: cheaper than building the drives).
    fn elastic(&self, i: usize) -> bool;
    /// G(q), for the static start.
    fn gravity_torques(&self, q: &SVector<f64, N>) -> SVector<f64, N>;
    /// Link and motor accelerations with the plant's stick–slip friction and a force on the tip.
    fn plant_accelerations(&self, state: &ArmState<f64, N>, tau: &SVector<f64, N>, tip_force: &SVector<f64, D>) -> Option<(SVector<f64, N>, SVector<f64, N>)>;
    /// The tip's position and velocity (the contact force's arguments).
    fn tip_motion(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> (SVector<f64, D>, SVector<f64, D>);
    /// The tip's position alone (the contact event's argument).
    fn tip_position(&self, q: &SVector<f64, N>) -> SVector<f64, D>;
    /// The inertia matrix is invertible at q.
    fn regular_at(&self, q: &SVector<f64, N>) -> bool;
}

/// What either plant keeps between calls: the model read at initialization, the surface, the
/// state, the contact flag and the integrator with its step-size memory.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlantCore<const N: usize, const D: usize, A> {
    pub arm: A,
    pub surface: Option<Surface<D>>,
    pub state: ArmState<f64, N>,
    /// The tip is inside the surface (toggled at each located crossing).
    pub in_contact: bool,
    pub solver: Dopri5,
    pub initialized: bool,
    /// The experiment's start time: the unit integrates in time since the start (the dynamics
    /// do not depend on time), and names absolute times in its messages.
    pub start_time: f64,
    /// The torques of the last doStep and the state derivative at its end (DOPRI5's last
    /// stage): a cache of a pure function of the state, so a restored FMU state simply starts
    /// without it.
    #[serde(skip)]
    pub last_stage: LastStage<N>,
}

/// The force of the surface (if any) on the tip of the arm in `state`.
pub fn contact<const N: usize, const D: usize, A: Mechanism<N, D>>(arm: &A, surface: Option<&Surface<D>>, state: &ArmState<f64, N>) -> Contact<D> {
    match surface {
        None => Contact::default(),
        Some(surface) => {
            let (tip, tip_velocity) = arm.tip_motion(&state.q, &state.dq);
            surface.contact(&tip, &tip_velocity)
        }
    }
}

/// The derivative of the packed state (columns q, q̇, q_m, q̇_m); the contact force is a
/// function of the state, evaluated at every stage.
pub fn state_derivative<const N: usize, const D: usize, A: Mechanism<N, D>>(arm: &A, surface: Option<&Surface<D>>, y: &State<N, 4>, tau: &SVector<f64, N>) -> Result<State<N, 4>, RhsError> {
    let state = unpack(y);
    let tip_force = contact(arm, surface, &state).force;
    let (link_acceleration, motor_acceleration) = arm.plant_accelerations(&state, tau, &tip_force).ok_or(RhsError("the inertia matrix is not positive definite"))?;
    Ok(packed_derivative(&state, |i| arm.elastic(i), &link_acceleration, &motor_acceleration))
}

impl<const N: usize, const D: usize, A: Mechanism<N, D>> PlantCore<N, D, A> {
    pub fn new(arm: A) -> Self {
        PlantCore {
            arm,
            surface: None,
            state: ArmState { q: SVector::zeros(), dq: SVector::zeros(), qm: SVector::zeros(), dqm: SVector::zeros() },
            in_contact: false,
            solver: Dopri5::new(SolverOptions::default()),
            initialized: false,
            start_time: 0.0,
            last_stage: None,
        }
    }

    /// Initialization from the parameters read: the start state (`angle`: the default start
    /// angles, for the warning about ignored motor starts), checked to be regular.
    #[allow(clippy::too_many_arguments)]
    pub fn start(&mut self, values: &Values, start: &StartLayout, angle: &dyn Fn(usize) -> f64, arm: A, surface: Option<Surface<D>>, options: SolverOptions, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let drives = arm.drives();
        let state = start.read(values, &drives, |q| arm.gravity_torques(q))?;
        start.warn_ignored_motor_start(values, &drives, angle, log);
        if !arm.regular_at(&state.q) {
            return Err(UnitError::Error("the inertia matrix is not positive definite at the start configuration".into()));
        }
        self.in_contact = surface.is_some_and(|surface| surface.penetration(&arm.tip_position(&state.q)) > 0.0);
        *self = PlantCore { arm, surface, state, in_contact: self.in_contact, solver: Dopri5::new(options), initialized: true, start_time, last_stage: None };
        Ok(())
    }

    /// doStep: the torques from `tau` (checked), then [`advance`]; returns the peak contact
    /// force within the step. On error nothing changes.
    pub fn step(&mut self, values: &Values, tau: &[u32], time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<f64, UnitError> {
        let tau = step_torques::<N>(self.initialized, values, tau, (time, step_size, self.start_time))?;
        let (arm, surface) = (&self.arm, self.surface.as_ref());
        let rhs = |_t: f64, y: &State<N, 4>| state_derivative(arm, surface, y, &tau);
        let penetration = |y: &State<N, 4>| surface.map_or(0.0, |surface| surface.penetration(&arm.tip_position(&y.column(0).into_owned())));
        let force_magnitude = |y: &State<N, 4>| contact(arm, surface, &unpack(y)).force.norm();
        let watch = surface.map(|_| ContactWatch { penetration: &penetration, force_magnitude: &force_magnitude });
        let Advanced { y, solver, in_contact, peak_force, last_stage } =
            advance(&self.solver, &pack(&self.state), self.in_contact, &self.last_stage, &tau, (time, time + step_size, self.start_time), rhs, watch, log)?;
        self.solver = solver;
        self.last_stage = last_stage;
        self.state = unpack(&y);
        self.in_contact = in_contact;
        Ok(peak_force)
    }
}
