//! The cell model: the robot's kinematics, the gripper, the camera mount, the part, the key
//! poses, and the collision world built from them (paper sections 3 and 7).
//!
//! Frames: the cell frame is the robot's URDF `base_link` (REP-103), written `base` in pose
//! names (`T_base_tool0`); the UR controller's base (DH frame 0) is `dh0`.

mod build;
pub mod collision;
mod error;
pub mod gripper;
mod hull_support;
pub mod selfcheck;
pub mod shape;
mod split;
pub mod summary;
pub mod tool_bodies;
mod urdf_geometry;

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

pub use collision::{Clearance, CollisionPair, CollisionWorld, MotionCheck, Obstacle};
pub use error::CellError;
pub use gripper::GripperModel;
pub use shape::ConvexShape;

use crate::config::schema::{CellFile, GraspSpec};
use crate::config::{EmbeddedResources, Resources, default_cell_file};
use crate::geometry::{MassProperties, StablePose, TriMesh};
use crate::kinematics::{JointVector, SerialChain, UrModel};

/// Limits of one joint as the planner uses them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLimits {
    pub name: String,
    pub lower_rad: f64,
    pub upper_rad: f64,
    pub vmax_rad_s: f64,
    pub amax_rad_s2: f64,
}

/// The arm: URDF chain for FK and collision, analytic IK, limits.
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub chain: Arc<SerialChain>,
    pub ik: UrModel,
    /// `T_base_dh0`: the IK model's frame 0 in the cell frame (a pi turn about z for UR URDFs).
    pub t_base_dh0: Isometry3<f64>,
    pub limits: [JointLimits; 6],
    /// Chain index of the flange link (`tool0`).
    pub tool_link: usize,
    /// For each joint, the chain index of the link it moves.
    pub joint_links: [usize; 6],
}

impl RobotModel {
    /// `T_base_tool0` at `q`.
    pub fn fk_tool0(&self, q: &JointVector) -> Isometry3<f64> {
        self.chain.fk(q, self.tool_link)
    }

    /// Every configuration within the joint limits that puts the flange at `t_base_tool0`,
    /// the 2*pi-shifted copies included.
    pub fn ik_tool0(&self, t_base_tool0: &Isometry3<f64>) -> Vec<JointVector> {
        let t_dh0_tool0 = self.t_base_dh0.inverse() * t_base_tool0;
        let limits: [(f64, f64); 6] =
            std::array::from_fn(|j| (self.limits[j].lower_rad, self.limits[j].upper_rad));
        let mut out = Vec::new();
        self.ik.ik_within_limits(&t_dh0_tool0, &limits, &mut out);
        out
    }

    /// The distinct arm configurations (shoulder, elbow, wrist branches; angles in (-pi, pi])
    /// that put the flange at `t_base_tool0`.
    pub fn ik_branches(&self, t_base_tool0: &Isometry3<f64>) -> Vec<JointVector> {
        let t_dh0_tool0 = self.t_base_dh0.inverse() * t_base_tool0;
        self.ik.ik(&t_dh0_tool0).iter().map(|s| s.q).collect()
    }
}

/// The part: its mesh (metres, part frame), mass properties and convex hull.
#[derive(Debug, Clone)]
pub struct PartModel {
    pub name: String,
    pub mesh: TriMesh,
    pub mass: MassProperties,
    pub hull: Arc<ConvexShape>,
    /// The resting poses on the table (paper 5.1), most probable first.
    pub stable_poses: Vec<StablePose>,
    /// For each grasp of the cell file, the index in `stable_poses` of the pose it is for.
    pub grasp_poses: Vec<usize>,
}

/// A whole cell, ready for kinematic and collision queries.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The configuration it was built from.
    pub file: CellFile,
    /// Where that configuration came from (shown in reports).
    pub source: String,
    pub robot: RobotModel,
    pub gripper: GripperModel,
    pub part: PartModel,
    pub t_tool0_camera: Isometry3<f64>,
    pub t_base_table: Isometry3<f64>,
    pub t_base_fixture: Isometry3<f64>,
    /// Placing pose PP: `T_fixture_part`.
    pub t_fixture_part_pp: Isometry3<f64>,
    /// Image capture pose ICP: `T_base_tool0`.
    pub t_base_tool0_icp: Isometry3<f64>,
    pub safety_distance_m: f64,
    pub contact_clearance_m: f64,
    /// Solid pairs found within the safety distance in every sampled configuration, and
    /// therefore allowed (listed in the summary).
    pub auto_allowed: Vec<(String, String)>,
    /// The collision world with the gripper at its travel opening and nothing carried.
    pub world: CollisionWorld,
    /// SHA-256 of the cell file's content and of every file it names (URDFs, meshes): what
    /// a cell bundle is keyed by. The same for a file on disk and its embedded copy.
    pub digest: [u8; 32],
}

impl Cell {
    /// Builds a cell from a parsed file; `source` is the file's key in `resources`, against
    /// which its relative paths are resolved.
    ///
    /// # Errors
    /// A [`CellError`] naming the file or key at fault: a URDF or mesh that does not load, a
    /// chain that is not a 6-axis arm, an IK model that does not match the URDF, a gripper
    /// opening outside the stroke, a part mesh in the wrong unit.
    pub fn build(
        file: &CellFile,
        source: &str,
        resources: &dyn Resources,
    ) -> Result<Cell, CellError> {
        build::build(file, source, resources)
    }

    /// Reads, checks and builds the cell file at `path`; its relative paths are resolved
    /// against its directory.
    ///
    /// # Errors
    /// As [`Cell::build`], each error naming `path`.
    pub fn from_path(path: &std::path::Path) -> Result<Cell, CellError> {
        let shown = path.display().to_string();
        let (resources, name) = crate::config::file_resources_for(path);
        let bytes = std::fs::read(path).map_err(|source| crate::config::ConfigError::Io {
            path: shown.clone(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|_| crate::config::ConfigError::Parse {
            file: shown.clone(),
            message: "not UTF-8 text".into(),
        })?;
        let parsed = crate::config::load_cell_file(&text, &shown)?;
        Cell::build(&parsed, &name, &resources).map_err(|e| match e {
            CellError::Config(c) => CellError::Config(c),
            other => CellError::InFile {
                file: shown,
                source: Box::new(other),
            },
        })
    }

    /// The embedded default cell.
    pub fn default_cell() -> Result<Cell, CellError> {
        let file = default_cell_file()?;
        Cell::build(&file, crate::config::DEFAULT_CELL_FILE, &EmbeddedResources)
    }

    /// `T_tool0_tcp`.
    pub fn t_tool0_tcp(&self) -> Isometry3<f64> {
        self.gripper.t_tool0_tcp()
    }

    /// The flange pose that puts the TCP at `t_base_tcp`.
    pub fn tool0_for_tcp(&self, t_base_tcp: &Isometry3<f64>) -> Isometry3<f64> {
        t_base_tcp * self.t_tool0_tcp().inverse()
    }

    /// `T_base_part` of a part resting on the table in stable pose `pose` (an index in
    /// `part.stable_poses`), its frame moved to `(x, y)` metres in the table frame and turned
    /// by `yaw_rad` about the vertical from the pose's canonical yaw.
    ///
    /// # Panics
    /// When `pose` is not an index of `part.stable_poses` (a programming error: indices come
    /// from that list).
    pub fn part_at(&self, x_m: f64, y_m: f64, yaw_rad: f64, pose: usize) -> Isometry3<f64> {
        let place = Isometry3::from_parts(
            Translation3::new(x_m, y_m, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad),
        );
        self.t_base_table * place * self.part.stable_poses[pose].t_table_part
    }

    /// The index of the stable pose whose resting normal (part frame) is nearest to
    /// `rest_normal`.
    pub fn nearest_stable_pose(&self, rest_normal: &Vector3<f64>) -> usize {
        let angle = |i: usize| {
            self.part.stable_poses[i]
                .down_normal_part
                .angle(rest_normal)
        };
        (0..self.part.stable_poses.len())
            .min_by(|&a, &b| angle(a).total_cmp(&angle(b)))
            .unwrap_or(0)
    }

    /// As [`Cell::part_at`], for the stable pose resting nearest to the face with outward
    /// normal `rest_normal` (part frame).
    pub fn part_on_table(
        &self,
        x_m: f64,
        y_m: f64,
        yaw_rad: f64,
        rest_normal: &Vector3<f64>,
    ) -> Isometry3<f64> {
        self.part_at(x_m, y_m, yaw_rad, self.nearest_stable_pose(rest_normal))
    }

    /// The collision world with the gripper at `opening_m` and, if given, the part carried at
    /// `t_tcp_part` (which may touch the gripper).
    pub fn world_with(
        &self,
        opening_m: f64,
        t_tcp_part: Option<&Isometry3<f64>>,
    ) -> Result<CollisionWorld, CellError> {
        let mut world = self.world.clone();
        world.replace_bodies(
            tool_bodies::GRIPPER,
            tool_bodies::gripper_bodies(&self.robot, &self.gripper, opening_m)?,
        )?;
        if let Some(t_tcp_part) = t_tcp_part {
            let t_tool0_part = self.t_tool0_tcp() * t_tcp_part;
            world.replace_bodies(
                tool_bodies::PART,
                vec![tool_bodies::part_body(
                    &self.robot,
                    &self.part,
                    &t_tool0_part,
                )],
            )?;
            world.allow(tool_bodies::PART, tool_bodies::GRIPPER);
            world.allow(tool_bodies::PART, tool_bodies::CAMERA);
        }
        Ok(world)
    }

    /// The world at the placing pose of `grasp`: the gripper closed on the part, the part
    /// carried and allowed to touch the fixture it is placed in.
    pub fn placing_world(&self, grasp: &GraspSpec) -> Result<CollisionWorld, CellError> {
        let t_tcp_part = Cell::t_part_tcp(grasp).inverse();
        let mut world = self.world_with(grasp.grasp_opening_mm * 1e-3, Some(&t_tcp_part))?;
        for block in &self.file.press.fixture {
            world.allow(tool_bodies::PART, &block.name);
        }
        Ok(world)
    }

    /// `T_base_tool0` at the placing pose PP of `grasp`.
    pub fn placing_tool0(&self, grasp: &GraspSpec) -> Isometry3<f64> {
        self.tool0_for_tcp(
            &(self.t_base_fixture * self.t_fixture_part_pp * Cell::t_part_tcp(grasp)),
        )
    }

    /// A part lying at `t_base_part` as an obstacle (its convex hull), named `part_<id>`.
    pub fn part_obstacle(&self, id: usize, t_base_part: &Isometry3<f64>) -> Obstacle {
        Obstacle::new(format!("part_{id}"), (*self.part.hull).clone(), t_base_part)
    }

    /// `T_part_tcp` of a grasp.
    pub fn t_part_tcp(grasp: &GraspSpec) -> Isometry3<f64> {
        crate::config::iso_from_pose(&grasp.t_part_tcp)
    }
}
