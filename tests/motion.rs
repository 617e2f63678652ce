//! The planner seams, PRM and RRT-Connect, smoothing, trajectories and the last safety gate,
//! on the default cell: start in collision, goals out of reach, injected bad trajectories.

use std::time::Duration;

use pickcell::cell::Cell;
use pickcell::cell::selfcheck::reach;
use pickcell::grasp::GraspPlan;
use pickcell::kinematics::JointVector;
use pickcell::motion::{
    GateFault, JointSpace, Piece, PlanBudget, Planner, PlannerStatus, Prm, PrmParams,
    ProblemDefinition, Roadmap, RrtConnect, RrtConnectParams, SimplifyParams, SpaceInformation,
    StateSpace, Termination, Trajectory, WorldValidity, check_trajectory, joint_time_s,
    path_cost_s, plan_motion, simplify_path,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn cell() -> Cell {
    Cell::default_cell().unwrap()
}

fn empty_world(cell: &Cell) -> WorldValidity {
    WorldValidity::new(cell.world.clone(), cell.safety_distance_m)
}

/// The free ICP configurations and the free PP* configurations (carrying).
fn key_configs(cell: &Cell) -> (Vec<JointVector>, Vec<JointVector>, WorldValidity) {
    let plan = &GraspPlan::all(cell)[0];
    let carrying = cell
        .world_with(plan.grasp_opening_m, Some(&plan.t_tcp_part()))
        .unwrap();
    let icp = reach(
        cell,
        &cell.world,
        "ICP",
        &cell.t_base_tool0_icp,
        cell.safety_distance_m,
    )
    .free();
    let pp = reach(
        cell,
        &carrying,
        "PP*",
        &plan.tool0_at_pp_near(cell),
        cell.safety_distance_m,
    )
    .free();
    (
        icp,
        pp,
        WorldValidity::new(carrying, cell.safety_distance_m),
    )
}

/// A configuration near `q` (joint 1 or 2 moved) that is in collision in `world`.
fn colliding_near(world: &WorldValidity, q: &JointVector) -> JointVector {
    for k in 1..40 {
        for j in [1, 2] {
            for sign in [1.0, -1.0] {
                let mut c = *q;
                c[j] += sign * 0.05 * k as f64;
                if world.first_collision(&c).is_some() {
                    return c;
                }
            }
        }
    }
    panic!("no collision near {q:?}")
}

fn assert_path_valid(world: &WorldValidity, path: &[JointVector]) {
    for w in path.windows(2) {
        assert!(
            world
                .world
                .check_motion(&w[0], &w[1], world.margin_m)
                .is_free(),
            "segment {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
}

#[test]
fn the_joint_space_is_a_metric_space_with_exact_interpolation_and_bounds() {
    let cell = cell();
    let space = JointSpace::new(&cell.robot.limits);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..500 {
        let (a, b, c) = (
            space.sample_uniform(&mut rng),
            space.sample_uniform(&mut rng),
            space.sample_uniform(&mut rng),
        );
        assert!(space.satisfies_bounds(&a));
        assert_eq!(space.distance(&a, &b), space.distance(&b, &a));
        assert!(space.distance(&a, &c) <= space.distance(&a, &b) + space.distance(&b, &c) + 1e-12);
        assert_eq!(space.distance(&a, &a), 0.0);
        assert_eq!(space.interpolate(&a, &b, 0.0), a);
        let end = space.interpolate(&a, &b, 1.0);
        assert!(space.distance(&end, &b) < 1e-12);
        let mid = space.interpolate(&a, &b, 0.5);
        assert!((space.distance(&a, &mid) - 0.5 * space.distance(&a, &b)).abs() < 1e-12);
    }
    let mut out = [0.0; 6];
    out[2] = 100.0;
    assert!(!space.satisfies_bounds(&out));
    out[2] = f64::NAN;
    assert!(!space.satisfies_bounds(&out));
}

#[test]
fn termination_conditions_combine() {
    let past = Termination::after(Duration::ZERO);
    let far = Termination::after(Duration::from_secs(3600));
    assert!(past.should_stop());
    assert!(!far.should_stop());
    assert!(past.clone().or(far.clone()).should_stop());
    assert!(!past.clone().and(far.clone()).should_stop());
    assert!(!Termination::Never.should_stop());
    assert!(past.or(far).remaining().unwrap() < Duration::from_millis(1));
}

#[test]
fn bad_starts_and_goals_are_statuses_with_reasons() {
    let cell = cell();
    let world = empty_world(&cell);
    let space = JointSpace::new(&cell.robot.limits);
    let si = SpaceInformation::of_world(&space, &world);
    let (icp, _, _) = key_configs(&cell);
    let mut rrt = RrtConnect::new(RrtConnectParams::default());
    let ptc = Termination::after(Duration::from_millis(200));
    // the arm folded into the table: the start collides, and the reason names the pair
    let sunk = colliding_near(&world, &icp[0]);
    let status = rrt.solve(
        &si,
        &ProblemDefinition {
            start: sunk,
            goals: vec![icp[1]],
            carrying: None,
        },
        &ptc,
    );
    match status {
        PlannerStatus::InvalidStart(why) => assert!(why.contains("<->"), "{why}"),
        other => panic!("{other:?}"),
    }
    let mut nan = icp[0];
    nan[3] = f64::NAN;
    assert!(matches!(
        rrt.solve(
            &si,
            &ProblemDefinition {
                start: nan,
                goals: vec![icp[1]],
                carrying: None
            },
            &ptc
        ),
        PlannerStatus::InvalidStart(_)
    ));
    let mut beyond = icp[1];
    beyond[0] = 9.0;
    assert!(matches!(
        rrt.solve(
            &si,
            &ProblemDefinition {
                start: icp[0],
                goals: vec![beyond],
                carrying: None
            },
            &ptc
        ),
        PlannerStatus::InvalidGoal(_)
    ));
    assert!(matches!(
        rrt.solve(
            &si,
            &ProblemDefinition {
                start: icp[0],
                goals: vec![],
                carrying: None
            },
            &ptc
        ),
        PlannerStatus::InvalidGoal(_)
    ));
    // an empty roadmap: PRM falls back to RRT-Connect, or says the roadmap cannot connect
    let empty = Roadmap::new(PrmParams::default(), &cell.robot.limits, 1);
    let problem = ProblemDefinition {
        start: icp[0],
        goals: vec![icp[1]],
        carrying: None,
    };
    let mut prm = Prm::new(&empty);
    prm.fallback = None;
    let status = prm.solve(&si, &problem, &ptc);
    // the direct motion between the two ICP branches is tried first, even with no roadmap
    assert!(
        matches!(status, PlannerStatus::Infeasible(_))
            || matches!(
                status,
                PlannerStatus::Solved {
                    planner: "direct",
                    ..
                }
            ),
        "{status:?}"
    );
}

#[test]
fn rrt_connect_and_a_lazy_prm_carry_the_part_from_the_icp_to_the_press() {
    let cell = cell();
    let (icp, pp, carrying) = key_configs(&cell);
    let space = JointSpace::new(&cell.robot.limits);
    let si = SpaceInformation::of_world(&space, &carrying);
    // from the ICP-like pose above the table (with the part in hand) to PP* behind the wall
    let start = icp[0];
    assert!(si.validity.is_valid(&start));
    let problem = ProblemDefinition {
        start,
        goals: pp.clone(),
        carrying: Some(0),
    };
    let mut rrt = RrtConnect::new(RrtConnectParams::default());
    let status = rrt.solve(&si, &problem, &Termination::after(Duration::from_secs(20)));
    let PlannerStatus::Solved { path, goal, .. } = &status else {
        panic!("{status:?}")
    };
    assert_eq!(path[0], start);
    assert_eq!(*path.last().unwrap(), pp[*goal]);
    assert_path_valid(&carrying, path);

    // a roadmap of 300 nodes with unchecked edges: every edge is checked lazily on use
    let mut rm = Roadmap::new(
        PrmParams {
            nodes: 300,
            neighbours: 5,
            seed: 2,
        },
        &cell.robot.limits,
        2,
    );
    rm.sample(&si, &[start], &mut |_, _| {});
    assert_eq!(rm.nodes.len(), 300);
    let mut prm = Prm::new(&rm);
    let status = prm.solve(&si, &problem, &Termination::after(Duration::from_secs(20)));
    let PlannerStatus::Solved { path, .. } = &status else {
        panic!("{status:?}")
    };
    assert_path_valid(&carrying, path);

    // smoothing keeps the ends and validity and never makes the motion slower
    let mut smooth = path.clone();
    let report = simplify_path(
        &si,
        &mut smooth,
        &cell.robot.limits,
        &SimplifyParams::default(),
        &Termination::after(Duration::from_secs(2)),
    );
    assert_eq!(smooth[0], path[0]);
    assert_eq!(smooth.last(), path.last());
    assert!(report.cost_after_s <= report.cost_before_s + 1e-12);
    assert!((report.cost_after_s - path_cost_s(&smooth, &cell.robot.limits)).abs() < 1e-12);
    assert_path_valid(&carrying, &smooth);

    // the whole pipeline: planned, smoothed, timed, passed by the gate
    let plan = plan_motion(
        &rm,
        &carrying,
        &problem,
        &PlanBudget::default(),
        &SimplifyParams::default(),
    );
    let traj = plan.approved().expect("approved");
    let stop_s = path_cost_s(plan.path.as_ref().unwrap(), &cell.robot.limits);
    if plan.blended {
        assert!(traj.duration_s() < stop_s);
    } else {
        assert!((traj.duration_s() - stop_s).abs() < 1e-9);
    }
}

#[test]
fn stop_and_go_trajectories_take_the_papers_time_and_respect_the_limits() {
    let cell = cell();
    let limits = &cell.robot.limits;
    let path = vec![
        [0.0, -1.5, 1.2, -1.0, -1.57, 0.0],
        [0.8, -1.2, 1.0, -1.2, -1.57, 0.3],
        [0.85, -1.2, 1.0, -1.2, -1.57, 0.3],
        [-0.4, -1.0, 0.6, -1.3, -1.2, -0.2],
    ];
    let traj = Trajectory::stop_and_go(&path, limits);
    // closed form: per segment the slowest joint's rest-to-rest trapezoid (equal limits)
    let expected: f64 = path
        .windows(2)
        .map(|w| {
            (0..6)
                .map(|j| {
                    joint_time_s(
                        w[1][j] - w[0][j],
                        limits[j].vmax_rad_s,
                        limits[j].amax_rad_s2,
                    )
                })
                .fold(0.0, f64::max)
        })
        .sum();
    assert!(
        (traj.duration_s() - expected).abs() < 1e-9,
        "{} vs {expected}",
        traj.duration_s()
    );
    // at rest at every waypoint, on the straight segments, within the limits (finite differences)
    let dt = 1e-3;
    let samples = traj.sample(dt);
    for w in samples.windows(3) {
        for (j, l) in limits.iter().enumerate() {
            let v = (w[2].1[j] - w[0].1[j]) / (2.0 * dt);
            let a = (w[2].1[j] - 2.0 * w[1].1[j] + w[0].1[j]) / (dt * dt);
            assert!(v.abs() <= l.vmax_rad_s * 1.001 + 1e-9);
            assert!(a.abs() <= l.amax_rad_s2 * 1.01 + 1e-6);
        }
    }
    let (end, v_end) = traj.state(traj.duration_s());
    assert!(end.iter().zip(&path[3]).all(|(a, b)| (a - b).abs() < 1e-9));
    assert!(v_end.iter().all(|v| v.abs() < 1e-9));
}

fn straight(cell: &Cell, a: &JointVector, b: &JointVector) -> Trajectory {
    Trajectory::stop_and_go(&[*a, *b], &cell.robot.limits)
}

#[test]
fn the_gate_refuses_every_injected_bad_trajectory() {
    let cell = cell();
    let world = empty_world(&cell);
    let limits = &cell.robot.limits;
    let (icp, _, _) = key_configs(&cell);
    let gate = |t: &Trajectory, start: Option<&JointVector>| {
        check_trajectory(t, start, &world.world, world.margin_m * 0.5, limits)
    };
    let good = straight(&cell, &icp[0], &{
        let mut q = icp[0];
        q[0] += 0.2;
        q
    });
    assert!(gate(&good, Some(&icp[0])).is_ok());

    // through the table: collision
    let down = colliding_near(&world, &icp[0]);
    assert!(matches!(
        gate(&straight(&cell, &icp[0], &down), None),
        Err(GateFault::Collision { .. })
    ));
    // twice as fast as planned: speed or acceleration over the limit
    let mut fast = good.clone();
    for p in &mut fast.pieces {
        p.t0_s /= 2.0;
        p.duration_s /= 2.0;
        p.v0 = p.v0.map(|v| v * 2.0);
        p.a = p.a.map(|a| a * 4.0);
    }
    assert!(matches!(
        gate(&fast, None),
        Err(GateFault::Speed { .. } | GateFault::Acceleration { .. })
    ));
    // a jump between pieces
    let mut jump = good.clone();
    jump.pieces[1].q0[2] += 0.01;
    assert!(matches!(
        gate(&jump, None),
        Err(GateFault::Discontinuous { piece: 1 })
    ));
    // beyond a joint limit
    let mut a = icp[0];
    a[5] = limits[5].upper_rad - 0.05;
    let mut b = a;
    b[5] = limits[5].upper_rad + 0.2;
    assert!(matches!(
        gate(&straight(&cell, &a, &b), None),
        Err(GateFault::Position { joint: 5, .. })
    ));
    // not where the robot is, NaN, empty, not ending at rest
    let elsewhere = {
        let mut q = icp[0];
        q[4] += 0.1;
        q
    };
    assert!(matches!(
        gate(&good, Some(&elsewhere)),
        Err(GateFault::StartsElsewhere { .. })
    ));
    let mut nan = good.clone();
    nan.pieces[0].a[0] = f64::NAN;
    assert!(matches!(
        gate(&nan, None),
        Err(GateFault::NotFinite { piece: 0 })
    ));
    assert!(matches!(
        gate(
            &Trajectory {
                pieces: vec![],
                waypoints: vec![]
            },
            None
        ),
        Err(GateFault::Empty)
    ));
    let mut moving = good.clone();
    moving.pieces.pop();
    assert!(matches!(
        gate(&moving, None),
        Err(GateFault::DoesNotEndAtRest)
    ));
    // a curved motion (as a blend would make): joint 0 speeds up and slows down while
    // joint 1 starts moving halfway, so the second piece bends; checked by chords
    let ramp = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0];
    let first = Piece {
        t0_s: 0.0,
        duration_s: 1.0,
        q0: icp[0],
        v0: [0.0; 6],
        a: ramp,
    };
    let second = Piece {
        t0_s: 1.0,
        duration_s: 1.0,
        q0: first.end(),
        v0: ramp,
        a: [-0.2, -0.1, 0.0, 0.0, 0.0, 0.0],
    };
    let third = Piece {
        t0_s: 2.0,
        duration_s: 0.5,
        q0: second.end(),
        v0: [0.0, -0.1, 0.0, 0.0, 0.0, 0.0],
        a: [0.0, 0.2, 0.0, 0.0, 0.0, 0.0],
    };
    let bent = Trajectory {
        pieces: vec![first, second, third],
        waypoints: vec![],
    };
    let verdict = gate(&bent, Some(&icp[0]));
    assert!(verdict.is_ok(), "{verdict:?}");
    assert!(verdict.unwrap().stretches >= 3);
}

#[test]
fn blended_trajectories_are_faster_and_stay_within_the_limits_and_near_the_waypoints() {
    let cell = cell();
    let limits = &cell.robot.limits;
    let path = vec![
        [0.0, -1.5, 1.2, -1.0, -1.57, 0.0],
        [0.8, -1.2, 1.0, -1.2, -1.57, 0.3],
        [0.85, -1.25, 1.0, -1.2, -1.57, 0.3],
        [-0.4, -1.0, 0.6, -1.3, -1.2, -0.2],
        [-0.5, -1.0, 0.6, -1.3, -1.2, -0.2],
    ];
    let blended = Trajectory::blended(&path, limits);
    let stop = Trajectory::stop_and_go(&path, limits);
    assert!(
        blended.duration_s() < stop.duration_s() - 0.5,
        "{} vs {}",
        blended.duration_s(),
        stop.duration_s()
    );
    // exact ends, at rest
    let (q0, v0) = blended.state(0.0);
    let (q1, v1) = blended.state(blended.duration_s());
    assert!(q0.iter().zip(&path[0]).all(|(a, b)| (a - b).abs() < 1e-12));
    assert!(
        q1.iter().zip(&path[4]).all(|(a, b)| (a - b).abs() < 1e-9),
        "{q1:?}"
    );
    assert!(v0.iter().chain(&v1).all(|v| v.abs() < 1e-9));
    // limits by finite differences, and continuity (no jump between samples)
    let dt = 1e-3;
    let samples = blended.sample(dt);
    for w in samples.windows(3) {
        for (j, l) in limits.iter().enumerate() {
            let v = (w[2].1[j] - w[0].1[j]) / (2.0 * dt);
            let a = (w[2].1[j] - 2.0 * w[1].1[j] + w[0].1[j]) / (dt * dt);
            assert!(v.abs() <= l.vmax_rad_s * 1.001 + 1e-9, "v {v}");
            assert!(a.abs() <= l.amax_rad_s2 * 1.01 + 1e-6, "a {a}");
        }
    }
    // each interior waypoint is passed close by (the corner cut is |dv| tb / 8 per joint)
    for q in &path[1..4] {
        let nearest = samples
            .iter()
            .map(|(_, s, _)| (0..6).map(|j| (s[j] - q[j]).abs()).fold(0.0, f64::max))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.05, "{nearest}");
    }
    // the gate's checks pass it in free space (limits and joins; collisions aside)
    let world = empty_world(&cell);
    let (icp, _, _) = key_configs(&cell);
    let small: Vec<JointVector> = [0.0, 0.1, 0.2]
        .iter()
        .map(|d| {
            let mut q = icp[0];
            q[0] += d;
            q[5] += 2.0 * d * d;
            q
        })
        .collect();
    let t = Trajectory::blended(&small, limits);
    assert!(check_trajectory(&t, Some(&icp[0]), &world.world, world.margin_m, limits).is_ok());
}

#[test]
fn the_pick_approach_is_a_straight_tool_line_passed_by_the_gate() {
    let cell = cell();
    let plan = &GraspPlan::all(&cell)[0];
    let part = cell.part_at(0.02, -0.03, 0.4, plan.stable_pose);
    let open = cell.world_with(plan.pregrasp_opening_m, None).unwrap();
    let tool0_near = plan.tool0_at_gp_near(&cell, &part);
    let tool0_gp = plan.tool0_at_gp(&cell, &part);
    let q_near = reach(&cell, &open, "GP*", &tool0_near, cell.safety_distance_m).free()[0];
    let down = tool0_gp.translation.vector - tool0_near.translation.vector;
    let traj = pickcell::motion::plan_tool_motion(
        &cell,
        &open,
        &q_near,
        &tool0_near,
        &down,
        cell.contact_clearance_m * 0.5,
    )
    .expect("the approach is free");
    // independent check by FK: every sample on the segment GP* -> GP, orientation kept,
    // ending at GP
    for (_, q, _) in traj.sample(0.05) {
        let t = cell.robot.fk_tool0(&q);
        let off = t.translation.vector - tool0_near.translation.vector;
        let along = off.dot(&down.normalize());
        let across = (off - down.normalize() * along).norm();
        // joint-linear between samples 10 mm apart: tens of micrometres off the line
        assert!(across < 1e-4, "{across}");
        assert!(along > -1e-9 && along < down.norm() + 1e-9);
        assert!(t.rotation.angle_to(&tool0_near.rotation) < 1e-6);
    }
    let (end, _) = traj.state(traj.duration_s());
    let t = cell.robot.fk_tool0(&end);
    assert!((t.translation.vector - tool0_gp.translation.vector).norm() < 1e-9);
}
