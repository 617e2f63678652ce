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
use pickcell::sim::frames::flat_part_frames;
use pickcell::vision::segment::{Mono8Image, segment};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "target/frames".into()));
    let frames: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(3);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    std::fs::create_dir_all(&dir).expect("create the output directory");
    println!("seed {seed}");
    let cell = Cell::default_cell().expect("default cell");
    for (k, frame) in flat_part_frames(&cell, frames, n, seed)
        .into_iter()
        .enumerate()
    {
        let (w, h, pixels) = (frame.width_px, frame.height_px, frame.pixels);
        let img = Mono8Image::from_slice(w, h, &pixels).expect("frame size");
        let seg = segment(&img).expect("a frame with backlight");
        let png = dir.join(format!("frame_{k}.png"));
        GrayImage::from_raw(w, h, pixels)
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
            "width": w,
            "height": h,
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
