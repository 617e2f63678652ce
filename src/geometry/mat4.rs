//! Rigid transforms as row-major 4x4 matrices, the form JSON files (ground truth, perception
//! results) carry them in.

use nalgebra::{Isometry3, Matrix4};

/// A row-major 4x4 homogeneous matrix.
pub type Mat4 = [[f64; 4]; 4];

/// The row-major 4x4 matrix of a rigid transform.
pub fn mat4(t: &Isometry3<f64>) -> Mat4 {
    let m = t.to_homogeneous();
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The rigid transform of a row-major 4x4 matrix (its rotation block re-orthonormalised, so a
/// round trip through decimal text stays a rotation). `None` when it is not finite.
pub fn iso_from_mat4(m: &Mat4) -> Option<Isometry3<f64>> {
    let h = Matrix4::from_fn(|i, j| m[i][j]);
    if !h.iter().all(|v| v.is_finite()) {
        return None;
    }
    let r = nalgebra::Rotation3::from_matrix(&h.fixed_view::<3, 3>(0, 0).into_owned());
    let t = nalgebra::Translation3::new(h[(0, 3)], h[(1, 3)], h[(2, 3)]);
    Some(Isometry3::from_parts(t, r.into()))
}
