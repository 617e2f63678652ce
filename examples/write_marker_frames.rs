//! Writes seeded frames of the default cell as a real camera would see them
//! (`sim::frames::marker_frames`: mount off by up to 3 mm / 1 degree, anti-aliased, blurred,
//! exposure 0.7-1.2, vignetting and noise) with the truth and what `vision::markers` finds,
//! for the OpenCV peer (`benches/peers/marker_peer.py`) and the marker benchmark
//! (`benches/vision.rs`, `vision_markers/*`).
//!
//! `cargo run --release --example write_marker_frames -- [DIR] [FRAMES] [PARTS] [SEED]`
//! (defaults `target/marker_frames 3 10 1`): `DIR/frame_K.png` and `DIR/frame_K.markers.json`
//! with the camera (`K`, `D`), the marker layout (table metres), the priors both sides use
//! (each marker's nominal projection, search radius and expected area), the true projections
//! of the marker centres, the true `T_table_camera`, and pickcell's centres and pose.

use std::path::PathBuf;

use image::GrayImage;
use pickcell::cell::Cell;
use pickcell::sim::frames::{marker_frames, supersampled_camera};
use pickcell::vision::TableView;
use pickcell::vision::markers::{
    MarkerLayout, find_markers, projected_disc_area, search_radius_px,
};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::{Mono8Image, segment};

fn pose_json(t: &nalgebra::Isometry3<f64>) -> serde_json::Value {
    let m = t.to_homogeneous();
    serde_json::json!(
        (0..4)
            .map(|i| (0..4).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "target/marker_frames".into()));
    let frames: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(3);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    std::fs::create_dir_all(&dir).expect("create the output directory");
    let cell = Cell::default_cell().expect("default cell");
    let nominal = TableView::nominal(&cell);
    let layout = MarkerLayout::of_cell(&cell);
    let renderer = Renderer::new(&supersampled_camera(&cell));
    let cam = nominal.camera;
    let priors: Vec<_> = layout
        .centres_table_m
        .iter()
        .map(|c| {
            let p = [c[0], c[1], 0.0];
            serde_json::json!({
                "nominal_px": nominal.table_to_pixel(p),
                "search_radius_px": search_radius_px(&nominal, p),
                "area_px": projected_disc_area(&nominal, *c, layout.radius_m),
            })
        })
        .collect();
    println!("seed {seed}");
    for (k, f) in marker_frames(&cell, &renderer, frames, n, seed)
        .into_iter()
        .enumerate()
    {
        let (w, h) = (f.frame.width_px, f.frame.height_px);
        let img = Mono8Image::from_slice(w, h, &f.frame.pixels).expect("frame size");
        let seg = segment(&img).expect("a frame with backlight");
        let fit = find_markers(&img, &seg, &layout, &nominal).expect("four markers");
        let png = dir.join(format!("frame_{k}.png"));
        GrayImage::from_raw(w, h, f.frame.pixels)
            .expect("frame size")
            .save(&png)
            .expect("write the PNG");
        let err = fit
            .markers
            .iter()
            .map(|m| {
                let t = f.markers_px[m.index];
                (m.centre_px[0] - t[0]).hypot(m.centre_px[1] - t[1])
            })
            .fold(0.0, f64::max);
        let json = serde_json::json!({
            "png": png.file_name().and_then(|s| s.to_str()),
            "width": w,
            "height": h,
            "k": [cam.fx, cam.skew, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0],
            "d": cam.d,
            "markers_table_m": layout.centres_table_m,
            "marker_radius_m": layout.radius_m,
            "priors": priors,
            "gain": f.gain,
            "true_markers_px": f.markers_px,
            "true_t_table_camera": pose_json(&f.view.t_table_camera),
            "level": seg.threshold.level,
            "backlight": seg.threshold.backlight,
            "pickcell": {
                "markers_px": fit.markers.iter().map(|m| m.centre_px).collect::<Vec<_>>(),
                "blob_labels": fit.markers.iter().map(|m| m.blob_label).collect::<Vec<_>>(),
                "rms_px": fit.rms_px,
                "t_table_camera": pose_json(&fit.view.t_table_camera),
            },
        });
        let out = dir.join(format!("frame_{k}.markers.json"));
        std::fs::write(&out, serde_json::to_string_pretty(&json).expect("json"))
            .expect("write the truth");
        println!(
            "{}: gain {:.2}, {} blobs, markers {:?}, max centre error {err:.4} px, rms {:.4} px",
            png.display(),
            f.gain,
            seg.blobs.len(),
            fit.markers.iter().map(|m| m.blob_label).collect::<Vec<_>>(),
            fit.rms_px
        );
    }
}
