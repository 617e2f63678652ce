//! Cutting a long link's convex hull into slabs along its longest axis.
//!
//! The pieces cover exactly the hull (no geometry is lost or added), but each is a shorter
//! solid with a smaller bounding sphere and box. That matters for the UR10's upper arm and
//! forearm, 0.6-0.8 m long: their ends near a joint move slowly when that joint turns, while
//! one sphere around the whole link makes every point move as fast as the far end, so motion
//! checks must take tiny steps whenever the link is close to something (the base below the
//! shoulder, the worktable). Bounding boxes of the pieces also cull more pairs.

use nalgebra::Point3;

use crate::geometry::convex_hull;

/// Hulls longer than this along their longest axis are cut into pieces about this long.
pub const MAX_PIECE_M: f64 = 0.25;

/// The pieces of the hull of `points` cut into slabs no longer than [`MAX_PIECE_M`], each as
/// the points whose hull it is; `None` when the hull is short enough (or cannot be built).
pub fn split_long_hull(points: &[Point3<f64>]) -> Option<Vec<Vec<Point3<f64>>>> {
    let hull = convex_hull(points).ok()?;
    let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut hi = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for v in &hull.vertices {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let extent = hi - lo;
    let axis = extent.imax();
    let pieces = (extent[axis] / MAX_PIECE_M).ceil() as usize;
    if pieces <= 1 {
        return None;
    }
    let cut = |i: usize| lo[axis] + extent[axis] * i as f64 / pieces as f64;
    let edges: Vec<(Point3<f64>, Point3<f64>)> = hull
        .triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (hull.vertices[a as usize], hull.vertices[b as usize]))
        .collect();
    let crossings = |c: f64| -> Vec<Point3<f64>> {
        edges
            .iter()
            .filter(|(a, b)| (a[axis] - c) * (b[axis] - c) < 0.0)
            .map(|(a, b)| {
                let s = (c - a[axis]) / (b[axis] - a[axis]);
                a + (b - a) * s
            })
            .collect()
    };
    let mut out = Vec::with_capacity(pieces);
    for i in 0..pieces {
        let (c0, c1) = (cut(i), cut(i + 1));
        let mut piece: Vec<Point3<f64>> = hull
            .vertices
            .iter()
            .filter(|v| v[axis] >= c0 && v[axis] <= c1)
            .copied()
            .collect();
        if i > 0 {
            piece.extend(crossings(c0));
        }
        if i + 1 < pieces {
            piece.extend(crossings(c1));
        }
        convex_hull(&piece).ok()?;
        out.push(piece);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_box_is_cut_into_slabs_that_cover_it() {
        // 0.9 x 0.1 x 0.1 m box: 4 slabs of 0.225 m
        let corners: Vec<Point3<f64>> = (0..8)
            .map(|i| {
                Point3::new(
                    if i & 1 == 0 { 0.0 } else { 0.9 },
                    if i & 2 == 0 { 0.0 } else { 0.1 },
                    if i & 4 == 0 { 0.0 } else { 0.1 },
                )
            })
            .collect();
        let pieces = split_long_hull(&corners).unwrap();
        assert_eq!(pieces.len(), 4);
        let volume: f64 = pieces
            .iter()
            .map(|p| convex_hull(p).unwrap().volume())
            .sum();
        assert!((volume - 0.9 * 0.1 * 0.1).abs() < 1e-12);
        for p in &pieces {
            let xs: Vec<f64> = p.iter().map(|v| v.x).collect();
            let len = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - xs.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!((len - 0.225).abs() < 1e-12);
        }
        assert!(
            split_long_hull(
                &corners
                    .iter()
                    .map(|v| Point3::new(v.x / 9.0, v.y, v.z))
                    .collect::<Vec<_>>()
            )
            .is_none()
        );
    }
}
