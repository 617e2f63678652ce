//! The bodies posed at one configuration, and a uniform view of any checked pair: pairs are
//! numbered body-obstacle first, then body-body, so every query walks one list.

use nalgebra::Isometry3;
use parry3d_f64::glamx::{DMat3, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SupportMap;

use super::{CollisionPair, CollisionWorld, MAX_BODIES, MAX_LINKS};
use crate::cell::shape::{Aabb, Obb, pose_from_iso};
use crate::kinematics::JointVector;

/// Poses of every body for one configuration, with their bounding boxes.
pub(super) struct Posed {
    pub poses: [Pose; MAX_BODIES],
    pub boxes: [Aabb; MAX_BODIES],
    pub obbs: [Obb; MAX_BODIES],
}

/// The two solids of one checked pair at one configuration.
pub(super) struct PairView<'a> {
    pub pose_a: &'a Pose,
    pub shape_a: &'a dyn SupportMap,
    pub name_a: &'a str,
    pub pose_b: &'a Pose,
    pub shape_b: &'a dyn SupportMap,
    pub name_b: &'a str,
    aabb_a: &'a Aabb,
    obb_a: &'a Obb,
    aabb_b: &'a Aabb,
    obb_b: &'a Obb,
}

impl PairView<'_> {
    /// A cheap lower bound on their distance: the gap of their axis-aligned boxes or, when
    /// those overlap, of their oriented boxes (separating axes), metres.
    pub fn lower_bound(&self) -> f64 {
        let d = self.aabb_a.distance(self.aabb_b);
        if d > 0.0 {
            d
        } else {
            self.obb_a.separation(self.obb_b)
        }
    }

    pub fn within(&self, margin: f64) -> bool {
        super::within(self.pose_a, self.shape_a, self.pose_b, self.shape_b, margin)
    }

    pub fn distance(&self) -> f64 {
        super::distance(self.pose_a, self.shape_a, self.pose_b, self.shape_b)
    }

    pub fn names(&self) -> CollisionPair {
        CollisionPair {
            a: self.name_a.to_string(),
            b: self.name_b.to_string(),
        }
    }
}

impl CollisionWorld {
    /// Every body posed at `q` (the world holds at most [`MAX_BODIES`]).
    pub(super) fn pose_bodies(&self, q: &JointVector) -> Posed {
        let mut frames = [Isometry3::identity(); MAX_LINKS];
        let n = self.chain.link_names().len().min(MAX_LINKS);
        self.chain.fk_links(q, &mut frames[..n]);
        let mut link_pose: [Option<Pose>; MAX_LINKS] = [None; MAX_LINKS];
        let empty_box = Aabb {
            min: DVec3::ZERO,
            max: DVec3::ZERO,
        };
        let empty_obb = Obb {
            centre: DVec3::ZERO,
            axes: DMat3::IDENTITY,
            half: DVec3::ZERO,
        };
        let mut posed = Posed {
            poses: [Pose::IDENTITY; MAX_BODIES],
            boxes: [empty_box; MAX_BODIES],
            obbs: [empty_obb; MAX_BODIES],
        };
        for (i, b) in self.bodies.iter().enumerate() {
            let pose = *link_pose[b.link].get_or_insert_with(|| pose_from_iso(&frames[b.link]));
            posed.poses[i] = pose;
            posed.obbs[i] = Obb::of_box(&pose, &b.local_box);
            posed.boxes[i] = Aabb::of_obb(&posed.obbs[i]);
        }
        posed
    }

    /// How many pairs a query checks.
    pub(super) fn pair_total(&self) -> usize {
        self.pairs.body_obstacle.len() + self.pairs.body_body.len()
    }

    /// Whether the bounding boxes of pair number `p` already prove it farther apart than
    /// `margin` (cheaper than building its [`PairView`]).
    pub(super) fn pair_separated_by(&self, posed: &Posed, p: usize, margin: f64) -> bool {
        let n_bo = self.pairs.body_obstacle.len();
        let (aabb_a, obb_a, aabb_b, obb_b) = if p < n_bo {
            let (b, o) = self.pairs.body_obstacle[p];
            let (b, o) = (usize::from(b), usize::from(o));
            let obstacle = &self.obstacles[o];
            (
                &posed.boxes[b],
                &posed.obbs[b],
                &obstacle.aabb,
                &obstacle.obb,
            )
        } else {
            let (a, b) = self.pairs.body_body[p - n_bo];
            let (a, b) = (usize::from(a), usize::from(b));
            (
                &posed.boxes[a],
                &posed.obbs[a],
                &posed.boxes[b],
                &posed.obbs[b],
            )
        };
        aabb_a.distance(aabb_b) > margin || obb_a.separated_by(obb_b, margin)
    }

    /// The names of the solids of pair number `p`.
    pub(super) fn pair_names(&self, p: usize) -> CollisionPair {
        let n_bo = self.pairs.body_obstacle.len();
        let (a, b) = if p < n_bo {
            let (b, o) = self.pairs.body_obstacle[p];
            (
                &self.bodies[usize::from(b)].name,
                &self.obstacles[usize::from(o)].name,
            )
        } else {
            let (a, b) = self.pairs.body_body[p - n_bo];
            (
                &self.bodies[usize::from(a)].name,
                &self.bodies[usize::from(b)].name,
            )
        };
        CollisionPair {
            a: a.clone(),
            b: b.clone(),
        }
    }

    /// Pair number `p` at the configuration `posed` (body-obstacle pairs first).
    pub(super) fn pair_view<'a>(&'a self, posed: &'a Posed, p: usize) -> PairView<'a> {
        let n_bo = self.pairs.body_obstacle.len();
        if p < n_bo {
            let (b, o) = self.pairs.body_obstacle[p];
            let (b, o) = (usize::from(b), usize::from(o));
            let (body, obstacle) = (&self.bodies[b], &self.obstacles[o]);
            PairView {
                pose_a: &posed.poses[b],
                shape_a: body.shape.support_map(),
                name_a: &body.name,
                pose_b: &obstacle.pose,
                shape_b: obstacle.shape.support_map(),
                name_b: &obstacle.name,
                aabb_a: &posed.boxes[b],
                obb_a: &posed.obbs[b],
                aabb_b: &obstacle.aabb,
                obb_b: &obstacle.obb,
            }
        } else {
            let (a, b) = self.pairs.body_body[p - n_bo];
            let (a, b) = (usize::from(a), usize::from(b));
            PairView {
                pose_a: &posed.poses[a],
                shape_a: self.bodies[a].shape.support_map(),
                name_a: &self.bodies[a].name,
                pose_b: &posed.poses[b],
                shape_b: self.bodies[b].shape.support_map(),
                name_b: &self.bodies[b].name,
                aabb_a: &posed.boxes[a],
                obb_a: &posed.obbs[a],
                aabb_b: &posed.boxes[b],
                obb_b: &posed.obbs[b],
            }
        }
    }
}
