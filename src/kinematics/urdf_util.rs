//! Small URDF helpers shared by [`super::SerialChain`] and [`super::KinematicTree`].

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{Joint, JointType, Robot};

use super::KinematicsError;

/// The joint origin (parent link frame -> joint frame) as an isometry.
///
/// URDF `rpy` is fixed-axis roll-pitch-yaw, `R = Rz(yaw) * Ry(pitch) * Rx(roll)`, which is
/// exactly nalgebra's `from_euler_angles(roll, pitch, yaw)`.
pub(crate) fn joint_origin(joint: &Joint) -> Result<Isometry3<f64>, KinematicsError> {
    let xyz = joint.origin.xyz.0;
    let rpy = joint.origin.rpy.0;
    if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
        return Err(KinematicsError::NonFiniteOrigin {
            joint: joint.name.clone(),
            xyz,
            rpy,
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// The normalised joint axis, in the joint frame.
pub(crate) fn joint_axis(joint: &Joint) -> Result<Unit<Vector3<f64>>, KinematicsError> {
    let a = joint.axis.xyz.0;
    let v = Vector3::new(a[0], a[1], a[2]);
    let norm = v.norm();
    if !norm.is_finite() || norm < 1e-12 {
        return Err(KinematicsError::ZeroAxis {
            joint: joint.name.clone(),
            axis: a,
        });
    }
    Ok(Unit::new_unchecked(v / norm))
}

/// The URDF spelling of a joint type, for error messages.
pub(crate) fn joint_type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

/// Rotation by `angle` about the unit `axis`, built from half-angle sine/cosine directly.
#[inline]
pub(crate) fn axis_rotation(axis: &Unit<Vector3<f64>>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        c,
        s * axis.x,
        s * axis.y,
        s * axis.z,
    ))
}

/// Name lookups over a URDF's links and joints, checked for duplicates and double parents.
pub(crate) struct UrdfIndex<'a> {
    pub(crate) links: HashSet<&'a str>,
    /// child link -> the joint that has it as child.
    pub(crate) parent_joint: HashMap<&'a str, &'a Joint>,
    /// parent link -> joints that have it as parent, in file order.
    pub(crate) child_joints: HashMap<&'a str, Vec<&'a Joint>>,
}

impl<'a> UrdfIndex<'a> {
    pub(crate) fn new(robot: &'a Robot) -> Result<Self, KinematicsError> {
        let mut links = HashSet::new();
        for link in &robot.links {
            if !links.insert(link.name.as_str()) {
                return Err(KinematicsError::DuplicateName {
                    kind: "link",
                    name: link.name.clone(),
                });
            }
        }
        let mut joint_names = HashSet::new();
        let mut parent_joint: HashMap<&str, &Joint> = HashMap::new();
        let mut child_joints: HashMap<&str, Vec<&Joint>> = HashMap::new();
        for joint in &robot.joints {
            if !joint_names.insert(joint.name.as_str()) {
                return Err(KinematicsError::DuplicateName {
                    kind: "joint",
                    name: joint.name.clone(),
                });
            }
            if let Some(first) = parent_joint.insert(joint.child.link.as_str(), joint) {
                return Err(KinematicsError::MultipleParents {
                    link: joint.child.link.clone(),
                    first: first.name.clone(),
                    second: joint.name.clone(),
                });
            }
            child_joints
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(joint);
        }
        Ok(Self {
            links,
            parent_joint,
            child_joints,
        })
    }

    pub(crate) fn require_link(&self, name: &str) -> Result<(), KinematicsError> {
        if self.links.contains(name) {
            Ok(())
        } else {
            Err(KinematicsError::LinkNotFound {
                link: name.to_string(),
            })
        }
    }

    /// `[start, parent(start), ...]` up to a parentless link.
    pub(crate) fn ancestors(&self, start: &'a str) -> Result<Vec<&'a str>, KinematicsError> {
        let mut out = vec![start];
        let mut current = start;
        while let Some(joint) = self.parent_joint.get(current) {
            let parent = joint.parent.link.as_str();
            self.require_link(parent)?;
            if out.len() > self.parent_joint.len() {
                return Err(KinematicsError::Cycle {
                    link: current.to_string(),
                });
            }
            out.push(parent);
            current = parent;
        }
        Ok(out)
    }
}
