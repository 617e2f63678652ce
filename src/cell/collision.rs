//! The collision world: the arm's links and the tool (gripper, camera, carried part) as
//! convex solids that move with the joints, against the static cell and the parts lying on
//! the table, with a safety distance.
//!
//! Three queries: [`CollisionWorld::first_collision`] (is a configuration free with a
//! margin?), [`CollisionWorld::clearance`] (how far from touching?), and
//! [`CollisionWorld::check_motion`] (is a straight joint-space motion free?). Each pair of
//! solids is first culled by a cheap bounding-box distance, then decided by GJK.

use std::sync::Arc;

use nalgebra::Isometry3;
use parry3d::glamx::Vec3;
use parry3d::math::Pose;
use parry3d::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d::shape::SupportMap;

use super::shape::{Aabb, ConvexShape, LocalBox, Obb, pose_from_iso};
use crate::kinematics::{JointVector, SerialChain};

/// Most links a chain may have (URDF links root..tip, fixed ones included).
pub const MAX_LINKS: usize = 32;
/// Most moving bodies (arm links plus tool solids).
pub const MAX_BODIES: usize = 32;
/// Below this advance per step, a motion check would crawl: it gives up and reports the
/// motion as not provably free.
const MIN_ADVANCE_M: f32 = 1.0e-4;
/// Fraction of a motion below which a motion check computes exact distances rather than
/// stepping on bounding-box bounds.
const CHEAP_STEP: f32 = 0.1;
/// Evaluations of the robot pose allowed in one motion check before it gives up.
const MAX_MOTION_EVALUATIONS: u32 = 200_000;

/// A solid that moves with the robot: fixed to one link of the chain.
#[derive(Debug, Clone)]
pub struct Body {
    /// `upper_arm_link`, `gripper/left_finger`, `camera`, `part`...
    pub name: String,
    /// The group used by allow-lists: the link name for arm links, `gripper`, `camera`, `part`.
    pub group: String,
    /// Index of the link (in [`SerialChain::link_names`]) the body is fixed to.
    pub link: usize,
    /// The solid, in the link's frame.
    pub shape: Arc<ConvexShape>,
    pub local_box: LocalBox,
    /// Per joint, a bound on how far any point of the body moves per radian of that joint,
    /// metres/rad (0 for joints after the body's link).
    pub reach_m_per_rad: [f32; 6],
}

/// A solid that does not move with the robot.
#[derive(Debug, Clone)]
pub struct Obstacle {
    pub name: String,
    pub shape: Arc<ConvexShape>,
    /// `T_base_obstacle`.
    pub pose: Pose,
    pub aabb: Aabb,
    pub obb: Obb,
}

impl Obstacle {
    /// An obstacle at `t_base_obstacle`.
    pub fn new(
        name: impl Into<String>,
        shape: ConvexShape,
        t_base_obstacle: &Isometry3<f64>,
    ) -> Self {
        let pose = pose_from_iso(t_base_obstacle);
        let aabb = Aabb::of_box(&pose, &shape.local_box());
        let obb = Obb::of_box(&pose, &shape.local_box());
        Obstacle {
            name: name.into(),
            shape: Arc::new(shape),
            pose,
            aabb,
            obb,
        }
    }
}

/// The two solids that are too close, by name.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionPair {
    pub a: String,
    pub b: String,
}

impl std::fmt::Display for CollisionPair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} <-> {}", self.a, self.b)
    }
}

/// The smallest distance between the robot and anything else, and between which solids.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Metres; 0 when solids touch or overlap.
    pub distance_m: f64,
    pub pair: Option<CollisionPair>,
}

/// The outcome of checking a straight joint-space motion.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionCheck {
    /// Free with the margin at every evaluated pose and at least half the margin in between.
    Free { evaluations: u32 },
    /// Too close at the fraction `t` in [0, 1] of the motion.
    Collides {
        t: f64,
        pair: CollisionPair,
        evaluations: u32,
    },
    /// Could not be proven free: the robot grazes something for too long a stretch.
    Undecided { t: f64, evaluations: u32 },
}

impl MotionCheck {
    pub fn is_free(&self) -> bool {
        matches!(self, MotionCheck::Free { .. })
    }
}

/// Two indices: (body, obstacle) or (body, body).
pub type IndexPair = (u16, u16);

/// Which pairs of solids are checked: built once from the bodies, obstacles and allow-list.
#[derive(Debug, Clone, Default)]
struct PairLists {
    /// (body, obstacle)
    body_obstacle: Vec<(u16, u16)>,
    /// (proximal body, distal body) on different links
    body_body: Vec<(u16, u16)>,
}

/// The world the robot moves in. Cloning is cheap (the solids are shared).
#[derive(Debug, Clone)]
pub struct CollisionWorld {
    chain: Arc<SerialChain>,
    /// For each joint, the chain index of the link it moves (its child).
    joint_links: [usize; 6],
    /// Chain index of the flange link that carries the tool solids.
    tool_link: usize,
    bodies: Vec<Body>,
    obstacles: Vec<Obstacle>,
    /// Group pairs never checked (both orders stored).
    allowed: Vec<(String, String)>,
    pairs: PairLists,
}

/// Poses of every body for one configuration, with their bounding boxes.
struct Posed {
    poses: [Pose; MAX_BODIES],
    boxes: [Aabb; MAX_BODIES],
    obbs: [Obb; MAX_BODIES],
}

impl Posed {
    /// A cheap lower bound on the distance between body `b` and `obstacle`.
    fn lower_bound_obstacle(&self, b: usize, obstacle: &Obstacle) -> f32 {
        let d = self.boxes[b].distance(&obstacle.aabb);
        if d > 0.0 {
            d
        } else {
            self.obbs[b].separation(&obstacle.obb)
        }
    }

    /// A cheap lower bound on the distance between bodies `a` and `b`.
    fn lower_bound_bodies(&self, a: usize, b: usize) -> f32 {
        let d = self.boxes[a].distance(&self.boxes[b]);
        if d > 0.0 {
            d
        } else {
            self.obbs[a].separation(&self.obbs[b])
        }
    }
}

impl CollisionWorld {
    /// A world from the arm's chain, its bodies (each fixed to a chain link), the obstacles and
    /// the allowed group pairs. Adjacent arm links are allowed to touch.
    pub fn new(
        chain: Arc<SerialChain>,
        joint_links: [usize; 6],
        tool_link: usize,
        bodies: Vec<Body>,
        obstacles: Vec<Obstacle>,
        allowed: Vec<(String, String)>,
    ) -> CollisionWorld {
        let mut world = CollisionWorld {
            chain,
            joint_links,
            tool_link,
            bodies,
            obstacles,
            allowed,
            pairs: PairLists::default(),
        };
        world.rebuild_pairs();
        world
    }

    fn is_allowed(&self, a: &str, b: &str) -> bool {
        self.allowed
            .iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
    }

    fn rebuild_pairs(&mut self) {
        let mut pairs = PairLists::default();
        for (i, b) in self.bodies.iter().enumerate() {
            for (j, o) in self.obstacles.iter().enumerate() {
                if !self.is_allowed(&b.group, &o.name) {
                    pairs.body_obstacle.push((i as u16, j as u16));
                }
            }
        }
        // Arm links are adjacent when no other link with a body lies between them on the chain.
        let mut body_links: Vec<usize> = self.bodies.iter().map(|b| b.link).collect();
        body_links.sort_unstable();
        body_links.dedup();
        let rank = |link: usize| body_links.iter().position(|&l| l == link).unwrap_or(0);
        for i in 0..self.bodies.len() {
            for j in 0..self.bodies.len() {
                let (a, b) = (&self.bodies[i], &self.bodies[j]);
                if a.link >= b.link || rank(b.link) == rank(a.link) + 1 {
                    continue;
                }
                if !self.is_allowed(&a.group, &b.group) {
                    pairs.body_body.push((i as u16, j as u16));
                }
            }
        }
        self.pairs = pairs;
    }

    /// The arm's kinematic chain.
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }
    /// Every moving solid.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Every obstacle.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }
    /// The (body, obstacle) and (body, body) index pairs a query checks, for exporting the
    /// same problem to another collision library.
    pub fn checked_pairs(&self) -> (&[IndexPair], &[IndexPair]) {
        (&self.pairs.body_obstacle, &self.pairs.body_body)
    }

    /// `T_base_body` of every body at `q` (f64, from the chain).
    pub fn body_poses(&self, q: &JointVector) -> Vec<Isometry3<f64>> {
        let mut frames = [Isometry3::identity(); MAX_LINKS];
        let n = self.chain.link_names().len().min(MAX_LINKS);
        self.chain.fk_links(q, &mut frames[..n]);
        self.bodies.iter().map(|b| frames[b.link]).collect()
    }

    /// How many (body, obstacle) and (body, body) pairs a query checks.
    pub fn pair_counts(&self) -> (usize, usize) {
        (self.pairs.body_obstacle.len(), self.pairs.body_body.len())
    }

    /// Allows two groups (link names, `gripper`, `camera`, `part`, obstacle names) to touch.
    pub fn allow(&mut self, a: &str, b: &str) {
        self.allowed.push((a.to_string(), b.to_string()));
        self.rebuild_pairs();
    }

    /// Replaces every body of `group` (e.g. the gripper at another opening, or the carried
    /// part) with `bodies`; an empty list removes the group.
    pub fn replace_bodies(&mut self, group: &str, bodies: Vec<Body>) {
        self.bodies.retain(|b| b.group != group);
        self.bodies.extend(bodies);
        self.rebuild_pairs();
    }

    /// Replaces every obstacle whose name starts with `prefix` (e.g. `part_` for the parts on
    /// the table) with `obstacles`.
    pub fn replace_obstacles(&mut self, prefix: &str, obstacles: Vec<Obstacle>) {
        self.obstacles.retain(|o| !o.name.starts_with(prefix));
        self.obstacles.extend(obstacles);
        self.rebuild_pairs();
    }

    /// Bounds, per joint, of how far any point of a body fixed to `link` at most `radius_m`
    /// from the link origin moves per radian. Distances between consecutive link origins do
    /// not depend on the joints, so their sum bounds the lever arm (triangle inequality).
    pub fn reach_for(
        chain: &SerialChain,
        joint_links: &[usize; 6],
        link: usize,
        radius_m: f32,
    ) -> [f32; 6] {
        let mut frames = [Isometry3::identity(); MAX_LINKS];
        let n = chain.link_names().len().min(MAX_LINKS);
        chain.fk_links(&[0.0; 6], &mut frames[..n]);
        let mut reach = [0.0f32; 6];
        for (j, &jl) in joint_links.iter().enumerate() {
            if jl > link {
                continue;
            }
            let lever: f64 = (jl..link)
                .map(|k| (frames[k + 1].translation.vector - frames[k].translation.vector).norm())
                .sum();
            reach[j] = lever as f32 + radius_m;
        }
        reach
    }

    fn pose_bodies(&self, q: &JointVector) -> Posed {
        let mut frames = [Isometry3::identity(); MAX_LINKS];
        let n = self.chain.link_names().len().min(MAX_LINKS);
        self.chain.fk_links(q, &mut frames[..n]);
        let mut link_pose: [Option<Pose>; MAX_LINKS] = [None; MAX_LINKS];
        let mut posed = Posed {
            poses: [Pose::IDENTITY; MAX_BODIES],
            boxes: [Aabb {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
            }; MAX_BODIES],
            obbs: [Obb {
                centre: Vec3::ZERO,
                axes: parry3d::glamx::Mat3::IDENTITY,
                half: Vec3::ZERO,
            }; MAX_BODIES],
        };
        for (i, b) in self.bodies.iter().enumerate().take(MAX_BODIES) {
            let pose = *link_pose[b.link].get_or_insert_with(|| pose_from_iso(&frames[b.link]));
            posed.poses[i] = pose;
            posed.boxes[i] = Aabb::of_box(&pose, &b.local_box);
            posed.obbs[i] = Obb::of_box(&pose, &b.local_box);
        }
        posed
    }

    /// The first pair of solids closer than `margin_m` at configuration `q`, or `None` when
    /// the configuration is free. Non-finite joints count as a collision with `invalid`.
    pub fn first_collision(&self, q: &JointVector, margin_m: f64) -> Option<CollisionPair> {
        if q.iter().any(|v| !v.is_finite()) {
            return Some(CollisionPair {
                a: "robot".into(),
                b: "invalid joint values".into(),
            });
        }
        let margin = margin_m as f32;
        let posed = self.pose_bodies(q);
        for &(b, o) in &self.pairs.body_obstacle {
            let (b, o) = (b as usize, o as usize);
            let obstacle = &self.obstacles[o];
            if posed.lower_bound_obstacle(b, obstacle) > margin {
                continue;
            }
            let body = &self.bodies[b];
            if within(
                &posed.poses[b],
                body.shape.support_map(),
                &obstacle.pose,
                obstacle.shape.support_map(),
                margin,
            ) {
                return Some(CollisionPair {
                    a: body.name.clone(),
                    b: obstacle.name.clone(),
                });
            }
        }
        for &(a, b) in &self.pairs.body_body {
            let (a, b) = (a as usize, b as usize);
            if posed.lower_bound_bodies(a, b) > margin {
                continue;
            }
            let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
            if within(
                &posed.poses[a],
                ba.shape.support_map(),
                &posed.poses[b],
                bb.shape.support_map(),
                margin,
            ) {
                return Some(CollisionPair {
                    a: ba.name.clone(),
                    b: bb.name.clone(),
                });
            }
        }
        None
    }

    /// The (body, body) pairs, by index into [`Self::bodies`], closer than `margin_m` at `q`
    /// (used to find structurally adjacent solids).
    pub fn close_body_pairs(&self, q: &JointVector, margin_m: f64) -> Vec<(usize, usize)> {
        let margin = margin_m as f32;
        let posed = self.pose_bodies(q);
        self.pairs
            .body_body
            .iter()
            .map(|&(a, b)| (a as usize, b as usize))
            .filter(|&(a, b)| {
                posed.lower_bound_bodies(a, b) <= margin
                    && within(
                        &posed.poses[a],
                        self.bodies[a].shape.support_map(),
                        &posed.poses[b],
                        self.bodies[b].shape.support_map(),
                        margin,
                    )
            })
            .collect()
    }

    /// The first obstacle closer than `margin_m` to the tool solids (gripper, camera, carried
    /// part) with the flange at `t_base_tool` and no arm: the paper's grasp analysis (6.2).
    pub fn first_tool_collision(
        &self,
        t_base_tool: &Isometry3<f64>,
        margin_m: f64,
    ) -> Option<CollisionPair> {
        let margin = margin_m as f32;
        let pose = pose_from_iso(t_base_tool);
        for body in self.bodies.iter().filter(|b| b.link == self.tool_link) {
            let aabb = Aabb::of_box(&pose, &body.local_box);
            for obstacle in &self.obstacles {
                if self.is_allowed(&body.group, &obstacle.name)
                    || aabb.distance(&obstacle.aabb) > margin
                {
                    continue;
                }
                if within(
                    &pose,
                    body.shape.support_map(),
                    &obstacle.pose,
                    obstacle.shape.support_map(),
                    margin,
                ) {
                    return Some(CollisionPair {
                        a: body.name.clone(),
                        b: obstacle.name.clone(),
                    });
                }
            }
        }
        None
    }

    /// Whether `q` keeps `margin_m` from everything.
    pub fn is_free(&self, q: &JointVector, margin_m: f64) -> bool {
        self.first_collision(q, margin_m).is_none()
    }

    /// The smallest distance between the robot and anything it may not touch, at `q`.
    pub fn clearance(&self, q: &JointVector) -> Clearance {
        let posed = self.pose_bodies(q);
        let mut best = Clearance {
            distance_m: f64::INFINITY,
            pair: None,
        };
        let consider = |d: f32, a: &str, b: &str, best: &mut Clearance| {
            if f64::from(d) < best.distance_m {
                best.distance_m = f64::from(d);
                best.pair = Some(CollisionPair {
                    a: a.to_string(),
                    b: b.to_string(),
                });
            }
        };
        for &(b, o) in &self.pairs.body_obstacle {
            let (b, o) = (b as usize, o as usize);
            let obstacle = &self.obstacles[o];
            if f64::from(posed.lower_bound_obstacle(b, obstacle)) >= best.distance_m {
                continue;
            }
            let body = &self.bodies[b];
            let d = distance(
                &posed.poses[b],
                body.shape.support_map(),
                &obstacle.pose,
                obstacle.shape.support_map(),
            );
            consider(d, &body.name, &obstacle.name, &mut best);
        }
        for &(a, b) in &self.pairs.body_body {
            let (a, b) = (a as usize, b as usize);
            if f64::from(posed.lower_bound_bodies(a, b)) >= best.distance_m {
                continue;
            }
            let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
            let d = distance(
                &posed.poses[a],
                ba.shape.support_map(),
                &posed.poses[b],
                bb.shape.support_map(),
            );
            consider(d, &ba.name, &bb.name, &mut best);
        }
        best
    }

    /// Checks the straight joint-space motion `q0 -> q1` by conservative advancement: each
    /// pair of solids is re-examined only when the bound on how far its points can have moved
    /// since its last examination reaches its distance then, minus half the margin. So every
    /// pose the motion passes through keeps at least `margin_m / 2` from everything, and every
    /// examined pose keeps `margin_m`; no obstacle, however thin, can be tunnelled through.
    pub fn check_motion(&self, q0: &JointVector, q1: &JointVector, margin_m: f64) -> MotionCheck {
        if q0.iter().chain(q1.iter()).any(|v| !v.is_finite()) {
            return MotionCheck::Collides {
                t: 0.0,
                pair: CollisionPair {
                    a: "robot".into(),
                    b: "invalid joint values".into(),
                },
                evaluations: 0,
            };
        }
        let margin = margin_m as f32;
        let keep = margin * 0.5;
        let dq: [f32; 6] = std::array::from_fn(|j| (q1[j] - q0[j]).abs() as f32);
        // Per body: bound on how far its points move over the whole motion (t from 0 to 1).
        let sweep: Vec<f32> = self
            .bodies
            .iter()
            .map(|b| (0..6).map(|j| b.reach_m_per_rad[j] * dq[j]).sum())
            .collect();
        let relative_sweep = |a: &Body, b: &Body| -> f32 {
            (0..6)
                .filter(|&j| self.joint_links[j] > a.link && self.joint_links[j] <= b.link)
                .map(|j| b.reach_m_per_rad[j] * dq[j])
                .sum()
        };
        let pair_sweep: Vec<f32> = self
            .pairs
            .body_body
            .iter()
            .map(|&(a, b)| relative_sweep(&self.bodies[a as usize], &self.bodies[b as usize]))
            .collect();

        let n_bo = self.pairs.body_obstacle.len();
        let mut due = vec![0.0f32; n_bo + self.pairs.body_body.len()];
        let mut t = 0.0f32;
        // Pairs due within `horizon` are examined together with the one that is due now:
        // early examination is always safe and saves evaluating the arm at many close times.
        let mut horizon = 0.0f32;
        let mut evaluations = 0u32;
        loop {
            evaluations += 1;
            if evaluations > MAX_MOTION_EVALUATIONS {
                return MotionCheck::Undecided {
                    t: f64::from(t),
                    evaluations,
                };
            }
            let q: JointVector = std::array::from_fn(|j| q0[j] + (q1[j] - q0[j]) * f64::from(t));
            let posed = self.pose_bodies(&q);
            for (p, next) in due.iter_mut().enumerate() {
                if *next > horizon {
                    continue;
                }
                let (d_lower, sweep_p, a_name, b_name, exact) = if p < n_bo {
                    let (b, o) = self.pairs.body_obstacle[p];
                    let (b, o) = (b as usize, o as usize);
                    let (body, obstacle) = (&self.bodies[b], &self.obstacles[o]);
                    let box_d = posed.lower_bound_obstacle(b, obstacle);
                    let exact = || {
                        distance(
                            &posed.poses[b],
                            body.shape.support_map(),
                            &obstacle.pose,
                            obstacle.shape.support_map(),
                        )
                    };
                    let cheap = cheap_enough(box_d, margin, keep, sweep[b]);
                    let d = if cheap { box_d } else { exact() };
                    (d, sweep[b], &body.name, &obstacle.name, !cheap)
                } else {
                    let (a, b) = self.pairs.body_body[p - n_bo];
                    let (a, b) = (a as usize, b as usize);
                    let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
                    let box_d = posed.lower_bound_bodies(a, b);
                    let exact = || {
                        distance(
                            &posed.poses[a],
                            ba.shape.support_map(),
                            &posed.poses[b],
                            bb.shape.support_map(),
                        )
                    };
                    let cheap = cheap_enough(box_d, margin, keep, pair_sweep[p - n_bo]);
                    let d = if cheap { box_d } else { exact() };
                    (d, pair_sweep[p - n_bo], &ba.name, &bb.name, !cheap)
                };
                if exact && d_lower < margin {
                    return MotionCheck::Collides {
                        t: f64::from(t),
                        pair: CollisionPair {
                            a: a_name.clone(),
                            b: b_name.clone(),
                        },
                        evaluations,
                    };
                }
                *next = if sweep_p <= 0.0 {
                    f32::INFINITY
                } else {
                    let advance = d_lower - keep;
                    if advance < MIN_ADVANCE_M {
                        return MotionCheck::Undecided {
                            t: f64::from(t),
                            evaluations,
                        };
                    }
                    t + advance / sweep_p
                };
            }
            if t >= 1.0 {
                return MotionCheck::Free { evaluations };
            }
            let next_t = due.iter().copied().fold(f32::INFINITY, f32::min);
            if next_t > 1.0 {
                return MotionCheck::Free { evaluations };
            }
            horizon = next_t + 0.5 * (next_t - t);
            t = next_t;
        }
    }
}

/// Whether a box lower bound `box_d` is good enough to step on: it must clear the margin,
/// and the step it allows must be worth it (at least [`CHEAP_STEP`] of the motion), or the
/// exact distance, which is larger, saves more evaluations than it costs.
fn cheap_enough(box_d: f32, margin: f32, keep: f32, sweep: f32) -> bool {
    box_d >= margin && box_d - keep >= CHEAP_STEP * sweep
}

fn gjk_start(pos12: &Pose, g1: &dyn SupportMap, g2: &dyn SupportMap) -> VoronoiSimplex {
    let mut simplex = VoronoiSimplex::new();
    let dir = (-pos12.translation).try_normalize().unwrap_or(Vec3::X);
    simplex.reset(CsoPoint::from_shapes(pos12, g1, g2, dir));
    simplex
}

/// Whether two convex solids are closer than `margin` (touching and overlapping included).
///
/// GJK without exact distances stops as soon as it can tell; its `Proximity` answer means
/// "separate, distance not proven beyond `margin`" (it is also given when GJK converges on a
/// distance a little above `margin`), so that case is settled with the exact distance.
pub fn within(
    pos1: &Pose,
    g1: &dyn SupportMap,
    pos2: &Pose,
    g2: &dyn SupportMap,
    margin: f32,
) -> bool {
    let pos12 = pos1.inverse() * *pos2;
    let mut simplex = gjk_start(&pos12, g1, g2);
    match gjk::closest_points(&pos12, g1, g2, margin, false, &mut simplex) {
        GJKResult::NoIntersection(_) => false,
        GJKResult::Intersection => true,
        GJKResult::Proximity(_) | GJKResult::ClosestPoints(..) => {
            distance(pos1, g1, pos2, g2) < margin
        }
    }
}

/// The distance between two convex solids (0 when they touch or overlap).
pub fn distance(pos1: &Pose, g1: &dyn SupportMap, pos2: &Pose, g2: &dyn SupportMap) -> f32 {
    let pos12 = pos1.inverse() * *pos2;
    let mut simplex = gjk_start(&pos12, g1, g2);
    match gjk::closest_points(&pos12, g1, g2, 1.0e3, true, &mut simplex) {
        GJKResult::ClosestPoints(p1, p2, _) => (p2 - p1).length(),
        GJKResult::Intersection => 0.0,
        GJKResult::Proximity(_) | GJKResult::NoIntersection(_) => 1.0e3,
    }
}
