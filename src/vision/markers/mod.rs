//! The four table markers and, from them, the camera's pose relative to the table (paper
//! 6.1): the markers fix the table plane in the image, so part localisation needs no
//! hand-eye calibration; the camera's mount may be a few millimetres and up to about a
//! degree off its nominal pose.
//!
//! [`find_markers`] takes the frame's [`Segmentation`], picks the marker blobs near where the
//! nominal mount projects the markers ([`detect`]: round, filled, of the disc's size),
//! measures their centres to sub-pixel accuracy from the grey levels, fits the homography and
//! the camera pose ([`pose`]), corrects the centres for the perspective bias of a disc's
//! centroid, and fits again. A marker merged with a part touching it (one blob, of the
//! wrong size and shape) is recovered from the visible part of its rim ([`rim`]) when
//! enough of it is seen; such a marker says so ([`MarkerSource::Rim`]).
//!
//! Accuracy on rendered frames (anti-aliased, blurred, vignetted, noisy, exposure 0.7-1.2,
//! mount off by up to 3 mm and 1 degree; `tests/markers.rs`, `benches/peers/marker_peer.py`):
//! centres within 0.04 px of the true projections (rms 0.02 px; the thresholded blobs'
//! centroids: 0.09 px), the pose reprojecting table points at 0-20 mm height within 0.03 px
//! and mapping pixels back to them within 0.01 mm. Recovered markers, on the simulator's
//! frames (seed 1, 500 frames: 77 recovered; seed 2, 200 frames: 48; `examples/
//! marker_recovery.rs`): mean 0.03 px, max 0.10 px off the truth, against mean 0.017 px and
//! max 0.075 px for the markers seen whole.
//!
//! Nothing here panics on any image: a frame without usable markers is a [`MarkerError`].

pub mod detect;
mod error;
pub mod pose;
pub mod rim;

use nalgebra::{Isometry3, Matrix3};

pub use detect::{
    AREA_TOLERANCE, EDGE_BAND_PX, MAX_ANISOTROPY, MIN_CONTRAST, MIN_FILL, MOUNT_ROTATION_TOL_RAD,
    MOUNT_TRANSLATION_TOL_M, SEARCH_MARGIN, projected_disc_area, search_radius_px,
};
pub use error::MarkerError;

use crate::cell::Cell;
use crate::vision::TableView;
use crate::vision::segment::{Mono8Image, Segmentation};

/// The bound on the refined pose's rms reprojection error of the four centres, pixels. The
/// centres are good to a few hundredths of a pixel; a blob wrongly taken for a marker, or
/// intrinsics that do not fit, give pixels.
pub const MAX_RMS_PX: f64 = 0.5;

/// The bound on a recovered marker's distance to the pose's projection when the pose has
/// redundancy, pixels: recovered centres are measured within about 0.1 px of the truth and
/// the fit leaves them within 0.03 px (500 simulated frames); a part's outline taken for
/// the rim would leave more.
pub const MAX_RECOVERED_RESIDUAL_PX: f64 = 0.1;

/// Where the markers are on the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerLayout {
    /// Centres in the table frame (metres, on the surface `z = 0`), in the cell file's order.
    pub centres_table_m: [[f64; 2]; 4],
    pub radius_m: f64,
}

impl MarkerLayout {
    /// The markers of a cell file (`light_table.markers_mm`, `marker_diameter_mm`).
    pub fn of_cell(cell: &Cell) -> MarkerLayout {
        let t = &cell.file.light_table;
        MarkerLayout {
            centres_table_m: t.markers_mm.map(|m| [m[0] * 1e-3, m[1] * 1e-3]),
            radius_m: 0.5e-3 * t.marker_diameter_mm,
        }
    }
}

/// How a marker's centre was measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MarkerSource {
    /// Its own disc-shaped blob: the grey-level centroid ([`detect`]).
    Blob,
    /// Recovered from the visible part of its rim, in a blob it shares with a part
    /// touching it ([`rim`]).
    Rim {
        /// The shared blob's label (it stays an object for perception).
        merged_label: u32,
        /// Fraction of the rim seen (rays with a rim point on the fitted disc).
        rim_fraction: f64,
        /// Rms distance of those rim points to the fitted disc, pixels.
        rim_rms_px: f64,
    },
}

/// One marker found in the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// 0..4, as in the cell file.
    pub index: usize,
    /// The projection of the marker's centre (distorted pixels, the coordinates of
    /// [`crate::vision::PinholeCamera::project`]): the grey-level centroid, corrected for the
    /// perspective bias.
    pub centre_px: [f64; 2],
    /// Pixels of its blob (for a recovered marker: of the blob it shares with a part).
    pub area_px: u64,
    /// Its blob's [`crate::vision::segment::Blob::label`] (so perception can skip it); 0 (no
    /// blob) for a marker recovered from its rim, whose blob is shared with a part and must
    /// stay an object (an obstacle at least).
    pub blob_label: u32,
    /// Distance from `centre_px` to the fitted pose's projection of the marker centre.
    pub residual_px: f64,
    /// Its own blob, or recovered from its rim.
    pub source: MarkerSource,
}

impl Marker {
    /// Whether the marker was recovered from the rim of a blob it shares with a part.
    pub fn recovered(&self) -> bool {
        matches!(self.source, MarkerSource::Rim { .. })
    }
}

/// The markers of one frame and the camera pose they fix.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerFit {
    /// The markers found, in the cell file's order: all four, or three when one is covered
    /// (three fix the pose exactly, with no redundancy: the pose must then lie within twice
    /// the mount tolerance of the nominal one).
    pub markers: Vec<Marker>,
    /// The marker not found, if any.
    pub missing: Vec<usize>,
    /// The nominal camera (intrinsics are not estimated) at the estimated pose.
    pub view: TableView,
    /// Undistorted pixels to table metres on `z = 0`
    /// ([`TableView::homography_table_from_undistorted_px`] of `view`).
    pub homography: Matrix3<f64>,
    /// Rms of the markers' `residual_px`.
    pub rms_px: f64,
}

/// Finds the four markers of `layout` in `img` (segmented as `seg`) near where the camera at
/// its `nominal` pose would see them, and estimates the camera's pose from them.
///
/// Errors: [`MarkerError::Missing`] for markers not found (covered, merged with a part,
/// out of view); [`MarkerError::Degenerate`] when the centres fix no pose;
/// [`MarkerError::PoorFit`] when the pose does not reproject them within [`MAX_RMS_PX`];
/// [`MarkerError::SizeMismatch`] when `img`, `seg` and the camera are of different sizes.
pub fn find_markers(
    img: &Mono8Image,
    seg: &Segmentation,
    layout: &MarkerLayout,
    nominal: &TableView,
) -> Result<MarkerFit, MarkerError> {
    let cam = &nominal.camera;
    let (image, segmentation, camera) = (
        (img.width(), img.height()),
        (seg.width, seg.height),
        (cam.width_px, cam.height_px),
    );
    if image != segmentation || image != camera {
        return Err(MarkerError::SizeMismatch {
            image,
            segmentation,
            camera,
        });
    }

    let mut found = [None; 4];
    let mut near = [None; 4];
    for (i, c) in layout.centres_table_m.iter().enumerate() {
        let p = [c[0], c[1], 0.0];
        near[i] = nominal
            .table_to_pixel(p)
            .filter(|q| q[0].is_finite() && q[1].is_finite());
        let (Some(q), Some(radius), Some(area)) = (
            near[i],
            search_radius_px(nominal, p),
            detect::projected_disc_area(nominal, *c, layout.radius_m),
        ) else {
            continue;
        };
        found[i] = detect::detect(img, seg, q, radius, area).or_else(|| {
            let shape = rim::DiscShape::of(nominal, *c, layout.radius_m)?;
            recover(img, seg, q, radius, &shape, area)
        });
    }
    let fit = fit_pose(&found, &near, layout, nominal);
    let recovered =
        |f: &Option<detect::Detection>| f.is_some_and(|d| d.source != MarkerSource::Blob);
    if !found.iter().any(recovered) {
        return fit;
    }
    let believed = fit.as_ref().is_ok_and(|f| {
        f.markers
            .iter()
            .all(|m| !m.recovered() || m.residual_px <= MAX_RECOVERED_RESIDUAL_PX)
    });
    if believed {
        return fit;
    }
    // a recovered marker the others contradict: the fit of the markers seen whole, if any
    let whole = found.map(|f| f.filter(|d| d.source == MarkerSource::Blob));
    match (fit, fit_pose(&whole, &near, layout, nominal)) {
        (_, Ok(f)) => Ok(f),
        (Err(e), Err(_)) | (Ok(_), Err(e)) => Err(e),
    }
}

/// The pose fixed by the markers `found` (`near` their nominal projections, for the
/// errors), as [`find_markers`] describes.
fn fit_pose(
    found: &[Option<detect::Detection>; 4],
    near: &[Option<[f64; 2]>; 4],
    layout: &MarkerLayout,
    nominal: &TableView,
) -> Result<MarkerFit, MarkerError> {
    let cam = &nominal.camera;
    let missing: Vec<usize> = (0..4).filter(|&i| found[i].is_none()).collect();
    if missing.len() > 1 {
        return Err(MarkerError::Missing {
            near_px: missing.iter().map(|&i| near[i]).collect(),
            markers: missing,
        });
    }
    let seen: Vec<(usize, detect::Detection)> =
        (0..4).filter_map(|i| found[i].map(|f| (i, f))).collect();
    let own_blob = |f: &detect::Detection| f.source == MarkerSource::Blob;
    for (a, (i, fi)) in seen.iter().enumerate() {
        for (j, fj) in &seen[a + 1..] {
            // recovered markers share their blob with a part (two may share the walls')
            if own_blob(fi) && own_blob(fj) && fi.label == fj.label {
                return Err(MarkerError::Degenerate {
                    reason: format!("markers {i} and {j} are the same blob"),
                });
            }
        }
    }

    let pts: Vec<[f64; 2]> = seen
        .iter()
        .map(|(i, _)| layout.centres_table_m[*i])
        .collect();
    let no_pose = || MarkerError::Degenerate {
        reason: "the marker centres fix no camera pose (collinear, or the table not in front)"
            .into(),
    };
    let measured: Vec<[f64; 2]> = seen.iter().map(|(_, f)| f.centre_px).collect();
    let t_nominal = nominal.t_table_camera.inverse();
    let t0 = if let (Ok(p4), Ok(m4)) = (
        <[[f64; 2]; 4]>::try_from(pts.as_slice()),
        <[[f64; 2]; 4]>::try_from(measured.as_slice()),
    ) {
        pose::estimate(cam, &p4, &m4).ok_or_else(no_pose)?.0
    } else {
        // three markers fix the pose exactly: start from the nominal mount, which is near
        // enough to pick the right solution, and check the result stays near it
        pose::refine(cam, &t_nominal, &pts, &measured)
            .ok_or_else(no_pose)?
            .0
    };
    // perspective bias of the disc centroids under this pose, then the pose again
    let view0 = view_of(nominal, &t0);
    let mut corrected = measured.clone();
    for (k, c) in pts.iter().enumerate() {
        let (Some(centroid), Some(centre)) = (
            pose::disc_centroid_px(&view0, *c, layout.radius_m),
            view0.table_to_pixel([c[0], c[1], 0.0]),
        ) else {
            return Err(no_pose());
        };
        corrected[k] = [
            measured[k][0] - (centroid[0] - centre[0]),
            measured[k][1] - (centroid[1] - centre[1]),
        ];
    }
    let (t, r) = pose::refine(cam, &t0, &pts, &corrected).ok_or_else(no_pose)?;
    let rms_px = (r.norm_squared() / pts.len() as f64).sqrt();
    let fits = rms_px <= MAX_RMS_PX; // false for NaN too
    if !fits {
        return Err(MarkerError::PoorFit {
            rms_px,
            bound_px: MAX_RMS_PX,
        });
    }
    if let [lost] = missing[..] {
        // with no redundancy, only a pose within the mount tolerance is believed
        let d = t * t_nominal.inverse();
        let (dt, dr) = (d.translation.vector.norm(), d.rotation.angle());
        if dt > 2.0 * detect::MOUNT_TRANSLATION_TOL_M || dr > 2.0 * detect::MOUNT_ROTATION_TOL_RAD {
            return Err(MarkerError::Missing {
                markers: vec![lost],
                near_px: vec![near[lost]],
            });
        }
    }
    let view = view_of(nominal, &t);
    let homography = view
        .homography_table_from_undistorted_px()
        .ok_or_else(no_pose)?;
    let markers = seen
        .iter()
        .enumerate()
        .map(|(k, (i, f))| Marker {
            index: *i,
            centre_px: corrected[k],
            area_px: f.area,
            blob_label: if own_blob(f) { f.label } else { 0 },
            residual_px: r[2 * k].hypot(r[2 * k + 1]),
            source: f.source,
        })
        .collect();
    Ok(MarkerFit {
        markers,
        missing,
        view,
        homography,
        rms_px,
    })
}

/// The marker nominally at `near_px` (searched within `radius_px`; `shape` and `area_px`
/// of its nominal projection) recovered from its rim in a blob merged with a part
/// ([`rim::recover`]).
fn recover(
    img: &Mono8Image,
    seg: &Segmentation,
    near_px: [f64; 2],
    radius_px: f64,
    shape: &rim::DiscShape,
    area_px: f64,
) -> Option<detect::Detection> {
    let fit = rim::recover(img, seg, near_px, radius_px, shape, area_px)?;
    let area = (fit.label as usize)
        .checked_sub(1)
        .and_then(|k| seg.blobs.get(k))
        .map_or(0, |b| b.area);
    Some(detect::Detection {
        label: fit.label,
        area,
        centre_px: fit.centre_px,
        source: MarkerSource::Rim {
            merged_label: fit.label,
            rim_fraction: fit.rim_fraction,
            rim_rms_px: fit.rms_px,
        },
    })
}

/// The nominal camera at `T_camera_table`.
fn view_of(nominal: &TableView, t_camera_table: &Isometry3<f64>) -> TableView {
    TableView {
        camera: nominal.camera,
        t_table_camera: t_camera_table.inverse(),
    }
}
