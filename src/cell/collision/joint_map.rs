//! Distance maps over one joint, for pairs that stay close whatever the motion (the base and
//! the upper arm's shoulder end, the forearm's wrist end and the second wrist link: 1-2 cm
//! apart in most configurations; the shoulder and the worktable it stands on), so that
//! conservative advancement would take a step every few centimetres of their relative motion.
//! An obstacle counts as a member before every joint.
//!
//! When one joint `k` alone moves body B relative to body A, their distance is a function of
//! `q_k` only. When two joints do, the first one's turning does not change the distance
//! between B and the solid of revolution of A about that joint's axis (A turned by every
//! angle), which holds A; nor does the second one's turning change the distance between A
//! and the solid of revolution of B about the second axis. Either way a lower bound on the
//! distance depends on one joint: it is tabulated once per pair over a full turn, as a lower
//! bound per cell of the joint angle (the distance at the cell centre, minus how far B's
//! points can move in half a cell). A motion then needs no examination of the pair for as
//! long as its joint angle stays in cells whose bound is at least the half margin.

use parry3d_f64::glamx::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SupportMap;

use super::gjk::{Goal, bound_distance};
use super::{Body, CollisionWorld};
use crate::cell::shape::{ConvexShape, pose_from_iso};
use crate::kinematics::JointVector;

/// Cells per full turn of the joint (0.35 degrees each).
const CELLS: usize = 1024;
/// Cells per block of [`JointMap::block_lowest`].
const BLOCK: usize = 32;
/// A cell's bound need be no larger than this: beyond it motions are cheap to check anyway.
const FAR_ENOUGH_M: f64 = 0.3;

/// The convex hull of the solid swept by a convex solid turning about an axis through every
/// angle, in the solid's frame. Its support point in direction `n` is that of the vertex
/// maximising `n_axial h + |n_radial| rho` (axial position `h`, distance `rho` from the axis),
/// turned to face `n`.
pub struct Revolved {
    origin: DVec3,
    axis: DVec3,
    /// (h, rho) of every vertex.
    profile: Vec<(f64, f64)>,
}

impl Revolved {
    /// `shape` turned about the line through `origin` along the unit vector `axis`.
    pub fn new(shape: &ConvexShape, origin: DVec3, axis: DVec3) -> Revolved {
        let mut points: Vec<(f64, f64)> = shape
            .vertices()
            .iter()
            .map(|v| {
                let d = *v - origin;
                let h = d.dot(axis);
                (h, (d - axis * h).length())
            })
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        // Only the upper convex chain of the (h, rho) points can maximise a score with a
        // non-negative rho weight: keep that (a few points instead of hundreds).
        let mut profile: Vec<(f64, f64)> = Vec::with_capacity(points.len());
        for p in points {
            while let [.., a, b] = profile[..] {
                let cross = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
                if cross >= 0.0 {
                    profile.pop();
                } else {
                    break;
                }
            }
            profile.push(p);
        }
        Revolved {
            origin,
            axis,
            profile,
        }
    }
}

impl SupportMap for Revolved {
    fn local_support_point(&self, n: DVec3) -> DVec3 {
        let axial = n.dot(self.axis);
        let radial = n - self.axis * axial;
        let r = radial.length();
        let out = if r > 1e-12 {
            radial / r
        } else {
            self.axis.any_orthonormal_vector()
        };
        let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
        for &(h, rho) in &self.profile {
            let s = axial * h + r * rho;
            if s > best.0 {
                best = (s, h, rho);
            }
        }
        self.origin + self.axis * best.1 + out * best.2
    }
}

/// A lower bound on a pair's distance as a function of one joint.
#[derive(Debug, Clone)]
pub(super) struct JointMap {
    /// The joint whose angle the bound depends on.
    pub joint: usize,
    /// Per cell `i` (angles `-pi + i h .. -pi + (i + 1) h`, `h = 2 pi / CELLS`), metres.
    lower: Vec<f64>,
    /// The smallest bound of each block of [`BLOCK`] cells, to skip good blocks whole.
    block_lowest: Vec<f64>,
    /// The smallest bound of all.
    lowest: f64,
}

impl JointMap {
    /// The bound at joint angle `angle`, metres.
    pub fn lower_at(&self, angle: f64) -> f64 {
        let h = std::f64::consts::TAU / CELLS as f64;
        let m = ((angle + std::f64::consts::PI) / h).floor() as i64;
        self.lower[m.rem_euclid(CELLS as i64) as usize]
    }

    /// The latest time in `[t, 1]` up to which the bound proves at least `keep` while the
    /// joint moves from `from` (t = 0) to `to` (t = 1): `t` itself when the cell at `t` does
    /// not, infinity when every cell to the end does.
    pub fn clear_until(&self, from: f64, to: f64, t: f64, keep: f64) -> f64 {
        // NaN counts as not proven
        if self.lowest >= keep {
            return f64::INFINITY;
        }
        let h = std::f64::consts::TAU / CELLS as f64;
        let index = |unwrapped: i64| unwrapped.rem_euclid(CELLS as i64) as usize;
        let cell_of = |angle: f64| ((angle + std::f64::consts::PI) / h).floor() as i64;
        let good = |m: i64| self.lower[index(m)] >= keep;
        let block_good = |m: i64| self.block_lowest[index(m) / BLOCK] >= keep;
        let m = cell_of(from + (to - from) * t);
        if !good(m) {
            return t;
        }
        let rate = to - from;
        let (end, up) = (cell_of(to), rate > 0.0);
        let mut c = m;
        // some cell is bad, so this ends within a turn
        loop {
            c += if up { 1 } else { -1 };
            if (up && c > end) || (!up && c < end) || rate == 0.0 {
                return f64::INFINITY;
            }
            let i = index(c);
            if up && i % BLOCK == 0 && block_good(c) {
                c += BLOCK as i64 - 1;
            } else if !up && i % BLOCK == BLOCK - 1 && block_good(c) {
                c -= BLOCK as i64 - 1;
            } else if !good(c) {
                // the bad cell's near boundary
                let boundary = -std::f64::consts::PI + h * (c + i64::from(!up)) as f64;
                return ((boundary - from) / rate).max(t);
            }
        }
    }
}

impl CollisionWorld {
    /// The distance maps of pair number `p` (body-obstacle pairs first), built the first time
    /// they are asked for.
    pub(super) fn joint_maps(&self, p: usize) -> &[JointMap] {
        self.pairs.maps[p].maps.get_or_init(|| {
            let n_bo = self.pairs.body_obstacle.len();
            let (a, b) = match p.checked_sub(n_bo) {
                Some(i) => {
                    let (a, b) = self.pairs.body_body[i];
                    (Proximal::Body(usize::from(a)), b)
                }
                None => {
                    let (b, o) = self.pairs.body_obstacle[p];
                    (Proximal::Obstacle(usize::from(o)), b)
                }
            };
            let m = usize::from(self.pairs.pair_mover[p]);
            build_maps(self, a, usize::from(b), self.pairs.movers[m].joints)
        })
    }

    /// The lower bound the distance maps of checked pair number `pair` give on its distance at
    /// `q`, metres; pairs are numbered as [`Self::checked_pairs`] lists them, body-obstacle
    /// pairs first. `None` when the pair has no maps (more than two joints move it, or it
    /// does not exist). Exposed to hold the maps against exact distances.
    pub fn mapped_distance_floor(&self, pair: usize, q: &JointVector) -> Option<f64> {
        if pair >= self.pair_total() {
            return None;
        }
        self.joint_maps(pair)
            .iter()
            .map(|map| map.lower_at(q[map.joint]))
            .reduce(f64::max)
    }
}

/// The first member of a pair: a body of the arm, or an obstacle (the world frame, before
/// every joint).
#[derive(Clone, Copy)]
pub(super) enum Proximal {
    Body(usize),
    Obstacle(usize),
}

impl Proximal {
    fn shape(self, world: &CollisionWorld) -> &ConvexShape {
        match self {
            Proximal::Body(a) => &world.bodies[a].shape,
            Proximal::Obstacle(o) => &world.obstacles[o].shape,
        }
    }

    fn pose(self, world: &CollisionWorld, q: &JointVector) -> Pose {
        match self {
            Proximal::Body(a) => pose_from_iso(&world.chain.fk(q, world.bodies[a].link)),
            Proximal::Obstacle(o) => world.obstacles[o].pose,
        }
    }

    /// The axis of joint `j` (the first joint after this member) in its frame.
    fn axis(self, world: &CollisionWorld, j: usize) -> (DVec3, DVec3) {
        match self {
            Proximal::Body(a) => axis_in_body(world, &world.bodies[a], j),
            Proximal::Obstacle(o) => {
                let (link, point, dir) = world.joint_axes[j];
                let t = world.obstacles[o].pose.inverse()
                    * pose_from_iso(&world.chain.fk(&[0.0; 6], link));
                (t.transform_point(point), t.rotation * dir)
            }
        }
    }
}

/// The maps of the pair of `a` and body `b` moved by the joints in `joints`: one for a single
/// joint, two (A revolved, B revolved) for two, none for more.
pub(super) fn build_maps(
    world: &CollisionWorld,
    a: Proximal,
    b: usize,
    joints: u8,
) -> Vec<JointMap> {
    let list: Vec<usize> = (0..6).filter(|j| joints & (1 << j) != 0).collect();
    match list[..] {
        [k] => vec![build(world, a, b, k, None, None)],
        [first, last] => vec![
            build(world, a, b, last, Some(first), None),
            build(world, a, b, first, None, Some(last)),
        ],
        _ => Vec::new(),
    }
}

/// The axis of joint `j` in the frame of `body` (whose link is rigidly attached to the
/// joint's parent or child), at the zero configuration.
fn axis_in_body(world: &CollisionWorld, body: &Body, j: usize) -> (DVec3, DVec3) {
    let (link, point, dir) = world.joint_axes[j];
    let q = [0.0; 6];
    let t = pose_from_iso(&(world.chain.fk(&q, body.link).inverse() * world.chain.fk(&q, link)));
    (t.transform_point(point), t.rotation * dir)
}

/// The map over joint `k` of `a` (revolved about joint `rev_a` if given) against body `b`
/// (revolved about joint `rev_b` if given).
fn build(
    world: &CollisionWorld,
    a: Proximal,
    b: usize,
    k: usize,
    rev_a: Option<usize>,
    rev_b: Option<usize>,
) -> JointMap {
    let body_b = &world.bodies[b];
    let shape_a: Box<dyn SupportMap> = match rev_a {
        Some(j) => {
            let (origin, axis) = a.axis(world, j);
            Box::new(Revolved::new(a.shape(world), origin, axis))
        }
        None => Box::new(HullRef(a.shape(world))),
    };
    let shape_b: Box<dyn SupportMap> = match rev_b {
        Some(j) => {
            let (origin, axis) = axis_in_body(world, body_b, j);
            Box::new(Revolved::new(&body_b.shape, origin, axis))
        }
        None => Box::new(HullRef(&body_b.shape)),
    };
    // how fast B's points (or those of its solid of revolution) move per radian of joint k:
    // at most their distance from k's axis, bounded through a ball about a point c of B's
    // own revolution axis (the revolved solid keeps its distances from c)
    let (k_origin, k_axis) = axis_in_body(world, body_b, k);
    let (c, radius) = match rev_b {
        Some(j) => {
            let (origin, axis) = axis_in_body(world, body_b, j);
            let c = origin + axis * (body_b.sphere_centre - origin).dot(axis);
            let r = body_b
                .shape
                .vertices()
                .iter()
                .map(|v| (*v - c).length())
                .fold(0.0, f64::max);
            (c, r)
        }
        None => {
            let far = body_b
                .shape
                .vertices()
                .iter()
                .map(|v| line_distance(*v, k_origin, k_axis))
                .fold(0.0, f64::max);
            (k_origin, far)
        }
    };
    let lever = radius + line_distance(c, k_origin, k_axis);
    let h = std::f64::consts::TAU / CELLS as f64;
    let slack = lever * 0.5 * h;
    let mut dir = DVec3::ZERO;
    let lower = (0..CELLS)
        .map(|i| {
            let mut q = [0.0; 6];
            q[k] = -std::f64::consts::PI + (i as f64 + 0.5) * h;
            let pose_a = a.pose(world, &q);
            let pose_b: Pose = pose_from_iso(&world.chain.fk(&q, body_b.link));
            let found = bound_distance(
                &pose_a,
                &*shape_a,
                &pose_b,
                &*shape_b,
                dir,
                Goal {
                    enough: FAR_ENOUGH_M,
                    below: f64::NEG_INFINITY,
                    keep: 0.0,
                    precision: 1e-3,
                },
            );
            dir = found.dir;
            found.lower - slack
        })
        .collect::<Vec<f64>>();
    let block_lowest: Vec<f64> = lower
        .chunks(BLOCK)
        .map(|c| c.iter().copied().fold(f64::INFINITY, f64::min))
        .collect();
    let lowest = block_lowest.iter().copied().fold(f64::INFINITY, f64::min);
    JointMap {
        joint: k,
        lower,
        block_lowest,
        lowest,
    }
}

/// The distance from `p` to the line through `origin` along the unit vector `axis`.
fn line_distance(p: DVec3, origin: DVec3, axis: DVec3) -> f64 {
    let d = p - origin;
    (d - axis * d.dot(axis)).length()
}

/// A body's own solid as a sized support map.
struct HullRef<'a>(&'a ConvexShape);

impl SupportMap for HullRef<'_> {
    fn local_support_point(&self, dir: DVec3) -> DVec3 {
        self.0.support_map().local_support_point(dir)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Point3;
    use parry3d_f64::glamx::DQuat;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn the_revolved_support_bounds_every_turned_vertex_and_is_reached() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let points: Vec<Point3<f64>> = (0..40)
            .map(|_| {
                Point3::new(
                    rng.random_range(0.05..0.3),
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.2..0.2),
                )
            })
            .collect();
        let shape = ConvexShape::hull(&points).unwrap();
        let origin = DVec3::new(0.01, -0.02, 0.03);
        let axis = DVec3::new(0.2, 0.3, 1.0).normalize();
        let revolved = Revolved::new(&shape, origin, axis);
        let vertices = shape.vertices();
        for _ in 0..300 {
            let n = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let support = revolved.local_support_point(n).dot(n);
            // the vertices turned by 720 angles: none beyond the support, the best close to it
            let mut best = f64::NEG_INFINITY;
            for k in 0..720 {
                let turn = DQuat::from_axis_angle(axis, k as f64 * std::f64::consts::TAU / 720.0);
                for v in &vertices {
                    let p = origin + turn * (*v - origin);
                    best = best.max(p.dot(n));
                }
            }
            assert!(best <= support + 1e-12, "{best} > {support}");
            assert!(support - best < 1e-4 * n.length(), "{support} vs {best}");
        }
    }
}
