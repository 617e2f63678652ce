//! The resolution study: how much a silhouette changes between neighbouring grid entries,
//! and how much the nearest entry differs from a true pose, against how different the
//! stable poses are from each other (what a matcher's threshold must stay below).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::silhouette::deviation;
use super::{Grid, ReferenceInputs};

/// Deviation statistics over samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    pub min: f64,
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
}

impl Stats {
    fn of(mut v: Vec<f64>) -> Stats {
        if v.is_empty() {
            return Stats {
                min: f64::NAN,
                mean: f64::NAN,
                p95: f64::NAN,
                max: f64::NAN,
            };
        }
        v.sort_by(f64::total_cmp);
        Stats {
            min: v[0],
            mean: v.iter().sum::<f64>() / v.len() as f64,
            p95: v[((v.len() - 1) as f64 * 0.95).round() as usize],
            max: v[v.len() - 1],
        }
    }
}

/// Seed of the study's random poses.
pub const SEED: u64 = 20_261_215;

/// Random positions inside the grid's area and random yaws, one list per call.
fn samples(grid: &Grid, n: usize, rng: &mut ChaCha8Rng) -> Vec<(f64, f64, f64)> {
    let (x0, x1) = (grid.xs_m[0], grid.xs_m[grid.xs_m.len() - 1]);
    let (y0, y1) = (grid.ys_m[0], grid.ys_m[grid.ys_m.len() - 1]);
    (0..n)
        .map(|_| {
            (
                if x1 > x0 {
                    rng.random_range(x0..x1)
                } else {
                    x0
                },
                if y1 > y0 {
                    rng.random_range(y0..y1)
                } else {
                    y0
                },
                rng.random_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect()
}

/// Deviation between a silhouette at a random pose and the same pose moved by `step_m`
/// along x or y (both, alternating) or turned by `yaw_step_rad`, per stable pose, over
/// `n` random poses in the grid's area.
pub fn neighbour_deviation(
    inputs: &ReferenceInputs,
    grid: &Grid,
    step_m: f64,
    yaw_step_rad: f64,
    n: usize,
) -> Vec<Stats> {
    let sil = inputs.silhouettes();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let pts = samples(grid, n, &mut rng);
    (0..inputs.poses.len())
        .map(|pose| {
            let v = pts
                .iter()
                .enumerate()
                .map(|(k, &(x, y, yaw))| {
                    let a = sil.render(pose, x, y, yaw);
                    let (dx, dy) = if k % 2 == 0 {
                        (step_m, 0.0)
                    } else {
                        (0.0, step_m)
                    };
                    let b = sil.render(pose, x + dx, y + dy, yaw + yaw_step_rad);
                    deviation(&a, &b)
                })
                .collect();
            Stats::of(v)
        })
        .collect()
}

/// Deviation between the silhouette of a random pose and that of the nearest entry of
/// `grid` (the worst a matcher faces with this grid), per stable pose.
pub fn nearest_entry_deviation(inputs: &ReferenceInputs, grid: &Grid, n: usize) -> Vec<Stats> {
    let sil = inputs.silhouettes();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 1);
    let pts = samples(grid, n, &mut rng);
    (0..inputs.poses.len())
        .map(|pose| {
            let v = pts
                .iter()
                .map(|&(x, y, yaw)| {
                    let (ix, iy, k) = grid.nearest(x, y, yaw);
                    let a = sil.render(pose, x, y, yaw);
                    let b = sil.render(pose, grid.xs_m[ix], grid.ys_m[iy], grid.yaws_rad[k]);
                    deviation(&a, &b)
                })
                .collect();
            Stats::of(v)
        })
        .collect()
}

/// For each stable pose, at `n` random places: the smallest deviation from any other pose
/// at the same place, over yaws `yaw_step_rad` apart (the best a wrong reference can do).
/// Returns, per pose, the statistics and the other pose that came closest most often.
pub fn pose_separation(
    inputs: &ReferenceInputs,
    grid: &Grid,
    yaw_step_rad: f64,
    n: usize,
) -> Vec<(Stats, Option<usize>)> {
    let sil = inputs.silhouettes();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 2);
    let pts = samples(grid, n, &mut rng);
    let np = inputs.poses.len();
    let nyaw = ((std::f64::consts::TAU / yaw_step_rad).ceil() as usize).max(1);
    (0..np)
        .map(|pose| {
            let mut closest = vec![0usize; np];
            let v = pts
                .iter()
                .map(|&(x, y, yaw)| {
                    let a = sil.render(pose, x, y, yaw);
                    let mut best = (f64::INFINITY, None);
                    for other in (0..np).filter(|&o| o != pose) {
                        for k in 0..nyaw {
                            let t = std::f64::consts::TAU * k as f64 / nyaw as f64;
                            let d = deviation(&a, &sil.render(other, x, y, t));
                            if d < best.0 {
                                best = (d, Some(other));
                            }
                        }
                    }
                    if let Some(o) = best.1 {
                        closest[o] += 1;
                    }
                    best.0
                })
                .collect();
            let most = (0..np)
                .filter(|&o| closest[o] > 0)
                .max_by_key(|&o| closest[o]);
            (Stats::of(v), most)
        })
        .collect()
}
