//! Segmentation benchmark on the frames of `examples/write_frames.rs` (the same PNGs the
//! OpenCV peer `benches/peers/vision_peer.py` reads): `cargo bench --bench vision`.
//!
//! - `vision/segment`: histogram, backlight threshold and 8-connected blobs with stats, one
//!   frame per iteration, cycling through the frames (compare with the peer's
//!   `calcHist+level+threshold+connectedComponentsWithStats(8)`).
//! - `vision/label_only`: the labelling at a known level (the peer's
//!   `threshold+connectedComponentsWithStats(8) only`).
//!
//! Frames are read from `$PICKCELL_FRAMES` or `target/frames` (written by
//! `cargo run --release --example write_frames`, which the OpenCV peer reads too); when there
//! are none, the same seeded frames are rendered in memory.
//!
//! The marker step (`vision_markers/*`, compare with `benches/peers/marker_peer.py`) runs on
//! the frames of `examples/write_marker_frames.rs` (`$PICKCELL_MARKER_FRAMES` or
//! `target/marker_frames`; rendered in memory when absent): camera mount off its nominal
//! pose, anti-aliased, blurred, exposure changes, 10 parts.
//! - `vision_markers/segment_markers`: the combined step, `segment` (histogram, threshold,
//!   labelling) + `find_markers` (blob choice, grey-level centres, homography, pose, bias
//!   correction, pose again);
//! - `vision_markers/segment`, `vision_markers/label_only`, `vision_markers/find_markers`:
//!   its parts, for the breakdown (threshold = segment - label_only).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use pickcell::vision::TableView;
use pickcell::vision::markers::{MarkerLayout, find_markers};
use pickcell::vision::segment::{Mono8Image, Threshold, label_dark, segment};

fn frames() -> Vec<Mono8Image> {
    let dir = std::env::var_os("PICKCELL_FRAMES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/frames"));
    read_pngs(&dir).unwrap_or_else(|| {
        // the write_frames example's defaults: 3 frames, 10 parts, seed 1
        println!("no frames in {}: rendering them (seed 1)", dir.display());
        let cell = pickcell::cell::Cell::default_cell().expect("default cell");
        pickcell::sim::frames::flat_part_frames(&cell, 3, 10, 1)
            .into_iter()
            .map(|f| Mono8Image::new(f.width_px, f.height_px, f.pixels).expect("frame size"))
            .collect()
    })
}

fn marker_frames() -> Vec<Mono8Image> {
    let dir = std::env::var_os("PICKCELL_MARKER_FRAMES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/marker_frames"));
    read_pngs(&dir).unwrap_or_else(|| {
        // the write_marker_frames example's defaults: 3 frames, 10 parts, seed 1
        println!(
            "no marker frames in {}: rendering them (seed 1)",
            dir.display()
        );
        let cell = pickcell::cell::Cell::default_cell().expect("default cell");
        let renderer = pickcell::vision::render::Renderer::new(
            &pickcell::sim::frames::supersampled_camera(&cell),
        );
        pickcell::sim::frames::marker_frames(&cell, &renderer, 3, 10, 1)
            .into_iter()
            .map(|f| {
                Mono8Image::new(f.frame.width_px, f.frame.height_px, f.frame.pixels)
                    .expect("frame size")
            })
            .collect()
    })
}

/// The PNGs of `dir` in name order, `None` when there are none.
fn read_pngs(dir: &std::path::Path) -> Option<Vec<Mono8Image>> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "png"))
                .collect()
        })
        .unwrap_or_default();
    paths.sort();
    if paths.is_empty() {
        return None;
    }
    println!("{} frames from {}", paths.len(), dir.display());
    Some(
        paths
            .iter()
            .map(|p| {
                let g = image::open(p).expect("a PNG").into_luma8();
                let (w, h) = g.dimensions();
                Mono8Image::new(w, h, g.into_raw()).expect("frame size")
            })
            .collect(),
    )
}

fn bench_segment(c: &mut Criterion) {
    let frames = frames();
    let levels: Vec<Threshold> = frames
        .iter()
        .map(|f| Threshold::of_image(f).expect("backlight"))
        .collect();
    let mut group = c.benchmark_group("vision");
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(6));
    let mut k = 0;
    group.bench_function("segment", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(segment(black_box(&frames[k])).expect("backlight"))
        })
    });
    group.bench_function("label_only", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(label_dark(black_box(&frames[k]), levels[k]))
        })
    });
    group.finish();
}

fn bench_markers(c: &mut Criterion) {
    let frames = marker_frames();
    let cell = pickcell::cell::Cell::default_cell().expect("default cell");
    let (layout, nominal) = (MarkerLayout::of_cell(&cell), TableView::nominal(&cell));
    let segs: Vec<_> = frames
        .iter()
        .map(|f| segment(f).expect("backlight"))
        .collect();
    for (f, s) in frames.iter().zip(&segs) {
        find_markers(f, s, &layout, &nominal).expect("four markers");
    }
    let mut group = c.benchmark_group("vision_markers");
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(6));
    let mut k = 0;
    group.bench_function("segment_markers", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            let seg = segment(black_box(&frames[k])).expect("backlight");
            black_box(find_markers(&frames[k], &seg, &layout, &nominal).expect("markers"))
        })
    });
    group.bench_function("segment", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(segment(black_box(&frames[k])).expect("backlight"))
        })
    });
    group.bench_function("label_only", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(label_dark(black_box(&frames[k]), segs[k].threshold))
        })
    });
    group.bench_function("find_markers", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(
                find_markers(black_box(&frames[k]), &segs[k], &layout, &nominal).expect("markers"),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench_segment, bench_markers);
criterion_main!(benches);
