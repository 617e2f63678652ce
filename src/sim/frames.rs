//! Seeded camera frames of a cell from its image capture pose: parts lying in the pose of the
//! first grasp at random places, rendered exactly, then degraded with vignetting and sensor
//! noise as a real backlit frame is. Used by the segmentation benchmark and its OpenCV peer
//! (`examples/write_frames.rs`), so that both see the same pixels.
//!
//! [`marker_frames`] adds what the marker detection must cope with and be measured against
//! ([`crate::sim::optics`]): the camera mount off its nominal pose, anti-aliased pixels,
//! blur and exposure changes, with the true projections of the marker centres
//! (`examples/write_marker_frames.rs`, `tests/markers.rs`, the marker benchmark).

use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cell::Cell;
use crate::sim::optics;
use crate::vision::render::{Renderer, Scene, Shading, TableGeometry};
use crate::vision::{PinholeCamera, TableView};

/// Relative fall-off of the light at the image corners' radius (`1 - vignette * r^2`, `r`
/// from the centre over half the width), like the synthetic frame of `vision_bench.py`.
pub const VIGNETTE: f64 = 0.17;
/// Standard deviation of the additive sensor noise, grey levels.
pub const NOISE_SIGMA: f64 = 3.0;
/// Parts keep this far from the inner walls, metres.
const WALL_GAP_M: f64 = 0.015;

/// Supersampling factor of [`marker_frames`] (anti-aliased pixels).
pub const SUPERSAMPLE: u32 = 2;
/// Lens blur of [`marker_frames`], standard deviation in pixels.
pub const BLUR_SIGMA_PX: f64 = 0.7;
/// Largest mount translation error of [`marker_frames`], metres.
pub const MOUNT_ERROR_M: f64 = 0.003;
/// Largest mount rotation error of [`marker_frames`], radians (1 degree).
pub const MOUNT_ERROR_RAD: f64 = std::f64::consts::PI / 180.0;
/// Exposure gains of [`marker_frames`] are drawn from this range.
pub const GAIN_RANGE: std::ops::Range<f64> = 0.7..1.2;
/// In [`marker_frames`], part origins keep this far from the marker centres (a ring terminal
/// reaches ~25 mm from its origin), so every marker is visible.
const MARKER_GAP_M: f64 = 0.035;

/// A mono8 frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width_px: u32,
    pub height_px: u32,
    pub pixels: Vec<u8>,
}

/// `count` frames of `parts` parts each, from `seed`.
pub fn flat_part_frames(cell: &Cell, count: usize, parts: usize, seed: u64) -> Vec<Frame> {
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let renderer = Renderer::new(&camera);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pose = cell.part.grasp_poses.first().copied().unwrap_or(0);
    let half = cell
        .file
        .light_table
        .inner_size_mm
        .map(|v| v * 0.5e-3 - WALL_GAP_M);
    (0..count)
        .map(|_| {
            let poses: Vec<_> = (0..parts)
                .map(|_| {
                    cell.part_at(
                        rng.random_range(-half[0]..half[0]),
                        rng.random_range(-half[1]..half[1]),
                        rng.random_range(0.0..std::f64::consts::TAU),
                        pose,
                    )
                })
                .collect();
            let scene = Scene {
                t_base_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
                camera,
                table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
                parts: poses.iter().map(|p| (&cell.part.mesh, *p)).collect(),
            };
            let mut pixels = renderer.render_mono8(&scene, &Shading::default());
            degrade(&mut pixels, camera.width_px, camera.height_px, &mut rng);
            Frame {
                width_px: camera.width_px,
                height_px: camera.height_px,
                pixels,
            }
        })
        .collect()
}

/// Vignetting (multiplicative, radial) and Gaussian noise (Box-Muller), clamped to 0..=255.
pub fn degrade(pixels: &mut [u8], w: u32, h: u32, rng: &mut ChaCha8Rng) {
    let (cx, cy, r0) = (f64::from(w) / 2.0, f64::from(h) / 2.0, f64::from(w) / 2.0);
    for (i, p) in pixels.iter_mut().enumerate() {
        let (u, v) = ((i % w as usize) as f64 + 0.5, (i / w as usize) as f64 + 0.5);
        let r2 = ((u - cx).powi(2) + (v - cy).powi(2)) / (r0 * r0);
        let (a, b): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
        let noise = NOISE_SIGMA * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos();
        *p = (f64::from(*p) * (1.0 - VIGNETTE * r2) + noise)
            .round()
            .clamp(0.0, 255.0) as u8;
    }
}

/// A frame of [`marker_frames`] and its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerFrame {
    pub frame: Frame,
    /// The camera as it really was (the nominal camera, its mount off by the error).
    pub view: TableView,
    /// The true projections of the four marker centres (distorted pixels).
    pub markers_px: [[f64; 2]; 4],
    pub gain: f64,
}

/// `count` frames of `parts` parts each (kept clear of the markers), from `seed`, as a real
/// camera would see them: the mount off by up to [`MOUNT_ERROR_M`] and [`MOUNT_ERROR_RAD`],
/// anti-aliased ([`SUPERSAMPLE`]), blurred ([`BLUR_SIGMA_PX`]), exposure gain in
/// [`GAIN_RANGE`], then vignetted and noisy ([`degrade`]). `renderer` must be built for
/// [`supersampled_camera`] (about 2 s, so callers keep it).
pub fn marker_frames(
    cell: &Cell,
    renderer: &Renderer,
    count: usize,
    parts: usize,
    seed: u64,
) -> Vec<MarkerFrame> {
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pose = cell.part.grasp_poses.first().copied().unwrap_or(0);
    let lt = &cell.file.light_table;
    let half = lt.inner_size_mm.map(|v| v * 0.5e-3 - WALL_GAP_M);
    let markers = lt.markers_mm.map(|m| [m[0] * 1e-3, m[1] * 1e-3]);
    (0..count)
        .map(|_| {
            let err = optics::mount_error(&mut rng, MOUNT_ERROR_M, MOUNT_ERROR_RAD);
            let mut poses = Vec::with_capacity(parts);
            while poses.len() < parts {
                let (x, y) = (
                    rng.random_range(-half[0]..half[0]),
                    rng.random_range(-half[1]..half[1]),
                );
                let yaw = rng.random_range(0.0..std::f64::consts::TAU);
                if markers
                    .iter()
                    .all(|m| (m[0] - x).hypot(m[1] - y) >= MARKER_GAP_M)
                {
                    poses.push(cell.part_at(x, y, yaw, pose));
                }
            }
            let gain = rng.random_range(GAIN_RANGE);
            let (pixels, view) = render_real(cell, renderer, &err, &poses, gain, &mut rng);
            MarkerFrame {
                markers_px: markers.map(|m| {
                    view.table_to_pixel([m[0], m[1], 0.0])
                        .expect("markers in front of the camera")
                }),
                frame: Frame {
                    width_px: camera.width_px,
                    height_px: camera.height_px,
                    pixels,
                },
                view,
                gain,
            }
        })
        .collect()
}

/// The camera of [`marker_frames`]' renderer: the cell's, [`SUPERSAMPLE`] times finer.
pub fn supersampled_camera(cell: &Cell) -> PinholeCamera {
    optics::supersampled(&PinholeCamera::from_spec(&cell.file.camera), SUPERSAMPLE)
}

/// One frame as [`marker_frames`] makes them, with the mount error `err` (`T_tool0_camera *
/// err`) and parts at `T_base_part` `poses`; the mono8 pixels and the true view.
pub fn render_real(
    cell: &Cell,
    renderer: &Renderer,
    err: &Isometry3<f64>,
    poses: &[Isometry3<f64>],
    gain: f64,
    rng: &mut ChaCha8Rng,
) -> (Vec<u8>, TableView) {
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let t_base_camera = cell.t_base_tool0_icp * cell.t_tool0_camera * err;
    let scene = Scene {
        t_base_camera,
        camera: *renderer.camera(),
        table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
        parts: poses.iter().map(|p| (&cell.part.mesh, *p)).collect(),
    };
    let fine = renderer.render_mono8(&scene, &Shading::default());
    let f = renderer.camera().width_px / camera.width_px.max(1);
    let mut img = optics::box_down(
        &fine,
        renderer.camera().width_px,
        renderer.camera().height_px,
        f,
    );
    optics::gaussian_blur(&mut img, camera.width_px, camera.height_px, BLUR_SIGMA_PX);
    let mut pixels = optics::expose(&img, gain);
    degrade(&mut pixels, camera.width_px, camera.height_px, rng);
    let view = TableView {
        camera,
        t_table_camera: cell.t_base_table.inverse() * t_base_camera,
    };
    (pixels, view)
}
