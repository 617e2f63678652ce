//! Path smoothing (OMPL's `PathSimplifier`): drop waypoints that a straight motion can skip,
//! then shortcut between random points of the path while the termination condition allows,
//! keeping a change only when it shortens the motion time and its motion is valid.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::planner::SpaceInformation;
use super::problem::JointPath;
use super::termination::Termination;
use super::time_model::straight_motion_time_s as motion_time_s;
use crate::cell::JointLimits;

/// Settings of [`simplify_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimplifyParams {
    /// Random shortcuts that may fail in a row before smoothing stops early.
    pub max_failures: usize,
    pub seed: u64,
}

impl Default for SimplifyParams {
    fn default() -> Self {
        SimplifyParams {
            max_failures: 40,
            seed: 1,
        }
    }
}

/// What smoothing did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimplifyReport {
    /// Rest-to-rest motion time through every waypoint, before and after, seconds.
    pub cost_before_s: f64,
    pub cost_after_s: f64,
    pub shortcuts: usize,
}

/// The rest-to-rest motion time of `path` (stopping at every waypoint), seconds.
pub fn path_cost_s(path: &JointPath, limits: &[JointLimits; 6]) -> f64 {
    path.windows(2)
        .map(|w| motion_time_s(&w[0], &w[1], limits))
        .sum()
}

/// Smooths `path` in place (its ends are kept).
pub fn simplify_path(
    si: &SpaceInformation,
    path: &mut JointPath,
    limits: &[JointLimits; 6],
    params: &SimplifyParams,
    ptc: &Termination,
) -> SimplifyReport {
    let cost_before_s = path_cost_s(path, limits);
    let mut shortcuts = 0;
    // 1. greedy vertex reduction: from each kept waypoint jump to the farthest reachable one
    shortcuts += reduce_vertices(si, path, ptc);
    // 2. random shortcuts between points anywhere on the path (not only waypoints)
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut failures = 0;
    // leave a fifth of the time for the final vertex reduction
    let shortcut_ptc = match ptc.remaining() {
        Some(r) => Termination::after(r.mul_f64(0.8)).or(ptc.clone()),
        None => ptc.clone(),
    };
    while failures < params.max_failures && path.len() >= 2 && !shortcut_ptc.should_stop() {
        let segs = path.len() - 1;
        let (mut s0, mut s1) = (rng.random_range(0..segs), rng.random_range(0..segs));
        if s0 > s1 {
            std::mem::swap(&mut s0, &mut s1);
        }
        if s0 == s1 {
            failures += 1;
            continue;
        }
        let (t0, t1): (f64, f64) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        let a = si.space.interpolate(&path[s0], &path[s0 + 1], t0);
        let b = si.space.interpolate(&path[s1], &path[s1 + 1], t1);
        // the stretch a -> path[s0+1] .. path[s1] -> b, against a -> b directly
        let mut old = vec![a];
        old.extend_from_slice(&path[s0 + 1..=s1]);
        old.push(b);
        let direct = motion_time_s(&a, &b, limits)
            + motion_time_s(&path[s0], &a, limits)
            + motion_time_s(&b, &path[s1 + 1], limits);
        let before = path_cost_s(&old, limits)
            + motion_time_s(&path[s0], &a, limits)
            + motion_time_s(&b, &path[s1 + 1], limits);
        if direct + 1e-9 >= before || !si.motion.check_motion(&a, &b) {
            failures += 1;
            continue;
        }
        // a and b lie on checked segments, so path[s0] -> a and b -> path[s1+1] stay valid
        let mut new: JointPath = path[..=s0].to_vec();
        new.push(a);
        new.push(b);
        new.extend_from_slice(&path[s1 + 1..]);
        // drop points that coincide with their neighbours (t = 0 or 1)
        new.dedup_by(|x, y| x.iter().zip(y.iter()).all(|(p, q)| (p - q).abs() < 1e-12));
        *path = new;
        shortcuts += 1;
        failures = 0;
    }
    // 3. the shortcuts leave two points each: drop those a straight motion can skip
    shortcuts += reduce_vertices(si, path, ptc);
    SimplifyReport {
        cost_before_s,
        cost_after_s: path_cost_s(path, limits),
        shortcuts,
    }
}

/// Greedy vertex reduction: from each kept waypoint, a straight motion to the farthest
/// waypoint it can reach replaces the waypoints between. Returns the number of jumps made.
fn reduce_vertices(si: &SpaceInformation, path: &mut JointPath, ptc: &Termination) -> usize {
    let mut jumps = 0;
    let mut i = 0;
    while i + 2 < path.len() && !ptc.should_stop() {
        let mut jumped = false;
        for j in (i + 2..path.len()).rev() {
            if si.motion.check_motion(&path[i], &path[j]) {
                path.drain(i + 1..j);
                jumps += 1;
                jumped = true;
                break;
            }
        }
        if !jumped || i + 2 >= path.len() {
            i += 1;
        }
    }
    jumps
}
