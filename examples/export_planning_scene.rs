//! Writes the default cell's motion-planning problem as JSON, for running a planner outside
//! pickcell (OMPL, see `benches/peers/ompl_peer.py`) on the same robot, solids and queries.
//!
//! `cargo run --release --example export_planning_scene -- OUT.json [--queries QUERIES.json]`
//!
//! `cargo run --release --example export_planning_scene -- --check-paths RESULTS.json` instead
//! checks every segment of every path in a results file of `ompl_peer.py` with pickcell's own
//! `CollisionWorld::check_motion` at the margin (in the path's world) and prints how many pass.
//!
//! What it writes (poses are 4x4 row-major matrices, lengths in metres, angles in radians):
//! - `chain`: enough to compute the pose `T_base_link` of every chain link from the 6 joint
//!   values, without pickcell. Links are listed in evaluation order (a link's parent always
//!   comes first); each is either moved by a joint,
//!   `T_base_child = T_base_parent * origin * Rot(axis, q[joint])` (axis in the child frame,
//!   through its origin), or fixed, `T_base_link = T_base_parent * origin`; parent `-1` is the
//!   chain root (`base_link`, the cell frame).
//! - `limits`: per joint position limits, `vmax_rad_s`, `amax_rad_s2`.
//! - `worlds.empty` (the gripper at its travel opening, nothing carried: `cell.world`) and
//!   `worlds.carrying` (the gripper closed on the part of the first grasp plan, the part
//!   carried: `cell.world_with(grasp_opening, Some(&t_tcp_part))`): bodies (convex hull
//!   vertices and outward triangles in their link's frame, link index, group, and per joint a
//!   bound on how far any point of the body moves per radian of that joint), obstacles
//!   (boxes: size and `T_base_obstacle`), and the checked pairs by index.
//! - `margin_m`: a configuration is valid when no checked pair is closer than this
//!   (`CollisionWorld::first_collision(q, margin_m)` is `None`).
//! - `check_set`: seeded configurations with, per world, every body's `T_base_body` and
//!   pickcell's verdict and clearance, so a peer checks its FK and its validity checker before
//!   it times anything. Tags: `uniform` (anywhere within the limits), `free_empty` and
//!   `free_carrying` (rejection-sampled free in that world), and the task configurations: every
//!   IK branch of the image capture pose (`icp`), of GP* above a part at a few table
//!   positions (`gp_near/<i>`) and of PP* (`pp_near`).
//! - `time_model_checks`: `motion_time_s(q0, q1)` of pickcell's trapezoidal time model on a few
//!   cases, so a port of it can be checked.
//! - `queries` (only with `--queries FILE`): that file's JSON copied in (the format is in
//!   `benches/peers/README.md`, "Motion planning: OMPL").

use nalgebra::{Isometry3, Point3};
use pickcell::cell::selfcheck::reach;
use pickcell::cell::{Cell, CollisionWorld, ConvexShape, MotionCheck};
use pickcell::grasp::GraspPlan;
use pickcell::kinematics::JointVector;
use pickcell::motion::motion_time_s;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// Seed of the check set.
pub const SEED: u64 = 20261215;
/// Configurations per random tag of the check set.
pub const N_UNIFORM: usize = 80;
pub const N_FREE_EMPTY: usize = 60;
pub const N_FREE_CARRYING: usize = 60;
/// Part positions on the light table (table frame x, y in metres, yaw in radians) whose GP*
/// configurations go into the check set.
pub const PART_PLACES: [(f64, f64, f64); 4] = [
    (0.0, 0.0, 0.0),
    (0.10, 0.06, 0.8),
    (-0.12, -0.05, -1.2),
    (0.05, -0.08, 2.5),
];

pub fn matrix(t: &Isometry3<f64>) -> Vec<Vec<f64>> {
    let m = t.to_homogeneous();
    (0..4)
        .map(|i| (0..4).map(|j| m[(i, j)]).collect())
        .collect()
}

fn hull_json(shape: &ConvexShape) -> Value {
    let points: Vec<Point3<f64>> = shape
        .vertices()
        .iter()
        .map(|v| Point3::new(v.x, v.y, v.z))
        .collect();
    let hull = pickcell::geometry::convex_hull(&points).expect("solids are hulls");
    json!({
        "vertices": hull.vertices.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
        "triangles": hull.triangles,
    })
}

/// The chain as parent-relative origins and joint axes, derived from pickcell's own chain
/// (its link poses at q = 0 and each joint's axis in its child link), so that it is exactly
/// the kinematics pickcell checks collisions with.
pub fn chain_json(cell: &Cell) -> Value {
    let chain = &*cell.robot.chain;
    let names = chain.link_names();
    let n = names.len();
    let mut at_zero = vec![Isometry3::identity(); n];
    chain.fk_links(&[0.0; 6], &mut at_zero);
    let joint_links = cell.robot.joint_links;
    // frame anchor of each link: the child link of the last joint at or before it (-1: root)
    let anchor = |link: usize| -> i64 {
        joint_links
            .iter()
            .filter(|&&c| c <= link)
            .map(|&c| c as i64)
            .max()
            .unwrap_or(-1)
    };
    let pose_of = |a: i64| {
        if a < 0 {
            Isometry3::identity()
        } else {
            at_zero[a as usize]
        }
    };
    let mut links = Vec::new();
    for (i, name) in names.iter().enumerate() {
        if let Some(k) = joint_links.iter().position(|&c| c == i) {
            let parent = if k == 0 {
                -1
            } else {
                joint_links[k - 1] as i64
            };
            let (axis_link, point, dir) = chain.joint_axis_in_child(k);
            assert_eq!(axis_link, i, "joint {k}'s axis is given in its child link");
            assert!(
                point.coords.norm() < 1e-12,
                "joint {k}'s axis passes through its child link's origin"
            );
            let origin = pose_of(parent).inverse() * at_zero[i];
            links.push(json!({
                "name": name,
                "parent": parent,
                "joint": k,
                "joint_name": chain.joint_names()[k],
                "origin": matrix(&origin),
                "axis": [dir.x, dir.y, dir.z],
            }));
        } else {
            let parent = anchor(i);
            let origin = pose_of(parent).inverse() * at_zero[i];
            links.push(json!({
                "name": name,
                "parent": parent,
                "joint": Value::Null,
                "origin": matrix(&origin),
            }));
        }
    }
    json!({
        "root_link": chain.root_link(),
        "joint_names": chain.joint_names(),
        "joint_child_links": joint_links,
        "links": links,
    })
}

pub fn world_json(world: &CollisionWorld) -> Value {
    let (bo, bb) = world.checked_pairs();
    json!({
        "bodies": world.bodies().iter().map(|b| json!({
            "name": b.name,
            "group": b.group,
            "link": b.link,
            "reach_m_per_rad": b.reach_m_per_rad,
            "hull": hull_json(&b.shape),
        })).collect::<Vec<_>>(),
        "obstacles": world.obstacles().iter().map(|o| {
            let ConvexShape::Cuboid(c) = &*o.shape else { panic!("the default cell's obstacles are boxes") };
            let h = c.half_extents;
            let p = o.pose;
            let iso = Isometry3::from_parts(
                nalgebra::Translation3::new(p.translation.x, p.translation.y, p.translation.z),
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)),
            );
            json!({"name": o.name, "box_size_m": [2.0 * h.x, 2.0 * h.y, 2.0 * h.z], "pose": matrix(&iso)})
        }).collect::<Vec<_>>(),
        "body_obstacle_pairs": bo,
        "body_body_pairs": bb,
    })
}

/// The two worlds: `empty` (`cell.world`) and `carrying` (the first grasp plan's part held
/// at its grasp opening), with the plan.
pub fn worlds(cell: &Cell) -> (CollisionWorld, CollisionWorld, GraspPlan) {
    let plan = GraspPlan::all(cell)
        .into_iter()
        .next()
        .expect("the default cell has a grasp plan");
    let carrying = cell
        .world_with(plan.grasp_opening_m, Some(&plan.t_tcp_part()))
        .expect("carrying world");
    (cell.world.clone(), carrying, plan)
}

fn check_entry(
    q: &JointVector,
    tag: &str,
    worlds: &[(&str, &CollisionWorld)],
    margin: f64,
) -> Value {
    let mut per_world = serde_json::Map::new();
    for (name, w) in worlds {
        per_world.insert(
            name.to_string(),
            json!({
                "body_poses": w.body_poses(q).iter().map(matrix).collect::<Vec<_>>(),
                "pickcell_collides": w.first_collision(q, margin).is_some(),
                "pickcell_clearance_m": w.clearance(q).distance_m,
            }),
        );
    }
    json!({"tag": tag, "q": q, "worlds": per_world})
}

/// The whole scene document (without queries).
pub fn scene_json(cell: &Cell) -> Value {
    let margin = cell.safety_distance_m;
    let (empty, carrying, plan) = worlds(cell);
    let both = [("empty", &empty), ("carrying", &carrying)];
    let limits = &cell.robot.limits;
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut uniform = || -> JointVector {
        std::array::from_fn(|j| rng.random_range(limits[j].lower_rad..limits[j].upper_rad))
    };
    let mut tagged: Vec<(String, JointVector)> = Vec::new();
    for _ in 0..N_UNIFORM {
        tagged.push(("uniform".into(), uniform()));
    }
    for (tag, world, count) in [
        ("free_empty", &empty, N_FREE_EMPTY),
        ("free_carrying", &carrying, N_FREE_CARRYING),
    ] {
        let mut found = 0;
        while found < count {
            let q = uniform();
            if world.is_free(&q, margin) {
                tagged.push((tag.into(), q));
                found += 1;
            }
        }
    }
    // task configurations: every IK branch within the limits (free or not; the verdicts say)
    let mut task = |tag: String, t_base_tool0: &Isometry3<f64>| {
        for (q, _) in reach(cell, &empty, &tag, t_base_tool0, margin).branches {
            tagged.push((tag.clone(), q));
        }
    };
    task("icp".into(), &cell.t_base_tool0_icp);
    for (i, &(x, y, yaw)) in PART_PLACES.iter().enumerate() {
        let part = cell.part_at(x, y, yaw, plan.stable_pose);
        task(format!("gp_near/{i}"), &plan.tool0_at_gp_near(cell, &part));
    }
    task("pp_near".into(), &plan.tool0_at_pp_near(cell));

    let check_set: Vec<Value> = tagged
        .iter()
        .map(|(tag, q)| check_entry(q, tag, &both, margin))
        .collect();

    // the time model on a few cases: zero, a triangle, full speed, several joints
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 1);
    let mut cases: Vec<(JointVector, JointVector)> = vec![
        ([0.0; 6], [0.0; 6]),
        ([0.0; 6], [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ([0.0; 6], [0.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
        (
            [0.1, -0.5, 2.0, 0.0, 0.3, -1.0],
            [0.2, 0.5, -1.0, 0.01, 0.3, 2.0],
        ),
    ];
    for _ in 0..8 {
        let q0 = uniform_in(&mut rng, cell);
        let q1: JointVector = std::array::from_fn(|j| q0[j] + rng.random_range(-0.3..0.3));
        cases.push((q0, q1));
    }
    let time_checks: Vec<Value> = cases
        .iter()
        .map(|(q0, q1)| json!({"q0": q0, "q1": q1, "motion_time_s": motion_time_s(q0, q1, limits)}))
        .collect();

    let carrying_json = {
        let mut w = world_json(&carrying);
        w["opening_m"] = json!(plan.grasp_opening_m);
        w["grasp"] = json!(plan.name);
        w["t_tcp_part"] = json!(matrix(&plan.t_tcp_part()));
        w
    };
    let empty_json = {
        let mut w = world_json(&empty);
        w["opening_m"] = json!(cell.file.gripper.travel_opening_mm * 1e-3);
        w
    };
    json!({
        "format": "pickcell-planning-scene",
        "format_version": 1,
        "description": "pickcell default cell motion-planning problem: chain, limits, convex hulls in link frames, obstacle boxes, checked pairs, check set",
        "cell": cell.file.name,
        "margin_m": margin,
        "seed": SEED,
        "chain": chain_json(cell),
        "limits": limits.iter().map(|l| json!({
            "name": l.name,
            "lower_rad": l.lower_rad,
            "upper_rad": l.upper_rad,
            "vmax_rad_s": l.vmax_rad_s,
            "amax_rad_s2": l.amax_rad_s2,
        })).collect::<Vec<_>>(),
        "worlds": {"empty": empty_json, "carrying": carrying_json},
        "check_set": check_set,
        "time_model_checks": time_checks,
    })
}

fn uniform_in(rng: &mut ChaCha8Rng, cell: &Cell) -> JointVector {
    let limits = &cell.robot.limits;
    std::array::from_fn(|j| rng.random_range(limits[j].lower_rad..limits[j].upper_rad))
}

fn joints(v: &Value) -> JointVector {
    std::array::from_fn(|j| v[j].as_f64().expect("a joint value"))
}

/// Runs pickcell's motion check on every segment of the paths in an `ompl_peer.py` results file.
fn check_paths(cell: &Cell, path: &str) {
    let text = std::fs::read_to_string(path).expect("read the results file");
    let doc: Value = serde_json::from_str(&text).expect("the results file is JSON");
    let (empty, carrying, _) = worlds(cell);
    let margin = cell.safety_distance_m;
    // per planner: (paths, paths free, segments, free, colliding, undecided)
    let mut tally: std::collections::BTreeMap<String, [usize; 6]> = Default::default();
    let mut shown = 0;
    for r in doc["results"].as_array().expect("`results`") {
        let Some(wps) = r["path"].as_array() else {
            continue;
        };
        let world = match r["world"].as_str() {
            Some("carrying") => &carrying,
            _ => &empty,
        };
        let planner = r["planner"].as_str().unwrap_or("?").to_string();
        let t = tally.entry(planner.clone()).or_default();
        t[0] += 1;
        let mut all_free = true;
        for (i, seg) in wps.windows(2).enumerate() {
            t[2] += 1;
            match world.check_motion(&joints(&seg[0]), &joints(&seg[1]), margin) {
                MotionCheck::Free { .. } => t[3] += 1,
                MotionCheck::Collides { t: at, pair, .. } => {
                    t[4] += 1;
                    all_free = false;
                    if shown < 10 {
                        shown += 1;
                        println!(
                            "  {planner} query {} run {} segment {i}: closer than {} mm at t = {at:.4}: {pair}",
                            r["query"],
                            r["run"],
                            margin * 1e3
                        );
                    }
                }
                MotionCheck::Undecided { .. } => {
                    t[5] += 1;
                    all_free = false;
                }
            }
        }
        t[1] += usize::from(all_free);
    }
    for (planner, t) in &tally {
        println!(
            "{planner}: {}/{} paths pass pickcell's check_motion at {} mm; segments: {} free, {} too close, {} undecided (of {})",
            t[1],
            t[0],
            margin * 1e3,
            t[3],
            t[4],
            t[5],
            t[2]
        );
    }
}

fn main() {
    let mut out = None;
    let mut queries = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--queries" => queries = Some(args.next().expect("--queries FILE")),
            "--check-paths" => {
                let results = args.next().expect("--check-paths RESULTS.json");
                let cell = Cell::default_cell().expect("default cell");
                check_paths(&cell, &results);
                return;
            }
            "-h" | "--help" => {
                println!(
                    "export_planning_scene OUT.json [--queries QUERIES.json]\n\
                     export_planning_scene --check-paths RESULTS.json\n\
                     writes the default cell's planning scene, or checks a peer's paths (see the example's docs)"
                );
                return;
            }
            _ => out = Some(a),
        }
    }
    let out = out.unwrap_or_else(|| "planning_scene.json".into());
    let cell = Cell::default_cell().expect("default cell");
    let mut doc = scene_json(&cell);
    if let Some(path) = &queries {
        let text = std::fs::read_to_string(path).expect("read the queries file");
        let q: Value = serde_json::from_str(&text).expect("the queries file is JSON");
        doc["queries"] = q;
    }
    std::fs::write(&out, serde_json::to_string(&doc).expect("json")).expect("write the scene");
    let checks = doc["check_set"].as_array().map_or(0, Vec::len);
    println!(
        "wrote {out}: {} chain links, {checks} check configurations{}",
        doc["chain"]["links"].as_array().map_or(0, Vec::len),
        if queries.is_some() {
            ", queries copied in"
        } else {
            ""
        }
    );
}
