//! Self-checks of a built cell: can the robot reach the key poses (ICP, PP, PP*, a grasp on
//! the table and its GP*) in a collision-free configuration, do the markers lie in the
//! camera's view from the ICP, and where near the table walls does the gripper stop fitting.
//! `pickcell check-config` prints the report; a failed check is an error of the cell file.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::collision::{CollisionPair, CollisionWorld};
use super::{Cell, CellError};
use crate::config::Problem;
use crate::config::schema::GraspSpec;
use crate::kinematics::JointVector;
use crate::vision::PinholeCamera;

/// Markers closer than this to the image border count as out of view.
const MARKER_BORDER_PX: f64 = 20.0;
/// Distances from the wall (TCP to the inner wall face) probed by the wall check, mm.
const WALL_PROBE_MM: [f64; 8] = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 60.0];

/// How one key pose can be reached.
#[derive(Debug, Clone)]
pub struct PoseReach {
    /// `ICP`, `PP (barrel pinch)`, ...
    pub name: String,
    /// `T_base_tool0` of the pose.
    pub t_base_tool0: Isometry3<f64>,
    /// Arm configurations (one per IK branch, angles in (-pi, pi]) and, for each, the first
    /// pair of solids too close, or `None` when it is collision-free.
    pub branches: Vec<(JointVector, Option<CollisionPair>)>,
    /// The margin used, metres.
    pub margin_m: f64,
}

impl PoseReach {
    /// The collision-free configurations.
    pub fn free(&self) -> Vec<JointVector> {
        self.branches
            .iter()
            .filter(|(_, c)| c.is_none())
            .map(|(q, _)| *q)
            .collect()
    }
}

/// A part near a light-table wall and whether the gripper fits around it there.
#[derive(Debug, Clone)]
pub struct WallProbe {
    pub wall: &'static str,
    pub distance_mm: f64,
    pub collision: Option<CollisionPair>,
}

/// Everything the self-checks found.
#[derive(Debug, Clone)]
pub struct CellReport {
    pub poses: Vec<PoseReach>,
    /// The four markers' pixels seen from the ICP (`None`: behind the camera).
    pub marker_pixels: Vec<Option<nalgebra::Point2<f64>>>,
    pub wall_probes: Vec<WallProbe>,
    /// Failed checks; empty when the cell is usable.
    pub problems: Vec<Problem>,
}

/// Runs every self-check on `cell`.
///
/// # Errors
/// Only when a collision world cannot be built (a grasp opening outside the gripper stroke),
/// which is itself a fault of the cell file.
pub fn check_cell(cell: &Cell) -> Result<CellReport, CellError> {
    let mut problems = Vec::new();
    let mut poses = Vec::new();

    let icp = reach(
        cell,
        &cell.world,
        "ICP",
        &cell.t_base_tool0_icp,
        cell.safety_distance_m,
    );
    if icp.free().is_empty() {
        problems.push(Problem {
            key: "image_capture_pose".into(),
            reason: unreachable_reason(&icp),
        });
    }
    poses.push(icp);

    for (i, grasp) in cell.file.grasps.iter().enumerate() {
        let key = format!("grasps[{i}]");
        for reach in grasp_poses(cell, grasp, cell.part.grasp_poses[i])? {
            if reach.free().is_empty() {
                problems.push(Problem {
                    key: key.clone(),
                    reason: format!("{}: {}", reach.name, unreachable_reason(&reach)),
                });
            }
            poses.push(reach);
        }
    }

    let marker_pixels = markers_from_icp(cell);
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    for (i, px) in marker_pixels.iter().enumerate() {
        if !px.is_some_and(|p| camera.contains(&p, MARKER_BORDER_PX)) {
            problems.push(Problem {
                key: format!("light_table.markers_mm[{i}]"),
                reason: format!(
                    "not in the camera's view from the image capture pose (pixel {px:?})"
                ),
            });
        }
    }

    let wall_probes = match cell.file.grasps.first() {
        Some(grasp) => wall_probes(cell, grasp, cell.part.grasp_poses[0])?,
        None => Vec::new(),
    };
    Ok(CellReport {
        poses,
        marker_pixels,
        wall_probes,
        problems,
    })
}

fn unreachable_reason(reach: &PoseReach) -> String {
    if reach.branches.is_empty() {
        "the robot cannot reach this pose (no IK solution)".to_string()
    } else {
        let pairs: Vec<String> = reach
            .branches
            .iter()
            .filter_map(|(_, c)| c.as_ref().map(|c| c.to_string()))
            .collect();
        format!(
            "every one of the {} arm configurations collides ({})",
            reach.branches.len(),
            pairs.join("; ")
        )
    }
}

/// Every IK branch of `t_base_tool0`, each moved into the joint limits and checked.
pub fn reach(
    cell: &Cell,
    world: &CollisionWorld,
    name: &str,
    t_base_tool0: &Isometry3<f64>,
    margin_m: f64,
) -> PoseReach {
    let limits = &cell.robot.limits;
    let branches = cell
        .robot
        .ik_branches(t_base_tool0)
        .into_iter()
        .filter_map(|q| {
            // The +-2*pi copies are the same pose of every link: check the one nearest zero.
            let mut q = q;
            for (j, l) in limits.iter().enumerate() {
                while q[j] < l.lower_rad {
                    q[j] += std::f64::consts::TAU;
                }
                while q[j] > l.upper_rad {
                    q[j] -= std::f64::consts::TAU;
                }
                if q[j] < l.lower_rad {
                    return None;
                }
            }
            Some((q, world.first_collision(&q, margin_m)))
        })
        .collect();
    PoseReach {
        name: name.to_string(),
        t_base_tool0: *t_base_tool0,
        branches,
        margin_m,
    }
}

/// PP, PP*, GP (a part at the table centre, in stable pose `pose`) and GP* of one grasp.
fn grasp_poses(cell: &Cell, grasp: &GraspSpec, pose: usize) -> Result<Vec<PoseReach>, CellError> {
    let t_part_tcp = Cell::t_part_tcp(grasp);
    let pre_m = grasp.pregrasp_opening_mm * 1e-3;
    // the part is carried, and at PP it sits in the fixture (GP* is checked the same way:
    // the fixture is far from the table)
    let carrying = cell.placing_world(grasp)?;
    let t_base_part_pp = cell.t_base_fixture * cell.t_fixture_part_pp;
    let tool0_pp = cell.placing_tool0(grasp);
    let retreat_fixture = Vector3::from(grasp.place_retreat_mm) * 1e-3;
    let t_base_part_pp_near =
        Translation3::from(cell.t_base_fixture.rotation * retreat_fixture) * t_base_part_pp;
    let tool0_pp_near = cell.tool0_for_tcp(&(t_base_part_pp_near * t_part_tcp));

    let t_base_part_gp = cell.part_at(0.0, 0.0, 0.0, pose);
    let tool0_gp = cell.tool0_for_tcp(&(t_base_part_gp * t_part_tcp));
    let retreat_table = Vector3::from(grasp.pick_retreat_mm) * 1e-3;
    let t_base_part_gp_near =
        Translation3::from(cell.t_base_table.rotation * retreat_table) * t_base_part_gp;
    let tool0_gp_near = cell.tool0_for_tcp(&(t_base_part_gp_near * t_part_tcp));
    let open = cell.world_with(pre_m, None)?;

    let name = &grasp.name;
    Ok(vec![
        reach(
            cell,
            &carrying,
            &format!("PP ({name})"),
            &tool0_pp,
            cell.contact_clearance_m,
        ),
        reach(
            cell,
            &carrying,
            &format!("PP* ({name})"),
            &tool0_pp_near,
            cell.safety_distance_m,
        ),
        reach(
            cell,
            &open,
            &format!("GP, table centre ({name})"),
            &tool0_gp,
            cell.contact_clearance_m,
        ),
        reach(
            cell,
            &carrying,
            &format!("GP*, table centre ({name})"),
            &tool0_gp_near,
            cell.safety_distance_m,
        ),
    ])
}

/// The marker centres projected from the camera at the ICP.
fn markers_from_icp(cell: &Cell) -> Vec<Option<nalgebra::Point2<f64>>> {
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let t_camera_base = (cell.t_base_tool0_icp * cell.t_tool0_camera).inverse();
    cell.file
        .light_table
        .markers_mm
        .iter()
        .map(|m| {
            let p_base = cell.t_base_table * nalgebra::Point3::new(m[0] * 1e-3, m[1] * 1e-3, 0.0);
            camera.project(&(t_camera_base * p_base))
        })
        .collect()
}

/// The gripper alone (paper 6.2) at the pre-grasp opening around a part whose TCP is
/// `distance` from each inner wall face, the fingers closing towards the wall; the part lies
/// in stable pose `pose`.
fn wall_probes(cell: &Cell, grasp: &GraspSpec, pose: usize) -> Result<Vec<WallProbe>, CellError> {
    let world = cell.world_with(grasp.pregrasp_opening_mm * 1e-3, None)?;
    let t_part_tcp = Cell::t_part_tcp(grasp);
    let half = [
        cell.file.light_table.inner_size_mm[0] * 0.5e-3,
        cell.file.light_table.inner_size_mm[1] * 0.5e-3,
    ];
    let mut out = Vec::new();
    // (wall, yaw that turns the closing axis towards it, unit normal into the wall)
    let walls: [(&'static str, f64, [f64; 2]); 2] = [
        ("y_max", 0.0, [0.0, 1.0]),
        ("x_max", std::f64::consts::FRAC_PI_2, [1.0, 0.0]),
    ];
    for (wall, yaw, n) in walls {
        for d_mm in WALL_PROBE_MM {
            let t_base_part = cell.part_at(0.0, 0.0, yaw, pose);
            let tcp_table = cell.t_base_table.inverse() * (t_base_part * t_part_tcp);
            let along = tcp_table.translation.x * n[0] + tcp_table.translation.y * n[1];
            let wall_at = half[0] * n[0].abs() + half[1] * n[1].abs();
            let shift = wall_at - d_mm * 1e-3 - along;
            let moved = cell.t_base_table
                * Isometry3::from_parts(
                    Translation3::new(shift * n[0], shift * n[1], 0.0),
                    UnitQuaternion::identity(),
                )
                * cell.t_base_table.inverse()
                * t_base_part;
            let tool0 = cell.tool0_for_tcp(&(moved * t_part_tcp));
            out.push(WallProbe {
                wall,
                distance_mm: d_mm,
                collision: world.first_tool_collision(&tool0, cell.contact_clearance_m),
            });
        }
    }
    Ok(out)
}
