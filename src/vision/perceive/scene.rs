//! What perception hands on: the markers and the table pose they fix, and every object on the
//! table, either identified (stable pose and `T_base_part`) or an obstacle (its outline on
//! the table, extruded to a height), each with the reason it was not identified.

use nalgebra::{Isometry3, Matrix3};
use serde::Serialize;

use super::identify::PoseScore;
use super::placement::Placement;
use crate::vision::TableView;
use crate::vision::segment::Threshold;

/// Why an object was not identified, in the categories of the paper's Table IV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// Fewer than three markers were found, so nothing can be placed in the robot frame.
    NoMarkers,
    /// Larger than any single part: parts touching or lying on each other.
    Tangled,
    /// Touching a wall (merged with its dark image), or cut by the image border.
    OnWall,
    /// No stable pose matches: a part not settled, leaning, or something unknown.
    NotSettled,
    /// More than one stable pose (or yaw) matches: similar-looking poses, never guessed.
    SimilarPoses,
    /// Identified, but the place could not be computed reliably.
    LocalisationFailed,
}

impl Reason {
    /// The row of the paper's Table IV.
    pub fn table_row(&self) -> &'static str {
        match self {
            Reason::NoMarkers => "No visible markers on image",
            Reason::Tangled => "Unidentified objects: tangled or on wall (touching other parts)",
            Reason::OnWall => "Unidentified objects: tangled or on wall (on a wall)",
            Reason::NotSettled => "Unidentified objects: parts not settled",
            Reason::SimilarPoses => "Unidentified objects: similar looking objects",
            Reason::LocalisationFailed => "Localization failed",
        }
    }
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Reason::NoMarkers => "no markers on image",
            Reason::Tangled => "tangled: touching or lying on other parts",
            Reason::OnWall => "on a wall (or cut by the image border)",
            Reason::NotSettled => "not settled: matches no stable pose",
            Reason::SimilarPoses => "similar-looking poses: more than one stable pose matches",
            Reason::LocalisationFailed => "localisation failed",
        })
    }
}

/// What an object was classified as.
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectClass {
    Identified {
        /// Index into the bundle's stable poses.
        stable_pose: usize,
        placement: Placement,
        t_base_part: Isometry3<f64>,
        /// The XOR deviation left after localisation (over the blob's area).
        deviation: f64,
        /// The XOR per outline pixel: the outline's mean offset, pixels.
        edge_deviation_px: f64,
    },
    Obstacle {
        /// Convex outline on the table (table frame, metres, counter-clockwise), covering
        /// what the camera saw from the table up to `height_m`.
        outline_table_m: Vec<[f64; 2]>,
        height_m: f64,
    },
}

/// One object on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Position in [`Scene::objects`].
    pub id: usize,
    pub area_px: u64,
    pub centroid_px: [f64; 2],
    /// `[u_min, v_min, u_max, v_max]`, inclusive.
    pub bbox_px: [u32; 4],
    pub class: ObjectClass,
    /// Why it is not identified (`None` for identified parts).
    pub reason: Option<Reason>,
    /// How each plausible stable pose scored (for `--debug` and diagnosis).
    pub scores: Vec<PoseScore>,
    /// Centres of the through-holes seen in the blob (pixels).
    pub holes_px: Vec<[f64; 2]>,
}

/// The four markers and the camera pose they fix.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMarkers {
    /// Sub-pixel centres, in the cell file's marker order; `None` for the one marker that
    /// may be covered (three fix the pose).
    pub centres_px: [Option<[f64; 2]>; 4],
    /// Which were recovered from the visible part of their rim, in a blob shared with a part
    /// touching them (the others are discs of their own).
    pub recovered: [bool; 4],
    /// Undistorted pixels to table-frame metres on the table plane.
    pub homography: Matrix3<f64>,
    /// Reprojection RMS of the marker centres.
    pub rms_px: f64,
    /// The camera's pose in the table frame, as the markers fix it.
    pub view: TableView,
    /// The lens blur measured on the markers seen whole (a Gaussian's sigma, pixels);
    /// `None` when none could be measured.
    pub lens_blur_px: Option<f64>,
}

/// The result of perceiving one image.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub width_px: u32,
    pub height_px: u32,
    pub threshold: Threshold,
    /// `None`: fewer than three markers were found ("no markers on image"); every object is then an
    /// obstacle placed through the nominal camera pose.
    pub markers: Option<SceneMarkers>,
    /// Why the markers were not found.
    pub markers_error: Option<String>,
    pub objects: Vec<SceneObject>,
}

impl Scene {
    /// The identified objects.
    pub fn identified(&self) -> impl Iterator<Item = &SceneObject> {
        self.objects
            .iter()
            .filter(|o| matches!(o.class, ObjectClass::Identified { .. }))
    }
}
