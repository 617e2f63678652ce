//! Validity of states and motions (OMPL's `StateValidityChecker` and `MotionValidator`),
//! backed by the collision world with a safety margin. Planners see only these traits.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::cell::{CollisionPair, CollisionWorld, MotionCheck};
use crate::kinematics::JointVector;

/// Is a single state allowed?
pub trait StateValidityChecker {
    fn is_valid(&self, q: &JointVector) -> bool;
    /// Why `q` is not valid, for reports (`None` when it is).
    fn why_invalid(&self, q: &JointVector) -> Option<String>;
}

/// Is the straight motion between two states allowed? Counts what it was asked.
pub trait MotionValidator {
    fn check_motion(&self, a: &JointVector, b: &JointVector) -> bool;
    /// (valid, invalid) motions checked so far.
    fn counts(&self) -> (u64, u64);
}

/// A collision world with a margin, as both checkers (shareable between threads: the
/// roadmap's edges are checked in parallel). Joint limits are the space's business
/// ([`super::StateSpace::satisfies_bounds`]); here only collisions count.
#[derive(Debug)]
pub struct WorldValidity {
    pub world: CollisionWorld,
    pub margin_m: f64,
    valid: AtomicU64,
    invalid: AtomicU64,
}

impl Clone for WorldValidity {
    fn clone(&self) -> Self {
        WorldValidity::new(self.world.clone(), self.margin_m)
    }
}

impl WorldValidity {
    pub fn new(world: CollisionWorld, margin_m: f64) -> WorldValidity {
        WorldValidity {
            world,
            margin_m,
            valid: AtomicU64::new(0),
            invalid: AtomicU64::new(0),
        }
    }

    /// The first pair too close at `q`.
    pub fn first_collision(&self, q: &JointVector) -> Option<CollisionPair> {
        self.world.first_collision(q, self.margin_m)
    }
}

impl StateValidityChecker for WorldValidity {
    fn is_valid(&self, q: &JointVector) -> bool {
        q.iter().all(|v| v.is_finite()) && self.world.is_free(q, self.margin_m)
    }

    fn why_invalid(&self, q: &JointVector) -> Option<String> {
        if !q.iter().all(|v| v.is_finite()) {
            return Some("a joint value is not a number".into());
        }
        self.first_collision(q).map(|p| {
            format!(
                "in collision ({p}) at the {:.1} mm margin",
                self.margin_m * 1e3
            )
        })
    }
}

/// Poses along a motion tested one by one before the motion is checked whole, in this
/// order of the fraction travelled (a blocked motion is usually refuted by one of them at a
/// fraction of the cost of conservative advancement up to the obstacle).
const PROBES: [f64; 7] = [0.5, 0.25, 0.75, 0.125, 0.375, 0.625, 0.875];

impl MotionValidator for WorldValidity {
    fn check_motion(&self, a: &JointVector, b: &JointVector) -> bool {
        // a probe closer than the margin is what the whole check would also call a collision
        let refuted = PROBES.iter().any(|&t| {
            let q: JointVector = std::array::from_fn(|j| a[j] + (b[j] - a[j]) * t);
            !self.world.is_free(&q, self.margin_m)
        });
        let free = !refuted
            && matches!(
                self.world.check_motion(a, b, self.margin_m),
                MotionCheck::Free { .. }
            );
        let c = if free { &self.valid } else { &self.invalid };
        c.fetch_add(1, Ordering::Relaxed);
        free
    }

    fn counts(&self) -> (u64, u64) {
        (
            self.valid.load(Ordering::Relaxed),
            self.invalid.load(Ordering::Relaxed),
        )
    }
}
