//! GJK on two convex solids: "closer than a margin?" and "how far apart?".

use parry3d_f64::glamx::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::SupportMap;

/// Distances are searched up to this far, metres (farther counts as this).
const FAR_M: f64 = 1.0e3;

fn start(pos12: &Pose, g1: &dyn SupportMap, g2: &dyn SupportMap) -> VoronoiSimplex {
    let mut simplex = VoronoiSimplex::new();
    let dir = (-pos12.translation).try_normalize().unwrap_or(DVec3::X);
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
    margin: f64,
) -> bool {
    let pos12 = pos1.inverse() * *pos2;
    let mut simplex = start(&pos12, g1, g2);
    match gjk::closest_points(&pos12, g1, g2, margin, false, &mut simplex) {
        GJKResult::NoIntersection(_) => false,
        GJKResult::Intersection => true,
        GJKResult::Proximity(_) | GJKResult::ClosestPoints(..) => {
            distance(pos1, g1, pos2, g2) < margin
        }
    }
}

/// The distance between two convex solids (0 when they touch or overlap).
pub fn distance(pos1: &Pose, g1: &dyn SupportMap, pos2: &Pose, g2: &dyn SupportMap) -> f64 {
    let pos12 = pos1.inverse() * *pos2;
    let mut simplex = start(&pos12, g1, g2);
    match gjk::closest_points(&pos12, g1, g2, FAR_M, true, &mut simplex) {
        GJKResult::ClosestPoints(p1, p2, _) => (p2 - p1).length(),
        GJKResult::Intersection => 0.0,
        GJKResult::Proximity(_) | GJKResult::NoIntersection(_) => FAR_M,
    }
}
