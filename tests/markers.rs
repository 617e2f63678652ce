//! `vision::markers` against independent truth: frames rendered from a camera whose mount is
//! off its nominal pose (seeded: up to 3 mm and 1 degree), anti-aliased (rendered at twice
//! the resolution and box-averaged), blurred, vignetted, noisy and under- or over-exposed;
//! the truth is the projection of the marker centres through the camera as it really was.
//! Also: covered markers are reported missing by index, markers merged with a part are
//! recovered from their rim (synthetic discs of known centre, simulated frames against the
//! simulator's truth) or refused when too little of it is seen, and no image makes it panic.

use std::sync::OnceLock;

use nalgebra::Point2;
use pickcell::cell::Cell;
use pickcell::sim::frames::{self, MarkerFrame, render_real, supersampled_camera};
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::sim::optics;
use pickcell::vision::markers::{MarkerError, MarkerFit, MarkerLayout, find_markers, rim};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::{Mono8Image, segment};
use pickcell::vision::{PinholeCamera, TableView};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Marker centres are within this of the true projections. Measured: max 0.030 px, rms
/// 0.018 px over the ten frames below (`--nocapture` prints them; the thresholded blob's
/// centroid: max 0.091 px). Part of that is the truth's own limit: 2x2 supersampling
/// quantises each rim pixel's coverage to quarters.
const CENTRE_BOUND_PX: f64 = 0.06;
/// The estimated pose reprojects table points (0-20 mm high) within this of the true camera
/// (measured: max 0.029 px).
const REPROJECTION_BOUND_PX: f64 = 0.1;
/// And maps the true pixels of table points back within this, metres (measured: max
/// 0.007 mm).
const TABLE_BOUND_M: f64 = 3e-5;

fn cell() -> &'static Cell {
    static CELL: OnceLock<Cell> = OnceLock::new();
    CELL.get_or_init(|| Cell::default_cell().expect("default cell"))
}

fn renderer() -> &'static Renderer {
    static R: OnceLock<Renderer> = OnceLock::new();
    R.get_or_init(|| Renderer::new(&supersampled_camera(cell())))
}

fn fit(pixels: &[u8]) -> Result<MarkerFit, MarkerError> {
    let cell = cell();
    let cam = PinholeCamera::from_spec(&cell.file.camera);
    let img = Mono8Image::from_slice(cam.width_px, cam.height_px, pixels).unwrap();
    let seg = segment(&img).unwrap();
    find_markers(
        &img,
        &seg,
        &MarkerLayout::of_cell(cell),
        &TableView::nominal(cell),
    )
}

/// Table points over the inner area at 0, 10 and 20 mm.
fn table_points() -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for i in 0..=8 {
        for j in 0..=6 {
            for h in [0.0, 0.01, 0.02] {
                out.push([
                    -0.19 + 0.38 * i as f64 / 8.0,
                    -0.14 + 0.28 * j as f64 / 6.0,
                    h,
                ]);
            }
        }
    }
    out
}

#[test]
fn supersampled_pixel_centres_average_to_the_pixel_centre() {
    let cam = PinholeCamera::from_spec(&cell().file.camera);
    let fine = optics::supersampled(&cam, 2);
    for (u, v) in [(0u32, 0u32), (1224, 1024), (2447, 2047), (300, 1900)] {
        // the rays through the 2x2 sub-pixel centres, projected by the coarse camera
        let mut s = [0.0; 2];
        for (du, dv) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let p = Point2::new(f64::from(2 * u + du) + 0.5, f64::from(2 * v + dv) + 0.5);
            let (x, y) = fine.undistort_pixel(&p);
            let q = cam.project(&nalgebra::Point3::new(x, y, 1.0)).unwrap();
            s = [s[0] + q.x / 4.0, s[1] + q.y / 4.0];
        }
        let c = [f64::from(u) + 0.5, f64::from(v) + 0.5];
        assert!(
            (s[0] - c[0]).abs() < 1e-6 && (s[1] - c[1]).abs() < 1e-6,
            "pixel ({u}, {v}): sub-pixel centres average to {s:?}"
        );
    }
}

fn check_frame(k: usize, f: &MarkerFrame) -> f64 {
    let cam = PinholeCamera::from_spec(&cell().file.camera);
    let img = Mono8Image::from_slice(cam.width_px, cam.height_px, &f.frame.pixels).unwrap();
    let seg = segment(&img).unwrap();
    let fit = fit(&f.frame.pixels).unwrap_or_else(|e| panic!("frame {k}: {e}"));
    let mut worst = 0.0f64;
    for m in &fit.markers {
        let t = f.markers_px[m.index];
        let e = (m.centre_px[0] - t[0]).hypot(m.centre_px[1] - t[1]);
        worst = worst.max(e);
        // for comparison: the thresholded blob's centroid
        let b = seg.blobs[m.blob_label as usize - 1].centroid;
        println!(
            "frame {k} (gain {:.2}) marker {}: error {e:.4} px (blob centroid {:.4} px), residual {:.4} px, area {}",
            f.gain,
            m.index,
            (b[0] - t[0]).hypot(b[1] - t[1]),
            m.residual_px,
            m.area_px
        );
    }
    let (mut rep, mut tab) = (0.0f64, 0.0f64);
    for p in table_points() {
        let truth = f.view.table_to_pixel(p).unwrap();
        let est = fit.view.table_to_pixel(p).unwrap();
        rep = rep.max((est[0] - truth[0]).hypot(est[1] - truth[1]));
        let back = fit.view.pixel_to_table(truth, p[2]).unwrap();
        tab = tab.max((back[0] - p[0]).hypot(back[1] - p[1]));
    }
    println!(
        "frame {k}: max centre error {worst:.4} px, rms residual {:.4} px, reprojection {rep:.4} px, table {:.4} mm",
        fit.rms_px,
        tab * 1e3
    );
    assert!(
        worst <= CENTRE_BOUND_PX,
        "frame {k}: centre error {worst} px"
    );
    assert!(
        rep <= REPROJECTION_BOUND_PX,
        "frame {k}: reprojection {rep} px"
    );
    assert!(
        tab <= TABLE_BOUND_M,
        "frame {k}: table error {} mm",
        tab * 1e3
    );
    // the homography is the pose's, of undistorted pixels to the floor
    for p in table_points().iter().filter(|p| p[2] == 0.0) {
        let px = fit
            .view
            .undistorted_pixel(f.view.table_to_pixel(*p).unwrap());
        let q = fit.homography * nalgebra::Vector3::new(px[0], px[1], 1.0);
        let e = (q.x / q.z - p[0]).hypot(q.y / q.z - p[1]);
        assert!(e <= TABLE_BOUND_M, "homography error {} mm", e * 1e3);
    }
    worst
}

#[test]
fn centres_and_pose_match_the_true_camera_on_realistic_frames() {
    let frames = frames::marker_frames(cell(), renderer(), 8, 10, 7);
    let worst = frames
        .iter()
        .enumerate()
        .map(|(k, f)| check_frame(k, f))
        .fold(0.0, f64::max);
    println!("max centre error over all frames: {worst:.4} px");
}

/// A frame of `marker_frames`' kind with given parts (`(x, y, yaw)` in the table frame).
fn frame_with_parts(parts: &[(f64, f64, f64)], gain: f64, seed: u64) -> (Vec<u8>, TableView) {
    let cell = cell();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let err = optics::mount_error(&mut rng, frames::MOUNT_ERROR_M, frames::MOUNT_ERROR_RAD);
    let pose = cell.part.grasp_poses[0];
    let poses: Vec<_> = parts
        .iter()
        .map(|&(x, y, a)| cell.part_at(x, y, a, pose))
        .collect();
    render_real(cell, renderer(), &err, &poses, gain, &mut rng)
}

#[test]
fn the_extremes_of_exposure() {
    for (k, gain) in [0.7, 1.2].into_iter().enumerate() {
        let (pixels, view) = frame_with_parts(&[(0.0, 0.0, 0.0)], gain, 20 + k as u64);
        let markers_px = MarkerLayout::of_cell(cell())
            .centres_table_m
            .map(|m| view.table_to_pixel([m[0], m[1], 0.0]).unwrap());
        let cam = view.camera;
        let f = MarkerFrame {
            frame: frames::Frame {
                width_px: cam.width_px,
                height_px: cam.height_px,
                pixels,
            },
            view,
            markers_px,
            gain,
        };
        check_frame(100 + k, &f);
    }
}

#[test]
fn a_part_on_a_marker_leaves_three_and_a_dark_patch_on_another_none() {
    let m = MarkerLayout::of_cell(cell()).centres_table_m;
    let (mut pixels, view) = frame_with_parts(&[(m[2][0], m[2][1], 0.3)], 1.0, 11);
    // three markers fix the pose exactly: it must still be the true one
    let three = fit(&pixels).expect("three markers fix the pose");
    assert_eq!(three.missing, vec![2]);
    assert_eq!(
        three.markers.iter().map(|k| k.index).collect::<Vec<_>>(),
        vec![0, 1, 3]
    );
    for p in [[0.0, 0.0, 0.0], [0.15, -0.1, 0.01], [-0.17, 0.12, 0.0]] {
        let (a, b) = (
            view.table_to_pixel(p).unwrap(),
            three.view.table_to_pixel(p).unwrap(),
        );
        assert!(
            (a[0] - b[0]).hypot(a[1] - b[1]) < 0.15,
            "{p:?}: {a:?} vs {b:?}"
        );
    }
    // paint a dark patch over marker 0 as well (a hand, a rag)
    let cam = view.camera;
    let c = view.table_to_pixel([m[0][0], m[0][1], 0.0]).unwrap();
    for v in (c[1] as usize - 40)..(c[1] as usize + 30) {
        for u in (c[0] as usize - 25)..(c[0] as usize + 45) {
            pixels[v * cam.width_px as usize + u] = 30;
        }
    }
    match fit(&pixels) {
        Err(MarkerError::Missing { markers, near_px }) => {
            assert_eq!(markers, vec![0, 2]);
            assert_eq!(near_px.len(), 2);
        }
        other => panic!("expected markers 0 and 2 missing, got {other:?}"),
    }
    let msg = fit(&pixels).unwrap_err().to_string();
    assert!(
        msg.contains("marker 0") && msg.contains("near pixel ("),
        "{msg}"
    );
}

#[test]
fn parts_next_to_the_markers_are_not_taken_for_them() {
    let m = MarkerLayout::of_cell(cell()).centres_table_m;
    // a part 18-30 mm from each marker, towards the table centre and along the wall
    let parts = [
        (m[0][0] + 0.026, m[0][1] + 0.004, 1.0),
        (m[1][0] - 0.004, m[1][1] + 0.03, 2.5),
        (m[2][0] - 0.03, m[2][1] - 0.002, 4.0),
        (m[3][0] + 0.02, m[3][1] - 0.02, 5.5),
    ];
    let (pixels, view) = frame_with_parts(&parts, 1.0, 12);
    let fit = fit(&pixels).expect("all four markers");
    for mk in &fit.markers {
        let t = view
            .table_to_pixel([m[mk.index][0], m[mk.index][1], 0.0])
            .unwrap();
        let e = (mk.centre_px[0] - t[0]).hypot(mk.centre_px[1] - t[1]);
        assert!(e <= CENTRE_BOUND_PX, "marker {}: error {e} px", mk.index);
    }
}

#[test]
fn a_frame_without_markers_says_so() {
    let cam = PinholeCamera::from_spec(&cell().file.camera);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut pixels = vec![235u8; (cam.width_px * cam.height_px) as usize];
    frames::degrade(&mut pixels, cam.width_px, cam.height_px, &mut rng);
    let e = fit(&pixels).unwrap_err();
    assert_eq!(e.to_string(), "markers: no markers on image");
}

#[test]
fn no_image_makes_it_panic() {
    let cell = cell();
    let layout = MarkerLayout::of_cell(cell);
    let nominal = TableView::nominal(cell);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut sizes: Vec<(u32, u32)> = vec![(1, 1), (1, 7), (7, 1), (2, 2), (64, 48)];
    sizes.extend((0..20).map(|_| (rng.random_range(1..300), rng.random_range(1..300))));
    for (k, (w, h)) in sizes.into_iter().enumerate() {
        let n = (w * h) as usize;
        let contents: Vec<Vec<u8>> = vec![
            vec![0; n],
            vec![255; n],
            (0..n).map(|_| rng.random()).collect(),
            // bright with dark specks and discs at random
            (0..n)
                .map(|_| if rng.random_bool(0.02) { 10 } else { 230 })
                .collect(),
        ];
        for pixels in contents {
            let img = Mono8Image::new(w, h, pixels).unwrap();
            let Ok(seg) = segment(&img) else { continue };
            // against the real camera (a size mismatch) and a camera of this size
            let _ = find_markers(&img, &seg, &layout, &nominal);
            let mut view = nominal;
            view.camera.width_px = w;
            view.camera.height_px = h;
            view.camera.cx = f64::from(w) / 2.0;
            view.camera.cy = f64::from(h) / 2.0;
            view.camera.fx = f64::from(w.max(h)) * (0.5 + k as f64 * 0.1);
            view.camera.fy = view.camera.fx;
            let _ = find_markers(&img, &seg, &layout, &view);
        }
    }
    // a full-size frame of random bytes and one of discs everywhere
    let cam = nominal.camera;
    let n = (cam.width_px * cam.height_px) as usize;
    let noise: Vec<u8> = (0..n).map(|_| rng.random()).collect();
    let img = Mono8Image::new(cam.width_px, cam.height_px, noise).unwrap();
    if let Ok(seg) = segment(&img) {
        assert!(find_markers(&img, &seg, &layout, &nominal).is_err());
    }
    // non-finite nominal pose
    let mut bad = nominal;
    bad.t_table_camera.translation.vector.x = f64::NAN;
    let (pixels, _) = frame_with_parts(&[], 1.0, 13);
    let img = Mono8Image::new(cam.width_px, cam.height_px, pixels).unwrap();
    let seg = segment(&img).unwrap();
    assert!(find_markers(&img, &seg, &layout, &bad).is_err());
    // and the nominal pose finds them on the same frame
    assert!(find_markers(&img, &seg, &layout, &nominal).is_ok());
}

/// A backlit frame (`w` x `h`, backlight 200, dark 25, noise +-3 grey levels) with a dark
/// disc of centre `c` and radius `r` and dark rectangles `bars` (`[u0, v0, u1, v1]`),
/// anti-aliased by 4x4 supersampling, then blurred (3x3 binomial).
fn synthetic(w: u32, h: u32, c: [f64; 2], r: f64, bars: &[[f64; 4]], seed: u64) -> Mono8Image {
    let dark_at = |x: f64, y: f64| {
        (x - c[0]).hypot(y - c[1]) <= r
            || bars
                .iter()
                .any(|b| x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3])
    };
    let mut cover = vec![0.0f64; (w * h) as usize];
    for v in 0..h {
        for u in 0..w {
            let mut n = 0;
            for j in 0..4 {
                for i in 0..4 {
                    let (x, y) = (
                        f64::from(u) + (f64::from(i) + 0.5) / 4.0,
                        f64::from(v) + (f64::from(j) + 0.5) / 4.0,
                    );
                    n += usize::from(dark_at(x, y));
                }
            }
            cover[(v * w + u) as usize] = n as f64 / 16.0;
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let at = |u: i64, v: i64| {
        cover[(v.clamp(0, h as i64 - 1) * w as i64 + u.clamp(0, w as i64 - 1)) as usize]
    };
    let k = [1.0, 2.0, 1.0];
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for v in 0..h as i64 {
        for u in 0..w as i64 {
            let mut s = 0.0;
            for (dj, kj) in k.iter().enumerate() {
                for (di, ki) in k.iter().enumerate() {
                    s += ki * kj * at(u + di as i64 - 1, v + dj as i64 - 1);
                }
            }
            let g = 200.0 - 175.0 * s / 16.0 + rng.random_range(-3.0..3.0);
            pixels.push(g.round().clamp(0.0, 255.0) as u8);
        }
    }
    Mono8Image::new(w, h, pixels).unwrap()
}

/// `rim::recover` on a synthetic frame: the disc of radius 20 px near `(100, 100)`.
fn recover_synthetic(c: [f64; 2], bars: &[[f64; 4]], seed: u64) -> Option<rim::RimFit> {
    let r = 20.0;
    let img = synthetic(200, 200, c, r, bars, seed);
    let seg = segment(&img).unwrap();
    let shape = rim::DiscShape::circle(r);
    rim::recover(
        &img,
        &seg,
        [100.0, 100.0],
        40.0,
        &shape,
        std::f64::consts::PI * r * r,
    )
}

#[test]
fn a_disc_with_a_bar_over_its_rim_is_recovered_at_its_centre() {
    // bars 12 px wide over a quarter to a third of the rim, from below, the side and a corner
    let cases: [([f64; 2], [f64; 4]); 3] = [
        ([100.3, 97.6], [70.0, 112.0, 160.0, 124.0]),
        ([103.7, 101.2], [115.0, 80.0, 180.0, 92.0]),
        ([96.1, 104.9], [60.0, 60.0, 84.0, 150.0]),
    ];
    for (k, (c, bar)) in cases.iter().enumerate() {
        let fit = recover_synthetic(*c, &[*bar], 40 + k as u64)
            .unwrap_or_else(|| panic!("case {k}: not recovered"));
        let e = (fit.centre_px[0] - c[0]).hypot(fit.centre_px[1] - c[1]);
        println!(
            "case {k}: error {e:.4} px, rim {:.0} %, rms {:.3} px, scale {:.4}",
            100.0 * fit.rim_fraction,
            fit.rms_px,
            fit.scale
        );
        assert!(e <= 0.1, "case {k}: centre {:?} vs {c:?}", fit.centre_px);
        assert!(fit.rim_fraction < 0.9 && fit.rim_fraction >= rim::MIN_RIM_FRACTION);
    }
}

#[test]
fn a_disc_more_than_half_covered_or_a_ring_is_refused() {
    let c = [100.4, 99.7];
    // a wide bar over the lower 60 % of the disc
    let wide = [50.0, 96.0, 150.0, 140.0];
    assert_eq!(recover_synthetic(c, &[wide], 50), None);
    // two bars crossing it, leaving two short arcs
    let cross = [[60.0, 92.0, 140.0, 108.0], [92.0, 60.0, 108.0, 140.0]];
    assert_eq!(recover_synthetic(c, &cross, 51), None);
    // a disc alone is not merged with anything (detect takes it)
    assert_eq!(recover_synthetic(c, &[], 52), None);
}

#[test]
fn merged_markers_of_simulated_frames_are_recovered_near_the_truth() {
    let cell = cell();
    let sim = LightTableSim::new(cell, SimParams::default()).unwrap();
    // seed 1: image 77 has markers 0 and 1 merged with parts (72 % and 56 % of their rims
    // seen); image 340 has markers 0 and 1 merged with too little rim (41 %, 14 %)
    let image = sim.image(1, 77);
    let four = fit(&image.pixels).expect("markers 0 and 1 recovered");
    assert_eq!(four.markers.len(), 4);
    for m in &four.markers {
        let t = image.truth.markers_px[m.index];
        let e = (m.centre_px[0] - t[0]).hypot(m.centre_px[1] - t[1]);
        println!(
            "image 77 marker {}: {:?}, error {e:.4} px",
            m.index, m.source
        );
        assert_eq!(m.recovered(), m.index < 2, "marker {}", m.index);
        assert_eq!(m.blob_label == 0, m.recovered());
        assert!(e <= 0.1, "marker {}: error {e} px", m.index);
    }
    let lost = sim.image(1, 340);
    match fit(&lost.pixels) {
        Err(MarkerError::Missing { markers, .. }) => assert_eq!(markers, vec![0, 1]),
        other => panic!("image 340: expected markers 0 and 1 missing, got {other:?}"),
    }
}
