//! The statistical check of paper 5.4: many virtual parts dropped on the light table in
//! stable poses drawn with their probabilities, at random places and yaws, each arrangement
//! analysed as the online cycle would ([`super::analysis`]), the outcomes counted in the
//! layout of the paper's Table IV.
//!
//! The vision is not simulated here: a part counts as identified when it lies apart from the
//! others and from the walls (its hull farther than `touch_distance_m` from them), and as an
//! unidentified obstacle otherwise, as the paper's vision classifies touching parts and parts
//! on the walls. The rows that depend on the images (markers hidden, parts not settled,
//! similar-looking poses, features not found) come from rendered images: `pickcell evaluate-vision` (`sim::vision_score`).

use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::GraspError;
use super::analysis::{Analyser, ObjectKind, Outcome, Rejection, TableObject};
use crate::cell::Cell;
use crate::cell::collision::within;
use crate::cell::shape::pose_from_iso;

/// Parameters of a statistical run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DropParams {
    /// Arrangements (the paper: 500 photos).
    pub scenes: usize,
    /// Parts per arrangement (the paper: 10).
    pub parts_per_scene: usize,
    pub seed: u64,
    /// Parts closer than this to another part or a wall count as tangled or on the wall
    /// (their silhouettes merge), metres.
    pub touch_distance_m: f64,
}

impl Default for DropParams {
    fn default() -> Self {
        DropParams {
            scenes: 500,
            parts_per_scene: 10,
            seed: 1,
            touch_distance_m: 0.5e-3,
        }
    }
}

/// Counts per stable pose.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseCounts {
    pub dropped: usize,
    pub identified: usize,
    pub pickable: usize,
}

/// The outcome of a statistical run, in the rows of the paper's Table IV.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PickStatistics {
    pub params: Option<DropParams>,
    pub total: usize,
    /// Touching or overlapping another part.
    pub tangled: usize,
    /// Touching a light-table wall (and no other part).
    pub on_wall: usize,
    pub identified: usize,
    pub not_graspable: usize,
    pub graspable: usize,
    pub gripper_hits_cell: usize,
    pub gripper_hits_parts: usize,
    pub no_configuration: usize,
    pub blocked_by_precedence: usize,
    pub pickable: usize,
    /// Arrangements with at least one pickable part.
    pub scenes_with_pickable: usize,
    pub per_pose: Vec<PoseCounts>,
}

impl PickStatistics {
    /// Pickable parts as a fraction of all parts.
    pub fn pickable_fraction(&self) -> f64 {
        self.pickable as f64 / self.total.max(1) as f64
    }

    /// Pickable parts as a fraction of the graspable ones (the paper: 30.29 %).
    pub fn pickable_of_graspable(&self) -> f64 {
        self.pickable as f64 / self.graspable.max(1) as f64
    }

    /// The counts as the paper's Table IV (rows of the vision stage marked as not simulated).
    pub fn table(&self) -> String {
        let pct = |n: usize| 100.0 * n as f64 / self.total.max(1) as f64;
        let ok = |label: &str, n: usize| format!("{label:<52} {n:>7} {:>6.2} %\n", pct(n));
        let failed =
            |label: &str, n: usize| format!("{label:<52} {:>7} {n:>7} {:>6.2} %\n", "", pct(n));
        let none = |label: &str| format!("{label:<52} {:>7} {:>7}   (evaluate-vision)\n", "", "-");
        let mut s = String::new();
        s.push_str(&format!("{:<52} {:>7} {:>7}\n", "", "correct", "failed"));
        s.push_str(&ok("Total number of parts", self.total));
        s.push_str(&none("No visible markers on image"));
        s.push_str(&failed(
            "Unidentified objects: tangled or on wall",
            self.tangled + self.on_wall,
        ));
        s.push_str(&failed("  of which touching other parts", self.tangled));
        s.push_str(&failed("  of which on a wall", self.on_wall));
        s.push_str(&none("Unidentified objects: parts not settled"));
        s.push_str(&none("Unidentified objects: similar looking objects"));
        s.push_str(&ok("Identified", self.identified));
        s.push_str(&failed("Not graspable", self.not_graspable));
        s.push_str(&ok("Graspable", self.graspable));
        s.push_str(&none("Localization failed"));
        s.push_str(&failed(
            "Not pickable: gripper collision with environment",
            self.gripper_hits_cell,
        ));
        s.push_str(&failed(
            "Not pickable: gripper collision with other parts",
            self.gripper_hits_parts,
        ));
        s.push_str(&failed(
            "Not pickable: no collision-free configuration",
            self.no_configuration,
        ));
        s.push_str(&failed(
            "Not pickable: blocked by precedence",
            self.blocked_by_precedence,
        ));
        s.push_str(&ok("Pickable", self.pickable));
        s.push_str(&format!(
            "pickable of graspable: {:.2} %; arrangements with a pickable part: {} of {}\n",
            100.0 * self.pickable_of_graspable(),
            self.scenes_with_pickable,
            self.params.map_or(0, |p| p.scenes)
        ));
        s
    }
}

/// Drops `params.scenes` arrangements of virtual parts and analyses each; `progress` is
/// called with (arrangements done, total).
///
/// # Errors
/// For parameters out of range (no parts, a negative or non-finite touch distance).
pub fn drop_statistics(
    cell: &Cell,
    analyser: &Analyser,
    params: &DropParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<PickStatistics, GraspError> {
    if params.parts_per_scene == 0 || params.parts_per_scene > 1000 {
        return Err(GraspError::Parameter {
            key: "parts_per_scene",
            reason: format!("{} (give 1 to 1000)", params.parts_per_scene),
        });
    }
    if !(params.touch_distance_m.is_finite() && params.touch_distance_m >= 0.0) {
        return Err(GraspError::Parameter {
            key: "touch_distance_m",
            reason: format!("{} (give a distance >= 0)", params.touch_distance_m),
        });
    }
    let poses = &cell.part.stable_poses;
    let mut stats = PickStatistics {
        params: Some(*params),
        per_pose: vec![PoseCounts::default(); poses.len()],
        ..PickStatistics::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    for scene in 0..params.scenes {
        let drops = random_drops(cell, params.parts_per_scene, &mut rng);
        let classified = classify(cell, &drops, params.touch_distance_m);
        for ((pose, _), (_, class)) in drops.iter().zip(&classified) {
            stats.total += 1;
            stats.per_pose[*pose].dropped += 1;
            match class {
                DropClass::Tangled => stats.tangled += 1,
                DropClass::OnWall => stats.on_wall += 1,
                DropClass::Apart => {
                    stats.identified += 1;
                    stats.per_pose[*pose].identified += 1;
                }
            }
        }
        let objects: Vec<TableObject> = classified.into_iter().map(|(o, _)| o).collect();
        let candidates = analyser.analyse(cell, &objects);
        let mut any = false;
        for ((_, outcome), (pose, _)) in candidates.outcomes.iter().zip(&drops) {
            match outcome {
                Outcome::Obstacle => {}
                Outcome::Pickable(_) => {
                    stats.graspable += 1;
                    stats.pickable += 1;
                    stats.per_pose[*pose].pickable += 1;
                    any = true;
                }
                Outcome::Rejected(r) => match r {
                    Rejection::NotGraspable => stats.not_graspable += 1,
                    other => {
                        stats.graspable += 1;
                        match other {
                            Rejection::GripperHitsCell(_) => stats.gripper_hits_cell += 1,
                            Rejection::GripperHitsObjects(_) => stats.gripper_hits_parts += 1,
                            Rejection::NoCollisionFreeConfiguration(_) => {
                                stats.no_configuration += 1
                            }
                            _ => stats.blocked_by_precedence += 1,
                        }
                    }
                },
            }
        }
        stats.scenes_with_pickable += usize::from(any);
        progress(scene + 1, params.scenes);
    }
    Ok(stats)
}

/// A stable pose index drawn with the poses' probabilities.
fn draw_pose(rng: &mut ChaCha8Rng, cell: &Cell) -> usize {
    let poses = &cell.part.stable_poses;
    let mut u: f64 = rng.random_range(0.0..1.0);
    for (i, p) in poses.iter().enumerate() {
        if u < p.probability {
            return i;
        }
        u -= p.probability;
    }
    poses.len() - 1
}

/// How a dropped part lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DropClass {
    /// Touching or overlapping another part.
    Tangled,
    /// Touching a wall (and no other part).
    OnWall,
    Apart,
}

/// `count` parts dropped on the table: each in a stable pose drawn with the poses'
/// probabilities, at a uniformly random place of the inner area and yaw. (pose index,
/// `T_base_part`) per part.
pub fn random_drops(
    cell: &Cell,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(usize, Isometry3<f64>)> {
    let half = [
        cell.file.light_table.inner_size_mm[0] * 0.5e-3,
        cell.file.light_table.inner_size_mm[1] * 0.5e-3,
    ];
    (0..count)
        .map(|_| {
            let pose = draw_pose(rng, cell);
            let x = rng.random_range(-half[0]..half[0]);
            let y = rng.random_range(-half[1]..half[1]);
            let yaw = rng.random_range(0.0..std::f64::consts::TAU);
            (pose, cell.part_at(x, y, yaw, pose))
        })
        .collect()
}

/// `count` random drops as the vision would report them (see [`random_drops`] and the
/// module doc): an arrangement for the grasp analysis.
pub fn random_arrangement(
    cell: &Cell,
    count: usize,
    touch_distance_m: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<TableObject> {
    let drops = random_drops(cell, count, rng);
    classify(cell, &drops, touch_distance_m)
        .into_iter()
        .map(|(o, _)| o)
        .collect()
}

/// The objects as the vision would report them: parts apart from the others and from the
/// walls identified, the rest obstacles (their hulls).
fn classify(
    cell: &Cell,
    drops: &[(usize, Isometry3<f64>)],
    touch_m: f64,
) -> Vec<(TableObject, DropClass)> {
    let hull = cell.part.hull.support_map();
    let poses: Vec<_> = drops.iter().map(|(_, t)| pose_from_iso(t)).collect();
    let walls: Vec<_> = cell
        .world
        .obstacles()
        .iter()
        .filter(|o| o.name.starts_with("light_table_wall"))
        .collect();
    drops
        .iter()
        .enumerate()
        .map(|(i, (pose, t_base_part))| {
            let touches_part = (0..drops.len())
                .any(|j| j != i && within(&poses[i], hull, &poses[j], hull, touch_m));
            let on_wall = walls
                .iter()
                .any(|w| within(&poses[i], hull, &w.pose, w.shape.support_map(), touch_m));
            let class = if touches_part {
                DropClass::Tangled
            } else if on_wall {
                DropClass::OnWall
            } else {
                DropClass::Apart
            };
            let kind = if class == DropClass::Apart {
                ObjectKind::Part {
                    stable_pose: *pose,
                    t_base_part: *t_base_part,
                }
            } else {
                ObjectKind::Obstacle {
                    shape: cell.part.hull.clone(),
                    t_base_obstacle: *t_base_part,
                }
            };
            (TableObject { id: i, kind }, class)
        })
        .collect()
}
