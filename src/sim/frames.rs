//! Seeded camera frames of a cell from its image capture pose: parts lying in the pose of the
//! first grasp at random places, rendered exactly, then degraded with vignetting and sensor
//! noise as a real backlit frame is. Used by the segmentation benchmark and its OpenCV peer
//! (`examples/write_frames.rs`), so that both see the same pixels.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cell::Cell;
use crate::vision::PinholeCamera;
use crate::vision::render::{Renderer, Scene, Shading, TableGeometry};

/// Relative fall-off of the light at the image corners' radius (`1 - vignette * r^2`, `r`
/// from the centre over half the width), like the synthetic frame of `vision_bench.py`.
pub const VIGNETTE: f64 = 0.17;
/// Standard deviation of the additive sensor noise, grey levels.
pub const NOISE_SIGMA: f64 = 3.0;
/// Parts keep this far from the inner walls, metres.
const WALL_GAP_M: f64 = 0.015;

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
