//! The quasi-static toppling graph over convex-hull triangles (Goldberg et al. 1999, "Part
//! pose statistics: estimators and experiments", as implemented by trimesh's
//! `compute_stable_poses`).
//!
//! Each hull triangle is a node. A dropped part first touches the table with the hull point
//! that the downward ray from the CoG pierces, so a triangle's landing probability is the solid
//! angle it subtends from the CoG over 4 pi. If the CoG's projection onto the triangle's plane
//! falls outside the triangle, gravity rolls the part over an edge: the one crossed by the ray
//! from the triangle's centroid to the projection (trimesh's rule; that edge is always one the
//! projection lies beyond, so the CoG height strictly drops and the graph has no cycles).

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use crate::geometry::ConvexHull;

/// The toppling graph of one hull for one CoG.
pub(super) struct ToppleGraph {
    /// Outward unit normal of each triangle.
    pub normals: Vec<Vector3<f64>>,
    /// Distance from the CoG to each triangle's plane (> 0 for a CoG inside the hull).
    pub heights: Vec<f64>,
    /// Solid angle each triangle subtends from the CoG, steradians.
    pub solid_angles: Vec<f64>,
    /// The stable triangle each triangle drains into (itself if stable).
    pub sink: Vec<usize>,
}

/// Solid angle of the triangle (a, b, c) seen from the origin, by Van Oosterom and Strackee
/// (1983): tan(omega / 2) = a.(b x c) / (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|).
/// Positive for a triangle counter-clockwise seen from the origin's far side (outward), and
/// exact for thin triangles where L'Huilier's formula (trimesh's) loses digits.
pub(super) fn solid_angle(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let num = a.dot(&b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// Builds the graph. `cog` must be strictly inside `hull` (checked by the caller), so every
/// height is positive and toppling terminates; a step limit still guards against rounding.
pub(super) fn build(hull: &ConvexHull, cog: &Point3<f64>) -> ToppleGraph {
    let n = hull.triangles.len();
    let normals = hull.face_normals();
    let corner = |t: usize, k: usize| -> Point3<f64> {
        hull.vertices
            .get(hull.triangles[t][k] as usize)
            .copied()
            .unwrap_or(*cog)
    };
    let mut by_edge: HashMap<(u32, u32), usize> = HashMap::with_capacity(3 * n);
    for (i, t) in hull.triangles.iter().enumerate() {
        for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            by_edge.insert(e, i);
        }
    }
    let mut heights = Vec::with_capacity(n);
    let mut solid_angles = Vec::with_capacity(n);
    let mut next = Vec::with_capacity(n);
    for (i, t) in hull.triangles.iter().enumerate() {
        let p = [corner(i, 0), corner(i, 1), corner(i, 2)];
        let nrm = normals[i];
        let h = nrm.dot(&(p[0] - cog));
        heights.push(h);
        solid_angles.push(solid_angle(&(p[0] - cog), &(p[1] - cog), &(p[2] - cog)));
        let proj = cog + nrm * h;
        // Edge k runs p[k] -> p[k+1]; the projection is beyond it when it is on the right
        // of the edge seen from outside (counter-clockwise triangle).
        let side = |k: usize| nrm.dot(&(p[(k + 1) % 3] - p[k]).cross(&(proj - p[k])));
        if (0..3).all(|k| side(k) >= 0.0) {
            next.push(None);
            continue;
        }
        // The edge crossed by the ray centroid -> projection: the projection lies in the
        // wedge (centroid, p[k], p[k+1]).
        let centroid = Point3::from((p[0].coords + p[1].coords + p[2].coords) / 3.0);
        let d = proj - centroid;
        let mut exit = None;
        for k in 0..3 {
            let (va, vb) = (p[k] - centroid, p[(k + 1) % 3] - centroid);
            if nrm.dot(&va.cross(&d)) >= 0.0 && nrm.dot(&d.cross(&vb)) >= 0.0 && side(k) < 0.0 {
                exit = Some(k);
                break;
            }
        }
        // Rounding can leave no wedge: fall back to the edge the projection is most beyond.
        let k = exit.unwrap_or_else(|| {
            (0..3)
                .min_by(|&a, &b| side(a).total_cmp(&side(b)))
                .unwrap_or(0)
        });
        let (a, b) = (t[k], t[(k + 1) % 3]);
        next.push(by_edge.get(&(b, a)).copied());
    }
    let sink = drain(&next, &heights);
    ToppleGraph {
        normals,
        heights,
        solid_angles,
        sink,
    }
}

/// Follows `next` from every node to its stable end. A chain longer than the node count (a
/// cycle from rounding) ends at its lowest-CoG node, which is then treated as stable.
fn drain(next: &[Option<usize>], heights: &[f64]) -> Vec<usize> {
    let n = next.len();
    let mut sink = vec![usize::MAX; n];
    for start in 0..n {
        let mut path = vec![start];
        let mut cur = start;
        let end = loop {
            if sink[cur] != usize::MAX {
                break sink[cur];
            }
            match next[cur] {
                None => break cur,
                Some(j) if path.len() <= n => {
                    cur = j;
                    path.push(j);
                }
                Some(_) => {
                    break path
                        .iter()
                        .copied()
                        .min_by(|&a, &b| heights[a].total_cmp(&heights[b]))
                        .unwrap_or(cur);
                }
            }
        };
        for p in path {
            if sink[p] == usize::MAX {
                sink[p] = end;
            }
        }
    }
    sink
}

impl ToppleGraph {
    /// The triangle the ray from the CoG in direction `down` leaves the hull through: for a
    /// point inside a convex polytope that is the plane hit first.
    pub fn pierced(&self, down: &Vector3<f64>) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, (n, h)) in self.normals.iter().zip(&self.heights).enumerate() {
            let c = n.dot(down);
            if c > 0.0 {
                let t = h / c;
                if best.is_none_or(|(_, bt)| t < bt) {
                    best = Some((i, t));
                }
            }
        }
        best.map(|(i, _)| i)
    }
}
