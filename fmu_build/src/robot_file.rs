//! The robot file: what a URDF does not say about a robot's drives (TOML; docs/robot-file.md).
//!
//! `fmu_build --urdf arm.urdf` reads `--robot FILE`, or else `arm.toml` beside the URDF if it
//! exists; without one every joint is rigid, without rotor inertia, with the URDF's friction.
//!
//! ```toml
//! gravity = [0.0, 0.0, -9.81]   # [m/s²] in the base frame (default)
//! coulomb_velocity = 1e-3       # [rad/s] stick band of the Coulomb friction (default)
//!
//! [defaults]                    # for every moving joint of the chain
//! elastic = true
//! stiffness = 5000.0            # K [N·m/rad]
//!
//! [joints.shoulder]             # one joint, by its URDF name: overrides [defaults]
//! motor_inertia = 0.3
//! ```
//!
//! A joint's keys, in `[defaults]` and `[joints.<name>]` alike (every one optional; a joint's
//! table overrides `[defaults]`, which overrides the URDF and the default):
//!
//! | key             | meaning                                                        | default |
//! |-----------------|----------------------------------------------------------------|---------|
//! | `elastic`       | Spong's spring between motor and link, else rigid               | false   |
//! | `stiffness`     | spring stiffness K [N·m/rad]; > 0 if elastic                    | 0       |
//! | `damping`       | damping in parallel with the spring [N·m·s/rad]                 | 0       |
//! | `motor_inertia` | rotor inertia [kg·m²] (through the gear); > 0 if elastic; added to the link's if rigid | 0 |
//! | `viscous`       | viscous friction on the motor shaft (the joint if rigid) [N·m·s/rad] | URDF `<dynamics damping>`, else 0 |
//! | `coulomb`       | Coulomb friction torque [N·m], same place                       | URDF `<dynamics friction>`, else 0 |
//!
//! Every number must be finite and not negative. A key or a table not listed, or a joint name
//! that is not a moving joint of the chain, is an error.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use flexarm::arm::spatial::{JointDrive, RobotDescription};
use serde::Deserialize;

/// Gravity in the base frame without a robot file's `gravity` [m/s²].
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
/// Stick band of the Coulomb friction without a robot file's `coulomb_velocity` [rad/s].
pub const DEFAULT_COULOMB_VELOCITY: f64 = 1e-3;

/// A robot file as written (see the module documentation).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub gravity: Option<[f64; 3]>,
    pub coulomb_velocity: Option<f64>,
    #[serde(default)]
    pub defaults: DriveEntry,
    #[serde(default)]
    pub joints: BTreeMap<String, DriveEntry>,
}

/// One joint's drive keys as written (all optional).
#[derive(Debug, Default, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveEntry {
    pub elastic: Option<bool>,
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
    pub motor_inertia: Option<f64>,
    pub viscous: Option<f64>,
    pub coulomb: Option<f64>,
}

impl DriveEntry {
    /// This entry's keys, the missing ones from `fallback`.
    fn or(self, fallback: DriveEntry) -> DriveEntry {
        DriveEntry {
            elastic: self.elastic.or(fallback.elastic),
            stiffness: self.stiffness.or(fallback.stiffness),
            damping: self.damping.or(fallback.damping),
            motor_inertia: self.motor_inertia.or(fallback.motor_inertia),
            viscous: self.viscous.or(fallback.viscous),
            coulomb: self.coulomb.or(fallback.coulomb),
        }
    }
}

/// The robot file to read for `urdf`: `given` (which must exist), else `<urdf stem>.toml`
/// beside the URDF if it exists, else none.
pub fn resolve(urdf: &Path, given: Option<&Path>) -> Result<Option<PathBuf>, String> {
    if let Some(path) = given {
        if !path.is_file() {
            return Err(format!("the robot file {} does not exist", path.display()));
        }
        return Ok(Some(path.to_path_buf()));
    }
    let beside = urdf.with_extension("toml");
    Ok(beside.is_file().then_some(beside))
}

impl RobotFile {
    pub fn read(path: &Path) -> Result<RobotFile, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read the robot file {}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn parse(text: &str) -> Result<RobotFile, String> {
        toml::from_str(text).map_err(|e| format!("not a robot file: {}", e.to_string().trim_end()))
    }

    /// Sets `robot`'s gravity, stick band and drives, and checks them (also without a file:
    /// `RobotFile::default()` checks the URDF's friction). The friction the URDF gave (in
    /// `robot`'s drives) stays where neither the joint's table nor `[defaults]` names it.
    pub fn apply(&self, robot: &mut RobotDescription) -> Result<(), String> {
        let moving: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
        if let Some(unknown) = self.joints.keys().find(|name| !moving.contains(&name.as_str())) {
            return Err(format!(
                "[joints.{unknown}]: {unknown:?} is not a moving joint of the chain from {:?} to {:?} (those are: {})",
                robot.base_link,
                robot.tip_link,
                moving.join(", ")
            ));
        }
        let gravity = self.gravity.unwrap_or(DEFAULT_GRAVITY);
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(format!("gravity = {gravity:?} is not finite"));
        }
        let coulomb_velocity = self.coulomb_velocity.unwrap_or(DEFAULT_COULOMB_VELOCITY);
        if !(coulomb_velocity.is_finite() && coulomb_velocity > 0.0) {
            return Err(format!("coulomb_velocity = {coulomb_velocity} must be positive"));
        }
        robot.gravity = gravity;
        robot.coulomb_velocity = coulomb_velocity;
        for joint in &mut robot.joints {
            let entry = self.joints.get(&joint.name).copied().unwrap_or_default().or(self.defaults);
            let urdf = joint.drive;
            let drive = JointDrive {
                elastic: entry.elastic.unwrap_or(false),
                stiffness: entry.stiffness.unwrap_or(0.0),
                damping: entry.damping.unwrap_or(0.0),
                motor_inertia: entry.motor_inertia.unwrap_or(0.0),
                viscous: entry.viscous.unwrap_or(urdf.viscous),
                coulomb: entry.coulomb.unwrap_or(urdf.coulomb),
            };
            let name = &joint.name;
            for (key, value) in [
                ("stiffness", drive.stiffness),
                ("damping", drive.damping),
                ("motor_inertia", drive.motor_inertia),
                ("viscous", drive.viscous),
                ("coulomb", drive.coulomb),
            ] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(format!("joint {name:?}: {key} = {value} must be finite and not negative"));
                }
            }
            if drive.elastic && drive.stiffness <= 0.0 {
                return Err(format!("joint {name:?} is elastic: it needs a stiffness > 0 (has {})", drive.stiffness));
            }
            if drive.elastic && drive.motor_inertia <= 0.0 {
                return Err(format!("joint {name:?} is elastic: it needs a motor_inertia > 0 (has {})", drive.motor_inertia));
            }
            joint.drive = drive;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm::arm::spatial::{JointDescription, LinkInertia};

    fn robot(names: &[&str]) -> RobotDescription {
        let joint = |name: &str| JointDescription {
            name: name.into(),
            link: format!("{name}_link"),
            origin_xyz: [0.0; 3],
            origin_rpy: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            inertia: LinkInertia { mass: 1.0, com: [0.0; 3], inertia: [0.1, 0.0, 0.0, 0.1, 0.0, 0.1] },
            drive: JointDrive { viscous: 0.25, ..JointDrive::RIGID },
        };
        RobotDescription {
            name: "r".into(),
            base_link: "base".into(),
            tip_link: "tip".into(),
            joints: names.iter().map(|n| joint(n)).collect(),
            tip_xyz: [0.0; 3],
            tip_rpy: [0.0; 3],
            gravity: DEFAULT_GRAVITY,
            coulomb_velocity: DEFAULT_COULOMB_VELOCITY,
        }
    }

    /// The TOML blocks of a Markdown text or a doc comment.
    fn toml_blocks(text: &str) -> Vec<String> {
        let mut blocks = Vec::new();
        let mut block: Option<String> = None;
        for line in text.lines() {
            let line = line.trim_start();
            let line = line.strip_prefix("//!").map_or(line, |l| l.strip_prefix(' ').unwrap_or(l));
            match (&mut block, line.trim_end()) {
                (None, "```toml") => block = Some(String::new()),
                (Some(_), "```") => blocks.push(block.take().unwrap_or_default()),
                (Some(b), l) => {
                    b.push_str(l);
                    b.push('\n');
                }
                (None, _) => {}
            }
        }
        blocks
    }

    #[test]
    fn the_documented_examples_read() {
        let docs = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/robot-file.md")).unwrap();
        let blocks = toml_blocks(&docs);
        assert_eq!(blocks.len(), 1, "docs/robot-file.md: one TOML example");
        let mut arm = robot(&["shoulder", "elbow", "wrist"]);
        RobotFile::parse(&blocks[0]).unwrap().apply(&mut arm).unwrap();
        let drives: Vec<JointDrive> = arm.joints.iter().map(|j| j.drive).collect();
        let elastic = JointDrive { elastic: true, stiffness: 5000.0, damping: 2.0, motor_inertia: 0.3, viscous: 0.25, coulomb: 0.8 };
        assert_eq!(drives, [elastic, JointDrive { motor_inertia: 0.1, coulomb: 0.0, ..elastic }, JointDrive { elastic: false, motor_inertia: 0.0, coulomb: 0.0, ..elastic }]);

        let module = toml_blocks(include_str!("robot_file.rs"));
        assert_eq!(module.len(), 1, "robot_file.rs: one TOML example");
        let mut one = robot(&["shoulder"]);
        RobotFile::parse(&module[0]).unwrap().apply(&mut one).unwrap();
        assert_eq!(one.joints[0].drive, JointDrive { elastic: true, stiffness: 5000.0, damping: 0.0, motor_inertia: 0.3, viscous: 0.25, coulomb: 0.0 });
    }

    #[test]
    fn an_empty_file_changes_nothing_but_checks() {
        let mut arm = robot(&["a"]);
        let before = arm.clone();
        RobotFile::parse("").unwrap().apply(&mut arm).unwrap();
        assert_eq!(arm, before);
        arm.joints[0].drive.viscous = -1.0;
        assert!(RobotFile::default().apply(&mut arm).unwrap_err().contains("viscous"));
    }
}
