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
use super::table::{DefaultExperiment, ModelSpec, TableBuilder, UnitDoc, Values, standard_log_categories};
use super::{LogEntry, Unit, UnitError};
use crate::arm::{self, ArmParams, ArmState, Contact, Surface};
pub use super::plant_parts::{pack, unpack};
use super::plant_parts::{self, Mechanism, PlantCore, SolverLayout, StartLayout, SurfaceLayout};
use crate::arm::drive::JointDrive;
use crate::solver::{Dopri5, RhsError, SolverOptions, State};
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
    pub start: StartLayout,
    pub solver: SolverLayout,
    pub surface: SurfaceLayout<2>,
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

pub use super::plant_parts::{DEFAULT_ATOL, DEFAULT_MAX_STEP, DEFAULT_MAX_STEPS, DEFAULT_RTOL};

/// The plant's table and the layout of its value references, from one builder run.
pub fn table(joints: usize) -> (ModelSpec, PlantLayout) {
    let n = joints;
    let mut b = TableBuilder::new();
    let per_joint = |b: &mut TableBuilder, add: &dyn Fn(&mut TableBuilder, usize) -> u32| -> Vec<u32> { (1..=n).map(|k| add(b, k)).collect() };

    let arm = ArmTable::add(&mut b, n, "", ArmRole::Plant, PLANT_ROWS);

    let start = StartLayout::add(&mut b, n, &default_start_angle, &|k| format!("Initial angle of link {k} (relative to link {}, or to the x axis for link 1)", k - 1));
    let solver = SolverLayout::add(&mut b);
    let surface = SurfaceLayout::<2>::add(&mut b);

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
        start,
        solver,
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
        tolerance_parameter: Some(solver.rtol),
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
    core: PlantCore<N, 2, ArmParams<N>>,
    #[serde(skip)]
    layout: Layout<N>,
}

impl<const N: usize> Mechanism<N, 2> for ArmParams<N> {
    fn drives(&self) -> [JointDrive; N] {
        std::array::from_fn(|i| self.drive(i))
    }

    fn elastic(&self, i: usize) -> bool {
        self.elastic[i]
    }

    fn gravity_torques(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        arm::gravity_forces(self, q)
    }

    fn plant_accelerations(&self, state: &ArmState<f64, N>, tau: &SVector<f64, N>, tip_force: &Vector2<f64>) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        arm::fast::plant_accelerations(self, state, tau, tip_force)
    }

    fn tip_motion(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> (Vector2<f64>, Vector2<f64>) {
        arm::fast::tip_motion(self, q, dq)
    }

    fn tip_position(&self, q: &SVector<f64, N>) -> Vector2<f64> {
        arm::tip(self, q)
    }

    fn regular_at(&self, q: &SVector<f64, N>) -> bool {
        arm::mass_matrix(self, q).cholesky().is_some()
    }
}

/// The force of the surface (if any) on the tip of the arm in `state`.
pub fn contact<const N: usize>(arm: &ArmParams<N>, surface: Option<&Surface>, state: &ArmState<f64, N>) -> Contact {
    plant_parts::contact(arm, surface, state)
}

/// The derivative of the packed state (columns q, q̇, q_m, q̇_m); the contact force is a
/// function of the state, evaluated at every stage.
pub fn state_derivative<const N: usize>(arm: &ArmParams<N>, surface: Option<&Surface>, y: &State<N, 4>, tau: &SVector<f64, N>) -> Result<State<N, 4>, RhsError> {
    plant_parts::state_derivative(arm, surface, y, tau)
}

impl<const N: usize> Plant<N> {
    /// The value references of this unit's variables.
    pub fn layout(&self) -> &PlantLayout {
        &self.layout.0
    }

    /// The physical parameters read at initialization.
    pub fn params(&self) -> &ArmParams<N> {
        &self.core.arm
    }

    /// The mechanical state (link and motor angles and rates).
    pub fn state(&self) -> &ArmState<f64, N> {
        &self.core.state
    }

    /// The integrator, with its step-size memory.
    pub fn solver(&self) -> &Dopri5 {
        &self.core.solver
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
        Ok((l.arm.read::<N>(values)?, l.surface.read(values)?, l.solver.read(values)?))
    }

    fn write_outputs(&self, values: &mut Values) {
        let l = &self.layout.0;
        let s = &self.core.state;
        for i in 0..N {
            values.set(l.q[i], s.q[i]);
            values.set(l.dq[i], s.dq[i]);
            values.set(l.qm[i], s.qm[i]);
            values.set(l.dqm[i], s.dqm[i]);
        }
        let arm::fast::TipAndEnergy { tip, tip_velocity, energy } = arm::fast::tip_and_energy(&self.core.arm, s);
        let spring = arm::spring_torques(&self.core.arm, s);
        for axis in 0..2 {
            values.set(l.tip[axis], tip[axis]);
            values.set(l.tip_velocity[axis], tip_velocity[axis]);
        }
        for i in 0..N {
            values.set(l.spring_torque[i], spring[i]);
        }
        let contact = self.core.surface.map_or_else(Contact::default, |surface| surface.contact(&tip, &tip_velocity));
        let surface_energy = self.core.surface.map_or(0.0, |surface| surface.energy(&tip));
        values.set(l.energy, energy + surface_energy);
        values.set(l.contact_force[0], contact.force.x);
        values.set(l.contact_force[1], contact.force.y);
        // The step raises it to the largest value inside the step.
        values.set(l.peak_contact_force, contact.force.norm());
        values.set(l.penetration, if self.core.surface.is_some() { contact.penetration } else { 0.0 });
        values.set(l.in_contact, if self.core.in_contact { 1.0 } else { 0.0 });
    }
}

impl<const N: usize> Unit for Plant<N> {
    fn spec_for(joints: usize) -> ModelSpec {
        spec(joints)
    }

    fn new() -> Self {
        Self { core: PlantCore::new(ArmParams::thesis()), layout: Layout::default() }
    }

    fn initialize(&mut self, values: &mut Values, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        self.check_table(values)?;
        let (arm, surface, options) = self.read_params(values)?;
        self.core.start(values, &self.layout.0.start, &default_start_angle, arm, surface, options, start_time, log)?;
        self.write_outputs(values);
        Ok(())
    }

    fn step(&mut self, values: &mut Values, time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let peak = self.core.step(values, &self.layout.0.tau, time, step_size, log)?;
        self.write_outputs(values);
        let l = &self.layout.0;
        values.set(l.peak_contact_force, peak.max(values.get(l.peak_contact_force)));
        Ok(())
    }
}
