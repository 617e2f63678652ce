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

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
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

/// The whole of paper 6.1 on one image: `perceive` (threshold, labelling, markers and pose,
/// objects cut to the table, database lookup, matching, localisation refined against renders),
/// on seeded simulated light-table images of 10 parts (`sim::light_table`, seed 1). With the
/// default cell's bundle (`default_cell.bundle` here, or `$PICKCELL_BUNDLE`, made by
/// `pickcell precompute`), its reference database; without one (a clean clone, or
/// `cargo test --all-targets`), a coarse database built on the spot, which exercises the same
/// code but is not the configuration to quote.
fn bench_perceive(c: &mut Criterion) {
    use pickcell::precompute::CellBundle;
    use pickcell::sim::light_table::{LightTableSim, SimParams};
    use pickcell::vision::perceive::{PerceptionModel, PerceptionParams, perceive};
    use pickcell::vision::reference::{ReferenceDb, cell_inputs, cell_stable_poses};
    use pickcell::vision::render::Renderer;

    let cell = pickcell::cell::Cell::default_cell().expect("default cell");
    let renderer = Renderer::new(&pickcell::vision::PinholeCamera::from_spec(
        &cell.file.camera,
    ));
    let path = std::env::var_os("PICKCELL_BUNDLE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("default_cell.bundle"));
    let db = match CellBundle::read(&path, &cell.digest) {
        Ok(b) => b.content.reference,
        Err(e) => {
            println!("no current bundle ({e}): a coarse reference database (80 mm, 6 deg)");
            let spec = pickcell::config::schema::ReferenceDbSpec {
                position_step_mm: 80.0,
                yaw_step_deg: 6.0,
                ..cell.file.reference_db.clone()
            };
            let poses = cell_stable_poses(&cell).expect("stable poses");
            ReferenceDb::build(&cell_inputs(&cell, &renderer, &poses), &spec, |_, _| {})
                .expect("reference database")
        }
    };
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(&cell, &db, &params);
    let sim = LightTableSim::new(&cell, SimParams::default()).expect("simulator");
    // eight images: the cycle over the first four is the mean the README quotes; each on
    // its own gives the per-image times whose median the issue budgets
    let images: Vec<Mono8Image> = (0..8)
        .map(|i| {
            let s = sim.image(1, i);
            Mono8Image::new(s.width_px, s.height_px, s.pixels).expect("image size")
        })
        .collect();
    let mut group = c.benchmark_group("vision_perceive");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    let mut k = 0;
    group.bench_function("perceive", |b| {
        b.iter(|| {
            k = (k + 1) % 4;
            black_box(perceive(black_box(&images[k]), &model).expect("perceive"))
        })
    });
    group.measurement_time(Duration::from_secs(3));
    for (i, img) in images.iter().enumerate() {
        group.bench_with_input(BenchmarkId::new("image", i), img, |b, img| {
            b.iter(|| black_box(perceive(black_box(img), &model).expect("perceive")))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_segment, bench_markers, bench_perceive);
criterion_main!(benches);
