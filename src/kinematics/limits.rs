//! Joint limits and their sanity check.

use std::f64::consts::PI;

use super::KinematicsError;

/// Largest revolute position limit magnitude accepted as plausible, rad.
///
/// UR joints are limited to +-2*pi (+-360 deg); a few robots allow +-4*pi (two turns). Anything
/// beyond is taken as a unit mistake: a limit of "360" read as radians is 57 turns.
pub const MAX_PLAUSIBLE_REVOLUTE_LIMIT_RAD: f64 = 4.0 * PI;

/// Position and velocity limits of one revolute joint, as read from the URDF `<limit>` tag.
///
/// Continuous joints get `lower_rad = -inf`, `upper_rad = +inf` (URDF ignores their position
/// limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// Lower position limit, rad.
    pub lower_rad: f64,
    /// Upper position limit, rad.
    pub upper_rad: f64,
    /// Velocity limit, rad/s.
    pub velocity_rad_s: f64,
}

/// Checks revolute position limits `(lower, upper)` in rad, one pair per joint.
///
/// Rejects NaN or infinite values and `lower > upper` ([`KinematicsError::InvalidLimits`]),
/// and any `|limit| > 4*pi` ([`KinematicsError::ImplausibleLimit`]), whose message suggests
/// that degrees were given: configuration files written by hand often copy the pendant's
/// degrees, and a silent 57x too wide limit would let the planner use joint angles the
/// controller then refuses. Joints are named `#0`, `#1`, ... in the errors.
///
/// ```
/// use pickcell::kinematics::{check_joint_limits_plausible, KinematicsError};
/// let tau = std::f64::consts::TAU;
/// assert!(check_joint_limits_plausible(&[(-tau, tau); 6]).is_ok());
/// let err = check_joint_limits_plausible(&[(-360.0, 360.0)]).unwrap_err();
/// assert!(matches!(err, KinematicsError::ImplausibleLimit { value, .. } if value == -360.0));
/// assert!(err.to_string().contains("degrees"));
/// ```
pub fn check_joint_limits_plausible(limits: &[(f64, f64)]) -> Result<(), KinematicsError> {
    for (i, &(lower, upper)) in limits.iter().enumerate() {
        check_revolute_limit(&format!("#{i}"), lower, upper, f64::NAN)?;
    }
    Ok(())
}

/// The check behind [`check_joint_limits_plausible`] for one named joint. `velocity` is only
/// reported in the error (NaN when not applicable) unless it is given and not finite/negative.
pub(crate) fn check_revolute_limit(
    joint: &str,
    lower: f64,
    upper: f64,
    velocity: f64,
) -> Result<(), KinematicsError> {
    let invalid = || KinematicsError::InvalidLimits {
        joint: joint.to_string(),
        lower,
        upper,
        velocity,
    };
    if !lower.is_finite() || !upper.is_finite() {
        return Err(invalid());
    }
    for value in [lower, upper] {
        if value.abs() > MAX_PLAUSIBLE_REVOLUTE_LIMIT_RAD {
            return Err(KinematicsError::ImplausibleLimit {
                joint: joint.to_string(),
                value,
            });
        }
    }
    if lower > upper {
        return Err(invalid());
    }
    let velocity_ok = velocity.is_nan() || (velocity.is_finite() && velocity >= 0.0);
    if !velocity_ok {
        return Err(invalid());
    }
    Ok(())
}
