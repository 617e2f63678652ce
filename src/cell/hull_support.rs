//! A convex hull whose support function climbs the hull's vertex graph instead of scanning
//! every vertex.
//!
//! GJK asks a solid for its farthest point in a direction some ten to twenty times per query,
//! in directions that change little from one call to the next. parry's `ConvexPolyhedron`
//! scans all vertices each time (the UR10's link hulls have 120 to 250 vertices, the 2F-85's
//! body more than 800). On a convex polytope a vertex that no neighbour beats in a direction is
//! the farthest overall, so walking uphill from the previous answer finds it in a few steps.
//! The previous answer is kept in an atomic hint: the shape stays `Sync`, and a stale hint from
//! another thread only makes the walk longer, never wrong.

use std::sync::atomic::{AtomicU32, Ordering};

use parry3d_f64::glamx::DVec3;
use parry3d_f64::shape::SupportMap;

/// Vertices and their neighbours on the hull, in the shape's frame.
#[derive(Debug)]
pub struct HullSupport {
    points: Vec<DVec3>,
    /// Neighbours of vertex `i`: `neighbours[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
    hint: AtomicU32,
}

impl Clone for HullSupport {
    fn clone(&self) -> Self {
        HullSupport {
            points: self.points.clone(),
            offsets: self.offsets.clone(),
            neighbours: self.neighbours.clone(),
            hint: AtomicU32::new(self.hint.load(Ordering::Relaxed)),
        }
    }
}

impl HullSupport {
    /// From the vertices and outward triangles of a convex hull (every vertex on a triangle).
    /// `None` when there are no vertices or an index is out of range.
    pub fn new(points: Vec<DVec3>, triangles: &[[u32; 3]]) -> Option<HullSupport> {
        let n = points.len();
        if n == 0 || triangles.iter().flatten().any(|&i| i as usize >= n) {
            return None;
        }
        let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n];
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                adjacency[a as usize].push(b);
                adjacency[b as usize].push(a);
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut neighbours = Vec::new();
        offsets.push(0);
        for mut list in adjacency {
            list.sort_unstable();
            list.dedup();
            neighbours.extend(list);
            offsets.push(neighbours.len() as u32);
        }
        Some(HullSupport {
            points,
            offsets,
            neighbours,
            hint: AtomicU32::new(0),
        })
    }

    /// The hull's vertices.
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// The index of the vertex farthest along `dir`, walking uphill from `start`.
    pub fn support_index(&self, dir: DVec3, start: u32) -> u32 {
        let mut at = start.min(self.points.len() as u32 - 1);
        let mut best = self.points[at as usize].dot(dir);
        // Each step strictly increases the dot product, so the walk ends; the bound only
        // guards against NaN directions.
        for _ in 0..self.points.len() {
            let (lo, hi) = (
                self.offsets[at as usize] as usize,
                self.offsets[at as usize + 1] as usize,
            );
            let mut moved = false;
            for &nb in &self.neighbours[lo..hi] {
                let d = self.points[nb as usize].dot(dir);
                if d > best {
                    best = d;
                    at = nb;
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
        at
    }
}

impl SupportMap for HullSupport {
    fn local_support_point(&self, dir: DVec3) -> DVec3 {
        let at = self.support_index(dir, self.hint.load(Ordering::Relaxed));
        self.hint.store(at, Ordering::Relaxed);
        self.points[at as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn climbing_finds_the_same_vertex_as_a_full_scan() {
        // a finely tessellated sphere-ish hull: 24 x 12 points
        let mut points = Vec::new();
        for i in 0..12 {
            let lat = std::f64::consts::PI * ((i as f64 + 0.5) / 12.0 - 0.5);
            for k in 0..24 {
                let lon = std::f64::consts::TAU * k as f64 / 24.0;
                points.push(DVec3::new(
                    lat.cos() * lon.cos(),
                    lat.cos() * lon.sin() * 0.7,
                    lat.sin() * 0.4,
                ));
            }
        }
        let p64: Vec<nalgebra::Point3<f64>> = points
            .iter()
            .map(|p| nalgebra::Point3::new(p.x, p.y, p.z))
            .collect();
        let hull = crate::geometry::convex_hull(&p64).unwrap();
        let pts: Vec<DVec3> = hull
            .vertices
            .iter()
            .map(|p| DVec3::new(p.x, p.y, p.z))
            .collect();
        let shape = HullSupport::new(pts.clone(), &hull.triangles).unwrap();
        for i in 0..2000 {
            let a = i as f64 * 0.618;
            let b = i as f64 * 0.377;
            let dir = DVec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos());
            let got = shape.local_support_point(dir).dot(dir);
            let best = pts
                .iter()
                .map(|p| p.dot(dir))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                (got - best).abs() < 1e-6,
                "direction {dir:?}: {got} vs {best}"
            );
        }
    }
}
