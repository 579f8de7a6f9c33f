//! The serial arm in space, laid out as Pinocchio is: a constant model ([`model`]: joint
//! placements and axes, link inertias, drives) built from a robot description, apart from the
//! algorithms that run on it, one a file: articulated-body forward dynamics ([`aba`], f64, the
//! plant's), recursive Newton–Euler inverse dynamics ([`rnea`]) and the composite-rigid-body
//! mass matrix ([`crba`]), both generic over the scalar for the controllers' jets, and the
//! kinematics ([`kinematics`]: frames, tip placement, Jacobian, energy).
//!
//! A planar arm is a spatial arm whose axes are parallel ([`RobotDescription::from_planar`]);
//! the planar kernels stay as its specialisation for speed (README, "Spatial arms").
pub mod aba;
pub mod crba;
pub mod description;
pub mod kinematics;
pub mod model;
pub mod rnea;

pub use description::{JointDescription, JointDrive, LinkInertia, RobotDescription};
pub use model::{Placement, RigidInertia, SpatialArm, SpatialJoint};

#[cfg(test)]
mod tests;
