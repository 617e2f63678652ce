//! GJK on two convex solids: "closer than a margin?" and "how far apart?".

use std::cell::Cell;

use parry3d_f64::glamx::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::SupportMap;

use crate::cell::shape::ConvexShape;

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

/// A solid's support function that starts its hill climb from a vertex the caller keeps (one
/// per pair and member in motion checks) rather than from the solid's shared hint: a solid
/// in many pairs would otherwise start each pair's climb from another pair's answer.
pub struct Hinted<'a> {
    shape: &'a ConvexShape,
    hint: Cell<u32>,
}

impl<'a> Hinted<'a> {
    pub fn new(shape: &'a ConvexShape, hint: u32) -> Self {
        Hinted {
            shape,
            hint: Cell::new(hint),
        }
    }

    /// The vertex the last support query ended on (0 for a box).
    pub fn hint(&self) -> u32 {
        self.hint.get()
    }
}

impl SupportMap for Hinted<'_> {
    fn local_support_point(&self, dir: DVec3) -> DVec3 {
        match self.shape {
            ConvexShape::Cuboid(c) => c.local_support_point(dir),
            ConvexShape::Hull(h) => {
                let at = h.support_index(dir, self.hint.get());
                self.hint.set(at);
                h.points()[at as usize]
            }
        }
    }
}

/// When [`bound_distance`] may stop.
#[derive(Debug, Clone, Copy)]
pub struct Goal {
    /// A lower bound at least this large is all the caller needs.
    pub enough: f64,
    /// An upper bound below this settles it the other way (the solids are too close).
    pub below: f64,
    /// The distance the caller will subtract from the lower bound (its step is set by the
    /// room left above `keep`), metres.
    pub keep: f64,
    /// Stop when the bounds agree to this fraction of that room.
    pub precision: f64,
}

/// Bounds on the distance between two convex solids, with the direction of the lower one.
#[derive(Debug, Clone, Copy)]
pub struct DistanceBounds {
    /// The gap between the solids' projections on `dir`: no two points are closer, metres.
    /// Negative or 0 when they overlap or GJK found no separating direction.
    pub lower: f64,
    /// The length of a difference of two points of the solids: the distance is no larger.
    pub upper: f64,
    /// Unit direction, in the cell frame, from the first solid towards the second.
    pub dir: DVec3,
}

/// Most GJK iterations of [`bound_distance`] (it converges in fewer than ten on the cell's
/// hulls; the cap only guards against cycling on degenerate input).
const MAX_ITERATIONS: usize = 64;

/// GJK that stops as soon as the caller's question is answered, started from `dir` (cell
/// frame, first solid towards the second; any value, the zero vector included, is safe).
///
/// Every support query in a unit direction `n` gives the lower bound "gap of the two solids'
/// projections on `n`", whatever the state of the simplex; the simplex only chooses good
/// directions. A direction from the previous examination of the same pair usually proves
/// enough with the first query, so motion checks rarely pay for a full distance.
pub fn bound_distance<G1: SupportMap + ?Sized, G2: SupportMap + ?Sized>(
    pos1: &Pose,
    g1: &G1,
    pos2: &Pose,
    g2: &G2,
    dir: DVec3,
    goal: Goal,
) -> DistanceBounds {
    let pos12 = pos1.inverse() * *pos2;
    let mut d = (pos1.rotation.inverse() * dir)
        .try_normalize()
        .or_else(|| pos12.translation.try_normalize())
        .unwrap_or(DVec3::X);
    let first = CsoPoint::from_shapes(&pos12, g1, g2, d);
    let mut lower = -d.dot(first.point);
    let mut best = d;
    let mut upper = f64::INFINITY;
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(first);
    for _ in 0..MAX_ITERATIONS {
        if lower >= goal.enough {
            break;
        }
        // the simplex's points are differences of points of the solids, so is its point
        // nearest the origin (a convex combination): its length bounds the distance above
        let proj = simplex.project_origin_and_reduce();
        let length = proj.length();
        if length >= upper {
            break; // no progress: converged to rounding
        }
        upper = length;
        if upper < goal.below || upper - lower <= goal.precision * (upper - goal.keep) + 1e-9 {
            break;
        }
        match (-proj).try_normalize() {
            Some(n) => d = n,
            None => break, // the origin is on the simplex: touching or overlapping
        }
        let point = CsoPoint::from_shapes(&pos12, g1, g2, d);
        let gap = -d.dot(point.point);
        if gap > lower {
            lower = gap;
            best = d;
        }
        if !simplex.add_point(point) {
            break;
        }
    }
    DistanceBounds {
        lower,
        upper: upper.min(first.point.length()),
        dir: pos1.rotation * best,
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
    fn goal_directed_bounds_enclose_the_exact_distance() {
        // random hulls at random poses, apart and overlapping; parry's exact GJK distance is
        // the reference, and the bounds must hold whatever the start direction and goal
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let cloud = |rng: &mut ChaCha8Rng| -> Vec<Point3<f64>> {
            (0..20)
                .map(|_| {
                    Point3::new(
                        rng.random_range(-0.2..0.2),
                        rng.random_range(-0.05..0.05),
                        rng.random_range(-0.05..0.05),
                    )
                })
                .collect()
        };
        let mut checked = 0;
        for _ in 0..500 {
            let (a, b) = (
                ConvexShape::hull(&cloud(&mut rng)).unwrap(),
                ConvexShape::hull(&cloud(&mut rng)).unwrap(),
            );
            let pose = |rng: &mut ChaCha8Rng, spread: f64| {
                Pose::from_parts(
                    DVec3::new(
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                    ),
                    DQuat::from_euler(
                        parry3d_f64::glamx::EulerRot::XYZ,
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                    ),
                )
            };
            let (pa, pb) = (pose(&mut rng, 0.05), pose(&mut rng, 0.3));
            let exact = distance(&pa, a.support_map(), &pb, b.support_map());
            let dir = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let goal = Goal {
                enough: rng.random_range(0.0..0.3),
                below: rng.random_range(0.0..0.01),
                keep: 0.002,
                precision: rng.random_range(0.0..0.2),
            };
            let (ga, gb) = (Hinted::new(&a, 0), Hinted::new(&b, 0));
            let found = bound_distance(&pa, &ga, &pb, &gb, dir, goal);
            assert!(found.lower <= exact + 1e-9, "{found:?} vs {exact}");
            assert!(found.upper >= exact - 1e-9, "{found:?} vs {exact}");
            // run to convergence, the bounds meet the exact distance
            let tight = bound_distance(
                &pa,
                &ga,
                &pb,
                &gb,
                found.dir,
                Goal {
                    enough: f64::INFINITY,
                    below: f64::NEG_INFINITY,
                    keep: 0.0,
                    precision: 1e-6,
                },
            );
            if exact > 1e-3 {
                assert!(
                    (tight.lower - exact).abs() < 1e-5 * exact.max(1e-3),
                    "{tight:?} vs {exact}"
                );
                checked += 1;
            }
        }
        assert!(checked > 100, "only {checked} separated pairs");
    }
}
