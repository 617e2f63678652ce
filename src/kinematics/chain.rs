//! A fast serial chain extracted from a URDF, for the collision checker's inner loop.

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use urdf_rs::{Joint, JointType, Robot};

use super::KinematicsError;
use super::limits::{JointLimit, check_revolute_limit};
use super::urdf_util::{UrdfIndex, axis_rotation, joint_axis, joint_origin, joint_type_name};

#[derive(Debug, Clone)]
struct ActuatedJoint {
    /// Previous moving frame (or the root frame) -> this joint's frame at q = 0: the joint
    /// origin pre-multiplied by every fixed joint since the previous actuated joint.
    before: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
}

#[derive(Debug, Clone)]
struct LinkSlot {
    /// 0: rigidly attached to the root; k >= 1: rigidly attached to the child of actuated joint k-1.
    frame: usize,
    /// Pose of the link in that frame.
    offset: Isometry3<f64>,
    /// `offset` is exactly the identity (the link is the joint child itself): skip the multiply.
    identity: bool,
}

/// The serial chain of revolute joints between two links of a URDF, with all fixed joints
/// folded in at construction.
///
/// # Path and frames
/// The chain is the tree path from `root_link` to `tip_link`. The path may first go *up*
/// from the root through fixed joints to a common ancestor and then down to the tip: in
/// `ur10.urdf` the UR controller frame `base` is a fixed child of `base_link`, so the chain
/// `base -> tool0` is `base -> base_link -> base_link_inertia -> shoulder_link -> ... -> tool0`,
/// and its poses are `T_base_<link>` (the upward part uses the inverse fixed origins).
/// Walking up through a moving joint is refused ([`KinematicsError::ActuatedJointAboveRoot`]).
///
/// All poses are in the root link frame. [`SerialChain::link_names`] lists the links on the
/// path in order from the root (its ancestors up to the common one first), and, right after
/// each path link, the links hanging off it through fixed joints only (e.g. `ft_frame` after
/// `wrist_3_link`), since they move rigidly with it and may carry collision geometry.
///
/// # Cost
/// [`SerialChain::fk_links`] does one half-angle `sin_cos`, one quaternion product and one
/// isometry product per actuated joint plus one isometry product per link that is not a
/// joint child (none for a joint child), and no allocation.
///
/// ```
/// use pickcell::kinematics::SerialChain;
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/robots/ur10/ur10.urdf");
/// let robot = urdf_rs::read_file(path).unwrap();
/// let chain = SerialChain::from_urdf(&robot, "base_link", "tool0").unwrap();
/// assert_eq!(chain.dof(), 6);
/// let tool0 = chain.link_index("tool0").unwrap();
/// let t_base_link_tool0 = chain.fk(&[0.0; 6], tool0);
/// // At zero angles the UR10 is stretched out along +x of base_link (a2 + a3 = 1.1843 m).
/// assert!((t_base_link_tool0.translation.x - 1.1843).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct SerialChain {
    root_link: String,
    tip_link: String,
    joints: Vec<ActuatedJoint>,
    joint_names: Vec<String>,
    joint_limits: Vec<JointLimit>,
    link_names: Vec<String>,
    links: Vec<LinkSlot>,
}

impl SerialChain {
    /// Extracts the chain from `root_link` to `tip_link`.
    ///
    /// Actuated joints must be `revolute` or `continuous` (not mimic); their limits must pass
    /// the same plausibility check as [`super::check_joint_limits_plausible`]. Errors name the
    /// missing link, the joint with a zero axis or a non-finite origin or limit, or, when the
    /// tip is not below the root's tree, the link where the upward walk from the tip ended.
    pub fn from_urdf(
        robot: &Robot,
        root_link: &str,
        tip_link: &str,
    ) -> Result<Self, KinematicsError> {
        let index = UrdfIndex::new(robot)?;
        index.require_link(root_link)?;
        index.require_link(tip_link)?;

        let tip_up = index.ancestors(tip_link)?;
        let tip_pos: HashMap<&str, usize> =
            tip_up.iter().enumerate().map(|(i, l)| (*l, i)).collect();
        // Upward part: root, parent(root), ..., common ancestor.
        let mut up: Vec<&str> = Vec::new();
        let mut current = root_link;
        let lca_pos = loop {
            up.push(current);
            if let Some(&p) = tip_pos.get(current) {
                break p;
            }
            match index.parent_joint.get(current) {
                Some(joint) => {
                    if up.len() > index.parent_joint.len() {
                        return Err(KinematicsError::Cycle {
                            link: current.to_string(),
                        });
                    }
                    current = joint.parent.link.as_str();
                }
                None => {
                    return Err(KinematicsError::TipUnreachable {
                        root: root_link.to_string(),
                        tip: tip_link.to_string(),
                        dead_end: tip_up.last().unwrap_or(&tip_link).to_string(),
                    });
                }
            }
        };

        let mut path_slots: Vec<(&str, LinkSlot)> = Vec::new();
        let mut offset = Isometry3::identity();
        for (i, link) in up.iter().enumerate() {
            if i > 0 {
                // up[i] is the parent of up[i-1]: T_root_up[i] = T_root_up[i-1] * origin^-1.
                let joint = index.parent_joint[up[i - 1]];
                if joint.joint_type != JointType::Fixed {
                    return Err(KinematicsError::ActuatedJointAboveRoot {
                        root: root_link.to_string(),
                        joint: joint.name.clone(),
                    });
                }
                offset *= joint_origin(joint)?.inverse();
            }
            path_slots.push((link, slot(0, offset, i == 0)));
        }

        let mut chain = SerialChain {
            root_link: root_link.to_string(),
            tip_link: tip_link.to_string(),
            joints: Vec::new(),
            joint_names: Vec::new(),
            joint_limits: Vec::new(),
            link_names: Vec::new(),
            links: Vec::new(),
        };
        // Downward part: the tip's ancestors below the common one, top first.
        for &link in tip_up[..lca_pos].iter().rev() {
            let joint = index.parent_joint[link];
            let origin = joint_origin(joint)?;
            let identity = match joint.joint_type {
                JointType::Fixed => {
                    offset *= origin;
                    false
                }
                JointType::Revolute | JointType::Continuous => {
                    if joint.mimic.is_some() {
                        return Err(KinematicsError::MimicInSerialChain {
                            joint: joint.name.clone(),
                        });
                    }
                    let axis = joint_axis(joint)?;
                    chain.joint_limits.push(limit_of(joint)?);
                    chain.joints.push(ActuatedJoint {
                        before: offset * origin,
                        axis,
                    });
                    chain.joint_names.push(joint.name.clone());
                    offset = Isometry3::identity();
                    true
                }
                ref other => {
                    return Err(KinematicsError::UnsupportedJointType {
                        joint: joint.name.clone(),
                        joint_type: joint_type_name(other).to_string(),
                        context: "SerialChain (revolute/continuous/fixed only)",
                    });
                }
            };
            path_slots.push((link, slot(chain.joints.len(), offset, identity)));
        }

        let on_path: HashSet<&str> = path_slots.iter().map(|(l, _)| *l).collect();
        for (link, s) in path_slots {
            chain.push_link(link, s.clone());
            chain.push_fixed_children(&index, link, &s, &on_path)?;
        }
        Ok(chain)
    }

    fn push_link(&mut self, name: &str, s: LinkSlot) {
        self.link_names.push(name.to_string());
        self.links.push(s);
    }

    /// Appends, depth first, the off-path links attached to `parent` through fixed joints only.
    fn push_fixed_children(
        &mut self,
        index: &UrdfIndex<'_>,
        parent: &str,
        parent_slot: &LinkSlot,
        on_path: &HashSet<&str>,
    ) -> Result<(), KinematicsError> {
        let Some(children) = index.child_joints.get(parent) else {
            return Ok(());
        };
        for joint in children {
            let child = joint.child.link.as_str();
            if joint.joint_type != JointType::Fixed || on_path.contains(child) {
                continue;
            }
            index.require_link(child)?;
            if self.link_names.len() > index.links.len() {
                return Err(KinematicsError::Cycle {
                    link: child.to_string(),
                });
            }
            let s = slot(
                parent_slot.frame,
                parent_slot.offset * joint_origin(joint)?,
                false,
            );
            self.push_link(child, s.clone());
            self.push_fixed_children(index, child, &s, on_path)?;
        }
        Ok(())
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Root link name (the frame all poses are expressed in).
    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    /// Tip link name.
    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }

    /// Actuated joint names, root to tip; `q` follows this order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Limits of the actuated joints, in [`SerialChain::joint_names`] order.
    pub fn joint_limits(&self) -> &[JointLimit] {
        &self.joint_limits
    }

    /// Every link whose pose [`SerialChain::fk_links`] writes, in output order (see the type docs).
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// The axis of actuated joint `joint` as a line fixed in one chain link: that link's index
    /// (the joint's child), a point of the axis and its direction, both in that link's frame.
    /// Collision checks use it to bound how fast a link's points can move.
    ///
    /// # Panics
    /// If `joint >= self.dof()`.
    pub fn joint_axis_in_child(&self, joint: usize) -> (usize, Point3<f64>, Unit<Vector3<f64>>) {
        let axis = self.joints[joint].axis;
        match self.links.iter().position(|s| s.frame == joint + 1) {
            Some(i) => {
                let inv = self.links[i].offset.inverse();
                (
                    i,
                    inv * Point3::origin(),
                    Unit::new_unchecked(inv.rotation * axis.into_inner()),
                )
            }
            // every actuated joint has a child on the path, so this is not reached
            None => (self.links.len() - 1, Point3::origin(), axis),
        }
    }

    /// Position of `name` in [`SerialChain::link_names`].
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_names.iter().position(|n| n == name)
    }

    /// Pose in the root frame of every link in [`SerialChain::link_names`], written to
    /// `out[..link_names().len()]`, without allocating.
    ///
    /// # Panics
    /// If `q.len() != self.dof()` or `out.len() < self.link_names().len()`.
    pub fn fk_links(&self, q: &[f64], out: &mut [Isometry3<f64>]) {
        assert_eq!(
            q.len(),
            self.dof(),
            "SerialChain::fk_links: q has the wrong length"
        );
        assert!(
            out.len() >= self.links.len(),
            "SerialChain::fk_links: out is shorter than link_names()"
        );
        let mut t = Isometry3::identity();
        let mut frame = 0;
        for (s, o) in self.links.iter().zip(out.iter_mut()) {
            while frame < s.frame {
                t = self.advance(&t, frame, q[frame]);
                frame += 1;
            }
            *o = if s.identity { t } else { t * s.offset };
        }
    }

    /// Pose in the root frame of link number `link` (see [`SerialChain::link_index`]); only the
    /// joints up to that link are evaluated.
    ///
    /// # Panics
    /// If `q.len() != self.dof()` or `link >= self.link_names().len()`.
    pub fn fk(&self, q: &[f64], link: usize) -> Isometry3<f64> {
        assert_eq!(
            q.len(),
            self.dof(),
            "SerialChain::fk: q has the wrong length"
        );
        let s = &self.links[link];
        let mut t = Isometry3::identity();
        for (i, &qi) in q.iter().enumerate().take(s.frame) {
            t = self.advance(&t, i, qi);
        }
        if s.identity { t } else { t * s.offset }
    }

    #[inline]
    fn advance(&self, t: &Isometry3<f64>, joint: usize, q: f64) -> Isometry3<f64> {
        let j = &self.joints[joint];
        let mut next = t * j.before;
        next.rotation *= axis_rotation(&j.axis, q);
        next
    }
}

fn slot(frame: usize, offset: Isometry3<f64>, identity: bool) -> LinkSlot {
    LinkSlot {
        frame,
        offset,
        identity,
    }
}

fn limit_of(joint: &Joint) -> Result<JointLimit, KinematicsError> {
    let l = &joint.limit;
    if joint.joint_type == JointType::Continuous {
        if !(l.velocity.is_finite() && l.velocity >= 0.0) {
            return Err(KinematicsError::InvalidLimits {
                joint: joint.name.clone(),
                lower: l.lower,
                upper: l.upper,
                velocity: l.velocity,
            });
        }
        return Ok(JointLimit {
            lower_rad: f64::NEG_INFINITY,
            upper_rad: f64::INFINITY,
            velocity_rad_s: l.velocity,
        });
    }
    check_revolute_limit(&joint.name, l.lower, l.upper, l.velocity)?;
    Ok(JointLimit {
        lower_rad: l.lower,
        upper_rad: l.upper,
        velocity_rad_s: l.velocity,
    })
}
