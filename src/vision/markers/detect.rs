//! Which blobs are the markers, and their sub-pixel centres.
//!
//! **Which blob.** Each marker is looked for only near where the camera's *nominal* mount
//! projects it: within [`search_radius_px`], the largest pixel shift a mount error of
//! [`MOUNT_TRANSLATION_TOL_M`] and [`MOUNT_ROTATION_TOL_RAD`] can cause there (times
//! [`SEARCH_MARGIN`]). Of the blobs whose centroid lies there and that do not touch the image
//! border, the nearest one that looks like the marker's disc is taken: an area within
//! [`AREA_TOLERANCE`] of the projected disc's, second moments of a filled near-circle
//! ([`MAX_ANISOTROPY`], [`MIN_FILL`]). That rejects a part lying near a marker (a ring
//! terminal's ring is as large as a marker, but its tongue makes it elongated and its hole
//! leaves it unfilled), the walls, and a marker a part touches (the two merge into one blob
//! of the wrong size and shape, and the marker is then reported missing rather than
//! measured wrong).
//!
//! **Sub-pixel centre.** The blob is a thresholded disc, so its centroid moves with the
//! quantisation of the rim (a few tenths of a pixel). The grey levels carry the rest: with
//! the local backlight `B(u, v)` (a plane fitted to a ring of bright pixels around the disc,
//! because vignetting tilts it by a grey level or more across a marker, and a constant
//! would pull the centre uphill by tenths of a pixel) and the disc's dark level `D` (mean of
//! its interior), `(B - I) / (B - D)`, clamped to `[0, 1]`, is the fraction of each pixel
//! the disc covers, and the coverage-weighted mean of the pixel centres is the centroid of
//! the disc's image, whatever the blur, the anti-aliasing or the exposure (blur is a
//! convolution, which keeps centroids, as long as the window holds the blurred rim). Only
//! pixels within [`EDGE_BAND_PX`] of the fitted ellipse count, so the clamped noise of the
//! background adds little weight, and what it adds lies symmetrically about the blob.

use nalgebra::{Matrix2, Matrix3, Vector3};

use crate::vision::TableView;
use crate::vision::segment::{Blob, Mono8Image, Segmentation};

/// Mount translation error (any direction) the search covers, metres.
pub const MOUNT_TRANSLATION_TOL_M: f64 = 0.005;
/// Mount rotation error (about any axis) the search covers, radians (1 degree).
pub const MOUNT_ROTATION_TOL_RAD: f64 = std::f64::consts::PI / 180.0;
/// Factor on the first-order pixel shift bound of [`search_radius_px`] (covers the
/// neglected second-order terms and some more).
pub const SEARCH_MARGIN: f64 = 1.25;
/// Relative tolerance on a marker blob's area against the projected disc's: the 50 % cut of
/// a blurred, vignetted rim moves it by up to ~1 px on a ~20 px radius (about 10 % of the
/// area), the mount error changes the scale by ~2 %.
pub const AREA_TOLERANCE: f64 = 0.3;
/// Largest ratio of the principal second moments: a marker seen through the lens is a circle
/// to within a few per cent; a part is elongated.
pub const MAX_ANISOTROPY: f64 = 1.3;
/// Smallest `area / (4 pi sqrt(det C))` (1 for a filled ellipse of covariance `C`; a disc
/// with a hole of half its radius gives 0.6).
pub const MIN_FILL: f64 = 0.85;
/// Pixels up to this far outside the fitted rim are weighted (the blur, the anti-aliased
/// rim pixel and the rim shift of the global threshold).
pub const EDGE_BAND_PX: f64 = 3.5;
/// Width of the ring of backlight pixels, beyond the weighted band, that the backlight plane
/// is fitted to.
pub const BACKLIGHT_RING_PX: f64 = 4.0;
/// Smallest local contrast `B - D`, grey levels, for a usable marker.
pub const MIN_CONTRAST: f64 = 20.0;

/// A marker's blob and its grey-level centre (distorted pixels, before the perspective
/// correction of [`super::pose`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Detection {
    pub label: u32,
    pub area: u64,
    pub centre_px: [f64; 2],
    pub source: super::MarkerSource,
}

/// Binary moments of a blob from its runs: centroid and covariance of its pixel centres.
#[derive(Debug, Clone, Copy)]
struct Moments {
    mean: [f64; 2],
    cov: Matrix2<f64>,
}

/// The radius around a marker's nominal projection `px` that holds its image for any mount
/// error within the tolerances: the first-order shift `|J_t| t + |J_r| r` (Frobenius norms of
/// the pixel's derivatives with respect to a camera translation and rotation, by central
/// differences), times [`SEARCH_MARGIN`]. About 110 px (28 mm) on the default cell. `None`
/// when the point does not project.
pub fn search_radius_px(nominal: &TableView, p_table_m: [f64; 3]) -> Option<f64> {
    let h = 1e-4;
    let mut jt = 0.0;
    let mut jr = 0.0;
    for axis in 0..3 {
        let mut e = nalgebra::Vector3::zeros();
        e[axis] = h;
        for (rotate, acc) in [(false, &mut jt), (true, &mut jr)] {
            let shifted = |s: f64| {
                let d = if rotate {
                    nalgebra::Isometry3::new(nalgebra::Vector3::zeros(), e * s)
                } else {
                    nalgebra::Isometry3::new(e * s, nalgebra::Vector3::zeros())
                };
                TableView {
                    camera: nominal.camera,
                    t_table_camera: nominal.t_table_camera * d,
                }
                .table_to_pixel(p_table_m)
            };
            let (a, b) = (shifted(1.0)?, shifted(-1.0)?);
            *acc += ((a[0] - b[0]) / (2.0 * h)).powi(2) + ((a[1] - b[1]) / (2.0 * h)).powi(2);
        }
    }
    let r =
        SEARCH_MARGIN * (jt.sqrt() * MOUNT_TRANSLATION_TOL_M + jr.sqrt() * MOUNT_ROTATION_TOL_RAD);
    r.is_finite().then_some(r)
}

/// The area (px^2) of the image of the table disc of centre `c` and radius `r` through
/// `view` (its rim's polygon of 64 points), what a marker blob's area is compared with.
pub fn projected_disc_area(view: &TableView, c: [f64; 2], r: f64) -> Option<f64> {
    let poly = rim(view, c, r, 64)?;
    let mut a = 0.0;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        a += p[0] * q[1] - p[1] * q[0];
    }
    Some(0.5 * a.abs())
}

/// `n` rim points of a table disc, in distorted pixels.
pub(crate) fn rim(view: &TableView, c: [f64; 2], r: f64, n: usize) -> Option<Vec<[f64; 2]>> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            view.table_to_pixel([c[0] + r * a.cos(), c[1] + r * a.sin(), 0.0])
                .filter(|p| p[0].is_finite() && p[1].is_finite())
        })
        .collect()
}

/// The marker near `near_px` (search radius `radius_px`, expected area `area_px`), or `None`.
pub(crate) fn detect(
    img: &Mono8Image,
    seg: &Segmentation,
    near_px: [f64; 2],
    radius_px: f64,
    area_px: f64,
) -> Option<Detection> {
    let dist = |b: &Blob| (b.centroid[0] - near_px[0]).hypot(b.centroid[1] - near_px[1]);
    let mut cands: Vec<(f64, &Blob)> = seg
        .blobs
        .iter()
        .filter(|b| !b.touches_border)
        .map(|b| (dist(b), b))
        .filter(|(d, _)| *d <= radius_px)
        .collect();
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    cands.into_iter().find_map(|(_, b)| {
        let a = b.area as f64;
        if (a / area_px - 1.0).abs() > AREA_TOLERANCE {
            return None;
        }
        let m = moments(seg, b)?;
        let ev = m.cov.symmetric_eigenvalues();
        let (lo, hi) = (ev.min(), ev.max());
        let round = lo > 0.0 && hi / lo <= MAX_ANISOTROPY;
        if !round {
            return None;
        }
        let fill = a / (4.0 * std::f64::consts::PI * (lo * hi).sqrt());
        if fill < MIN_FILL {
            return None;
        }
        let centre_px = grey_centre(img, seg, b, &m)?;
        Some(Detection {
            label: b.label,
            area: b.area,
            centre_px,
            source: super::MarkerSource::Blob,
        })
    })
}

/// The runs of blob `b` (runs are in raster order: only the rows of its box are visited).
fn blob_runs<'a>(
    seg: &'a Segmentation,
    b: &'a Blob,
) -> impl Iterator<Item = &'a crate::vision::segment::Run> {
    let first = seg.runs.partition_point(|r| r.v < b.bbox.v_min);
    seg.runs[first..]
        .iter()
        .take_while(move |r| r.v <= b.bbox.v_max)
        .filter(move |r| r.label == b.label)
}

fn moments(seg: &Segmentation, b: &Blob) -> Option<Moments> {
    // relative to the blob's centroid, so the sums stay small
    let [cu, cv] = b.centroid;
    let (mut n, mut su, mut sv, mut suu, mut svv, mut suv) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0);
    for r in blob_runs(seg, b) {
        let len = f64::from(r.u1 - r.u0);
        // pixel centres a, a + 1, ..., a + len - 1
        let a = f64::from(r.u0) + 0.5 - cu;
        let y = f64::from(r.v) + 0.5 - cv;
        let s1 = len * a + len * (len - 1.0) / 2.0;
        let s2 = len * a * a + a * len * (len - 1.0) + (len - 1.0) * len * (2.0 * len - 1.0) / 6.0;
        n += len;
        su += s1;
        sv += len * y;
        suu += s2;
        svv += len * y * y;
        suv += y * s1;
    }
    if n < 1.0 {
        return None;
    }
    let (mu, mv) = (su / n, sv / n);
    let cov = Matrix2::new(
        suu / n - mu * mu,
        suv / n - mu * mv,
        suv / n - mu * mv,
        svv / n - mv * mv,
    );
    Some(Moments {
        mean: [cu + mu, cv + mv],
        cov,
    })
}

/// The coverage-weighted centroid of the disc (see the module doc), or `None` when the
/// window is cut by the image border, another blob reaches into the weighted band, or the
/// local contrast or backlight fit fails.
fn grey_centre(img: &Mono8Image, seg: &Segmentation, b: &Blob, m: &Moments) -> Option<[f64; 2]> {
    let area = b.area as f64;
    let r_eq = (area / std::f64::consts::PI).sqrt();
    // "equivalent radius" of a point: sqrt of its Mahalanobis distance, scaled so the fitted
    // rim is at r_eq (a filled ellipse's rim is at Mahalanobis distance 2)
    let inv = m.cov.try_inverse()?;
    let scale = r_eq / 2.0;
    let rad = |u: f64, v: f64| {
        let (du, dv) = (u - m.mean[0], v - m.mean[1]);
        let q = inv[(0, 0)] * du * du + 2.0 * inv[(0, 1)] * du * dv + inv[(1, 1)] * dv * dv;
        q.max(0.0).sqrt() * scale
    };
    let band = r_eq + EDGE_BAND_PX;
    let outer = band + 1.0 + BACKLIGHT_RING_PX;
    // half extent of the window: the ellipse's longest semi-axis grown to `outer`
    let ev = m.cov.symmetric_eigenvalues();
    let stretch = (ev.max() / ev.min().max(1e-9)).sqrt().sqrt();
    let half = outer * stretch + 2.0;
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let (u0, u1) = ((m.mean[0] - half).floor(), (m.mean[0] + half).ceil());
    let (v0, v1) = ((m.mean[1] - half).floor(), (m.mean[1] + half).ceil());
    let inside = u0 >= 0.0 && v0 >= 0.0 && u1 <= w && v1 <= h;
    if !inside {
        return None;
    }
    let (u0, u1, v0, v1) = (u0 as u32, u1 as u32, v0 as u32, v1 as u32);

    // another blob inside the weighted band (a part closer than the blur to the marker):
    // its halo would bias the grey levels, so the binary centroid is taken instead (about
    // 0.1 px off rather than 0.03 px, still far below what the pose can tell)
    let first = seg.runs.partition_point(|r| r.v < v0);
    for r in seg.runs[first..].iter().take_while(|r| r.v < v1) {
        if r.label == b.label || r.u1 <= u0 || r.u0 >= u1 {
            continue;
        }
        let y = f64::from(r.v) + 0.5;
        for u in r.u0.max(u0)..r.u1.min(u1) {
            if rad(f64::from(u) + 0.5, y) <= band + 1.0 {
                return Some(m.mean);
            }
        }
    }

    // each window pixel's radius, grey level and offset from the centroid, computed once
    let (ww, wh) = ((u1 - u0) as usize, (v1 - v0) as usize);
    let mut px: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(ww * wh);
    for v in v0..v1 {
        let row = &img.row(v)[u0 as usize..u1 as usize];
        let y = f64::from(v) + 0.5;
        for (k, &g) in row.iter().enumerate() {
            let x = f64::from(u0) + k as f64 + 0.5;
            px.push((rad(x, y), f64::from(g), x - m.mean[0], y - m.mean[1]));
        }
    }

    let level = f64::from(seg.threshold.level);
    let in_ring = |d: f64, g: f64| d > band + 1.0 && d <= outer && g > level;
    // backlight plane over the ring, refitted once without outliers (halos of nearby parts)
    let fit = |keep: &dyn Fn(f64, f64, f64) -> bool| -> Option<(Vector3<f64>, f64)> {
        let (mut ata, mut atb, mut n) = (Matrix3::zeros(), Vector3::zeros(), 0usize);
        for &(d, g, dx, dy) in &px {
            if in_ring(d, g) && keep(dx, dy, g) {
                let a = Vector3::new(1.0, dx, dy);
                ata += a * a.transpose();
                atb += a * g;
                n += 1;
            }
        }
        if n < 20 {
            return None;
        }
        let p = ata.try_inverse()? * atb;
        let mut ss = 0.0;
        for &(d, g, dx, dy) in &px {
            if in_ring(d, g) && keep(dx, dy, g) {
                let e = g - (p[0] + p[1] * dx + p[2] * dy);
                ss += e * e;
            }
        }
        Some((p, (ss / n as f64).sqrt()))
    };
    let (p0, sigma) = fit(&|_, _, _| true)?;
    let cut = (3.0 * sigma).max(3.0);
    let (p, _) = fit(&|dx, dy, g| (g - (p0[0] + p0[1] * dx + p0[2] * dy)).abs() <= cut)?;

    // dark level: mean of the interior, clear of the blurred rim
    let (mut sd, mut nd) = (0.0, 0usize);
    for &(d, g, _, _) in &px {
        if d <= r_eq - EDGE_BAND_PX {
            sd += g;
            nd += 1;
        }
    }
    if nd == 0 {
        return None;
    }
    let dark = sd / nd as f64;
    let contrast = p[0] - dark;
    if contrast.is_nan() || contrast < MIN_CONTRAST {
        return None;
    }

    // coverage-weighted centroid, relative to the blob's centroid
    let (mut sw, mut swu, mut swv) = (0.0, 0.0, 0.0);
    for &(d, g, dx, dy) in &px {
        if d <= band {
            let bl = p[0] + p[1] * dx + p[2] * dy;
            let c = ((bl - g) / (bl - dark)).clamp(0.0, 1.0);
            sw += c;
            swu += c * dx;
            swv += c * dy;
        }
    }
    let c = [m.mean[0] + swu / sw, m.mean[1] + swv / sw];
    (sw > 0.0 && c[0].is_finite() && c[1].is_finite()).then_some(c)
}
