//! Scoring perception against the simulated light table's ground truth: the issue's
//! requirements (no false identification, recall over settled parts, localisation error
//! percentiles) and the paper's Table IV rows for the vision stage.
//!
//! **Matching.** An identified object is *correct* when the true part nearest to its reported
//! origin is in the reported stable pose, its origin lies within [`ScoreParams::position_m`]
//! and its orientation within [`ScoreParams::rotation_rad`] (the whole rotation, not only the
//! yaw); otherwise it is a *false identification*, the failure the paper's reliability
//! requirement forbids. Every true part is then attributed to the object that covers the most
//! of its pixels (the truth's label image), whose class or reason it takes.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::geometry::mat4::iso_from_mat4;
use crate::sim::light_table::{GroundTruth, PartState};
use crate::vision::perceive::{ObjectClass, Scene};

/// Tolerances of a correct identification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreParams {
    pub position_m: f64,
    pub rotation_rad: f64,
}

impl Default for ScoreParams {
    fn default() -> Self {
        ScoreParams {
            position_m: 0.001,
            rotation_rad: 1f64.to_radians(),
        }
    }
}

/// What became of one true part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartOutcome {
    pub state: PartState,
    pub stable_pose: Option<usize>,
    pub near_wall: bool,
    /// `identified`, `false` (identified wrongly), the obstacle reason, or `unseen`.
    pub outcome: String,
    /// Localisation error of a correct identification: origin (metres), yaw about the
    /// vertical and whole rotation (radians).
    pub position_error_m: Option<f64>,
    pub yaw_error_rad: Option<f64>,
    pub rotation_error_rad: Option<f64>,
    /// The deviation of a correct identification (what the per-pose maximum must admit).
    pub deviation: Option<f64>,
    pub edge_deviation_px: Option<f64>,
    /// The holes' mismatch of a correct identification (over the tolerances).
    pub hole_mismatch: Option<f64>,
    /// The share of a correct identification's render hidden by a wall.
    pub hidden_fraction: Option<f64>,
    pub wall_clearance_m: Option<f64>,
    /// For a part in a stable pose, the rendered deviation of its true pose in the object
    /// that covers it, and the smallest of the other rendered poses whose holes agree (how far
    /// apart the matcher saw the right and the nearest wrong pose).
    pub true_pose_deviation: Option<f64>,
    pub other_pose_deviation: Option<f64>,
    /// The outline's mean offset of the true pose's render, pixels.
    pub true_pose_edge_px: Option<f64>,
}

/// How well an identification's render matched its blob (see [`crate::vision::perceive::PoseScore`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MatchQuality {
    pub deviation: f64,
    pub edge_deviation_px: f64,
    pub hidden_fraction: f64,
    pub wall_clearance_m: f64,
    pub hole_mismatch: f64,
}

/// An identification that matches no true part within tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FalsePose {
    pub stable_pose: usize,
    pub quality: MatchQuality,
}

/// The outcome of every true part of one image, and the false identifications.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageScore {
    pub index: u64,
    pub markers_found: bool,
    pub parts: Vec<PartOutcome>,
    /// Identified objects that match no true part within tolerance.
    pub false_identifications: usize,
    /// Their stable poses and match quality.
    pub false_poses: Vec<FalsePose>,
}

/// A correct identification's errors and match quality.
#[derive(Debug, Clone, Copy)]
struct Correct {
    position_m: f64,
    yaw_rad: f64,
    rotation_rad: f64,
    quality: MatchQuality,
}

/// Scores `scene` against `truth`; `labels` is the truth's part label image (`1 + i` for
/// part `i`, row-major, as [`crate::sim::light_table::LightTableSim::image_with_labels`]).
pub fn score_image(
    scene: &Scene,
    truth: &GroundTruth,
    labels: &[u16],
    params: &ScoreParams,
) -> ImageScore {
    let true_poses: Vec<Option<Isometry3<f64>>> = truth
        .parts
        .iter()
        .map(|p| iso_from_mat4(&p.t_base_part))
        .collect();
    let n = truth.parts.len();
    let mut correct: Vec<Option<Correct>> = vec![None; n];
    let mut false_ids = 0;
    let mut false_poses = Vec::new();
    let mut false_of_part = vec![false; n];
    for o in &scene.objects {
        let ObjectClass::Identified {
            stable_pose,
            t_base_part,
            deviation,
            edge_deviation_px,
            ..
        } = &o.class
        else {
            continue;
        };
        let score = o
            .scores
            .iter()
            .find(|s| s.pose == *stable_pose && s.rendered);
        let quality = MatchQuality {
            deviation: *deviation,
            edge_deviation_px: *edge_deviation_px,
            hidden_fraction: score.map_or(f64::NAN, |s| s.hidden_fraction),
            wall_clearance_m: score.map_or(f64::NAN, |s| s.wall_clearance_m),
            hole_mismatch: score.map_or(f64::NAN, |s| s.hole_mismatch),
        };
        let false_pose = FalsePose {
            stable_pose: *stable_pose,
            quality,
        };
        let nearest = true_poses
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (i, t)))
            .min_by(|a, b| {
                let da = (a.1.translation.vector - t_base_part.translation.vector).norm();
                let db = (b.1.translation.vector - t_base_part.translation.vector).norm();
                da.total_cmp(&db)
            });
        let Some((i, t)) = nearest else {
            false_ids += 1;
            false_poses.push(false_pose);
            continue;
        };
        let dp = (t.translation.vector - t_base_part.translation.vector).norm();
        let rot = t.rotation.rotation_to(&t_base_part.rotation).angle();
        // the truth names a stable pose only for settled parts; a touching part lying in a
        // stable pose is judged by its place and orientation alone
        let same_pose = truth.parts[i].stable_pose.is_none_or(|s| s == *stable_pose);
        if same_pose && dp <= params.position_m && rot <= params.rotation_rad {
            let yaw = yaw_error(&t.rotation, &t_base_part.rotation);
            correct[i] = Some(Correct {
                position_m: dp,
                yaw_rad: yaw,
                rotation_rad: rot,
                quality,
            });
        } else {
            false_ids += 1;
            false_poses.push(false_pose);
            false_of_part[i] = true;
        }
    }
    // which object covers most of each true part's pixels
    let w = truth.width_px as usize;
    let mut covered: Vec<BTreeMap<usize, u64>> = vec![BTreeMap::new(); n];
    for o in &scene.objects {
        let [u0, v0, u1, v1] = o.bbox_px.map(|x| x as usize);
        for v in v0..=v1 {
            for u in u0..=u1 {
                let Some(&l) = labels.get(v * w + u) else {
                    continue;
                };
                let i = usize::from(l).wrapping_sub(1);
                if i < n {
                    *covered[i].entry(o.id).or_default() += 1;
                }
            }
        }
    }
    let cover = |i: usize| {
        covered[i]
            .iter()
            .max_by_key(|(_, c)| **c)
            .and_then(|(id, _)| scene.objects.get(*id))
    };
    let parts = truth
        .parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let scores = cover(i).map(|o| o.scores.as_slice()).unwrap_or(&[]);
            let rendered = |want: bool| {
                scores
                    .iter()
                    .filter(|s| {
                        s.rendered && s.holes_agree && (Some(s.pose) == p.stable_pose) == want
                    })
                    .map(|s| s.deviation)
                    .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))))
            };
            let true_render = scores
                .iter()
                .find(|s| s.rendered && Some(s.pose) == p.stable_pose);
            let (true_dev, other_dev) = if p.stable_pose.is_some() {
                (rendered(true), rendered(false))
            } else {
                (None, None)
            };
            let outcome = if correct[i].is_some() {
                "identified".to_string()
            } else if false_of_part[i] {
                "false".to_string()
            } else {
                match covered[i].iter().max_by_key(|(_, c)| **c) {
                    None => "unseen".to_string(),
                    Some((id, _)) => match scene.objects.get(*id).and_then(|o| o.reason) {
                        Some(r) => serde_json::to_value(r)
                            .ok()
                            .and_then(|v| v.as_str().map(str::to_string))
                            .unwrap_or_default(),
                        // an identified object that is another part's: this one is hidden in it
                        None => "merged".to_string(),
                    },
                }
            };
            PartOutcome {
                state: p.state,
                stable_pose: p.stable_pose,
                near_wall: p.near_wall,
                outcome,
                position_error_m: correct[i].map(|c| c.position_m),
                yaw_error_rad: correct[i].map(|c| c.yaw_rad),
                rotation_error_rad: correct[i].map(|c| c.rotation_rad),
                deviation: correct[i].map(|c| c.quality.deviation),
                edge_deviation_px: correct[i].map(|c| c.quality.edge_deviation_px),
                hole_mismatch: correct[i].map(|c| c.quality.hole_mismatch),
                hidden_fraction: correct[i].map(|c| c.quality.hidden_fraction),
                wall_clearance_m: correct[i].map(|c| c.quality.wall_clearance_m),
                true_pose_deviation: true_dev,
                other_pose_deviation: other_dev,
                true_pose_edge_px: true_render.map(|s| s.edge_deviation_px),
            }
        })
        .collect();
    ImageScore {
        index: truth.index,
        markers_found: scene.markers.is_some(),
        parts,
        false_identifications: false_ids,
        false_poses,
    }
}

/// The angle about the vertical between two orientations (radians, absolute): the yaw of
/// the relative rotation's horizontal heading.
fn yaw_error(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    // the heading of the part's x axis, or of its y axis when x points up or down
    let heading = |q: &UnitQuaternion<f64>, v: Vector3<f64>| {
        let d = q * v;
        (d.x.hypot(d.y) > 0.3).then(|| d.y.atan2(d.x))
    };
    let pick = |v: Vector3<f64>| Some((heading(a, v)?, heading(b, v)?));
    let (ha, hb) = pick(Vector3::x())
        .or_else(|| pick(Vector3::y()))
        .unwrap_or((0.0, 0.0));
    let d = (hb - ha).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// The scores of many images, summed.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct VisionScore {
    pub images: usize,
    pub images_without_markers: usize,
    pub parts: usize,
    /// Parts by true state.
    pub by_state: BTreeMap<String, usize>,
    /// Parts by outcome (`identified`, `false`, reasons, ...).
    pub by_outcome: BTreeMap<String, usize>,
    /// Settled parts (separated, in a stable pose), and how many were identified.
    pub settled: usize,
    pub settled_identified: usize,
    /// The same, over settled parts not near a wall.
    pub settled_clear: usize,
    pub settled_clear_identified: usize,
    /// Settled parts per stable pose, and identified.
    pub settled_by_pose: BTreeMap<usize, (usize, usize)>,
    pub identified: usize,
    pub false_identifications: usize,
    /// Localisation errors of the correct identifications, sorted.
    #[serde(skip)]
    pub position_errors_m: Vec<f64>,
    #[serde(skip)]
    pub yaw_errors_rad: Vec<f64>,
    pub position_mm: Percentiles,
    pub yaw_deg: Percentiles,
}

/// p50, p95, p99 and the maximum.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Percentiles {
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
    pub max: f64,
}

impl Percentiles {
    /// Of `sorted` values scaled by `k` (nearest rank).
    fn of(sorted: &[f64], k: f64) -> Percentiles {
        let at = |q: f64| {
            if sorted.is_empty() {
                return f64::NAN;
            }
            let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
            sorted[i] * k
        };
        Percentiles {
            p50: at(0.5),
            p95: at(0.95),
            p99: at(0.99),
            max: at(1.0),
        }
    }
}

impl VisionScore {
    /// Adds one image.
    pub fn add(&mut self, s: &ImageScore) {
        self.images += 1;
        self.images_without_markers += usize::from(!s.markers_found);
        self.false_identifications += s.false_identifications;
        for p in &s.parts {
            self.parts += 1;
            let state = serde_json::to_value(p.state)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default();
            *self.by_state.entry(state).or_default() += 1;
            *self.by_outcome.entry(p.outcome.clone()).or_default() += 1;
            let ok = p.outcome == "identified";
            self.identified += usize::from(ok);
            if p.state == PartState::Settled {
                self.settled += 1;
                self.settled_identified += usize::from(ok);
                if !p.near_wall {
                    self.settled_clear += 1;
                    self.settled_clear_identified += usize::from(ok);
                }
                if let Some(pose) = p.stable_pose {
                    let e = self.settled_by_pose.entry(pose).or_default();
                    e.0 += 1;
                    e.1 += usize::from(ok);
                }
            }
            if let (Some(dp), Some(dy)) = (p.position_error_m, p.yaw_error_rad) {
                self.position_errors_m.push(dp);
                self.yaw_errors_rad.push(dy);
            }
        }
    }

    /// Sorts the errors and fills the percentiles.
    pub fn finish(&mut self) {
        self.position_errors_m.sort_by(f64::total_cmp);
        self.yaw_errors_rad.sort_by(f64::total_cmp);
        self.position_mm = Percentiles::of(&self.position_errors_m, 1e3);
        self.yaw_deg = Percentiles::of(&self.yaw_errors_rad, 180.0 / std::f64::consts::PI);
    }

    /// Identified settled parts over all settled parts.
    pub fn recall(&self) -> f64 {
        self.settled_identified as f64 / self.settled.max(1) as f64
    }

    /// The summary table: the paper's Table IV vision rows, the requirements, the errors.
    pub fn table(&self) -> String {
        let pct = |n: usize, d: usize| 100.0 * n as f64 / d.max(1) as f64;
        let row =
            |label: &str, n: usize| format!("{label:<56} {n:>7} {:>7.2} %\n", pct(n, self.parts));
        let out = |k: &str| self.by_outcome.get(k).copied().unwrap_or(0);
        let mut s = String::new();
        s.push_str(&format!(
            "{} images, {} without markers\n",
            self.images, self.images_without_markers
        ));
        s.push_str(&row("Total number of parts", self.parts));
        s.push_str(&row("No visible markers on image", out("no_markers")));
        s.push_str(&row(
            "Unidentified objects: tangled or on wall",
            out("tangled") + out("on_wall") + out("merged"),
        ));
        s.push_str(&row(
            "  of which touching other parts",
            out("tangled") + out("merged"),
        ));
        s.push_str(&row("  of which on a wall", out("on_wall")));
        s.push_str(&row(
            "Unidentified objects: parts not settled",
            out("not_settled"),
        ));
        s.push_str(&row(
            "Unidentified objects: similar looking objects",
            out("similar_poses"),
        ));
        s.push_str(&row("Localization failed", out("localisation_failed")));
        s.push_str(&row("Identified (correct pose and place)", self.identified));
        s.push_str(&row("False identifications", self.false_identifications));
        s.push_str("true states:");
        for (k, v) in &self.by_state {
            s.push_str(&format!(" {k} {v} ({:.1} %)", pct(*v, self.parts)));
        }
        s.push('\n');
        s.push_str(&format!(
            "recall over settled parts: {} of {} = {:.2} % (not near a wall: {} of {} = {:.2} %)\n",
            self.settled_identified,
            self.settled,
            100.0 * self.recall(),
            self.settled_clear_identified,
            self.settled_clear,
            pct(self.settled_clear_identified, self.settled_clear)
        ));
        s.push_str("settled parts identified per stable pose:");
        for (pose, (n, k)) in &self.settled_by_pose {
            s.push_str(&format!(" #{pose} {k}/{n}"));
        }
        s.push('\n');
        let p = &self.position_mm;
        let y = &self.yaw_deg;
        s.push_str(&format!(
            "position error mm: p50 {:.3} p95 {:.3} p99 {:.3} max {:.3}\n",
            p.p50, p.p95, p.p99, p.max
        ));
        s.push_str(&format!(
            "yaw error deg:     p50 {:.3} p95 {:.3} p99 {:.3} max {:.3}\n",
            y.p50, y.p95, y.p99, y.max
        ));
        s
    }
}
