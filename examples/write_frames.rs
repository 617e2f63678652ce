//! Writes seeded camera frames of the default cell (image capture pose, parts lying flat at
//! random places), with vignetting and sensor noise as a real backlit frame has, and what
//! `vision::segment` finds in each, for the OpenCV peer (`benches/peers/vision_peer.py`) and
//! the segmentation benchmark (`benches/vision.rs`).
//!
//! `cargo run --release --example write_frames -- [DIR] [FRAMES] [PARTS] [SEED]`
//! (defaults `target/frames 3 10 1`): `DIR/frame_K.png` and `DIR/frame_K.blobs.json`.

use std::path::PathBuf;

use image::GrayImage;
use pickcell::cell::Cell;
use pickcell::vision::PinholeCamera;
use pickcell::vision::render::{Renderer, Scene, Shading, TableGeometry};
use pickcell::vision::segment::{Mono8Image, segment};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative fall-off of the light at the image corners' radius (`1 - VIGNETTE * r^2`, `r`
/// from the centre over half the width), like the synthetic frame of `vision_bench.py`.
const VIGNETTE: f64 = 0.17;
/// Standard deviation of the additive sensor noise, grey levels.
const NOISE_SIGMA: f64 = 3.0;

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "target/frames".into()));
    let frames: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(3);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    std::fs::create_dir_all(&dir).expect("create the output directory");
    println!("seed {seed}");
    let cell = Cell::default_cell().expect("default cell");
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let renderer = Renderer::new(&camera);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = nalgebra::Vector3::from(cell.file.grasps[0].rest_normal_part);
    let half = cell
        .file
        .light_table
        .inner_size_mm
        .map(|v| v * 0.5e-3 - 0.015);
    for k in 0..frames {
        let poses: Vec<_> = (0..n)
            .map(|_| {
                cell.part_on_table(
                    rng.random_range(-half[0]..half[0]),
                    rng.random_range(-half[1]..half[1]),
                    rng.random_range(0.0..std::f64::consts::TAU),
                    &normal,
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
        let img =
            Mono8Image::from_slice(camera.width_px, camera.height_px, &pixels).expect("frame size");
        let seg = segment(&img).expect("a frame with backlight");
        let png = dir.join(format!("frame_{k}.png"));
        GrayImage::from_raw(camera.width_px, camera.height_px, pixels)
            .expect("frame size")
            .save(&png)
            .expect("write the PNG");
        let blobs: Vec<_> = seg
            .blobs
            .iter()
            .map(|b| {
                serde_json::json!({
                    "label": b.label,
                    "area": b.area,
                    "bbox": [b.bbox.u_min, b.bbox.v_min, b.bbox.u_max, b.bbox.v_max],
                    "centroid": b.centroid,
                    "touches_border": b.touches_border,
                })
            })
            .collect();
        let json = serde_json::json!({
            "png": png.file_name().and_then(|s| s.to_str()),
            "width": camera.width_px,
            "height": camera.height_px,
            "backlight": seg.threshold.backlight,
            "level": seg.threshold.level,
            "blobs": blobs,
        });
        let out = dir.join(format!("frame_{k}.blobs.json"));
        std::fs::write(&out, serde_json::to_string_pretty(&json).expect("json"))
            .expect("write the blobs");
        println!(
            "{}: backlight {} level {}, {} blobs ({} off the border)",
            png.display(),
            seg.threshold.backlight,
            seg.threshold.level,
            seg.blobs.len(),
            seg.blobs.iter().filter(|b| !b.touches_border).count()
        );
    }
}

/// Vignetting (multiplicative, radial) and Gaussian noise (Box-Muller), clamped to 0..=255.
fn degrade(pixels: &mut [u8], w: u32, h: u32, rng: &mut ChaCha8Rng) {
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
