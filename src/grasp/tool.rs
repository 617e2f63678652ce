//! The tool alone, without the arm (paper 5.3 and 6.2): the solids fixed to the flange
//! (gripper at an opening, camera, a carried part) against obstacles, at a pose or swept
//! along a straight translation, and against the relaxed model of the light table, an
//! infinite plane.
//!
//! A straight translation is checked exactly: a convex solid translated along a segment
//! sweeps the Minkowski sum of the solid and the segment, itself convex, whose support point
//! in a direction `d` is the solid's plus the shift when the shift points along `d`. One GJK
//! query on that support map decides the whole transition: no sampling, nothing tunnelled
//! through, and no hull to build.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::glamx::DVec3;
use parry3d_f64::shape::SupportMap;

use crate::cell::collision::within;
use crate::cell::shape::{Aabb, LocalBox, pose_from_iso};
use crate::cell::tool_bodies::{CAMERA, GRIPPER, PART};
use crate::cell::{CollisionPair, CollisionWorld, ConvexShape, Obstacle};

/// One solid fixed to the flange, in the `tool0` frame.
#[derive(Debug, Clone)]
struct ToolSolid {
    name: String,
    group: String,
    shape: Arc<ConvexShape>,
    vertices: Vec<Point3<f64>>,
}

/// The solids a collision world fixes to the flange (groups `gripper`, `camera`, `part`).
#[derive(Debug, Clone)]
pub struct ToolSolids {
    solids: Vec<ToolSolid>,
}

impl ToolSolids {
    /// The tool solids of `world` (the gripper at the world's opening, the camera, the carried
    /// part if there is one).
    pub fn of_world(world: &CollisionWorld) -> ToolSolids {
        let solids = world
            .bodies()
            .iter()
            .filter(|b| [GRIPPER, CAMERA, PART].contains(&b.group.as_str()))
            .map(|b| ToolSolid {
                name: b.name.clone(),
                group: b.group.clone(),
                shape: b.shape.clone(),
                vertices: b
                    .shape
                    .vertices()
                    .iter()
                    .map(|v| Point3::new(v.x, v.y, v.z))
                    .collect(),
            })
            .collect();
        ToolSolids { solids }
    }

    /// Only the solids of `group` (e.g. the gripper without the camera).
    pub fn only(&self, group: &str) -> ToolSolids {
        ToolSolids {
            solids: self
                .solids
                .iter()
                .filter(|s| s.group == group)
                .cloned()
                .collect(),
        }
    }

    /// The number of solids.
    pub fn len(&self) -> usize {
        self.solids.len()
    }

    /// Whether there are no solids.
    pub fn is_empty(&self) -> bool {
        self.solids.is_empty()
    }

    /// The lowest height of any tool point above the plane `z = 0` of `t_base_plane`, with
    /// the flange at `t_base_tool0`, metres (negative: below it). Exact: a convex solid's
    /// lowest point is one of its vertices. Over a straight translation the height changes
    /// linearly, so the lowest over the whole transition is at one of its ends.
    pub fn height_above(
        &self,
        t_base_tool0: &Isometry3<f64>,
        t_base_plane: &Isometry3<f64>,
    ) -> (f64, Option<String>) {
        let t_plane_tool0 = t_base_plane.inverse() * t_base_tool0;
        let mut lowest = (f64::INFINITY, None);
        for s in &self.solids {
            for v in &s.vertices {
                let z = (t_plane_tool0 * v).z;
                if z < lowest.0 {
                    lowest = (z, Some(s.name.clone()));
                }
            }
        }
        lowest
    }

    /// The first obstacle closer than `margin_m` to the tool while the flange moves in a
    /// straight line from `t_base_tool0` by `shift_base_m` (base frame, orientation kept);
    /// a zero shift checks the pose alone. Pairs for which `skip(group, obstacle name)` holds
    /// are not checked.
    pub fn first_collision_along(
        &self,
        t_base_tool0: &Isometry3<f64>,
        shift_base_m: &Vector3<f64>,
        obstacles: &[Obstacle],
        margin_m: f64,
        skip: &dyn Fn(&str, &str) -> bool,
    ) -> Option<CollisionPair> {
        let pose = pose_from_iso(t_base_tool0);
        let shift = t_base_tool0.rotation.inverse() * shift_base_m;
        let shift_tool0 = DVec3::new(shift.x, shift.y, shift.z);
        for s in &self.solids {
            let swept = Swept {
                solid: s.shape.support_map(),
                shift: shift_tool0,
            };
            let aabb = Aabb::of_box(&pose, &swept.local_box(&s.shape.local_box()));
            for o in obstacles {
                if skip(&s.group, &o.name) || aabb.distance(&o.aabb) > margin_m {
                    continue;
                }
                if within(&pose, &swept, &o.pose, o.shape.support_map(), margin_m) {
                    return Some(CollisionPair {
                        a: s.name.clone(),
                        b: o.name.clone(),
                    });
                }
            }
        }
        None
    }
}

/// A convex solid swept along the segment from its place to `shift` (its own frame).
struct Swept<'a> {
    solid: &'a dyn SupportMap,
    shift: DVec3,
}

impl Swept<'_> {
    /// The box around the swept solid, from the box around the solid.
    fn local_box(&self, solid: &LocalBox) -> LocalBox {
        LocalBox {
            centre: solid.centre + self.shift * 0.5,
            half: solid.half + self.shift.abs() * 0.5,
        }
    }
}

impl SupportMap for Swept<'_> {
    fn local_support_point(&self, dir: DVec3) -> DVec3 {
        let p = self.solid.local_support_point(dir);
        if dir.dot(self.shift) > 0.0 {
            p + self.shift
        } else {
            p
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_swept_support_is_the_support_of_the_hull_of_both_ends() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let pts: Vec<Point3<f64>> = (0..40)
            .map(|_| {
                Point3::new(
                    rng.random_range(-0.02..0.02),
                    rng.random_range(-0.01..0.01),
                    rng.random_range(-0.03..0.03),
                )
            })
            .collect();
        let shape = ConvexShape::hull(&pts).unwrap();
        for _ in 0..200 {
            let shift = DVec3::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.05..0.05),
            );
            let swept = Swept {
                solid: shape.support_map(),
                shift,
            };
            let dir = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            // brute force over the points at both ends of the sweep
            let best = pts
                .iter()
                .map(|p| DVec3::new(p.x, p.y, p.z))
                .flat_map(|p| [p, p + shift])
                .map(|p| p.dot(dir))
                .fold(f64::NEG_INFINITY, f64::max);
            let got = swept.local_support_point(dir).dot(dir);
            assert!((got - best).abs() < 1e-12, "{got} vs {best}");
        }
    }
}
