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
//!
//! What makes it fast (the benchmark's 1 rad edges in the default cell: 0.18 of the time of
//! examining each pair at its own pose with box bounds and full GJK distances, 39.7 us against
//! 224.8 us per edge measured back to back on the shared 2-core machine, 0.17 under heavier
//! load; 10 poses and about 540 pair looks per edge instead of 120 and 620, the same verdict
//! on every edge):
//! - the bounds are computed per mover (a body and the joints that move it relative to the
//!   other member, see [`super::sweep`]), some 60 for 376 pairs, and the levers once per body
//!   and pose;
//! - one pose serves every pair due within the next step's length: looking at a pair early is
//!   always safe (its clear-until time is the later of the old and the new one), and a pose
//!   (FK, axes, levers) costs more than a cheap look;
//! - the cheapest distance bound that allows a step of [`CHEAP_STEP`] or one to the end of
//!   the motion is used: the body's sphere against the obstacle's box or the other sphere,
//!   then the boxes, then GJK asked only "is the distance at least what this step needs?"
//!   ([`bound_distance`]): every support query gives a proven lower bound, and the query
//!   along the pair's separating direction from its last look, with its own hill-climbing
//!   starts, usually answers it at once;
//! - pairs moved by one or two joints (the shoulder and the upper arm against the worktable,
//!   the base against the upper arm's shoulder end, the forearm's wrist end against the
//!   second wrist link), which stay within centimetres through most motions, are skipped
//!   while their joint angle stays where a table over that joint proves the half margin
//!   ([`super::joint_map`]). The tables are built when a motion check first finds such a
//!   pair close, once per world and pair of solids (some 0.1 s in all for the default cell's
//!   85 pairs; a new gripper opening or carried part rebuilds only the pairs it changes).
//!
//! [`Body::reach_m_per_rad`]: super::Body::reach_m_per_rad

use parry3d_f64::glamx::DVec3;

use super::gjk::{Goal, Hinted, bound_distance};
use super::joint_map::JointMap;
use super::sweep::{EdgeBounds, Snapshot};
use super::{CollisionPair, CollisionWorld, MotionCheck};
use crate::kinematics::JointVector;

/// Below this advance per step a motion check would crawl: it gives up and reports the motion
/// as not provably free.
const MIN_ADVANCE_M: f64 = 1.0e-4;
/// Fraction of a motion below which a tighter distance bound is computed rather than stepping
/// on a cheaper one (the tighter bound is larger, so it allows a longer step).
const CHEAP_STEP: f64 = 0.08;
/// GJK stops once its bounds on a distance agree to this fraction of the room they leave.
const PRECISION: f64 = 0.1;
/// A pair examined before is settled by GJK's first bound that allows this fraction of its
/// previous step.
const REPEAT_STEP: f64 = 0.8;
/// Evaluations of the robot pose allowed in one motion check before it gives up.
const MAX_MOTION_EVALUATIONS: u32 = 200_000;

/// One checked pair during a motion check.
#[derive(Clone, Copy)]
struct PairState {
    /// The separating direction found last (cell frame, first member towards the second).
    dir: DVec3,
    /// Where the support searches of the two members ended last.
    hints: [u32; 2],
    /// The step GJK's bound allowed last time (0 before).
    step: f64,
}

/// What examining a pair at one pose gives.
enum Exam {
    /// Its distance bound and the step it allows.
    Clear { step: f64, room: f64 },
    /// Closer than the margin.
    Collides,
}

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
        let edge = EdgeBounds::new(self, q0, q1);
        let mut snap = Snapshot::new(self, CHEAP_STEP);
        let mut state = vec![
            PairState {
                dir: DVec3::ZERO,
                hints: [0, 0],
                step: 0.0,
            };
            self.pair_total()
        ];
        // pairs not yet proven clear to the end of the motion, with the time each is clear
        // until (kept together: every pose scans them all)
        let mut active: Vec<(f64, u16)> = (0..self.pair_total() as u16).map(|p| (0.0, p)).collect();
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
            snap.set(self, &q, t);
            for entry in active.iter_mut().filter(|(due, _)| *due <= horizon) {
                let p = usize::from(entry.1);
                let m = usize::from(self.pairs.pair_mover[p]);
                let mapped = match self.pairs.maps[p].maps.get() {
                    Some(maps) if !maps.is_empty() => mapped_until(maps, q0, q1, t, keep),
                    _ => t,
                };
                entry.0 = if edge.still(m) {
                    f64::INFINITY
                } else if mapped > t {
                    entry.0.max(mapped)
                } else {
                    match self.examine(&mut snap, &edge, p, &mut state[p], margin) {
                        Exam::Collides => {
                            return MotionCheck::Collides {
                                t,
                                pair: self.pair_names(p),
                                evaluations,
                            };
                        }
                        Exam::Clear { room, .. } if room < MIN_ADVANCE_M => {
                            return MotionCheck::Undecided { t, evaluations };
                        }
                        Exam::Clear { step, .. } => entry.0.max(t + step),
                    }
                };
            }
            // a tight second pass: drop the pairs clear to the end, find the next one due
            active.retain(|(due, _)| *due <= 1.0);
            let next_t = active.iter().fold(f64::INFINITY, |m, (due, _)| m.min(*due));
            if active.is_empty() {
                return MotionCheck::Free { evaluations };
            }
            horizon = next_t + (next_t - t);
            t = next_t;
        }
    }

    /// Examines pair `p` at the snapshot's pose: the cheapest distance bound that
    /// allows a useful step, or a collision.
    fn examine(
        &self,
        snap: &mut Snapshot,
        edge: &EdgeBounds,
        p: usize,
        s: &mut PairState,
        margin: f64,
    ) -> Exam {
        let keep = 0.5 * margin;
        let m = usize::from(self.pairs.pair_mover[p]);
        let now = snap.mover(self, edge, m);
        let clear = |lower: f64| {
            let room = lower - keep;
            let step = if room >= now.to_finish {
                f64::INFINITY
            } else {
                edge.step(m, now.rate, room)
            };
            Exam::Clear { step, room }
        };
        // a step of CHEAP_STEP or one to the end of the motion is long enough
        let enough =
            |lower: f64| lower >= margin && lower - keep >= now.to_finish.min(now.in_cheap_step);
        let warm = s.dir != DVec3::ZERO;
        let n_bo = self.pairs.body_obstacle.len();
        // the two solids, as (shape, pose), and the best lower bound so far
        let (a_shape, a_pose, b_shape, b_pose, lower) = if p < n_bo {
            let (b, o) = self.pairs.body_obstacle[p];
            let (b, o) = (usize::from(b), usize::from(o));
            let (body, obstacle) = (&self.bodies[b], &self.obstacles[o]);
            let mut lower =
                obstacle.obb.distance_to_point(snap.centre(self, edge, b)) - body.sphere_radius_m;
            if lower - keep < now.to_finish && self.pairs.movers[m].joints.count_ones() <= 2 {
                // near the shoulder, where a joint map is cheap and exact: build it for next time
                self.joint_maps(p);
            }
            if enough(lower) {
                return clear(lower);
            }
            if !warm {
                let (obb, aabb) = snap.boxes(self, b);
                let d = aabb.distance(&obstacle.aabb);
                lower = lower.max(if d > 0.0 {
                    d
                } else {
                    obb.separation(&obstacle.obb)
                });
                if enough(lower) {
                    return clear(lower);
                }
            }
            (
                &*body.shape,
                *snap.pose(self, b),
                &*obstacle.shape,
                obstacle.pose,
                lower,
            )
        } else {
            let (a, b) = self.pairs.body_body[p - n_bo];
            let (a, b) = (usize::from(a), usize::from(b));
            let (body_a, body_b) = (&self.bodies[a], &self.bodies[b]);
            let mut lower = (snap.centre(self, edge, a) - snap.centre(self, edge, b)).length()
                - body_a.sphere_radius_m
                - body_b.sphere_radius_m;
            if enough(lower) {
                return clear(lower);
            }
            if !warm {
                let (obb_a, aabb_a) = snap.boxes(self, a);
                let (obb_a, aabb_a) = (*obb_a, *aabb_a);
                let (obb_b, aabb_b) = snap.boxes(self, b);
                let d = aabb_a.distance(aabb_b);
                lower = lower.max(if d > 0.0 { d } else { obb_a.separation(obb_b) });
                if enough(lower) {
                    return clear(lower);
                }
            }
            (
                &*body_a.shape,
                *snap.pose(self, a),
                &*body_b.shape,
                *snap.pose(self, b),
                lower,
            )
        };
        // Enough for GJK: a step to the end, or, when the pair was examined before, nearly as
        // long a step as last time (its distance bound then was tight).
        let wanted = if warm {
            now.to_finish
                .min(edge.movement(m, now.rate, REPEAT_STEP * s.step))
        } else {
            now.to_finish
        };
        // a pair close enough for GJK: worth its distance maps
        self.joint_maps(p);
        let (ga, gb) = (
            Hinted::new(a_shape, s.hints[0]),
            Hinted::new(b_shape, s.hints[1]),
        );
        let found = bound_distance(
            &a_pose,
            &ga,
            &b_pose,
            &gb,
            s.dir,
            Goal {
                enough: (keep + wanted).max(margin),
                below: margin,
                keep,
                precision: PRECISION,
            },
        );
        s.dir = found.dir;
        s.hints = [ga.hint(), gb.hint()];
        let lower = lower.max(found.lower);
        let exam = if lower >= margin {
            clear(lower)
        } else if found.upper < margin {
            Exam::Collides
        } else {
            // between the bounds: settle it with the exact distance, as a configuration check
            let d = super::distance(
                &a_pose,
                a_shape.support_map(),
                &b_pose,
                b_shape.support_map(),
            );
            if d < margin { Exam::Collides } else { clear(d) }
        };
        if let Exam::Clear { step, .. } = exam {
            s.step = step;
        }
        exam
    }
}

/// The time up to which a pair's distance maps prove it clear (`t` when they do not).
fn mapped_until(maps: &[JointMap], q0: &JointVector, q1: &JointVector, t: f64, keep: f64) -> f64 {
    maps.iter()
        .map(|map| map.clear_until(q0[map.joint], q1[map.joint], t, keep))
        .fold(t, f64::max)
}
