//! The planar serial arm: parameters, kinematics and dynamics, generic over the scalar
//! ([`crate::math::Scalar`]) so that the plant (f64) and the laws (time jets) share one model.
//!
//! Conventions: `q[0]` is the absolute angle of link 1 from the x axis, `q[i]` the angle of
//! link i+1 relative to link i. Link i carries a point mass `mass[i]` at `com[i]` from its joint
//! and a rotational inertia `inertia[i]` about that point.
pub mod kinematics;
pub mod dynamics;
pub mod contact;
pub mod drive;
pub mod fast;
pub mod recursive;
pub mod spatial;
pub mod task;

pub use contact::{Contact, Surface};
pub use dynamics::*;
pub use kinematics::*;

use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};

/// Physical parameters of an N-joint arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmParams<const N: usize> {
    pub length: SVector<f64, N>,
    pub mass: SVector<f64, N>,
    /// Distance of link i's centre of mass from joint i, along the link.
    pub com: SVector<f64, N>,
    /// Rotational inertia of link i about its centre of mass.
    pub inertia: SVector<f64, N>,
    /// Joint i has a torsional spring between motor and link (Spong's model).
    pub elastic: SVector<bool, N>,
    pub stiffness: SVector<f64, N>,
    /// Damping of the torsional spring, in parallel with it.
    pub spring_damping: SVector<f64, N>,
    /// Rotor inertia: its own coordinate for an elastic joint, added to D_ii for a rigid one.
    pub motor_inertia: SVector<f64, N>,
    /// Viscous friction coefficient, acting on the driven shaft (motor of an elastic joint).
    pub viscous: SVector<f64, N>,
    /// Coulomb friction torque: smoothed as `coulomb · tanh(rate / coulomb_velocity)` in the
    /// controllers' models, stick–slip in the plant (`dynamics::stick_slip_accelerations`).
    pub coulomb: SVector<f64, N>,
    pub coulomb_velocity: f64,
    /// Gravity acceleration vector in the arm's plane (0 for the thesis' horizontal arm).
    pub gravity: Vector2<f64>,
}

impl<const N: usize> ArmParams<N> {
    /// The thesis arm (links of 1 m, 10 kg point masses at the distal ends, horizontal),
    /// every joint elastic with K = 100 N·m/rad and D_m = 1 kg·m².
    pub fn thesis() -> Self {
        Self {
            length: SVector::repeat(1.0),
            mass: SVector::repeat(10.0),
            com: SVector::repeat(1.0),
            inertia: SVector::zeros(),
            elastic: SVector::repeat(true),
            stiffness: SVector::repeat(100.0),
            spring_damping: SVector::zeros(),
            motor_inertia: SVector::repeat(1.0),
            viscous: SVector::zeros(),
            coulomb: SVector::zeros(),
            coulomb_velocity: 1e-3,
            gravity: Vector2::zeros(),
        }
    }

    /// The same arm with rigid joints.
    pub fn rigid(mut self) -> Self {
        self.elastic = SVector::repeat(false);
        self
    }

    /// The chapter-4 arm (thesis §4.7): the thesis links with rigid joints and no rotor inertia,
    /// so the point masses are all the inertia there is.
    pub fn thesis_rigid() -> Self {
        let mut arm = Self::thesis().rigid();
        arm.motor_inertia = SVector::zeros();
        arm
    }

    /// Joint i's drive (its spring, rotor and friction).
    #[inline]
    pub fn drive(&self, i: usize) -> drive::JointDrive {
        drive::JointDrive {
            elastic: self.elastic[i],
            stiffness: self.stiffness[i],
            damping: self.spring_damping[i],
            motor_inertia: self.motor_inertia[i],
            viscous: self.viscous[i],
            coulomb: self.coulomb[i],
        }
    }

    /// Checks physical validity; the error names the offending variable in the FMU's naming,
    /// after `prefix` (e.g. "model." for a controller's copy).
    pub fn validate(&self, prefix: &str) -> Result<(), String> {
        let check = |ok: bool, name: String, value: f64, rule: &str| -> Result<(), String> {
            if ok && value.is_finite() { Ok(()) } else { Err(format!("{prefix}{name} = {value} is invalid: it must be {rule}")) }
        };
        for i in 0..N {
            let k = i + 1;
            check(self.length[i] > 0.0, format!("link[{k}].length"), self.length[i], "finite and > 0")?;
            check(self.mass[i] > 0.0, format!("link[{k}].mass"), self.mass[i], "finite and > 0")?;
            check(true, format!("link[{k}].com"), self.com[i], "finite")?;
            check(self.inertia[i] >= 0.0, format!("link[{k}].inertia"), self.inertia[i], "finite and >= 0")?;
            check(self.viscous[i] >= 0.0, format!("joint[{k}].viscous"), self.viscous[i], "finite and >= 0")?;
            check(self.coulomb[i] >= 0.0, format!("joint[{k}].coulomb"), self.coulomb[i], "finite and >= 0")?;
            check(self.spring_damping[i] >= 0.0, format!("joint[{k}].damping"), self.spring_damping[i], "finite and >= 0")?;
            if self.elastic[i] {
                check(self.stiffness[i] > 0.0, format!("joint[{k}].stiffness"), self.stiffness[i], "finite and > 0 for an elastic joint")?;
                check(self.motor_inertia[i] > 0.0, format!("motor[{k}].inertia"), self.motor_inertia[i], "finite and > 0 for an elastic joint")?;
            } else {
                check(self.stiffness[i] >= 0.0, format!("joint[{k}].stiffness"), self.stiffness[i], "finite and >= 0")?;
                check(self.motor_inertia[i] >= 0.0, format!("motor[{k}].inertia"), self.motor_inertia[i], "finite and >= 0")?;
            }
        }
        check(self.coulomb_velocity > 0.0, "friction.coulomb_velocity".into(), self.coulomb_velocity, "finite and > 0")?;
        check(true, "gravity[1]".into(), self.gravity[0], "finite")?;
        check(true, "gravity[2]".into(), self.gravity[1], "finite")?;
        Ok(())
    }
}

/// Mechanical state: link angles and rates, motor angles and rates. For a rigid joint the motor
/// coordinates equal the link's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmState<T: nalgebra::Scalar, const N: usize> {
    pub q: SVector<T, N>,
    pub dq: SVector<T, N>,
    pub qm: SVector<T, N>,
    pub dqm: SVector<T, N>,
}
