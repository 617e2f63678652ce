//! From stable hull triangles to resting poses: facet grouping, merging, margins and the
//! perturbation check.

use nalgebra::{Point3, Vector2, Vector3};

use super::topple::ToppleGraph;
use crate::geometry::ConvexHull;

/// A candidate pose: a set of stable triangles the part settles on equivalently.
pub(super) struct Group {
    /// Stable (sink) triangles in the group.
    pub sinks: Vec<usize>,
    /// The sink whose plane defines the pose (the one with the largest basin).
    pub rep: usize,
    /// Summed solid angle of every triangle that drains into the group, steradians.
    pub solid_angle: f64,
}

/// Union-find with path halving.
struct Dsu(Vec<usize>);
impl Dsu {
    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra.max(rb)] = ra.min(rb);
        }
    }
}

/// Groups the sinks of `g` into poses.
///
/// Two sinks are one pose when their basins (the triangles draining into them) share a hull
/// edge, i.e. the part can roll from one to the other without passing through a third pose,
/// and either
/// - their normals are within `tol_rad` (chained: a finely tessellated rim whose adjacent
///   facets differ by less than the tolerance is one pose, however long), or
/// - they are adjacent facets and rolling over the shared edge lifts the CoG by at most
///   `min_barrier_m`: a 64-gon cylinder on its side has 64 facets 5.6 degrees apart, but the
///   energy barrier between neighbours is `r (1 - cos(pi/64))`, about 0.1 % of r, which no
///   real table vibration respects; they are one "on the side" pose.
pub(super) fn group_sinks(
    hull: &ConvexHull,
    g: &ToppleGraph,
    facet_of: &[usize],
    cog: &Point3<f64>,
    tol_rad: f64,
    min_barrier_m: f64,
) -> Vec<Group> {
    let n = g.sink.len();
    let mut dsu = Dsu((0..n).collect());
    // Triangles on one planar facet that are both stable are one pose whatever the tolerance.
    let mut first_sink_of_facet = std::collections::HashMap::new();
    for i in (0..n).filter(|&i| g.sink[i] == i) {
        if let Some(&j) = first_sink_of_facet.get(&facet_of[i]) {
            dsu.union(i, j);
        } else {
            first_sink_of_facet.insert(facet_of[i], i);
        }
    }
    let cos_tol = tol_rad.cos();
    let mut by_edge = std::collections::HashMap::with_capacity(3 * n);
    for (i, t) in hull.triangles.iter().enumerate() {
        for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            by_edge.insert(e, i);
        }
    }
    for (i, t) in hull.triangles.iter().enumerate() {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let Some(&j) = by_edge.get(&(b, a)) else {
                continue;
            };
            let (si, sj) = (g.sink[i], g.sink[j]);
            if j < i || si == sj || dsu.find(si) == dsu.find(sj) {
                continue;
            }
            let close = g.normals[si].dot(&g.normals[sj]) >= cos_tol;
            // Adjacent facets: i lies on si's planar facet and j on sj's.
            let low_barrier = facet_of[si] == facet_of[i] && facet_of[sj] == facet_of[j] && {
                let (pa, pb) = (vertex(hull, a, cog), vertex(hull, b, cog));
                let rise = point_segment_distance(cog, &pa, &pb) - g.heights[si].min(g.heights[sj]);
                rise <= min_barrier_m
            };
            if close || low_barrier {
                dsu.union(si, sj);
            }
        }
    }
    let mut groups: Vec<Group> = Vec::new();
    let mut index_of = std::collections::HashMap::new();
    let mut basin = vec![0.0; n];
    for i in 0..n {
        basin[g.sink[i]] += g.solid_angles[i];
    }
    for i in (0..n).filter(|&i| g.sink[i] == i) {
        let root = dsu.find(i);
        let k = *index_of.entry(root).or_insert_with(|| {
            groups.push(Group {
                sinks: Vec::new(),
                rep: i,
                solid_angle: 0.0,
            });
            groups.len() - 1
        });
        let grp = &mut groups[k];
        grp.sinks.push(i);
        grp.solid_angle += basin[i];
        if basin[i] > basin[grp.rep] {
            grp.rep = i;
        }
    }
    groups
}

pub(super) fn vertex(hull: &ConvexHull, i: u32, fallback: &Point3<f64>) -> Point3<f64> {
    hull.vertices.get(i as usize).copied().unwrap_or(*fallback)
}

fn point_segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

/// Two unit vectors spanning the plane perpendicular to the unit vector `n`.
pub(super) fn plane_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = n.cross(&helper).normalize();
    (u, n.cross(&u))
}

/// Signed distance from the CoG's projection to the boundary of the pose's support polygon
/// (> 0 inside), and the polygon's area.
///
/// The support polygon is the convex hull, in the plane of the representative sink, of the
/// vertices of the group's facets that a tilt of at most `tol_rad` brings onto the table: for
/// a plain facet just its own corners, for a merged tessellated rim the neighbouring corners
/// it leans on as well. This is why a merged pose's margin is not the sub-millimetre width of
/// one sliver triangle.
pub(super) fn support_margin(
    hull: &ConvexHull,
    g: &ToppleGraph,
    facets: &[Vec<usize>],
    facet_of: &[usize],
    group: &Group,
    cog: &Point3<f64>,
    tol_rad: f64,
) -> f64 {
    let n = g.normals[group.rep];
    let h = g.heights[group.rep];
    let (u, w) = plane_basis(&n);
    let tan_tol = tol_rad.tan();
    let mut fs: Vec<usize> = group.sinks.iter().map(|&s| facet_of[s]).collect();
    fs.sort_unstable();
    fs.dedup();
    let rep_facet = facet_of[group.rep];
    let mut pts: Vec<Vector2<f64>> = Vec::new();
    for f in fs {
        for &t in facets.get(f).map(Vec::as_slice).unwrap_or(&[]) {
            for &vi in &hull.triangles[t] {
                let d = vertex(hull, vi, cog) - cog;
                let lift = h - n.dot(&d); // height of the vertex above the resting plane
                let planar = Vector2::new(d.dot(&u), d.dot(&w));
                if f == rep_facet || lift <= tan_tol * planar.norm() + 1e-12 * h {
                    pts.push(planar);
                }
            }
        }
    }
    signed_distance_to_hull_2d(pts)
}

/// Signed distance from the origin to the boundary of the 2D convex hull of `pts`.
fn signed_distance_to_hull_2d(pts: Vec<Vector2<f64>>) -> f64 {
    let hull = crate::geometry::hull2d::convex_hull_2d(pts);
    if hull.len() < 3 {
        return f64::NEG_INFINITY;
    }
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let o = Vector2::zeros();
    let mut inside = true;
    let mut dist = f64::INFINITY;
    for k in 0..hull.len() {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        let ab = b - a;
        let len2 = ab.norm_squared();
        if len2 == 0.0 {
            continue;
        }
        if cross(&a, &b, &o) < 0.0 {
            inside = false;
        }
        let s = ((o - a).dot(&ab) / len2).clamp(0.0, 1.0);
        dist = dist.min((o - (a + ab * s)).norm());
    }
    if inside { dist } else { -dist }
}
