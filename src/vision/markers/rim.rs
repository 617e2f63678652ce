//! A marker recovered from the visible part of its rim, when a part touching it has merged
//! the two into one blob (so [`super::detect`] finds no disc-like blob and the marker would
//! be missing).
//!
//! **Where.** Only pixels of blobs much larger than the disc ("merged", area above
//! `1 + AREA_TOLERANCE` times the projected disc's) within the search radius count. Their
//! chamfer distance to the nearest bright pixel is the radius of the largest dark disc
//! centred there; a marker leaves a local maximum of about its own radius, which a part (a
//! few millimetres wide, narrower than a marker), a ring terminal's ring (hollow) or the
//! straight edge of the dark outside of the table do not. Each such seed is tried.
//!
//! **Rim points.** From the seed, rays every [`RAY_STEP_DEG`] degrees are sampled (bilinear,
//! a quarter pixel apart) across the expected rim. A ray gives a point only where the disc's
//! rim is seen against the backlight: dark inside, then bright for [`CLEAR_PX`] beyond the
//! crossing; the point is where the grey level crosses the midpoint of that ray's backlight
//! and the disc's dark level (blur keeps that contour on the rim to hundredths of a pixel,
//! whatever the exposure). Where the part covers the rim, the ray finds dark beyond the rim,
//! or crosses the part's outline far from the disc's.
//!
//! **Fit.** The shape is the disc's projection through the nominal camera (a near-circle,
//! a few per cent off round through tilt and lens), its radius as a function of the angle
//! about its centroid; fitted are its translation and a scale (the mount's scale error and
//! the threshold's rim shift, which on a partial rim would otherwise pull the centre).
//! RANSAC over circles through three rim points picks the rim among the part's outline
//! points; least squares on the inliers, then again without the points that have a pixel of
//! another dark shape within [`HALO_PX`] (the blur of a part next to the rim shifts it), and
//! once more from rays cast from the fitted centre. The marker is taken only when at least
//! [`MIN_RIM_FRACTION`] of its circumference is seen, the residual is below
//! [`MAX_RIM_RMS_PX`], the scale is within [`MAX_SCALE_ERROR`], the disc's interior is all
//! dark, and exactly one seed gives such a disc.
//!
//! The bounds come from the simulator (seed 1, 500 frames, and seed 2, 200): accepted fits
//! had rms 0.05-0.11 px and centres within 0.10 px of the truth; refused fits with more rim
//! than [`MIN_RIM_FRACTION`] but rms above 0.12 px (a part's outline running along the rim)
//! were off by 0.2-2.6 px, and arcs under half the rim by up to 0.7 px even at low rms.
//!
//! The centre returned is, like [`super::detect`]'s, the centroid of the disc's image (the
//! perspective correction of [`super::find_markers`] applies to both alike).

use crate::vision::TableView;
use crate::vision::segment::{Mono8Image, Segmentation};

/// Angle between two rays, degrees (180 rays; ~0.7 px apart on a 20 px rim).
pub const RAY_STEP_DEG: f64 = 2.0;
/// Smallest fraction of the rays that give a rim point on the fitted disc: with less, a
/// partial arc leaves the centre poorly fixed and a part's curved outline could pass.
pub const MIN_RIM_FRACTION: f64 = 0.5;
/// Largest rms distance of the inlier rim points to the fitted disc, pixels (noise alone
/// gives 0.03-0.1 px; more means a part's outline or halo is taken for rim).
pub const MAX_RIM_RMS_PX: f64 = 0.12;
/// Largest relative deviation of the fitted scale from the nominal projection's.
pub const MAX_SCALE_ERROR: f64 = 0.06;
/// Rim points farther than this from the fitted disc are outliers, pixels.
pub const INLIER_PX: f64 = 0.5;
/// How far beyond the rim crossing a ray must see backlight, pixels (past the blur).
pub const CLEAR_PX: f64 = 8.0;
/// A rim point with a dark pixel of something else (a pixel outside the fitted disc) this
/// close is dropped: the blur of that shape shifts the rim.
pub const HALO_PX: f64 = 4.0;

/// Sampling step along a ray, pixels.
const SAMPLE_PX: f64 = 0.25;
/// Rays start this far inside and end this far outside the expected rim, pixels.
const RAY_REACH_PX: f64 = 8.0;
/// At most this many seeds are tried per marker.
const MAX_SEEDS: usize = 8;

/// The image of a table disc: its rim's radius (distorted pixels) as a function of the
/// angle about the image's centroid.
#[derive(Debug, Clone)]
pub struct DiscShape {
    /// `(angle, radius)` of the rim points, sorted by angle in `(-pi, pi]`.
    polar: Vec<(f64, f64)>,
    /// Mean radius, pixels.
    pub mean_radius_px: f64,
}

impl DiscShape {
    /// The projection through `view` of the disc of centre `c_table_m` and radius `r_m`.
    pub fn of(view: &TableView, c_table_m: [f64; 2], r_m: f64) -> Option<DiscShape> {
        let rim = super::detect::rim(view, c_table_m, r_m, 128)?;
        let c = super::pose::disc_centroid_px(view, c_table_m, r_m)?;
        let mut polar: Vec<(f64, f64)> = rim
            .iter()
            .map(|p| {
                (
                    (p[1] - c[1]).atan2(p[0] - c[0]),
                    (p[0] - c[0]).hypot(p[1] - c[1]),
                )
            })
            .collect();
        polar.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mean_radius_px = polar.iter().map(|p| p.1).sum::<f64>() / polar.len() as f64;
        let ok = mean_radius_px.is_finite() && mean_radius_px > 2.0;
        ok.then_some(DiscShape {
            polar,
            mean_radius_px,
        })
    }

    /// A circle of radius `r_px` (a disc seen head-on without distortion: synthetic images).
    pub fn circle(r_px: f64) -> DiscShape {
        let polar = (0..128)
            .map(|k| {
                (
                    -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / 128.0,
                    r_px,
                )
            })
            .collect();
        DiscShape {
            polar,
            mean_radius_px: r_px,
        }
    }

    /// The rim's radius at angle `theta` (linear between the two neighbouring rim points).
    fn radius_at(&self, theta: f64) -> f64 {
        let n = self.polar.len();
        let k = self.polar.partition_point(|p| p.0 < theta);
        let (a, b) = if k == 0 || k == n {
            let (lo, hi) = (self.polar[n - 1], self.polar[0]);
            ((lo.0 - std::f64::consts::TAU, lo.1), hi)
        } else {
            (self.polar[k - 1], self.polar[k])
        };
        let t = if k == n {
            theta - std::f64::consts::TAU
        } else {
            theta
        };
        let span = b.0 - a.0;
        if span <= 1e-12 {
            return a.1;
        }
        let f = ((t - a.0) / span).clamp(0.0, 1.0);
        a.1 + f * (b.1 - a.1)
    }

    /// Signed distance of `p` to the rim of this shape centred at `c` and scaled by `s`
    /// (positive outside), pixels.
    fn residual(&self, c: [f64; 2], s: f64, p: [f64; 2]) -> f64 {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        dx.hypot(dy) - s * self.radius_at(dy.atan2(dx))
    }
}

/// A marker recovered from its rim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimFit {
    /// Centroid of the disc's image (distorted pixels).
    pub centre_px: [f64; 2],
    /// The fitted scale on the nominal projection.
    pub scale: f64,
    /// Fraction of the rays that gave a rim point on the disc.
    pub rim_fraction: f64,
    /// Rms distance of those points to the fitted rim, pixels.
    pub rms_px: f64,
    /// The merged blob's label.
    pub label: u32,
}

impl RimFit {
    /// Whether the fit meets the acceptance bounds of the module doc.
    pub fn acceptable(&self) -> bool {
        self.rim_fraction >= MIN_RIM_FRACTION
            && self.rms_px <= MAX_RIM_RMS_PX
            && (self.scale - 1.0).abs() <= MAX_SCALE_ERROR
    }
}

/// A rectangle of the image with the dark pixels of the segmentation.
struct Window {
    u0: u32,
    v0: u32,
    w: usize,
    h: usize,
    /// Label per pixel (0 bright).
    labels: Vec<u32>,
}

impl Window {
    fn around(seg: &Segmentation, c: [f64; 2], half: f64) -> Option<Window> {
        let (w, h) = (f64::from(seg.width), f64::from(seg.height));
        let u0 = (c[0] - half).floor().clamp(0.0, w);
        let u1 = (c[0] + half).ceil().clamp(0.0, w);
        let v0 = (c[1] - half).floor().clamp(0.0, h);
        let v1 = (c[1] + half).ceil().clamp(0.0, h);
        if !(u1 - u0 >= 3.0 && v1 - v0 >= 3.0) {
            return None;
        }
        let (u0, u1, v0, v1) = (u0 as u32, u1 as u32, v0 as u32, v1 as u32);
        let (ww, wh) = ((u1 - u0) as usize, (v1 - v0) as usize);
        let mut labels = vec![0u32; ww * wh];
        let first = seg.runs.partition_point(|r| r.v < v0);
        for r in seg.runs[first..].iter().take_while(|r| r.v < v1) {
            let (a, b) = (r.u0.max(u0), r.u1.min(u1));
            if a < b {
                let o = (r.v - v0) as usize * ww;
                labels[o + (a - u0) as usize..o + (b - u0) as usize].fill(r.label);
            }
        }
        Some(Window {
            u0,
            v0,
            w: ww,
            h: wh,
            labels,
        })
    }

    /// The label at image pixel `(u, v)`, 0 outside the window.
    fn label(&self, u: i64, v: i64) -> u32 {
        let (i, j) = (u - i64::from(self.u0), v - i64::from(self.v0));
        if i < 0 || j < 0 || i as usize >= self.w || j as usize >= self.h {
            return 0;
        }
        self.labels[j as usize * self.w + i as usize]
    }
}

/// Chamfer (3-4) distance of each pixel of `mask` to the nearest pixel outside it (the
/// window's outside counts as outside), in thirds of a pixel.
fn chamfer(mask: &[bool], w: usize, h: usize) -> Vec<u32> {
    let big = u32::MAX / 2;
    let mut d: Vec<u32> = mask.iter().map(|&m| if m { big } else { 0 }).collect();
    let at = |d: &[u32], i: isize, j: isize| -> u32 {
        if i < 0 || j < 0 || i as usize >= w || j as usize >= h {
            0
        } else {
            d[j as usize * w + i as usize]
        }
    };
    for j in 0..h as isize {
        for i in 0..w as isize {
            let k = j as usize * w + i as usize;
            if d[k] == 0 {
                continue;
            }
            let m = (at(&d, i - 1, j) + 3)
                .min(at(&d, i, j - 1) + 3)
                .min(at(&d, i - 1, j - 1) + 4)
                .min(at(&d, i + 1, j - 1) + 4);
            d[k] = d[k].min(m);
        }
    }
    for j in (0..h as isize).rev() {
        for i in (0..w as isize).rev() {
            let k = j as usize * w + i as usize;
            if d[k] == 0 {
                continue;
            }
            let m = (at(&d, i + 1, j) + 3)
                .min(at(&d, i, j + 1) + 3)
                .min(at(&d, i + 1, j + 1) + 4)
                .min(at(&d, i - 1, j + 1) + 4);
            d[k] = d[k].min(m);
        }
    }
    d
}

/// Candidate disc centres (pixel centres): local maxima of the distance to the backlight
/// within `radius_px` of `near_px`, of about the disc's radius `r_px`, in merged blobs;
/// strongest first, at least `r_px` apart.
fn seeds(
    win: &Window,
    merged: &dyn Fn(u32) -> bool,
    near_px: [f64; 2],
    radius_px: f64,
    r_px: f64,
) -> Vec<[f64; 2]> {
    let mask: Vec<bool> = win.labels.iter().map(|&l| l != 0 && merged(l)).collect();
    let d = chamfer(&mask, win.w, win.h);
    let (lo, hi) = (3.0 * (r_px - 3.0), 3.0 * (r_px + 3.0));
    let mut cands: Vec<(u32, [f64; 2])> = Vec::new();
    for j in 1..win.h.saturating_sub(1) {
        for i in 1..win.w.saturating_sub(1) {
            let v = d[j * win.w + i];
            let fv = f64::from(v);
            if fv < lo || fv > hi {
                continue;
            }
            let peak = (-1..=1isize).all(|dj| {
                (-1..=1isize).all(|di| {
                    let k = (j as isize + dj) as usize * win.w + (i as isize + di) as usize;
                    d[k] <= v
                })
            });
            let p = [
                f64::from(win.u0) + i as f64 + 0.5,
                f64::from(win.v0) + j as f64 + 0.5,
            ];
            if peak && (p[0] - near_px[0]).hypot(p[1] - near_px[1]) <= radius_px {
                cands.push((v, p));
            }
        }
    }
    cands.sort_by_key(|c| std::cmp::Reverse(c.0));
    let mut out: Vec<[f64; 2]> = Vec::new();
    for (_, p) in cands {
        let apart = out.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= r_px);
        if apart {
            out.push(p);
            if out.len() == MAX_SEEDS {
                break;
            }
        }
    }
    out
}

/// Bilinear grey level at `(x, y)` (pixel centres at half-integers), `None` outside.
fn grey(img: &Mono8Image, x: f64, y: f64) -> Option<f64> {
    let (fx, fy) = (x - 0.5, y - 0.5);
    if !(fx >= 0.0 && fy >= 0.0) {
        return None;
    }
    let (i, j) = (fx.floor(), fy.floor());
    if i + 1.0 >= f64::from(img.width()) || j + 1.0 >= f64::from(img.height()) {
        return None;
    }
    let (i, j) = (i as u32, j as u32);
    let (a, b) = (fx - f64::from(i), fy - f64::from(j));
    let (r0, r1) = (img.row(j), img.row(j + 1));
    let (i0, i1) = (i as usize, i as usize + 1);
    let g = |r: &[u8], k: usize| f64::from(r[k]);
    let top = g(r0, i0) * (1.0 - a) + g(r0, i1) * a;
    let bottom = g(r1, i0) * (1.0 - a) + g(r1, i1) * a;
    Some(top * (1.0 - b) + bottom * b)
}

/// Mean grey level of the pixels within `r` of `c` (the disc's dark interior).
fn dark_level(img: &Mono8Image, c: [f64; 2], r: f64) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    let (u0, u1) = ((c[0] - r).floor().max(0.0), (c[0] + r).ceil());
    let (v0, v1) = ((c[1] - r).floor().max(0.0), (c[1] + r).ceil());
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let (u1, v1) = (u1.min(w), v1.min(h));
    let mut v = v0;
    while v < v1 {
        let row = img.row(v as u32);
        let mut u = u0;
        while u < u1 {
            if (u + 0.5 - c[0]).hypot(v + 0.5 - c[1]) <= r {
                s += f64::from(row[u as usize]);
                n += 1;
            }
            u += 1.0;
        }
        v += 1.0;
    }
    (n > 0).then(|| s / n as f64)
}

/// The rim point on the ray from `c` at angle `theta` between radii `r_lo` and `r_hi`: the
/// first rise from dark (below `level`) to bright, with backlight for [`CLEAR_PX`] beyond;
/// the crossing of the midpoint between that backlight and `dark`, linear between samples.
fn rim_point(
    img: &Mono8Image,
    level: f64,
    dark: f64,
    c: [f64; 2],
    theta: f64,
    r_lo: f64,
    r_hi: f64,
) -> Option<[f64; 2]> {
    let (dx, dy) = (theta.cos(), theta.sin());
    let at = |r: f64| grey(img, c[0] + r * dx, c[1] + r * dy);
    if at(r_lo)? >= level {
        return None;
    }
    let steps = ((r_hi - r_lo) / SAMPLE_PX).ceil() as usize;
    let cross = (1..=steps)
        .map(|k| r_lo + k as f64 * SAMPLE_PX)
        .find(|&r| at(r).is_some_and(|g| g >= level))?;
    // backlight beyond the blur, unbroken by anything dark
    let (mut sum, mut n) = (0.0, 0usize);
    let mut r = cross + 3.0;
    while r <= cross + CLEAR_PX {
        let g = at(r)?;
        if g < level {
            return None;
        }
        sum += g;
        n += 1;
        r += 0.5;
    }
    let back = sum / n.max(1) as f64;
    if back - dark < super::detect::MIN_CONTRAST {
        return None;
    }
    let mid = 0.5 * (back + dark);
    let mut r = (cross - 3.0).max(0.0);
    let mut prev = at(r)?;
    while r < cross + 3.0 {
        let g = at(r + SAMPLE_PX)?;
        if prev < mid && g >= mid {
            let f = (mid - prev) / (g - prev);
            let rr = r + f * SAMPLE_PX;
            return Some([c[0] + rr * dx, c[1] + rr * dy]);
        }
        prev = g;
        r += SAMPLE_PX;
    }
    None
}

/// Rim points on rays every [`RAY_STEP_DEG`] from `c`, around radius `r_px`.
fn rim_points(img: &Mono8Image, level: f64, c: [f64; 2], r_px: f64) -> Option<Vec<[f64; 2]>> {
    let dark = dark_level(img, c, (r_px - RAY_REACH_PX).max(1.0))?;
    let rays = (360.0 / RAY_STEP_DEG).round() as usize;
    let (lo, hi) = ((r_px - RAY_REACH_PX).max(0.0), r_px + RAY_REACH_PX);
    Some(
        (0..rays)
            .filter_map(|k| {
                let theta = std::f64::consts::TAU * k as f64 / rays as f64;
                rim_point(img, level, dark, c, theta, lo, hi)
            })
            .collect(),
    )
}

/// The circle through three points, `(centre, radius)`.
fn circle_through(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Option<([f64; 2], f64)> {
    let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
    if d.abs() < 1e-9 {
        return None;
    }
    let (a2, b2, c2) = (
        a[0] * a[0] + a[1] * a[1],
        b[0] * b[0] + b[1] * b[1],
        c[0] * c[0] + c[1] * c[1],
    );
    let ux = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d;
    let uy = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d;
    let r = (a[0] - ux).hypot(a[1] - uy);
    (ux.is_finite() && uy.is_finite() && r.is_finite()).then_some(([ux, uy], r))
}

/// Gauss-Newton on `(cx, cy, s)` over `pts` from `(c, s)`; the fit and its rms residual.
fn least_squares(
    shape: &DiscShape,
    pts: &[[f64; 2]],
    c: [f64; 2],
    s: f64,
) -> Option<([f64; 2], f64, f64)> {
    if pts.len() < 5 {
        return None;
    }
    let mut x = nalgebra::Vector3::new(c[0], c[1], s);
    let res = |x: &nalgebra::Vector3<f64>, p: [f64; 2]| shape.residual([x[0], x[1]], x[2], p);
    for _ in 0..20 {
        let mut jtj = nalgebra::Matrix3::<f64>::zeros();
        let mut jtr = nalgebra::Vector3::<f64>::zeros();
        let h = 1e-6;
        for &p in pts {
            let r = res(&x, p);
            let mut j = nalgebra::Vector3::zeros();
            for k in 0..3 {
                let mut xp = x;
                xp[k] += h;
                j[k] = (res(&xp, p) - r) / h;
            }
            jtj += j * j.transpose();
            jtr += j * r;
        }
        let step = jtj.try_inverse()? * jtr;
        x -= step;
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        if step.norm() < 1e-9 {
            break;
        }
    }
    let ss: f64 = pts.iter().map(|&p| res(&x, p).powi(2)).sum();
    Some(([x[0], x[1]], x[2], (ss / pts.len() as f64).sqrt()))
}

/// The best circle of about the disc's size through three of `pts` (RANSAC over triples
/// evenly spread in index, so deterministic): `(centre, scale)`.
fn ransac(shape: &DiscShape, pts: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    let n = pts.len();
    if n < 6 {
        return None;
    }
    let r0 = shape.mean_radius_px;
    let mut best: Option<(usize, [f64; 2], f64)> = None;
    for spacing in [n / 8, n / 5, n / 3].into_iter().filter(|&k| k > 0) {
        for i in 0..n {
            let (j, k) = ((i + spacing) % n, (i + 2 * spacing) % n);
            let Some((c, r)) = circle_through(pts[i], pts[j], pts[k]) else {
                continue;
            };
            let s = r / r0;
            if (s - 1.0).abs() > 2.0 * MAX_SCALE_ERROR {
                continue;
            }
            let count = pts
                .iter()
                .filter(|&&p| shape.residual(c, s, p).abs() <= 2.0 * INLIER_PX)
                .count();
            if best.is_none_or(|b| count > b.0) {
                best = Some((count, c, s));
            }
        }
    }
    best.map(|(_, c, s)| (c, s))
}

/// Whether a dark pixel outside the disc `(c, s)` lies within [`HALO_PX`] of `p`.
fn near_other_dark(win: &Window, shape: &DiscShape, c: [f64; 2], s: f64, p: [f64; 2]) -> bool {
    let reach = HALO_PX.ceil() as i64;
    let (pu, pv) = (p[0].floor() as i64, p[1].floor() as i64);
    for v in pv - reach..=pv + reach {
        for u in pu - reach..=pu + reach {
            let q = [u as f64 + 0.5, v as f64 + 0.5];
            if (q[0] - p[0]).hypot(q[1] - p[1]) > HALO_PX || win.label(u, v) == 0 {
                continue;
            }
            if shape.residual(c, s, q) > 1.5 {
                return true;
            }
        }
    }
    false
}

/// Whether every pixel well inside the disc `(c, s)` is dark.
fn interior_dark(win: &Window, shape: &DiscShape, c: [f64; 2], s: f64) -> bool {
    let r = s * shape.mean_radius_px * 1.1;
    let (u0, u1) = ((c[0] - r).floor() as i64, (c[0] + r).ceil() as i64);
    let (v0, v1) = ((c[1] - r).floor() as i64, (c[1] + r).ceil() as i64);
    for v in v0..=v1 {
        for u in u0..=u1 {
            let q = [u as f64 + 0.5, v as f64 + 0.5];
            if shape.residual(c, s, q) < -1.5 && win.label(u, v) == 0 {
                return false;
            }
        }
    }
    true
}

/// One fit from rays cast at `from`: RANSAC, least squares on the inliers, again without the
/// points next to other dark shapes. `(centre, scale, inliers, rms)`.
fn fit_from(
    img: &Mono8Image,
    level: f64,
    win: &Window,
    shape: &DiscShape,
    from: [f64; 2],
    scale: f64,
) -> Option<([f64; 2], f64, usize, f64)> {
    let pts = rim_points(img, level, from, scale * shape.mean_radius_px)?;
    let (c, s) = ransac(shape, &pts)?;
    let inliers = |c, s| -> Vec<[f64; 2]> {
        pts.iter()
            .copied()
            .filter(|&p| shape.residual(c, s, p).abs() <= INLIER_PX)
            .collect()
    };
    let (c, s, _) = least_squares(shape, &inliers(c, s), c, s)?;
    let clean: Vec<[f64; 2]> = inliers(c, s)
        .into_iter()
        .filter(|&p| !near_other_dark(win, shape, c, s, p))
        .collect();
    let (c, s, rms) = least_squares(shape, &clean, c, s)?;
    Some((c, s, clean.len(), rms))
}

/// The marker recovered near `near_px` (within `radius_px`) from the rim of a merged blob,
/// or `None` when no seed, or more than one, gives an acceptable disc. `shape` is the
/// disc's nominal projection, `disc_area_px` its area.
pub fn recover(
    img: &Mono8Image,
    seg: &Segmentation,
    near_px: [f64; 2],
    radius_px: f64,
    shape: &DiscShape,
    disc_area_px: f64,
) -> Option<RimFit> {
    let best = candidates(img, seg, near_px, radius_px, shape, disc_area_px)?;
    let accepted: Vec<RimFit> = best.into_iter().filter(RimFit::acceptable).collect();
    match accepted[..] {
        [one] => Some(one),
        _ => None,
    }
}

/// Every seed's fit (acceptable or not), for [`recover`] and for measurements; `None` when
/// the window or the shape is unusable.
pub fn candidates(
    img: &Mono8Image,
    seg: &Segmentation,
    near_px: [f64; 2],
    radius_px: f64,
    shape: &DiscShape,
    disc_area_px: f64,
) -> Option<Vec<RimFit>> {
    let r_px = shape.mean_radius_px;
    if !(radius_px.is_finite() && r_px.is_finite() && near_px.iter().all(|v| v.is_finite())) {
        return None;
    }
    let win = Window::around(
        seg,
        near_px,
        radius_px + r_px + RAY_REACH_PX + CLEAR_PX + 4.0,
    )?;
    let big = disc_area_px * (1.0 + super::detect::AREA_TOLERANCE);
    let merged = |l: u32| {
        seg.blobs
            .get((l as usize).wrapping_sub(1))
            .is_some_and(|b| b.area as f64 > big)
    };
    let level = f64::from(seg.threshold.level);
    let rays = 360.0 / RAY_STEP_DEG;
    let mut out: Vec<RimFit> = Vec::new();
    for seed in seeds(&win, &merged, near_px, radius_px, r_px) {
        let Some((c, s, _, _)) = fit_from(img, level, &win, shape, seed, 1.0) else {
            continue;
        };
        // again from the fitted centre: the rays are then radial and the reach centred
        let Some((c, s, n, rms)) = fit_from(img, level, &win, shape, c, s) else {
            continue;
        };
        let label = win.label(c[0].floor() as i64, c[1].floor() as i64);
        let inside = (c[0] - near_px[0]).hypot(c[1] - near_px[1]) <= radius_px;
        if !inside || label == 0 || !merged(label) || !interior_dark(&win, shape, c, s) {
            continue;
        }
        let duplicate = out
            .iter()
            .any(|f| (f.centre_px[0] - c[0]).hypot(f.centre_px[1] - c[1]) < 2.0);
        if duplicate {
            continue;
        }
        out.push(RimFit {
            centre_px: c,
            scale: s,
            rim_fraction: n as f64 / rays,
            rms_px: rms,
            label,
        });
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_has_its_radius_at_every_angle() {
        let s = DiscShape::circle(20.0);
        for k in 0..50 {
            let t = -3.2 + 0.13 * k as f64;
            assert!((s.radius_at(t) - 20.0).abs() < 1e-12);
        }
        assert!((s.residual([1.0, 2.0], 1.0, [21.0, 2.0])).abs() < 1e-12);
        assert!((s.residual([1.0, 2.0], 1.1, [1.0, 24.0]) - 0.0).abs() < 1e-12);
    }

    #[test]
    fn chamfer_of_a_square_grows_to_its_middle() {
        let (w, h) = (9, 9);
        let mask: Vec<bool> = (0..81)
            .map(|k| (1..8).contains(&(k % 9)) && (1..8).contains(&(k / 9)))
            .collect();
        let d = chamfer(&mask, w, h);
        assert_eq!(d[4 * 9 + 4], 12);
        assert_eq!(d[9 + 1], 3);
        assert_eq!(d[0], 0);
    }

    #[test]
    fn circle_through_three_points() {
        let (c, r) = circle_through([3.0, 0.0], [0.0, 3.0], [-3.0, 0.0]).unwrap();
        assert!(c[0].abs() < 1e-12 && c[1].abs() < 1e-12 && (r - 3.0).abs() < 1e-12);
        assert!(circle_through([0.0, 0.0], [1.0, 1.0], [2.0, 2.0]).is_none());
    }
}
