//! Queries at one configuration: free with a margin? how much clearance? the tool alone?

use nalgebra::Isometry3;

use super::{Clearance, CollisionPair, CollisionWorld};
use crate::cell::shape::{Aabb, pose_from_iso};
use crate::kinematics::JointVector;

impl CollisionWorld {
    /// The first pair of solids closer than `margin_m` at configuration `q`, or `None` when
    /// the configuration is free. Non-finite joints count as a collision with `invalid`.
    pub fn first_collision(&self, q: &JointVector, margin_m: f64) -> Option<CollisionPair> {
        if q.iter().any(|v| !v.is_finite()) {
            return Some(CollisionPair {
                a: "robot".into(),
                b: "invalid joint values".into(),
            });
        }
        let margin = margin_m;
        let posed = self.pose_bodies(q);
        (0..self.pair_total())
            .filter(|&p| !self.pair_separated_by(&posed, p, margin))
            .map(|p| self.pair_view(&posed, p))
            .find(|pair| pair.within(margin))
            .map(|pair| pair.names())
    }

    /// Whether `q` keeps `margin_m` from everything.
    pub fn is_free(&self, q: &JointVector, margin_m: f64) -> bool {
        self.first_collision(q, margin_m).is_none()
    }

    /// The (body, body) pairs, by index into [`Self::bodies`], closer than `margin_m` at `q`
    /// (used to find structurally adjacent solids).
    pub fn close_body_pairs(&self, q: &JointVector, margin_m: f64) -> Vec<(usize, usize)> {
        let margin = margin_m;
        let posed = self.pose_bodies(q);
        let n_bo = self.pairs.body_obstacle.len();
        self.pairs
            .body_body
            .iter()
            .enumerate()
            .filter(|(i, _)| {
                !self.pair_separated_by(&posed, n_bo + i, margin)
                    && self.pair_view(&posed, n_bo + i).within(margin)
            })
            .map(|(_, &(a, b))| (usize::from(a), usize::from(b)))
            .collect()
    }

    /// The smallest distance between the robot and anything it may not touch, at `q`.
    pub fn clearance(&self, q: &JointVector) -> Clearance {
        let posed = self.pose_bodies(q);
        let mut best = Clearance {
            distance_m: f64::INFINITY,
            pair: None,
        };
        for p in 0..self.pair_total() {
            let pair = self.pair_view(&posed, p);
            if (pair.lower_bound()) >= best.distance_m {
                continue;
            }
            let d = pair.distance();
            if d < best.distance_m {
                best = Clearance {
                    distance_m: d,
                    pair: Some(pair.names()),
                };
            }
        }
        best
    }

    /// The first obstacle closer than `margin_m` to the tool solids (gripper, camera, carried
    /// part) with the flange at `t_base_tool` and no arm: the paper's grasp analysis (6.2).
    pub fn first_tool_collision(
        &self,
        t_base_tool: &Isometry3<f64>,
        margin_m: f64,
    ) -> Option<CollisionPair> {
        let margin = margin_m;
        let pose = pose_from_iso(t_base_tool);
        for body in self.bodies.iter().filter(|b| b.link == self.tool_link) {
            let aabb = Aabb::of_box(&pose, &body.local_box);
            for obstacle in &self.obstacles {
                if self.is_allowed(&body.group, &obstacle.name)
                    || aabb.distance(&obstacle.aabb) > margin
                {
                    continue;
                }
                if super::within(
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
}
