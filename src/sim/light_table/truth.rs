//! The ground truth written beside every simulated image (JSON through serde): what the
//! perception is scored against. Poses are 4x4 homogeneous matrices, row-major, metres, so
//! that a reader in any language needs no quaternion or Euler convention.

use serde::{Deserialize, Serialize};

/// A 4x4 homogeneous matrix, row-major (`m[row][column]`), metres.
pub use crate::geometry::mat4::{Mat4, iso_from_mat4, mat4};

/// Why a part is (or is not) a clean target for recognition, as the paper's Table IV sorts
/// them. When several apply, the first of `unsettled`, `leaning`, `overlapping` is given: it
/// is the most specific reason the part cannot be matched against the reference database.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PartState {
    /// In a stable pose on the table, its silhouette apart from every other part's.
    Settled,
    /// Its pixels touch or overlap another part's (after a dilation of about 1.5 px), or it
    /// lies on top of another part or under one.
    Overlapping,
    /// One end up against an inner wall face, tilted 10-45 degrees.
    Leaning,
    /// Caught before settling: at least 10 degrees from every stable orientation.
    Unsettled,
}

/// One part of a simulated image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartTruth {
    /// Index into `cell.part.stable_poses` when `state` is `settled`, else `null`.
    pub stable_pose: Option<usize>,
    #[serde(rename = "T_base_part")]
    pub t_base_part: Mat4,
    pub state: PartState,
    /// Some point of the part lies within the reference database's wall margin
    /// (`reference_db.wall_margin_mm`) of an inner wall face: the paper treats such parts as
    /// obstacles, as the walls may hide parts of them.
    pub near_wall: bool,
    /// The whole part projects inside the image (no pixel of it on the image border).
    pub in_view: bool,
    /// Visible area in image pixels (supersampled pixels over the supersampling factor
    /// squared, rounded): what the camera sees of it, occlusion by other parts included.
    pub pixel_area: u64,
}

/// The truth of one simulated image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    pub seed: u64,
    pub index: u64,
    pub width_px: u32,
    pub height_px: u32,
    /// The camera's actual optical frame, mount error included (not the nominal mount).
    #[serde(rename = "T_base_camera")]
    pub t_base_camera: Mat4,
    #[serde(rename = "T_base_table")]
    pub t_base_table: Mat4,
    /// The true projections of the four marker centres through the actual camera pose, in
    /// the image convention of the renderer (pixel `(u, v)` spans `[u, u+1) x [v, v+1)`).
    pub markers_px: [[f64; 2]; 4],
    /// The global exposure factor of this image (changing daylight, auto-gain off).
    pub exposure_gain: f64,
    /// The lens blur of this image (a Gaussian's sigma, pixels) and the sensor noise's
    /// standard deviation (grey levels).
    #[serde(default)]
    pub blur_sigma_px: f64,
    #[serde(default)]
    pub noise_sigma: f64,
    pub parts: Vec<PartTruth>,
}
