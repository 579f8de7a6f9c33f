//! FlexArm in space: the serial arm of a robot description (a URDF and its robot file, read by
//! `fmu_build --urdf`), with the planar plant's physics: Spong's elastic or rigid joints in any
//! pattern, viscous and stick–slip friction, gravity as a vector, a compliant plane surface
//! with event-located contact, torques held over each communication step and the adaptive
//! DOPRI5 integration inside doStep (all shared with [`super::plant`] through
//! [`super::plant_parts`]).
//!
//! Every number of the description (joint placements and axes, masses, centres of mass, full
//! inertia tensors, drives, tip frame, gravity) is the start value of a parameter, so a user
//! can still edit them; the description only decides the defaults and the words.
use super::arm_table::{ArmRole, ArmRow};
use super::robot_table::RobotTable;
use super::plant_parts::{self, Mechanism, PlantCore, SolverLayout, StartLayout, SurfaceLayout};
use super::table::{DefaultExperiment, ModelSpec, TableBuilder, UnitDoc, Values, standard_log_categories};
use super::{LogEntry, Unit, UnitError};
use crate::arm::drive::JointDrive;
use crate::arm::fast::FrictionLaw;
use crate::arm::spatial::kinematics::{self, Frames, tip_motion, tip_point_motion};
use crate::arm::spatial::{JointDescription, RobotDescription, SpatialArm, aba, rnea};
use crate::arm::{ArmParams, ArmState, Contact, Surface};
use crate::solver::{RhsError, SolverOptions, State};
use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

const AXES: [&str; 3] = ["x", "y", "z"];
/// The drive rows, from the planar plant's arm table (same names, words and checks).
const DRIVE_ROWS: &[&[ArmRow]] = {
    use ArmRow::*;
    &[&[Elastic, Stiffness, Damping, MotorInertia, Viscous, Coulomb], &[CoulombVelocity]]
};

/// Value references of every variable of the spatial plant.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialLayout {
    /// The arm's parameters, and the description the table was built from (names for
    /// messages; the numbers are read back from the parameters).
    pub arm: RobotTable,
    pub start: StartLayout,
    pub solver: SolverLayout,
    pub surface: SurfaceLayout<3>,
    pub tau: Vec<u32>,
    pub q: Vec<u32>,
    pub dq: Vec<u32>,
    pub qm: Vec<u32>,
    pub dqm: Vec<u32>,
    pub tip: [u32; 3],
    pub tip_velocity: [u32; 3],
    /// Unit quaternion (w, x, y, z) of the tip frame in the base.
    pub tip_orientation: [u32; 4],
    pub tip_angular_velocity: [u32; 3],
    pub spring_torque: Vec<u32>,
    pub energy: u32,
    pub contact_force: [u32; 3],
    pub peak_contact_force: u32,
    pub penetration: u32,
    pub in_contact: u32,
    pub variable_count: usize,
}

/// The robot of this library (`FLEXARM_ROBOT`), or, without one, the thesis arm of `joints`
/// joints as a spatial arm.
pub fn default_robot(joints: usize) -> RobotDescription {
    match crate::embedded_robot() {
        Some(robot) if robot.joints.len() == joints => robot,
        _ => {
            let thesis = ArmParams::<1>::thesis();
            let mut robot = RobotDescription::from_planar(&thesis);
            let joint = robot.joints[0].clone();
            robot.joints = (0..joints)
                .map(|i| JointDescription {
                    name: format!("joint{}", i + 1),
                    link: format!("link{}", i + 1),
                    origin_xyz: [if i == 0 { 0.0 } else { thesis.length[0] }, 0.0, 0.0],
                    ..joint.clone()
                })
                .collect();
            robot.tip_link = format!("link{joints}");
            robot
        }
    }
}

/// The spatial plant's table for `robot`, and its layout.
pub fn table(robot: &RobotDescription) -> (ModelSpec, SpatialLayout) {
    let n = robot.joints.len();
    let mut b = TableBuilder::new();
    let arm = RobotTable::add(&mut b, robot, "", ArmRole::Plant, DRIVE_ROWS);
    let start = StartLayout::add(&mut b, n, &|_| 0.0, &|k| format!("Initial angle of joint {k} (URDF {})", robot.joints[k - 1].name));
    let solver = SolverLayout::add(&mut b);
    let surface = SurfaceLayout::<3>::add(&mut b);

    let per_joint = |b: &mut TableBuilder, add: &dyn Fn(&mut TableBuilder, usize) -> u32| -> Vec<u32> { (1..=n).map(|k| add(b, k)).collect() };
    let tau = per_joint(&mut b, &|b, k| b.input(format!("tau[{k}]"), Some("N.m"), 0.0, format!("Torque of motor {k} (on the link directly if joint {k} is rigid)")).vr());
    let q = per_joint(&mut b, &|b, k| b.output(format!("q[{k}]"), Some("rad"), format!("Angle of joint {k}")).display_unit("deg").vr());
    let dq = per_joint(&mut b, &|b, k| b.output(format!("dq[{k}]"), Some("rad/s"), format!("Rate of joint {k} (link side)")).display_unit("deg/s").vr());
    let qm = per_joint(&mut b, &|b, k| b.output(format!("qm[{k}]"), Some("rad"), format!("Motor angle of joint {k} (equals q[{k}] if rigid)")).display_unit("deg").vr());
    let dqm = per_joint(&mut b, &|b, k| b.output(format!("dqm[{k}]"), Some("rad/s"), format!("Motor rate of joint {k} (equals dq[{k}] if rigid)")).display_unit("deg/s").vr());
    let output3 = |b: &mut TableBuilder, name: &str, unit: &'static str, what: &str| -> [u32; 3] {
        std::array::from_fn(|k| b.output(format!("{name}[{}]", k + 1), Some(unit), format!("{what}, {}", AXES[k])).vr())
    };
    let tip = output3(&mut b, "tip", "m", "Tip position in the base frame");
    let tip_velocity = output3(&mut b, "tip_velocity", "m/s", "Tip velocity in the base frame");
    let tip_orientation = std::array::from_fn(|k| {
        b.output(format!("tip_orientation[{}]", k + 1), Some("1"), format!("Orientation of the tip frame in the base as a unit quaternion (w >= 0), {}", ["w", "x", "y", "z"][k])).vr()
    });
    let tip_angular_velocity = output3(&mut b, "tip_angular_velocity", "rad/s", "Angular velocity of the tip frame in the base frame");
    let spring_torque = per_joint(&mut b, &|b, k| {
        b.output(format!("spring_torque[{k}]"), Some("N.m"), format!("Torque of the spring-damper of joint {k} on its link, K(qm - q) + d(dqm - dq); 0 if rigid")).vr()
    });
    let energy = b.output("energy", Some("J"), "Mechanical energy: kinetic (links and rotors) + gravity potential + springs + surface compression").vr();
    let contact_force = output3(&mut b, "contact_force", "N", "Force of the surface on the tip");
    let peak_contact_force = b
        .output("peak_contact_force", Some("N"), "Largest magnitude of the contact force during the last communication step, at the integrator's internal steps and located events")
        .vr();
    let penetration = b.output("penetration", Some("m"), "Depth d of the tip inside the surface (negative: distance above it; 0 without a surface)").vr();
    let in_contact = b.boolean_output("in_contact", "The tip is inside the surface (d > 0)").vr();

    let variables = b.finish();
    let layout = SpatialLayout {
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
        tip_orientation,
        tip_angular_velocity,
        spring_torque,
        energy,
        contact_force,
        peak_contact_force,
        penetration,
        in_contact,
        variable_count: variables.len(),
    };
    let spec = ModelSpec {
        model_identifier: "FlexArm".into(),
        model_name: format!("FlexArm ({})", robot.name),
        description: format!(
            "The {n}-joint serial chain of the robot {} from {} to {}, in space, with elastic (Spong model) or rigid joints, \
             viscous and stick-slip Coulomb friction, gravity and a compliant plane surface, driven by motor torques \
             (zero-order hold), integrated by an adaptive Dormand-Prince 5(4) solver inside doStep",
            robot.name, robot.base_link, robot.tip_link
        ),
        variables,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 5.0, tolerance: super::plant_parts::DEFAULT_RTOL, step_size: 1e-3 },
        log_categories: standard_log_categories(true),
        tolerance_parameter: Some(solver.rtol),
        doc: documentation(robot),
    };
    (spec, layout)
}

fn documentation(robot: &RobotDescription) -> UnitDoc {
    let eq = |label: &str, formula: &str, text: &str| (label.to_string(), formula.to_string(), text.to_string());
    let names: Vec<String> = robot.joints.iter().enumerate().map(|(i, j)| format!("q[{}] = {}", i + 1, j.name)).collect();
    UnitDoc {
        summary: format!(
            "FlexArm for the robot {}: the serial chain from {} to {} ({}), in space. Each joint is elastic (a torsional \
             spring-damper between rotor and link, Spong's model) or rigid (the rotor's inertia added to the link's). \
             Links beyond the tip and fixed joints are merged into the moving links as rigid mass. Every geometric and \
             inertial number of the URDF is a parameter (joint[k].origin.*, joint[k].axis, link[k].*), as are the drives \
             (robot file). Inputs are the motor torques, held over each communication step; doStep integrates with an \
             adaptive Dormand-Prince 5(4) method and Featherstone's articulated-body algorithm.",
            robot.name,
            robot.base_link,
            robot.tip_link,
            names.join(", ")
        ),
        equations: vec![
            eq("3.2.1", "M(q) q'' + C(q, q') + G(q) = tau_link + J(q)^T F_tip", "Link dynamics in space, solved in O(N) by the articulated-body algorithm; J is the tip point's Jacobian, F_tip the surface's force."),
            eq("3.5.2", "D_m qm'' + K (qm - q) + d (qm' - q') + F_f(qm') = tau", "Motor dynamics of an elastic joint; its link torque is K (qm - q) + d (qm' - q'). A rigid joint's link torque is tau - F_f(q')."),
            eq("energy", "E = 1/2 q'^T M q' + 1/2 sum D_m qm'^2 - sum_i m_i g . c_i + 1/2 sum K (qm - q)^2", "Mechanical energy (output energy); constant without torques, friction and damping."),
        ],
        example: concat!(
            "from fmpy import simulate_fmu\n",
            "result = simulate_fmu('FlexArm.fmu', stop_time=1.0, output_interval=1e-3,\n",
            "                      start_values={'qm_start_static': True},\n",
            "                      output=['q[1]', 'tip[1]', 'tip[2]', 'tip[3]', 'energy'])\n",
        )
        .to_string(),
    }
}

/// The layout, recomputed for a deserialised unit (it is not part of the FMU state).
#[derive(Clone, Debug)]
struct Layout<const N: usize>(Box<SpatialLayout>);

impl<const N: usize> Default for Layout<N> {
    fn default() -> Self {
        Self(Box::new(table(&default_robot(N)).1))
    }
}

/// The spatial FlexArm for N joints.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpatialPlant<const N: usize> {
    core: PlantCore<N, 3, SpatialArm<N>>,
    #[serde(skip)]
    layout: Layout<N>,
}

impl<const N: usize> Mechanism<N, 3> for SpatialArm<N> {
    fn drives(&self) -> [JointDrive; N] {
        std::array::from_fn(|i| self.joints[i].drive)
    }

    fn elastic(&self, i: usize) -> bool {
        self.joints[i].drive.elastic
    }

    fn gravity_torques(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        rnea::gravity_torques(self, q)
    }

    fn plant_accelerations(&self, state: &ArmState<f64, N>, tau: &SVector<f64, N>, tip_force: &Vector3<f64>) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        aba::accelerations(self, state, tau, tip_force, FrictionLaw::StickSlip)
    }

    fn tip_motion(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> (Vector3<f64>, Vector3<f64>) {
        tip_point_motion(self, q, dq)
    }

    fn tip_position(&self, q: &SVector<f64, N>) -> Vector3<f64> {
        Frames::new(self, q).tip(self).0
    }

    fn regular_at(&self, q: &SVector<f64, N>) -> bool {
        let state = ArmState { q: *q, dq: SVector::zeros(), qm: *q, dqm: SVector::zeros() };
        aba::accelerations(self, &state, &SVector::zeros(), &Vector3::zeros(), FrictionLaw::StickSlip).is_some()
    }
}

/// The surface's force on the tip of the arm in `state`.
pub fn contact<const N: usize>(arm: &SpatialArm<N>, surface: Option<&Surface<3>>, state: &ArmState<f64, N>) -> Contact<3> {
    plant_parts::contact(arm, surface, state)
}

/// The derivative of the packed state (columns q, q̇, q_m, q̇_m).
pub fn state_derivative<const N: usize>(arm: &SpatialArm<N>, surface: Option<&Surface<3>>, y: &State<N, 4>, tau: &SVector<f64, N>) -> Result<State<N, 4>, RhsError> {
    plant_parts::state_derivative(arm, surface, y, tau)
}

impl<const N: usize> SpatialPlant<N> {
    pub fn layout(&self) -> &SpatialLayout {
        &self.layout.0
    }

    /// The model read at initialization.
    pub fn model(&self) -> &SpatialArm<N> {
        &self.core.arm
    }

    pub fn state(&self) -> &ArmState<f64, N> {
        &self.core.state
    }

    fn read_params(&self, values: &Values) -> Result<(SpatialArm<N>, Option<Surface<3>>, SolverOptions), UnitError> {
        let l = &self.layout.0;
        let arm = l.arm.read::<N>(values)?;
        Ok((arm, l.surface.read(values)?, l.solver.read(values)?))
    }

    fn write_outputs(&self, values: &mut Values) {
        let l = &self.layout.0;
        let s = &self.core.state;
        for i in 0..N {
            values.set(l.q[i], s.q[i]);
            values.set(l.dq[i], s.dq[i]);
            values.set(l.qm[i], s.qm[i]);
            values.set(l.dqm[i], s.dqm[i]);
            let d = &self.core.arm.joints[i].drive;
            values.set(l.spring_torque[i], d.spring_torque(s.q[i], s.dq[i], s.qm[i], s.dqm[i]));
        }
        let motion = tip_motion(&self.core.arm, &s.q, &s.dq);
        let quaternion = motion.orientation.into_inner();
        for k in 0..3 {
            values.set(l.tip[k], motion.position[k]);
            values.set(l.tip_velocity[k], motion.velocity[k]);
            values.set(l.tip_angular_velocity[k], motion.angular_velocity[k]);
        }
        for (vr, value) in l.tip_orientation.iter().zip([quaternion.w, quaternion.i, quaternion.j, quaternion.k]) {
            values.set(*vr, value);
        }
        let contact = self.core.surface.map_or_else(Contact::default, |surface| surface.contact(&motion.position, &motion.velocity));
        let surface_energy = self.core.surface.map_or(0.0, |surface| surface.energy(&motion.position));
        values.set(l.energy, kinematics::energy(&self.core.arm, s) + surface_energy);
        for k in 0..3 {
            values.set(l.contact_force[k], contact.force[k]);
        }
        values.set(l.peak_contact_force, contact.force.norm());
        values.set(l.penetration, if self.core.surface.is_some() { contact.penetration } else { 0.0 });
        values.set(l.in_contact, if self.core.in_contact { 1.0 } else { 0.0 });
    }
}

impl<const N: usize> Unit for SpatialPlant<N> {
    fn spec_for(joints: usize) -> ModelSpec {
        table(&default_robot(joints)).0
    }

    fn new() -> Self {
        let layout = Layout::<N>::default();
        // `fmu_build` checked the embedded robot, and the thesis arm is valid.
        let arm = SpatialArm::<N>::from_description(&layout.0.arm.robot).expect("the default robot is valid");
        Self { core: PlantCore::new(arm), layout }
    }

    fn initialize(&mut self, values: &mut Values, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        if values.0.len() != self.layout.0.variable_count {
            return Err(UnitError::Error(format!("the value table has {} entries, the spatial FlexArm has {}", values.0.len(), self.layout.0.variable_count)));
        }
        let (arm, surface, options) = self.read_params(values)?;
        self.core.start(values, &self.layout.0.start, &|_| 0.0, arm, surface, options, start_time, log)?;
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
