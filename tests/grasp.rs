//! Grasp plans, their validation (paper 5.4), the pickability analysis (6.2-6.3) and the
//! statistics over random drops, on the default cell and hand-made arrangements whose answer
//! is known.

use nalgebra::{Isometry3, Translation3, Vector3};
use pickcell::cell::Cell;
use pickcell::config::{DEFAULT_CELL_FILE, EmbeddedResources, default_cell_file};
use pickcell::grasp::{
    Analyser, DropParams, GraspPlan, ObjectKind, Outcome, Rejection, TableObject, drop_statistics,
    validate_plan,
};

fn cell() -> Cell {
    Cell::default_cell().expect("default cell")
}

fn part(id: usize, stable_pose: usize, t_base_part: Isometry3<f64>) -> TableObject {
    TableObject {
        id,
        kind: ObjectKind::Part {
            stable_pose,
            t_base_part,
        },
    }
}

fn outcome(c: &pickcell::grasp::Candidates, id: usize) -> &Outcome {
    &c.outcomes.iter().find(|(i, _)| *i == id).unwrap().1
}

#[test]
fn the_default_grasp_is_for_the_flat_pose_and_is_valid() {
    let cell = cell();
    let plans = GraspPlan::all(&cell);
    assert_eq!(plans.len(), 1);
    // the grasp names the face with outward normal -z: the pose lying flat, the most likely
    let n = cell.part.stable_poses[plans[0].stable_pose].down_normal_part;
    assert!(n.angle(&Vector3::new(0.0, 0.0, -1.0)) < 0.01, "{n:?}");
    let v = validate_plan(&cell, &plans[0]).unwrap();
    assert!(v.is_valid(), "{:?}", v.problems);
    assert!(v.pp_lines_free >= 1 && v.centre_yaws_pickable >= 1);
    assert!(v.gp_plane_clearance_m.0 >= cell.contact_clearance_m);
}

#[test]
fn the_lowest_gripper_point_is_the_distance_to_the_table_surface() {
    // independent reference: GJK distance of the flange-mounted solids to the table's body box,
    // through the collision world's own tool check, bracketing the plane height
    let cell = cell();
    let plan = &GraspPlan::all(&cell)[0];
    let v = validate_plan(&cell, plan).unwrap();
    let h = v.gp_plane_clearance_m.0;
    let world = cell.world_with(plan.pregrasp_opening_m, None).unwrap();
    let tool0 = plan.tool0_at_gp(&cell, &cell.part_at(0.0, 0.0, 0.0, plan.stable_pose));
    let hit = world.first_tool_collision(&tool0, h + 1e-6);
    assert_eq!(hit.map(|p| p.b), Some("light_table_body".to_string()));
    assert!(world.first_tool_collision(&tool0, h - 1e-6).is_none());
}

#[test]
fn a_grasp_whose_fingers_reach_below_the_table_is_invalid() {
    let mut file = default_cell_file().unwrap();
    // TCP 2 mm lower on the part: the fingertips would go 2 mm deeper, below the table plane
    file.grasps[0].t_part_tcp.xyz_m[2] -= 0.002;
    file.grasps[0].pick_retreat_mm = [0.0, 0.0, -10.0];
    let cell = Cell::build(&file, DEFAULT_CELL_FILE, &EmbeddedResources).unwrap();
    let v = validate_plan(&cell, &GraspPlan::all(&cell)[0]).unwrap();
    assert!(!v.is_valid());
    assert!(v.gp_plane_clearance_m.0 < cell.contact_clearance_m);
    assert!(
        v.problems.iter().any(|p| p.contains("table plane")),
        "{:?}",
        v.problems
    );
    assert!(
        v.problems.iter().any(|p| p.contains("GP -> GP*")),
        "{:?}",
        v.problems
    );
}

#[test]
fn a_part_alone_at_the_table_centre_is_pickable_and_its_configurations_are_right() {
    let cell = cell();
    let plans = GraspPlan::all(&cell);
    let analyser = Analyser::new(&cell, &plans).unwrap();
    let pose = plans[0].stable_pose;
    let t_base_part = cell.part_at(0.01, -0.02, 0.7, pose);
    let c = analyser.analyse(&cell, &[part(7, pose, t_base_part)]);
    let Outcome::Pickable(p) = outcome(&c, 7) else {
        panic!("{:?}", c.outcomes)
    };
    assert!(p.after.is_empty());
    assert!(!p.configurations.is_empty());
    let world = cell.world_with(plans[0].pregrasp_opening_m, None).unwrap();
    let up = plans[0].pick_retreat_base_m(&cell);
    for conf in &p.configurations {
        // FK of every configuration: at GP, then on the straight line up to GP*
        let at_gp = cell.robot.fk_tool0(&conf.q_gp);
        assert!((at_gp.translation.vector - p.tool0_gp.translation.vector).norm() < 1e-9);
        assert!(at_gp.rotation.angle_to(&p.tool0_gp.rotation) < 1e-9);
        let end = cell.robot.fk_tool0(&conf.q_gp_near());
        assert!((end.translation.vector - p.tool0_gp_near.translation.vector).norm() < 1e-9);
        for q in &conf.line {
            let t = cell.robot.fk_tool0(q);
            let off = t.translation.vector - p.tool0_gp.translation.vector;
            let across = (off - up.normalize() * off.dot(&up.normalize())).norm();
            assert!(across < 1e-9, "{across}");
            assert!(t.rotation.angle_to(&p.tool0_gp.rotation) < 1e-9);
        }
        assert!(
            world
                .first_collision(&conf.q_gp, cell.contact_clearance_m)
                .is_none()
        );
    }
}

#[test]
fn near_a_wall_the_gripper_hits_the_cell() {
    let cell = cell();
    let plans = GraspPlan::all(&cell);
    let analyser = Analyser::new(&cell, &plans).unwrap();
    let pose = plans[0].stable_pose;
    // yaw 0: the fingers close along the table's y; the y_max wall is 150 mm from the centre.
    // check-config's wall probes say the gripper fits only 40 mm or more from a wall.
    let tcp_y = |t: &Isometry3<f64>| {
        (cell.t_base_table.inverse() * t * plans[0].t_part_tcp)
            .translation
            .y
    };
    let origin = cell.part_at(0.0, 0.0, 0.0, pose);
    let shift = 0.150 - 0.010 - tcp_y(&origin);
    let near = cell.part_at(0.0, shift, 0.0, pose);
    let c = analyser.analyse(&cell, &[part(0, pose, near)]);
    match outcome(&c, 0) {
        Outcome::Rejected(Rejection::GripperHitsCell(pair)) => {
            assert_eq!(pair.b, "light_table_wall_y_max", "{pair}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn other_objects_block_reject_or_order_the_picks() {
    let cell = cell();
    let plans = GraspPlan::all(&cell);
    let analyser = Analyser::new(&cell, &plans).unwrap();
    let pose = plans[0].stable_pose;
    let other_pose = (0..cell.part.stable_poses.len())
        .find(|&i| plans.iter().all(|p| p.stable_pose != i))
        .unwrap();
    let a = cell.part_at(0.0, 0.0, 0.0, pose);
    // 12 mm to the side, where a finger comes down (tests/collision.rs shows the finger
    // lands there); a part in the same pose there has A where its own other finger lands
    let beside = |t: &Isometry3<f64>| {
        cell.t_base_table * Translation3::new(0.0, 0.012, 0.0) * cell.t_base_table.inverse() * t
    };
    let b = beside(&cell.part_at(0.0, 0.0, 0.0, pose));

    // an unidentified object there: A cannot be picked
    let obstacle = TableObject {
        id: 1,
        kind: ObjectKind::Obstacle {
            shape: cell.part.hull.clone(),
            t_base_obstacle: b,
        },
    };
    let c = analyser.analyse(&cell, &[part(0, pose, a), obstacle]);
    assert!(
        matches!(outcome(&c, 0), Outcome::Rejected(Rejection::GripperHitsObjects(p)) if p.b == "object_1"),
        "{:?}",
        c.outcomes
    );
    assert_eq!(outcome(&c, 1), &Outcome::Obstacle);

    // a part in a pose without a grasp there: not graspable itself, and an obstacle for A
    let c = analyser.analyse(&cell, &[part(0, pose, a), part(1, other_pose, b)]);
    assert_eq!(outcome(&c, 1), &Outcome::Rejected(Rejection::NotGraspable));
    assert!(matches!(
        outcome(&c, 0),
        Outcome::Rejected(Rejection::GripperHitsObjects(_))
    ));

    // two graspable parts side by side, each under the other's finger: a precedence cycle
    let c = analyser.analyse(&cell, &[part(0, pose, a), part(1, pose, b)]);
    assert_eq!(
        outcome(&c, 0),
        &Outcome::Rejected(Rejection::BlockedByPrecedence)
    );
    assert_eq!(
        outcome(&c, 1),
        &Outcome::Rejected(Rejection::BlockedByPrecedence)
    );

    // a graspable part under A's finger that can itself be picked freely: it goes first.
    // Search its yaw and offset (the answer is not guessed): the first arrangement where A
    // waits for B and B waits for nothing must come out with A pickable after B.
    let mut found = false;
    'search: for k in 0..24 {
        let yaw = std::f64::consts::TAU * k as f64 / 24.0;
        for dy_mm in [10.0, 12.0, 14.0, 16.0, 18.0, 20.0] {
            let b = cell.t_base_table
                * Translation3::new(0.0, dy_mm * 1e-3, 0.0)
                * cell.t_base_table.inverse()
                * cell.part_at(0.0, 0.0, yaw, pose);
            let c = analyser.analyse(&cell, &[part(0, pose, a), part(1, pose, b)]);
            if let (Outcome::Pickable(pa), Outcome::Pickable(pb)) = (outcome(&c, 0), outcome(&c, 1))
                && pa.after == vec![1]
            {
                assert!(pb.after.is_empty());
                found = true;
                break 'search;
            }
        }
    }
    assert!(found, "no arrangement gave a one-way precedence");
}

#[test]
fn random_drops_give_the_pose_frequencies_and_a_pickable_fraction_that_supports_operation() {
    let cell = cell();
    let plans = GraspPlan::all(&cell);
    let analyser = Analyser::new(&cell, &plans).unwrap();
    let params = DropParams {
        scenes: 150,
        parts_per_scene: 10,
        seed: 11,
        ..Default::default()
    };
    let mut calls = 0;
    let s = drop_statistics(&cell, &analyser, &params, &mut |done, total| {
        calls += 1;
        assert!(done <= total);
    })
    .unwrap();
    assert_eq!(calls, params.scenes);
    assert_eq!(s.total, 1500);
    // every part is counted exactly once
    assert_eq!(s.tangled + s.on_wall + s.identified, s.total);
    assert_eq!(s.not_graspable + s.graspable, s.identified);
    assert_eq!(
        s.gripper_hits_cell
            + s.gripper_hits_parts
            + s.no_configuration
            + s.blocked_by_precedence
            + s.pickable,
        s.graspable
    );
    // the poses are drawn with their probabilities: within 4 binomial sigmas
    for (p, c) in cell.part.stable_poses.iter().zip(&s.per_pose) {
        let n = s.total as f64;
        let sigma = (n * p.probability * (1.0 - p.probability)).sqrt();
        assert!(
            (c.dropped as f64 - n * p.probability).abs() <= 4.0 * sigma + 1.0,
            "{} dropped, expected {:.0}",
            c.dropped,
            n * p.probability
        );
    }
    // the paper's cell: 10.2 % of all parts pickable, about one part per photo of ten
    assert!(s.pickable_fraction() >= 0.10, "{}", s.table());
    assert!(
        s.scenes_with_pickable * 10 >= params.scenes * 8,
        "{}",
        s.table()
    );
    // a seed repeats a run
    let again = drop_statistics(&cell, &analyser, &params, &mut |_, _| {}).unwrap();
    assert_eq!(again, s);
}

#[test]
fn statistics_refuse_bad_parameters() {
    let cell = cell();
    let analyser = Analyser::new(&cell, &GraspPlan::all(&cell)).unwrap();
    for params in [
        DropParams {
            parts_per_scene: 0,
            ..Default::default()
        },
        DropParams {
            touch_distance_m: f64::NAN,
            ..Default::default()
        },
    ] {
        let err = drop_statistics(&cell, &analyser, &params, &mut |_, _| {}).unwrap_err();
        assert!(
            err.to_string().contains("parts_per_scene")
                || err.to_string().contains("touch_distance_m")
        );
    }
}
