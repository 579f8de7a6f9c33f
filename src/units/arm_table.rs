//! The block of arm-model parameters ([`ArmParams`]) in a unit's table: the plant's own
//! (`link[1].length`, …) and the controllers' copies (`model.link[1].length`, …), built and read
//! back by one piece of code.
use super::{TableBuilder, UnitError, Values};
use crate::arm::ArmParams;
use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};

/// One parameter of the block: per joint, except `CoulombVelocity` (one row) and `Gravity` (x, y).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmRow {
    Length,
    Mass,
    Com,
    Inertia,
    Elastic,
    Stiffness,
    Damping,
    MotorInertia,
    Viscous,
    Coulomb,
    CoulombVelocity,
    Gravity,
}

/// Whose parameters the block holds; decides the descriptions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmRole {
    /// The simulated arm: bounded rows (min).
    Plant,
    /// A controller's model of the arm ("Controller model: …"), with the plant's bounds.
    Model,
}

/// Every row, in the plant's table order.
pub const PLANT_ROWS: &[&[ArmRow]] = {
    use ArmRow::*;
    &[&[Length, Mass, Com, Inertia], &[Elastic, Stiffness, Damping, MotorInertia, Viscous, Coulomb], &[CoulombVelocity], &[Gravity]]
};

/// Value references of the block; an empty list (or `None`) means the unit has no such row and
/// [`ArmParams::thesis`] supplies the value.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArmTable {
    pub joints: usize,
    pub prefix: String,
    pub length: Vec<u32>,
    pub mass: Vec<u32>,
    pub com: Vec<u32>,
    pub inertia: Vec<u32>,
    pub elastic: Vec<u32>,
    pub stiffness: Vec<u32>,
    pub damping: Vec<u32>,
    pub motor_inertia: Vec<u32>,
    pub viscous: Vec<u32>,
    pub coulomb: Vec<u32>,
    pub coulomb_velocity: Option<u32>,
    pub gravity: Option<[u32; 2]>,
}

struct RowText {
    name: String,
    unit: &'static str,
    start: f64,
    plant: String,
    /// Completes "Controller model: …".
    model: String,
    bounded: bool,
    display_unit: Option<&'static str>,
}

/// Row `row`, instance `k` (joint number, or axis 1/2 of gravity), without the prefix.
fn text(row: ArmRow, k: usize) -> RowText {
    use ArmRow::*;
    let t = ArmParams::<1>::thesis();
    let r = |name: String, unit, start, plant: String, model: String, bounded| RowText { name, unit, start, plant, model, bounded, display_unit: None };
    match row {
        Length => r(format!("link[{k}].length"), "m", t.length[0], format!("Length of link {k}"), format!("length of link {k}"), true),
        Mass => r(format!("link[{k}].mass"), "kg", t.mass[0], format!("Mass of link {k}"), format!("mass of link {k}"), true),
        Com => r(
            format!("link[{k}].com"),
            "m",
            t.com[0],
            format!("Distance of the centre of mass of link {k} from joint {k}, along the link"),
            format!("distance of the centre of mass from its joint, link {k}"),
            false,
        ),
        Inertia => r(
            format!("link[{k}].inertia"),
            "kg.m2",
            t.inertia[0],
            format!("Rotational inertia of link {k} about its centre of mass"),
            format!("rotational inertia about the centre of mass, link {k}"),
            true,
        ),
        Elastic => r(
            format!("joint[{k}].elastic"),
            "",
            if t.elastic[0] { 1.0 } else { 0.0 },
            format!("Joint {k} has a torsional spring between motor and link (false: rigid joint, the motor drives the link directly)"),
            format!("joint {k} is elastic (false: rigid)"),
            false,
        ),
        Stiffness => r(
            format!("joint[{k}].stiffness"),
            "N.m/rad",
            t.stiffness[0],
            format!("Stiffness K of the spring of joint {k} (elastic joints)"),
            format!("spring stiffness K of joint {k}"),
            true,
        ),
        Damping => r(
            format!("joint[{k}].damping"),
            "N.m.s/rad",
            t.spring_damping[0],
            format!("Damping of the spring of joint {k}, in parallel with it (elastic joints)"),
            format!("spring damping of joint {k}"),
            true,
        ),
        MotorInertia => r(
            format!("motor[{k}].inertia"),
            "kg.m2",
            t.motor_inertia[0],
            format!("Rotor inertia of motor {k}: its own coordinate for an elastic joint, added to the link inertia for a rigid one"),
            format!("rotor inertia D_m of motor {k}"),
            true,
        ),
        Viscous => r(
            format!("joint[{k}].viscous"),
            "N.m.s/rad",
            t.viscous[0],
            format!("Viscous friction of joint {k}, on the motor shaft (on the joint if rigid)"),
            format!("viscous friction of joint {k}"),
            true,
        ),
        Coulomb => r(
            format!("joint[{k}].coulomb"),
            "N.m",
            t.coulomb[0],
            format!("Coulomb friction torque of joint {k}, on the motor shaft (on the joint if rigid): the breakaway torque"),
            format!("Coulomb friction torque of joint {k}"),
            true,
        ),
        CoulombVelocity => RowText {
            display_unit: Some("deg/s"),
            ..r(
                "friction.coulomb_velocity".into(),
                "rad/s",
                t.coulomb_velocity,
                "Stick band of the Coulomb friction: below this rate a motor is held (up to coulomb) and a rigid joint's friction is coulomb·rate/coulomb_velocity".into(),
                "velocity scale of the Coulomb friction smoothing".into(),
                true,
            )
        },
        Gravity => {
            let plant = if k == 1 { "Gravity acceleration, x component (0: horizontal arm as in the thesis)" } else { "Gravity acceleration, y component" };
            let axis = ["x", "y"][k - 1];
            r(format!("gravity[{k}]"), "m/s2", t.gravity[k - 1], plant.into(), format!("gravity, {axis} component"), false)
        }
    }
}

impl ArmRow {
    /// The row's start value for instance `k` (1-based joint number, or gravity axis), as the
    /// table writes it.
    pub fn default_value(self, k: usize) -> f64 {
        text(self, k).start
    }

    fn count(self, joints: usize) -> usize {
        match self {
            ArmRow::CoulombVelocity => 1,
            ArmRow::Gravity => 2,
            _ => joints,
        }
    }
}

impl ArmTable {
    /// Adds the rows of `groups` in order; within a group, instance by instance (joint 1 of
    /// every row, then joint 2, …), as the published tables have them.
    pub fn add(b: &mut TableBuilder, joints: usize, prefix: &str, role: ArmRole, groups: &[&[ArmRow]]) -> Self {
        Self::add_with_starts(b, joints, prefix, role, groups, &|_, _| None)
    }

    /// As [`Self::add`], with start values of a robot's own where `start(row, k)` gives one.
    pub fn add_with_starts(b: &mut TableBuilder, joints: usize, prefix: &str, role: ArmRole, groups: &[&[ArmRow]], start: &dyn Fn(ArmRow, usize) -> Option<f64>) -> Self {
        // Indexed by `ArmRow as usize`, destructured below in the same order.
        let mut vrs: [Vec<u32>; 12] = Default::default();
        for group in groups {
            let instances = group.iter().map(|row| row.count(joints)).max().unwrap_or(0);
            for k in 1..=instances {
                for &row in group.iter().filter(|row| k <= row.count(joints)) {
                    let mut t = text(row, k);
                    if let Some(value) = start(row, k) {
                        t.start = value;
                    }
                    let name = format!("{prefix}{}", t.name);
                    let description = match role {
                        ArmRole::Plant => t.plant,
                        ArmRole::Model => format!("Controller model: {}", t.model),
                    };
                    let mut r = if row == ArmRow::Elastic {
                        b.boolean_parameter(name, t.start != 0.0, description)
                    } else {
                        b.parameter(name, Some(t.unit), t.start, description)
                    };
                    if t.bounded {
                        r = r.min(0.0);
                    }
                    if let Some(unit) = t.display_unit {
                        r = r.display_unit(unit);
                    }
                    vrs[row as usize].push(r.vr());
                }
            }
        }
        let [length, mass, com, inertia, elastic, stiffness, damping, motor_inertia, viscous, coulomb, coulomb_velocity, gravity] = vrs;
        Self {
            joints,
            prefix: prefix.into(),
            length,
            mass,
            com,
            inertia,
            elastic,
            stiffness,
            damping,
            motor_inertia,
            viscous,
            coulomb,
            coulomb_velocity: coulomb_velocity.first().copied(),
            gravity: gravity.try_into().ok(),
        }
    }

    /// The parameters, validated; an error names the variable with its prefix.
    pub fn read<const N: usize>(&self, values: &Values) -> Result<ArmParams<N>, UnitError> {
        self.read_with(values, |_| {})
    }

    /// As [`Self::read`], with `settle` applied before validation (e.g. a rigid model, which
    /// has no spring rows to read the joint kinds from).
    pub fn read_with<const N: usize>(&self, values: &Values, settle: impl FnOnce(&mut ArmParams<N>)) -> Result<ArmParams<N>, UnitError> {
        assert_eq!(self.joints, N, "arm table built for {} joints, read for {N}", self.joints);
        let mut arm = ArmParams::<N>::thesis();
        let fill = |target: &mut SVector<f64, N>, vrs: &[u32]| {
            if !vrs.is_empty() {
                *target = SVector::from_fn(|i, _| values.get(vrs[i]));
            }
        };
        fill(&mut arm.length, &self.length);
        fill(&mut arm.mass, &self.mass);
        fill(&mut arm.com, &self.com);
        fill(&mut arm.inertia, &self.inertia);
        fill(&mut arm.stiffness, &self.stiffness);
        fill(&mut arm.spring_damping, &self.damping);
        fill(&mut arm.motor_inertia, &self.motor_inertia);
        fill(&mut arm.viscous, &self.viscous);
        fill(&mut arm.coulomb, &self.coulomb);
        if !self.elastic.is_empty() {
            arm.elastic = SVector::from_fn(|i, _| values.flag(self.elastic[i]));
        }
        if let Some(vr) = self.coulomb_velocity {
            arm.coulomb_velocity = values.get(vr);
        }
        if let Some([x, y]) = self.gravity {
            arm.gravity = Vector2::new(values.get(x), values.get(y));
        }
        settle(&mut arm);
        arm.validate(&self.prefix).map_err(UnitError::Error)?;
        Ok(arm)
    }
}
