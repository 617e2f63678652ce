//! The two-finger gripper: finger opening <-> finger joint angle, and its collision solids at a
//! given opening.
//!
//! Why not one convex hull for the whole gripper: it would fill the gap between the fingers,
//! exactly where the part goes, so every grasp would "collide" with its own part and with
//! anything next to it. Nor one hull per finger: a finger's knuckles are twice as wide as its
//! pad, so such a hull bulges around the fingertip and the gripper would not fit where it
//! really does (near the table walls, in the fixture). The gripper is split into one convex
//! solid per rigid group of links (links joined by fixed joints: for the 2F-85 the body, and
//! on each side the outer knuckle with the outer finger, the inner knuckle, and the inner
//! finger with its pad), rebuilt for each opening from the URDF's mimic-joint kinematics.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Vector3};

use super::CellError;
use super::shape::ConvexShape;
use crate::kinematics::KinematicTree;

/// Bisection steps when inverting opening(angle): 60 halvings reach f64 resolution.
const BISECTION_STEPS: usize = 60;

/// The gripper's kinematics and geometry, in its root link frame (`gripper`).
#[derive(Debug, Clone)]
pub struct GripperModel {
    tree: KinematicTree,
    finger_joint: String,
    /// Finger joint range from the URDF, radians.
    joint_range: (f64, f64),
    pads: [String; 2],
    pad_thickness_m: f64,
    /// Collision points of each link, in that link's frame.
    link_points: HashMap<String, Vec<Point3<f64>>>,
    /// For each link, the first ancestor reached through fixed joints only (itself if its
    /// parent joint moves): links with the same group move as one rigid body.
    rigid_group: HashMap<String, String>,
    root_link: String,
    /// `T_tool0_gripper`.
    pub t_tool0_gripper: Isometry3<f64>,
    /// `T_gripper_tcp`.
    pub t_gripper_tcp: Isometry3<f64>,
}

/// The solids of the gripper at one opening, in the flange (`tool0`) frame, each named by the
/// first link of its rigid group.
#[derive(Debug, Clone)]
pub struct GripperSolids {
    pub opening_m: f64,
    pub solids: Vec<(String, ConvexShape)>,
}

impl GripperModel {
    /// A gripper from its URDF tree and the collision points of its links.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        tree: KinematicTree,
        finger_joint: &str,
        joint_range: (f64, f64),
        pads: [String; 2],
        pad_thickness_m: f64,
        link_points: HashMap<String, Vec<Point3<f64>>>,
        rigid_group: HashMap<String, String>,
        t_tool0_gripper: Isometry3<f64>,
        t_gripper_tcp: Isometry3<f64>,
    ) -> Result<GripperModel, CellError> {
        let root_link = tree.root_link().to_string();
        let model = GripperModel {
            tree,
            finger_joint: finger_joint.to_string(),
            joint_range,
            pads,
            pad_thickness_m,
            link_points,
            rigid_group,
            root_link,
            t_tool0_gripper,
            t_gripper_tcp,
        };
        let (lo, hi) = model.opening_range_m()?;
        if hi.is_nan() || lo.is_nan() || hi <= lo {
            return Err(CellError::invalid(
                "gripper.finger_joint",
                format!("moving `{finger_joint}` does not change the distance between the pads"),
            ));
        }
        Ok(model)
    }

    fn poses(&self, angle: f64) -> Result<HashMap<String, Isometry3<f64>>, CellError> {
        self.tree
            .link_poses(&[(self.finger_joint.as_str(), angle)])
            .map(|v| v.into_iter().collect())
            .map_err(|source| CellError::Kinematics {
                key: "gripper.finger_joint".into(),
                source,
            })
    }

    fn pad_centres(&self, angle: f64) -> Result<(Point3<f64>, Point3<f64>), CellError> {
        let poses = self.poses(angle)?;
        let get = |name: &str| {
            poses
                .get(name)
                .map(|p| Point3::from(p.translation.vector))
                .ok_or_else(|| {
                    CellError::invalid(
                        "gripper.pad_links",
                        format!("`{name}` is not a link of the gripper URDF"),
                    )
                })
        };
        Ok((get(&self.pads[0])?, get(&self.pads[1])?))
    }

    /// Opening between the inner pad faces at finger joint `angle`, metres.
    pub fn opening_at(&self, angle: f64) -> Result<f64, CellError> {
        let (a, b) = self.pad_centres(angle)?;
        Ok((b - a).norm() - self.pad_thickness_m)
    }

    /// The smallest and largest opening the fingers reach, metres.
    pub fn opening_range_m(&self) -> Result<(f64, f64), CellError> {
        let a = self.opening_at(self.joint_range.0)?;
        let b = self.opening_at(self.joint_range.1)?;
        Ok((a.min(b), a.max(b)))
    }

    /// The finger joint angle that gives `opening_m`, by bisection (the opening is monotonic
    /// in the angle over the joint's range).
    pub fn angle_for(&self, opening_m: f64) -> Result<f64, CellError> {
        let (lo_open, hi_open) = self.opening_range_m()?;
        if !(opening_m >= lo_open - 1e-9 && opening_m <= hi_open + 1e-9) {
            return Err(CellError::invalid(
                "gripper opening",
                format!(
                    "{:.1} mm is outside the fingers' stroke of {:.1}..{:.1} mm",
                    opening_m * 1e3,
                    lo_open * 1e3,
                    hi_open * 1e3
                ),
            ));
        }
        let (mut a, mut b) = self.joint_range;
        let opening_a = self.opening_at(a)?;
        for _ in 0..BISECTION_STEPS {
            let m = 0.5 * (a + b);
            let om = self.opening_at(m)?;
            if (om - opening_m) * (opening_a - opening_m) > 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(0.5 * (a + b))
    }

    /// The closing axis (from pad 0 to pad 1) and the mid-point of the pads at `opening_m`, in
    /// the gripper frame.
    pub fn pad_midpoint(&self, opening_m: f64) -> Result<(Point3<f64>, Vector3<f64>), CellError> {
        let (a, b) = self.pad_centres(self.angle_for(opening_m)?)?;
        Ok((nalgebra::center(&a, &b), (b - a).normalize()))
    }

    /// The gripper's solids at `opening_m`, in the flange (`tool0`) frame.
    pub fn solids(&self, opening_m: f64) -> Result<GripperSolids, CellError> {
        let angle = self.angle_for(opening_m)?;
        let poses = self.poses(angle)?;
        let mut groups: std::collections::BTreeMap<&str, Vec<Point3<f64>>> = Default::default();
        for (link, points) in &self.link_points {
            let Some(pose) = poses.get(link) else {
                continue;
            };
            let t_tool0_link = self.t_tool0_gripper * pose;
            let group = self
                .rigid_group
                .get(link)
                .map_or(link.as_str(), String::as_str);
            groups
                .entry(group)
                .or_default()
                .extend(points.iter().map(|p| t_tool0_link * p));
        }
        let mut solids = Vec::new();
        for (group, points) in groups {
            let shape = ConvexShape::hull(&points).ok_or_else(|| {
                CellError::invalid(
                    "gripper.urdf",
                    format!("the collision geometry of `{group}` is flat"),
                )
            })?;
            solids.push((group.to_string(), shape));
        }
        if solids.is_empty() {
            return Err(CellError::invalid(
                "gripper.urdf",
                "the gripper has no collision geometry",
            ));
        }
        Ok(GripperSolids { opening_m, solids })
    }

    /// The URDF's root link of the gripper.
    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    /// `T_tool0_tcp`.
    pub fn t_tool0_tcp(&self) -> Isometry3<f64> {
        self.t_tool0_gripper * self.t_gripper_tcp
    }
}
