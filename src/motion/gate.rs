//! The last safety gate: a check of a finished trajectory, independent of the planner that
//! made it, just before it is handed on. It trusts nothing the planner knew: it reads the
//! trajectory's pieces as they will be executed and checks, against the world as it is now
//! (carried part included) and with the safety distance,
//! - that the pieces join up (no jump in position or speed), start where the robot is and
//!   end at rest;
//! - every joint's position, speed and acceleration limits, exactly (a piece has constant
//!   acceleration, so its extremes are at its ends or at its turning point);
//! - collisions along the whole motion, by the collision world's conservative advancement on
//!   the straight stretches (a bound on how far any robot point moves between the examined
//!   poses, never a fixed joint step). A curved piece is cut into chords whose distance from
//!   the curve, bounded through the bodies' reach per radian, is added to the margin.
//!
//! **Which distance.** The planner keeps the safety distance at every pose it examines and,
//! by its motion bounds, half of it everywhere in between: half the safety distance is what
//! the whole motion is proven to keep. The gate refuses any pose it finds closer than that
//! (`guaranteed_m`), so it never refuses a motion the planner proved, and proves by itself
//! that every pose keeps at least half of `guaranteed_m` (the same conservative advancement,
//! run afresh on the trajectory as it will be executed).

use crate::cell::{CollisionPair, CollisionWorld, JointLimits, MotionCheck};
use crate::kinematics::JointVector;

use super::trajectory::Trajectory;

/// Relative slack on limits (rounding of the profile arithmetic).
const LIMIT_SLACK: f64 = 1e-9;
/// Positions and speeds closer than this join up.
const JOIN_TOLERANCE: f64 = 1e-9;
/// Largest distance of a chord from the curved piece it stands for, metres.
const CHORD_DEVIATION_M: f64 = 2e-4;

/// Why a trajectory is refused.
#[derive(Debug, Clone, PartialEq)]
pub enum GateFault {
    Empty,
    NotFinite {
        piece: usize,
    },
    StartsElsewhere {
        max_difference_rad: f64,
    },
    Discontinuous {
        piece: usize,
    },
    DoesNotEndAtRest,
    Position {
        joint: usize,
        t_s: f64,
        value_rad: f64,
    },
    Speed {
        joint: usize,
        t_s: f64,
        value_rad_s: f64,
    },
    Acceleration {
        joint: usize,
        t_s: f64,
        value_rad_s2: f64,
    },
    Collision {
        t_s: f64,
        pair: CollisionPair,
    },
    Undecided {
        t_s: f64,
    },
}

impl std::fmt::Display for GateFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GateFault::Empty => write!(f, "the trajectory has no motion"),
            GateFault::NotFinite { piece } => write!(f, "piece {piece} holds a non-finite value"),
            GateFault::StartsElsewhere { max_difference_rad } => write!(
                f,
                "starts {max_difference_rad:.4} rad away from where the robot is"
            ),
            GateFault::Discontinuous { piece } => {
                write!(f, "piece {piece} does not continue the one before")
            }
            GateFault::DoesNotEndAtRest => write!(f, "does not end at rest"),
            GateFault::Position {
                joint,
                t_s,
                value_rad,
            } => write!(
                f,
                "joint {joint} at {value_rad:.4} rad, outside its limits, at {t_s:.3} s"
            ),
            GateFault::Speed {
                joint,
                t_s,
                value_rad_s,
            } => write!(
                f,
                "joint {joint} at {value_rad_s:.4} rad/s, above its limit, at {t_s:.3} s"
            ),
            GateFault::Acceleration {
                joint,
                t_s,
                value_rad_s2,
            } => write!(
                f,
                "joint {joint} at {value_rad_s2:.4} rad/s^2, above its limit, at {t_s:.3} s"
            ),
            GateFault::Collision { t_s, pair } => write!(f, "collision {pair} at {t_s:.3} s"),
            GateFault::Undecided { t_s } => {
                write!(f, "collision check undecided at {t_s:.3} s")
            }
        }
    }
}

/// What the gate checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateReport {
    /// Straight stretches checked for collision.
    pub stretches: usize,
    /// Robot poses the collision checks examined.
    pub evaluations: u64,
}

/// Checks `trajectory` (see the module doc). `start`, when given, is where the robot is;
/// `guaranteed_m` the distance the planner proved for the whole motion (half the safety
/// distance).
///
/// # Errors
/// The first fault found.
pub fn check_trajectory(
    trajectory: &Trajectory,
    start: Option<&JointVector>,
    world: &CollisionWorld,
    guaranteed_m: f64,
    limits: &[JointLimits; 6],
) -> Result<GateReport, GateFault> {
    let pieces = &trajectory.pieces;
    let first = pieces.first().ok_or(GateFault::Empty)?;
    for (i, p) in pieces.iter().enumerate() {
        let finite = p.t0_s.is_finite()
            && p.duration_s.is_finite()
            && p.duration_s >= 0.0
            && p.q0.iter().chain(&p.v0).chain(&p.a).all(|v| v.is_finite());
        if !finite {
            return Err(GateFault::NotFinite { piece: i });
        }
    }
    if let Some(s) = start {
        let diff = (0..6)
            .map(|j| (first.q0[j] - s[j]).abs())
            .fold(0.0, f64::max);
        if diff > JOIN_TOLERANCE || first.v0.iter().any(|v| v.abs() > JOIN_TOLERANCE) {
            return Err(GateFault::StartsElsewhere {
                max_difference_rad: diff,
            });
        }
    }
    for i in 1..pieces.len() {
        let (prev, p) = (&pieces[i - 1], &pieces[i]);
        let tau = prev.duration_s;
        let joins = (0..6).all(|j| {
            let q = prev.q0[j] + prev.v0[j] * tau + 0.5 * prev.a[j] * tau * tau;
            let v = prev.v0[j] + prev.a[j] * tau;
            (q - p.q0[j]).abs() <= JOIN_TOLERANCE && (v - p.v0[j]).abs() <= JOIN_TOLERANCE
        }) && (prev.t0_s + tau - p.t0_s).abs() <= JOIN_TOLERANCE;
        if !joins {
            return Err(GateFault::Discontinuous { piece: i });
        }
    }
    let last = &pieces[pieces.len() - 1];
    if (0..6).any(|j| (last.v0[j] + last.a[j] * last.duration_s).abs() > JOIN_TOLERANCE) {
        return Err(GateFault::DoesNotEndAtRest);
    }

    // limits, exactly per piece
    for p in pieces {
        for (j, l) in limits.iter().enumerate() {
            let tau_end = p.duration_s;
            let mut taus = vec![0.0, tau_end];
            if p.a[j] != 0.0 {
                let turn = -p.v0[j] / p.a[j];
                if turn > 0.0 && turn < tau_end {
                    taus.push(turn);
                }
            }
            for tau in taus {
                let q = p.q0[j] + p.v0[j] * tau + 0.5 * p.a[j] * tau * tau;
                let slack = LIMIT_SLACK * (1.0 + q.abs());
                if q < l.lower_rad - slack || q > l.upper_rad + slack {
                    return Err(GateFault::Position {
                        joint: j,
                        t_s: p.t0_s + tau,
                        value_rad: q,
                    });
                }
                let v = (p.v0[j] + p.a[j] * tau).abs();
                if v > l.vmax_rad_s * (1.0 + LIMIT_SLACK) {
                    return Err(GateFault::Speed {
                        joint: j,
                        t_s: p.t0_s + tau,
                        value_rad_s: v,
                    });
                }
            }
            if p.a[j].abs() > l.amax_rad_s2 * (1.0 + LIMIT_SLACK) && p.duration_s > 0.0 {
                return Err(GateFault::Acceleration {
                    joint: j,
                    t_s: p.t0_s,
                    value_rad_s2: p.a[j].abs(),
                });
            }
        }
    }

    // collisions: the trajectory as chords, straight runs merged
    let reach = max_reach(world);
    let mut chords: Vec<(f64, JointVector, JointVector, f64)> = Vec::new(); // (t, from, to, extra margin)
    for p in pieces {
        for (t, a, b, dev) in piece_chords(p, &reach) {
            if let Some(last) = chords.last_mut()
                && dev == 0.0
                && last.3 == 0.0
                && continues_straight(&last.1, &last.2, &b)
            {
                last.2 = b;
                continue;
            }
            chords.push((t, a, b, dev));
        }
    }
    let mut evaluations = 0u64;
    for (t, a, b, dev) in &chords {
        match world.check_motion(a, b, guaranteed_m + 2.0 * dev) {
            MotionCheck::Free { evaluations: e } => evaluations += u64::from(e),
            MotionCheck::Collides { pair, .. } => {
                return Err(GateFault::Collision { t_s: *t, pair });
            }
            MotionCheck::Undecided { .. } => return Err(GateFault::Undecided { t_s: *t }),
        }
    }
    Ok(GateReport {
        stretches: chords.len(),
        evaluations,
    })
}

/// Per joint, the most any robot point moves per radian (the bodies' global bounds).
fn max_reach(world: &CollisionWorld) -> [f64; 6] {
    let mut r = [0.0f64; 6];
    for b in world.bodies() {
        for (r, b) in r.iter_mut().zip(&b.reach_m_per_rad) {
            *r = r.max(*b);
        }
    }
    r
}

/// Whether `c` lies on the ray from `a` through `b`, beyond `b` (a straight continuation).
fn continues_straight(a: &JointVector, b: &JointVector, c: &JointVector) -> bool {
    let d1: Vec<f64> = (0..6).map(|j| b[j] - a[j]).collect();
    let d2: Vec<f64> = (0..6).map(|j| c[j] - b[j]).collect();
    let n1 = d1.iter().map(|x| x * x).sum::<f64>().sqrt();
    let n2 = d2.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n1 < 1e-15 || n2 < 1e-15 {
        return true;
    }
    let cos = d1.iter().zip(&d2).map(|(x, y)| x * y).sum::<f64>() / (n1 * n2);
    cos > 1.0 - 1e-12
}

/// The piece as chords (start time, from, to, distance bound of the curve from the chord).
fn piece_chords(
    p: &super::trajectory::Piece,
    reach: &[f64; 6],
) -> Vec<(f64, JointVector, JointVector, f64)> {
    let at = |tau: f64| -> JointVector {
        std::array::from_fn(|j| p.q0[j] + p.v0[j] * tau + 0.5 * p.a[j] * tau * tau)
    };
    // straight when the acceleration is parallel to the velocity (or either is zero)
    let straight = (0..6).all(|j| {
        (0..6).all(|k| (p.v0[j] * p.a[k] - p.v0[k] * p.a[j]).abs() <= 1e-12 * (1.0 + p.a[k].abs()))
    });
    if straight {
        // a turning point inside the piece folds the line back: two chords
        let mut cuts = vec![0.0];
        let j = (0..6)
            .max_by(|&x, &y| p.a[x].abs().total_cmp(&p.a[y].abs()))
            .unwrap_or(0);
        if p.a[j] != 0.0 {
            let turn = -p.v0[j] / p.a[j];
            if turn > 0.0 && turn < p.duration_s {
                cuts.push(turn);
            }
        }
        cuts.push(p.duration_s);
        return cuts
            .windows(2)
            .map(|w| (p.t0_s + w[0], at(w[0]), at(w[1]), 0.0))
            .collect();
    }
    // a chord of length h deviates from the parabola by at most |a_j| h^2 / 8 per joint
    let dev_per_h2: f64 = (0..6).map(|j| reach[j] * p.a[j].abs() / 8.0).sum();
    let n = ((dev_per_h2 * p.duration_s * p.duration_s / CHORD_DEVIATION_M)
        .sqrt()
        .ceil() as usize)
        .max(1);
    let h = p.duration_s / n as f64;
    (0..n)
        .map(|k| {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            (p.t0_s + t0, at(t0), at(t1), dev_per_h2 * h * h)
        })
        .collect()
}
