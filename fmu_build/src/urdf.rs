//! A URDF (and its robot file, robot_file.rs) as a [`RobotDescription`]: the serial chain from
//! a base link to a tip link, with every fixed part merged, as the spatial plant needs it.
//!
//! What goes where:
//! - **The chain** is the path of joints from the tip link up to the base link (by default the
//!   URDF's root, the link without a parent joint). Its revolute and continuous joints move (a
//!   continuous joint is a revolute one without limits: the description carries no limits).
//!   Prismatic, planar, floating and spherical joints on the chain are not supported yet: an
//!   error names the joint.
//! - **Fixed joints on the chain** fold into the next moving joint's origin (the transforms
//!   composed, written back as xyz + rpy, URDF's R = Rz(yaw)·Ry(pitch)·Rx(roll)); those between
//!   the base and the first moving joint fold into the first joint's origin, those between the
//!   last moving joint and the tip link into `tip_xyz`/`tip_rpy`. `tip_offset` then moves the
//!   tip frame's origin along the tip frame's own axes.
//! - **Mass.** A moving joint moves one rigid body: its child link, the links fixed to it along
//!   the chain up to the next moving joint, and everything hanging on any of these off the
//!   chain through fixed joints. The last moving joint's body also takes everything after it
//!   (a hand, fingers, sensors, whatever hangs on the tip or on the links between the last
//!   joint and the tip), through joints of any type, each locked at zero (its origin only).
//!   Each link's `<inertial>` (its `<origin xyz rpy>` places the centre of mass frame) is
//!   carried into the joint frame (rotation of the tensor, then the parallel-axis theorem about
//!   the body's centre of mass). A moving joint that hangs on a body before the last moving one
//!   (directly or below a fixed joint) makes the robot not a serial chain: an error names it.
//! - **The base is fixed**: the base link, the links fixed to it before the first moving joint
//!   and everything hanging on those (whatever its joints) contribute nothing and are not checked.
//! - `<dynamics damping friction>` of a moving joint gives its drive's `viscous` and `coulomb`
//!   (the robot file may override them); everything else of the drive comes from the robot file
//!   (default: rigid, no rotor inertia).
//!
//! Checks (each an error naming the element): a missing or unreadable file, malformed XML or
//! not a URDF; two links or two joints of one name; a joint naming an unknown link; a link
//! with two parent joints, or joints that close a loop; an unknown tip or base link, or a tip
//! that is not below the base; no moving joint between them; an unsupported joint type on the
//! chain; a moving joint off the chain before the last moving joint; a zero (or non-finite)
//! axis; a non-finite number; of every link that contributes mass: a negative mass, or an
//! inertia tensor that is not positive semidefinite (a point mass, tensor zero, is fine; so is a
//! massless link, `<inertial>` absent or mass 0); of every moving body after merging: no mass,
//! or an inertia tensor that is not positive definite (the dynamics inverts it). Massless
//! intermediate links are fine (as in Pinocchio) as long as the body they belong to has mass.
use std::collections::{HashMap, HashSet};
use std::path::Path;

use flexarm::arm::spatial::{JointDescription, JointDrive, LinkInertia, RobotDescription};
use nalgebra::{Matrix3, Vector3};

use crate::robot_file::{self, RobotFile};

/// Reads the URDF `urdf` and its robot file into the description of the chain from `base`
/// (default: the URDF's root link) to `tip`, with the tip frame moved by `tip_offset` along its
/// own axes. The robot file is `robot_file` if given, else `<urdf stem>.toml` beside the URDF
/// if there is one, else none (every joint rigid). See the module documentation for what merges
/// where and which errors there are; prismatic joints on the chain are not supported yet.
pub fn read_robot(urdf: &Path, tip: &str, base: Option<&str>, tip_offset: [f64; 3], robot_file: Option<&Path>) -> Result<RobotDescription, String> {
    let text = std::fs::read_to_string(urdf).map_err(|e| format!("cannot read the URDF {}: {e}", urdf.display()))?;
    let parsed = urdf_rs::read_from_string(&text).map_err(|e| match xml_error(&text) {
        Some(xml) => format!("{}: {xml}", urdf.display()),
        None => format!("{}: not a readable URDF: {e}", urdf.display()),
    })?;
    let mut robot = describe_chain(&parsed, tip, base, tip_offset).map_err(|e| format!("{}: {e}", urdf.display()))?;
    match robot_file::resolve(urdf, robot_file)? {
        Some(path) => RobotFile::read(&path)?.apply(&mut robot).map_err(|e| format!("{}: {e}", path.display()))?,
        None => RobotFile::default().apply(&mut robot).map_err(|e| format!("{}: {e}", urdf.display()))?,
    }
    Ok(robot)
}

/// Where XML is malformed, if it is (urdf-rs's own message has no position).
fn xml_error(text: &str) -> Option<String> {
    let mut reader = quick_xml::Reader::from_str(text);
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Eof) => return None,
            Ok(_) => {}
            Err(e) => {
                let at = (reader.error_position() as usize).min(text.len());
                let line = text.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
                return Some(format!("malformed XML at line {line}: {e}"));
            }
        }
    }
}

/// The chain of a parsed URDF from `base` to `tip`, with rigid drives, the URDF's friction,
/// the default gravity and stick band (the robot file's work, [`RobotFile::apply`], comes after).
pub fn describe_chain(robot: &urdf_rs::Robot, tip: &str, base: Option<&str>, tip_offset: [f64; 3]) -> Result<RobotDescription, String> {
    let tree = Tree::new(robot)?;
    if !tree.links.contains_key(tip) {
        return Err(format!("the tip link {tip:?} is not in the URDF (its links: {})", tree.link_names()));
    }
    if let Some(base) = base
        && !tree.links.contains_key(base)
    {
        return Err(format!("the base link {base:?} is not in the URDF (its links: {})", tree.link_names()));
    }
    // From the tip up to the base (or the root).
    let mut chain: Vec<&urdf_rs::Joint> = Vec::new();
    let mut link = tip;
    while Some(link) != base {
        match tree.parent.get(link) {
            Some(joint) => {
                chain.push(joint);
                link = &joint.parent.link;
            }
            None if base.is_some() => {
                return Err(format!("the tip link {tip:?} is not below the base link {:?} (the root above it is {link:?})", base.unwrap_or_default()));
            }
            None => break,
        }
    }
    chain.reverse();
    let base_link = link;
    if chain.is_empty() {
        return Err(format!("the tip link {tip:?} is the base link: there is no joint between them"));
    }
    for joint in &chain {
        use urdf_rs::JointType::*;
        match joint.joint_type {
            Revolute | Continuous | Fixed => {}
            Prismatic => return Err(format!("joint {:?} on the chain from {base_link:?} to {tip:?} is prismatic: prismatic joints are not supported yet", joint.name)),
            ref other => {
                let kind = format!("{other:?}").to_lowercase();
                return Err(format!("joint {:?} on the chain from {base_link:?} to {tip:?} is {kind}: only revolute, continuous and fixed joints are supported", joint.name));
            }
        }
    }
    let Some(last_moving) = chain.iter().rposition(|j| is_moving(j)) else {
        return Err(format!("no revolute or continuous joint between the base link {base_link:?} and the tip link {tip:?}"));
    };

    let mut joints: Vec<JointDescription> = Vec::new();
    let mut bodies: Vec<Vec<Part>> = Vec::new();
    // The current chain link's frame in the current body's joint frame (in the base frame
    // before the first moving joint).
    let mut frame = Frame::IDENTITY;
    for (i, joint) in chain.iter().enumerate() {
        let origin = Frame::from_pose(&joint.origin, &format!("joint {:?}: <origin>", joint.name))?;
        if is_moving(joint) {
            let placement = frame.then(&origin);
            joints.push(JointDescription {
                name: joint.name.clone(),
                link: joint.child.link.clone(),
                origin_xyz: placement.xyz(),
                origin_rpy: placement.rpy(),
                axis: unit_axis(joint)?,
                inertia: LinkInertia { mass: 0.0, com: [0.0; 3], inertia: [0.0; 6] }, // merged below
                drive: urdf_drive(joint)?,
            });
            bodies.push(Vec::new());
            frame = Frame::IDENTITY;
        } else {
            frame = frame.then(&origin);
        }
        let Some(parts) = bodies.last_mut() else { continue }; // still fixed to the base
        let link = joint.child.link.as_str();
        // Moving joints hanging here are locked once no moving joint follows on the chain.
        let locked = i >= last_moving;
        tree.add_link(link, &frame, parts)?;
        let next = chain.get(i + 1).map(|j| j.name.as_str());
        for hanging in tree.children(link).filter(|j| Some(j.name.as_str()) != next) {
            tree.add_subtree(hanging, &frame, locked, link, parts)?;
        }
    }
    for (joint, parts) in joints.iter_mut().zip(&bodies) {
        joint.inertia = merge(parts, joint)?;
    }
    let offset = Vector3::from(tip_offset);
    if !offset.iter().all(|v| v.is_finite()) {
        return Err(format!("the tip offset {tip_offset:?} is not finite"));
    }
    let tip_frame = Frame { rot: frame.rot, pos: frame.pos + frame.rot * offset };
    Ok(RobotDescription {
        name: robot.name.clone(),
        base_link: base_link.to_string(),
        tip_link: tip.to_string(),
        joints,
        tip_xyz: tip_frame.xyz(),
        tip_rpy: tip_frame.rpy(),
        gravity: robot_file::DEFAULT_GRAVITY,
        coulomb_velocity: robot_file::DEFAULT_COULOMB_VELOCITY,
    })
}

fn is_moving(joint: &urdf_rs::Joint) -> bool {
    matches!(joint.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous)
}

fn unit_axis(joint: &urdf_rs::Joint) -> Result<[f64; 3], String> {
    let axis = Vector3::from(joint.axis.xyz.0);
    let norm = axis.norm();
    if !norm.is_finite() || norm < 1e-12 {
        return Err(format!("joint {:?}: the axis {:?} is not a direction (zero or not finite)", joint.name, joint.axis.xyz.0));
    }
    Ok((axis / norm).into())
}

/// A rigid drive with the URDF's `<dynamics damping friction>` as viscous and Coulomb friction.
fn urdf_drive(joint: &urdf_rs::Joint) -> Result<JointDrive, String> {
    let (viscous, coulomb) = joint.dynamics.as_ref().map_or((0.0, 0.0), |d| (d.damping, d.friction));
    for (value, what) in [(viscous, "damping"), (coulomb, "friction")] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(format!("joint {:?}: <dynamics {what}=\"{value}\"> must be finite and not negative", joint.name));
        }
    }
    Ok(JointDrive { viscous, coulomb, ..JointDrive::RIGID })
}

/// Links and joints by name, checked to form a tree.
struct Tree<'a> {
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    /// The joint whose child a link is.
    parent: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// The joints whose parent a link is, in file order.
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, String> {
        let mut links = HashMap::new();
        for link in &robot.links {
            if links.insert(link.name.as_str(), link).is_some() {
                return Err(format!("two links are named {:?}", link.name));
            }
        }
        let mut names = HashSet::new();
        let mut parent: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for joint in &robot.joints {
            if !names.insert(joint.name.as_str()) {
                return Err(format!("two joints are named {:?}", joint.name));
            }
            for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
                if !links.contains_key(link.as_str()) {
                    return Err(format!("joint {:?}: its {role} link {link:?} is not in the URDF", joint.name));
                }
            }
            if joint.parent.link == joint.child.link {
                return Err(format!("joint {:?} joins link {:?} to itself (a loop)", joint.name, joint.child.link));
            }
            if let Some(other) = parent.insert(joint.child.link.as_str(), joint) {
                return Err(format!(
                    "link {:?} has two parent joints, {:?} and {:?}: a URDF is a tree (a closed loop cannot be described)",
                    joint.child.link, other.name, joint.name
                ));
            }
            children.entry(joint.parent.link.as_str()).or_default().push(joint);
        }
        // With one parent each, a loop is a cycle of links that never reaches a root.
        for start in links.keys() {
            let mut link = *start;
            for _ in 0..=links.len() {
                match parent.get(link) {
                    Some(joint) => link = &joint.parent.link,
                    None => break,
                }
            }
            if let Some(joint) = parent.get(link) {
                return Err(format!("the joints form a loop: joint {:?} (parent {:?}, child {:?}) is on it", joint.name, joint.parent.link, joint.child.link));
            }
        }
        Ok(Self { links, parent, children })
    }

    fn link_names(&self) -> String {
        let mut names: Vec<&str> = self.links.keys().copied().collect();
        names.sort_unstable();
        const SHOWN: usize = 30;
        let more = names.len().saturating_sub(SHOWN);
        names.truncate(SHOWN);
        let mut text = names.join(", ");
        if more > 0 {
            text.push_str(&format!(" and {more} more"));
        }
        text
    }

    fn children(&self, link: &str) -> impl Iterator<Item = &'a urdf_rs::Joint> + '_ {
        self.children.get(link).into_iter().flatten().copied()
    }

    /// Adds the mass of `link`, whose frame is `frame` in the body's joint frame.
    fn add_link(&self, link: &str, frame: &Frame, parts: &mut Vec<Part>) -> Result<(), String> {
        let inertial = &self.links[link].inertial;
        let what = format!("link {link:?}: <inertial>");
        let mass = inertial.mass.value;
        let i = &inertial.inertia;
        let tensor = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        if !mass.is_finite() || !tensor.iter().all(|v| v.is_finite()) {
            return Err(format!("{what}: the mass or the inertia is not a finite number"));
        }
        if mass < 0.0 {
            return Err(format!("{what}: the mass {mass} is negative"));
        }
        let eigenvalues = tensor.symmetric_eigenvalues();
        let scale = eigenvalues.amax();
        if eigenvalues.min() < -1e-9 * scale {
            return Err(format!(
                "{what}: the inertia tensor (ixx {} ixy {} ixz {} iyy {} iyz {} izz {}) is not positive semidefinite (eigenvalues {})",
                i.ixx,
                i.ixy,
                i.ixz,
                i.iyy,
                i.iyz,
                i.izz,
                format_values(eigenvalues.as_slice())
            ));
        }
        if mass == 0.0 && scale == 0.0 {
            return Ok(());
        }
        let com = frame.then(&Frame::from_pose(&inertial.origin, &format!("{what} <origin>"))?);
        parts.push(Part { mass, com: com.pos, inertia: com.rot * tensor * com.rot.transpose() });
        Ok(())
    }

    /// Adds everything below `joint`, which hangs on the link whose frame is `frame` (a chain
    /// link `on`): with its moving joints locked at zero if `locked`, else an error for one.
    fn add_subtree(&self, joint: &urdf_rs::Joint, frame: &Frame, locked: bool, on: &str, parts: &mut Vec<Part>) -> Result<(), String> {
        if !locked && joint.joint_type != urdf_rs::JointType::Fixed {
            let kind = format!("{:?}", joint.joint_type).to_lowercase();
            return Err(format!(
                "not a serial chain: the {kind} joint {:?} branches off the chain at link {on:?}, before the last moving joint (only fixed joints may hang there)",
                joint.name
            ));
        }
        let frame = frame.then(&Frame::from_pose(&joint.origin, &format!("joint {:?}: <origin>", joint.name))?);
        self.add_link(&joint.child.link, &frame, parts)?;
        for below in self.children(&joint.child.link) {
            self.add_subtree(below, &frame, locked, on, parts)?;
        }
        Ok(())
    }
}

/// One link's mass in a body's joint frame: the inertia about its own centre of mass, in the
/// joint frame's axes.
struct Part {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

/// The mass properties of the body `joint` moves: the total mass, its centre, and the
/// parallel-axis sum of the parts' tensors about that centre.
fn merge(parts: &[Part], joint: &JointDescription) -> Result<LinkInertia, String> {
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    if mass <= 0.0 {
        return Err(format!(
            "joint {:?} moves no mass: link {:?} and the links fixed to it have no <inertial> with a positive mass (a moving body needs one)",
            joint.name, joint.link
        ));
    }
    let com = parts.iter().map(|p| p.com * p.mass).sum::<Vector3<f64>>() / mass;
    let mut inertia = Matrix3::zeros();
    for part in parts {
        let d = part.com - com;
        inertia += part.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * part.mass;
    }
    let inertia = (inertia + inertia.transpose()) / 2.0;
    let eigenvalues = inertia.symmetric_eigenvalues();
    if inertia.cholesky().is_none() || eigenvalues.min() <= 1e-12 * eigenvalues.amax() {
        return Err(format!(
            "link {:?} (moved by joint {:?}): its inertia tensor, with everything fixed to it merged, is not positive definite (eigenvalues {}): \
             the body needs rotational inertia about every axis",
            joint.link,
            joint.name,
            format_values(eigenvalues.as_slice())
        ));
    }
    Ok(LinkInertia {
        mass,
        com: com.into(),
        inertia: [inertia[(0, 0)], inertia[(0, 1)], inertia[(0, 2)], inertia[(1, 1)], inertia[(1, 2)], inertia[(2, 2)]],
    })
}

fn format_values(values: &[f64]) -> String {
    values.iter().map(|v| format!("{v:.3e}")).collect::<Vec<_>>().join(", ")
}

/// A placement: a frame's rotation and origin in another frame.
#[derive(Clone, Copy, Debug)]
struct Frame {
    rot: Matrix3<f64>,
    pos: Vector3<f64>,
}

impl Frame {
    const IDENTITY: Frame = Frame {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        pos: Vector3::new(0.0, 0.0, 0.0),
    };

    fn from_pose(pose: &urdf_rs::Pose, what: &str) -> Result<Frame, String> {
        if !pose.xyz.iter().chain(pose.rpy.iter()).all(|v| v.is_finite()) {
            return Err(format!("{what}: xyz {:?} rpy {:?} is not finite", pose.xyz.0, pose.rpy.0));
        }
        Ok(Frame { rot: rotation_rpy(pose.rpy.0), pos: Vector3::from(pose.xyz.0) })
    }

    /// `child` (placed in this frame) in this frame's parent.
    fn then(&self, child: &Frame) -> Frame {
        Frame { rot: self.rot * child.rot, pos: self.pos + self.rot * child.pos }
    }

    fn xyz(&self) -> [f64; 3] {
        self.pos.into()
    }

    fn rpy(&self) -> [f64; 3] {
        rpy_of(&self.rot)
    }
}

/// URDF's rotation of roll, pitch, yaw, R = Rz(yaw)·Ry(pitch)·Rx(roll), and back: the library's,
/// so that the plant rebuilds from the written angles the rotation computed here.
pub use flexarm::arm::spatial::model::{rotation_from_rpy as rotation_rpy, rpy_from_rotation as rpy_of};

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;
    use std::path::PathBuf;

    /// A fresh, empty directory for one test.
    fn temp_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fmu_build-urdf-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
    }

    #[track_caller]
    fn assert_close(actual: &[f64], expected: &[f64], what: &str) {
        assert_eq!(actual.len(), expected.len(), "{what}");
        assert!(actual.iter().zip(expected).all(|(a, b)| close(*a, *b)), "{what}: {actual:?}, expected {expected:?}");
    }

    #[track_caller]
    fn error_of(result: Result<RobotDescription, String>) -> String {
        match result {
            Ok(robot) => panic!("expected an error, read {robot:#?}"),
            Err(message) => {
                println!("{message}");
                message
            }
        }
    }

    #[track_caller]
    fn assert_names(message: &str, parts: &[&str]) {
        for part in parts {
            assert!(message.contains(part), "{message:?} does not say {part:?}");
        }
        assert_eq!(message.lines().count(), 1, "one line: {message:?}");
    }

    fn inertial(mass: f64, xyz: &str, rpy: &str, [ixx, ixy, ixz, iyy, iyz, izz]: [f64; 6]) -> String {
        format!(
            r#"<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/><inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/></inertial>"#
        )
    }

    /// The test robot: base -(fixed "mount")- pedestal -(j1)- link1 -(fixed "mid")- link_mid
    /// -(j2)- link2 -(fixed "flange")- tool0 (the tip) -(fixed "hand_joint")- hand, with two
    /// prismatic fingers on the hand, a point-mass sensor fixed on link1, and a table and a
    /// revolute fan on the base (ignored: the base is fixed). `link_mid_inertial` and
    /// `extra` (more XML) vary it for the error tests.
    fn robot_xml(link_mid_inertial: &str, extra: &str) -> String {
        let link1 = inertial(2.0, "0 0 0.1", "0 0 0", [0.02, 0.0, 0.0, 0.02, 0.0, 0.01]);
        let sensor = inertial(0.2, "0 0 0", "0 0 0", [0.0; 6]);
        let link2 = inertial(1.5, "0.2 0 0", "0 0 0", [0.001, 0.0, 0.0, 0.01, 0.0, 0.01]);
        // The hand's centre of mass frame is turned Rz(π/2): its tensor diag(0.002, 0.001, 0.003)
        // is diag(0.001, 0.002, 0.003) in the hand's axes.
        let hand = inertial(0.5, "0 0 0.05", &format!("0 0 {FRAC_PI_2}"), [0.002, 0.0, 0.0, 0.001, 0.0, 0.003]);
        let finger = inertial(0.1, "0 0 0.02", "0 0 0", [1e-5, 0.0, 0.0, 1e-5, 0.0, 2e-6]);
        let heavy = inertial(50.0, "0 0 0", "0 0 0", [1.0, 0.0, 0.0, 1.0, 0.0, 1.0]);
        format!(
            r#"<?xml version="1.0"?>
<robot name="test arm">
  <link name="base">{heavy}</link>
  <link name="table">{heavy}</link>
  <link name="fan">{heavy}</link>
  <link name="pedestal">{heavy}</link>
  <link name="link1">{link1}</link>
  <link name="sensor">{sensor}</link>
  <link name="link_mid">{link_mid_inertial}</link>
  <link name="link2">{link2}</link>
  <link name="tool0"/>
  <link name="hand">{hand}</link>
  <link name="finger_l">{finger}</link>
  <link name="finger_r">{finger}</link>
  <joint name="table_joint" type="fixed"><parent link="base"/><child link="table"/><origin xyz="1 0 0"/></joint>
  <joint name="fan_joint" type="revolute"><parent link="base"/><child link="fan"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="mount" type="fixed"><parent link="base"/><child link="pedestal"/><origin xyz="0 0 0.1"/></joint>
  <joint name="j1" type="revolute">
    <parent link="pedestal"/><child link="link1"/><origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 2"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/><dynamics damping="0.5" friction="0.2"/>
  </joint>
  <joint name="sensor_joint" type="fixed"><parent link="link1"/><child link="sensor"/><origin xyz="0.05 0 0.1"/></joint>
  <joint name="mid" type="fixed"><parent link="link1"/><child link="link_mid"/><origin xyz="0 0 0.2" rpy="0 0 {FRAC_PI_2}"/></joint>
  <joint name="j2" type="continuous"><parent link="link_mid"/><child link="link2"/><origin xyz="0.4 0 0" rpy="{FRAC_PI_2} 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="flange" type="fixed"><parent link="link2"/><child link="tool0"/><origin xyz="0.4 0 0" rpy="0 {FRAC_PI_2} 0"/></joint>
  <joint name="hand_joint" type="fixed"><parent link="tool0"/><child link="hand"/><origin xyz="0 0 0.01"/></joint>
  <joint name="finger_l_joint" type="prismatic"><parent link="hand"/><child link="finger_l"/><origin xyz="0 0.02 0.1"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
  <joint name="finger_r_joint" type="prismatic"><parent link="hand"/><child link="finger_r"/><origin xyz="0 -0.02 0.1"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
  {extra}
</robot>
"#
        )
    }

    fn link_mid() -> String {
        inertial(1.0, "0.1 0 0", "0 0 0", [0.001, 0.0, 0.0, 0.002, 0.0, 0.003])
    }

    fn parse(xml: &str) -> urdf_rs::Robot {
        urdf_rs::read_from_string(xml).unwrap()
    }

    /// The inertia about `com` of point masses (mass, position) and tensors (already in the
    /// frame's axes), by the parallel-axis theorem written out per component.
    fn by_hand(parts: &[(f64, [f64; 3], [f64; 6])], com: [f64; 3]) -> [f64; 6] {
        let mut sum = [0.0; 6];
        for (m, c, i) in parts {
            let (dx, dy, dz) = (c[0] - com[0], c[1] - com[1], c[2] - com[2]);
            sum[0] += i[0] + m * (dy * dy + dz * dz);
            sum[1] += i[1] - m * dx * dy;
            sum[2] += i[2] - m * dx * dz;
            sum[3] += i[3] + m * (dx * dx + dz * dz);
            sum[4] += i[4] - m * dy * dz;
            sum[5] += i[5] + m * (dx * dx + dy * dy);
        }
        sum
    }

    #[test]
    fn merges_fixed_links_folds_origins_and_places_the_tip() {
        let robot = describe_chain(&parse(&robot_xml(&link_mid(), "")), "tool0", None, [0.0, 0.0, 0.1]).unwrap();
        assert_eq!(robot.name, "test arm");
        assert_eq!((robot.base_link.as_str(), robot.tip_link.as_str()), ("base", "tool0"));
        assert_eq!(robot.joints.len(), 2);
        let (j1, j2) = (&robot.joints[0], &robot.joints[1]);
        assert_eq!((j1.name.as_str(), j1.link.as_str(), j2.name.as_str(), j2.link.as_str()), ("j1", "link1", "j2", "link2"));

        // j1: the fixed mount (0.1 up) folded into its origin; the axis normalised.
        assert_close(&j1.origin_xyz, &[0.0, 0.0, 0.4], "j1 origin xyz");
        assert_close(&j1.origin_rpy, &[0.0; 3], "j1 origin rpy");
        assert_close(&j1.axis, &[0.0, 0.0, 1.0], "j1 axis");
        assert_eq!(j1.drive, JointDrive { viscous: 0.5, coulomb: 0.2, ..JointDrive::RIGID });
        // Body 1: link1, the sensor (a point mass) at (0.05, 0, 0.1), and link_mid (frame at
        // (0, 0, 0.2) turned Rz(π/2)): its centre (0.1, 0, 0) lands at (0, 0.1, 0.2), its
        // tensor diag(0.001, 0.002, 0.003) becomes diag(0.002, 0.001, 0.003).
        let parts1 = [
            (2.0, [0.0, 0.0, 0.1], [0.02, 0.0, 0.0, 0.02, 0.0, 0.01]),
            (0.2, [0.05, 0.0, 0.1], [0.0; 6]),
            (1.0, [0.0, 0.1, 0.2], [0.002, 0.0, 0.0, 0.001, 0.0, 0.003]),
        ];
        let com1 = [0.01 / 3.2, 0.1 / 3.2, (0.2 + 0.02 + 0.2) / 3.2];
        assert!(close(j1.inertia.mass, 3.2), "{}", j1.inertia.mass);
        assert_close(&j1.inertia.com, &com1, "body 1 centre of mass");
        let i1 = by_hand(&parts1, com1);
        assert_close(&j1.inertia.inertia, &i1, "body 1 inertia");
        assert!(i1[1] != 0.0 && i1[4] != 0.0, "the products of inertia are tested too: {i1:?}");

        // j2: link_mid's frame then j2's origin: (0, 0, 0.2) + Rz(π/2)·(0.4, 0, 0), turned
        // Rz(π/2)·Rx(π/2), which is rpy (π/2, 0, π/2).
        assert_close(&j2.origin_xyz, &[0.0, 0.4, 0.2], "j2 origin xyz");
        assert_close(&j2.origin_rpy, &[FRAC_PI_2, 0.0, FRAC_PI_2], "j2 origin rpy");
        assert_close(&j2.axis, &[0.0, 1.0, 0.0], "j2 axis");
        assert_eq!(j2.drive, JointDrive::RIGID);
        // Body 2: link2; tool0 (massless) at (0.4, 0, 0) turned Ry(π/2) (its z is link2's x,
        // its x is link2's -z); the hand 0.01 along tool0's z: at (0.41, 0, 0), its centre
        // 0.05 further along x, its tensor (diag(0.001, 0.002, 0.003) in the hand's axes after
        // its own Rz(π/2)) with x and z swapped; the fingers locked at zero, 0.1 along tool0's z
        // and ±0.02 along y: centres at (0.53, ±0.02, 0), tensors diag(2e-6, 1e-5, 1e-5).
        let parts2 = [
            (1.5, [0.2, 0.0, 0.0], [0.001, 0.0, 0.0, 0.01, 0.0, 0.01]),
            (0.5, [0.46, 0.0, 0.0], [0.003, 0.0, 0.0, 0.002, 0.0, 0.001]),
            (0.1, [0.53, 0.02, 0.0], [2e-6, 0.0, 0.0, 1e-5, 0.0, 1e-5]),
            (0.1, [0.53, -0.02, 0.0], [2e-6, 0.0, 0.0, 1e-5, 0.0, 1e-5]),
        ];
        let com2 = [(0.3 + 0.23 + 0.106) / 2.2, 0.0, 0.0];
        assert!(close(j2.inertia.mass, 2.2), "{}", j2.inertia.mass);
        assert_close(&j2.inertia.com, &com2, "body 2 centre of mass");
        assert_close(&j2.inertia.inertia, &by_hand(&parts2, com2), "body 2 inertia");
        // One component fully by hand: Ixx = 0.001 + 0.003 + 2·(2e-6 + 0.1·0.02²).
        assert!(close(j2.inertia.inertia[0], 0.004084), "{}", j2.inertia.inertia[0]);

        // The tip: tool0 at (0.4, 0, 0) turned Ry(π/2) (pitch π/2, the gimbal-lock case), moved
        // 0.1 along its own z, which is link2's x.
        assert_close(&robot.tip_xyz, &[0.5, 0.0, 0.0], "tip xyz");
        assert_close(&robot.tip_rpy, &[0.0, FRAC_PI_2, 0.0], "tip rpy");
        assert_eq!(robot.gravity, [0.0, 0.0, -9.81]);
        assert_eq!(robot.coulomb_velocity, 1e-3);

        // The description survives the library's binary form.
        assert_eq!(RobotDescription::from_bytes(&robot.to_bytes()).unwrap(), robot);
    }

    #[test]
    fn a_tip_inside_the_hand_and_a_base_above_the_first_joint() {
        // Tip at the hand: the fingers hang on it, locked; base "pedestal" (the mount not folded).
        let xml = robot_xml(&link_mid(), "");
        let robot = describe_chain(&parse(&xml), "hand", Some("pedestal"), [0.0; 3]).unwrap();
        assert_eq!(robot.base_link, "pedestal");
        assert_close(&robot.joints[0].origin_xyz, &[0.0, 0.0, 0.3], "j1 origin from the pedestal");
        assert_close(&robot.tip_xyz, &[0.41, 0.0, 0.0], "the hand's origin in link2");
        let whole = describe_chain(&parse(&xml), "tool0", None, [0.0; 3]).unwrap();
        assert_eq!(robot.joints[1].inertia, whole.joints[1].inertia, "the same body 2 whichever link of it is the tip");
        // The tip link right after the last joint: the tip frame is its frame.
        let short = describe_chain(&parse(&xml), "link2", None, [0.01, 0.02, 0.03]).unwrap();
        assert_close(&short.tip_xyz, &[0.01, 0.02, 0.03], "tip offset alone");
        assert_close(&short.tip_rpy, &[0.0; 3], "tip rpy");
        assert_eq!(short.joints[1].inertia, whole.joints[1].inertia, "what hangs beyond the tip still moves with joint 2");
    }

    #[test]
    fn rpy_round_trip() {
        for rpy in [[0.1, 0.2, 0.3], [-3.0, 1.5, 2.9], [FRAC_PI_2, 0.0, -FRAC_PI_2], [0.0, -FRAC_PI_2, 0.7], [0.4, FRAC_PI_2, 1.0]] {
            let r = rotation_rpy(rpy);
            // URDF's convention: R = Rz(yaw)·Ry(pitch)·Rx(roll).
            let product = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), rpy[2])
                * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), rpy[1])
                * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), rpy[0]);
            assert!((r - product.matrix()).amax() < 1e-15, "{rpy:?}");
            let back = rotation_rpy(rpy_of(&r));
            assert!((back - r).amax() < 1e-12, "{rpy:?} -> {:?}", rpy_of(&r));
        }
        assert_close(&rpy_of(&rotation_rpy([0.1, 0.2, 0.3])), &[0.1, 0.2, 0.3], "away from gimbal lock, the same angles");
    }

    #[test]
    fn bad_chains_are_errors_naming_the_element() {
        let good = robot_xml(&link_mid(), "");
        let read = |xml: &str, tip: &str, base: Option<&str>| describe_chain(&parse(xml), tip, base, [0.0; 3]);
        assert_names(&error_of(read(&good, "nope", None)), &["tip link \"nope\"", "not in the URDF", "link2"]);
        assert_names(&error_of(read(&good, "tool0", Some("nope"))), &["base link \"nope\"", "not in the URDF"]);
        assert_names(&error_of(read(&good, "link1", Some("link2"))), &["tip link \"link1\"", "not below the base link \"link2\""]);
        assert_names(&error_of(read(&good, "base", None)), &["\"base\"", "no joint"]);
        assert_names(&error_of(read(&good, "pedestal", None)), &["no revolute or continuous joint", "\"pedestal\""]);
        // A prismatic joint on the chain.
        assert_names(&error_of(read(&good, "finger_l", None)), &["\"finger_l_joint\"", "prismatic joints are not supported yet"]);
        // A moving joint off the chain before the last moving one.
        let branch = robot_xml(
            &link_mid(),
            r#"<link name="arm_b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
               <joint name="elbow_b" type="revolute"><parent link="link_mid"/><child link="arm_b"/><axis xyz="1 0 0"/></joint>"#,
        );
        assert_names(&error_of(read(&branch, "tool0", None)), &["not a serial chain", "\"elbow_b\"", "\"link_mid\""]);
        // ... also below a fixed joint; beyond the last moving joint it is locked instead.
        let deep = robot_xml(
            &link_mid(),
            r#"<link name="bracket"/><link name="camera"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
               <joint name="bracket_joint" type="fixed"><parent link="link1"/><child link="bracket"/></joint>
               <joint name="pan" type="continuous"><parent link="bracket"/><child link="camera"/></joint>"#,
        );
        assert_names(&error_of(read(&deep, "tool0", None)), &["not a serial chain", "\"pan\"", "\"link1\""]);
        // Loops: a link with two parents, and a cycle of joints.
        let two_parents = robot_xml(&link_mid(), r#"<joint name="closing" type="fixed"><parent link="link1"/><child link="link2"/></joint>"#);
        assert_names(&error_of(read(&two_parents, "tool0", None)), &["link \"link2\" has two parent joints", "\"j2\"", "\"closing\""]);
        let cycle = r#"<robot name="c"><link name="a"/><link name="b"/><link name="c"/>
            <joint name="ab" type="revolute"><parent link="a"/><child link="b"/></joint>
            <joint name="bc" type="revolute"><parent link="b"/><child link="c"/></joint>
            <joint name="ca" type="revolute"><parent link="c"/><child link="a"/></joint></robot>"#;
        assert_names(&error_of(read(cycle, "c", None)), &["loop", "joint \""]);
        let to_itself = r#"<robot name="s"><link name="a"/><joint name="aa" type="fixed"><parent link="a"/><child link="a"/></joint></robot>"#;
        assert_names(&error_of(read(to_itself, "a", None)), &["\"aa\"", "loop"]);
        let unknown_link = robot_xml(&link_mid(), r#"<joint name="dangling" type="fixed"><parent link="link1"/><child link="ghost"/></joint>"#);
        assert_names(&error_of(read(&unknown_link, "tool0", None)), &["\"dangling\"", "\"ghost\"", "not in the URDF"]);
        let twice = robot_xml(&link_mid(), r#"<link name="link1"/>"#);
        assert_names(&error_of(read(&twice, "tool0", None)), &["two links", "\"link1\""]);
        // Masses and tensors.
        let negative = robot_xml(&inertial(-1.0, "0 0 0", "0 0 0", [0.001, 0.0, 0.0, 0.001, 0.0, 0.001]), "");
        assert_names(&error_of(read(&negative, "tool0", None)), &["link \"link_mid\"", "mass -1 is negative"]);
        let indefinite = robot_xml(&inertial(1.0, "0 0 0", "0 0 0", [0.001, 0.002, 0.0, 0.001, 0.0, 0.001]), "");
        assert_names(&error_of(read(&indefinite, "tool0", None)), &["link \"link_mid\"", "not positive semidefinite"]);
        // A moving body that is a point mass on its joint's axis cannot turn: not positive definite.
        let point = r#"<robot name="p"><link name="a"/><link name="b"><inertial><origin xyz="0 0 0.5"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
            <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#;
        assert_names(&error_of(read(point, "b", None)), &["link \"b\"", "joint \"ab\"", "not positive definite"]);
        let massless = r#"<robot name="m"><link name="a"/><link name="b"/><joint name="ab" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#;
        assert_names(&error_of(read(massless, "b", None)), &["joint \"ab\" moves no mass", "\"b\""]);
        // A massless link inside a body with mass is fine (tool0 above); so is a massless link_mid.
        assert!(read(&robot_xml("", ""), "tool0", None).is_ok());
        // Axes and numbers.
        let zero_axis = good.replace(r#"<axis xyz="0 0 2"/>"#, r#"<axis xyz="0 0 0"/>"#);
        assert_names(&error_of(read(&zero_axis, "tool0", None)), &["joint \"j1\"", "axis"]);
        let nan = good.replace(r#"<origin xyz="0 0 0.3" rpy="0 0 0"/>"#, r#"<origin xyz="0 0 NaN" rpy="0 0 0"/>"#);
        assert_names(&error_of(read(&nan, "tool0", None)), &["joint \"j1\"", "not finite"]);
        let negative_friction = good.replace(r#"friction="0.2""#, r#"friction="-0.2""#);
        assert_names(&error_of(read(&negative_friction, "tool0", None)), &["joint \"j1\"", "friction"]);
    }

    #[test]
    fn files_missing_malformed_or_not_urdf() {
        let dir = temp_dir("files");
        let missing = dir.join("missing.urdf");
        assert_names(&error_of(read_robot(&missing, "tool0", None, [0.0; 3], None)), &["cannot read the URDF", "missing.urdf"]);
        let broken = write(&dir, "broken.urdf", "<robot name=\"b\">\n  <link name=\"a\">\n</robot>\n");
        assert_names(&error_of(read_robot(&broken, "a", None, [0.0; 3], None)), &["broken.urdf", "malformed XML at line 3"]);
        let not_urdf = write(&dir, "not.urdf", r#"<robot name="n"><link name="a"><inertial><mass value="heavy"/></inertial></link></robot>"#);
        assert_names(&error_of(read_robot(&not_urdf, "a", None, [0.0; 3], None)), &["not.urdf", "not a readable URDF"]);
        let good = write(&dir, "good.urdf", &robot_xml(&link_mid(), ""));
        let no_file = dir.join("none.toml");
        assert_names(&error_of(read_robot(&good, "tool0", None, [0.0; 3], Some(&no_file))), &["robot file", "none.toml", "does not exist"]);
        // A chain error names the URDF.
        assert_names(&error_of(read_robot(&good, "nope", None, [0.0; 3], None)), &["good.urdf", "\"nope\""]);
    }

    #[test]
    fn the_robot_file_sets_the_drives() {
        let dir = temp_dir("robot-file");
        let urdf = write(&dir, "arm.urdf", &robot_xml(&link_mid(), ""));
        // Without a robot file: rigid, the URDF's friction.
        let rigid = read_robot(&urdf, "tool0", None, [0.0; 3], None).unwrap();
        assert_eq!(rigid.joints[0].drive, JointDrive { viscous: 0.5, coulomb: 0.2, ..JointDrive::RIGID });
        let text = r#"
gravity = [0.0, -9.81, 0]
coulomb_velocity = 0.01
[defaults]
elastic = true
stiffness = 1000
motor_inertia = 0.05
damping = 2.0
[joints.j1]
viscous = 0.7
[joints.j2]
elastic = false
coulomb = 0.3
"#;
        let file = write(&dir, "drives.toml", text);
        let robot = read_robot(&urdf, "tool0", None, [0.0; 3], Some(&file)).unwrap();
        assert_eq!(robot.gravity, [0.0, -9.81, 0.0]);
        assert_eq!(robot.coulomb_velocity, 0.01);
        let drive = JointDrive { elastic: true, stiffness: 1000.0, damping: 2.0, motor_inertia: 0.05, viscous: 0.7, coulomb: 0.2 };
        assert_eq!(robot.joints[0].drive, drive, "j1: the URDF's Coulomb friction, the file's viscous one");
        assert_eq!(robot.joints[1].drive, JointDrive { elastic: false, coulomb: 0.3, viscous: 0.0, ..drive });
        // `<urdf stem>.toml` beside the URDF is read when no --robot is given.
        std::fs::copy(&file, dir.join("arm.toml")).unwrap();
        assert_eq!(read_robot(&urdf, "tool0", None, [0.0; 3], None).unwrap(), robot);

        let bad = |text: &str| error_of(read_robot(&urdf, "tool0", None, [0.0; 3], Some(&write(&dir, "bad.toml", text))));
        assert_names(&bad("[joints.j3]\nelastic = false\n"), &["bad.toml", "\"j3\" is not a moving joint", "j1, j2"]);
        assert_names(&bad("[joints.mid]\nelastic = false\n"), &["\"mid\" is not a moving joint"]);
        let unknown_key = bad("[joints.j1]\nstifness = 3.0\n");
        assert!(unknown_key.contains("bad.toml") && unknown_key.contains("stifness"), "{unknown_key}");
        assert!(bad("friction = 1\n").contains("friction"));
        assert_names(&bad("[joints.j2]\nelastic = true\nmotor_inertia = 0.1\n"), &["joint \"j2\"", "stiffness > 0"]);
        assert_names(&bad("[joints.j1]\nelastic = true\nstiffness = 100\n"), &["joint \"j1\"", "motor_inertia > 0"]);
        assert_names(&bad("[defaults]\ndamping = -1\n"), &["joint \"j1\"", "damping = -1"]);
        assert_names(&bad("coulomb_velocity = 0\n"), &["bad.toml", "coulomb_velocity"]);
        assert!(bad("gravity = [0, 0]\n").contains("bad.toml"));
    }

    /// `FLEXARM_ROBOT_DATA`: the robots directory of the PyPI package example-robot-data.
    fn robot_data(relative: &str) -> Option<PathBuf> {
        let Some(dir) = std::env::var_os("FLEXARM_ROBOT_DATA") else {
            eprintln!("skipped: FLEXARM_ROBOT_DATA (example-robot-data's robots directory) is not set");
            return None;
        };
        let path = PathBuf::from(dir).join(relative);
        if !path.is_file() {
            eprintln!("skipped: {} is absent", path.display());
            return None;
        }
        Some(path)
    }

    #[test]
    fn example_robot_data_panda_and_xarm7() {
        if let Some(panda) = robot_data("panda_description/urdf/panda.urdf") {
            let robot = read_robot(&panda, "panda_hand", None, [0.0; 3], None).unwrap();
            println!("{robot:#?}");
            assert_eq!(robot.joints.len(), 7);
            assert_eq!(robot.base_link, "panda_link0");
            assert_close(&robot.joints[0].origin_xyz, &[0.0, 0.0, 0.333], "panda_joint1 origin");
            // link7 with the hand and both fingers (locked); panda_link8 is massless.
            let last = &robot.joints[6].inertia;
            assert!(close(last.mass, 0.735522 + 0.73 + 2.0 * 0.015), "{}", last.mass);
            // panda_joint8 (0.107 along z) and panda_hand_joint (yaw -π/4) fold into the tip.
            assert_close(&robot.tip_xyz, &[0.0, 0.0, 0.107], "panda tip xyz");
            assert_close(&robot.tip_rpy, &[0.0, 0.0, -std::f64::consts::FRAC_PI_4], "panda tip rpy");
            assert_eq!(robot.joints[0].drive, JointDrive { viscous: 0.003, ..JointDrive::RIGID });
            // The example robot file.
            let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/robots/panda.toml");
            let elastic = read_robot(&panda, "panda_hand", None, [0.0, 0.0, 0.1034], Some(&file)).unwrap();
            assert!(elastic.joints.iter().all(|j| j.drive.elastic), "{elastic:#?}");
            assert_close(&elastic.tip_xyz, &[0.0, 0.0, 0.107 + 0.1034], "panda TCP");
        }
        if let Some(xarm) = robot_data("xarm_description/urdf/xarm7.urdf") {
            let robot = read_robot(&xarm, "link7", None, [0.0; 3], None).unwrap();
            assert_eq!(robot.joints.len(), 7);
            assert_eq!(robot.base_link, "world");
            assert_close(&robot.joints[0].origin_xyz, &[0.0, 0.0, 0.267], "joint1 origin, world_joint folded in");
            assert_eq!(robot.joints[0].drive, JointDrive { viscous: 10.0, coulomb: 1.0, ..JointDrive::RIGID });
            // link_eef (fixed, massless) hangs beyond the tip.
            assert!(close(robot.joints[6].inertia.mass, 0.17));
        }
    }

    #[test]
    fn the_example_robots_read() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/robots");
        let robot = read_robot(&dir.join("arm4.urdf"), "tool0", None, [0.0; 3], None).unwrap();
        assert_eq!(robot.joints.len(), 4);
        let elastic: Vec<bool> = robot.joints.iter().map(|j| j.drive.elastic).collect();
        assert_eq!(elastic, [true, false, true, false], "arm4.toml, read as the URDF's neighbour");
        assert!(robot.joints.iter().all(|j| j.inertia.mass > 0.0));
        // panda.toml names the Panda's seven joints (read against the Panda in the test above).
        let panda = RobotFile::read(&dir.join("panda.toml")).unwrap();
        let names: Vec<&str> = panda.joints.keys().map(String::as_str).collect();
        assert_eq!(names, (1..=7).map(|i| format!("panda_joint{i}")).collect::<Vec<_>>());
    }
}
