//! The place of a part from the grey levels (for a compact silhouette, its yaw): the part rendered
//! supersampled at a candidate place, boxed down to the share of each pixel it covers and
//! blurred a little as the lens does, is fitted to the image by least squares over the place
//! and the local backlight and contrast.
//!
//! A compact silhouette's principal axis does not fix its yaw, and the binary outline does
//! not either: what does is a small feature (a ring plate seen edge-on, one or two pixels
//! wide) whose pixels are mostly partly covered, so that a threshold keeps or drops them by
//! chance. The grey levels of those pixels, `B - k c` for backlight `B`, contrast `k` and
//! coverage `c`, move smoothly with the place: a Levenberg-Marquardt fit over
//! `(x, y, yaw, B, k)`, its Jacobian by finite differences of renders (for a compact
//! silhouette; see [`Window::compact`]), converges in a few steps from the binary estimate. Its curvature gives the yaw's standard error, which says
//! whether the minimum is well defined; the caller decides what to accept.
//!
//! Fitted from the outline's place instead ([`PhotometricFit::refit`], no yaw scan), the same
//! model checks every identification: its residual over the worst square of a few pixels
//! says whether the pose's shape explains the grey levels, and the fitted place is the
//! reported one.
//!
//! The coverage is that of the actual camera (as the markers fixed it) over a window around
//! the blob, filled at sub-pixels ([`super::coverage`]), which also gives its derivatives
//! with respect to moving the part's image: for an elongated silhouette the whole Jacobian
//! comes with each render (the yaw's column from the image's motion under the turn).

use std::cell::Cell;

use nalgebra::{Isometry3, SMatrix, SVector};

use super::coverage::{self, PixelWindow, floor_i};
use super::local_mask::LocalMask;
use super::objects::InnerArea;
use super::placement::Placement;
use crate::vision::TableView;
use crate::vision::segment::Mono8Image;

/// The yaw scan that finds the basin of the fit: half range and step (the right yaw's basin
/// is a few degrees wide: the plate's far end leaves its pixels), and how far from the best
/// a yaw counts as another minimum.
const SCAN_STEP_RAD: f64 = 0.035;
const SCAN_SEPARATE_RAD: f64 = 0.06;
/// Pixels around the blob (and the first render) in the fitted window: the blur's reach.
const WINDOW_MARGIN_PX: i64 = 4;
/// Pixels within this Chebyshev distance of the blob or the render are fitted; farther ones
/// (the backlight's slow gradient) carry nothing about the place.
const NEAR_PX: i64 = 3;
/// The side of the squares of pixels over which the residual is judged: a few pixels of
/// outline, where a wrong shape misses the grey levels together.
const PATCH_PX: usize = 5;
/// Pixels within this Chebyshev distance of another object's dark pixel are not fitted: its
/// blurred edge reaches that far.
const FOREIGN_PX: i64 = 3;
/// The lens blur assumed by the yaw scan, pixels (the simulated camera's is 0.5-0.9 px; the
/// place is insensitive to it, being symmetric about an edge). The fits then measure it.
pub(super) const BLUR_SIGMA_PX: f64 = 0.7;
/// The range of lens blurs (pixels) searched, and the search's final bracket.
const BLUR_RANGE_PX: [f64; 2] = [0.3, 1.8];
const BLUR_TOLERANCE_PX: f64 = 0.02;
/// The grey level at which the sensor saturates: a pixel there, where the model is at least
/// as bright, says only "at least this bright".
const SATURATED: f64 = 255.0;
/// Finite-difference steps of the Jacobian: position (metres, for compact silhouettes) and
/// yaw (radians), each a fraction of a pixel at the far end of a part.
const STEP_M: f64 = 3e-5;
const STEP_RAD: f64 = 0.004;
/// Levenberg-Marquardt iterations at most (each one render, four for a compact silhouette),
/// and the step below which the fit has converged (metres, radians). A compact silhouette's
/// fit can take more than 6 (at 6, 18 of 49 settled #6 parts of seed 1 stopped short of
/// converging, each otherwise well defined); an elongated part's takes one or two.
const MAX_ITERATIONS: usize = 12;
const CONVERGED_M: f64 = 5e-6;
const CONVERGED_RAD: f64 = 1e-3;
/// An elongated part's fit stops after an accepted step below these (metres, radians).
const CHECK_STEP_M: f64 = 2.5e-5;
const CHECK_STEP_RAD: f64 = 0.002;
/// Largest step per iteration (metres, radians): the finite differences are linear only
/// over about a pixel.
const MAX_STEP_M: f64 = 1.5e-4;
const MAX_STEP_RAD: f64 = 0.02;

/// What the fit needs of the scene: the image, the camera that took it and the part.
pub(crate) struct PhotometricFit<'a> {
    pub image: &'a Mono8Image,
    pub view: &'a TableView,
    pub part: coverage::PartMesh<'a>,
    /// Pixels at or below this grey level are dark: those not of the blob are another
    /// object's (a part, a marker, a wall), which the model does not draw.
    pub dark_level: u8,
    /// For a blob cut by a wall or a marker: what of the table is seen (only there is fitted).
    pub seen: Option<&'a InnerArea>,
    /// The lens blur of the image (pixels), once measured: one lens and one focus for the
    /// whole table, so the markers (or else the first fit) measure it and the fits take it.
    pub lens_blur_px: &'a Cell<Option<f64>>,
}

/// The fitted place and how well it is defined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Alignment {
    pub placement: Placement,
    /// The yaw's standard error from the fit's curvature and residual, radians.
    pub yaw_sigma_rad: f64,
    /// The position's standard error (larger axis), metres.
    pub position_sigma_m: f64,
    /// Root-mean-square residual over the contrast: the mismatch in units of coverage.
    pub rms_coverage: f64,
    /// Whether the last step was below the convergence limits.
    pub converged: bool,
    /// The SSD of the best other yaw (another basin) over the fit's: how far from
    /// ambiguous the yaw is (infinite without another basin).
    pub second_ratio: f64,
    /// Root-mean-square residual of the worst `PATCH_PX` square of fitted pixels, in units
    /// of coverage: where the part's shape misses the grey levels, if anywhere.
    pub worst_patch_rms: f64,
    /// Root-mean-square residual over the fitted pixels the part does not reach (coverage
    /// below 1 %), in units of coverage: the sensor noise (and the backlight's unevenness).
    pub noise_rms: f64,
}

/// The root-mean-square grey residual of the worst `PATCH_PX x PATCH_PX` square of window
/// pixels (only fitted pixels counted; squares with fewer than `2 PATCH_PX` of them
/// skipped), and that of the fitted pixels the part does not reach.
fn residual_spread(win: &Window, theta: &Params, c: &[f32]) -> (f64, f64) {
    let (b, k) = (theta[3], theta[4]);
    let (w, h) = (win.frame.width, win.frame.height);
    // squared residuals and counts, zero where not fitted
    let mut r2 = vec![0.0f64; w * h];
    let mut fitted = vec![0u32; w * h];
    let (mut bg_n, mut bg_s) = (0usize, 0.0);
    for &(idx, grey) in &win.pixels {
        let model = b - k * f64::from(c[idx]);
        let e = if grey >= SATURATED && model >= SATURATED {
            0.0
        } else {
            (grey - model).powi(2)
        };
        r2[idx] = e;
        fitted[idx] = 1;
        if c[idx] < 0.01 {
            bg_n += 1;
            bg_s += e;
        }
    }
    // sums over squares by running sums along rows, then along columns
    let p = PATCH_PX.min(w).min(h);
    let rows = |a: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; (w + 1 - p) * h];
        for j in 0..h {
            for i in 0..=w - p {
                out[j * (w + 1 - p) + i] = a[j * w + i..j * w + i + p].iter().sum();
            }
        }
        out
    };
    let n_rows = rows(&fitted.iter().map(|&x| f64::from(x)).collect::<Vec<_>>());
    let s_rows = rows(&r2);
    let ww = w + 1 - p;
    let mut worst = 0.0f64;
    for j in 0..=h - p {
        for i in 0..ww {
            let (mut n, mut s) = (0.0, 0.0);
            for t in 0..p {
                n += n_rows[(j + t) * ww + i];
                s += s_rows[(j + t) * ww + i];
            }
            if n >= (2 * p) as f64 {
                worst = worst.max(s / n);
            }
        }
    }
    let noise = if bg_n > 0 {
        (bg_s / bg_n as f64).sqrt()
    } else {
        0.0
    };
    (worst.sqrt(), noise)
}

/// A window of image pixels and the ones fitted in it.
struct Window {
    /// The window's pixels in the image.
    frame: PixelWindow,
    /// Window indices of the fitted pixels and their grey levels.
    pixels: Vec<(usize, f64)>,
    /// How the part's image moves per metre of the part along the table's x and y:
    /// `[[du/dx, du/dy], [dv/dx, dv/dy]]`, pixels per metre.
    px_per_m: [[f64; 2]; 2],
    /// How a pixel moves per radian of the part's yaw, per pixel of its offset from the
    /// image of the part's origin, `origin_px` (the image of `origin_m` on the table, at the
    /// outline's height).
    turn_px: [[f64; 2]; 2],
    origin_px: [f64; 2],
    origin_m: [f64; 2],
    /// The lens blur of the model, pixels.
    blur_sigma_px: f64,
    /// A compact silhouette's fit: its yaw rests on a feature a pixel or two wide, where
    /// the sub-pixel sampling makes the image-shift derivatives too coarse; the Jacobian's
    /// position columns are then taken from renders, and the blur is measured again.
    compact: bool,
}

/// The modelled coverage of the window's pixels, blurred as the lens does, and its
/// derivatives with respect to moving the part's image by a pixel along `u` and `v`.
struct Modelled {
    c: Vec<f32>,
    d_du: Vec<f32>,
    d_dv: Vec<f32>,
}

/// The result of [`PhotometricFit::yaw_scan`].
struct YawScan {
    /// The best place.
    best: Placement,
    /// The SSD of the rendered second minimum (infinite when there is none).
    second_ssd: f64,
}

/// The lowest local minimum of a periodic profile `(angle, value)`, and the lowest local
/// minimum at least `SCAN_SEPARATE_RAD` away from it (angles as in the profile).
fn separate_minima(profile: &[(f64, f64)]) -> (f64, Option<f64>) {
    let n = profile.len();
    let minima: Vec<(f64, f64)> = (0..n)
        .filter(|&i| {
            let (a, b) = (profile[(i + n - 1) % n].1, profile[(i + 1) % n].1);
            profile[i].1 <= a && profile[i].1 <= b
        })
        .map(|i| profile[i])
        .collect();
    let best = minima
        .iter()
        .copied()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0.0, 0.0));
    let second = minima
        .iter()
        .filter(|m| angle_between(m.0, best.0) >= SCAN_SEPARATE_RAD)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|m| m.0);
    (best.0, second)
}

/// The absolute difference of two angles, in `[0, pi]`.
fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// A turn of the window's coverage about the pivot's pixel: the image turns the way the
/// part's yaw turns it (the sign of the camera's view of the table).
struct ImageTurn {
    /// The pivot in window pixel coordinates.
    centre: [f64; 2],
    /// +1 when a positive yaw turns the image positively (u towards v), -1 otherwise.
    sign: f64,
    /// Each fitted pixel's centre from the pivot, and its grey level.
    offsets: Vec<([f32; 2], f32)>,
}

impl ImageTurn {
    fn of(view: &TableView, win: &Window, pivot_m: [f64; 2], height_m: f64) -> Option<ImageTurn> {
        let c = view.table_to_pixel([pivot_m[0], pivot_m[1], height_m])?;
        let a = view.table_to_pixel([pivot_m[0] + 1e-3, pivot_m[1], height_m])?;
        let b = view.table_to_pixel([pivot_m[0], pivot_m[1] + 1e-3, height_m])?;
        // x to y is a positive yaw: the image's cross product of the two gives its sense
        let cross = (a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0]);
        let centre = [c[0] - win.frame.u0 as f64, c[1] - win.frame.v0 as f64];
        let offsets = win
            .pixels
            .iter()
            .map(|&(idx, grey)| {
                let (i, j) = (idx % win.frame.width, idx / win.frame.width);
                (
                    [
                        (i as f64 + 0.5 - centre[0]) as f32,
                        (j as f64 + 0.5 - centre[1]) as f32,
                    ],
                    grey as f32,
                )
            })
            .collect();
        Some(ImageTurn {
            centre,
            sign: cross.signum(),
            offsets,
        })
    }

    /// The SSD of the fitted pixels against the coverage `c` turned by yaw `d_rad`, with
    /// backlight and contrast fitted linearly (saturation ignored: this only ranks yaws).
    /// Sums in `f32` per row of a few hundred pixels at most would do; they are kept in
    /// `f64`, the samples in `f32` (a window of 100 px is located to 1e-5 px).
    fn ssd(&self, win: &Window, c: &[f32], d_rad: f64) -> f64 {
        let (s, co) = (self.sign * d_rad).sin_cos();
        let (s, co) = (s as f32, co as f32);
        // window sample (i, j) sits at pixel centre (i + 0.5, j + 0.5)
        let (cu, cv) = ((self.centre[0] - 0.5) as f32, (self.centre[1] - 0.5) as f32);
        let (mut sc, mut scc, mut sg, mut sgg, mut sgc) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
        for &([du, dv], grey) in &self.offsets {
            // where the turned pixel came from: the inverse turn
            let u = cu + co * du + s * dv;
            let v = cv - s * du + co * dv;
            let x = bilinear(c, win.frame.width, win.frame.height, u, v);
            let (x, g) = (f64::from(x), f64::from(grey));
            sc += x;
            scc += x * x;
            sg += g;
            sgg += g * g;
            sgc += g * x;
        }
        let n = (self.offsets.len() as f64).max(1.0);
        let var_c = scc - sc * sc / n;
        let var_g = sgg - sg * sg / n;
        let cov = sgc - sc * sg / n;
        if var_c <= 1e-9 || cov >= 0.0 {
            return var_g.max(0.0);
        }
        (var_g - cov * cov / var_c).max(0.0)
    }
}

/// The bilinear interpolation of `c` (`width x height`, sample `(i, j)` at `(i, j)`) at
/// `(x, y)`; zero outside.
fn bilinear(c: &[f32], width: usize, height: usize, x: f32, y: f32) -> f32 {
    let (i, j) = (floor_i(f64::from(x)), floor_i(f64::from(y)));
    let (fx, fy) = (x - i as f32, y - j as f32);
    let at = |i: i64, j: i64| -> f32 {
        if i < 0 || j < 0 || i >= width as i64 || j >= height as i64 {
            0.0
        } else {
            c[j as usize * width + i as usize]
        }
    };
    let top = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
    let bottom = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// `p` turned by `d_rad` about the table point `pivot_m`.
fn turned_about(p: &Placement, pivot_m: [f64; 2], d_rad: f64) -> Placement {
    let (s, c) = d_rad.sin_cos();
    let (dx, dy) = (p.x_m - pivot_m[0], p.y_m - pivot_m[1]);
    Placement {
        x_m: pivot_m[0] + c * dx - s * dy,
        y_m: pivot_m[1] + s * dx + c * dy,
        yaw_rad: p.yaw_rad + d_rad,
    }
}

/// Unknowns of the fit: x, y (metres), yaw (radians), backlight and contrast (grey levels).
type Params = SVector<f64, 5>;

impl PhotometricFit<'_> {
    /// Fits the part of stable pose `t_table_part` to the grey levels around the blob
    /// `obs_mask`, from `start` (whose binary render is `start_render`). `None` when the
    /// window leaves the image, the part cannot be rendered there or the fit is singular.
    pub fn align(
        &self,
        t_table_part: &Isometry3<f64>,
        start: Placement,
        obs_mask: &LocalMask,
        start_render: &LocalMask,
        pivot_m: [f64; 2],
        height_m: f64,
    ) -> Option<Alignment> {
        let mut win = self.window(obs_mask, start_render, pivot_m, height_m, true)?;
        let scan = self.yaw_scan(&win, t_table_part, &start, pivot_m, height_m)?;
        let best = scan.best;
        let sharp = self.sharp_coverage(&win, t_table_part, &best)?;
        win.blur_sigma_px = self.lens_blur(&win, &sharp.value);
        let c0 = blur_all(&win, &sharp);
        let (b, k) = linear_fit(&win, &c0.c)?;
        let theta = Params::new(best.x_m, best.y_m, best.yaw_rad, b, k);
        self.descend(&win, t_table_part, theta, c0, scan.second_ssd)
    }

    /// The image's lens blur: the markers' ([`super::lens_blur`]); where they gave none,
    /// measured on `sharp` in `win` the first time, then remembered. A compact silhouette's
    /// fit measures it again (its yaw rests on a feature a pixel or two wide, whose grey
    /// levels the blur shapes).
    fn lens_blur(&self, win: &Window, sharp: &[f32]) -> f64 {
        if let Some(sigma) = self.lens_blur_px.get()
            && !win.compact
        {
            return sigma;
        }
        let sigma = fit_blur(win, sharp);
        if self.lens_blur_px.get().is_none() {
            self.lens_blur_px.set(Some(sigma));
        }
        sigma
    }

    /// Fits the part of stable pose `t_table_part` to the grey levels around the blob
    /// `obs_mask` from `start` (whose binary render is `start_render`) without a yaw scan:
    /// for a place the outline already fixed, the fit's residual says whether the part's
    /// shape explains the grey levels to within the noise. `None` as for [`Self::align`].
    pub fn refit(
        &self,
        t_table_part: &Isometry3<f64>,
        start: Placement,
        obs_mask: &LocalMask,
        start_render: &LocalMask,
        height_m: f64,
        compact: bool,
    ) -> Option<Alignment> {
        let centre = [start.x_m, start.y_m];
        let mut win = self.window(obs_mask, start_render, centre, height_m, compact)?;
        let sharp = self.sharp_coverage(&win, t_table_part, &start)?;
        win.blur_sigma_px = self.lens_blur(&win, &sharp.value);
        let c0 = blur_all(&win, &sharp);
        let (b, k) = linear_fit(&win, &c0.c)?;
        let theta = Params::new(start.x_m, start.y_m, start.yaw_rad, b, k);
        self.descend(&win, t_table_part, theta, c0, f64::INFINITY)
    }

    /// The lens blur (pixels) that makes the object `t_table_part` at `at`, whose blob is
    /// `obs_mask`, explain the grey levels around it best: for an object whose place is
    /// known well (a marker, centred on its grey-level centroid), before any part is
    /// identified. `None` as for [`Self::align`].
    pub fn measure_blur(
        &self,
        t_table_part: &Isometry3<f64>,
        at: Placement,
        obs_mask: &LocalMask,
        height_m: f64,
    ) -> Option<f64> {
        let win = self.window(obs_mask, obs_mask, [at.x_m, at.y_m], height_m, false)?;
        let sharp = self.sharp_value(&win, t_table_part, &at)?;
        Some(fit_blur(&win, &sharp))
    }

    /// Levenberg-Marquardt from `theta` (whose coverage is `c0`); `second_ssd` is the SSD
    /// of the best other basin, if one is known.
    fn descend(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        mut theta: Params,
        c0: Modelled,
        second_ssd: f64,
    ) -> Option<Alignment> {
        let mut cov_now = c0;
        let mut err_now = ssd(win, &theta, &cov_now.c);
        let mut lambda = 1e-3;
        let mut converged = false;
        let mut normal = self.normal_equations(win, t_table_part, &theta, &cov_now)?;
        for _ in 0..MAX_ITERATIONS {
            let (jtj, jtr) = normal;
            let mut damped = jtj;
            for i in 0..5 {
                damped[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let step = clamp_step(damped.lu().solve(&(-jtr))?);
            if is_small(&step) {
                converged = true;
                break;
            }
            let next = theta + step;
            let sharp = self.sharp_coverage(win, t_table_part, &placement_of(&next))?;
            let c = blur_value(win, &sharp.value);
            let e = ssd(win, &next, &c);
            if e <= err_now {
                theta = next;
                (cov_now, err_now) = (with_derivatives(win, &sharp, c), e);
                lambda = (lambda * 0.3).max(1e-6);
                // an elongated part's fit from its outline's place needs one step; a step
                // this small leaves the residual at its minimum for the check
                if !win.compact && is_within_check(&step) {
                    converged = true;
                    break;
                }
                normal = self.normal_equations(win, t_table_part, &theta, &cov_now)?;
            } else {
                lambda *= 10.0;
            }
        }
        let jtj = normal.0;
        let n = win.pixels.len() as f64;
        let sigma2 = err_now / (n - 5.0).max(1.0);
        let cov = jtj.try_inverse()?;
        let k = theta[4];
        let (worst_patch, noise) = residual_spread(win, &theta, &cov_now.c);
        Some(Alignment {
            worst_patch_rms: worst_patch / k.abs().max(1e-9),
            noise_rms: noise / k.abs().max(1e-9),
            placement: placement_of(&theta),
            yaw_sigma_rad: (sigma2 * cov[(2, 2)]).max(0.0).sqrt(),
            position_sigma_m: (sigma2 * cov[(0, 0)].max(cov[(1, 1)])).max(0.0).sqrt(),
            rms_coverage: (err_now / n.max(1.0)).sqrt() / k.abs().max(1e-9),
            converged,
            second_ratio: second_ssd / err_now.max(1e-9),
        })
    }

    /// The yaw's basin: the start's coverage turned in the image about the blob's centre
    /// (`pivot_m` on the table at the outline's height) over the whole circle, backlight and
    /// contrast fitted linearly at each yaw; the best two minima at least
    /// `SCAN_SEPARATE_RAD` apart are then rendered where they put the part. Turning the
    /// image is not turning the part (parallax) but is close for small turns and costs no
    /// render: it finds the basins, the renders compare them.
    fn yaw_scan(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        start: &Placement,
        pivot_m: [f64; 2],
        height_m: f64,
    ) -> Option<YawScan> {
        let c0 = blur_value(win, &self.sharp_value(win, t_table_part, start)?);
        let turn = ImageTurn::of(self.view, win, pivot_m, height_m)?;
        let n = (std::f64::consts::PI / SCAN_STEP_RAD).round() as i64;
        let profile: Vec<(f64, f64)> = (-n..n)
            .map(|i| {
                let d = i as f64 * SCAN_STEP_RAD;
                (d, turn.ssd(win, &c0, d))
            })
            .collect();
        let minima = separate_minima(&profile);
        let exact = |d: f64| -> Option<(f64, Placement)> {
            let p = turned_about(start, pivot_m, d);
            let c = blur_value(win, &self.sharp_value(win, t_table_part, &p)?);
            let (b, k) = linear_fit(win, &c)?;
            let e = ssd(win, &Params::new(p.x_m, p.y_m, p.yaw_rad, b, k), &c);
            Some((e, p))
        };
        let first = exact(minima.0)?;
        let second = minima.1.and_then(exact);
        let (best, other) = match second {
            Some(s) if s.0 < first.0 => (s, Some(first.0)),
            s => (first, s.map(|s| s.0)),
        };
        Some(YawScan {
            best: best.1,
            second_ssd: other.unwrap_or(f64::INFINITY),
        })
    }

    /// The window around the blob and the first render, its fitted pixels (those near
    /// either) and a renderer of it. `None` when it leaves the image.
    fn window(
        &self,
        obs: &LocalMask,
        render: &LocalMask,
        centre_m: [f64; 2],
        height_m: f64,
        compact: bool,
    ) -> Option<Window> {
        let frame = obs.window_around(render, WINDOW_MARGIN_PX);
        let PixelWindow {
            u0,
            v0,
            width,
            height,
        } = frame;
        let (iw, ih) = (
            i64::from(self.image.width()),
            i64::from(self.image.height()),
        );
        if u0 < 0
            || v0 < 0
            || u0 + width as i64 > iw
            || v0 + height as i64 > ih
            || width == 0
            || height == 0
        {
            return None;
        }
        let near = near_mask(u0, v0, width, height, NEAR_PX, |u, v| {
            obs.get(u, v) || render.get(u, v)
        });
        let foreign = near_mask(u0, v0, width, height, FOREIGN_PX, |u, v| {
            u >= 0
                && v >= 0
                && !obs.get(u, v)
                && self
                    .image
                    .get(u as u32, v as u32)
                    .is_some_and(|g| g <= self.dark_level)
        });
        let mut pixels = Vec::new();
        for j in 0..height {
            let row = self.image.row((v0 + j as i64) as u32);
            for i in 0..width {
                let (u, v) = (u0 + i as i64, v0 + j as i64);
                if near[j * width + i]
                    && !foreign[j * width + i]
                    && self.seen.is_none_or(|a| a.contains(u, v))
                {
                    pixels.push((j * width + i, f64::from(row[(u0 + i as i64) as usize])));
                }
            }
        }
        // the image's motion per metre of the part, at the outline's height
        let at = |dx: f64, dy: f64| {
            self.view
                .table_to_pixel([centre_m[0] + dx, centre_m[1] + dy, height_m])
        };
        let (c, ax, ay) = (at(0.0, 0.0)?, at(1e-4, 0.0)?, at(0.0, 1e-4)?);
        let px_per_m = [
            [(ax[0] - c[0]) * 1e4, (ay[0] - c[0]) * 1e4],
            [(ax[1] - c[1]) * 1e4, (ay[1] - c[1]) * 1e4],
        ];
        // the image's motion per radian of yaw about the part's origin, per pixel of offset
        // from the origin's image: J R90 J^-1 (J the motion per metre)
        let [[a, b], [cc, d]] = px_per_m;
        let det = a * d - b * cc;
        if det.abs() < 1e-9 {
            return None;
        }
        // J R90 = [[b, -a], [d, -cc]]; J^-1 = [[d, -b], [-cc, a]] / det
        let turn_px = [
            [(b * d + a * cc) / det, (-b * b - a * a) / det],
            [(d * d + cc * cc) / det, (-d * b - cc * a) / det],
        ];
        Some(Window {
            frame,
            pixels,
            px_per_m,
            turn_px,
            origin_px: c,
            origin_m: centre_m,
            blur_sigma_px: BLUR_SIGMA_PX,
            compact,
        })
    }

    /// [`Self::sharp_coverage`] without its derivatives.
    fn sharp_value(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        p: &Placement,
    ) -> Option<Vec<f32>> {
        let t_camera_part = self.view.t_table_camera.inverse() * p.t_table_place() * t_table_part;
        coverage::coverage_value(&self.view.camera, &win.frame, self.part, &t_camera_part)
    }

    /// The share of each window pixel the part at `p` covers (no blur).
    fn sharp_coverage(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        p: &Placement,
    ) -> Option<coverage::Coverage> {
        let t_camera_part = self.view.t_table_camera.inverse() * p.t_table_place() * t_table_part;
        coverage::coverage(&self.view.camera, &win.frame, self.part, &t_camera_part)
    }

    /// `J^T J` and `J^T r` of the residuals at `theta` (whose coverage is `c0`): the
    /// position's columns from the image-shift derivatives, the yaw's by a forward
    /// difference of renders.
    fn normal_equations(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        theta: &Params,
        c0: &Modelled,
    ) -> Option<(SMatrix<f64, 5, 5>, Params)> {
        // a compact silhouette's yaw column by a render; an elongated one's from the image's
        // motion under the turn (each pixel moves with the table point under it)
        let turned = match win.compact {
            false => None,
            true => {
                let mut q = placement_of(theta);
                q.yaw_rad += STEP_RAD;
                Some(blur_value(win, &self.sharp_value(win, t_table_part, &q)?))
            }
        };
        let [[ux, uy], [vx, vy]] = win.px_per_m;
        let (dx_m, dy_m) = (theta[0] - win.origin_m[0], theta[1] - win.origin_m[1]);
        let origin_px = [
            win.origin_px[0] + ux * dx_m + uy * dy_m - win.frame.u0 as f64,
            win.origin_px[1] + vx * dx_m + vy * dy_m - win.frame.v0 as f64,
        ];
        let m = win.turn_px;
        // the position's columns by renders too, when asked
        let moved = match win.compact {
            false => None,
            true => {
                let mut along_x = placement_of(theta);
                along_x.x_m += STEP_M;
                let mut along_y = placement_of(theta);
                along_y.y_m += STEP_M;
                let c = |p: &Placement| -> Option<Vec<f32>> {
                    Some(blur_value(win, &self.sharp_value(win, t_table_part, p)?))
                };
                Some((c(&along_x)?, c(&along_y)?))
            }
        };
        let (b, k) = (theta[3], theta[4]);
        let mut jtj = SMatrix::<f64, 5, 5>::zeros();
        let mut jtr = Params::zeros();
        for &(idx, grey) in &win.pixels {
            let c = f64::from(c0.c[idx]);
            let model = b - k * c;
            if grey >= SATURATED && model >= SATURATED {
                continue;
            }
            let r = grey - model;
            // r = I - B + k c: d/dB = -1, d/dk = c, d/dplace = k dc/dplace
            let (du, dv) = (f64::from(c0.d_du[idx]), f64::from(c0.d_dv[idx]));
            let (jx, jy) = match &moved {
                Some((along_x, along_y)) => (
                    k * (f64::from(along_x[idx]) - c) / STEP_M,
                    k * (f64::from(along_y[idx]) - c) / STEP_M,
                ),
                None => (k * (du * ux + dv * vx), k * (du * uy + dv * vy)),
            };
            let jyaw = match &turned {
                Some(t) => k * (f64::from(t[idx]) - c) / STEP_RAD,
                None => {
                    let d = [
                        (idx % win.frame.width) as f64 + 0.5 - origin_px[0],
                        (idx / win.frame.width) as f64 + 0.5 - origin_px[1],
                    ];
                    let (mu, mv) = (
                        m[0][0] * d[0] + m[0][1] * d[1],
                        m[1][0] * d[0] + m[1][1] * d[1],
                    );
                    k * (du * mu + dv * mv)
                }
            };
            let j = Params::new(jx, jy, jyaw, -1.0, c);
            jtj += j * j.transpose();
            jtr += j * r;
        }
        Some((jtj, jtr))
    }
}

/// The fitted place of the unknowns.
fn placement_of(theta: &Params) -> Placement {
    Placement {
        x_m: theta[0],
        y_m: theta[1],
        yaw_rad: theta[2],
    }
}

/// The sum of squared grey-level residuals of the model `B - k c` (saturated pixels the
/// model also saturates left out).
fn ssd(win: &Window, theta: &Params, c: &[f32]) -> f64 {
    let (b, k) = (theta[3], theta[4]);
    win.pixels
        .iter()
        .map(|&(idx, grey)| {
            let model = b - k * f64::from(c[idx]);
            if grey >= SATURATED && model >= SATURATED {
                0.0
            } else {
                (grey - model).powi(2)
            }
        })
        .sum()
}

/// Backlight and contrast by linear least squares of the unsaturated grey levels on the
/// coverage `c`. `None` without contrast to fit.
fn linear_fit(win: &Window, c: &[f32]) -> Option<(f64, f64)> {
    let (mut n, mut sc, mut scc, mut sg, mut sgc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(idx, grey) in win.pixels.iter().filter(|(_, g)| *g < SATURATED) {
        let x = f64::from(c[idx]);
        n += 1.0;
        sc += x;
        scc += x * x;
        sg += grey;
        sgc += grey * x;
    }
    let det = n * scc - sc * sc;
    if det <= 1e-9 * n.max(1.0) {
        return None;
    }
    // grey = b - k c
    let slope = (n * sgc - sc * sg) / det;
    let b = (sg - slope * sc) / n;
    let k = -slope;
    (k > 0.0).then_some((b, k))
}

/// The step with its place components clamped to what the finite differences can tell.
fn clamp_step(mut step: Params) -> Params {
    step[0] = step[0].clamp(-MAX_STEP_M, MAX_STEP_M);
    step[1] = step[1].clamp(-MAX_STEP_M, MAX_STEP_M);
    step[2] = step[2].clamp(-MAX_STEP_RAD, MAX_STEP_RAD);
    step
}

/// Whether an accepted step was small enough (a tenth of a pixel, a tenth of a degree) for
/// the residual after it to be the minimum's, as far as the shape check can tell.
fn is_within_check(step: &Params) -> bool {
    step[0].abs() < CHECK_STEP_M && step[1].abs() < CHECK_STEP_M && step[2].abs() < CHECK_STEP_RAD
}

fn is_small(step: &Params) -> bool {
    step[0].abs() < CONVERGED_M && step[1].abs() < CONVERGED_M && step[2].abs() < CONVERGED_RAD
}

/// The window pixels within `r` (Chebyshev) of a pixel where `set(u, v)` holds (pixels up
/// to `r` outside the window counted too).
fn near_mask(
    u0: i64,
    v0: i64,
    width: usize,
    height: usize,
    r: i64,
    set: impl Fn(i64, i64) -> bool,
) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    // rows first (over the window's rows and `r` beyond), then columns: a square dilation
    let rows_h = h + 2 * r;
    let mut rows = vec![false; (w * rows_h) as usize];
    for j in 0..rows_h {
        for i in -r..w + r {
            if set(u0 + i, v0 + j - r) {
                for di in (i - r).max(0)..=(i + r).min(w - 1) {
                    rows[(j * w + di) as usize] = true;
                }
            }
        }
    }
    let mut out = vec![false; width * height];
    for j in 0..h {
        for i in 0..w {
            out[(j * w + i) as usize] = (j..=j + 2 * r).any(|jj| rows[(jj * w + i) as usize]);
        }
    }
    out
}

/// The coverage `sharp` and its derivatives blurred by the window's lens blur.
fn blur_all(win: &Window, sharp: &coverage::Coverage) -> Modelled {
    with_derivatives(win, sharp, blur_value(win, &sharp.value))
}

/// The coverage `sharp.value` blurred by the window's lens blur.
fn blur_value(win: &Window, sharp: &[f32]) -> Vec<f32> {
    blurred(sharp, win.frame.width, win.frame.height, win.blur_sigma_px)
}

/// The blurred coverage `c` of `sharp` with its derivatives blurred alike.
fn with_derivatives(win: &Window, sharp: &coverage::Coverage, c: Vec<f32>) -> Modelled {
    Modelled {
        c,
        d_du: blur_value(win, &sharp.d_du),
        d_dv: blur_value(win, &sharp.d_dv),
    }
}

/// The lens blur (pixels) that best explains the window's grey levels with the sharp
/// coverage `sharp`, backlight and contrast fitted linearly at each: a golden-section search
/// over `BLUR_RANGE_PX` (the residual is unimodal in the blur: one edge profile widening).
fn fit_blur(win: &Window, sharp: &[f32]) -> f64 {
    let cost = |sigma: f64| -> f64 {
        let c = blurred(sharp, win.frame.width, win.frame.height, sigma);
        linear_fit(win, &c).map_or(f64::INFINITY, |(b, k)| {
            ssd(win, &Params::new(0.0, 0.0, 0.0, b, k), &c)
        })
    };
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let [mut a, mut b] = BLUR_RANGE_PX;
    let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
    let (mut f1, mut f2) = (cost(x1), cost(x2));
    while b - a > BLUR_TOLERANCE_PX {
        if f1 <= f2 {
            (b, x2, f2) = (x2, x1, f1);
            x1 = b - g * (b - a);
            f1 = cost(x1);
        } else {
            (a, x1, f1) = (x1, x2, f2);
            x2 = a + g * (b - a);
            f2 = cost(x2);
        }
    }
    0.5 * (a + b)
}

/// Separable Gaussian blur of standard deviation `sigma_px` (kernel to 3 sigma, zero
/// outside the window: the part's coverage is zero there).
pub(super) fn blurred(c: &[f32], width: usize, height: usize, sigma_px: f64) -> Vec<f32> {
    let r = (3.0 * sigma_px).ceil() as usize;
    let mut kernel: Vec<f32> = (0..=2 * r)
        .map(|i| {
            let d = i as f64 - r as f64;
            (-(d * d) / (2.0 * sigma_px * sigma_px)).exp() as f32
        })
        .collect();
    let s: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|x| *x /= s);
    // along rows: each row padded with r zeros on both sides
    let mut tmp = vec![0f32; c.len()];
    let mut padded = vec![0f32; width + 2 * r];
    for (row, out) in c.chunks_exact(width).zip(tmp.chunks_exact_mut(width)) {
        padded[r..r + width].copy_from_slice(row);
        for (i, o) in out.iter_mut().enumerate() {
            *o = padded[i..i + 2 * r + 1]
                .iter()
                .zip(&kernel)
                .map(|(a, k)| a * k)
                .sum();
        }
    }
    // along columns: whole rows weighted and added (rows outside the window are zero)
    let mut out = vec![0f32; c.len()];
    for j in 0..height {
        let o = &mut out[j * width..(j + 1) * width];
        for (t, k) in kernel.iter().enumerate() {
            let Some(src) = (j + t).checked_sub(r).filter(|&y| y < height) else {
                continue;
            };
            for (a, b) in o.iter_mut().zip(&tmp[src * width..(src + 1) * width]) {
                *a += k * b;
            }
        }
    }
    out
}
