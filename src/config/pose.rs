//! Conversions between the config's pose notation and nalgebra isometries.

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};

use super::schema::PoseSpec;

/// The isometry of a [`PoseSpec`]: translate by `xyz_m`, rotate by URDF roll-pitch-yaw.
///
/// ```
/// use pickcell::config::{iso_from_pose, schema::PoseSpec};
/// let t = iso_from_pose(&PoseSpec { xyz_m: [1.0, 0.0, 0.0], rpy_deg: [0.0, 0.0, 90.0] });
/// let p = t * nalgebra::Point3::new(1.0, 0.0, 0.0);
/// assert!((p - nalgebra::Point3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
/// ```
pub fn iso_from_pose(pose: &PoseSpec) -> Isometry3<f64> {
    let [r, p, y] = pose.rpy_deg.map(f64::to_radians);
    Isometry3::from_parts(
        Translation3::new(pose.xyz_m[0], pose.xyz_m[1], pose.xyz_m[2]),
        UnitQuaternion::from_euler_angles(r, p, y),
    )
}

/// Roll, pitch, yaw (radians, URDF convention) of a rotation, for printing poses back.
pub fn rpy_from_rotation(rotation: &UnitQuaternion<f64>) -> [f64; 3] {
    let (r, p, y) = Rotation3::from(*rotation).euler_angles();
    [r, p, y]
}
