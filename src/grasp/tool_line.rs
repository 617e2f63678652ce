//! Straight tool motions (GP* <-> GP, PP* <-> PP) in joint space: the flange follows a
//! straight line with a fixed orientation, the arm stays on one IK branch. The line is cut
//! into short steps, each an exact joint-space motion check between the branch's
//! configurations at its ends; the joint-linear path between two close samples leaves the
//! line by far less than the margins (tens of micrometres for 10 mm steps: 21 um measured on
//! a 40 mm approach, `tests/motion.rs`).

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::cell::{Cell, CollisionPair, CollisionWorld, MotionCheck};
use crate::kinematics::JointVector;

/// Longest step along the line between two checked configurations, metres.
pub const TOOL_LINE_STEP_M: f64 = 0.01;
/// Largest change of any joint between two samples: beyond it the branch is taken to pass
/// a singularity (the arm would swing rather than move straight), radians.
const MAX_JOINT_JUMP_RAD: f64 = 0.25;

/// Why a straight tool motion cannot be made.
#[derive(Debug, Clone, PartialEq)]
pub enum ToolLineFault {
    /// No IK solution near the branch at a point of the line.
    Unreachable { at_m: f64 },
    /// The branch swings near a singularity.
    Singular { at_m: f64 },
    /// A joint would leave its limits.
    OutOfLimits { at_m: f64 },
    /// Too close to something during the motion.
    Collides { at_m: f64, pair: CollisionPair },
    /// The collision check could not decide.
    Undecided { at_m: f64 },
}

/// The configurations along the straight flange motion from `t_base_tool0` (where the arm is
/// at `q_start`) by `shift_base_m`, on `q_start`'s branch: `q_start` first, then one per step
/// of at most [`TOOL_LINE_STEP_M`], the last at the end of the line.
pub fn tool_line_configs(
    cell: &Cell,
    q_start: &JointVector,
    t_base_tool0: &Isometry3<f64>,
    shift_base_m: &Vector3<f64>,
) -> Result<Vec<JointVector>, ToolLineFault> {
    let length = shift_base_m.norm();
    let steps = ((length / TOOL_LINE_STEP_M).ceil() as usize).max(1);
    let mut out = vec![*q_start];
    for k in 1..=steps {
        let s = k as f64 / steps as f64;
        let at_m = s * length;
        let target = Translation3::from(shift_base_m * s) * t_base_tool0;
        let prev = out[k - 1];
        let nearest = cell
            .robot
            .ik_branches(&target)
            .into_iter()
            .map(|q| nearest_copy(&q, &prev))
            .min_by(|a, b| max_jump(a, &prev).total_cmp(&max_jump(b, &prev)))
            .ok_or(ToolLineFault::Unreachable { at_m })?;
        if max_jump(&nearest, &prev) > MAX_JOINT_JUMP_RAD {
            return Err(ToolLineFault::Singular { at_m });
        }
        let inside = cell
            .robot
            .limits
            .iter()
            .zip(&nearest)
            .all(|(l, v)| (l.lower_rad..=l.upper_rad).contains(v));
        if !inside {
            return Err(ToolLineFault::OutOfLimits { at_m });
        }
        out.push(nearest);
    }
    Ok(out)
}

/// Checks consecutive configurations of a tool line (from [`tool_line_configs`]) with
/// `margin_m`; `length_m` is the line's length, for the fault's position.
pub fn check_tool_line(
    world: &CollisionWorld,
    configs: &[JointVector],
    length_m: f64,
    margin_m: f64,
) -> Result<(), ToolLineFault> {
    let steps = configs.len().saturating_sub(1).max(1) as f64;
    for (k, w) in configs.windows(2).enumerate() {
        let at = |t: f64| (k as f64 + t) / steps * length_m;
        match world.check_motion(&w[0], &w[1], margin_m) {
            MotionCheck::Free { .. } => {}
            MotionCheck::Collides { t, pair, .. } => {
                return Err(ToolLineFault::Collides { at_m: at(t), pair });
            }
            MotionCheck::Undecided { t, .. } => {
                return Err(ToolLineFault::Undecided { at_m: at(t) });
            }
        }
    }
    Ok(())
}

/// The copy of `q` (joints shifted by multiples of 2*pi) nearest to `reference`.
fn nearest_copy(q: &JointVector, reference: &JointVector) -> JointVector {
    std::array::from_fn(|j| {
        let d = q[j] - reference[j];
        q[j] - (d / std::f64::consts::TAU).round() * std::f64::consts::TAU
    })
}

fn max_jump(a: &JointVector, b: &JointVector) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

impl std::fmt::Display for ToolLineFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ToolLineFault::Unreachable { at_m } => {
                write!(f, "unreachable {:.1} mm along the line", at_m * 1e3)
            }
            ToolLineFault::Singular { at_m } => {
                write!(f, "near a singularity {:.1} mm along the line", at_m * 1e3)
            }
            ToolLineFault::OutOfLimits { at_m } => {
                write!(
                    f,
                    "a joint leaves its limits {:.1} mm along the line",
                    at_m * 1e3
                )
            }
            ToolLineFault::Collides { at_m, pair } => {
                write!(f, "{pair} {:.1} mm along the line", at_m * 1e3)
            }
            ToolLineFault::Undecided { at_m } => {
                write!(f, "collision undecided {:.1} mm along the line", at_m * 1e3)
            }
        }
    }
}
