//! Checking a straight joint-space motion by conservative advancement.
//!
//! For each body, [`Body::reach_m_per_rad`] bounds how far any of its points moves per radian
//! of each joint, so `sum_j reach_j |q1_j - q0_j|` bounds how far it moves over the whole
//! motion; for two bodies of the arm only the joints between them count. A pair found at
//! distance `d` at time `t` cannot come closer than `keep` before `t + (d - keep) / sweep`,
//! so it is examined again only then. That resolution follows from the geometry, not from
//! a fixed joint step, and thin obstacles cannot be tunnelled through.

use super::{Body, CollisionPair, CollisionWorld, MotionCheck};
use crate::kinematics::JointVector;

/// Below this advance per step a motion check would crawl: it gives up and reports the motion
/// as not provably free.
const MIN_ADVANCE_M: f64 = 1.0e-4;
/// Fraction of a motion below which the exact distance is computed rather than stepping on a
/// bounding-box bound (the exact distance is larger, so it allows a longer step).
const CHEAP_STEP: f64 = 0.02;
/// Evaluations of the robot pose allowed in one motion check before it gives up.
const MAX_MOTION_EVALUATIONS: u32 = 200_000;

impl CollisionWorld {
    /// Checks the straight joint-space motion `q0 -> q1`: every examined pose keeps
    /// `margin_m` from everything, and every pose in between at least `margin_m / 2`.
    pub fn check_motion(&self, q0: &JointVector, q1: &JointVector, margin_m: f64) -> MotionCheck {
        if q0.iter().chain(q1.iter()).any(|v| !v.is_finite()) {
            return MotionCheck::Collides {
                t: 0.0,
                pair: CollisionPair {
                    a: "robot".into(),
                    b: "invalid joint values".into(),
                },
                evaluations: 0,
            };
        }
        let margin = margin_m;
        let keep = margin * 0.5;
        let sweep = self.pair_sweeps(q0, q1);
        let bodies_of: Vec<u32> = (0..sweep.len()).map(|p| self.pair_body_mask(p)).collect();
        let mut due = vec![0.0f64; sweep.len()];
        let mut t = 0.0f64;
        // Pairs due before `horizon` are examined together with the one due now: examining
        // early is always safe and saves evaluating the arm at many close times.
        let mut horizon = 0.0f64;
        let mut evaluations = 0u32;
        loop {
            evaluations += 1;
            if evaluations > MAX_MOTION_EVALUATIONS {
                return MotionCheck::Undecided { t, evaluations };
            }
            let q: JointVector = std::array::from_fn(|j| q0[j] + (q1[j] - q0[j]) * t);
            let needed = due
                .iter()
                .zip(&bodies_of)
                .filter(|(next, _)| **next <= horizon)
                .fold(0u32, |m, (_, b)| m | b);
            let posed = self.pose_some_bodies(&q, needed);
            for (p, next) in due.iter_mut().enumerate() {
                if *next > horizon {
                    continue;
                }
                let pair = self.pair_view(&posed, p);
                let bound = pair.lower_bound();
                let cheap = bound >= margin && bound - keep >= CHEAP_STEP * sweep[p];
                let d = if cheap { bound } else { pair.distance() };
                if d < margin {
                    return MotionCheck::Collides {
                        t,
                        pair: pair.names(),
                        evaluations,
                    };
                }
                *next = if sweep[p] <= 0.0 {
                    f64::INFINITY
                } else if d - keep < MIN_ADVANCE_M {
                    return MotionCheck::Undecided { t, evaluations };
                } else {
                    t + (d - keep) / sweep[p]
                };
            }
            let next_t = due.iter().copied().fold(f64::INFINITY, f64::min);
            if next_t > 1.0 {
                return MotionCheck::Free { evaluations };
            }
            horizon = next_t + 0.5 * (next_t - t);
            t = next_t;
        }
    }

    /// Per checked pair, a bound on how much its distance can change over the motion.
    fn pair_sweeps(&self, q0: &JointVector, q1: &JointVector) -> Vec<f64> {
        let dq: [f64; 6] = std::array::from_fn(|j| (q1[j] - q0[j]).abs());
        let body_sweep = |b: &Body| -> f64 { (0..6).map(|j| b.reach_m_per_rad[j] * dq[j]).sum() };
        // b's points as seen from a's link move only through the joints between them.
        let relative_sweep = |a: &Body, b: &Body| -> f64 {
            (0..6)
                .filter(|&j| self.joint_links[j] > a.link && self.joint_links[j] <= b.link)
                .map(|j| b.reach_m_per_rad[j] * dq[j])
                .sum()
        };
        let to_obstacles = self
            .pairs
            .body_obstacle
            .iter()
            .map(|&(b, _)| body_sweep(&self.bodies[usize::from(b)]));
        let between_bodies = self.pairs.body_body.iter().map(|&(a, b)| {
            relative_sweep(&self.bodies[usize::from(a)], &self.bodies[usize::from(b)])
        });
        to_obstacles.chain(between_bodies).collect()
    }
}
