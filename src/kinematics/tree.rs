//! Whole-URDF forward kinematics with mimic joints, for offline use (gripper models).

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, Vector3};
use urdf_rs::{JointType, Robot};

use super::KinematicsError;
use super::urdf_util::{axis_rotation, joint_axis, joint_origin, joint_type_name};

#[derive(Debug, Clone)]
enum Motion {
    Fixed,
    Revolute(Unit<Vector3<f64>>),
    Prismatic(Unit<Vector3<f64>>),
}

#[derive(Debug, Clone, Copy)]
enum Drive {
    /// Fixed joint: no value.
    None,
    /// Commanded directly.
    Independent,
    /// `value = multiplier * value(source) + offset`, `source` an independent joint (mimic
    /// chains are flattened at construction).
    Mimic {
        source: usize,
        multiplier: f64,
        offset: f64,
    },
}

#[derive(Debug, Clone)]
struct TreeJoint {
    name: String,
    origin: Isometry3<f64>,
    motion: Motion,
    drive: Drive,
    /// Index into `link_names` of the parent link.
    parent: usize,
}

/// Forward kinematics of a whole URDF tree, including `<mimic>` joints.
///
/// Built for the Robotiq 2F-85, whose single actuated `finger_joint` drives five mimic joints
/// (`value = multiplier * finger_joint + offset`); it accepts any URDF with revolute,
/// continuous, prismatic and fixed joints. Speed is not a goal (it allocates); the hot path
/// uses [`super::SerialChain`].
///
/// ```
/// use pickcell::kinematics::KinematicTree;
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/robots/robotiq_2f85/robotiq_2f85.urdf");
/// let tree = KinematicTree::from_urdf(&urdf_rs::read_file(path).unwrap()).unwrap();
/// assert_eq!(tree.root_link(), "robotiq_arg2f_base_link");
/// let poses = tree.link_poses(&[("finger_joint", 0.0)]).unwrap();
/// let (_, knuckle) = poses.iter().find(|(n, _)| n == "left_outer_knuckle").unwrap();
/// // finger_joint's origin: xyz = (0, -0.0306011, 0.054904) in the gripper base.
/// assert!((knuckle.translation.y + 0.0306011).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct KinematicTree {
    /// Links in depth-first order from the root (parents before children).
    link_names: Vec<String>,
    /// For `link_names[i]` (i >= 1), the joint index whose child it is; None for the root.
    link_joint: Vec<Option<usize>>,
    joints: Vec<TreeJoint>,
    joint_index: HashMap<String, usize>,
}

impl KinematicTree {
    /// Builds the tree. Errors: no root or several roots, a cycle, a link referenced by a joint
    /// but not defined, a link with two parents, duplicate names, a mimic of an unknown (or
    /// fixed) joint or a mimic loop, a zero axis, a non-finite origin, floating/planar joints.
    pub fn from_urdf(robot: &Robot) -> Result<Self, KinematicsError> {
        let mut link_pos: HashMap<&str, usize> = HashMap::new();
        for (i, link) in robot.links.iter().enumerate() {
            if link_pos.insert(link.name.as_str(), i).is_some() {
                return Err(KinematicsError::DuplicateName {
                    kind: "link",
                    name: link.name.clone(),
                });
            }
        }
        let mut joint_by_name: HashMap<&str, usize> = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children_of: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if joint_by_name.insert(joint.name.as_str(), j).is_some() {
                return Err(KinematicsError::DuplicateName {
                    kind: "joint",
                    name: joint.name.clone(),
                });
            }
            let find = |name: &str| {
                link_pos
                    .get(name)
                    .copied()
                    .ok_or_else(|| KinematicsError::LinkNotFound {
                        link: name.to_string(),
                    })
            };
            let parent = find(&joint.parent.link)?;
            let child = find(&joint.child.link)?;
            if let Some(first) = parent_of[child] {
                return Err(KinematicsError::MultipleParents {
                    link: joint.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: joint.name.clone(),
                });
            }
            parent_of[child] = Some(j);
            children_of[parent].push(j);
        }

        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_of[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => return Err(KinematicsError::NoRoot),
            [r] => *r,
            _ => {
                return Err(KinematicsError::MultipleRoots {
                    roots: roots.iter().map(|&l| robot.links[l].name.clone()).collect(),
                });
            }
        };

        // Depth-first order from the root; links never reached sit on a cycle.
        let mut order: Vec<usize> = Vec::with_capacity(robot.links.len());
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            order.push(l);
            for &j in children_of[l].iter().rev() {
                let child = link_pos[robot.joints[j].child.link.as_str()];
                stack.push(child);
            }
        }
        if order.len() != robot.links.len() {
            let mut seen = vec![false; robot.links.len()];
            order.iter().for_each(|&l| seen[l] = true);
            let stray = seen.iter().position(|s| !s).unwrap_or(0);
            return Err(KinematicsError::Cycle {
                link: robot.links[stray].name.clone(),
            });
        }
        let mut new_pos = vec![0; robot.links.len()];
        for (i, &l) in order.iter().enumerate() {
            new_pos[l] = i;
        }

        let mut joints = Vec::with_capacity(robot.joints.len());
        for joint in &robot.joints {
            let motion = match joint.joint_type {
                JointType::Fixed => Motion::Fixed,
                JointType::Revolute | JointType::Continuous => Motion::Revolute(joint_axis(joint)?),
                JointType::Prismatic => Motion::Prismatic(joint_axis(joint)?),
                ref other => {
                    return Err(KinematicsError::UnsupportedJointType {
                        joint: joint.name.clone(),
                        joint_type: joint_type_name(other).to_string(),
                        context: "KinematicTree",
                    });
                }
            };
            let drive = match (&motion, &joint.mimic) {
                (Motion::Fixed, _) => Drive::None,
                (_, None) => Drive::Independent,
                (_, Some(_)) => resolve_mimic(robot, &joint_by_name, joint)?,
            };
            joints.push(TreeJoint {
                name: joint.name.clone(),
                origin: joint_origin(joint)?,
                motion,
                drive,
                parent: new_pos[link_pos[joint.parent.link.as_str()]],
            });
        }
        let link_joint = order.iter().map(|&l| parent_of[l]).collect();
        Ok(Self {
            link_names: order.iter().map(|&l| robot.links[l].name.clone()).collect(),
            link_joint,
            joints,
            joint_index: joint_by_name
                .into_iter()
                .map(|(n, j)| (n.to_string(), j))
                .collect(),
        })
    }

    /// Name of the root link, the frame of every pose.
    pub fn root_link(&self) -> &str {
        &self.link_names[0]
    }

    /// Link names, parents before children (the order of [`KinematicTree::link_poses`]).
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// Names of the independently commandable joints (not fixed, not mimic), in URDF order.
    pub fn independent_joints(&self) -> Vec<&str> {
        self.joints
            .iter()
            .filter(|j| matches!(j.drive, Drive::Independent))
            .map(|j| j.name.as_str())
            .collect()
    }

    /// Pose of every link in the root frame, given values (rad, or m for prismatic joints) for
    /// independent joints. Joints not given are 0; mimic joints follow
    /// `multiplier * source + offset`. Errors on an unknown joint name, on a value for a fixed
    /// or mimic joint, and on a non-finite value.
    pub fn link_poses(
        &self,
        joints: &[(&str, f64)],
    ) -> Result<Vec<(String, Isometry3<f64>)>, KinematicsError> {
        let mut values = vec![0.0; self.joints.len()];
        for &(name, value) in joints {
            let &j = self
                .joint_index
                .get(name)
                .ok_or_else(|| KinematicsError::JointNotFound {
                    joint: name.to_string(),
                })?;
            let reason = match self.joints[j].drive {
                Drive::Independent => None,
                Drive::None => Some("fixed"),
                Drive::Mimic { .. } => Some("a mimic joint"),
            };
            if let Some(reason) = reason {
                return Err(KinematicsError::NotCommandable {
                    joint: name.to_string(),
                    reason,
                });
            }
            if !value.is_finite() {
                return Err(KinematicsError::NonFiniteJointValue {
                    joint: name.to_string(),
                    value,
                });
            }
            values[j] = value;
        }
        let mut poses: Vec<(String, Isometry3<f64>)> = Vec::with_capacity(self.link_names.len());
        for (name, joint) in self.link_names.iter().zip(&self.link_joint) {
            let pose = match *joint {
                None => Isometry3::identity(),
                Some(j) => {
                    let joint = &self.joints[j];
                    let value = match joint.drive {
                        Drive::Mimic {
                            source,
                            multiplier,
                            offset,
                        } => multiplier * values[source] + offset,
                        _ => values[j],
                    };
                    let mut t = poses[joint.parent].1 * joint.origin;
                    match &joint.motion {
                        Motion::Fixed => {}
                        Motion::Revolute(axis) => t.rotation *= axis_rotation(axis, value),
                        Motion::Prismatic(axis) => {
                            t *= Translation3::from(axis.into_inner() * value);
                        }
                    }
                    t
                }
            };
            poses.push((name.clone(), pose));
        }
        Ok(poses)
    }
}

/// Follows a mimic (possibly a mimic of a mimic) to its independent source joint.
fn resolve_mimic(
    robot: &Robot,
    joint_by_name: &HashMap<&str, usize>,
    joint: &urdf_rs::Joint,
) -> Result<Drive, KinematicsError> {
    let invalid = |reason| KinematicsError::InvalidMimic {
        joint: joint.name.clone(),
        reason,
    };
    let (mut multiplier, mut offset) = (1.0, 0.0);
    let mut current = joint;
    for _ in 0..=robot.joints.len() {
        let Some(mimic) = &current.mimic else {
            return Err(invalid("internal: not a mimic joint"));
        };
        let m = mimic.multiplier.unwrap_or(1.0);
        let o = mimic.offset.unwrap_or(0.0);
        if !m.is_finite() || !o.is_finite() {
            return Err(invalid("multiplier or offset is not finite"));
        }
        // value(joint) = multiplier * value(current) + offset, value(current) = m * src + o.
        offset += multiplier * o;
        multiplier *= m;
        let &source = joint_by_name.get(mimic.joint.as_str()).ok_or_else(|| {
            KinematicsError::UnknownMimicSource {
                joint: joint.name.clone(),
                source_joint: mimic.joint.clone(),
            }
        })?;
        let src = &robot.joints[source];
        if src.joint_type == JointType::Fixed {
            return Err(invalid("it mimics a fixed joint"));
        }
        if src.mimic.is_none() {
            return Ok(Drive::Mimic {
                source,
                multiplier,
                offset,
            });
        }
        current = src;
    }
    Err(invalid("the mimic joints form a loop"))
}
