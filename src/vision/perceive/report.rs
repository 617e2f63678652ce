//! The scene as JSON (`pickcell perceive --json`): plain numbers and names, so a script of
//! anyone's can read it. Transforms are row-major 4x4 matrices in metres; pixels follow
//! [`crate::vision::PinholeCamera::project`] (pixel `(u, v)` spans `[u, u + 1)`).

use nalgebra::Isometry3;
use serde::Serialize;

use super::{ObjectClass, Reason, Scene};
use crate::geometry::mat4::{Mat4, mat4};

/// A scene as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct SceneReport {
    pub width_px: u32,
    pub height_px: u32,
    /// The backlight's grey level and the threshold derived from it.
    pub backlight: u8,
    pub threshold: u8,
    /// `null` with `markers_error` when fewer than three markers were found.
    pub markers: Option<MarkersReport>,
    pub markers_error: Option<String>,
    /// The light table in the robot base frame (to carry table points to the robot).
    #[serde(rename = "T_base_table")]
    pub t_base_table: Mat4,
    pub objects: Vec<ObjectReport>,
}

/// The markers and the camera pose they fix.
#[derive(Debug, Clone, Serialize)]
pub struct MarkersReport {
    /// Sub-pixel centres, in the cell file's order (`null` for a covered marker: three fix
    /// the pose).
    pub centres_px: [Option<[f64; 2]>; 4],
    /// Which were recovered from the visible part of their rim (a part touches them).
    pub recovered_from_rim: [bool; 4],
    /// Reprojection RMS of the centres.
    pub rms_px: f64,
    /// Row-major 3x3: undistorted pixels (`K` times normalised coordinates) to table-frame
    /// metres on the table plane, `(x, y, w) = H (u, v, 1)`.
    pub homography_px_to_table: [[f64; 3]; 3],
    /// The lens blur measured on the markers (a Gaussian's sigma, pixels), if any.
    pub lens_blur_px: Option<f64>,
    /// The camera's optical frame in the robot base frame, as the markers fix it.
    #[serde(rename = "T_base_camera")]
    pub t_base_camera: Mat4,
}

/// One object.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectReport {
    pub id: usize,
    /// `identified` or `obstacle`.
    pub class: &'static str,
    /// Index into the bundle's stable poses (identified objects).
    pub stable_pose: Option<usize>,
    /// The part's pose in the robot base frame (identified objects).
    #[serde(rename = "T_base_part")]
    pub t_base_part: Option<Mat4>,
    /// Why it is an obstacle: `no_markers`, `tangled`, `on_wall`, `not_settled`,
    /// `similar_poses` or `localisation_failed`.
    pub reason: Option<Reason>,
    /// The reason in words, and its row of the paper's Table IV.
    pub reason_text: Option<String>,
    pub table_row: Option<&'static str>,
    /// XOR of the part rendered at the found pose and the blob, over the blob's area.
    pub deviation: Option<f64>,
    /// An obstacle's convex outline on the table (table frame, metres, counter-clockwise),
    /// extruded from the table up by `height_m`.
    pub outline_table_m: Option<Vec<[f64; 2]>>,
    /// The same outline's corners on the table surface in the robot base frame.
    pub outline_base_m: Option<Vec<[f64; 3]>>,
    pub height_m: Option<f64>,
    pub centroid_px: [f64; 2],
    pub area_px: u64,
    /// `[u_min, v_min, u_max, v_max]`, inclusive.
    pub bbox_px: [u32; 4],
}

impl SceneReport {
    /// The report of `scene`, with the table at `t_base_table`.
    pub fn new(scene: &Scene, t_base_table: &Isometry3<f64>) -> SceneReport {
        let markers = scene.markers.as_ref().map(|m| MarkersReport {
            centres_px: m.centres_px,
            recovered_from_rim: m.recovered,
            rms_px: m.rms_px,
            lens_blur_px: m.lens_blur_px,
            homography_px_to_table: std::array::from_fn(|i| {
                std::array::from_fn(|j| m.homography[(i, j)])
            }),
            t_base_camera: mat4(&(t_base_table * m.view.t_table_camera)),
        });
        let objects = scene
            .objects
            .iter()
            .map(|o| {
                let mut r = ObjectReport {
                    id: o.id,
                    class: "obstacle",
                    stable_pose: None,
                    t_base_part: None,
                    reason: o.reason,
                    reason_text: o.reason.map(|r| r.to_string()),
                    table_row: o.reason.map(|r| r.table_row()),
                    deviation: None,
                    outline_table_m: None,
                    outline_base_m: None,
                    height_m: None,
                    centroid_px: o.centroid_px,
                    area_px: o.area_px,
                    bbox_px: o.bbox_px,
                };
                match &o.class {
                    ObjectClass::Identified {
                        stable_pose,
                        t_base_part,
                        deviation,
                        ..
                    } => {
                        r.class = "identified";
                        r.stable_pose = Some(*stable_pose);
                        r.t_base_part = Some(mat4(t_base_part));
                        r.deviation = Some(*deviation);
                    }
                    ObjectClass::Obstacle {
                        outline_table_m,
                        height_m,
                    } => {
                        r.outline_table_m = Some(outline_table_m.clone());
                        r.outline_base_m = Some(
                            outline_table_m
                                .iter()
                                .map(|p| {
                                    let q = t_base_table * nalgebra::Point3::new(p[0], p[1], 0.0);
                                    [q.x, q.y, q.z]
                                })
                                .collect(),
                        );
                        r.height_m = Some(*height_m);
                    }
                }
                r
            })
            .collect();
        SceneReport {
            width_px: scene.width_px,
            height_px: scene.height_px,
            backlight: scene.threshold.backlight,
            threshold: scene.threshold.level,
            markers,
            markers_error: scene.markers_error.clone(),
            t_base_table: mat4(t_base_table),
            objects,
        }
    }
}
