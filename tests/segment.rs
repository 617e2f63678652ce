//! `vision::segment` against independent references: a brute-force 8-connected flood fill
//! written here, the renderer's own per-pixel part labels, closed forms (rectangles, Otsu on
//! two-level histograms), and bad or random input that must never panic.

use std::collections::VecDeque;

use pickcell::cell::Cell;
use pickcell::vision::PinholeCamera;
use pickcell::vision::render::{LabelImage, MAX_PARTS, Renderer, Scene, Shading, TableGeometry};
use pickcell::vision::segment::{
    MAX_PIXELS, Mono8Image, SegmentError, Segmentation, Threshold, histogram, label_dark, otsu,
    segment,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Area, inclusive box `[u_min, v_min, u_max, v_max]`, centroid of pixel centres.
type Stats = (u64, [u32; 4], [f64; 2]);

/// 8-connected components of `pixels <= level` by breadth-first flood fill from seeds in
/// raster order (so in the order of their first pixel, as `segment` numbers them).
fn flood_fill(w: usize, h: usize, pixels: &[u8], level: u8) -> Vec<Stats> {
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    for seed in 0..w * h {
        if seen[seed] || pixels[seed] > level {
            continue;
        }
        seen[seed] = true;
        let mut q = VecDeque::from([seed]);
        let (mut n, mut su, mut sv) = (0u64, 0.0f64, 0.0f64);
        let mut b = [u32::MAX, u32::MAX, 0, 0];
        while let Some(p) = q.pop_front() {
            let (u, v) = (p % w, p / w);
            n += 1;
            su += u as f64 + 0.5;
            sv += v as f64 + 0.5;
            b = [
                b[0].min(u as u32),
                b[1].min(v as u32),
                b[2].max(u as u32),
                b[3].max(v as u32),
            ];
            for dv in -1i64..=1 {
                for du in -1i64..=1 {
                    let (x, y) = (u as i64 + du, v as i64 + dv);
                    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                        continue;
                    }
                    let k = y as usize * w + x as usize;
                    if !seen[k] && pixels[k] <= level {
                        seen[k] = true;
                        q.push_back(k);
                    }
                }
            }
        }
        out.push((n, b, [su / n as f64, sv / n as f64]));
    }
    out
}

fn assert_matches_flood_fill(img: &Mono8Image, seg: &Segmentation) {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let reference = flood_fill(w, h, img.pixels(), seg.threshold.level);
    assert_eq!(seg.blobs.len(), reference.len(), "blob count");
    for (i, (b, (area, bbox, c))) in seg.blobs.iter().zip(&reference).enumerate() {
        assert_eq!(b.label as usize, i + 1);
        assert_eq!(b.area, *area, "area of blob {}", b.label);
        let bb = [b.bbox.u_min, b.bbox.v_min, b.bbox.u_max, b.bbox.v_max];
        assert_eq!(bb, *bbox, "box of blob {}", b.label);
        for (ours, theirs) in b.centroid.iter().zip(c) {
            assert!((ours - theirs).abs() < 1e-9, "centroid of blob {}", b.label);
        }
        let border =
            bbox[0] == 0 || bbox[1] == 0 || bbox[2] as usize == w - 1 || bbox[3] as usize == h - 1;
        assert_eq!(b.touches_border, border, "border flag of blob {}", b.label);
    }
    // the runs cover exactly the dark pixels
    let labels = seg.label_image();
    for (p, l) in img.pixels().iter().zip(&labels) {
        assert_eq!(*p <= seg.threshold.level, *l != 0);
    }
}

/// Ten parts lying flat at seeded places on the table of the default cell, seen from the
/// image capture pose.
fn rendered(seed: u64) -> (LabelImage, Vec<u8>) {
    let cell = Cell::default_cell().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = nalgebra::Vector3::from(cell.file.grasps[0].rest_normal_part);
    let half = cell
        .file
        .light_table
        .inner_size_mm
        .map(|v| v * 0.5e-3 - 0.015);
    let poses: Vec<_> = (0..10)
        .map(|_| {
            cell.part_on_table(
                rng.random_range(-half[0]..half[0]),
                rng.random_range(-half[1]..half[1]),
                rng.random_range(0.0..std::f64::consts::TAU),
                &normal,
            )
        })
        .collect();
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let scene = Scene {
        t_base_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
        camera,
        table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
        parts: poses.iter().map(|p| (&cell.part.mesh, *p)).collect(),
    };
    let mask = Renderer::new(&camera).render_mask(&scene);
    let mono = mask.shade(&Shading::default());
    (mask, mono)
}

/// Radial fall-off of the lamp by up to `vignette` and Gaussian noise of `sigma` levels.
fn degrade(pixels: &mut [u8], w: usize, h: usize, vignette: f64, sigma: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (cx, cy, r0) = (w as f64 / 2.0, h as f64 / 2.0, w as f64 / 2.0);
    for (i, p) in pixels.iter_mut().enumerate() {
        let (u, v) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
        let r2 = ((u - cx).powi(2) + (v - cy).powi(2)) / (r0 * r0);
        let (a, b): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
        let n = sigma * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos();
        *p = (f64::from(*p) * (1.0 - vignette * r2) + n)
            .round()
            .clamp(0.0, 255.0) as u8;
    }
}

/// Every part whose pixels form one whole blob has that blob's area, box and centroid as
/// computed from the renderer's labels; returns how many parts did.
fn parts_match_render_labels(mask: &LabelImage, seg: &Segmentation) -> usize {
    let w = mask.width as usize;
    let labels = seg.label_image();
    let mut matched = 0;
    for part in 1..=10u16 {
        assert!(usize::from(part) < MAX_PARTS);
        let px: Vec<usize> = (0..mask.labels.len())
            .filter(|&k| mask.labels[k] == part)
            .collect();
        let Some(&first) = px.first() else { continue };
        let blob = labels[first];
        if blob == 0 || px.iter().any(|&k| labels[k] != blob) {
            continue;
        }
        let b = &seg.blobs[blob as usize - 1];
        if b.area != px.len() as u64 {
            continue; // touches another dark thing (part, marker, wall)
        }
        let n = px.len() as f64;
        let cu = px.iter().map(|&k| (k % w) as f64 + 0.5).sum::<f64>() / n;
        let cv = px.iter().map(|&k| (k / w) as f64 + 0.5).sum::<f64>() / n;
        let bb = [
            px.iter().map(|&k| k % w).min().unwrap() as u32,
            px.iter().map(|&k| k / w).min().unwrap() as u32,
            px.iter().map(|&k| k % w).max().unwrap() as u32,
            px.iter().map(|&k| k / w).max().unwrap() as u32,
        ];
        assert_eq!([b.bbox.u_min, b.bbox.v_min, b.bbox.u_max, b.bbox.v_max], bb);
        assert!((b.centroid[0] - cu).abs() < 1e-9 && (b.centroid[1] - cv).abs() < 1e-9);
        assert!(!b.touches_border);
        matched += 1;
    }
    matched
}

#[test]
fn rendered_frames_match_flood_fill_and_render_labels_with_and_without_noise() {
    for seed in [1u64, 7] {
        let (mask, clean) = rendered(seed);
        let (w, h) = (mask.width, mask.height);
        let img = Mono8Image::new(w, h, clean.clone()).unwrap();
        let seg = segment(&img).unwrap();
        assert_eq!(seg.threshold.backlight, Shading::default().backlight);
        assert_eq!(seg.threshold.level, 117);
        assert_matches_flood_fill(&img, &seg);
        let clean_matched = parts_match_render_labels(&mask, &seg);
        assert!(
            clean_matched >= 8,
            "seed {seed}: {clean_matched} whole parts"
        );

        // uneven backlight (20 % fall-off at the width's radius) and noise: same blobs
        let mut noisy = clean;
        degrade(&mut noisy, w as usize, h as usize, 0.2, 4.0, seed);
        let img = Mono8Image::new(w, h, noisy).unwrap();
        let seg_noisy = segment(&img).unwrap();
        assert_matches_flood_fill(&img, &seg_noisy);
        assert_eq!(parts_match_render_labels(&mask, &seg_noisy), clean_matched);
        assert_eq!(seg_noisy.blobs.len(), seg.blobs.len());
    }
}

#[test]
fn rectangles_have_closed_form_stats_and_diagonal_contact_joins() {
    let (w, h) = (40u32, 30u32);
    let mut px = vec![235u8; (w * h) as usize];
    let mut fill = |u0: u32, v0: u32, u1: u32, v1: u32| {
        for v in v0..=v1 {
            for u in u0..=u1 {
                px[(v * w + u) as usize] = 25;
            }
        }
    };
    fill(3, 4, 12, 9); // 10 x 6
    fill(20, 10, 24, 14); // 5 x 5, then a diagonal neighbour
    fill(25, 15, 25, 15);
    fill(0, 25, 39, 29); // along the bottom border
    let seg = segment(&Mono8Image::new(w, h, px).unwrap()).unwrap();
    assert_eq!(seg.blobs.len(), 3);
    let a = &seg.blobs[0];
    assert_eq!(a.area, 60);
    assert_eq!(a.centroid, [8.0, 7.0]); // (3 + 13) / 2, (4 + 10) / 2
    assert!(!a.touches_border);
    let b = &seg.blobs[1];
    assert_eq!(b.area, 26);
    assert_eq!((b.bbox.u_max, b.bbox.v_max, b.bbox.width()), (25, 15, 6));
    assert!((b.centroid[0] - (25.0 * 22.5 + 25.5) / 26.0).abs() < 1e-12);
    assert!(seg.blobs[2].touches_border);
    assert_eq!(seg.blobs[2].area, 200);
}

#[test]
fn threshold_closed_forms() {
    let mut hist = [0u64; 256];
    hist[25] = 1000;
    hist[235] = 9000;
    // every split in [25, 235) separates the two levels equally well: the first is kept
    assert_eq!(otsu(&hist), Some(25));
    let t = Threshold::from_histogram(&hist).unwrap();
    assert_eq!((t.backlight, t.level), (235, 117));
    // a larger dark share (walls, outside) does not move the cut
    hist[60] = 50_000;
    hist[90] = 20_000;
    let t = Threshold::from_histogram(&hist).unwrap();
    assert_eq!((t.backlight, t.level), (235, 117));
    // a single level has no split
    let mut one = [0u64; 256];
    one[200] = 5;
    assert_eq!(otsu(&one), None);
    assert_eq!(Threshold::from_histogram(&one).unwrap().backlight, 200);
    assert!(matches!(
        Threshold::from_histogram(&[0; 256]),
        Err(SegmentError::NoBacklight { .. })
    ));
    assert_eq!(histogram(&[1, 2, 2, 3, 3, 3, 255])[3], 3);
}

#[test]
fn bad_inputs_are_errors_or_empty_never_panics() {
    assert!(matches!(
        Mono8Image::new(10, 10, vec![0; 99]),
        Err(SegmentError::LengthMismatch {
            expected: 100,
            got: 99,
            ..
        })
    ));
    assert!(matches!(
        Mono8Image::new(0, 10, vec![]),
        Err(SegmentError::ZeroSize { .. })
    ));
    assert!(matches!(
        Mono8Image::new(10, 0, vec![]),
        Err(SegmentError::ZeroSize { .. })
    ));
    assert!(matches!(
        Mono8Image::from_slice(u32::MAX, u32::MAX, &[]),
        Err(SegmentError::TooLarge { .. })
    ));
    assert!(matches!(
        Mono8Image::new(10_001, 10_000, vec![]),
        Err(SegmentError::TooLarge {
            max: MAX_PIXELS,
            ..
        })
    ));
    assert!(Mono8Image::new(10_000, 10_000, vec![]).is_err()); // 100 MP allowed, but 0 bytes
    let white = Mono8Image::new(64, 48, vec![235; 64 * 48]).unwrap();
    assert!(segment(&white).unwrap().blobs.is_empty());
    // a noisy white frame: no speckle (plain Otsu would split the noise)
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let noisy: Vec<u8> = (0..64 * 48).map(|_| rng.random_range(225..=245)).collect();
    let noisy = Mono8Image::new(64, 48, noisy).unwrap();
    assert!(segment(&noisy).unwrap().blobs.is_empty());
    let black = Mono8Image::new(64, 48, vec![0; 64 * 48]).unwrap();
    assert!(matches!(
        segment(&black),
        Err(SegmentError::NoBacklight { level: 0, .. })
    ));
    // labelling at an explicit level of an all-dark image: one blob, the whole frame
    let seg = label_dark(
        &black,
        Threshold {
            backlight: 235,
            level: 117,
        },
    );
    assert_eq!(seg.blobs.len(), 1);
    assert_eq!(seg.blobs[0].area, 64 * 48);
    assert!(seg.blobs[0].touches_border);
    let one = Mono8Image::new(1, 1, vec![255]).unwrap();
    assert!(segment(&one).unwrap().blobs.is_empty());
    assert_eq!(one.get(1, 0), None);
}

#[test]
fn random_bytes_and_sizes_never_panic_and_match_flood_fill() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261215);
    for case in 0..3000 {
        let (w, h) = (rng.random_range(0..70u32), rng.random_range(0..70u32));
        let n = (w * h) as usize;
        let len = if case % 10 == 0 {
            rng.random_range(0..n + 3)
        } else {
            n
        };
        // uniform bytes, or sparse dark specks on a lamp, or dark/bright blocks
        let kind = case % 3;
        let bytes: Vec<u8> = (0..len)
            .map(|_| match kind {
                0 => rng.random(),
                1 if rng.random_bool(0.2) => rng.random_range(0..60),
                1 => rng.random_range(200..=255),
                _ => [0u8, 255][rng.random_range(0..2)],
            })
            .collect();
        match Mono8Image::new(w, h, bytes) {
            Err(SegmentError::ZeroSize { .. }) => assert!(w == 0 || h == 0),
            Err(SegmentError::LengthMismatch { .. }) => assert_ne!(len, n),
            Err(e) => panic!("unexpected {e}"),
            Ok(img) => match segment(&img) {
                Ok(seg) => assert_matches_flood_fill(&img, &seg),
                Err(SegmentError::NoBacklight { level, min }) => assert!(level < min),
                Err(e) => panic!("unexpected {e}"),
            },
        }
    }
}
