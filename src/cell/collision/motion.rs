//! Checking a straight joint-space motion by conservative advancement.
//!
//! Two bounds on how fast a body's points move, both valid, the better one used:
//! - global: [`Body::reach_m_per_rad`] bounds the lever of every joint over all
//!   configurations, so `S = sum_j reach_j |q1_j - q0_j|` bounds how far the body moves over
//!   the whole motion (parameter t from 0 to 1);
//! - local: at the configuration just examined, the lever of joint j is at most the distance
//!   from the body's bounding sphere centre to joint j's axis plus the sphere's radius; it can
//!   grow only as fast as the later joints move the body relative to that axis (their global
//!   reach). Over a step tau the body moves at most `A tau + B tau^2 / 2`, with `A` the sum of
//!   today's levers times `|dq_j|` and `B` the growth term.
//!
//! For two bodies of the arm only the joints between them count. A pair found at distance `d`
//! at time `t` cannot come closer than `keep` before `t + tau`, where `tau` solves
//! "movement = d - keep" for the better bound; it is examined again only then. That
//! resolution follows from the geometry, not from a fixed joint step, and thin obstacles
//! cannot be tunnelled through.

use super::posed::Posed;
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
        let local = self.pair_local_terms(q0, q1);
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
            let posed = self.pose_some_bodies(&q, needed, true);
            for (p, next) in due.iter_mut().enumerate() {
                if *next > horizon {
                    continue;
                }
                let pair = self.pair_view(&posed, p);
                let (rate, growth) = local[p].rate_and_growth(&posed, &self.bodies);
                let bound = pair.lower_bound();
                let cheap = bound >= margin && bound - keep >= CHEAP_STEP * rate.min(sweep[p]);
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
                    let room = d - keep;
                    let global = room / sweep[p];
                    let local = 2.0 * room / (rate + (rate * rate + 2.0 * growth * room).sqrt());
                    t + global.max(local)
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

    /// Per checked pair, the distal body, the joints that move it relative to the other member,
    /// and the growth term `B` of the local bound (see the module doc).
    fn pair_local_terms(&self, q0: &JointVector, q1: &JointVector) -> Vec<LocalTerms> {
        let dq: [f64; 6] = std::array::from_fn(|j| (q1[j] - q0[j]).abs());
        let terms = |after_link: Option<usize>, b: usize| {
            let body = &self.bodies[b];
            let joints: [bool; 6] = std::array::from_fn(|j| {
                self.joint_links[j] <= body.link
                    && after_link.is_none_or(|a| self.joint_links[j] > a)
            });
            // the lever of joint j grows as the later joints move the body relative to its axis
            let growth = (0..6)
                .filter(|&j| joints[j])
                .map(|j| {
                    dq[j]
                        * (j + 1..6)
                            .filter(|&k| joints[k])
                            .map(|k| body.reach_m_per_rad[k] * dq[k])
                            .sum::<f64>()
                })
                .sum();
            LocalTerms {
                body: b,
                joints,
                dq,
                growth,
            }
        };
        let to_obstacles = self
            .pairs
            .body_obstacle
            .iter()
            .map(|&(b, _)| terms(None, usize::from(b)));
        let between = self
            .pairs
            .body_body
            .iter()
            .map(|&(a, b)| terms(Some(self.bodies[usize::from(a)].link), usize::from(b)));
        to_obstacles.chain(between).collect()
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

/// What the local bound of one pair needs besides the configuration.
struct LocalTerms {
    /// The body whose motion changes the pair's distance (the distal one).
    body: usize,
    /// The joints that move it relative to the pair's other member.
    joints: [bool; 6],
    /// `|q1_j - q0_j|`.
    dq: [f64; 6],
    /// `B`: how fast the levers can grow, per unit of the motion parameter.
    growth: f64,
}

impl LocalTerms {
    /// `A` (today's levers times `|dq|`) and `B` at the posed configuration.
    fn rate_and_growth(&self, posed: &Posed, bodies: &[Body]) -> (f64, f64) {
        let body = &bodies[self.body];
        let centre = posed.poses[self.body].transform_point(body.sphere_centre);
        let rate = (0..6)
            .filter(|&j| self.joints[j])
            .map(|j| {
                let (point, dir) = posed.axes[j];
                let off = centre - point;
                let lever = (off - dir * off.dot(dir)).length() + body.sphere_radius_m;
                lever * self.dq[j]
            })
            .sum();
        (rate, self.growth)
    }
}
