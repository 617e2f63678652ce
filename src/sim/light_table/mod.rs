//! A simulated light table (issue 4): parts dropped onto the backlit table come to rest in
//! stable poses, touching, stacked, leaning against the walls or not yet settled, and the
//! camera at the image capture pose takes an image with the defects that make real ones
//! hard, with the ground truth of every part. The evaluation of the perception renders
//! hundreds of these in-process ([`LightTableSim::image`]); `pickcell sim-images` writes
//! them as PNG + JSON.
//!
//! - [`arrangement`]: where the parts come to rest (no rendering; checkable in bulk).
//! - [`imaging`]: mount error, supersampling, uneven backlight, exposure, blur, noise.
//! - [`truth`]: the ground-truth JSON types.
//!
//! Every image `index` of a `seed` has RNG streams of its own (one for the arrangement, one
//! for the imaging), so images can be made in any order, in parallel, and one alone.

pub mod arrangement;
pub mod imaging;
mod labels;
pub mod truth;

use std::sync::Mutex;

use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use arrangement::{Arrangement, Arranger, PlacedPart, Placement, Wall};
pub use truth::{GroundTruth, Mat4, PartState, PartTruth, iso_from_mat4, mat4};

use crate::cell::Cell;
use crate::geometry::TriMesh;
use crate::vision::render::{LabelImage, MAX_PARTS, Renderer, Scene, Shading, TableGeometry};
use crate::vision::{PinholeCamera, TableView};

/// Errors of the simulated light table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("light-table simulation: parameter `{key}` = {reason}")]
    Parameter { key: &'static str, reason: String },
    #[error("light-table simulation: the part has no stable poses")]
    NoStablePoses,
}

/// What is simulated, and how strongly. Every field has a default (serde `default`), so a
/// YAML or JSON file need give only what it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimParams {
    /// Parts per image (the paper keeps 10 on the table).
    pub parts: usize,
    /// Share of parts leaning against a wall.
    pub leaning_fraction: f64,
    /// Share of parts caught before settling.
    pub unsettled_fraction: f64,
    /// Chance that a part lying flat is dropped onto an earlier part on purpose (on top of
    /// the overlaps uniform placement gives).
    pub drop_on_part_fraction: f64,
    /// Tilt of a leaning part, degrees (range).
    pub lean_deg: [f64; 2],
    /// Tilt of a part lifted onto the middle of other parts, degrees (range; a part landing
    /// on another's edge tips over it by the angle at which it comes to rest instead).
    pub stack_tilt_deg: [f64; 2],
    /// An unsettled or leaning part is at least this far from every stable orientation,
    /// degrees.
    pub unsettled_min_deg: f64,
    /// Largest error of the camera mount per axis, millimetres and degrees.
    pub mount_error_mm: f64,
    pub mount_error_deg: f64,
    /// Supersampling factor per axis for anti-aliased edges (1 = none).
    pub supersample: u32,
    /// Global exposure factor per image (range).
    pub exposure_gain: [f64; 2],
    /// Relative light fall-off at the image's half-width radius from the principal point.
    pub vignette: f64,
    /// Largest relative deviation of the backlight's smooth gain field.
    pub backlight_field: f64,
    /// Gaussian blur, pixels (range).
    pub blur_sigma_px: [f64; 2],
    /// Sensor noise, grey levels (range).
    pub noise_sigma: [f64; 2],
    /// Parts whose pixels come this close (image pixels, Chebyshev) count as overlapping.
    pub touch_px: f64,
    /// Grey levels before exposure, vignetting and noise.
    pub backlight_grey: u8,
    pub part_grey: u8,
    pub marker_grey: u8,
    pub wall_grey: u8,
    pub outside_grey: u8,
}

impl Default for SimParams {
    fn default() -> Self {
        let s = Shading::default();
        SimParams {
            parts: 10,
            leaning_fraction: 0.10,
            unsettled_fraction: 0.05,
            drop_on_part_fraction: 0.10,
            lean_deg: [10.0, 45.0],
            stack_tilt_deg: [2.0, 8.0],
            unsettled_min_deg: 10.0,
            mount_error_mm: 2.0,
            mount_error_deg: 0.5,
            supersample: 2,
            exposure_gain: [0.75, 1.15],
            vignette: crate::sim::frames::VIGNETTE,
            backlight_field: 0.08,
            blur_sigma_px: [0.5, 0.9],
            noise_sigma: [2.0, 4.0],
            touch_px: 1.5,
            backlight_grey: s.backlight,
            part_grey: s.part,
            marker_grey: s.marker,
            wall_grey: s.wall_top,
            outside_grey: s.outside,
        }
    }
}

impl SimParams {
    /// # Errors
    /// [`SimError::Parameter`] naming the first field out of range.
    pub fn check(&self) -> Result<(), SimError> {
        let bad = |key: &'static str, reason: String| Err(SimError::Parameter { key, reason });
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        let range = |r: [f64; 2], lo: f64, hi: f64| {
            r.iter().all(|v| v.is_finite()) && lo <= r[0] && r[0] <= r[1] && r[1] <= hi
        };
        if self.parts > MAX_PARTS {
            return bad("parts", format!("{} (at most {MAX_PARTS})", self.parts));
        }
        for (key, v) in [
            ("leaning_fraction", self.leaning_fraction),
            ("unsettled_fraction", self.unsettled_fraction),
            ("drop_on_part_fraction", self.drop_on_part_fraction),
            ("vignette", self.vignette),
            ("backlight_field", self.backlight_field),
        ] {
            if !unit(v) {
                return bad(key, format!("{v} (give 0 to 1)"));
            }
        }
        if self.leaning_fraction + self.unsettled_fraction > 1.0 {
            return bad(
                "unsettled_fraction",
                format!(
                    "{} (with leaning_fraction, more than 1)",
                    self.unsettled_fraction
                ),
            );
        }
        for (key, r, lo, hi) in [
            ("lean_deg", self.lean_deg, 0.0, 89.0),
            ("stack_tilt_deg", self.stack_tilt_deg, 0.0, 45.0),
            ("exposure_gain", self.exposure_gain, 0.0, 10.0),
            ("blur_sigma_px", self.blur_sigma_px, 0.0, 5.0),
            ("noise_sigma", self.noise_sigma, 0.0, 100.0),
        ] {
            if !range(r, lo, hi) {
                return bad(key, format!("{r:?} (give lo <= hi within {lo}..={hi})"));
            }
        }
        for (key, v, hi) in [
            ("unsettled_min_deg", self.unsettled_min_deg, 60.0),
            ("mount_error_mm", self.mount_error_mm, 50.0),
            ("mount_error_deg", self.mount_error_deg, 10.0),
            ("touch_px", self.touch_px, 10.0),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return bad(key, format!("{v} (give 0 to {hi})"));
            }
        }
        if !(1..=4).contains(&self.supersample) {
            return bad("supersample", format!("{} (give 1 to 4)", self.supersample));
        }
        Ok(())
    }

    fn shading(&self) -> Shading {
        Shading {
            backlight: self.backlight_grey,
            part: self.part_grey,
            marker: self.marker_grey,
            wall_top: self.wall_grey,
            outside: self.outside_grey,
        }
    }
}

/// One simulated image: mono8, row-major, and its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SimImage {
    pub pixels: Vec<u8>,
    pub width_px: u32,
    pub height_px: u32,
    pub truth: GroundTruth,
}

/// Which RNG stream of an image.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stream {
    Arrangement = 0,
    Imaging = 1,
}

/// The RNG of one stream of image `index` of `seed`: ChaCha8 keyed by the seed and the
/// stream, on stream number `index`, so every image is reproducible on its own.
pub(crate) fn stream_rng(seed: u64, index: u64, stream: Stream) -> ChaCha8Rng {
    let key = seed ^ (stream as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rng = ChaCha8Rng::seed_from_u64(key);
    rng.set_stream(index);
    rng
}

/// The simulated light table of one cell, ready to make images: the supersampled renderer
/// (its ray LUT takes a few seconds to build) is made once and shared by every image.
/// `image` takes `&self`, so one simulator may serve several threads.
pub struct LightTableSim {
    params: SimParams,
    arranger: Arranger,
    camera: PinholeCamera,
    renderer: Renderer,
    mesh: TriMesh,
    table: TableGeometry,
    t_base_nominal_camera: nalgebra::Isometry3<f64>,
    t_base_table: nalgebra::Isometry3<f64>,
    markers_m: [[f64; 2]; 4],
    hull: Vec<Point3<f64>>,
    /// Label buffers of finished images, reused (a supersampled label image is ~120 MB).
    buffers: Mutex<Vec<LabelImage>>,
}

impl LightTableSim {
    /// # Errors
    /// As [`Arranger::new`]: parameters out of range, a part without stable poses.
    pub fn new(cell: &Cell, params: SimParams) -> Result<LightTableSim, SimError> {
        let arranger = Arranger::new(cell, &params)?;
        let camera = PinholeCamera::from_spec(&cell.file.camera);
        let renderer = Renderer::new(&imaging::supersampled(&camera, params.supersample));
        Ok(LightTableSim {
            arranger,
            camera,
            renderer,
            mesh: cell.part.mesh.clone(),
            table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
            t_base_nominal_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
            t_base_table: cell.t_base_table,
            markers_m: cell
                .file
                .light_table
                .markers_mm
                .map(|m| [m[0] * 1e-3, m[1] * 1e-3]),
            hull: cell
                .part
                .hull
                .vertices()
                .iter()
                .map(|v| Point3::new(v.x, v.y, v.z))
                .collect(),
            params,
            buffers: Mutex::new(Vec::new()),
        })
    }

    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// The camera of the images (the cell's; the renderer's is `supersample` times finer).
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// The arrangement of image `index` of `seed`, without rendering.
    pub fn arrangement(&self, seed: u64, index: u64) -> Arrangement {
        self.arranger.arrangement(seed, index)
    }

    /// Image `index` of `seed`: the same pixels and truth whenever and wherever it is made.
    pub fn image(&self, seed: u64, index: u64) -> SimImage {
        self.render(seed, index, false).0
    }

    /// As [`Self::image`], with the part labels at image resolution (row-major; a pixel
    /// shows part `i` as `1 + i` when any of its sub-pixels sees the part; see
    /// [`crate::vision::render::LabelImage`] for the other labels): for tests and for
    /// scoring segmentations.
    pub fn image_with_labels(&self, seed: u64, index: u64) -> (SimImage, Vec<u16>) {
        let (img, labels) = self.render(seed, index, true);
        (img, labels.unwrap_or_default())
    }

    fn render(&self, seed: u64, index: u64, want_labels: bool) -> (SimImage, Option<Vec<u16>>) {
        let arrangement = self.arrangement(seed, index);
        let mut rng = stream_rng(seed, index, Stream::Imaging);
        let t_base_camera =
            self.t_base_nominal_camera * imaging::mount_error(&mut rng, &self.params);
        let exposure = imaging::Exposure::draw(&mut rng, &self.params);
        let poses: Vec<_> = arrangement
            .parts
            .iter()
            .map(|p| self.t_base_table * p.t_table_part)
            .collect();
        let scene = Scene {
            t_base_camera,
            camera: *self.renderer.camera(),
            table: self.table.clone(),
            parts: poses.iter().map(|t| (&self.mesh, *t)).collect(),
        };
        let mut buf = self.take_buffer();
        self.renderer.render_mask_into(&scene, &mut buf);
        let s = self.params.supersample as usize;
        let (w, h) = (
            self.camera.width_px as usize,
            self.camera.height_px as usize,
        );
        let pixels = imaging::develop(
            &buf.labels,
            &self.camera,
            s,
            &self.params.shading(),
            self.params.vignette,
            &exposure,
            &mut rng,
        );
        let n = arrangement.parts.len();
        let radius = (self.params.touch_px * s as f64).ceil() as usize;
        let facts = labels::label_facts(&buf.labels, w * s, h * s, n, radius);
        let fine_labels = want_labels.then(|| labels::downsample(&buf.labels, w * s, h * s, s));
        self.put_buffer(buf);

        let view = TableView {
            camera: self.camera,
            t_table_camera: self.t_base_table.inverse() * t_base_camera,
        };
        let markers_px = self.markers_m.map(|m| {
            view.table_to_pixel([m[0], m[1], 0.0])
                .unwrap_or([f64::NAN, f64::NAN])
        });
        let parts = arrangement
            .parts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let state = match p.placement {
                    Placement::Unsettled => PartState::Unsettled,
                    Placement::Leaning { .. } => PartState::Leaning,
                    Placement::Flat { .. }
                        if arrangement.stacked(i) || !facts.touching[i].is_empty() =>
                    {
                        PartState::Overlapping
                    }
                    Placement::Flat { .. } => PartState::Settled,
                };
                let stable_pose = match (state, p.placement) {
                    (PartState::Settled, Placement::Flat { pose }) => Some(pose),
                    _ => None,
                };
                PartTruth {
                    stable_pose,
                    t_base_part: mat4(&poses[i]),
                    state,
                    near_wall: p.near_wall,
                    in_view: !facts.on_border[i] && self.projects_inside(&view, &p.t_table_part),
                    pixel_area: (facts.area[i] as f64 / (s * s) as f64).round() as u64,
                }
            })
            .collect();
        let truth = GroundTruth {
            seed,
            index,
            width_px: self.camera.width_px,
            height_px: self.camera.height_px,
            t_base_camera: mat4(&t_base_camera),
            t_base_table: mat4(&self.t_base_table),
            markers_px,
            exposure_gain: exposure.gain,
            blur_sigma_px: exposure.blur_sigma_px,
            noise_sigma: exposure.noise_sigma,
            parts,
        };
        (
            SimImage {
                pixels,
                width_px: self.camera.width_px,
                height_px: self.camera.height_px,
                truth,
            },
            fine_labels,
        )
    }

    /// Whether every hull vertex of the part projects inside the image.
    fn projects_inside(&self, view: &TableView, t_table_part: &nalgebra::Isometry3<f64>) -> bool {
        self.hull.iter().all(|v| {
            let p = t_table_part * v;
            view.table_to_pixel([p.x, p.y, p.z]).is_some_and(|px| {
                self.camera
                    .contains(&nalgebra::Point2::new(px[0], px[1]), 0.0)
            })
        })
    }

    fn take_buffer(&self) -> LabelImage {
        self.buffers
            .lock()
            .ok()
            .and_then(|mut b| b.pop())
            .unwrap_or_else(|| LabelImage {
                width: 0,
                height: 0,
                labels: Vec::new(),
                depth: Vec::new(),
            })
    }

    fn put_buffer(&self, buf: LabelImage) {
        if let Ok(mut b) = self.buffers.lock() {
            // keep one per thread that has used the simulator, at most a few
            if b.len() < 4 {
                b.push(buf);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_default_per_field_and_are_checked() {
        let p: SimParams = serde_json::from_str(r#"{ "parts": 3, "noise_sigma": [1.0, 1.5] }"#)
            .expect("partial parameters");
        assert_eq!(p.parts, 3);
        assert_eq!(p.noise_sigma, [1.0, 1.5]);
        assert_eq!(p.lean_deg, SimParams::default().lean_deg);
        assert!(p.check().is_ok());
        let bad = SimParams {
            blur_sigma_px: [0.9, 0.5],
            ..SimParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(SimError::Parameter {
                key: "blur_sigma_px",
                ..
            })
        ));
        assert!(serde_json::from_str::<SimParams>(r#"{ "partz": 3 }"#).is_err());
    }

    #[test]
    fn the_simulator_can_serve_several_threads() {
        fn shared<T: Send + Sync>() {}
        shared::<LightTableSim>();
    }

    #[test]
    fn image_streams_differ_by_index_and_by_purpose() {
        use rand::Rng;
        let mut a = stream_rng(1, 0, Stream::Arrangement);
        let mut b = stream_rng(1, 1, Stream::Arrangement);
        let mut c = stream_rng(1, 0, Stream::Imaging);
        let (x, y, z): (u64, u64, u64) = (a.random(), b.random(), c.random());
        assert!(x != y && x != z && y != z);
        assert_eq!(x, stream_rng(1, 0, Stream::Arrangement).random::<u64>());
    }
}
