//! Quickhull in f64 (Barber, Dobkin and Huhdanpaa 1996), for [`super::convex_hull`].
//!
//! Faces are triangles; a map from directed edge to face gives adjacency. Each step takes
//! the point farthest above a face, removes every face it sees (or is coplanar with, within a
//! tolerance), and connects the horizon to it. The result is checked (closed, genus 0, every
//! input point inside) so numerical trouble surfaces as an error, never as a bad hull.

use std::collections::{BTreeSet, HashMap, HashSet};

use nalgebra::{Point3, Vector3};

use super::{ConvexHull, GeometryError, HULL_TOLERANCE_REL};

struct Face {
    v: [usize; 3],
    normal: Vector3<f64>,
    offset: f64,
    outside: Vec<usize>,
    alive: bool,
}

impl Face {
    fn dist(&self, q: &Vector3<f64>) -> f64 {
        self.normal.dot(q) - self.offset
    }
}

pub(super) fn quickhull(points: &[Point3<f64>]) -> Result<ConvexHull, GeometryError> {
    if points.len() < 4 {
        return Err(GeometryError::HullTooFewPoints {
            count: points.len(),
        });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(GeometryError::NonFinitePoint { index });
    }
    let mut lo = points[0];
    let mut hi = points[0];
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let centre = nalgebra::center(&lo, &hi);
    let q: Vec<Vector3<f64>> = points.iter().map(|p| p - centre).collect();
    let eps = HULL_TOLERANCE_REL * (hi - lo).max();
    // Beyond this, squared distances overflow; no real part is 1e100 m across.
    if !(eps.is_finite() && lo.coords.min() > -1e100 && hi.coords.max() < 1e100) {
        return Err(GeometryError::HullFailed {
            reason: "coordinates beyond 1e100 m".into(),
        });
    }
    let simplex = initial_simplex(&q, eps)?;

    let mut faces: Vec<Face> = Vec::new();
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    let inside = (q[simplex[0]] + q[simplex[1]] + q[simplex[2]] + q[simplex[3]]) / 4.0;
    for skip in 0..4 {
        let mut v = [0usize; 3];
        let mut k = 0;
        for (j, &s) in simplex.iter().enumerate() {
            if j != skip {
                v[k] = s;
                k += 1;
            }
        }
        let mut face = make_face(&q, v);
        if face.dist(&inside) > 0.0 {
            face = make_face(&q, [v[0], v[2], v[1]]);
        }
        add_face(&mut faces, &mut edges, face)?;
    }
    let in_simplex: HashSet<usize> = simplex.iter().copied().collect();
    let all: Vec<usize> = (0..q.len()).filter(|i| !in_simplex.contains(i)).collect();
    assign(&q, &mut faces, &[0, 1, 2, 3], all, eps);

    let mut cursor = 0;
    while cursor < faces.len() {
        if !faces[cursor].alive || faces[cursor].outside.is_empty() {
            cursor += 1;
            continue;
        }
        let start = cursor;
        let apex = farthest(&q, &faces[start]);
        let visible = visible_region(&q, &faces, &edges, start, apex, eps);
        let mut horizon = Vec::new();
        for &f in &visible {
            let [a, b, c] = faces[f].v;
            for e in [(a, b), (b, c), (c, a)] {
                let across = edges.get(&(e.1, e.0)).copied();
                if across.is_none_or(|g| !visible.contains(&g)) {
                    horizon.push(e);
                }
            }
        }
        let mut orphans = Vec::new();
        for &f in &visible {
            let face = &mut faces[f];
            face.alive = false;
            orphans.append(&mut face.outside);
            let [a, b, c] = face.v;
            for e in [(a, b), (b, c), (c, a)] {
                edges.remove(&e);
            }
        }
        let first_new = faces.len();
        for (a, b) in horizon {
            add_face(&mut faces, &mut edges, make_face(&q, [a, b, apex]))?;
        }
        let new: Vec<usize> = (first_new..faces.len()).collect();
        orphans.retain(|&i| i != apex);
        assign(&q, &mut faces, &new, orphans, eps);
    }
    finish(points, &q, &faces, &edges, eps)
}

fn initial_simplex(q: &[Vector3<f64>], eps: f64) -> Result<[usize; 4], GeometryError> {
    let degenerate = |what| GeometryError::HullDegenerate {
        what,
        tolerance: eps,
    };
    let mut extremes = [0usize; 6];
    for (i, p) in q.iter().enumerate() {
        for axis in 0..3 {
            if p[axis] < q[extremes[2 * axis]][axis] {
                extremes[2 * axis] = i;
            }
            if p[axis] > q[extremes[2 * axis + 1]][axis] {
                extremes[2 * axis + 1] = i;
            }
        }
    }
    let (mut i0, mut i1, mut best) = (0, 0, -1.0);
    for &a in &extremes {
        for &b in &extremes {
            let d = (q[a] - q[b]).norm_squared();
            if d > best {
                (i0, i1, best) = (a, b, d);
            }
        }
    }
    if best.sqrt() <= eps {
        return Err(degenerate("coincident"));
    }
    let dir = (q[i1] - q[i0]).normalize();
    let line_dist = |p: &Vector3<f64>| {
        let d = p - q[i0];
        (d - dir * d.dot(&dir)).norm()
    };
    let i2 = argmax(q, line_dist);
    if line_dist(&q[i2]) <= eps {
        return Err(degenerate("collinear"));
    }
    let n = (q[i1] - q[i0]).cross(&(q[i2] - q[i0])).normalize();
    let plane_dist = |p: &Vector3<f64>| n.dot(&(p - q[i0])).abs();
    let i3 = argmax(q, plane_dist);
    if plane_dist(&q[i3]) <= eps {
        return Err(degenerate("coplanar"));
    }
    Ok([i0, i1, i2, i3])
}

fn argmax(q: &[Vector3<f64>], f: impl Fn(&Vector3<f64>) -> f64) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, p) in q.iter().enumerate() {
        let d = f(p);
        if d > best.1 {
            best = (i, d);
        }
    }
    best.0
}

fn make_face(q: &[Vector3<f64>], v: [usize; 3]) -> Face {
    let [a, b, c] = v.map(|i| q[i]);
    // The same normal from the corner opposite the longest edge: the least rounding.
    let (ab, bc, ca) = (
        (b - a).norm_squared(),
        (c - b).norm_squared(),
        (a - c).norm_squared(),
    );
    let n = if ab >= bc && ab >= ca {
        (a - c).cross(&(b - c))
    } else if bc >= ca {
        (b - a).cross(&(c - a))
    } else {
        (c - b).cross(&(a - b))
    };
    let normal = n.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
    let centroid = (a + b + c) / 3.0;
    Face {
        v,
        normal,
        offset: normal.dot(&centroid),
        outside: Vec::new(),
        alive: true,
    }
}

fn add_face(
    faces: &mut Vec<Face>,
    edges: &mut HashMap<(usize, usize), usize>,
    face: Face,
) -> Result<(), GeometryError> {
    if face.normal == Vector3::zeros() {
        return Err(GeometryError::HullFailed {
            reason: format!("zero-area face over points {:?}", face.v),
        });
    }
    let id = faces.len();
    let [a, b, c] = face.v;
    for e in [(a, b), (b, c), (c, a)] {
        if edges.insert(e, id).is_some() {
            return Err(GeometryError::HullFailed {
                reason: format!("edge {e:?} used twice in one direction"),
            });
        }
    }
    faces.push(face);
    Ok(())
}

/// Gives each point to the candidate face it is farthest above; points above none are inside.
fn assign(q: &[Vector3<f64>], faces: &mut [Face], candidates: &[usize], pts: Vec<usize>, eps: f64) {
    for i in pts {
        let mut best = (usize::MAX, eps);
        for &f in candidates {
            let d = faces[f].dist(&q[i]);
            if d > best.1 {
                best = (f, d);
            }
        }
        if let Some(face) = faces.get_mut(best.0) {
            face.outside.push(i);
        }
    }
}

fn farthest(q: &[Vector3<f64>], face: &Face) -> usize {
    let mut best = (face.outside[0], f64::NEG_INFINITY);
    for &i in &face.outside {
        let d = face.dist(&q[i]);
        if d > best.1 {
            best = (i, d);
        }
    }
    best.0
}

/// Faces that `apex` is above or (within `eps`) on the plane of, grown from `start` across
/// edges so the region is connected. Taking coplanar faces in means a point that became a
/// vertex early (one on a cube's face, say) is removed again when a corner in the same plane
/// arrives, and that no new face is a sliver over a horizon edge collinear with the apex: at
/// every horizon edge the apex is more than `eps` below the face kept. A face enclosed by
/// visible faces joins too, which keeps the horizon a single loop.
fn visible_region(
    q: &[Vector3<f64>],
    faces: &[Face],
    edges: &HashMap<(usize, usize), usize>,
    start: usize,
    apex: usize,
    eps: f64,
) -> BTreeSet<usize> {
    let neighbours = |f: usize| {
        let [a, b, c] = faces[f].v;
        [(b, a), (c, b), (a, c)].map(|e| edges.get(&e).copied())
    };
    // ordered sets: the horizon, and so the hull's faces, come out in the same order on every
    // run (a hash set's order changes with the process, and the floating-point sums over the
    // hull with it)
    let mut visible = BTreeSet::from([start]);
    let mut stack = vec![start];
    let mut rejected = BTreeSet::new();
    while let Some(f) = stack.pop() {
        for g in neighbours(f).into_iter().flatten() {
            if visible.contains(&g) || rejected.contains(&g) {
                continue;
            }
            if faces[g].dist(&q[apex]) >= -eps {
                visible.insert(g);
                stack.push(g);
            } else {
                rejected.insert(g);
            }
        }
    }
    for g in rejected {
        if neighbours(g)
            .iter()
            .all(|n| n.is_some_and(|n| visible.contains(&n)))
        {
            visible.insert(g);
        }
    }
    visible
}

fn finish(
    points: &[Point3<f64>],
    q: &[Vector3<f64>],
    faces: &[Face],
    edges: &HashMap<(usize, usize), usize>,
    eps: f64,
) -> Result<ConvexHull, GeometryError> {
    let failed = |reason: String| Err(GeometryError::HullFailed { reason });
    let live: Vec<&Face> = faces.iter().filter(|f| f.alive).collect();
    for &(a, b) in edges.keys() {
        if !edges.contains_key(&(b, a)) {
            return failed(format!("hull surface has a hole at edge ({a}, {b})"));
        }
    }
    let mut remap: HashMap<usize, u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::with_capacity(live.len());
    for f in &live {
        let mut t = [0u32; 3];
        for (ti, &vi) in t.iter_mut().zip(&f.v) {
            *ti = *remap.entry(vi).or_insert_with(|| {
                vertices.push(points[vi]);
                (vertices.len() - 1) as u32
            });
        }
        triangles.push(t);
    }
    // Euler: a closed surface of genus 0 has V - E + F = 2, with E = 3F/2.
    if 2 * vertices.len() != 4 + live.len() {
        return failed(format!(
            "hull surface is not a sphere ({} vertices, {} triangles)",
            vertices.len(),
            live.len()
        ));
    }
    let slack = 100.0 * eps;
    for (i, p) in q.iter().enumerate() {
        if let Some(f) = live.iter().find(|f| f.dist(p) > slack) {
            return failed(format!("point {i} is {:e} outside a hull face", f.dist(p)));
        }
    }
    Ok(ConvexHull {
        vertices,
        triangles,
    })
}
