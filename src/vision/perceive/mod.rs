//! Perception (paper 6.1): from a backlit camera image to the objects on the light table,
//! each identified (stable pose and `T_base_part` in the robot base frame) or an obstacle with
//! the reason it was not identified.
//!
//! 1. Threshold against the backlight and label the dark pixels ([`crate::vision::segment`]).
//! 2. Find the four markers and fix the camera's pose relative to the table from them
//!    ([`crate::vision::markers`]): perception never relies on hand-eye calibration.
//! 3. Cut the blobs to the table's inner area less the markers' discs (walls, markers and the
//!    parts touching them part ways; such a part is *cut*, partly hidden).
//! 4. Sort the objects: reaching the image border (on the wall), too large for one part or
//!    near another (tangled), or a candidate part (a cut one is compared on what is seen, and
//!    is "on the wall" when no pose explains it).
//! 5. Match each candidate against the reference database and localise it
//!    ([`identify`]), accepting a stable pose only when exactly one explains the blob.
//!
//! Everything is a plain function of the image and the bundle's database: no I/O, no clock.

mod coverage;
mod error;
mod identify;
mod lens_blur;
mod local_mask;
mod objects;
mod photometric;
mod placement;
mod plane_moments;
mod render_check;
mod report;
mod scene;

pub use error::PerceiveError;
pub use identify::{BlobVerdict, PoseScore};
pub use placement::Placement;
pub use report::{MarkersReport, ObjectReport, SceneReport};
pub use scene::{ObjectClass, Reason, Scene, SceneMarkers, SceneObject};

use nalgebra::Isometry3;

use crate::cell::Cell;
use crate::geometry::TriMesh;
use crate::vision::TableView;
use crate::vision::markers::{Marker, MarkerLayout, find_markers};
use crate::vision::reference::ReferenceDb;
use crate::vision::segment::{Mono8Image, Segmentation, segment};
use identify::Views;
use local_mask::LocalMask;
use objects::InnerArea;

/// The ring around a blob's box whose grey levels give its local backlight, pixels.
const RING_PX: usize = 6;

/// The tunable limits of perception. The defaults are set from the simulated evaluation
/// (`examples/vision_eval.rs`, see the README): the correct pose's deviation after
/// localisation sits at the sub-pixel floor, well below these.
#[derive(Debug, Clone, PartialEq)]
pub struct PerceptionParams {
    /// Largest XOR deviation (over the blob's area) of the localised silhouette for a pose
    /// to be accepted, per stable pose; poses beyond the list use the last value.
    pub max_deviation: Vec<f64>,
    /// Largest mean offset of the outline (XOR pixels per outline pixel of the render): the
    /// same for thin and wide silhouettes, where the XOR over the area is not.
    pub max_edge_deviation_px: f64,
    /// Poses whose best centroid-aligned candidate deviates more are not localised at all.
    pub coarse_deviation: f64,
    /// A second pose within this deviation of the accepted one (holes agreeing) makes the
    /// object "similar-looking poses".
    pub ambiguity_margin: f64,
    /// Poses whose entry-aligned deviation is within this of the best pose's are rendered
    /// and refined (the others cannot win).
    pub render_margin: f64,
    /// The refined silhouette's centroid and axis must agree with the blob's this well
    /// (metres, radians).
    pub converged_m: f64,
    pub converged_rad: f64,
    /// Stable poses whose silhouette from above is less elongated than this (sqrt of the
    /// second-moment ratio) do not fix their yaw well enough: their parts are reported as
    /// "localisation failed", never with a guessed yaw.
    pub min_pose_elongation: f64,
    /// A compact pose's yaw fitted to the grey levels is taken only when its standard error
    /// (from the fit's curvature and residual) is below this, radians.
    pub max_photometric_yaw_sigma_rad: f64,
    /// Holes smaller than this (pixels) are ignored (noise, anti-aliasing).
    pub min_hole_area_px: usize,
    /// A hole must lie this close to where the pose puts it.
    pub hole_position_tolerance_m: f64,
    /// Relative difference of a hole's area from the reference.
    pub hole_area_tolerance: f64,
    /// Absolute difference of a hole's roundness (minor / major axis) from the reference.
    pub hole_roundness_tolerance: f64,
    /// Blobs smaller than this are dust, not objects (table-plane area).
    pub min_object_area_m2: f64,
    /// A blob larger than this factor times the largest single-part silhouette is tangled.
    pub tangled_area_factor: f64,
    /// A blob with another this close (on the table plane) may rest on it: tangled.
    pub touching_gap_m: f64,
    /// Height to which obstacles are extruded.
    pub obstacle_height_m: f64,
    /// A part by a wall is identified only when at most this share of its rendered
    /// silhouette lies outside the inner area (hidden in the wall's image).
    pub max_hidden_fraction: f64,
    /// How far an identified part may seem to reach into a wall, metres (the localisation
    /// error): a part leaning on a wall can show a stable pose's silhouette where its high
    /// end is hidden, but that pose, lying flat there, would stand in the wall.
    pub wall_tolerance_m: f64,
    /// The grey levels must agree with the identified pose's shape: after fitting the
    /// part's coverage to them, no square of a few pixels may miss by more than this
    /// root-mean-square residual (units of coverage, the contrast being 1) or
    /// `grey_noise_factor` times the image's noise there, whichever is larger. A part
    /// resting on a vertex, not settled, can show a stable pose's outline to within a fifth
    /// of a pixel; its grey levels along the outline do not follow.
    pub max_grey_residual: f64,
    pub grey_noise_factor: f64,
}

impl Default for PerceptionParams {
    fn default() -> Self {
        PerceptionParams {
            max_deviation: vec![0.05],
            max_edge_deviation_px: 0.22,
            coarse_deviation: 0.45,
            ambiguity_margin: 0.008,
            render_margin: 0.05,
            converged_m: 5e-5,
            converged_rad: 6e-3,
            min_pose_elongation: 1.6,
            max_photometric_yaw_sigma_rad: 0.0017,
            min_hole_area_px: 12,
            hole_position_tolerance_m: 0.0015,
            hole_area_tolerance: 0.08,
            hole_roundness_tolerance: 0.04,
            min_object_area_m2: 2e-6,
            tangled_area_factor: 1.25,
            touching_gap_m: 0.0005,
            obstacle_height_m: 0.03,
            max_hidden_fraction: 0.2,
            wall_tolerance_m: 0.0002,
            max_grey_residual: 0.155,
            grey_noise_factor: 4.0,
        }
    }
}

impl PerceptionParams {
    /// The maximum deviation of stable pose `pose`.
    pub fn max_deviation_of(&self, pose: usize) -> f64 {
        self.max_deviation
            .get(pose)
            .or(self.max_deviation.last())
            .copied()
            .unwrap_or(0.0)
    }
}

/// What perception needs from the cell and its bundle.
#[derive(Debug, Clone)]
pub struct PerceptionModel<'a> {
    /// The markers on the table.
    pub markers: MarkerLayout,
    /// The camera on its nominal mount at the image capture pose: where to look for the
    /// markers (the pose itself comes from them).
    pub nominal: TableView,
    pub db: &'a ReferenceDb,
    pub mesh: &'a TriMesh,
    /// The triangle across each edge of the mesh's triangles
    /// ([`TriMesh::edge_neighbours`]), to fill its images from their outlines.
    pub mesh_neighbours: Vec<[u32; 3]>,
    /// The markers' disc, to measure the lens blur on.
    pub(crate) marker_disc: lens_blur::MarkerDisc,
    pub params: &'a PerceptionParams,
    /// The light table's inner size, metres.
    pub inner_size_m: [f64; 2],
    pub t_base_table: Isometry3<f64>,
}

impl<'a> PerceptionModel<'a> {
    /// The model of `cell` with its bundle's database `db`.
    pub fn new(
        cell: &'a Cell,
        db: &'a ReferenceDb,
        params: &'a PerceptionParams,
    ) -> PerceptionModel<'a> {
        let markers = MarkerLayout::of_cell(cell);
        PerceptionModel {
            marker_disc: lens_blur::MarkerDisc::new(markers.radius_m),
            markers,
            nominal: TableView::nominal(cell),
            db,
            mesh: &cell.part.mesh,
            mesh_neighbours: cell.part.mesh.edge_neighbours(),
            params,
            inner_size_m: cell.file.light_table.inner_size_mm.map(|v| v * 1e-3),
            t_base_table: cell.t_base_table,
        }
    }
}

impl PerceptionModel<'_> {
    /// The pixels of `view`'s image whose centres the part at `t_table_part` (table frame)
    /// covers, in the box of its projected vertices cut to the image: `(u0, v0, width,
    /// height, set)`, `set` row-major (for pictures of what was found). `None` when the part
    /// is not in front of the camera or not in the image.
    pub fn part_pixels(
        &self,
        view: &TableView,
        t_table_part: &Isometry3<f64>,
    ) -> Option<(i64, i64, usize, usize, Vec<bool>)> {
        coverage::silhouette(
            &view.camera,
            self.part_mesh(),
            &(view.t_table_camera.inverse() * t_table_part),
        )
    }

    /// The part's mesh with its edges' neighbours, for the fills.
    fn part_mesh(&self) -> coverage::PartMesh<'_> {
        coverage::PartMesh {
            mesh: self.mesh,
            neighbours: &self.mesh_neighbours,
        }
    }
}

/// Perceives one image (paper 6.1): threshold and label, find the markers and the camera pose
/// they fix, and identify and localise every object. With fewer than three markers found, the
/// scene has no `markers` and every object is an obstacle ("no markers on image"), placed
/// through the nominal camera pose.
///
/// # Errors
/// [`PerceiveError::SizeMismatch`] for a frame of another size than the camera's,
/// [`PerceiveError::Segment`] for a frame without backlight.
pub fn perceive(img: &Mono8Image, model: &PerceptionModel) -> Result<Scene, PerceiveError> {
    let cam = &model.nominal.camera;
    if (img.width(), img.height()) != (cam.width_px, cam.height_px) {
        return Err(PerceiveError::SizeMismatch {
            image: (img.width(), img.height()),
            camera: (cam.width_px, cam.height_px),
        });
    }
    let seg = segment(img)?;
    let (markers, markers_error, objects) =
        match find_markers(img, &seg, &model.markers, &model.nominal) {
            Ok(fit) => {
                let lens_blur_px =
                    lens_blur::from_markers(img, &seg, &fit.view, &fit.markers, &model.marker_disc);
                let objects =
                    perceive_objects(img, &seg, model, &fit.view, &fit.markers, lens_blur_px);
                let markers = SceneMarkers {
                    centres_px: std::array::from_fn(|i| {
                        fit.markers
                            .iter()
                            .find(|m| m.index == i)
                            .map(|m| m.centre_px)
                    }),
                    recovered: std::array::from_fn(|i| {
                        fit.markers.iter().any(|m| m.index == i && m.recovered())
                    }),
                    homography: fit.homography,
                    rms_px: fit.rms_px,
                    view: fit.view,
                    lens_blur_px,
                };
                (Some(markers), None, objects)
            }
            Err(e) => {
                let objects = unplaced_objects(&seg, model);
                (None, Some(e.to_string()), objects)
            }
        };
    Ok(Scene {
        width_px: img.width(),
        height_px: img.height(),
        threshold: seg.threshold,
        markers,
        markers_error,
        objects,
    })
}

/// `gap_m` on the table in pixels of `view` at the table's centre (at least one).
fn touching_gap_px(view: &TableView, gap_m: f64) -> u32 {
    let scale = view
        .table_to_pixel([0.0, 0.0, 0.0])
        .zip(view.table_to_pixel([0.01, 0.0, 0.0]));
    let px_per_m = scale.map_or(0.0, |(a, b)| (b[0] - a[0]).hypot(b[1] - a[1]) / 0.01);
    ((gap_m * px_per_m).round() as u32).clamp(1, 64)
}

/// Without markers: every blob on the nominal table area is an obstacle, placed through the
/// nominal camera pose.
fn unplaced_objects(seg: &Segmentation, model: &PerceptionModel) -> Vec<SceneObject> {
    let area = InnerArea::new(
        &model.nominal,
        model.inner_size_m,
        &model.markers,
        seg.width,
        seg.height,
    );
    objects_on_table(seg, model, &model.nominal, &area, &[], |_, _, _, _| {
        (
            BlobVerdict::Rejected(Reason::NoMarkers),
            Vec::new(),
            Vec::new(),
        )
    })
}

/// The objects of `seg` on the table seen through `view`, in `area` (blobs `skip_labels`
/// left out, dust smaller than the minimum area dropped), each classified by
/// `classify(index, blobs, mask, table-plane area)`.
fn objects_on_table(
    seg: &Segmentation,
    model: &PerceptionModel,
    view: &TableView,
    area: &InnerArea,
    skip_labels: &[u32],
    mut classify: impl FnMut(usize, &[objects::TableBlob], &LocalMask, f64) -> Classified,
) -> Vec<SceneObject> {
    let params = model.params;
    let blobs = objects::table_blobs(seg, area, skip_labels);
    let mut out = Vec::new();
    for (i, blob) in blobs.iter().enumerate() {
        let mask = LocalMask::from_runs(blob.runs.iter(), blob.bbox, 1);
        let Some(m) = mask.moments() else { continue };
        let area_m2 = plane_moments::PlaneMoments::of(&m, view, 0.0).map_or(0.0, |p| p.area_m2);
        if area_m2 < params.min_object_area_m2 {
            continue;
        }
        let (verdict, scores, holes_px) = classify(i, &blobs, &mask, area_m2);
        let (class, reason) = match verdict {
            BlobVerdict::Identified {
                pose,
                placement,
                deviation,
                edge_deviation_px,
            } => {
                let t_table_part = placement.t_table_place() * model.db.poses[pose].t_table_part;
                (
                    ObjectClass::Identified {
                        stable_pose: pose,
                        placement,
                        t_base_part: model.t_base_table * t_table_part,
                        deviation,
                        edge_deviation_px,
                    },
                    None,
                )
            }
            BlobVerdict::Rejected(reason) => (
                ObjectClass::Obstacle {
                    outline_table_m: objects::obstacle_outline(
                        blob,
                        view,
                        params.obstacle_height_m,
                    ),
                    height_m: params.obstacle_height_m,
                },
                Some(reason),
            ),
        };
        out.push(SceneObject {
            id: out.len(),
            area_px: blob.area_px,
            centroid_px: m.centre_px,
            bbox_px: blob.bbox,
            class,
            reason,
            scores,
            holes_px,
        });
    }
    out
}

/// What a blob was classified as: the verdict, the pose scores and the holes seen.
type Classified = (BlobVerdict, Vec<PoseScore>, Vec<[f64; 2]>);

/// Perceives the objects of a segmented image seen through `view` (the marker-fixed camera
/// pose), leaving out the blobs of the `markers` seen whole, with the lens blur measured on
/// them (`None`: the first photometric fit measures it).
pub fn perceive_objects(
    img: &Mono8Image,
    seg: &Segmentation,
    model: &PerceptionModel,
    view: &TableView,
    markers: &[Marker],
    lens_blur_px: Option<f64>,
) -> Vec<SceneObject> {
    let marker_labels: Vec<u32> = markers.iter().map(|m| m.blob_label).collect();
    let db = model.db;
    let params = model.params;
    let views = Views {
        actual: *view,
        reference: TableView {
            camera: (&db.camera).into(),
            t_table_camera: db.t_base_table.inverse() * db.t_base_camera,
        },
        seen: None,
    };
    let area = InnerArea::new(
        view,
        model.inner_size_m,
        &model.markers,
        seg.width,
        seg.height,
    );
    let check = render_check::RenderCheck {
        part: model.part_mesh(),
        view: *view,
        area: &area,
        inner_size_m: model.inner_size_m,
        image: img,
        dark_level: seg.threshold.level,
        lens_blur_px: std::cell::Cell::new(lens_blur_px),
    };
    let smallest_part_m2 = db
        .poses
        .iter()
        .map(|p| p.features.area_m2)
        .fold(f64::INFINITY, f64::min);
    let largest_part_m2 = db
        .poses
        .iter()
        .map(|p| p.features.area_m2)
        .fold(0.0, f64::max);
    let gap_px = touching_gap_px(view, model.params.touching_gap_m);
    objects_on_table(
        seg,
        model,
        view,
        &area,
        &marker_labels,
        |i, blobs, mask, area_m2| {
            // a cut blob showing less than the visible share of the smallest pose cannot be
            // identified (the observed area, seen in perspective, is if anything larger)
            let too_hidden =
                blobs[i].cut && area_m2 < (1.0 - params.max_hidden_fraction) * smallest_part_m2;
            if blobs[i].at_border || too_hidden {
                (
                    BlobVerdict::Rejected(Reason::OnWall),
                    Vec::new(),
                    Vec::new(),
                )
            } else if area_m2 > params.tangled_area_factor * largest_part_m2
                || objects::near_another(blobs, i, gap_px)
            {
                (
                    BlobVerdict::Rejected(Reason::Tangled),
                    Vec::new(),
                    Vec::new(),
                )
            } else {
                // the outline against the local backlight, inside the area (a part by a wall
                // would grow into the wall's image); the mask stays 1 px clear of its box
                let local = mask
                    .rethreshold(img, RING_PX, seg.threshold.level)
                    .map(|l| l.clipped(&area).0.padded(1))
                    .unwrap_or_else(|| mask.clone());
                let (verdict, scores, holes) =
                    identify::identify(db, &views, params, &check, &local, blobs[i].cut);
                // a part by a wall that no pose explains is reported as on the wall
                let verdict = match verdict {
                    BlobVerdict::Rejected(Reason::NotSettled) if blobs[i].cut => {
                        BlobVerdict::Rejected(Reason::OnWall)
                    }
                    v => v,
                };
                (verdict, scores, holes)
            }
        },
    )
}
