//! A controller's own copy of the arm (`model.*`), planar or spatial: which parameter block it
//! has in the table, how the law's model is read back from it, and the inputs' default pose.
//! The controller units are written once against [`ControllerModel`]; the planar ones use
//! [`ArmParams`] (the arm table, a tip task of M = 2), the ones of a URDF build [`SpatialArm`]
//! (the robot table, the tip position, M = 3) with the same robot as the plant.
use super::arm_table::{ArmRole, ArmRow, ArmTable};
use super::robot_table::RobotTable;
use super::spatial_plant::default_robot;
use super::{TableBuilder, UnitError, Values};
use crate::arm::spatial::{RobotDescription, SpatialArm};
use crate::arm::task::TaskArm;
use crate::arm::ArmParams;
use nalgebra::SVector;
use serde::{Serialize, de::DeserializeOwned};

/// The model block of a controller's table.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelTable {
    Planar(ArmTable),
    Spatial(RobotTable),
}

impl ModelTable {
    /// The planar block, if it is one.
    pub fn planar(&self) -> Option<&ArmTable> {
        match self {
            ModelTable::Planar(arm) => Some(arm),
            ModelTable::Spatial(_) => None,
        }
    }

    /// The spatial block, if it is one.
    pub fn spatial(&self) -> Option<&RobotTable> {
        match self {
            ModelTable::Spatial(robot) => Some(robot),
            ModelTable::Planar(_) => None,
        }
    }
}

/// What kind of model a controller has, independent of the joint count the library is
/// compiled for (tables are built for any number of joints). `robot` is the robot a URDF build
/// is for (`None`: the one this library has embedded, [`default_robot`]); planar kinds ignore it.
pub trait ModelKind<const M: usize> {
    /// The planar arm table (link lengths, point-mass links in the plane): a unit's texts may
    /// then speak of links and their lengths.
    const PLANAR: bool;
    /// Adds the `model.*` block. `rows` are the law's rows of the planar arm table; a spatial
    /// model has the robot's geometry and inertia instead of the planar geometry rows, and of
    /// the rest the drive rows `rows` name.
    fn add(b: &mut TableBuilder, joints: usize, robot: Option<&RobotDescription>, rows: &[&[ArmRow]]) -> ModelTable;
    /// The measured inputs' default angles (the plant's default start pose) and the tip there.
    fn start_pose(joints: usize, robot: Option<&RobotDescription>) -> (Vec<f64>, [f64; M]);
    /// The arm in words, for the unit's description ("planar arm", "… of the robot panda").
    fn arm_words(joints: usize, robot: Option<&RobotDescription>) -> String;
}

/// A law's arm model that a controller unit reads from its table.
pub trait ControllerModel<const N: usize, const M: usize>: TaskArm<N, M> + Serialize + DeserializeOwned {
    type Kind: ModelKind<M>;
    /// The model the parameters describe, validated; an error names the variable.
    fn read(table: &ModelTable, values: &Values) -> Result<Self, UnitError> {
        Self::read_with(table, values, &|_| {})
    }
    /// As [`Self::read`], with `settle` applied to the drives before validation (a rigid model,
    /// whose table has no spring rows to read the joint kinds from).
    fn read_with(table: &ModelTable, values: &Values, settle: &dyn Fn(&mut ArmParams<N>)) -> Result<Self, UnitError>;
    /// C(q, q̇) q̇ + G(q): the torque that holds the model where a law is undefined.
    fn bias_and_gravity(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SVector<f64, N> {
        let terms = self.terms(&self.pose(q), dq);
        terms.bias + terms.gravity
    }
}

pub const MODEL_PREFIX: &str = "model.";

/// The planar arm table (`model.link[k].length`, …).
pub struct Planar;
/// The robot of the library (`FLEXARM_ROBOT`, else the thesis arm in space).
pub struct Spatial;

impl ModelKind<2> for Planar {
    const PLANAR: bool = true;
    fn add(b: &mut TableBuilder, joints: usize, _robot: Option<&RobotDescription>, rows: &[&[ArmRow]]) -> ModelTable {
        ModelTable::Planar(ArmTable::add(b, joints, MODEL_PREFIX, ArmRole::Model, rows))
    }
    fn start_pose(joints: usize, _robot: Option<&RobotDescription>) -> (Vec<f64>, [f64; 2]) {
        ((0..joints).map(super::plant::default_start_angle).collect(), super::plant::default_tip(joints))
    }
    fn arm_words(joints: usize, _robot: Option<&RobotDescription>) -> String {
        format!("{joints}-joint planar arm")
    }
}

impl ModelKind<3> for Spatial {
    const PLANAR: bool = false;
    fn add(b: &mut TableBuilder, joints: usize, robot: Option<&RobotDescription>, rows: &[&[ArmRow]]) -> ModelTable {
        use ArmRow::*;
        let drive_rows: Vec<Vec<ArmRow>> = rows
            .iter()
            .map(|group| group.iter().copied().filter(|row| matches!(row, Elastic | Stiffness | Damping | MotorInertia | Viscous | Coulomb | CoulombVelocity)).collect::<Vec<_>>())
            .filter(|group| !group.is_empty())
            .collect();
        let groups: Vec<&[ArmRow]> = drive_rows.iter().map(Vec::as_slice).collect();
        ModelTable::Spatial(RobotTable::add(b, &robot_or_default(joints, robot), MODEL_PREFIX, ArmRole::Model, &groups))
    }
    fn start_pose(joints: usize, robot: Option<&RobotDescription>) -> (Vec<f64>, [f64; 3]) {
        let robot = robot_or_default(joints, robot);
        (vec![0.0; joints], robot.tip_at_zero())
    }
    fn arm_words(joints: usize, robot: Option<&RobotDescription>) -> String {
        let robot = robot_or_default(joints, robot);
        format!("{joints}-joint serial chain of the robot {} ({} to {}) in space", robot.name, robot.base_link, robot.tip_link)
    }
}

fn robot_or_default(joints: usize, robot: Option<&RobotDescription>) -> RobotDescription {
    robot.cloned().unwrap_or_else(|| default_robot(joints))
}

impl<const N: usize> ControllerModel<N, 2> for ArmParams<N> {
    type Kind = Planar;
    fn read_with(table: &ModelTable, values: &Values, settle: &dyn Fn(&mut ArmParams<N>)) -> Result<Self, UnitError> {
        match table {
            ModelTable::Planar(arm) => arm.read_with::<N>(values, settle),
            ModelTable::Spatial(_) => Err(UnitError::Error("a planar model read from a spatial table".into())),
        }
    }
    /// By the closed-form planar dynamics (`arm::bias_forces`, `arm::gravity_forces`).
    fn bias_and_gravity(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SVector<f64, N> {
        crate::arm::bias_forces(self, q, dq) + crate::arm::gravity_forces(self, q)
    }
}

impl<const N: usize> ControllerModel<N, 3> for SpatialArm<N> {
    type Kind = Spatial;
    fn read_with(table: &ModelTable, values: &Values, settle: &dyn Fn(&mut ArmParams<N>)) -> Result<Self, UnitError> {
        match table {
            ModelTable::Spatial(robot) => robot.read_with::<N>(values, settle),
            ModelTable::Planar(_) => Err(UnitError::Error("a spatial model read from a planar table".into())),
        }
    }
}
