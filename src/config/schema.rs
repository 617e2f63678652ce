//! The serde schema of a cell file, exactly as a person writes it.
//!
//! Every length, angle, speed and mass carries its unit in the key (`wall_height_mm`,
//! `vmax_rad_s`), every struct denies unknown keys, and nothing here is interpreted: turning
//! these values into frames and shapes, and checking that they make sense, is the job of
//! [`super::validate`]. Paths to files (URDF, meshes) are relative to the cell file.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The version of the cell schema that this build reads. Bump it when a key changes meaning.
pub const CELL_FORMAT_VERSION: u32 = 1;

/// A whole robot cell: robot, gripper, camera, light table, press, obstacles, part, key poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFile {
    /// Must equal [`CELL_FORMAT_VERSION`].
    pub format_version: u32,
    /// A name for people (printed in summaries and logs).
    pub name: String,
    pub robot: RobotSpec,
    pub gripper: GripperSpec,
    pub camera: CameraSpec,
    pub light_table: LightTableSpec,
    pub press: PressSpec,
    pub obstacle_wall: BoxSpec,
    pub worktable: BoxSpec,
    /// Further static obstacles (cable ducts, a pillar, a safety fence...).
    #[serde(default)]
    pub obstacles: Vec<BoxSpec>,
    pub part: PartSpec,
    /// Grasp plans (paper 5.3): how the gripper holds the part, one per graspable resting pose.
    #[serde(default)]
    pub grasps: Vec<GraspSpec>,
    /// Image capture pose (ICP): where the robot holds the camera to photograph the table.
    pub image_capture_pose: PoseSpec,
    /// Minimum distance between the robot (with gripper and carried part) and anything else.
    #[serde(default = "default_safety_distance_mm")]
    pub safety_distance_mm: f64,
    /// Clearance kept in the contact transitions GP <-> GP* and PP <-> PP*, where the fingers
    /// must come closer to the table or the fixture than the safety distance.
    #[serde(default = "default_contact_clearance_mm")]
    pub contact_clearance_mm: f64,
    /// Grid and tolerances of the reference database of silhouettes (paper 5.2).
    #[serde(default)]
    pub reference_db: ReferenceDbSpec,
    /// The offline roadmap and precomputed paths (paper 5.6).
    #[serde(default)]
    pub planning: PlanningSpec,
}

/// The PRM roadmap and the precomputed paths (paper 5.6 and 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningSpec {
    /// Collision-free configurations sampled (the paper: 2000).
    pub roadmap_nodes: usize,
    /// Nearest neighbours each node is joined to (the paper: 5).
    pub roadmap_neighbours: usize,
    /// Seed of the roadmap's sampling.
    pub roadmap_seed: u64,
    /// Part places of the precomputed paths: along the table's x, along its y, and yaws (the
    /// paper: 4 x 5 places, 8 yaws).
    pub precomputed_grid: [usize; 3],
    /// The places keep this far from the inner walls.
    pub precomputed_wall_margin_mm: f64,
}

impl Default for PlanningSpec {
    /// The values of the default cell (config/default_cell.yaml).
    fn default() -> Self {
        PlanningSpec {
            roadmap_nodes: 2000,
            roadmap_neighbours: 5,
            roadmap_seed: 1,
            precomputed_grid: [4, 5, 8],
            precomputed_wall_margin_mm: 40.0,
        }
    }
}

fn default_contact_clearance_mm() -> f64 {
    0.5
}

fn default_safety_distance_mm() -> f64 {
    4.0
}

/// A rigid transform: translation in metres, then roll-pitch-yaw in degrees (URDF convention:
/// `R = Rz(yaw) * Ry(pitch) * Rx(roll)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    pub xyz_m: [f64; 3],
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

/// The robot arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF of the arm; its mesh paths are relative to the URDF file.
    pub urdf: String,
    /// Which analytic IK to use: `ur3`, `ur5`, `ur10`, `ur3e`, `ur5e`, `ur10e`, `ur16e`. It is
    /// checked against the URDF's kinematics when the cell loads.
    pub ik_model: String,
    /// The link that is the cell frame (REP-103: x forward, z up). `base_link` for UR URDFs.
    #[serde(default = "default_base_link")]
    pub base_link: String,
    /// The flange link the gripper and camera are mounted on.
    #[serde(default = "default_tool_link")]
    pub tool_link: String,
    /// Speed limit applied to every joint not listed in `joints`.
    #[serde(default = "default_vmax_rad_s")]
    pub vmax_rad_s: f64,
    /// Acceleration limit applied to every joint not listed in `joints`.
    #[serde(default = "default_amax_rad_s2")]
    pub amax_rad_s2: f64,
    /// Per-joint overrides, keyed by URDF joint name. Position limits default to the URDF's.
    #[serde(default)]
    pub joints: BTreeMap<String, JointSpec>,
    /// Link pairs whose collisions are ignored beyond the adjacent ones (as in an SRDF's
    /// `disable_collisions`); a pair may name a link of the arm, `gripper`, `camera`, or a
    /// static obstacle.
    #[serde(default)]
    pub allowed_collisions: Vec<[String; 2]>,
}

fn default_base_link() -> String {
    "base_link".into()
}
fn default_tool_link() -> String {
    "tool0".into()
}
/// The paper's joint speed limit (section 7).
pub fn default_vmax_rad_s() -> f64 {
    0.2667
}
/// The paper's joint acceleration limit (section 7).
pub fn default_amax_rad_s2() -> f64 {
    0.6667
}

/// Limits of one joint. Any key left out keeps the URDF value (position) or the arm default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub lower_rad: Option<f64>,
    pub upper_rad: Option<f64>,
    pub vmax_rad_s: Option<f64>,
    pub amax_rad_s2: Option<f64>,
}

/// A two-finger parallel gripper described by a URDF with one actuated finger joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperSpec {
    pub urdf: String,
    /// The joint that opens and closes the fingers (`finger_joint` for the 2F-85).
    pub finger_joint: String,
    /// The two finger pads whose inner faces define the opening.
    pub pad_links: [String; 2],
    /// Thickness of each pad, used to turn pad centre distance into the opening between faces.
    pub pad_thickness_mm: f64,
    /// Where the gripper's root link sits on the flange (`T_tool0_gripper`).
    pub mount: PoseSpec,
    /// The tool centre point in the gripper's root frame (`T_gripper_tcp`); z is the approach.
    pub tcp: PoseSpec,
    /// The opening used while moving with no part (fully open for the 2F-85).
    pub travel_opening_mm: f64,
}

/// A pinhole camera with Brown-Conrady distortion, as in sensor_msgs/CameraInfo (plumb_bob).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub width_px: u32,
    pub height_px: u32,
    /// CameraInfo `K`, row-major 3x3: `[fx, 0, cx, 0, fy, cy, 0, 0, 1]`, pixels.
    pub k_px: [f64; 9],
    /// Only `plumb_bob` is supported.
    pub distortion_model: String,
    /// CameraInfo `D` for plumb_bob: `[k1, k2, t1, t2, k3]`.
    pub d: [f64; 5],
    /// Optical frame on the flange (`T_tool0_camera`): z along the optical axis, x right, y down.
    pub mount: PoseSpec,
    /// Collision box of the camera body and lens, centred at `body_centre` in the camera frame.
    pub body_size_mm: [f64; 3],
    pub body_centre: PoseSpec,
}

/// The backlit vibratory light table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightTableSpec {
    /// `T_base_table`: origin at the centre of the backlit surface, z up.
    pub pose: PoseSpec,
    /// Inner (usable) size of the backlit surface, x by y.
    pub inner_size_mm: [f64; 2],
    pub wall_height_mm: f64,
    pub wall_thickness_mm: f64,
    /// Height of the table body below the surface (down to the worktable).
    pub body_height_mm: f64,
    /// Centres of the four markers on the surface, in the table frame.
    pub markers_mm: [[f64; 2]; 4],
    pub marker_diameter_mm: f64,
}

/// The press with its fixture, where parts are placed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressSpec {
    /// `T_base_press`.
    pub pose: PoseSpec,
    /// Press body (frame, head, ram), as boxes in the press frame.
    pub body: Vec<BoxSpec>,
    /// `T_press_fixture`.
    pub fixture_pose: PoseSpec,
    /// Fixture blocks, as boxes in the fixture frame.
    pub fixture: Vec<BoxSpec>,
    /// Placing pose PP: the part's pose in the fixture frame (`T_fixture_part`).
    pub placing_pose: PoseSpec,
}

/// A box obstacle: `pose` is the pose of its centre in the parent frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub name: String,
    pub pose: PoseSpec,
    pub size_mm: [f64; 3],
}

/// The part that is picked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    pub name: String,
    pub mesh: String,
    /// Factor from mesh units to metres (0.001 for a mesh in millimetres).
    pub mesh_scale_to_m: f64,
    /// Give exactly one of `density_kg_m3` and `mass_kg`.
    pub density_kg_m3: Option<f64>,
    pub mass_kg: Option<f64>,
}

/// One grasp plan (paper 5.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspSpec {
    pub name: String,
    /// The resting pose this grasp is for, named by the outward normal (in the part mesh frame)
    /// of the face the part rests on: `[0, 0, -1]` for "lying on its bottom".
    pub rest_normal_part: [f64; 3],
    /// `T_part_tcp`: the TCP in the part frame when the fingers close on the part.
    pub t_part_tcp: PoseSpec,
    /// Finger opening on the way in and out (must clear the part).
    pub pregrasp_opening_mm: f64,
    /// Finger opening when holding the part.
    pub grasp_opening_mm: f64,
    /// Near-picking pose GP*: GP moved by this vector, in the light-table frame.
    pub pick_retreat_mm: [f64; 3],
    /// Near-placing pose PP*: PP moved by this vector, in the fixture frame.
    pub place_retreat_mm: [f64; 3],
}

/// The reference database of silhouettes (paper 5.2): every stable pose rendered over a grid
/// of positions on the table and yaws about the vertical, from the image capture pose.
/// `pickcell reference-db --study` measures how the silhouette changes with each step, which
/// is how the defaults were chosen (see `vision::reference`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceDbSpec {
    /// Spacing of the grid of positions on the table, along x and y of the table frame.
    pub position_step_mm: f64,
    /// Spacing of the yaws; rounded down so that a whole number of steps makes a turn.
    pub yaw_step_deg: f64,
    /// No entry is placed closer than this to the inner side of a wall (parts that close
    /// are treated as obstacles, paper 6.1, and the walls would hide parts of them).
    pub wall_margin_mm: f64,
    /// Pixel size of the orthographic top view from which the localisation features (holes,
    /// principal axis) are measured.
    pub feature_resolution_mm: f64,
    /// Lookup: added to the half-cell change of the bounding-box width and height (measured
    /// between neighbouring entries) within which a blob's box must match an entry's.
    pub lookup_box_slack_px: f64,
    /// Lookup: added to the half-cell distance (measured in the image) within which a blob's
    /// centre must lie of an entry's.
    pub lookup_centre_slack_px: f64,
}

impl Default for ReferenceDbSpec {
    /// The values of the default cell (config/default_cell.yaml).
    fn default() -> Self {
        ReferenceDbSpec {
            position_step_mm: 40.0,
            yaw_step_deg: 2.0,
            wall_margin_mm: 20.0,
            feature_resolution_mm: 0.02,
            lookup_box_slack_px: 4.0,
            lookup_centre_slack_px: 4.0,
        }
    }
}
