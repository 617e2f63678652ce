//! The trapezoidal joint-space time model (paper 6.4).
//!
//! A joint that must travel `d` with speed limit `v` and acceleration limit `a` needs, at best,
//! `d / v + v / a` seconds when it reaches full speed (`d >= v^2 / a`: accelerate for `v / a`,
//! cruise, decelerate for `v / a`), and `2 sqrt(d / a)` when it does not (a triangle). A
//! straight joint-space motion takes as long as its slowest joint; the other joints are slowed
//! to finish together, each still with a trapezoid that respects its limits.

use crate::cell::JointLimits;
use crate::kinematics::JointVector;

/// Shortest time for one joint to travel `distance_rad` from rest to rest, seconds.
///
/// ```
/// use pickcell::motion::joint_time_s;
/// // full speed: 1 rad at 0.5 rad/s with 1 rad/s^2 takes 1 / 0.5 + 0.5 / 1 = 2.5 s
/// assert!((joint_time_s(1.0, 0.5, 1.0) - 2.5).abs() < 1e-12);
/// // triangle: 0.1 rad takes 2 sqrt(0.1 / 1)
/// assert!((joint_time_s(0.1, 0.5, 1.0) - 2.0 * 0.1f64.sqrt()).abs() < 1e-12);
/// ```
pub fn joint_time_s(distance_rad: f64, vmax_rad_s: f64, amax_rad_s2: f64) -> f64 {
    let d = distance_rad.abs();
    if d * amax_rad_s2 >= vmax_rad_s * vmax_rad_s {
        d / vmax_rad_s + vmax_rad_s / amax_rad_s2
    } else {
        2.0 * (d / amax_rad_s2).sqrt()
    }
}

/// The time of the straight joint-space motion `q0 -> q1`: that of its slowest joint.
pub fn motion_time_s(q0: &JointVector, q1: &JointVector, limits: &[JointLimits; 6]) -> f64 {
    (0..6)
        .map(|j| joint_time_s(q1[j] - q0[j], limits[j].vmax_rad_s, limits[j].amax_rad_s2))
        .fold(0.0, f64::max)
}

/// One joint's rest-to-rest trapezoid of a given duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointProfile {
    pub start_rad: f64,
    /// Signed travel.
    pub distance_rad: f64,
    /// Cruise speed (magnitude), rad/s.
    pub cruise_rad_s: f64,
    /// Acceleration used (magnitude), rad/s^2.
    pub accel_rad_s2: f64,
    pub duration_s: f64,
}

impl JointProfile {
    /// The trapezoid that travels `distance_rad` in exactly `duration_s` with acceleration
    /// `accel_rad_s2`; `duration_s` must be at least [`joint_time_s`] for these limits. The
    /// cruise speed solves `d = v (T - v / a)`, the smaller root.
    pub fn stretched(
        start_rad: f64,
        distance_rad: f64,
        duration_s: f64,
        accel_rad_s2: f64,
    ) -> JointProfile {
        let d = distance_rad.abs();
        let t = duration_s;
        let disc = (t * t - 4.0 * d / accel_rad_s2).max(0.0);
        let cruise = if d == 0.0 || t == 0.0 {
            0.0
        } else {
            0.5 * accel_rad_s2 * (t - disc.sqrt())
        };
        JointProfile {
            start_rad,
            distance_rad,
            cruise_rad_s: cruise,
            accel_rad_s2,
            duration_s,
        }
    }

    /// Position, speed and acceleration at time `t_s` (clamped to the motion).
    pub fn sample(&self, t_s: f64) -> (f64, f64, f64) {
        let sign = self.distance_rad.signum();
        if self.cruise_rad_s == 0.0 {
            return (
                self.start_rad
                    + if t_s >= self.duration_s {
                        self.distance_rad
                    } else {
                        0.0
                    },
                0.0,
                0.0,
            );
        }
        let t = t_s.clamp(0.0, self.duration_s);
        let (v, a) = (self.cruise_rad_s, self.accel_rad_s2);
        let ta = v / a;
        let end = self.duration_s;
        let (s, sd, sdd) = if t < ta {
            (0.5 * a * t * t, a * t, a)
        } else if t <= end - ta {
            (0.5 * a * ta * ta + v * (t - ta), v, 0.0)
        } else {
            let r = end - t;
            (self.distance_rad.abs() - 0.5 * a * r * r, a * r, -a)
        };
        (self.start_rad + sign * s, sign * sd, sign * sdd)
    }
}

/// A synchronised straight joint-space motion: every joint a trapezoid of the same duration.
#[derive(Debug, Clone, PartialEq)]
pub struct SyncedMotion {
    pub joints: [JointProfile; 6],
    pub duration_s: f64,
}

impl SyncedMotion {
    /// The fastest synchronised motion from `q0` to `q1` within `limits`.
    pub fn new(q0: &JointVector, q1: &JointVector, limits: &[JointLimits; 6]) -> SyncedMotion {
        let duration_s = motion_time_s(q0, q1, limits);
        let joints = std::array::from_fn(|j| {
            JointProfile::stretched(q0[j], q1[j] - q0[j], duration_s, limits[j].amax_rad_s2)
        });
        SyncedMotion { joints, duration_s }
    }

    /// Joint positions at `t_s`.
    pub fn position(&self, t_s: f64) -> JointVector {
        std::array::from_fn(|j| self.joints[j].sample(t_s).0)
    }
}

/// The time of the straight joint-space motion `q0 -> q1` when every joint follows one
/// common profile (`q(t) = q0 + (q1 - q0) s(t)`), so the motion stays on the straight line:
/// `s` is a trapezoid limited by the joint whose speed and acceleration limits bind it. With
/// equal limits on all joints (the paper's) it equals [`motion_time_s`]; otherwise it can be
/// longer, and it is the duration [`super::Trajectory::stop_and_go`] gives the segment.
///
/// ```
/// use pickcell::motion::{motion_time_s, straight_motion_time_s};
/// use pickcell::cell::JointLimits;
/// let l = JointLimits { name: "j".into(), lower_rad: -6.0, upper_rad: 6.0, vmax_rad_s: 0.2667, amax_rad_s2: 0.6667 };
/// let limits = std::array::from_fn(|_| l.clone());
/// let (a, b) = ([0.0; 6], [1.0, -0.3, 0.2, 0.0, 0.5, 0.05]);
/// assert!((straight_motion_time_s(&a, &b, &limits) - motion_time_s(&a, &b, &limits)).abs() < 1e-12);
/// ```
pub fn straight_motion_time_s(
    q0: &JointVector,
    q1: &JointVector,
    limits: &[JointLimits; 6],
) -> f64 {
    let (mut vs, mut acc) = (f64::INFINITY, f64::INFINITY);
    for j in 0..6 {
        let d = (q1[j] - q0[j]).abs();
        if d > 1e-15 {
            vs = vs.min(limits[j].vmax_rad_s / d);
            acc = acc.min(limits[j].amax_rad_s2 / d);
        }
    }
    if vs.is_finite() {
        joint_time_s(1.0, vs, acc)
    } else {
        0.0
    }
}
