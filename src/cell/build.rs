//! Building the cell model from a parsed cell file: the robot's kinematics (URDF chain and the
//! analytic IK, checked against each other), the gripper, the camera, the part, the static
//! obstacles and the collision world.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::collision::{Body, CollisionWorld, MAX_BODIES, MAX_LINKS, Obstacle};
use super::gripper::GripperModel;
use super::shape::ConvexShape;
use super::urdf_geometry::{collision_points, read_urdf};
use super::{Cell, CellError, JointLimits, PartModel, RobotModel};
use crate::config::schema::{BoxSpec, CellFile};
use crate::config::{DigestResources, Resources, iso_from_pose, join_relative};
use crate::geometry::{
    MeshFormat, StablePose, StablePoseParams, mass_properties, parse_mesh, stable_poses,
};
use crate::kinematics::{JointVector, KinematicTree, SerialChain, UrModel};

/// Random configurations used to find link pairs that are always within the safety distance
/// (structurally adjacent, like the "Always" pairs of MoveIt's setup assistant).
const ADJACENCY_SAMPLES: usize = 500;
/// Seed of those samples (fixed so that every build of a cell finds the same pairs).
const ADJACENCY_SEED: u64 = 0x5eed_ce11;
/// Largest disagreement allowed between the URDF chain and the analytic IK model.
const IK_MODEL_TOLERANCE_M: f64 = 1e-6;

pub(super) fn build(
    file: &CellFile,
    source: &str,
    resources: &dyn Resources,
) -> Result<Cell, CellError> {
    let digest = DigestResources::new(resources, file);
    let mut cell = build_from(file, source, &digest)?;
    cell.digest = digest.finish();
    Ok(cell)
}

fn build_from(file: &CellFile, source: &str, resources: &dyn Resources) -> Result<Cell, CellError> {
    // the arm's URDF is read once: its kinematics and its collision geometry both come from it
    let urdf_path = join_relative(source, &file.robot.urdf);
    let urdf = read_urdf(resources, &urdf_path)?;
    let robot = build_robot(file, &urdf, &urdf_path, resources)?;
    let gripper = build_gripper(file, source, resources)?;
    let part = build_part(file, source, resources)?;
    let t_tool0_camera = iso_from_pose(&file.camera.mount);

    let mut obstacles = static_obstacles(file);
    obstacles.sort_by(|a, b| a.name.cmp(&b.name));

    let mut bodies = arm_bodies(&urdf, &urdf_path, resources, &robot)?;
    let travel_opening_m = file.gripper.travel_opening_mm * 1e-3;
    bodies.extend(super::tool_bodies::gripper_bodies(
        &robot,
        &gripper,
        travel_opening_m,
    )?);
    bodies.push(super::tool_bodies::camera_body(
        &robot,
        &file.camera,
        &t_tool0_camera,
    ));
    if bodies.len() > MAX_BODIES {
        return Err(CellError::invalid(
            "robot.urdf",
            format!(
                "{} collision bodies, at most {MAX_BODIES} are supported",
                bodies.len()
            ),
        ));
    }

    let mut allowed: Vec<(String, String)> = file
        .robot
        .allowed_collisions
        .iter()
        .map(|[a, b]| (a.clone(), b.clone()))
        .collect();
    // The tool solids are rigidly mounted on the flange together.
    allowed.push(("gripper".into(), "camera".into()));
    for [a, b] in &file.robot.allowed_collisions {
        for name in [a, b] {
            let known = bodies.iter().any(|x| x.group == *name)
                || obstacles.iter().any(|o| o.name == *name)
                || name == "part";
            if !known {
                return Err(CellError::invalid(
                    "robot.allowed_collisions",
                    format!(
                        "`{name}` is neither a robot link with geometry, `gripper`, `camera`, `part`, nor an obstacle"
                    ),
                ));
            }
        }
    }
    let mut world = CollisionWorld::new(
        Arc::clone(&robot.chain),
        robot.joint_links,
        robot.tool_link,
        bodies,
        obstacles,
        allowed,
    )?;
    let safety_distance_m = file.safety_distance_mm * 1e-3;
    let auto_allowed = always_close_pairs(&world, &robot, safety_distance_m);
    for (a, b) in &auto_allowed {
        world.allow(a, b);
    }

    Ok(Cell {
        file: file.clone(),
        source: source.to_string(),
        robot,
        gripper,
        part,
        t_tool0_camera,
        t_base_table: iso_from_pose(&file.light_table.pose),
        t_base_fixture: iso_from_pose(&file.press.pose) * iso_from_pose(&file.press.fixture_pose),
        t_fixture_part_pp: iso_from_pose(&file.press.placing_pose),
        t_base_tool0_icp: iso_from_pose(&file.image_capture_pose),
        safety_distance_m,
        contact_clearance_m: file.contact_clearance_mm * 1e-3,
        auto_allowed,
        world,
        digest: [0; 32],
    })
}

fn build_robot(
    file: &CellFile,
    urdf: &urdf_rs::Robot,
    urdf_path: &str,
    resources: &dyn Resources,
) -> Result<RobotModel, CellError> {
    let spec = &file.robot;
    let chain =
        SerialChain::from_urdf(urdf, &spec.base_link, &spec.tool_link).map_err(|source| {
            CellError::Kinematics {
                key: format!("robot.urdf ({})", resources.display(urdf_path)),
                source,
            }
        })?;
    if chain.dof() != 6 {
        return Err(CellError::invalid(
            "robot.urdf",
            format!(
                "{} has {} actuated joints between {} and {}; pickcell drives 6-axis arms",
                resources.display(urdf_path),
                chain.dof(),
                spec.base_link,
                spec.tool_link
            ),
        ));
    }
    for name in spec.joints.keys() {
        if !chain.joint_names().iter().any(|n| n == name) {
            return Err(CellError::invalid(
                format!("robot.joints.{name}"),
                format!(
                    "no such joint between {} and {} in {} (joints: {})",
                    spec.base_link,
                    spec.tool_link,
                    resources.display(urdf_path),
                    chain.joint_names().join(", ")
                ),
            ));
        }
    }
    let limits: [JointLimits; 6] = std::array::from_fn(|j| {
        let name = chain.joint_names()[j].clone();
        let urdf_limit = chain.joint_limits()[j];
        let over = spec.joints.get(&name).copied().unwrap_or_default();
        JointLimits {
            lower_rad: over.lower_rad.unwrap_or(urdf_limit.lower_rad),
            upper_rad: over.upper_rad.unwrap_or(urdf_limit.upper_rad),
            vmax_rad_s: over.vmax_rad_s.unwrap_or(spec.vmax_rad_s),
            amax_rad_s2: over.amax_rad_s2.unwrap_or(spec.amax_rad_s2),
            name,
        }
    });
    for l in &limits {
        if !(l.lower_rad.is_finite() && l.upper_rad.is_finite() && l.lower_rad < l.upper_rad) {
            return Err(CellError::invalid(
                format!("robot.joints.{}", l.name),
                format!(
                    "position limits [{}, {}] rad must be finite and ordered (continuous joints need explicit limits)",
                    l.lower_rad, l.upper_rad
                ),
            ));
        }
    }
    let ik = UrModel::by_name(&spec.ik_model).ok_or_else(|| {
        CellError::invalid(
            "robot.ik_model",
            format!(
                "`{}` is not a known UR model (ur3, ur5, ur10, ur3e, ur5e, ur10e, ur16e)",
                spec.ik_model
            ),
        )
    })?;
    let chain = Arc::new(chain);
    let tool_link = chain
        .link_index(&spec.tool_link)
        .unwrap_or(chain.link_names().len() - 1);
    let t_base_dh0 = fit_ik_model(&chain, tool_link, &ik, &spec.ik_model)?;
    let joint_links = joint_child_links(&chain)?;
    Ok(RobotModel {
        chain,
        ik,
        t_base_dh0,
        limits,
        tool_link,
        joint_links,
    })
}

/// Finds `T_base_dh0` so that `chain FK = T_base_dh0 * ik FK` and checks that it holds on
/// random configurations: the analytic IK is only right for the arm the URDF describes.
fn fit_ik_model(
    chain: &SerialChain,
    tool_link: usize,
    ik: &UrModel,
    name: &str,
) -> Result<Isometry3<f64>, CellError> {
    let zero = [0.0; 6];
    let t_base_dh0 = chain.fk(&zero, tool_link) * ik.fk(&zero).inverse();
    let mut rng = ChaCha8Rng::seed_from_u64(ADJACENCY_SEED);
    for _ in 0..20 {
        let q: JointVector = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let a = chain.fk(&q, tool_link);
        let b = t_base_dh0 * ik.fk(&q);
        let err =
            (a.translation.vector - b.translation.vector).norm() + a.rotation.angle_to(&b.rotation);
        if err.is_nan() || err >= IK_MODEL_TOLERANCE_M {
            return Err(CellError::invalid(
                "robot.ik_model",
                format!(
                    "`{name}` does not match the URDF's kinematics: the tool link differs by {err:.3e} (m + rad) at q = {q:.3?}; is the ik_model the right UR type, and robot.tool_link its tool0?"
                ),
            ));
        }
    }
    Ok(t_base_dh0)
}

/// For each joint, the chain link it moves (its child), as the chain records it.
fn joint_child_links(chain: &SerialChain) -> Result<[usize; 6], CellError> {
    let n = chain.link_names().len();
    if n > MAX_LINKS {
        return Err(CellError::invalid(
            "robot.urdf",
            format!("{n} links on the chain, at most {MAX_LINKS} are supported"),
        ));
    }
    Ok(std::array::from_fn(|j| chain.joint_axis_in_child(j).0))
}

fn arm_bodies(
    urdf: &urdf_rs::Robot,
    urdf_path: &str,
    resources: &dyn Resources,
    robot: &RobotModel,
) -> Result<Vec<Body>, CellError> {
    let points = collision_points(urdf, urdf_path, resources)?;
    let mut bodies = Vec::new();
    for (link, name) in robot.chain.link_names().iter().enumerate() {
        let Some(pts) = points.get(name) else {
            continue;
        };
        let flat = || {
            CellError::invalid(
                "robot.urdf",
                format!(
                    "{}: the collision geometry of link {name} is flat or empty",
                    resources.display(urdf_path)
                ),
            )
        };
        match super::split::split_long_hull(pts) {
            Some(pieces) => {
                for (i, piece) in pieces.iter().enumerate() {
                    let shape = ConvexShape::hull(piece).ok_or_else(flat)?;
                    bodies.push(super::tool_bodies::body(
                        &format!("{name}#{i}"),
                        name,
                        link,
                        shape,
                        robot,
                    ));
                }
            }
            None => {
                let shape = ConvexShape::hull(pts).ok_or_else(flat)?;
                bodies.push(super::tool_bodies::body(name, name, link, shape, robot));
            }
        }
    }
    Ok(bodies)
}

fn build_gripper(
    file: &CellFile,
    source: &str,
    resources: &dyn Resources,
) -> Result<GripperModel, CellError> {
    let spec = &file.gripper;
    let urdf_path = join_relative(source, &spec.urdf);
    let urdf = read_urdf(resources, &urdf_path)?;
    let tree = KinematicTree::from_urdf(&urdf).map_err(|source| CellError::Kinematics {
        key: format!("gripper.urdf ({})", resources.display(&urdf_path)),
        source,
    })?;
    let joint = urdf
        .joints
        .iter()
        .find(|j| j.name == spec.finger_joint)
        .ok_or_else(|| {
            CellError::invalid(
                "gripper.finger_joint",
                format!(
                    "no joint `{}` in {}",
                    spec.finger_joint,
                    resources.display(&urdf_path)
                ),
            )
        })?;
    let range = (joint.limit.lower, joint.limit.upper);
    if !(range.0.is_finite() && range.1.is_finite() && range.0 < range.1) {
        return Err(CellError::invalid(
            "gripper.finger_joint",
            format!("`{}` has no usable limits in the URDF", spec.finger_joint),
        ));
    }
    let points = collision_points(&urdf, &urdf_path, resources)?;
    let rigid_group = rigid_groups(&urdf);
    let model = GripperModel::new(
        tree,
        &spec.finger_joint,
        range,
        spec.pad_links.clone(),
        spec.pad_thickness_mm * 1e-3,
        points,
        rigid_group,
        iso_from_pose(&spec.mount),
        iso_from_pose(&spec.tcp),
    )?;
    model
        .angle_for(spec.travel_opening_mm * 1e-3)
        .map_err(|e| CellError::invalid("gripper.travel_opening_mm", e.to_string()))?;
    Ok(model)
}

/// For each link, the first ancestor reached through fixed joints only.
fn rigid_groups(urdf: &urdf_rs::Robot) -> HashMap<String, String> {
    let parent: HashMap<&str, (&str, bool)> = urdf
        .joints
        .iter()
        .map(|j| {
            (
                j.child.link.as_str(),
                (
                    j.parent.link.as_str(),
                    matches!(j.joint_type, urdf_rs::JointType::Fixed),
                ),
            )
        })
        .collect();
    urdf.links
        .iter()
        .map(|l| {
            let mut at = l.name.as_str();
            for _ in 0..urdf.links.len() {
                match parent.get(at) {
                    Some(&(p, true)) => at = p,
                    _ => break,
                }
            }
            (l.name.clone(), at.to_string())
        })
        .collect()
}

fn build_part(
    file: &CellFile,
    source: &str,
    resources: &dyn Resources,
) -> Result<PartModel, CellError> {
    let spec = &file.part;
    let path = join_relative(source, &spec.mesh);
    let bytes = resources.read(&path)?;
    let geometry_err = |source| CellError::Geometry {
        key: "part.mesh".into(),
        source,
    };
    let format = MeshFormat::from_path(std::path::Path::new(&path)).map_err(geometry_err)?;
    let mesh = parse_mesh(
        &bytes,
        format,
        &resources.display(&path),
        spec.mesh_scale_to_m,
    )
    .map_err(geometry_err)?;
    let (lo, hi) = mesh.aabb();
    let size = (hi - lo).norm();
    if size > 0.5 {
        return Err(CellError::invalid(
            "part.mesh_scale_to_m",
            format!(
                "{} makes the part {size:.2} m across: is the mesh in millimetres (0.001)?",
                spec.mesh_scale_to_m
            ),
        ));
    }
    if size < 1e-3 {
        return Err(CellError::invalid(
            "part.mesh_scale_to_m",
            format!(
                "{} makes the part {:.3} mm across: is the mesh in metres (1.0)?",
                spec.mesh_scale_to_m,
                size * 1e3
            ),
        ));
    }
    let density = match (spec.density_kg_m3, spec.mass_kg) {
        (Some(d), _) => d,
        (None, Some(m)) => {
            let unit = mass_properties(&mesh, 1.0).map_err(geometry_err)?;
            m / unit.volume_m3
        }
        (None, None) => return Err(CellError::invalid("part", "give density_kg_m3 or mass_kg")),
    };
    let mass = mass_properties(&mesh, density).map_err(geometry_err)?;
    let hull = ConvexShape::hull(&mesh.vertices)
        .ok_or_else(|| CellError::invalid("part.mesh", "the part is flat"))?;
    let stable_poses = stable_poses(&mesh, &mass.centre_of_gravity, &StablePoseParams::default())
        .map_err(geometry_err)?;
    let grasp_poses = file
        .grasps
        .iter()
        .enumerate()
        .map(|(i, g)| grasp_pose_index(&stable_poses, &g.rest_normal_part, i))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PartModel {
        name: spec.name.clone(),
        mesh,
        mass,
        hull: Arc::new(hull),
        stable_poses,
        grasp_poses,
    })
}

/// Largest angle between a grasp's `rest_normal_part` and the resting normal of the stable
/// pose it is matched to. Merged poses (a rim of many small facets) have a mean normal, so an
/// exact match cannot be asked for; distinct poses of real parts lie far more apart.
const GRASP_POSE_TOLERANCE_RAD: f64 = 0.1745; // 10 degrees

/// The stable pose whose resting normal is nearest to `normal` (part frame), if within
/// [`GRASP_POSE_TOLERANCE_RAD`].
fn grasp_pose_index(
    poses: &[StablePose],
    normal: &[f64; 3],
    grasp: usize,
) -> Result<usize, CellError> {
    let key = format!("grasps[{grasp}].rest_normal_part");
    let n = Vector3::from(*normal)
        .try_normalize(1e-12)
        .ok_or_else(|| CellError::invalid(&key, "the normal has no direction"))?;
    let angle = |p: &StablePose| p.down_normal_part.angle(&n);
    let best = (0..poses.len()).min_by(|&a, &b| angle(&poses[a]).total_cmp(&angle(&poses[b])));
    match best {
        Some(i) if angle(&poses[i]) <= GRASP_POSE_TOLERANCE_RAD => Ok(i),
        _ => {
            let listed: Vec<String> = poses
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let d = p.down_normal_part;
                    format!("#{i} [{:.3}, {:.3}, {:.3}]", d.x, d.y, d.z)
                })
                .collect();
            Err(CellError::invalid(
                key,
                format!(
                    "the part has no stable pose resting on this face (within 10 degrees); \
                     its resting normals are {}",
                    listed.join(", ")
                ),
            ))
        }
    }
}

fn box_obstacle(spec: &BoxSpec, t_base_parent: &Isometry3<f64>) -> Obstacle {
    let size_m = spec.size_mm.map(|v| v * 1e-3);
    Obstacle::new(
        &spec.name,
        ConvexShape::cuboid(size_m),
        &(t_base_parent * iso_from_pose(&spec.pose)),
    )
}

/// Every static obstacle: worktable, light table (body and four walls), press, fixture,
/// obstacle wall and any extra boxes.
pub(super) fn static_obstacles(file: &CellFile) -> Vec<Obstacle> {
    let id = Isometry3::identity();
    let mut out = vec![
        box_obstacle(&file.worktable, &id),
        box_obstacle(&file.obstacle_wall, &id),
    ];
    out.extend(file.obstacles.iter().map(|b| box_obstacle(b, &id)));
    let t_base_press = iso_from_pose(&file.press.pose);
    out.extend(
        file.press
            .body
            .iter()
            .map(|b| box_obstacle(b, &t_base_press)),
    );
    let t_base_fixture = t_base_press * iso_from_pose(&file.press.fixture_pose);
    out.extend(
        file.press
            .fixture
            .iter()
            .map(|b| box_obstacle(b, &t_base_fixture)),
    );

    let t = &file.light_table;
    let t_base_table = iso_from_pose(&t.pose);
    let (ix, iy) = (t.inner_size_mm[0] * 1e-3, t.inner_size_mm[1] * 1e-3);
    let (w, h, body_h) = (
        t.wall_thickness_mm * 1e-3,
        t.wall_height_mm * 1e-3,
        t.body_height_mm * 1e-3,
    );
    let (ox, oy) = (ix + 2.0 * w, iy + 2.0 * w);
    let at = |x: f64, y: f64, z: f64| {
        t_base_table * Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    };
    out.push(Obstacle::new(
        "light_table_body",
        ConvexShape::cuboid([ox, oy, body_h]),
        &at(0.0, 0.0, -body_h / 2.0),
    ));
    out.push(Obstacle::new(
        "light_table_wall_x_min",
        ConvexShape::cuboid([w, oy, h]),
        &at(-(ix + w) / 2.0, 0.0, h / 2.0),
    ));
    out.push(Obstacle::new(
        "light_table_wall_x_max",
        ConvexShape::cuboid([w, oy, h]),
        &at((ix + w) / 2.0, 0.0, h / 2.0),
    ));
    out.push(Obstacle::new(
        "light_table_wall_y_min",
        ConvexShape::cuboid([ix, w, h]),
        &at(0.0, -(iy + w) / 2.0, h / 2.0),
    ));
    out.push(Obstacle::new(
        "light_table_wall_y_max",
        ConvexShape::cuboid([ix, w, h]),
        &at(0.0, (iy + w) / 2.0, h / 2.0),
    ));
    out
}

/// Pairs of (group) names that are within `margin_m` of each other in every one of many
/// random configurations: neighbours that the collision model cannot separate (e.g. the
/// gripper body and the last wrist link), to be allowed like adjacent links.
fn always_close_pairs(
    world: &CollisionWorld,
    robot: &RobotModel,
    margin_m: f64,
) -> Vec<(String, String)> {
    let mut rng = ChaCha8Rng::seed_from_u64(ADJACENCY_SEED);
    let bodies = world.bodies();
    let mut counts: HashMap<(String, String), usize> = HashMap::new();
    for _ in 0..ADJACENCY_SAMPLES {
        let q: JointVector = std::array::from_fn(|j| {
            rng.random_range(robot.limits[j].lower_rad..robot.limits[j].upper_rad)
        });
        for (a, b) in world.close_body_pairs(&q, margin_m) {
            *counts
                .entry((bodies[a].group.clone(), bodies[b].group.clone()))
                .or_default() += 1;
        }
    }
    let mut out: Vec<(String, String)> = counts
        .into_iter()
        .filter(|(_, n)| *n == ADJACENCY_SAMPLES)
        .map(|(k, _)| k)
        .collect();
    out.sort();
    out
}
