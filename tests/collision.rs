//! The collision world on hand-made cases whose answer is known independently of GJK: thin
//! plates placed at a known distance from the robot's extreme vertex, a plate across the path
//! of a motion, and a brute-force check that a motion reported free is free.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use pickcell::cell::selfcheck::reach;
use pickcell::cell::{Cell, CollisionWorld, ConvexShape, MotionCheck, Obstacle};
use pickcell::kinematics::JointVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cell() -> Cell {
    Cell::default_cell().unwrap()
}

/// A collision-free configuration at the image capture pose (gripper pointing down).
fn icp_config(cell: &Cell) -> JointVector {
    let r = reach(
        cell,
        &cell.world,
        "ICP",
        &cell.t_base_tool0_icp,
        cell.safety_distance_m,
    );
    r.free()[0]
}

/// Every vertex of every moving solid at `q`, in the cell frame (f64, from the solids' own
/// vertex lists and the chain FK).
fn robot_vertices(world: &CollisionWorld, q: &JointVector) -> Vec<(String, Point3<f64>)> {
    let mut out = Vec::new();
    for b in world.bodies() {
        let t = world.chain().fk(q, b.link);
        for v in b.shape.vertices() {
            out.push((b.name.clone(), t * Point3::new(v.x, v.y, v.z)));
        }
    }
    out
}

fn plate(
    name: &str,
    centre: Point3<f64>,
    normal_axis: usize,
    size_m: [f64; 2],
    thickness_m: f64,
) -> Obstacle {
    let mut size = [size_m[0], size_m[0], size_m[0]];
    size[(normal_axis + 1) % 3] = size_m[0];
    size[(normal_axis + 2) % 3] = size_m[1];
    size[normal_axis] = thickness_m;
    Obstacle::new(
        name,
        ConvexShape::cuboid(size),
        &Isometry3::from_parts(
            Translation3::from(centre.coords),
            UnitQuaternion::identity(),
        ),
    )
}

/// The world of `cell` with no obstacles at all.
fn empty_world(cell: &Cell) -> CollisionWorld {
    let mut world = cell.world.clone();
    world.replace_obstacles("", Vec::new());
    world
}

#[test]
fn plate_3_mm_below_the_lowest_point_collides_at_4_mm_margin_and_not_at_2() {
    let cell = cell();
    let q = icp_config(&cell);
    let mut world = empty_world(&cell);
    assert!(
        world.is_free(&q, 0.004),
        "precondition: no self-collision at the ICP"
    );
    let (who, lowest) = robot_vertices(&world, &q)
        .into_iter()
        .min_by(|a, b| a.1.z.total_cmp(&b.1.z))
        .unwrap();
    let thickness = 0.001;
    let centre = Point3::new(lowest.x, lowest.y, lowest.z - 0.003 - thickness / 2.0);
    world.replace_obstacles(
        "plate",
        vec![plate("plate", centre, 2, [2.0, 2.0], thickness)],
    );

    let hit = world
        .first_collision(&q, 0.004)
        .expect("3 mm away must collide at 4 mm margin");
    assert_eq!((hit.a.as_str(), hit.b.as_str()), (who.as_str(), "plate"));
    assert!(
        world.first_collision(&q, 0.002).is_none(),
        "3 mm away must be free at 2 mm margin"
    );
    let c = world.clearance(&q);
    assert!(
        (c.distance_m - 0.003).abs() < 2e-5,
        "clearance {} m",
        c.distance_m
    );
}

#[test]
fn wall_3_mm_beside_the_outermost_point_collides_at_4_mm_margin_and_not_at_2() {
    let cell = cell();
    let q = icp_config(&cell);
    let mut world = empty_world(&cell);
    for axis in 0..2 {
        let (_, far) = robot_vertices(&world, &q)
            .into_iter()
            .max_by(|a, b| a.1[axis].total_cmp(&b.1[axis]))
            .unwrap();
        let thickness = 0.0005;
        let mut centre = far;
        centre[axis] += 0.003 + thickness / 2.0;
        world.replace_obstacles(
            "wall",
            vec![plate("wall", centre, axis, [3.0, 3.0], thickness)],
        );
        assert!(world.first_collision(&q, 0.004).is_some(), "axis {axis}");
        assert!(world.first_collision(&q, 0.002).is_none(), "axis {axis}");
        let c = world.clearance(&q);
        assert!(
            (c.distance_m - 0.003).abs() < 2e-5,
            "axis {axis}: clearance {} m",
            c.distance_m
        );
    }
}

#[test]
fn the_default_cell_keeps_its_margins_where_the_self_checks_say() {
    let cell = cell();
    let q = icp_config(&cell);
    let c = cell.world.clearance(&q);
    assert!(c.distance_m >= cell.safety_distance_m, "{c:?}");
    // the base stands on the worktable (allowed) and is never reported
    assert!(
        cell.world
            .first_collision(&[0.0, -1.57, 0.0, -1.57, 0.0, 0.0], 0.0)
            .is_none_or(|p| p.a != "base_link_inertia")
    );
    // non-finite joints are refused, not checked
    assert!(
        cell.world
            .first_collision(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], 0.004)
            .is_some()
    );
}

#[test]
fn a_thin_plate_across_the_path_is_not_tunnelled_through() {
    let cell = cell();
    let q0 = icp_config(&cell);
    let mut q1 = q0;
    q1[0] += 0.6;
    let mut world = empty_world(&cell);
    assert!(
        world.check_motion(&q0, &q1, 0.004).is_free(),
        "precondition: the motion is free in an empty cell"
    );
    // a 0.2 mm plate through the TCP's position half way, facing the direction it moves in
    let mut qm = q0;
    qm[0] += 0.3;
    let tcp = world.chain().fk(&qm, cell.robot.tool_link) * cell.t_tool0_tcp();
    let p = Point3::from(tcp.translation.vector);
    let tangent = Vector3::z().cross(&p.coords).normalize();
    let rotation = UnitQuaternion::rotation_between(&Vector3::x(), &tangent).unwrap();
    let thin = Obstacle::new(
        "sheet",
        ConvexShape::cuboid([0.0002, 0.06, 0.06]),
        &Isometry3::from_parts(Translation3::from(p.coords), rotation),
    );
    world.replace_obstacles("sheet", vec![thin]);
    assert!(
        world.is_free(&q0, 0.004) && world.is_free(&q1, 0.004),
        "precondition: both ends are clear of the sheet"
    );
    match world.check_motion(&q0, &q1, 0.004) {
        MotionCheck::Collides { t, pair, .. } => {
            assert_eq!(pair.b, "sheet");
            assert!((0.3..=0.55).contains(&t), "hit at t = {t}");
        }
        other => panic!("tunnelled through the sheet: {other:?}"),
    }
    // the same motion run backwards meets the sheet too
    assert!(!world.check_motion(&q1, &q0, 0.004).is_free());
}

#[test]
fn motions_reported_free_are_free_everywhere_at_half_the_margin() {
    let cell = cell();
    let world = &cell.world;
    let seed = 20261214;
    println!("seed {seed}");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let margin = cell.safety_distance_m;
    let (mut free, mut blocked) = (0, 0);
    while free + blocked < 120 {
        let q0: JointVector = std::array::from_fn(|_| rng.random_range(-3.1..3.1));
        let q1: JointVector = std::array::from_fn(|j| q0[j] + rng.random_range(-1.5..1.5));
        if !(world.is_free(&q0, margin) && world.is_free(&q1, margin)) {
            continue;
        }
        match world.check_motion(&q0, &q1, margin) {
            MotionCheck::Free { .. } => {
                free += 1;
                let n = 3000;
                for i in 0..=n {
                    let t = i as f64 / n as f64;
                    let q: JointVector = std::array::from_fn(|j| q0[j] + (q1[j] - q0[j]) * t);
                    assert!(
                        world.is_free(&q, margin * 0.5),
                        "reported free, but collides at t = {t} ({q0:?} -> {q1:?})"
                    );
                }
            }
            _ => blocked += 1,
        }
    }
    assert!(
        free > 20 && blocked >= 3,
        "too few of one kind: {free} free, {blocked} blocked"
    );
}

#[test]
fn an_attached_part_is_part_of_the_robot() {
    let cell = cell();
    let grasp = &cell.file.grasps[0];
    let t_tcp_part = Cell::t_part_tcp(grasp).inverse();
    let q = icp_config(&cell);
    let mut holding = cell
        .world_with(grasp.grasp_opening_mm * 1e-3, Some(&t_tcp_part))
        .unwrap();
    holding.replace_obstacles("", Vec::new());
    let t_base_part =
        holding.chain().fk(&q, cell.robot.tool_link) * cell.t_tool0_tcp() * t_tcp_part;
    let part_lowest = cell
        .part
        .mesh
        .vertices
        .iter()
        .map(|v| (t_base_part * v).z)
        .fold(f64::INFINITY, f64::min);
    let fingers_lowest = robot_vertices(&holding, &q)
        .into_iter()
        .filter(|(n, _)| n.starts_with("gripper"))
        .map(|(_, p)| p.z)
        .fold(f64::INFINITY, f64::min);
    assert!(
        part_lowest < fingers_lowest - 0.0005,
        "the part hangs below the fingers: part {part_lowest}, robot {fingers_lowest}"
    );
    // a plate 2 mm below the part: within 2.5 mm of the part, further from everything else
    let centre = Point3::new(
        t_base_part.translation.x,
        t_base_part.translation.y,
        part_lowest - 0.002 - 0.0005,
    );
    holding.replace_obstacles("plate", vec![plate("plate", centre, 2, [0.1, 0.1], 0.001)]);
    let margin = 0.0025;
    assert!(
        fingers_lowest - (part_lowest - 0.002) > margin,
        "precondition: the fingers are beyond the margin"
    );
    let hit = holding
        .first_collision(&q, margin)
        .expect("the part is 2 mm from the plate");
    assert_eq!(hit.a, "part");
    let mut empty_handed = cell
        .world_with(grasp.grasp_opening_mm * 1e-3, None)
        .unwrap();
    empty_handed.replace_obstacles("", vec![plate("plate", centre, 2, [0.1, 0.1], 0.001)]);
    assert!(empty_handed.is_free(&q, margin));
}

#[test]
fn the_gripper_alone_is_checked_at_a_tool_pose() {
    let cell = cell();
    let grasp = &cell.file.grasps[0];
    let world = cell
        .world_with(grasp.pregrasp_opening_mm * 1e-3, None)
        .unwrap();
    let normal = Vector3::from(grasp.rest_normal_part);
    let t_part_tcp = Cell::t_part_tcp(grasp);
    // a part in the middle of the table can be gripped, one sunk into the table cannot
    let centre = cell.part_on_table(0.0, 0.0, 0.0, &normal);
    assert!(
        world
            .first_tool_collision(
                &cell.tool0_for_tcp(&(centre * t_part_tcp)),
                cell.contact_clearance_m
            )
            .is_none()
    );
    let sunk = Translation3::new(0.0, 0.0, -0.004) * centre;
    let hit = world
        .first_tool_collision(
            &cell.tool0_for_tcp(&(sunk * t_part_tcp)),
            cell.contact_clearance_m,
        )
        .unwrap();
    assert_eq!(hit.b, "light_table_body");
}

/// The vertices of every body of `group` (a link may be cut into pieces) in the link frame.
fn local_vertices(world: &CollisionWorld, group: &str) -> (usize, Vec<Point3<f64>>) {
    let bodies: Vec<_> = world.bodies().iter().filter(|b| b.group == group).collect();
    let v = bodies
        .iter()
        .flat_map(|b| b.shape.vertices())
        .map(|v| Point3::new(v.x, v.y, v.z))
        .collect();
    (bodies[0].link, v)
}

#[test]
fn self_collisions_are_found_and_the_allow_list_silences_them() {
    let cell = cell();
    let world = empty_world(&cell);
    let chain = world.chain();
    let (link_a, verts_a) = local_vertices(&world, "upper_arm_link");
    let (link_b, verts_b) = local_vertices(&world, "wrist_3_link");
    // an f64 hull of the upper arm, and plane tests: independent of GJK
    let hull = pickcell::geometry::convex_hull(&verts_a).unwrap();
    let planes: Vec<(Vector3<f64>, Point3<f64>)> = hull
        .triangles
        .iter()
        .zip(hull.face_normals())
        .map(|(t, n)| (n, hull.vertices[t[0] as usize]))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // fold the elbow so that the wrist comes back to the upper arm, until a vertex of the last
    // wrist link lies 5 mm deep inside the upper arm
    let q = (0..20_000)
        .map(|_| -> JointVector {
            let elbow = rng.random_range(2.6..3.1) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            [
                0.0,
                rng.random_range(-3.0..3.0),
                elbow,
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                0.0,
            ]
        })
        .find(|q| {
            let t_a_b = chain.fk(q, link_a).inverse() * chain.fk(q, link_b);
            verts_b.iter().any(|v| {
                let p = t_a_b * v;
                planes.iter().all(|(n, o)| n.dot(&(p - o)) < -0.005)
            })
        })
        .expect("no folded configuration puts the wrist into the upper arm");
    // with every other pair allowed, the collision found is this one
    let mut only_pair = world.clone();
    let groups: std::collections::BTreeSet<String> =
        world.bodies().iter().map(|b| b.group.clone()).collect();
    for x in &groups {
        for y in &groups {
            if !((x == "upper_arm_link" && y == "wrist_3_link")
                || (y == "upper_arm_link" && x == "wrist_3_link"))
            {
                only_pair.allow(x, y);
            }
        }
    }
    let hit = only_pair
        .first_collision(&q, 0.0)
        .expect("a vertex 5 mm inside another solid is a collision");
    // the upper arm may be cut into pieces (`upper_arm_link#1`...): any of them
    assert!(
        hit.a.starts_with("upper_arm_link") && hit.b == "wrist_3_link",
        "{hit:?}"
    );
    assert_eq!(only_pair.clearance(&q).distance_m, 0.0);
    // and allowing it too silences it, like an SRDF's disable_collisions
    only_pair.allow("wrist_3_link", "upper_arm_link");
    assert!(only_pair.first_collision(&q, 0.0).is_none());
}

#[test]
fn a_part_lying_next_to_the_grasped_one_blocks_the_fingers() {
    let cell = cell();
    let grasp = &cell.file.grasps[0];
    let normal = Vector3::from(grasp.rest_normal_part);
    let t_part_tcp = Cell::t_part_tcp(grasp);
    let mut world = cell
        .world_with(grasp.pregrasp_opening_mm * 1e-3, None)
        .unwrap();
    let target = cell.part_on_table(0.0, 0.0, 0.0, &normal);
    let tool0 = cell.tool0_for_tcp(&(target * t_part_tcp));
    assert!(
        world
            .first_tool_collision(&tool0, cell.contact_clearance_m)
            .is_none()
    );
    // a second part 12 mm to the side, where a finger comes down (the fingers close along y)
    let neighbour = cell.part_on_table(0.0, 0.012, 0.0, &normal);
    world.replace_obstacles("part_", vec![cell.part_obstacle(1, &neighbour)]);
    let hit = world
        .first_tool_collision(&tool0, cell.contact_clearance_m)
        .expect("the finger lands on the neighbour");
    assert_eq!(hit.b, "part_1");
    // 60 mm away it is out of the way
    let far = cell.part_on_table(0.0, 0.06, 0.0, &normal);
    world.replace_obstacles("part_", vec![cell.part_obstacle(1, &far)]);
    assert!(
        world
            .first_tool_collision(&tool0, cell.contact_clearance_m)
            .is_none()
    );
}

/// Closest distance between segments `p0-p1` and `q0-q1` (clamped parameters, exact).
fn segment_segment(p0: &Point3<f64>, p1: &Point3<f64>, q0: &Point3<f64>, q1: &Point3<f64>) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (c, b) = (d1.dot(&r), d1.dot(&d2));
    let denom = a * e - b * b;
    let mut s = if denom > 1e-18 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

/// Distance from `p` to triangle `abc` (exact: inside the prism, the plane distance; else the
/// nearest edge).
fn point_triangle(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> f64 {
    let n = (b - a).cross(&(c - a)).normalize();
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(u, v)| (*v - *u).cross(&(p - *u)).dot(&n) >= 0.0);
    if inside {
        n.dot(&(p - a)).abs()
    } else {
        [(a, b), (b, c), (c, a)]
            .iter()
            .map(|(u, v)| segment_segment(p, p, u, v))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The exact distance between two disjoint convex polytopes: the closest points lie on a
/// vertex-face or an edge-edge pair, so the minimum over all of those is the distance.
fn polytope_distance(
    a: &pickcell::geometry::ConvexHull,
    b: &pickcell::geometry::ConvexHull,
) -> f64 {
    let edges = |h: &pickcell::geometry::ConvexHull| -> Vec<(Point3<f64>, Point3<f64>)> {
        h.triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(i, j)| (h.vertices[i as usize], h.vertices[j as usize]))
            .collect()
    };
    let vf = |x: &pickcell::geometry::ConvexHull, y: &pickcell::geometry::ConvexHull| {
        x.vertices
            .iter()
            .flat_map(|p| {
                y.triangles.iter().map(move |t| {
                    point_triangle(
                        p,
                        &y.vertices[t[0] as usize],
                        &y.vertices[t[1] as usize],
                        &y.vertices[t[2] as usize],
                    )
                })
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (ea, eb) = (edges(a), edges(b));
    let ee = ea
        .iter()
        .flat_map(|(p0, p1)| {
            eb.iter()
                .map(move |(q0, q1)| segment_segment(p0, p1, q0, q1))
        })
        .fold(f64::INFINITY, f64::min);
    vf(a, b).min(vf(b, a)).min(ee)
}

#[test]
fn gjk_distance_matches_brute_force_on_long_thin_solids_millimetres_apart() {
    // Long thin solids a few millimetres apart are where an f32 GJK with absolute tolerances
    // drops support points and reports distances centimetres too large (the FCL comparison
    // found such misses on the forearm and the fingers): the world must get them right.
    use pickcell::cell::collision::distance;
    use pickcell::cell::shape::pose_from_iso;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let identity = pose_from_iso(&Isometry3::identity());
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        let cloud = |rng: &mut ChaCha8Rng, len: f64| -> Vec<Point3<f64>> {
            (0..14)
                .map(|_| {
                    Point3::new(
                        rng.random_range(-len..len),
                        rng.random_range(-0.015..0.015),
                        rng.random_range(-0.015..0.015),
                    )
                })
                .collect()
        };
        let pa = cloud(&mut rng, 0.3);
        let rot = UnitQuaternion::from_euler_angles(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        );
        let mut pb: Vec<Point3<f64>> = cloud(&mut rng, 0.2).iter().map(|p| rot * p).collect();
        let ha = pickcell::geometry::convex_hull(&pa).unwrap();
        // push b away along a random direction until it is 1-10 mm from a
        let dir = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let target = rng.random_range(0.001..0.010);
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let moved: Vec<Point3<f64>> = pb.iter().map(|p| p + dir * mid).collect();
            let hb = pickcell::geometry::convex_hull(&moved).unwrap();
            let disjoint = polytope_distance(&ha, &hb) > 0.0
                && !moved.iter().any(|p| {
                    ha.triangles
                        .iter()
                        .zip(ha.face_normals())
                        .all(|(t, n)| n.dot(&(p - ha.vertices[t[0] as usize])) < 0.0)
                });
            if disjoint && polytope_distance(&ha, &hb) >= target {
                hi = mid
            } else {
                lo = mid
            }
        }
        pb = pb.iter().map(|p| p + dir * hi).collect();
        let hb = pickcell::geometry::convex_hull(&pb).unwrap();
        let exact = polytope_distance(&ha, &hb);
        let (sa, sb) = (
            ConvexShape::hull(&pa).unwrap(),
            ConvexShape::hull(&pb).unwrap(),
        );
        let gjk = distance(&identity, sa.support_map(), &identity, sb.support_map());
        worst = worst.max((gjk - exact).abs());
        assert!((gjk - exact).abs() < 1e-6, "GJK {gjk} m vs exact {exact} m");
    }
    println!("worst GJK error {worst:e} m");
}

/// Straight joint-space edges of `length_rad` from collision-free starts drawn within the
/// joint limits (the benchmark's kind of edge).
fn edges_from_free_starts(
    cell: &Cell,
    n: usize,
    length_rad: f64,
    seed: u64,
) -> Vec<(JointVector, JointVector)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let limits = &cell.robot.limits;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q0: JointVector =
            std::array::from_fn(|j| rng.random_range(limits[j].lower_rad..limits[j].upper_rad));
        if !cell.world.is_free(&q0, cell.safety_distance_m) {
            continue;
        }
        let dir: [f64; 6] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let norm = dir.iter().map(|v| v * v).sum::<f64>().sqrt();
        out.push((
            q0,
            std::array::from_fn(|j| q0[j] + dir[j] / norm * length_rad),
        ));
    }
    out
}

#[test]
fn no_edge_judged_free_collides_under_dense_sampling_at_half_the_margin() {
    // The reference: 2000 poses along each edge, each checked on its own with first_collision
    // at half the margin (a configuration check, no motion bound involved).
    let cell = cell();
    let world = &cell.world;
    let margin = cell.safety_distance_m;
    let seed = 77;
    println!("seed {seed}");
    let edges = edges_from_free_starts(&cell, 300, 1.0, seed);
    let (mut free, mut collides, mut undecided, mut reference_free) = (0, 0, 0, 0);
    for (q0, q1) in &edges {
        let verdict = world.check_motion(q0, q1, margin);
        let n = 2000;
        let hit = (0..=n).find_map(|i| {
            let t = i as f64 / n as f64;
            let q: JointVector = std::array::from_fn(|j| q0[j] + (q1[j] - q0[j]) * t);
            world
                .first_collision(&q, margin * 0.5)
                .map(|pair| (t, pair))
        });
        if hit.is_none() {
            reference_free += 1;
        }
        match verdict {
            MotionCheck::Free { .. } => {
                free += 1;
                assert!(
                    hit.is_none(),
                    "judged free, but {hit:?} under dense sampling ({q0:?} -> {q1:?})"
                );
            }
            MotionCheck::Collides { .. } => collides += 1,
            MotionCheck::Undecided { .. } => undecided += 1,
        }
    }
    println!(
        "{free} free, {collides} collide, {undecided} undecided; {reference_free} free under \
         dense sampling at half the margin"
    );
    assert!(
        free > 100 && collides > 30,
        "{free} free, {collides} collide"
    );
    // the margin between "examined" (full margin) and "in between" (half) leaves some edges
    // free under sampling that the check cannot call free, but not many
    assert!(reference_free - free <= reference_free / 10);
}

#[test]
fn distance_maps_never_exceed_the_exact_distance() {
    // Every checked pair moved by one or two joints (the shoulder and the upper arm against
    // the obstacles, pairs of arm bodies with one or two joints between them) has maps; their
    // floor at a configuration must not exceed parry's exact GJK distance there, and for the
    // base and the shoulder end of the upper arm (always 1-2 cm apart) it must be useful.
    use pickcell::cell::collision::distance;
    use pickcell::cell::shape::pose_from_iso;
    let cell = cell();
    let world = &cell.world;
    let chain = world.chain();
    let bodies = world.bodies();
    let (body_obstacle, body_body) = world.checked_pairs();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut mapped, mut useful) = (0, 0);
    for pair in 0..body_obstacle.len() + body_body.len() {
        if world.mapped_distance_floor(pair, &[0.0; 6]).is_none() {
            continue;
        }
        mapped += 1;
        let (name, link_b) = match pair.checked_sub(body_obstacle.len()) {
            None => {
                let (b, o) = body_obstacle[pair];
                let o = &world.obstacles()[usize::from(o)];
                (
                    format!("{} | {}", bodies[usize::from(b)].name, o.name),
                    usize::from(b),
                )
            }
            Some(i) => {
                let (a, b) = body_body[i];
                let (a, b) = (usize::from(a), usize::from(b));
                (format!("{} | {}", bodies[a].name, bodies[b].name), b)
            }
        };
        let body_b = &bodies[link_b];
        let mut floors = Vec::new();
        for _ in 0..300 {
            let q: JointVector = std::array::from_fn(|_| rng.random_range(-6.3..6.3));
            let floor = world.mapped_distance_floor(pair, &q).unwrap();
            let pb = pose_from_iso(&chain.fk(&q, body_b.link));
            let exact = match pair.checked_sub(body_obstacle.len()) {
                None => {
                    let o = &world.obstacles()[usize::from(body_obstacle[pair].1)];
                    distance(
                        &o.pose,
                        o.shape.support_map(),
                        &pb,
                        body_b.shape.support_map(),
                    )
                }
                Some(i) => {
                    let a = &bodies[usize::from(body_body[i].0)];
                    let pa = pose_from_iso(&chain.fk(&q, a.link));
                    distance(&pa, a.shape.support_map(), &pb, body_b.shape.support_map())
                }
            };
            assert!(
                floor <= exact + 1e-9,
                "{name}: floor {floor} above the distance {exact} at {q:?}"
            );
            floors.push((floor, exact));
        }
        if name.starts_with("base_link_inertia | upper_arm_link") {
            let clear = floors.iter().filter(|(f, _)| *f >= 0.002).count();
            let close = floors.iter().filter(|(_, d)| *d >= 0.006).count();
            println!("{name}: floor >= 2 mm at {clear}, distance >= 6 mm at {close} of 300");
            if close > 150 && clear * 10 >= close * 8 {
                useful += 1;
            }
        }
    }
    println!("{mapped} pairs with maps");
    assert!(mapped >= 10, "only {mapped} pairs have maps");
    assert!(
        useful >= 1,
        "the base / upper arm maps do not clear the half margin"
    );
}
