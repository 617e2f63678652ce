//! Convex collision shapes and the conversion from nalgebra (f64, kinematics) to parry3d's glam
//! types (f64, collision). The conversion happens here and only here.
//!
//! f64 is ample for collision in a cell of a few metres: its resolution there is below 1 um,
//! three orders of magnitude under the 4 mm safety distance.

use nalgebra::{Isometry3, Point3};
use parry3d_f64::glamx::{DMat3, DQuat, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, SupportMap};

use super::hull_support::HullSupport;

/// A convex solid the collision world can test with GJK.
#[derive(Debug, Clone)]
pub enum ConvexShape {
    Cuboid(Cuboid),
    Hull(HullSupport),
}

impl ConvexShape {
    /// A box with the given full size in metres, centred at its frame's origin.
    pub fn cuboid(size_m: [f64; 3]) -> ConvexShape {
        ConvexShape::Cuboid(Cuboid::new(DVec3::new(
            size_m[0] / 2.0,
            size_m[1] / 2.0,
            size_m[2] / 2.0,
        )))
    }

    /// The convex hull of `points` (metres, in the shape's frame); `None` when the points are
    /// fewer than four, flat or not finite. The hull is computed in f64 by
    /// [`crate::geometry::convex_hull`] (parry's own hull asserts on degenerate input) and
    /// searched by hill climbing ([`HullSupport`]).
    pub fn hull(points: &[Point3<f64>]) -> Option<ConvexShape> {
        let hull = crate::geometry::convex_hull(points).ok()?;
        let pts: Vec<DVec3> = hull.vertices.iter().map(vec_from_point).collect();
        HullSupport::new(pts, &hull.triangles).map(ConvexShape::Hull)
    }

    /// The shape as GJK sees it.
    pub fn support_map(&self) -> &dyn SupportMap {
        match self {
            ConvexShape::Cuboid(c) => c,
            ConvexShape::Hull(h) => h,
        }
    }

    /// The box (centre, half extents) that bounds the shape in its own frame.
    pub fn local_box(&self) -> LocalBox {
        match self {
            ConvexShape::Cuboid(c) => LocalBox {
                centre: DVec3::ZERO,
                half: c.half_extents,
            },
            ConvexShape::Hull(h) => {
                let mut lo = DVec3::splat(f64::INFINITY);
                let mut hi = DVec3::splat(f64::NEG_INFINITY);
                for p in h.points() {
                    lo = lo.min(*p);
                    hi = hi.max(*p);
                }
                LocalBox {
                    centre: (lo + hi) * 0.5,
                    half: (hi - lo) * 0.5,
                }
            }
        }
    }

    /// The largest distance of any point of the shape from its frame's origin, metres.
    pub fn radius_about_origin(&self) -> f64 {
        match self {
            ConvexShape::Cuboid(c) => c.half_extents.length(),
            ConvexShape::Hull(h) => h.points().iter().map(|p| p.length()).fold(0.0, f64::max),
        }
    }

    /// Vertices of the shape in its own frame (the eight corners for a box).
    pub fn vertices(&self) -> Vec<DVec3> {
        match self {
            ConvexShape::Cuboid(c) => {
                let h = c.half_extents;
                (0..8)
                    .map(|i| {
                        DVec3::new(
                            if i & 1 == 0 { -h.x } else { h.x },
                            if i & 2 == 0 { -h.y } else { h.y },
                            if i & 4 == 0 { -h.z } else { h.z },
                        )
                    })
                    .collect()
            }
            ConvexShape::Hull(h) => h.points().to_vec(),
        }
    }
}

/// An oriented bounding box in a shape's frame: centre and half extents.
#[derive(Debug, Clone, Copy)]
pub struct LocalBox {
    pub centre: DVec3,
    pub half: DVec3,
}

/// An axis-aligned box in the cell frame.
#[derive(Debug, Clone, Copy)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    /// The world AABB of `local` seen through `pose`.
    pub fn of_box(pose: &Pose, local: &LocalBox) -> Aabb {
        Aabb::of_obb(&Obb::of_box(pose, local))
    }

    /// The world AABB of an oriented box.
    pub fn of_obb(obb: &Obb) -> Aabb {
        let m = obb.axes;
        let half = DVec3::new(
            m.row(0).abs().dot(obb.half),
            m.row(1).abs().dot(obb.half),
            m.row(2).abs().dot(obb.half),
        );
        Aabb {
            min: obb.centre - half,
            max: obb.centre + half,
        }
    }

    /// A lower bound on the distance between anything inside `self` and anything inside
    /// `other` (0 when they overlap).
    pub fn distance(&self, other: &Aabb) -> f64 {
        let gap = (other.min - self.max)
            .max(self.min - other.max)
            .max(DVec3::ZERO);
        gap.length()
    }
}

/// An oriented box in the cell frame: centre, axes (the matrix columns) and half extents.
#[derive(Debug, Clone, Copy)]
pub struct Obb {
    pub centre: DVec3,
    pub axes: DMat3,
    pub half: DVec3,
}

impl Obb {
    /// The oriented box of `local` seen through `pose`.
    pub fn of_box(pose: &Pose, local: &LocalBox) -> Obb {
        Obb {
            centre: pose.transform_point(local.centre),
            axes: DMat3::from_quat(pose.rotation),
            half: local.half,
        }
    }

    /// The distance from `p` to the box (0 inside), metres.
    pub fn distance_to_point(&self, p: DVec3) -> f64 {
        let d = p - self.centre;
        let local = DVec3::new(
            d.dot(self.axes.x_axis),
            d.dot(self.axes.y_axis),
            d.dot(self.axes.z_axis),
        );
        (local.abs() - self.half).max(DVec3::ZERO).length()
    }

    fn radius_along(&self, axis: DVec3) -> f64 {
        self.half.x * axis.dot(self.axes.x_axis).abs()
            + self.half.y * axis.dot(self.axes.y_axis).abs()
            + self.half.z * axis.dot(self.axes.z_axis).abs()
    }

    /// A lower bound on the distance between the two boxes: the largest gap between their
    /// projections on the 15 separating-axis candidates (0 when every projection overlaps).
    /// The gap along any unit direction never exceeds the Euclidean distance.
    pub fn separation(&self, other: &Obb) -> f64 {
        self.gaps(other, f64::INFINITY)
    }

    /// Whether the boxes are farther apart than `margin` along some separating axis (a proof
    /// that they are farther than `margin` apart); stops at the first such axis.
    pub fn separated_by(&self, other: &Obb, margin: f64) -> bool {
        self.gaps(other, margin) > margin
    }

    /// The largest projection gap, or the first one above `stop`.
    fn gaps(&self, other: &Obb, stop: f64) -> f64 {
        let d = other.centre - self.centre;
        let gap =
            |axis: DVec3| d.dot(axis).abs() - self.radius_along(axis) - other.radius_along(axis);
        let a = [self.axes.x_axis, self.axes.y_axis, self.axes.z_axis];
        let b = [other.axes.x_axis, other.axes.y_axis, other.axes.z_axis];
        let mut best = 0.0f64;
        // face normals first: they separate most pairs, and need no normalisation
        for axis in a.iter().chain(b.iter()) {
            best = best.max(gap(*axis));
            if best > stop {
                return best;
            }
        }
        for x in &a {
            for y in &b {
                if let Some(axis) = x.cross(*y).try_normalize() {
                    best = best.max(gap(axis));
                    if best > stop {
                        return best;
                    }
                }
            }
        }
        best
    }
}

/// parry's pose of a nalgebra isometry (rounded to f64).
pub fn pose_from_iso(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion().coords;
    let t = iso.translation.vector;
    Pose::from_parts(
        DVec3::new(t.x, t.y, t.z),
        DQuat::from_xyzw(q.x, q.y, q.z, q.w).normalize(),
    )
}

/// parry's point of a nalgebra point (rounded to f64).
pub fn vec_from_point(p: &Point3<f64>) -> DVec3 {
    DVec3::new(p.x, p.y, p.z)
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn point_to_box_distance_is_a_lower_bound_reached_by_a_box_point() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let pose = Pose::from_parts(
                DVec3::new(rng.random_range(-1.0..1.0), 0.2, -0.3),
                DQuat::from_euler(
                    parry3d_f64::glamx::EulerRot::ZYX,
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                ),
            );
            let local = LocalBox {
                centre: DVec3::new(0.05, -0.02, 0.0),
                half: DVec3::new(0.3, 0.1, 0.02),
            };
            let obb = Obb::of_box(&pose, &local);
            let p = DVec3::new(
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let d = obb.distance_to_point(p);
            // a grid of points of the box: none closer than d, the closest within a cell of it
            let mut nearest = f64::INFINITY;
            let n = 24;
            for i in 0..=n {
                for j in 0..=n {
                    for k in 0..=n {
                        let f = |c: usize| 2.0 * c as f64 / n as f64 - 1.0;
                        let x = pose.transform_point(
                            local.centre + local.half * DVec3::new(f(i), f(j), f(k)),
                        );
                        nearest = nearest.min((x - p).length());
                    }
                }
            }
            let cell = (local.half * (2.0 / n as f64)).length();
            assert!(d <= nearest + 1e-12, "{d} > {nearest}");
            assert!(nearest - d <= cell, "{d} vs {nearest}");
        }
    }
}
