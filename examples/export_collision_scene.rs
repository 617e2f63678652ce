//! Writes the default cell's collision problem as JSON, for running another collision library
//! (FCL, see `benches/peers/fcl_peer.py`) on exactly the same solids, pairs and configurations.
//!
//! `cargo run --release --example export_collision_scene -- OUT.json [N]`
//!
//! Solids are convex hulls (vertices and outward triangles) in their own frame; obstacles are
//! boxes. For each configuration set (`uniform`, `free`, `press`; seeded like the criterion
//! bench) it writes every body's `T_base_body` (4x4 row-major) and pickcell's verdict at the
//! margin, so the peer can check that it agrees before it is timed.

use nalgebra::{Isometry3, Point3};
use pickcell::cell::selfcheck::reach;
use pickcell::cell::{Cell, CollisionWorld, ConvexShape};
use pickcell::kinematics::JointVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

const SEED: u64 = 20261214;
const MARGIN_M: f64 = 0.004;

fn matrix(t: &Isometry3<f64>) -> Vec<Vec<f64>> {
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

fn configs(world: &CollisionWorld, qs: &[JointVector], margin: f64) -> Value {
    Value::Array(
        qs.iter()
            .map(|q| {
                json!({
                    "q": q,
                    "body_poses": world.body_poses(q).iter().map(matrix).collect::<Vec<_>>(),
                    "pickcell_collides": world.first_collision(q, margin).is_some(),
                    "pickcell_clearance_m": world.clearance(q).distance_m,
                })
            })
            .collect(),
    )
}

fn world_json(world: &CollisionWorld) -> Value {
    let (bo, bb) = world.checked_pairs();
    json!({
        "bodies": world.bodies().iter().map(|b| json!({"name": b.name, "hull": hull_json(&b.shape)})).collect::<Vec<_>>(),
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

fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "collision_scene.json".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let cell = Cell::default_cell().expect("default cell");
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let limits = &cell.robot.limits;
    let mut uniform = || -> JointVector {
        std::array::from_fn(|j| rng.random_range(limits[j].lower_rad..limits[j].upper_rad))
    };
    let uniform_qs: Vec<JointVector> = (0..n).map(|_| uniform()).collect();
    let mut free_qs = Vec::new();
    while free_qs.len() < n {
        let q = uniform();
        if cell.world.is_free(&q, MARGIN_M) {
            free_qs.push(q);
        }
    }
    // deep in the press: the placing configurations, carrying the part
    let grasp = &cell.file.grasps[0];
    let press = cell.placing_world(grasp).expect("grasp");
    let tool0 = cell.placing_tool0(grasp);
    let base = reach(&cell, &press, "PP", &tool0, cell.contact_clearance_m).free();
    let mut rng2 = ChaCha8Rng::seed_from_u64(SEED + 2);
    let press_qs: Vec<JointVector> = (0..n)
        .map(|i| {
            let q0 = base[i % base.len()];
            std::array::from_fn(|j| q0[j] + rng2.random_range(-0.02..0.02))
        })
        .collect();
    let doc = json!({
        "description": "pickcell default cell collision problem (convex hulls, boxes, checked pairs, configurations)",
        "margin_m": MARGIN_M,
        "seed": SEED,
        "worlds": {
            "travel": world_json(&cell.world),
            "press": world_json(&press),
        },
        "sets": {
            "uniform": {"world": "travel", "configs": configs(&cell.world, &uniform_qs, MARGIN_M)},
            "free": {"world": "travel", "configs": configs(&cell.world, &free_qs, MARGIN_M)},
            "press": {"world": "press", "configs": configs(&press, &press_qs, MARGIN_M)},
        },
    });
    std::fs::write(&out, serde_json::to_string(&doc).expect("json")).expect("write the scene");
    println!("wrote {out}: {n} configurations per set");
}
