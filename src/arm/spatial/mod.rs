//! The serial arm in space: a constant model (joint placements and axes, link inertias, drives)
//! built from a robot description, apart from the algorithms that run on it.
pub mod description;

pub use description::{JointDescription, JointDrive, LinkInertia, RobotDescription};
