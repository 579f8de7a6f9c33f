//! One module per FMU. A unit owns its variable table and its step; it knows nothing of FMI.
//! The FMI layer (`crate::fmi`) drives any [`Unit`] through the same state machine.
pub mod table;
pub mod checks;
pub mod arm_table;
pub mod robot_table;
pub mod controller_model;
pub mod input_delay;
pub mod singular;
pub mod plant_parts;
pub mod plant;
pub mod spatial_plant;
pub mod trajectory;
pub mod hybrid;
pub mod impact;
pub mod compensation;
pub mod reference;

pub use table::{Causality, DefaultExperiment, EnumItem, Enumeration, Initial, Kind, ModelSpec, TableBuilder, UnitDoc, Values, Variability, Variable};

use serde::{Serialize, de::DeserializeOwned};

/// Why a unit refused a call. The message names the variable or the reason; the FMI layer
/// logs it and returns `fmi2Error` (`Discard` for a step that could not be taken).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// Bad parameters or inputs, or a state the unit cannot continue from: fmi2Error.
    #[error("{0}")]
    Error(String),
    /// The step could not be completed (e.g. the integrator could not meet its tolerance with
    /// the smallest step); the unit's state is unchanged: fmi2Discard.
    #[error("{0}")]
    Discard(String),
}

/// Something a unit wants logged on success (e.g. a contact event), with its log category.
#[derive(Clone, Debug, PartialEq)]
pub struct LogEntry {
    pub category: &'static str,
    pub message: String,
}

/// A unit is a co-simulation slave with a fixed variable table.
///
/// Contract with the FMI layer:
/// - `values` holds every variable indexed by value reference; the layer writes parameters and
///   inputs into it, the unit reads them and writes its outputs (and calculated parameters).
/// - Time: `time` is the time since the experiment's start (fmi2SetupExperiment's startTime),
///   summed by the FMI layer from the step sizes alone. Every unit is time-invariant, so an
///   experiment started at t₀ computes bit for bit what one started at 0 does, t₀ later (a
///   trajectory's motion begins at the start of the experiment). `initialize` runs at time 0 and
///   is given the absolute `start_time`, for messages that name an absolute time.
/// - `initialize` runs at fmi2ExitInitializationMode: validate every parameter (an error names
///   the variable), set the internal state from the start values, write every output.
/// - `update_outputs` is called before a getter after an input was set or a step was taken:
///   units with direct feedthrough compute those outputs there (and `step` need not); others
///   write every output in `step` and do nothing here.
/// - `inputs_set` tells the unit which inputs the master has just written (for example to tell
///   a Gauss–Seidel master, which sets inputs between a step and the next read, from a Jacobi
///   one, which reads outputs right after the step).
/// - `parameters_changed` runs when the master sets tunable parameters in Step Mode: the unit
///   re-reads and validates them; on error the layer restores the previous values.
/// - A `LogEntry` in category `logStatusWarning` makes the call return fmi2Warning.
/// - `step` advances from `time` to `time + step_size` (both since the start), reading the
///   inputs held in `values`.
///   On error the unit's state and `values` must be as before the call.
/// - The unit is `Clone` + serde so that FMU states are copies and serialise pointer-free.
///   Scratch buffers belong in `#[serde(skip)]` fields.
pub trait Unit: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// The unit's table for `joints` joints (the FMI layer asks for the compiled number;
    /// `fmu_build` packs the table of the number it compiles the library for).
    fn spec_for(joints: usize) -> ModelSpec;
    /// A fresh unit (before initialization) for that table.
    fn new() -> Self;
    fn initialize(&mut self, values: &mut Values, start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError>;
    fn update_outputs(&mut self, _values: &mut Values, _time: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        Ok(())
    }
    fn inputs_set(&mut self, _value_references: &[u32]) {}
    fn parameters_changed(&mut self, _values: &Values) -> Result<(), UnitError> {
        Ok(())
    }
    fn step(&mut self, values: &mut Values, time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError>;
}

/// The one list of units: calls `$then!` with every unit type, generic over the joint count
/// `N` it is given. `catalog` below and the FMI layer's registry both expand it, so adding a
/// unit is one line here.
#[macro_export]
macro_rules! with_units {
    ($then:ident, $N:expr) => {
        $then![
            $crate::units::plant::Plant<{ $N }>,
            $crate::units::trajectory::CartesianTrajectory<2>,
            $crate::units::hybrid::HybridCartesianJoint<{ $N }>,
            $crate::units::compensation::FlexCompensation<{ $N }>,
            $crate::units::impact::ImpactImpedance<{ $N }>,
        ]
    };
}

/// The units of a library built for a robot description (`fmu_build --urdf`): the spatial
/// plant, the trajectory in space and the controllers with the robot as their model. The
/// order is [`catalog_for`]'s.
#[macro_export]
macro_rules! with_spatial_units {
    ($then:ident, $N:expr) => {
        $then![
            $crate::units::spatial_plant::SpatialPlant<{ $N }>,
            $crate::units::trajectory::CartesianTrajectory<3>,
            $crate::units::hybrid::HybridCartesianJoint<{ $N }, 3, $crate::arm::spatial::SpatialArm<{ $N }>>,
            $crate::units::compensation::FlexCompensation<{ $N }, 3, $crate::arm::spatial::SpatialArm<{ $N }>>,
            $crate::units::impact::ImpactImpedance<{ $N }, 3, $crate::arm::spatial::SpatialArm<{ $N }>>,
        ]
    };
}

/// The table of every unit of this library for `joints` joints: the spatial units if it was
/// built for a robot, else the planar ones.
pub fn catalog(joints: usize) -> Vec<ModelSpec> {
    catalog_for(joints, crate::embedded_robot().as_ref())
}

/// The table of every unit `fmu_build` packs for `joints` joints and, for a URDF build, the
/// robot: the same tables the library built with that robot embedded reports.
pub fn catalog_for(joints: usize, robot: Option<&crate::arm::spatial::RobotDescription>) -> Vec<ModelSpec> {
    match robot {
        Some(robot) => vec![
            spatial_plant::table(robot).0,
            <trajectory::CartesianTrajectory<3> as Unit>::spec_for(joints),
            hybrid::build_for::<3, controller_model::Spatial>(joints, Some(robot)).0,
            compensation::build_for::<3, controller_model::Spatial>(joints, Some(robot)).0,
            impact::build_for::<3, controller_model::Spatial>(joints, Some(robot)).0,
        ],
        None => planar_catalog(joints),
    }
}

fn planar_catalog(joints: usize) -> Vec<ModelSpec> {
    macro_rules! specs {
        ($($unit:ty),* $(,)?) => {
            vec![$(<$unit as Unit>::spec_for(joints)),*]
        };
    }
    // The types' own joint count does not matter here: only their tables are asked for.
    with_units!(specs, 3)
}
