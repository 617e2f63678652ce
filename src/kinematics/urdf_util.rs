//! Small URDF helpers shared by [`super::SerialChain`] and [`super::KinematicTree`].

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{Joint, JointType};

use super::KinematicsError;

/// The joint origin (parent link frame -> joint frame) as an isometry.
///
/// URDF `rpy` is fixed-axis roll-pitch-yaw, `R = Rz(yaw) * Ry(pitch) * Rx(roll)`, which is
/// exactly nalgebra's `from_euler_angles(roll, pitch, yaw)`.
pub(crate) fn joint_origin(joint: &Joint) -> Result<Isometry3<f64>, KinematicsError> {
    let xyz = joint.origin.xyz.0;
    let rpy = joint.origin.rpy.0;
    if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
        return Err(KinematicsError::NonFiniteOrigin {
            joint: joint.name.clone(),
            xyz,
            rpy,
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// The normalised joint axis, in the joint frame.
pub(crate) fn joint_axis(joint: &Joint) -> Result<Unit<Vector3<f64>>, KinematicsError> {
    let a = joint.axis.xyz.0;
    let v = Vector3::new(a[0], a[1], a[2]);
    let norm = v.norm();
    if !norm.is_finite() || norm < 1e-12 {
        return Err(KinematicsError::ZeroAxis {
            joint: joint.name.clone(),
            axis: a,
        });
    }
    Ok(Unit::new_unchecked(v / norm))
}

/// The URDF spelling of a joint type, for error messages.
pub(crate) fn joint_type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

/// Rotation by `angle` about the unit `axis`, built from half-angle sine/cosine directly.
#[inline]
pub(crate) fn axis_rotation(axis: &Unit<Vector3<f64>>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        c,
        s * axis.x,
        s * axis.y,
        s * axis.z,
    ))
}
