//! The indexed triangle mesh, loading by format, and topology checks.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Point3};

use super::GeometryError;

/// "No triangle" in [`TriMesh::edge_neighbours`].
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// An indexed triangle mesh in metres.
///
/// Triangles are counter-clockwise seen from outside (right-hand rule gives the outward
/// normal), which is what STL and OBJ exporters write and what [`TriMesh::signed_volume`]
/// and [`super::mass_properties`] rely on. Meshes returned by [`load_mesh`] and
/// [`parse_mesh`] have welded vertices (see [`super::WELD_TOLERANCE_REL`]), no unreferenced
/// vertices, no zero-area triangles and only in-range indices; a mesh built by hand may break
/// any of that, and the methods below stay panic-free on it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions, metres.
    pub vertices: Vec<Point3<f64>>,
    /// Corner indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// The mesh file formats we read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// STL, binary or ASCII (told apart by content, not by name).
    Stl,
    /// Wavefront OBJ (vertices and faces only; polygons are fan-triangulated).
    Obj,
}

impl MeshFormat {
    /// Picks the format from the file extension, ignoring case (CAD tools on Windows write
    /// `.STL`).
    ///
    /// ```
    /// use pickcell::geometry::MeshFormat;
    /// use std::path::Path;
    /// assert_eq!(MeshFormat::from_path(Path::new("parts/idler_riser.STL")).unwrap(), MeshFormat::Stl);
    /// assert_eq!(MeshFormat::from_path(Path::new("lug.obj")).unwrap(), MeshFormat::Obj);
    /// assert!(MeshFormat::from_path(Path::new("lug.ply")).is_err());
    /// ```
    pub fn from_path(path: &Path) -> Result<MeshFormat, GeometryError> {
        let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
        match ext.as_deref().map(str::to_ascii_lowercase).as_deref() {
            Some("stl") => Ok(MeshFormat::Stl),
            Some("obj") => Ok(MeshFormat::Obj),
            _ => Err(GeometryError::UnsupportedFormat {
                file: path.display().to_string(),
                extension: ext,
            }),
        }
    }
}

/// What loading did to the file's contents, for logs and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadReport {
    /// Triangles in the file (after fan-triangulating OBJ polygons).
    pub triangles_read: usize,
    /// Zero-area triangles dropped (repeated corner after welding, or collinear corners).
    pub degenerate_dropped: usize,
    /// Vertices as stored in the file (3 per triangle for STL).
    pub vertices_read: usize,
    /// Distinct referenced vertex positions kept.
    pub vertices_kept: usize,
    /// Vertices this close (max-norm, metres) were welded: [`super::WELD_TOLERANCE_REL`]
    /// times the bounding-box diagonal.
    pub weld_tolerance_m: f64,
}

/// Reads a mesh file, choosing the format by extension; see [`parse_mesh`].
///
/// `scale_to_m` converts the file's unit to metres (0.001 for mm, 0.0254 for inches): STL and
/// OBJ carry no unit, so the caller must know it.
///
/// ```
/// use pickcell::geometry::load_mesh;
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/parts/ring_terminal_m5_6mm2.stl");
/// let mesh = load_mesh(&path, 0.001).unwrap();
/// assert!(mesh.is_closed());
/// let (lo, hi) = mesh.aabb();
/// assert!((hi.x - lo.x) > 0.02 && (hi.x - lo.x) < 0.03); // a 26 mm cable lug
/// ```
pub fn load_mesh(path: &Path, scale_to_m: f64) -> Result<TriMesh, GeometryError> {
    let format = MeshFormat::from_path(path)?;
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| GeometryError::Io {
        file: file.clone(),
        error,
    })?;
    parse_mesh(&bytes, format, &file, scale_to_m)
}

/// Parses mesh bytes; `source` names the file in every error message.
///
/// Vertices are welded (STL stores every corner separately; CAD rounding noise is merged
/// within [`super::WELD_TOLERANCE_REL`] of the size), unreferenced vertices are dropped, and
/// zero-area triangles are counted and dropped (logged with `tracing`);
/// [`parse_mesh_with_report`] returns the counts. Never panics, whatever the bytes.
///
/// ```
/// use pickcell::geometry::{parse_mesh, MeshFormat};
/// let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
/// let tet = parse_mesh(obj, MeshFormat::Obj, "tet.obj", 0.001).unwrap();
/// assert_eq!(tet.triangles.len(), 4);
/// assert!((tet.signed_volume() - 1e-9 / 6.0).abs() < 1e-24); // 1 mm^3 / 6
/// let err = parse_mesh(b"f 1 2 9\n", MeshFormat::Obj, "bad.obj", 1.0).unwrap_err();
/// assert_eq!(err.to_string(), "bad.obj line 1: face index 1 out of range (0 vertices)");
/// ```
pub fn parse_mesh(
    bytes: &[u8],
    format: MeshFormat,
    source: &str,
    scale_to_m: f64,
) -> Result<TriMesh, GeometryError> {
    parse_mesh_with_report(bytes, format, source, scale_to_m).map(|(mesh, _)| mesh)
}

/// [`parse_mesh`], also returning what was welded and dropped.
///
/// ```
/// use pickcell::geometry::{parse_mesh_with_report, MeshFormat};
/// let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n"; // 2nd is a sliver
/// let (mesh, report) = parse_mesh_with_report(obj, MeshFormat::Obj, "t.obj", 1.0).unwrap();
/// assert_eq!((mesh.triangles.len(), report.degenerate_dropped), (1, 1));
/// assert_eq!(report.vertices_kept, 3); // vertex 4 is no longer referenced
/// ```
pub fn parse_mesh_with_report(
    bytes: &[u8],
    format: MeshFormat,
    source: &str,
    scale_to_m: f64,
) -> Result<(TriMesh, LoadReport), GeometryError> {
    if !(scale_to_m.is_finite() && scale_to_m > 0.0) {
        return Err(GeometryError::InvalidScale { value: scale_to_m });
    }
    let (raw_vertices, raw_triangles) = match format {
        MeshFormat::Stl => {
            let corners = super::stl::parse_stl(bytes, source, scale_to_m)?;
            let tris = (0..corners.len() / 3)
                .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                .collect();
            (corners, tris)
        }
        MeshFormat::Obj => super::obj::parse_obj(bytes, source, scale_to_m)?,
    };
    let (mesh, report) = super::weld::assemble(source, &raw_vertices, &raw_triangles)?;
    if report.degenerate_dropped > 0 {
        tracing::warn!(
            file = source,
            dropped = report.degenerate_dropped,
            kept = mesh.triangles.len(),
            "dropped degenerate (zero-area) triangles"
        );
    }
    Ok((mesh, report))
}

/// Bit pattern of a position for exact welding; `+ 0.0` folds -0.0 into 0.0 so that the two
/// zeros (which compare equal) weld.
fn weld_key(p: &Point3<f64>) -> [u64; 3] {
    [
        (p.x + 0.0).to_bits(),
        (p.y + 0.0).to_bits(),
        (p.z + 0.0).to_bits(),
    ]
}

impl TriMesh {
    /// Axis-aligned bounding box `(min, max)` of the vertices, metres.
    ///
    /// A mesh without vertices gives the inverted box (+inf, -inf), which contains nothing and
    /// grows correctly when merged with another box.
    ///
    /// ```
    /// use pickcell::geometry::TriMesh;
    /// use nalgebra::Point3;
    /// let m = TriMesh { vertices: vec![Point3::new(1.0, -2.0, 0.5), Point3::new(-1.0, 3.0, 0.0)], triangles: vec![] };
    /// let (lo, hi) = m.aabb();
    /// assert_eq!((lo, hi), (Point3::new(-1.0, -2.0, 0.0), Point3::new(1.0, 3.0, 0.5)));
    /// ```
    pub fn aabb(&self) -> (Point3<f64>, Point3<f64>) {
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    /// The mesh moved rigidly: every vertex mapped by `iso`, triangles unchanged (a rigid
    /// motion keeps orientation, so normals stay outward).
    ///
    /// ```
    /// use pickcell::geometry::TriMesh;
    /// use nalgebra::{Isometry3, Point3, Vector3};
    /// let m = TriMesh { vertices: vec![Point3::new(1.0, 0.0, 0.0)], triangles: vec![] };
    /// let iso = Isometry3::new(Vector3::new(0.0, 0.0, 2.0), Vector3::z() * std::f64::consts::FRAC_PI_2);
    /// let p = m.transformed(&iso).vertices[0];
    /// assert!((p - Point3::new(0.0, 1.0, 2.0)).norm() < 1e-15);
    /// ```
    pub fn transformed(&self, iso: &Isometry3<f64>) -> TriMesh {
        TriMesh {
            vertices: self.vertices.iter().map(|v| iso * v).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// True if the surface is a closed, consistently oriented 2-manifold (by edges): after
    /// welding vertices by exact position, every directed edge occurs exactly once and its
    /// reverse exactly once. That is the condition under which the divergence-theorem volume
    /// and inertia integrals are exact. Triangles with a repeated welded corner are ignored
    /// (they enclose nothing); out-of-range indices make the mesh not closed. Exact welding
    /// suffices for loaded meshes, which the loader already welded within a tolerance.
    ///
    /// ```
    /// use pickcell::geometry::{parse_mesh, MeshFormat};
    /// let tet = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    /// assert!(parse_mesh(tet, MeshFormat::Obj, "tet.obj", 1.0).unwrap().is_closed());
    /// let open = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n";
    /// assert!(!parse_mesh(open, MeshFormat::Obj, "open.obj", 1.0).unwrap().is_closed());
    /// ```
    pub fn is_closed(&self) -> bool {
        !self.triangles.is_empty() && self.edge_defects().is_none()
    }

    /// For each triangle and each of its edges (edge `k` runs from corner `k` to corner `k +
    /// 1`), the triangle that holds the same edge reversed: its neighbour across that edge
    /// on a consistently oriented surface. [`NO_NEIGHBOUR`] where no triangle or more than
    /// one holds the reversed edge (an open or non-manifold edge), or an index is out of
    /// range. Vertices are taken by index, as the loader welded them.
    ///
    /// ```
    /// use pickcell::geometry::{parse_mesh, MeshFormat, NO_NEIGHBOUR};
    /// let two = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    /// let m = parse_mesh(two, MeshFormat::Obj, "two.obj", 1.0).unwrap();
    /// // triangle 0's edge 2 (corner 3 to corner 1) is triangle 1's edge 0, reversed
    /// assert_eq!(m.edge_neighbours(), vec![[NO_NEIGHBOUR, NO_NEIGHBOUR, 1], [0, NO_NEIGHBOUR, NO_NEIGHBOUR]]);
    /// ```
    pub fn edge_neighbours(&self) -> Vec<[u32; 3]> {
        let n = self.vertices.len() as u32;
        // directed edge -> the triangle holding it, or NO_NEIGHBOUR once held twice
        let mut holder: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.triangles.len() * 3);
        for (t, tri) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                let e = (tri[k], tri[(k + 1) % 3]);
                holder
                    .entry(e)
                    .and_modify(|h| *h = NO_NEIGHBOUR)
                    .or_insert(t as u32);
            }
        }
        self.triangles
            .iter()
            .map(|tri| {
                std::array::from_fn(|k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    if a >= n || b >= n {
                        return NO_NEIGHBOUR;
                    }
                    holder.get(&(b, a)).copied().unwrap_or(NO_NEIGHBOUR)
                })
            })
            .collect()
    }

    /// `None` if closed, else (boundary edges, bad edges, one offending edge).
    pub(crate) fn edge_defects(&self) -> Option<(usize, usize, (u32, u32))> {
        let Some(welded) = self.welded_triangles() else {
            return Some((0, 1, (u32::MAX, u32::MAX)));
        };
        // Undirected edge (lo, hi) -> (uses lo->hi, uses hi->lo).
        let mut uses: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(welded.len() * 2);
        for t in &welded {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let entry = uses.entry((a.min(b), a.max(b))).or_insert((0, 0));
                if a < b {
                    entry.0 += 1;
                } else {
                    entry.1 += 1;
                }
            }
        }
        let (mut boundary, mut bad, mut first) = (0usize, 0usize, None);
        for (&edge, &counts) in &uses {
            match counts {
                (1, 1) => continue,
                (1, 0) | (0, 1) => boundary += 1,
                _ => bad += 1,
            }
            first = Some(first.map_or(edge, |f: (u32, u32)| f.min(edge)));
        }
        first.map(|f| (boundary, bad, f))
    }

    /// Triangles re-indexed onto exact-position-welded vertices, skipping those with a
    /// repeated corner; `None` if an index is out of range.
    fn welded_triangles(&self) -> Option<Vec<[u32; 3]>> {
        let mut by_position: HashMap<[u64; 3], u32> = HashMap::new();
        let canonical: Vec<u32> = self
            .vertices
            .iter()
            .enumerate()
            .map(|(i, v)| *by_position.entry(weld_key(v)).or_insert(i as u32))
            .collect();
        let mut out = Vec::with_capacity(self.triangles.len());
        for t in &self.triangles {
            let mut w = [0u32; 3];
            for (wi, &ti) in w.iter_mut().zip(t) {
                *wi = *canonical.get(ti as usize)?;
            }
            if w[0] != w[1] && w[1] != w[2] && w[2] != w[0] {
                out.push(w);
            }
        }
        Some(out)
    }

    /// Signed enclosed volume, m^3: positive for a closed mesh with outward (counter-clockwise)
    /// triangles, negative if they are all inverted. Summed as tetrahedra from the first vertex
    /// rather than the origin, so a small part far from the origin loses no digits. NaN if an
    /// index is out of range. Only meaningful if [`TriMesh::is_closed`].
    ///
    /// ```
    /// use pickcell::geometry::{parse_mesh, MeshFormat};
    /// let tet = b"v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0 0 2\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    /// let m = parse_mesh(tet, MeshFormat::Obj, "tet.obj", 1.0).unwrap();
    /// assert!((m.signed_volume() - 8.0 / 6.0).abs() < 1e-15);
    /// ```
    pub fn signed_volume(&self) -> f64 {
        let Some(origin) = self.vertices.first() else {
            return 0.0;
        };
        let mut six_v = 0.0;
        for t in &self.triangles {
            let [Some(a), Some(b), Some(c)] = t.map(|i| self.vertices.get(i as usize)) else {
                return f64::NAN;
            };
            let (a, b, c) = (a - origin, b - origin, c - origin);
            six_v += a.dot(&b.cross(&c));
        }
        six_v / 6.0
    }

    /// Convex hull of the vertices; see [`super::convex_hull`].
    ///
    /// ```
    /// use pickcell::geometry::{parse_mesh, MeshFormat};
    /// let tet = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    /// let hull = parse_mesh(tet, MeshFormat::Obj, "tet.obj", 1.0).unwrap().convex_hull().unwrap();
    /// assert_eq!((hull.vertices.len(), hull.triangles.len()), (4, 4));
    /// ```
    pub fn convex_hull(&self) -> Result<super::ConvexHull, GeometryError> {
        super::convex_hull(&self.vertices)
    }
}
