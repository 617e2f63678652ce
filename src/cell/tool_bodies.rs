//! The moving solids: arm links, and what the flange carries (gripper at an opening, camera,
//! a grasped part).

use std::sync::Arc;

use nalgebra::{Isometry3, Point3};

use super::collision::{Body, CollisionWorld};
use super::gripper::GripperModel;
use super::shape::ConvexShape;
use super::{CellError, PartModel, RobotModel};
use crate::config::iso_from_pose;
use crate::config::schema::CameraSpec;

/// Group name of the gripper's solids in allow-lists and reports.
pub const GRIPPER: &str = "gripper";
/// Group name of the camera.
pub const CAMERA: &str = "camera";
/// Group name of a carried part.
pub const PART: &str = "part";

/// A body fixed to chain link `link`, with its bounding box and per-joint reach computed.
pub fn body(name: &str, group: &str, link: usize, shape: ConvexShape, robot: &RobotModel) -> Body {
    let reach = CollisionWorld::reach_for(
        &robot.chain,
        &robot.joint_links,
        link,
        shape.radius_about_origin(),
    );
    let local_box = shape.local_box();
    let sphere_radius_m = shape
        .vertices()
        .iter()
        .map(|v| (*v - local_box.centre).length())
        .fold(0.0, f64::max);
    Body {
        name: name.to_string(),
        group: group.to_string(),
        link,
        sphere_centre: local_box.centre,
        sphere_radius_m,
        local_box,
        shape: Arc::new(shape),
        reach_m_per_rad: reach,
    }
}

/// The gripper's solids at `opening_m`, fixed to the flange.
pub fn gripper_bodies(
    robot: &RobotModel,
    gripper: &GripperModel,
    opening_m: f64,
) -> Result<Vec<Body>, CellError> {
    Ok(gripper
        .solids(opening_m)?
        .solids
        .into_iter()
        .map(|(name, shape)| {
            body(
                &format!("{GRIPPER}/{name}"),
                GRIPPER,
                robot.tool_link,
                shape,
                robot,
            )
        })
        .collect())
}

/// The camera body (a box), fixed to the flange.
pub fn camera_body(
    robot: &RobotModel,
    camera: &CameraSpec,
    t_tool0_camera: &Isometry3<f64>,
) -> Body {
    let h = camera.body_size_mm.map(|v| v * 0.5e-3);
    let t_tool0_body = t_tool0_camera * iso_from_pose(&camera.body_centre);
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            t_tool0_body
                * Point3::new(
                    if i & 1 == 0 { -h[0] } else { h[0] },
                    if i & 2 == 0 { -h[1] } else { h[1] },
                    if i & 4 == 0 { -h[2] } else { h[2] },
                )
        })
        .collect();
    let shape = ConvexShape::hull(&corners)
        .unwrap_or_else(|| ConvexShape::cuboid(camera.body_size_mm.map(|v| v * 1e-3)));
    body(CAMERA, CAMERA, robot.tool_link, shape, robot)
}

/// A carried part: its convex hull at `t_tool0_part`, fixed to the flange.
pub fn part_body(robot: &RobotModel, part: &PartModel, t_tool0_part: &Isometry3<f64>) -> Body {
    let points: Vec<Point3<f64>> = part
        .mesh
        .vertices
        .iter()
        .map(|p| t_tool0_part * p)
        .collect();
    let shape = ConvexShape::hull(&points).unwrap_or_else(|| (*part.hull).clone());
    body(PART, PART, robot.tool_link, shape, robot)
}
