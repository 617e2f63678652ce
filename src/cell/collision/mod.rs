//! The collision world: the arm's links and the tool (gripper, camera, carried part) as
//! convex solids that move with the joints, against the static cell and the parts lying on
//! the table, with a safety distance.
//!
//! Queries ([`query`]): is a configuration free with a margin, its clearance, the tool alone
//! at a pose. Motions ([`motion`]): is a straight joint-space motion free. Each pair of solids
//! is first culled by cheap bounding-box bounds ([`posed`]), then decided by GJK ([`gjk`]).

mod gjk;
mod joint_map;
mod motion;
mod posed;
mod query;
mod sweep;

use std::sync::{Arc, OnceLock};

use nalgebra::Isometry3;
use parry3d_f64::glamx::DVec3;
use parry3d_f64::math::Pose;

use super::CellError;
use super::shape::{Aabb, ConvexShape, LocalBox, Obb, pose_from_iso};
use crate::kinematics::{JointVector, SerialChain};

pub use gjk::{distance, within};

/// Most links a chain may have (URDF links root..tip, fixed ones included).
pub const MAX_LINKS: usize = 32;
/// Most moving bodies (arm links plus tool solids).
pub const MAX_BODIES: usize = 32;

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
    /// metres/rad (0 for joints after the body's link), whatever the configuration.
    pub reach_m_per_rad: [f64; 6],
    /// A sphere around the body, in the link's frame: with the joint axes at a configuration
    /// it gives the lever arms there, far tighter than `reach_m_per_rad`.
    pub sphere_centre: DVec3,
    pub sphere_radius_m: f64,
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

/// What changes a checked pair's distance during a motion: one body, moved by some joints
/// relative to the pair's other member (every joint up to its link when the other member is
/// an obstacle, the joints between the two links when it is a body of the arm).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Mover {
    body: u16,
    /// Bit `j` set: joint `j` moves `body` relative to the other member.
    joints: u8,
}

/// Which pairs of solids are checked: built once from the bodies, obstacles and allow-list.
#[derive(Debug, Clone, Default)]
struct PairLists {
    /// (body, obstacle)
    body_obstacle: Vec<IndexPair>,
    /// (proximal body, distal body) on different links
    body_body: Vec<IndexPair>,
    /// The distinct movers of all pairs: motion bounds are computed once per mover, not per
    /// pair (19 bodies make 376 pairs but some 60 movers).
    movers: Vec<Mover>,
    /// Per pair number (body-obstacle first), its index in `movers`.
    pair_mover: Vec<u16>,
    /// Per pair number, its distance maps over one joint, built the first time a motion check
    /// finds the pair close.
    maps: Vec<MapSlot>,
}

/// The distance maps of one pair, kept with the solids they were built for so that
/// rebuilding the pair lists (another gripper opening, another carried part) keeps the maps of
/// the pairs that did not change.
#[derive(Debug, Clone)]
struct MapSlot {
    solids: [Arc<ConvexShape>; 2],
    /// The members' links (`usize::MAX` for an obstacle).
    links: [usize; 2],
    maps: Arc<OnceLock<Vec<joint_map::JointMap>>>,
}

/// The world the robot moves in. Cloning is cheap (the solids are shared).
#[derive(Debug, Clone)]
pub struct CollisionWorld {
    chain: Arc<SerialChain>,
    /// For each joint, the chain index of the link it moves (its child).
    joint_links: [usize; 6],
    /// Chain index of the flange link that carries the tool solids.
    tool_link: usize,
    /// Each joint's axis as a line in its child link's frame: (link, point, direction).
    joint_axes: [(usize, DVec3, DVec3); 6],
    bodies: Vec<Body>,
    obstacles: Vec<Obstacle>,
    /// Group pairs never checked (both orders stored).
    allowed: Vec<(String, String)>,
    /// Whether pairs of moving bodies (self-collision) are checked.
    self_pairs: bool,
    pairs: PairLists,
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
    ) -> Result<CollisionWorld, CellError> {
        check_body_count(bodies.len())?;
        let joint_axes = std::array::from_fn(|j| {
            let (link, point, dir) = chain.joint_axis_in_child(j);
            (
                link,
                DVec3::new(point.x, point.y, point.z),
                DVec3::new(dir.x, dir.y, dir.z),
            )
        });
        let mut world = CollisionWorld {
            chain,
            joint_links,
            tool_link,
            joint_axes,
            bodies,
            obstacles,
            allowed,
            self_pairs: true,
            pairs: PairLists::default(),
        };
        world.rebuild_pairs();
        Ok(world)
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
        let n_self = if self.self_pairs {
            self.bodies.len()
        } else {
            0
        };
        for i in 0..n_self {
            for j in 0..n_self {
                let (a, b) = (&self.bodies[i], &self.bodies[j]);
                if a.link >= b.link || rank(b.link) == rank(a.link) + 1 {
                    continue;
                }
                if !self.is_allowed(&a.group, &b.group) {
                    pairs.body_body.push((i as u16, j as u16));
                }
            }
        }
        let solids = |p: usize| -> ([Arc<ConvexShape>; 2], [usize; 2]) {
            match p.checked_sub(pairs.body_obstacle.len()) {
                None => {
                    let (b, o) = pairs.body_obstacle[p];
                    let (b, o) = (
                        &self.bodies[usize::from(b)],
                        &self.obstacles[usize::from(o)],
                    );
                    ([o.shape.clone(), b.shape.clone()], [usize::MAX, b.link])
                }
                Some(i) => {
                    let (a, b) = pairs.body_body[i];
                    let (a, b) = (&self.bodies[usize::from(a)], &self.bodies[usize::from(b)]);
                    ([a.shape.clone(), b.shape.clone()], [a.link, b.link])
                }
            }
        };
        for p in 0..pairs.body_obstacle.len() + pairs.body_body.len() {
            let (solids, links) = solids(p);
            let same = |m: &&MapSlot| {
                Arc::ptr_eq(&m.solids[0], &solids[0])
                    && Arc::ptr_eq(&m.solids[1], &solids[1])
                    && m.links == links
            };
            let maps = match self.pairs.maps.iter().find(same) {
                Some(m) => m.maps.clone(),
                None => Arc::new(OnceLock::new()),
            };
            pairs.maps.push(MapSlot {
                solids,
                links,
                maps,
            });
        }
        let joints_to = |link: usize, after: Option<usize>| -> u8 {
            (0..6)
                .filter(|&j| {
                    self.joint_links[j] <= link && after.is_none_or(|a| self.joint_links[j] > a)
                })
                .fold(0u8, |m, j| m | (1 << j))
        };
        let to_obstacles = pairs.body_obstacle.iter().map(|&(b, _)| Mover {
            body: b,
            joints: joints_to(self.bodies[usize::from(b)].link, None),
        });
        let between = pairs.body_body.iter().map(|&(a, b)| Mover {
            body: b,
            joints: joints_to(
                self.bodies[usize::from(b)].link,
                Some(self.bodies[usize::from(a)].link),
            ),
        });
        for mover in to_obstacles.chain(between).collect::<Vec<_>>() {
            let index = match pairs.movers.iter().position(|m| *m == mover) {
                Some(i) => i,
                None => {
                    pairs.movers.push(mover);
                    pairs.movers.len() - 1
                }
            };
            pairs.pair_mover.push(index as u16);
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
    ///
    /// # Errors
    /// When the world would hold more than [`MAX_BODIES`] bodies (nothing is changed then).
    pub fn replace_bodies(&mut self, group: &str, bodies: Vec<Body>) -> Result<(), CellError> {
        let kept = self.bodies.iter().filter(|b| b.group != group).count();
        check_body_count(kept + bodies.len())?;
        self.bodies.retain(|b| b.group != group);
        self.bodies.extend(bodies);
        self.rebuild_pairs();
        Ok(())
    }

    /// The same moving bodies against only the obstacles whose names start with `prefix`, with
    /// no self-collision pairs: for re-checking, against objects added since, a motion already
    /// known to be free in the world without them.
    pub fn only_obstacles(&self, prefix: &str) -> CollisionWorld {
        let mut w = self.clone();
        w.obstacles.retain(|o| o.name.starts_with(prefix));
        w.self_pairs = false;
        w.rebuild_pairs();
        w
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
        radius_m: f64,
    ) -> [f64; 6] {
        let mut frames = [Isometry3::identity(); MAX_LINKS];
        let n = chain.link_names().len().min(MAX_LINKS);
        chain.fk_links(&[0.0; 6], &mut frames[..n]);
        let mut reach = [0.0f64; 6];
        for (j, &jl) in joint_links.iter().enumerate() {
            if jl > link {
                continue;
            }
            let lever: f64 = (jl..link)
                .map(|k| (frames[k + 1].translation.vector - frames[k].translation.vector).norm())
                .sum();
            reach[j] = lever + radius_m;
        }
        reach
    }
}

fn check_body_count(n: usize) -> Result<(), CellError> {
    if n > MAX_BODIES {
        Err(CellError::invalid(
            "collision world",
            format!("{n} moving solids, at most {MAX_BODIES} are supported"),
        ))
    } else {
        Ok(())
    }
}
