//! The configuration space (OMPL's `StateSpace`): the six joints within their position
//! limits, the time metric, straight-line interpolation and uniform sampling.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::cell::JointLimits;
use crate::kinematics::JointVector;

/// What a planner needs to know about the space it searches.
pub trait StateSpace {
    /// A metric: symmetric, zero only for equal states, obeying the triangle inequality.
    fn distance(&self, a: &JointVector, b: &JointVector) -> f64;
    /// The state a fraction `t` in [0, 1] of the way from `a` to `b`.
    fn interpolate(&self, a: &JointVector, b: &JointVector, t: f64) -> JointVector;
    /// Whether `q` is finite and inside the bounds.
    fn satisfies_bounds(&self, q: &JointVector) -> bool;
    /// A state drawn uniformly within the sampling bounds.
    fn sample_uniform(&self, rng: &mut ChaCha8Rng) -> JointVector;
    /// The position bounds `(lower, upper)` per joint.
    fn bounds(&self) -> [(f64, f64); 6];
}

/// The arm's joint space with the time metric: the distance between two configurations is
/// the time the slowest joint needs at full speed, `max_j |b_j - a_j| / vmax_j` (seconds), a
/// lower bound of the motion time (the paper's trapezoids add the acceleration time).
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpace {
    limits: [JointLimits; 6],
    /// Where uniform samples are drawn: the limits, narrowed to one turn about zero for
    /// joints that may turn more (the 2*pi copies are the same arm pose; a roadmap is better
    /// spent on distinct poses).
    sampling: [(f64, f64); 6],
}

impl JointSpace {
    /// The space of `limits`.
    pub fn new(limits: &[JointLimits; 6]) -> JointSpace {
        let sampling = std::array::from_fn(|j| {
            let l = &limits[j];
            let pi = std::f64::consts::PI;
            (l.lower_rad.max(-pi), l.upper_rad.min(pi))
        });
        JointSpace {
            limits: limits.clone(),
            sampling,
        }
    }

    /// The limits the space was made from.
    pub fn limits(&self) -> &[JointLimits; 6] {
        &self.limits
    }
}

impl StateSpace for JointSpace {
    fn distance(&self, a: &JointVector, b: &JointVector) -> f64 {
        (0..6)
            .map(|j| (b[j] - a[j]).abs() / self.limits[j].vmax_rad_s)
            .fold(0.0, f64::max)
    }

    fn interpolate(&self, a: &JointVector, b: &JointVector, t: f64) -> JointVector {
        std::array::from_fn(|j| a[j] + (b[j] - a[j]) * t)
    }

    fn satisfies_bounds(&self, q: &JointVector) -> bool {
        q.iter()
            .zip(&self.limits)
            .all(|(v, l)| v.is_finite() && *v >= l.lower_rad && *v <= l.upper_rad)
    }

    fn sample_uniform(&self, rng: &mut ChaCha8Rng) -> JointVector {
        std::array::from_fn(|j| {
            let (lo, hi) = self.sampling[j];
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        })
    }

    fn bounds(&self) -> [(f64, f64); 6] {
        std::array::from_fn(|j| (self.limits[j].lower_rad, self.limits[j].upper_rad))
    }
}
