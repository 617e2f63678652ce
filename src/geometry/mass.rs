//! Mass properties of a closed triangle mesh of uniform density.
//!
//! Exact polyhedral integrals: the solid is the signed sum of tetrahedra (r, a, b, c) over
//! the triangles, with r a reference point near the mesh (its bounding-box centre). For a
//! tetrahedron with edge vectors A = [a b c] from r, the second moment is
//! `det(A) A C0 A^T`, where `C0 = (1/120) [[2,1,1],[1,2,1],[1,1,2]]` is the covariance of the
//! canonical tetrahedron (Blow and Binstock 2004, "How to find the inertia tensor (or other
//! mass properties) of a 3D solid body represented by a triangle mesh"); it expands to
//! `det/120 (a a^T + b b^T + c c^T + s s^T)`, s = a + b + c. Summing about r rather than the
//! origin keeps the digits of a 20 mm part placed 2 m away from the robot base.

use nalgebra::{Matrix3, Point3, Vector3};

use super::{GeometryError, TriMesh};

/// Volume, mass, centre of gravity and inertia tensor of a uniform solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume, m^3 (> 0).
    pub volume_m3: f64,
    /// `density * volume`, kg.
    pub mass_kg: f64,
    /// Centre of gravity, in the mesh's frame, metres.
    pub centre_of_gravity: Point3<f64>,
    /// Full inertia tensor about the centre of gravity, axes of the mesh's frame, kg m^2.
    /// Off-diagonal entries are the negated products of inertia (`I_xy = -∫ x y dm`), the
    /// convention of URDF and of physics engines.
    pub inertia_about_cog_kg_m2: Matrix3<f64>,
}

/// Mass properties of `mesh` filled with material of uniform `density_kg_m3`.
///
/// The mesh must be closed and consistently oriented ([`TriMesh::is_closed`]), or the
/// integrals are meaningless; a non-positive volume means the triangles are inverted
/// (clockwise seen from outside), which this reports rather than silently negating, because a
/// flipped mesh usually has flipped normals for collision and silhouette work too.
///
/// ```
/// use pickcell::geometry::{mass_properties, parse_mesh, MeshFormat};
/// // Unit right tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1), scaled to 10 mm.
/// let tet = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
/// let mesh = parse_mesh(tet, MeshFormat::Obj, "tet.obj", 0.01).unwrap();
/// let mp = mass_properties(&mesh, 1000.0).unwrap();
/// assert!((mp.volume_m3 - 1e-6 / 6.0).abs() < 1e-21);
/// assert!((mp.centre_of_gravity.x - 0.0025).abs() < 1e-15); // a quarter of the leg
/// // I_xx about the CoG: rho (∫(y²+z²) dV - V (ȳ²+z̄²)) = rho L^5 (1/30 - 1/48) = m 3 L^2 / 40.
/// let m = mp.mass_kg;
/// assert!((mp.inertia_about_cog_kg_m2[(0, 0)] - m * 3.0 * 1e-4 / 40.0).abs() < 1e-18);
/// ```
pub fn mass_properties(
    mesh: &TriMesh,
    density_kg_m3: f64,
) -> Result<MassProperties, GeometryError> {
    if !(density_kg_m3.is_finite() && density_kg_m3 > 0.0) {
        return Err(GeometryError::InvalidDensity {
            value: density_kg_m3,
        });
    }
    if let Some(index) = mesh
        .vertices
        .iter()
        .position(|v| !v.iter().all(|c| c.is_finite()))
    {
        return Err(GeometryError::NonFinitePoint { index });
    }
    for (triangle, t) in mesh.triangles.iter().enumerate() {
        if let Some(&index) = t.iter().find(|&&i| i as usize >= mesh.vertices.len()) {
            return Err(GeometryError::InvalidIndex {
                triangle,
                index,
                vertex_count: mesh.vertices.len(),
            });
        }
    }
    if mesh.triangles.is_empty() {
        return Err(GeometryError::NoTriangles {
            file: "mesh".into(),
            degenerate: 0,
        });
    }
    if let Some((boundary_edges, bad_edges, first_edge)) = mesh.edge_defects() {
        return Err(GeometryError::NotClosed {
            boundary_edges,
            bad_edges,
            first_edge,
        });
    }

    let (lo, hi) = mesh.aabb();
    let r = nalgebra::center(&lo, &hi);
    let mut six_v = 0.0;
    let mut first = Vector3::zeros(); // sum of det * s
    let mut second = Matrix3::zeros(); // sum of det * (a a^T + b b^T + c c^T + s s^T)
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize] - r);
        let det = a.dot(&b.cross(&c));
        let s = a + b + c;
        six_v += det;
        first += s * det;
        second +=
            (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose()) * det;
    }
    let volume = six_v / 6.0;
    if volume.is_nan() || volume <= 0.0 {
        return Err(GeometryError::NonPositiveVolume { volume_m3: volume });
    }
    if !volume.is_finite() {
        return Err(GeometryError::NonFiniteResult { what: "volume" });
    }
    let cog_rel = first / 24.0 / volume;
    // Second moment about r, then shifted to the CoG (parallel axis for covariances).
    let cov_cog = second / 120.0 - cog_rel * cog_rel.transpose() * volume;
    let inertia = (Matrix3::identity() * cov_cog.trace() - cov_cog) * density_kg_m3;
    if !(cog_rel.iter().all(|c| c.is_finite()) && inertia.iter().all(|c| c.is_finite())) {
        return Err(GeometryError::NonFiniteResult { what: "inertia" });
    }
    Ok(MassProperties {
        volume_m3: volume,
        mass_kg: volume * density_kg_m3,
        centre_of_gravity: r + cog_rel,
        inertia_about_cog_kg_m2: (inertia + inertia.transpose()) * 0.5,
    })
}
