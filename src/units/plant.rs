//! The FlexArm plant: the planar N-joint arm with any mix of elastic and rigid joints, driven by
//! motor torques held constant over each communication step (zero-order hold) and integrated
//! with the adaptive DOPRI5 solver inside doStep.
//!
//! The variable table and the value references the unit uses come from one function,
//! [`table`], so they cannot disagree. Start-value conventions:
//! - `qm_start_relaxed = true` (default): every elastic joint starts with its spring relaxed,
//!   motor angle and rate equal to the link's (`qm_start[i]`, `dqm_start[i]` are ignored);
//!   `false`: the motors start at `qm_start[i]`, `dqm_start[i]`.
//! - For a rigid joint the motor coordinates are the link's, always.
//!
//! State vector inside the solver: an `N × 4` matrix with columns q, q̇, q_m, q̇_m. For a rigid
//! joint the derivative of (q_m, q̇_m) is copied from the link's, so they stay bit-identical.
use crate::math::portable;
use super::arm_table::{ArmRole, ArmTable, PLANT_ROWS};
use super::checks::{finite_nonneg, finite_positive, invalid};
use super::table::{DefaultExperiment, ModelSpec, TableBuilder, UnitDoc, Values, standard_log_categories};
use super::{LogEntry, Unit, UnitError};
use crate::arm::{self, ArmParams, ArmState, Contact, Surface};
use crate::solver::{Dopri5, EventDirection, RhsError, SolverOptions, State};
use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};

/// Value references of every variable of the plant for a given number of joints; index i of a
/// per-joint list is joint i+1.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlantLayout {
    pub joints: usize,
    /// Number of variables in the table (for checking the `Values` handed in).
    pub variable_count: usize,
    /// Every row of the arm parameters, unprefixed.
    pub arm: ArmTable,
    pub q_start: Vec<u32>,
    pub dq_start: Vec<u32>,
    pub qm_start_relaxed: u32,
    pub qm_start_static: u32,
    pub qm_start: Vec<u32>,
    pub dqm_start: Vec<u32>,
    pub rtol: u32,
    pub atol: u32,
    pub max_steps: u32,
    pub max_step: u32,
    pub surface: SurfaceLayout,
    pub tau: Vec<u32>,
    pub q: Vec<u32>,
    pub dq: Vec<u32>,
    pub qm: Vec<u32>,
    pub dqm: Vec<u32>,
    pub tip: [u32; 2],
    pub tip_velocity: [u32; 2],
    pub spring_torque: Vec<u32>,
    pub energy: u32,
    pub contact_force: [u32; 2],
    pub peak_contact_force: u32,
    pub penetration: u32,
    pub in_contact: u32,
}

/// Value references of the workpiece surface's parameters.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SurfaceLayout {
    pub enabled: u32,
    pub point: [u32; 2],
    pub normal: [u32; 2],
    pub stiffness: u32,
    pub damping: u32,
    pub friction: u32,
    pub friction_velocity: u32,
}

impl SurfaceLayout {
    fn add(b: &mut TableBuilder) -> Self {
        let xy = |b: &mut TableBuilder, name: &str, start: [f64; 2], unit: &'static str, what: &str| -> [u32; 2] {
            std::array::from_fn(|k| b.parameter(format!("surface.{name}[{}]", k + 1), Some(unit), start[k], format!("{what}, {} component", ["x", "y"][k])).vr())
        };
        SurfaceLayout {
            enabled: b.boolean_parameter("surface.enabled", false, "A workpiece surface (half-plane) that the tip can touch (thesis ch. 4)").vr(),
            point: xy(b, "point", [0.0, 0.0], "m", "A point on the surface"),
            normal: xy(b, "normal", [0.0, 1.0], "1", "Unit normal of the surface, pointing out of the material into free space (default: the floor y <= 0)"),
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
    fn read(&self, values: &Values) -> Result<Option<Surface>, UnitError> {
        let xy = |vrs: &[u32; 2]| Vector2::new(values.get(vrs[0]), values.get(vrs[1]));
        let surface = Surface {
            point: xy(&self.point),
            normal: xy(&self.normal),
            stiffness: values.get(self.stiffness),
            damping: values.get(self.damping),
            friction: values.get(self.friction),
            friction_velocity: values.get(self.friction_velocity),
        };
        surface.validate("surface.").map_err(UnitError::Error)?;
        Ok(values.flag(self.enabled).then_some(surface))
    }
}

/// Default relative joint angles: the thesis start [60°, −120°, 60°] for three joints; in
/// general 60° for the first joint, then −120°, 60°, −120°, … (a folded, non-singular pose).
pub fn default_start_angle(joint_index: usize) -> f64 {
    let degrees = match joint_index {
        0 => 60.0,
        i if i % 2 == 1 => -120.0,
        _ => 60.0,
    };
    degrees * std::f64::consts::PI / 180.0
}

/// The tip of the default start pose with the default (thesis) link lengths: the default
/// reference of the controllers' inputs, so that their defaults agree with the plant's.
pub fn default_tip(joints: usize) -> [f64; 2] {
    let length = ArmParams::<1>::thesis().length[0];
    let (mut theta, mut tip) = (0.0, [0.0; 2]);
    for i in 0..joints {
        theta += default_start_angle(i);
        let (sin, cos) = portable::sin_cos(theta);
        tip[0] += length * cos;
        tip[1] += length * sin;
    }
    tip
}

/// Defaults of the solver parameters.
pub const DEFAULT_RTOL: f64 = 1e-10;
pub const DEFAULT_ATOL: f64 = 1e-12;
pub const DEFAULT_MAX_STEPS: i32 = 100_000;
/// Large enough not to cost anything in free motion at the usual communication steps.
pub const DEFAULT_MAX_STEP: f64 = 1e-3;
/// Most contact events located in one doStep before it is discarded (chattering).
const MAX_EVENTS_PER_STEP: usize = 1000;

/// The plant's table and the layout of its value references, from one builder run.
pub fn table(joints: usize) -> (ModelSpec, PlantLayout) {
    let n = joints;
    let mut b = TableBuilder::new();
    let per_joint = |b: &mut TableBuilder, add: &dyn Fn(&mut TableBuilder, usize) -> u32| -> Vec<u32> { (1..=n).map(|k| add(b, k)).collect() };

    let arm = ArmTable::add(&mut b, n, "", ArmRole::Plant, PLANT_ROWS);

    // Start values.
    let q_start = per_joint(&mut b, &|b, k| {
        b.parameter(format!("q_start[{k}]"), Some("rad"), default_start_angle(k - 1), format!("Initial angle of link {k} (relative to link {}, or to the x axis for link 1)", k - 1))
            .display_unit("deg")
            .vr()
    });
    let dq_start = per_joint(&mut b, &|b, k| b.parameter(format!("dq_start[{k}]"), Some("rad/s"), 0.0, format!("Initial rate of joint {k} (link side)")).display_unit("deg/s").vr());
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
    let qm_start = per_joint(&mut b, &|b, k| {
        b.parameter(format!("qm_start[{k}]"), Some("rad"), default_start_angle(k - 1), format!("Initial motor angle of joint {k} (elastic joint, qm_start_relaxed = false)"))
            .display_unit("deg")
            .vr()
    });
    let dqm_start = per_joint(&mut b, &|b, k| {
        b.parameter(format!("dqm_start[{k}]"), Some("rad/s"), 0.0, format!("Initial motor rate of joint {k} (elastic joint, qm_start_relaxed = false)"))
            .display_unit("deg/s")
            .vr()
    });

    // Integrator.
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
    let surface = SurfaceLayout::add(&mut b);

    // Inputs.
    let tau = per_joint(&mut b, &|b, k| b.input(format!("tau[{k}]"), Some("N.m"), 0.0, format!("Torque of motor {k} (on the link directly if joint {k} is rigid)")).vr());

    // Outputs.
    let q = per_joint(&mut b, &|b, k| b.output(format!("q[{k}]"), Some("rad"), format!("Angle of link {k} (relative)")).display_unit("deg").vr());
    let dq = per_joint(&mut b, &|b, k| b.output(format!("dq[{k}]"), Some("rad/s"), format!("Rate of joint {k} (link side)")).display_unit("deg/s").vr());
    let qm = per_joint(&mut b, &|b, k| b.output(format!("qm[{k}]"), Some("rad"), format!("Motor angle of joint {k} (equals q[{k}] if rigid)")).display_unit("deg").vr());
    let dqm = per_joint(&mut b, &|b, k| b.output(format!("dqm[{k}]"), Some("rad/s"), format!("Motor rate of joint {k} (equals dq[{k}] if rigid)")).display_unit("deg/s").vr());
    let tip = [b.output("tip[1]", Some("m"), "Tip position, x").vr(), b.output("tip[2]", Some("m"), "Tip position, y").vr()];
    let tip_velocity = [b.output("tip_velocity[1]", Some("m/s"), "Tip velocity, x").vr(), b.output("tip_velocity[2]", Some("m/s"), "Tip velocity, y").vr()];
    let spring_torque = per_joint(&mut b, &|b, k| {
        b.output(format!("spring_torque[{k}]"), Some("N.m"), format!("Torque of the spring-damper of joint {k} on its link, K(qm - q) + d(dqm - dq); 0 if rigid")).vr()
    });
    let energy = b.output("energy", Some("J"), "Mechanical energy: kinetic (links and rotors) + gravity potential + springs + surface compression").vr();
    let contact_force = [
        b.output("contact_force[1]", Some("N"), "Force of the surface on the tip, x").vr(),
        b.output("contact_force[2]", Some("N"), "Force of the surface on the tip, y").vr(),
    ];
    let peak_contact_force = b
        .output(
            "peak_contact_force",
            Some("N"),
            "Largest magnitude of the contact force during the last communication step, at the integrator's internal steps and located events (independent of the communication step, unlike samples of contact_force)",
        )
        .vr();
    let penetration = b.output("penetration", Some("m"), "Depth d of the tip inside the surface (negative: distance above it; 0 without a surface)").vr();
    let in_contact = b.boolean_output("in_contact", "The tip is inside the surface (d > 0)").vr();

    let variables = b.finish();
    let layout = PlantLayout {
        joints,
        variable_count: variables.len(),
        arm,
        q_start,
        dq_start,
        qm_start_relaxed,
        qm_start_static,
        qm_start,
        dqm_start,
        rtol,
        atol,
        max_steps,
        max_step,
        surface,
        tau,
        q,
        dq,
        qm,
        dqm,
        tip,
        tip_velocity,
        spring_torque,
        energy,
        contact_force,
        peak_contact_force,
        penetration,
        in_contact,
    };
    let spec = ModelSpec {
        model_identifier: "FlexArm".into(),
        model_name: "FlexArm".into(),
        description: format!(
            "Planar {joints}-link arm with elastic (Spong model) or rigid joints, viscous and Coulomb friction and gravity, \
             driven by motor torques (zero-order hold), integrated by an adaptive Dormand-Prince 5(4) solver inside doStep \
             (Z. Lin, Dynamic Control of Kinematically Redundant Manipulators, 1993, ch. 3)"
        ),
        variables,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 10.0, tolerance: DEFAULT_RTOL, step_size: 1e-3 },
        log_categories: standard_log_categories(true),
        tolerance_parameter: Some(rtol),
        doc: documentation(joints),
    };
    (spec, layout)
}

/// The plant's table for `joints` joints.
pub fn spec(joints: usize) -> ModelSpec {
    table(joints).0
}

/// The plant's value references for `joints` joints.
pub fn layout(joints: usize) -> PlantLayout {
    table(joints).1
}

fn documentation(joints: usize) -> UnitDoc {
    let eq = |label: &str, formula: &str, text: &str| (label.to_string(), formula.to_string(), text.to_string());
    UnitDoc {
        summary: format!(
            "FlexArm is a planar serial arm of {joints} links moving in a vertical or horizontal plane. Each joint is either \
             elastic (a torsional spring-damper between a motor rotor and the link, Spong's model) or rigid (the motor drives \
             the link directly, its rotor inertia added to the link's). The inputs are the motor torques, held constant over \
             each communication step; doStep integrates the equations of motion with an adaptive, error-controlled \
             Dormand-Prince 5(4) method (tolerances solver.rtol, solver.atol). Outputs are the link and motor angles and rates, \
             the tip position and velocity, the spring torques and the mechanical energy. Angles are relative: q[1] from the \
             x axis, q[i] from link i-1."
        ),
        equations: vec![
            eq(
                "3.2.1",
                "D(q) q'' + C(q, q') + G(q) = tau_link + J(q)^T F_tip",
                "Link dynamics. D = sum_i m_i J_ci^T J_ci + I_i (rotation of link i) [+ rotor inertia of rigid joints on the diagonal]; \
                 C = sum_i m_i J_ci^T (dJ_ci/dt) q'; G = -sum_i m_i J_ci^T g; F_tip = 0 (reserved for the contact surface).",
            ),
            eq(
                "3.5.2",
                "D_m qm'' + K (qm - q) + d (qm' - q') + F_f(qm') = tau",
                "Motor dynamics of an elastic joint; its link torque is tau_link = K (qm - q) + d (qm' - q'). For a rigid joint \
                 tau_link = tau - F_f(q') and qm = q.",
            ),
            eq(
                "friction",
                "F_f(w) = viscous * w + F_c,  F_c = coulomb * sign(w) if |w| >= coulomb_velocity, else clamp(tau - tau_link - viscous * w + D_m w / T, -coulomb, coulomb) (elastic motor, T = 0.01 s) or coulomb * w / coulomb_velocity (rigid joint)",
                "Viscous and stick-slip Coulomb friction: below coulomb_velocity a motor is held by up to coulomb (its residual rate decays with T) and a rigid joint creeps at most at coulomb_velocity.",
            ),
            eq(
                "3.2.13",
                "x = sum_j l_j (cos theta_j, sin theta_j),  theta_j = q_1 + ... + q_j;  x' = J(q) q'",
                "Tip position and velocity (outputs tip, tip_velocity).",
            ),
            eq(
                "energy",
                "E = 1/2 q'^T D(q) q' + 1/2 sum_elastic D_m qm'^2 - sum_i m_i g . p_ci + 1/2 sum_elastic K (qm - q)^2",
                "Mechanical energy (output energy); constant without torques, friction and damping.",
            ),
        ],
        example: concat!(
            "from fmpy import simulate_fmu\n",
            "result = simulate_fmu('FlexArm.fmu', stop_time=2.0, output_interval=1e-3,\n",
            "                      start_values={'tau[1]': 1.0, 'joint[2].elastic': False, 'gravity[2]': -9.81},\n",
            "                      output=['q[1]', 'q[2]', 'tip[1]', 'tip[2]', 'energy'])\n",
            "print(result['q[1]'][-1])\n",
        )
        .to_string(),
    }
}

/// The layout, recomputed for a deserialised unit (it is not part of the FMU state).
#[derive(Clone, Debug)]
struct Layout<const N: usize>(PlantLayout);

impl<const N: usize> Default for Layout<N> {
    fn default() -> Self {
        Self(layout(N))
    }
}

/// The FlexArm plant for N joints.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plant<const N: usize> {
    arm: ArmParams<N>,
    surface: Option<Surface>,
    state: ArmState<f64, N>,
    /// The tip is inside the surface (toggled at each located crossing).
    in_contact: bool,
    solver: Dopri5,
    initialized: bool,
    /// The experiment's start time: the unit integrates in time since the start (the dynamics
    /// do not depend on time), and names absolute times in its messages.
    start_time: f64,
    /// The torques of the last doStep and the state derivative at its end (DOPRI5's last stage):
    /// the next doStep's first stage if the torques are the same bit for bit. A cache of a pure
    /// function of the state, so a restored FMU state simply starts without it.
    #[serde(skip)]
    last_stage: Option<(SVector<f64, N>, State<N, 4>)>,
    #[serde(skip)]
    layout: Layout<N>,
}

/// The force of the surface (if any) on the tip of the arm in `state`.
pub fn contact<const N: usize>(arm: &ArmParams<N>, surface: Option<&Surface>, state: &ArmState<f64, N>) -> Contact {
    match surface {
        None => Contact::default(),
        Some(surface) => {
            let (tip, tip_velocity) = arm::fast::tip_motion(arm, &state.q, &state.dq);
            surface.contact(&tip, &tip_velocity)
        }
    }
}

/// The derivative of the packed state (columns q, q̇, q_m, q̇_m); the contact force is a
/// function of the state, evaluated at every stage.
pub fn state_derivative<const N: usize>(arm: &ArmParams<N>, surface: Option<&Surface>, y: &State<N, 4>, tau: &SVector<f64, N>) -> Result<State<N, 4>, RhsError> {
    let state = unpack(y);
    let tip_force = contact(arm, surface, &state).force;
    let (link_acceleration, motor_acceleration) =
        arm::fast::plant_accelerations(arm, &state, tau, &tip_force).ok_or(RhsError("the inertia matrix is not positive definite"))?;
    let mut derivative = State::<N, 4>::zeros();
    for i in 0..N {
        derivative[(i, 0)] = state.dq[i];
        derivative[(i, 1)] = link_acceleration[i];
        if arm.elastic[i] {
            derivative[(i, 2)] = state.dqm[i];
            derivative[(i, 3)] = motor_acceleration[i];
        } else {
            // Mirror the link exactly so that q_m = q, q̇_m = q̇ hold bit for bit.
            derivative[(i, 2)] = state.dq[i];
            derivative[(i, 3)] = link_acceleration[i];
        }
    }
    Ok(derivative)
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

impl<const N: usize> Plant<N> {
    /// The value references of this unit's variables.
    pub fn layout(&self) -> &PlantLayout {
        &self.layout.0
    }

    /// The physical parameters read at initialization.
    pub fn params(&self) -> &ArmParams<N> {
        &self.arm
    }

    /// The mechanical state (link and motor angles and rates).
    pub fn state(&self) -> &ArmState<f64, N> {
        &self.state
    }

    /// The integrator, with its step-size memory.
    pub fn solver(&self) -> &Dopri5 {
        &self.solver
    }

    /// A motor start value set while `qm_start_relaxed` is true has no effect: say so rather
    /// than let the user believe the spring starts deflected.
    fn warn_ignored_motor_start(&self, values: &Values, arm: &ArmParams<N>, log: &mut Vec<LogEntry>) {
        let l = &self.layout.0;
        if !values.flag(l.qm_start_relaxed) && !values.flag(l.qm_start_static) {
            return;
        }
        for i in (0..N).filter(|&i| arm.elastic[i]) {
            if values.get(l.qm_start[i]) != default_start_angle(i) || values.get(l.dqm_start[i]) != 0.0 {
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

    fn check_table(&self, values: &Values) -> Result<(), UnitError> {
        if values.0.len() != self.layout.0.variable_count {
            return Err(UnitError::Error(format!(
                "the value table has {} entries, the FlexArm plant for {N} joints has {}",
                values.0.len(),
                self.layout.0.variable_count
            )));
        }
        Ok(())
    }

    fn read_params(&self, values: &Values) -> Result<(ArmParams<N>, Option<Surface>, SolverOptions), UnitError> {
        let l = &self.layout.0;
        let arm = l.arm.read::<N>(values)?;
        let surface = l.surface.read(values)?;
        let max_step = finite_positive(values, l.max_step, "solver.max_step")?;
        let rtol = finite_nonneg(values, l.rtol, "solver.rtol")?;
        let atol = finite_nonneg(values, l.atol, "solver.atol")?;
        let max_steps = values.get(l.max_steps);
        if rtol == 0.0 && atol == 0.0 {
            return Err(invalid("solver.atol", atol, "> 0 when solver.rtol = 0"));
        }
        if !(max_steps >= 1.0 && max_steps.fract() == 0.0 && max_steps <= i32::MAX as f64) {
            return Err(invalid("solver.max_steps", max_steps, "an integer >= 1"));
        }
        let options = SolverOptions { rtol, atol, max_steps: max_steps as usize, max_step, ..SolverOptions::default() };
        Ok((arm, surface, options))
    }

    fn read_start(&self, values: &Values, arm: &ArmParams<N>) -> Result<ArmState<f64, N>, UnitError> {
        let l = &self.layout.0;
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
        let q = read(&l.q_start, "q_start", &|_| true)?;
        let dq = read(&l.dq_start, "dq_start", &|_| true)?;
        let static_start = values.flag(l.qm_start_static);
        let relaxed = values.flag(l.qm_start_relaxed) || static_start;
        let given = |i: usize| !relaxed && arm.elastic[i];
        let qm_given = read(&l.qm_start, "qm_start", &given)?;
        let dqm_given = read(&l.dqm_start, "dqm_start", &given)?;
        // At rest the link side reads K (q_m − q) = G(q) for an elastic joint (a rigid one
        // needs its motor torque, which only a controller can supply).
        let hold = if static_start { arm::gravity_forces(arm, &q) } else { SVector::zeros() };
        let qm = SVector::from_fn(|i, _| if given(i) { qm_given[i] } else if arm.elastic[i] { q[i] + hold[i] / arm.stiffness[i] } else { q[i] });
        let dqm = SVector::from_fn(|i, _| if given(i) { dqm_given[i] } else { dq[i] });
        Ok(ArmState { q, dq, qm, dqm })
    }

    fn write_outputs(&self, values: &mut Values) {
        let l = &self.layout.0;
        let s = &self.state;
        for i in 0..N {
            values.set(l.q[i], s.q[i]);
            values.set(l.dq[i], s.dq[i]);
            values.set(l.qm[i], s.qm[i]);
            values.set(l.dqm[i], s.dqm[i]);
        }
        let arm::fast::TipAndEnergy { tip, tip_velocity, energy } = arm::fast::tip_and_energy(&self.arm, s);
        let spring = arm::spring_torques(&self.arm, s);
        for axis in 0..2 {
            values.set(l.tip[axis], tip[axis]);
            values.set(l.tip_velocity[axis], tip_velocity[axis]);
        }
        for i in 0..N {
            values.set(l.spring_torque[i], spring[i]);
        }
        let contact = self.surface.map_or_else(Contact::default, |surface| surface.contact(&tip, &tip_velocity));
        let surface_energy = self.surface.map_or(0.0, |surface| surface.energy(&tip));
        values.set(l.energy, energy + surface_energy);
        values.set(l.contact_force[0], contact.force.x);
        values.set(l.contact_force[1], contact.force.y);
        // The step raises it to the largest value inside the step.
        values.set(l.peak_contact_force, contact.force.norm());
        values.set(l.penetration, if self.surface.is_some() { contact.penetration } else { 0.0 });
        values.set(l.in_contact, if self.in_contact { 1.0 } else { 0.0 });
    }

    /// The contact force's magnitude at the packed state `y`.
    fn contact_magnitude(&self, y: &State<N, 4>) -> f64 {
        contact(&self.arm, self.surface.as_ref(), &unpack(y)).force.norm()
    }
}

impl<const N: usize> Unit for Plant<N> {
    fn spec_for(joints: usize) -> ModelSpec {
        spec(joints)
    }

    fn new() -> Self {
        Self {
            arm: ArmParams::thesis(),
            surface: None,
            state: ArmState { q: SVector::zeros(), dq: SVector::zeros(), qm: SVector::zeros(), dqm: SVector::zeros() },
            in_contact: false,
            solver: Dopri5::new(SolverOptions::default()),
            initialized: false,
            start_time: 0.0,
            last_stage: None,
            layout: Layout::default(),
        }
    }

    fn initialize(&mut self, values: &mut Values, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        self.check_table(values)?;
        let (arm, surface, options) = self.read_params(values)?;
        let state = self.read_start(values, &arm)?;
        self.warn_ignored_motor_start(values, &arm, log);
        // The inertia matrix must be invertible at the start (it is for valid parameters).
        arm::mass_matrix(&arm, &state.q)
            .cholesky()
            .ok_or_else(|| UnitError::Error("the inertia matrix is not positive definite at the start configuration".into()))?;
        self.in_contact = surface.is_some_and(|surface| surface.penetration(&arm::tip(&arm, &state.q)) > 0.0);
        self.arm = arm;
        self.surface = surface;
        self.state = state;
        self.solver = Dopri5::new(options);
        self.initialized = true;
        self.start_time = start_time;
        self.last_stage = None;
        self.write_outputs(values);
        Ok(())
    }

    fn step(&mut self, values: &mut Values, time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        if !self.initialized {
            return Err(UnitError::Error("doStep before initialization".into()));
        }
        // Messages name the master's (absolute) times.
        let absolute = |t: f64| self.start_time + t;
        if !(step_size >= 0.0 && step_size.is_finite() && time.is_finite()) {
            return Err(UnitError::Error(format!("invalid communication step: t = {}, h = {step_size}", absolute(time))));
        }
        let l = &self.layout.0;
        let mut tau = SVector::<f64, N>::zeros();
        for i in 0..N {
            tau[i] = values.get(l.tau[i]);
            if !tau[i].is_finite() {
                return Err(UnitError::Error(format!("tau[{}] = {} is invalid: it must be finite", i + 1, tau[i])));
            }
        }
        let (arm, surface) = (&self.arm, self.surface.as_ref());
        let end = time + step_size;
        let failed = |e: crate::solver::SolverError| UnitError::Discard(format!("the step from t = {} to {} failed: {e}", absolute(time), absolute(end)));
        let rhs = |_t: f64, y: &State<N, 4>| state_derivative(arm, surface, y, &tau);
        // Work on copies: a failed step leaves the state, the contact flag and the step-size
        // memory untouched.
        let mut solver = self.solver.clone();
        let mut y = pack(&self.state);
        let mut in_contact = self.in_contact;
        let mut peak = 0.0f64;
        let mut last_stage = None;
        match surface {
            None => {
                let same_torques = |held: &SVector<f64, N>| held.iter().zip(tau.iter()).all(|(a, b)| a.to_bits() == b.to_bits());
                let mut derivative = self.last_stage.filter(|(held, _)| same_torques(held)).map(|(_, k)| k);
                solver.integrate_with_derivative(rhs, time, &mut y, end, &mut derivative).map_err(failed)?;
                last_stage = derivative.map(|k| (tau, k));
            }
            Some(surface) => {
                let penetration = |_t: f64, y: &State<N, 4>| surface.penetration(&arm::tip(arm, &y.column(0).into_owned()));
                // The event function is evaluated at the end of every accepted internal step:
                // there the peak force is tracked too, at the integrator's own resolution.
                let mut peak_force = self.contact_magnitude(&y);
                let mut watch = |t: f64, y: &State<N, 4>| {
                    let d = penetration(t, y);
                    if d > 0.0 {
                        peak_force = peak_force.max(self.contact_magnitude(y));
                    }
                    d
                };
                let mut t = time;
                let mut events = 0;
                while t < end {
                    let report = solver.integrate_until_event(rhs, &mut watch, EventDirection::Either, t, &mut y, end).map_err(failed)?;
                    let Some(at) = report.event else { break };
                    events += 1;
                    if events > MAX_EVENTS_PER_STEP {
                        return Err(UnitError::Discard(format!(
                            "more than {MAX_EVENTS_PER_STEP} contact events between t = {} and {} (chattering contact)",
                            absolute(time),
                            absolute(end)
                        )));
                    }
                    let d = penetration(at, &y);
                    in_contact = if d != 0.0 { d > 0.0 } else { !in_contact };
                    log.push(LogEntry {
                        category: "logEvents",
                        message: format!("t = {:.12}: contact {} (penetration {d:.3e} m)", absolute(at), if in_contact { "onset" } else { "separation" }),
                    });
                    // The force law changes its form at the crossing: restart the step control.
                    solver.reset();
                    t = at;
                }
                peak = peak_force;
            }
        }
        self.solver = solver;
        self.last_stage = last_stage;
        self.state = unpack(&y);
        self.in_contact = in_contact;
        self.write_outputs(values);
        let l = &self.layout.0;
        values.set(l.peak_contact_force, peak.max(values.get(l.peak_contact_force)));
        Ok(())
    }
}
