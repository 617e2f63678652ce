//! The reference database (paper 5.2): for every stable pose of the part, its silhouette
//! as the camera at the image capture pose sees it, over a grid of positions on the table
//! and yaws about the vertical; with each pose's localisation features (holes, principal
//! axis) and the lookup the online matcher filters it with (paper 6.1).
//!
//! **Resolution, measured** (`pickcell reference-db --study`, default cell, ring terminal,
//! 9 stable poses, about 4 px per mm; deviation as defined below; mean / p95 / max over 40
//! random poses per stable pose, the worst pose's p95 and max):
//!
//! | neighbour step | mean | p95 | max |
//! |---|---|---|---|
//! | position 0.125 mm (half a pixel) | 4.2% | 6.7% | 7.1% |
//! | position 0.25 mm (one pixel) | 0.5% | 1.2% | 1.6% |
//! | position 10 mm | 2.9% | 8.9% | 9.5% |
//! | position 20 mm | 4.9% | 15% | 18% |
//! | position 40 mm | 7.8% | 29% | 31% |
//! | yaw 0.5 deg | 3.0% | 5.5% | 6.5% |
//! | yaw 1 deg | 5.7% | 9.6% | 10% |
//! | yaw 2 deg | 10% | 16% | 16% |
//! | yaw 4 deg | 20% | 31% | 32% |
//!
//! Two things set the choice. First, a floor: binary silhouettes rendered at different
//! sub-pixel phases differ by up to ~4% (half a pixel) whatever the grid, because every
//! boundary pixel may flip; the grid only adds to it. Second, the yaw dominates for the flat
//! poses (a 30 mm part turned by 1 deg moves its ends by 2 px), while the position matters
//! through perspective only for the tall pose #6 (standing on its barrel end, 21 mm high,
//! the worst pose of every position row). The nearest entry of a grid, over 60 random true
//! poses per stable pose (p95, max):
//!
//! | grid | poses 0-3, 7, 8 | poses 4, 5 | pose 6 | entries | memory |
//! |---|---|---|---|---|---|
//! | 40 mm, 2 deg (default) | 6.9%, 7.5% | 9.7%, 12% | 14%, 17% | 113 400 | 122 MiB |
//! | 40 mm, 1 deg | 5.5%, 6.7% | 8.0%, 12% | 14%, 18% | 226 800 | ~245 MiB |
//! | 20 mm, 2 deg | 6.5%, 6.9% | 8.2%, 9.9% | 9.7%, 10% | 430 920 | ~465 MiB |
//! | 20 mm, 1 deg | 5.5%, 6.4% | 6.6%, 9.0% | 9.2%, 9.7% | 861 840 | ~930 MiB |
//!
//! What a matcher can tolerate per pose is bounded by how close another pose comes: the
//! smallest deviation of pose `i` from any other pose at the same place over all yaws
//! ([`study::pose_separation`], yaws 0.5 deg apart, 10 places), whose half is where a
//! threshold would sit. Measured (smallest over the places): pose 6 78% (half: 39%), poses
//! 4, 5 42-48% (21-24%), poses 2, 3 13-15% (6-7%), and poses 0, 1, 7, 8 only 3-9% (means
//! 6-16%): flat on the tongue (#0, 43% of drops) and upside down tilted 15 deg (#1, 16%)
//! have nearly the same outline, as the part is mirror-symmetric. So the default
//! 40 mm, 2 deg keeps the nearest entry at about half the tolerable deviation for poses 4-6,
//! and within a point or two of the sub-pixel floor for the rest (a finer grid gains about
//! one point of p95 for two to eight times the memory). For poses 0/1/7/8 no grid helps: the
//! silhouette alone cannot tell them apart below the floor, and the matcher must use the
//! features too (pose #0's hole is round, roundness 0.99, r 2.65 mm; #1's is an ellipse,
//! roundness 0.90, r 2.49 mm; #7/8 0.73).
//!
//! **Cost** of the default grid: 113 400 entries (9 poses x 10 x 7 positions x 180 yaws),
//! 128 MB (122 MiB, almost all masks: ~1.1 KB each), built in 55 s on two shared cores
//! (about 0.7 ms of CPU per silhouette), `pickcell reference-db`.
//!
//! **Entries.** Stable pose `i` at `(x, y)` on the table (table frame) and yaw `yaw` is
//! `T_base_part = T_base_table * Translation(x, y, 0) * Rz(yaw) * T_table_part(i)`, rendered
//! alone (no walls, markers: a pixel is set when the ray through its centre hits the part)
//! with [`Renderer::render_part`], which draws only within the part's pixel box but tests
//! the same rays as a whole frame. Each entry keeps the silhouette's tight box, centroid and
//! area, and the pixels packed in a [`BitMask`].
//!
//! **Deviation.** Two silhouettes differ by [`deviation`]: the XOR pixel count after
//! aligning their centroids (to the best integer shift within a pixel), over the first's
//! area. The matcher of paper 6.1 accepts a reference below a per-pose maximum deviation.
//!
//! **Lookup.** [`ReferenceDb::candidates`] gives the entries whose centroid is within
//! `tolerance.centre_px` of a blob's and whose box width and height are within
//! `tolerance.box_px`, through a bucket index over the image (no scan of all entries). Both
//! tolerances are measured at build time from how much the centroid and box change between
//! neighbouring entries, plus the configured slack.

mod build;
mod error;
mod features;
mod grid;
mod mask;
mod silhouette;
pub mod study;

pub use build::ReferenceInputs;
pub use error::ReferenceError;
pub use features::{AxisFeature, AxisSign, HoleFeature, PoseFeatures, pose_features};
pub use grid::{BlobSummary, Grid, LookupIndex, LookupTolerance};
pub use mask::BitMask;
pub use silhouette::{PixelBox, Silhouette, SilhouetteRenderer, centroid_offset, deviation};

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::cell::Cell;
use crate::config::schema::ReferenceDbSpec;
use crate::geometry::StablePose;
use crate::vision::PinholeCamera;
use crate::vision::render::Renderer;

/// One reference silhouette.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceEntry {
    /// Index into [`ReferenceDb::poses`].
    pub pose: u16,
    /// Position on the table (table frame) and yaw about the vertical.
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    pub silhouette: Silhouette,
}

/// A stable pose as the database knows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseInfo {
    /// The stable pose at position 0, yaw 0 (resting on z = 0 of the table frame).
    pub t_table_part: Isometry3<f64>,
    pub probability: f64,
    pub features: PoseFeatures,
}

/// The camera the silhouettes were rendered with (a serialisable [`PinholeCamera`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    pub width_px: u32,
    pub height_px: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub skew: f64,
    pub d: [f64; 5],
}

impl From<&PinholeCamera> for CameraModel {
    fn from(c: &PinholeCamera) -> CameraModel {
        CameraModel {
            width_px: c.width_px,
            height_px: c.height_px,
            fx: c.fx,
            fy: c.fy,
            cx: c.cx,
            cy: c.cy,
            skew: c.skew,
            d: c.d,
        }
    }
}

impl From<&CameraModel> for PinholeCamera {
    fn from(c: &CameraModel) -> PinholeCamera {
        PinholeCamera {
            width_px: c.width_px,
            height_px: c.height_px,
            fx: c.fx,
            fy: c.fy,
            cx: c.cx,
            cy: c.cy,
            skew: c.skew,
            d: c.d,
        }
    }
}

/// The reference database of one part in one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceDb {
    pub spec: ReferenceDbSpec,
    pub camera: CameraModel,
    pub t_base_camera: Isometry3<f64>,
    pub t_base_table: Isometry3<f64>,
    pub grid: Grid,
    pub poses: Vec<PoseInfo>,
    /// Pose-major, then x, y, yaw: see [`Grid::index`]. Entries the camera does not see
    /// are kept (empty), so the layout stays a grid.
    pub entries: Vec<ReferenceEntry>,
    pub index: LookupIndex,
    /// Measured lookup tolerances (see the module doc).
    pub tolerance: LookupTolerance,
    /// Wall-clock seconds the build took.
    pub build_s: f64,
}

impl ReferenceDb {
    /// Builds the database of `inputs` on the grid of `spec`, calling `progress(done, total)`
    /// after each entry.
    ///
    /// # Errors
    /// [`ReferenceError::Grid`] for a grid that is empty or too large,
    /// [`ReferenceError::Input`] for non-finite poses, an empty mesh or no stable pose.
    pub fn build(
        inputs: &ReferenceInputs,
        spec: &ReferenceDbSpec,
        progress: impl FnMut(usize, usize),
    ) -> Result<ReferenceDb, ReferenceError> {
        build::build(inputs, spec, progress)
    }

    /// The database of a cell, on its `reference_db` grid, for all stable poses of its part
    /// (default stable-pose tolerances). Builds the camera's renderer (0.5 s).
    ///
    /// # Errors
    /// As [`Self::build`], and [`ReferenceError::StablePoses`].
    pub fn for_cell(
        cell: &Cell,
        progress: impl FnMut(usize, usize),
    ) -> Result<ReferenceDb, ReferenceError> {
        let poses = cell_stable_poses(cell)?;
        let camera = PinholeCamera::from_spec(&cell.file.camera);
        let renderer = Renderer::new(&camera);
        let inputs = cell_inputs(cell, &renderer, &poses);
        ReferenceDb::build(&inputs, &cell.file.reference_db, progress)
    }

    /// The entry of stable pose `pose` at grid point `(ix, iy, iyaw)`.
    pub fn entry(&self, pose: usize, ix: usize, iy: usize, iyaw: usize) -> Option<&ReferenceEntry> {
        let g = &self.grid;
        if pose >= self.poses.len() || ix >= g.xs_m.len() || iy >= g.ys_m.len() {
            return None;
        }
        if iyaw >= g.yaws_rad.len() {
            return None;
        }
        self.entries.get(g.index(pose, ix, iy, iyaw))
    }

    /// Indices of the entries a blob may be, with the measured tolerances.
    pub fn candidates(&self, blob: &BlobSummary) -> Vec<usize> {
        self.index.candidates(&self.entries, blob, &self.tolerance)
    }

    /// Indices of the entries a blob may be, with given tolerances.
    pub fn candidates_within(&self, blob: &BlobSummary, tol: &LookupTolerance) -> Vec<usize> {
        self.index.candidates(&self.entries, blob, tol)
    }

    /// Bytes the database holds (structs and heap), the masks being almost all of it.
    pub fn heap_bytes(&self) -> usize {
        let masks: usize = self
            .entries
            .iter()
            .map(|e| e.silhouette.mask.heap_bytes())
            .sum();
        std::mem::size_of::<ReferenceDb>()
            + self.entries.len() * std::mem::size_of::<ReferenceEntry>()
            + masks
            + self.index.heap_bytes()
            + self.poses.len() * std::mem::size_of::<PoseInfo>()
            + (self.grid.xs_m.len() + self.grid.ys_m.len() + self.grid.yaws_rad.len()) * 8
    }
}

/// The stable poses of a cell's part, as the database uses them (default tolerances).
///
/// # Errors
/// [`ReferenceError::StablePoses`] when they cannot be computed.
pub fn cell_stable_poses(cell: &Cell) -> Result<Vec<StablePose>, ReferenceError> {
    // the cell computed them when it was built: the same list, so indices agree everywhere
    Ok(cell.part.stable_poses.clone())
}

/// The inputs of a cell's database: the camera at the ICP, the table, the part.
pub fn cell_inputs<'a>(
    cell: &'a Cell,
    renderer: &'a Renderer,
    poses: &'a [StablePose],
) -> ReferenceInputs<'a> {
    ReferenceInputs {
        renderer,
        t_base_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
        t_base_table: cell.t_base_table,
        inner_size_mm: cell.file.light_table.inner_size_mm,
        mesh: &cell.part.mesh,
        poses,
    }
}
