//! Convex hull in f64 (quickhull).
//!
//! Written here rather than taken from `parry3d::transformation::convex_hull` because parry3d
//! is f32 (a 1e-7 relative rounding of every hull vertex, too coarse for stable-pose margins
//! of a few micrometres and for comparing volumes to 1e-9), and because its hull asserts
//! internally (e.g. in `TriangleFacet::new` and while linking facets), so degenerate user
//! input could panic even through `try_convex_hull`. This one returns the exact input points
//! and reports degenerate input as an error.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use super::{GeometryError, TriMesh};

/// A convex polytope as an outward-oriented triangle mesh.
///
/// `vertices` are input points (exact copies, only those on the hull); coplanar faces are
/// split into triangles, so a cube has 12 triangles. Points within [`HULL_TOLERANCE_REL`] times
/// the point cloud's size of a face plane count as on it and do not become vertices, which
/// keeps a face made of rounded (f32) coplanar points one plane. [`convex_hull`] checks its
/// result: closed, genus 0, and no input point farther than 100 times that tolerance outside
/// any face (for clouds of ordinary dynamic range, such as the part meshes, the actual error
/// is at f64 rounding level).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConvexHull {
    /// Hull vertices, metres.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Points closer than this times the cloud's largest extent to a face's plane are on it.
/// Far below the f32 resolution of mesh files (1e-7), so every real bump in a part becomes a
/// facet, and far above f64 rounding (1e-16), so rounding never does.
pub const HULL_TOLERANCE_REL: f64 = 1e-10;

/// Convex hull of `points`.
///
/// Used for stable resting poses (a part rests on a hull facet) and as a cheap collision
/// proxy. Errors for fewer than 4 points, non-finite coordinates, and points that span no
/// volume (coincident, collinear or coplanar within the tolerance).
///
/// ```
/// use pickcell::geometry::convex_hull;
/// use nalgebra::Point3;
/// let mut pts = vec![];
/// for i in 0..8 {
///     let c = |bit: u32| if i >> bit & 1 == 1 { 2.0 } else { 0.0 };
///     pts.push(Point3::new(c(0), c(1), c(2)));
/// }
/// pts.push(Point3::new(1.0, 1.0, 1.0)); // interior: not a hull vertex
/// let hull = convex_hull(&pts).unwrap();
/// assert_eq!((hull.vertices.len(), hull.triangles.len()), (8, 12));
/// assert!((hull.volume() - 8.0).abs() < 1e-12);
/// assert!(convex_hull(&pts[..3]).is_err());
/// ```
pub fn convex_hull(points: &[Point3<f64>]) -> Result<ConvexHull, GeometryError> {
    super::quickhull::quickhull(points)
}

impl ConvexHull {
    /// Outward unit normal of each triangle (the direction a part resting on that face has
    /// pointing down).
    ///
    /// ```
    /// use pickcell::geometry::convex_hull;
    /// use nalgebra::Point3;
    /// let pts = [
    ///     Point3::origin(),
    ///     Point3::new(1.0, 0.0, 0.0),
    ///     Point3::new(0.0, 1.0, 0.0),
    ///     Point3::new(0.0, 0.0, 1.0),
    /// ];
    /// let normals = convex_hull(&pts).unwrap().face_normals();
    /// assert!(normals.iter().any(|n| (n.z + 1.0).abs() < 1e-15)); // the base faces -z
    /// ```
    pub fn face_normals(&self) -> Vec<Vector3<f64>> {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] =
                    t.map(|i| self.vertices.get(i as usize).copied().unwrap_or_default());
                (b - a)
                    .cross(&(c - a))
                    .try_normalize(0.0)
                    .unwrap_or_else(Vector3::zeros)
            })
            .collect()
    }

    /// The hull as a mesh, e.g. for [`super::mass_properties`] or collision shapes.
    ///
    /// ```
    /// use pickcell::geometry::convex_hull;
    /// use nalgebra::Point3;
    /// let pts = [
    ///     Point3::origin(),
    ///     Point3::new(1.0, 0.0, 0.0),
    ///     Point3::new(0.0, 1.0, 0.0),
    ///     Point3::new(0.0, 0.0, 1.0),
    /// ];
    /// assert!(convex_hull(&pts).unwrap().as_trimesh().is_closed());
    /// ```
    pub fn as_trimesh(&self) -> TriMesh {
        TriMesh {
            vertices: self.vertices.clone(),
            triangles: self.triangles.clone(),
        }
    }

    /// Enclosed volume, m^3.
    ///
    /// ```
    /// use pickcell::geometry::convex_hull;
    /// use nalgebra::Point3;
    /// let pts = [
    ///     Point3::origin(),
    ///     Point3::new(1.0, 0.0, 0.0),
    ///     Point3::new(0.0, 1.0, 0.0),
    ///     Point3::new(0.0, 0.0, 1.0),
    /// ];
    /// assert!((convex_hull(&pts).unwrap().volume() - 1.0 / 6.0).abs() < 1e-15);
    /// ```
    pub fn volume(&self) -> f64 {
        self.as_trimesh().signed_volume()
    }

    /// Groups the triangles into planar facets: edge-connected triangles whose normals are
    /// within `max_angle_rad` of the first triangle's of the group. A cube gives 6 groups of 2.
    /// Which triangles merge is only well defined when the hull's true facets are separated by
    /// clearly more than `max_angle_rad`; finely tessellated round parts are not.
    ///
    /// ```
    /// use pickcell::geometry::convex_hull;
    /// use nalgebra::Point3;
    /// let mut pts = vec![];
    /// for i in 0..8 {
    ///     let c = |bit: u32| if i >> bit & 1 == 1 { 1.0 } else { 0.0 };
    ///     pts.push(Point3::new(c(0), c(1), c(2)));
    /// }
    /// assert_eq!(convex_hull(&pts).unwrap().coplanar_facets(1e-6).len(), 6);
    /// ```
    pub fn coplanar_facets(&self, max_angle_rad: f64) -> Vec<Vec<usize>> {
        let normals = self.face_normals();
        let mut by_edge: HashMap<(u32, u32), usize> = HashMap::new();
        for (i, t) in self.triangles.iter().enumerate() {
            for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                by_edge.insert(e, i);
            }
        }
        let cos_max = max_angle_rad.cos();
        let mut group_of = vec![usize::MAX; self.triangles.len()];
        let mut groups = Vec::new();
        for seed in 0..self.triangles.len() {
            if group_of[seed] != usize::MAX {
                continue;
            }
            let id = groups.len();
            let mut members = vec![seed];
            group_of[seed] = id;
            let mut k = 0;
            while let Some(&f) = members.get(k) {
                k += 1;
                let t = self.triangles[f];
                for (a, b) in [(t[1], t[0]), (t[2], t[1]), (t[0], t[2])] {
                    if let Some(&g) = by_edge.get(&(a, b))
                        && group_of[g] == usize::MAX
                        && normals[g].dot(&normals[seed]) >= cos_max
                    {
                        group_of[g] = id;
                        members.push(g);
                    }
                }
            }
            groups.push(members);
        }
        groups
    }
}
