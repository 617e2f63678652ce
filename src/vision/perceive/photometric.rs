//! The yaw (and place) of a compact silhouette from the grey levels: the part rendered
//! supersampled at a candidate place, boxed down to the share of each pixel it covers and
//! blurred a little as the lens does, is fitted to the image by least squares over the place
//! and the local backlight and contrast.
//!
//! A compact silhouette's principal axis does not fix its yaw, and the binary outline does
//! not either: what does is a small feature (a ring plate seen edge-on, one or two pixels
//! wide) whose pixels are mostly partly covered, so that a threshold keeps or drops them by
//! chance. The grey levels of those pixels, `B - k c` for backlight `B`, contrast `k` and
//! coverage `c`, move smoothly with the place: a Levenberg-Marquardt fit over
//! `(x, y, yaw, B, k)`, its Jacobian by finite differences of renders, converges in a few
//! steps from the binary estimate. Its curvature gives the yaw's standard error, which says
//! whether the minimum is well defined; the caller decides what to accept.
//!
//! The renders are those of the actual camera (as the markers fixed it) cropped to a window
//! around the blob and `SUPERSAMPLE` times finer: the same rays as the whole camera's
//! supersampled image, for a few thousand pixels.

use nalgebra::{Isometry3, SMatrix, SVector};

use super::local_mask::LocalMask;
use super::placement::Placement;
use crate::geometry::TriMesh;
use crate::vision::render::Renderer;
use crate::vision::segment::Mono8Image;
use crate::vision::{PinholeCamera, TableView};

/// The yaw scan that finds the basin of the fit: half range and step (the right yaw's basin
/// is a few degrees wide: the plate's far end leaves its pixels), and how far from the best
/// a yaw counts as another minimum.
const SCAN_STEP_RAD: f64 = 0.035;
const SCAN_SEPARATE_RAD: f64 = 0.06;
/// Sub-pixels per pixel and axis of the coverage renders.
const SUPERSAMPLE: u32 = 4;
/// Pixels around the blob (and the first render) in the fitted window: the blur's reach.
const WINDOW_MARGIN_PX: i64 = 4;
/// Pixels within this Chebyshev distance of the blob or the render are fitted; farther ones
/// (another object's halo, the backlight's slow gradient) carry nothing about the place.
const NEAR_PX: i64 = 3;
/// The lens blur assumed by the model, pixels (the simulated camera's is 0.5-0.9 px; the fit
/// is insensitive to it, being symmetric about an edge).
const BLUR_SIGMA_PX: f64 = 0.7;
/// The grey level at which the sensor saturates: a pixel there, where the model is at least
/// as bright, says only "at least this bright".
const SATURATED: f64 = 255.0;
/// Finite-difference steps of the Jacobian: position (metres) and yaw (radians), each a
/// fraction of a pixel at the far end of a part.
const STEP_M: f64 = 3e-5;
const STEP_RAD: f64 = 0.004;
/// Levenberg-Marquardt iterations at most (each four renders), and the step below which the
/// fit has converged (metres, radians).
const MAX_ITERATIONS: usize = 6;
const CONVERGED_M: f64 = 5e-6;
const CONVERGED_RAD: f64 = 1e-3;
/// Largest step per iteration (metres, radians): the finite differences are linear only
/// over about a pixel.
const MAX_STEP_M: f64 = 1.5e-4;
const MAX_STEP_RAD: f64 = 0.02;

/// What the fit needs of the scene: the image, the camera that took it and the part.
pub(crate) struct PhotometricFit<'a> {
    pub image: &'a Mono8Image,
    pub view: &'a TableView,
    pub mesh: &'a TriMesh,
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
    /// Fitted contrast (backlight less the part's grey level), grey levels.
    pub contrast: f64,
    /// Whether the last step was below the convergence limits.
    pub converged: bool,
    /// The SSD of the best other yaw (another basin) over the fit's: how far from
    /// ambiguous the yaw is (infinite without another basin).
    pub second_ratio: f64,
}

/// A window of image pixels and the ones fitted in it.
struct Window {
    u0: i64,
    v0: i64,
    width: usize,
    height: usize,
    /// Window indices of the fitted pixels and their grey levels.
    pixels: Vec<(usize, f64)>,
    /// A renderer of the window, `SUPERSAMPLE` times finer.
    renderer: Renderer,
}

/// The result of [`PhotometricFit::yaw_scan`].
struct YawScan {
    /// The best place, its coverage, backlight and contrast.
    best: (Placement, Vec<f32>, f64, f64),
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
}

impl ImageTurn {
    fn of(view: &TableView, win: &Window, pivot_m: [f64; 2], height_m: f64) -> Option<ImageTurn> {
        let c = view.table_to_pixel([pivot_m[0], pivot_m[1], height_m])?;
        let a = view.table_to_pixel([pivot_m[0] + 1e-3, pivot_m[1], height_m])?;
        let b = view.table_to_pixel([pivot_m[0], pivot_m[1] + 1e-3, height_m])?;
        // x to y is a positive yaw: the image's cross product of the two gives its sense
        let cross = (a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0]);
        Some(ImageTurn {
            centre: [c[0] - win.u0 as f64, c[1] - win.v0 as f64],
            sign: cross.signum(),
        })
    }

    /// The SSD of the fitted pixels against the coverage `c` turned by yaw `d_rad`, with
    /// backlight and contrast fitted linearly (saturation ignored: this only ranks yaws).
    fn ssd(&self, win: &Window, c: &[f32], d_rad: f64) -> f64 {
        let (s, co) = (self.sign * d_rad).sin_cos();
        let (mut n, mut sc, mut scc, mut sg, mut sgg, mut sgc) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        for &(idx, grey) in &win.pixels {
            let (i, j) = (
                (idx % win.width) as f64 + 0.5,
                (idx / win.width) as f64 + 0.5,
            );
            let (du, dv) = (i - self.centre[0], j - self.centre[1]);
            // where the turned pixel came from: the inverse turn
            let u = self.centre[0] + co * du + s * dv;
            let v = self.centre[1] - s * du + co * dv;
            let x = f64::from(bilinear(c, win.width, win.height, u - 0.5, v - 0.5));
            n += 1.0;
            sc += x;
            scc += x * x;
            sg += grey;
            sgg += grey * grey;
            sgc += grey * x;
        }
        let var_c = scc - sc * sc / n.max(1.0);
        let var_g = sgg - sg * sg / n.max(1.0);
        let cov = sgc - sc * sg / n.max(1.0);
        if var_c <= 1e-9 || cov >= 0.0 {
            return var_g.max(0.0);
        }
        (var_g - cov * cov / var_c).max(0.0)
    }
}

/// The bilinear interpolation of `c` (`width x height`, sample `(i, j)` at `(i, j)`) at
/// `(x, y)`; zero outside.
fn bilinear(c: &[f32], width: usize, height: usize, x: f64, y: f64) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
    let at = |i: f64, j: f64| -> f32 {
        if i < 0.0 || j < 0.0 || i >= width as f64 || j >= height as f64 {
            0.0
        } else {
            c[j as usize * width + i as usize]
        }
    };
    let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx;
    let bottom = at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx;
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
        let win = self.window(obs_mask, start_render)?;
        let scan = self.yaw_scan(&win, t_table_part, &start, pivot_m, height_m)?;
        let (best, c0, b, k) = scan.best;
        let mut theta = Params::new(best.x_m, best.y_m, best.yaw_rad, b, k);
        let mut cov_now = c0;
        let mut err_now = ssd(&win, &theta, &cov_now);
        let mut lambda = 1e-3;
        let mut converged = false;
        let mut normal = self.normal_equations(&win, t_table_part, &theta, &cov_now)?;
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
            let c = self.coverage(&win, t_table_part, &placement_of(&next))?;
            let e = ssd(&win, &next, &c);
            if e <= err_now {
                theta = next;
                (cov_now, err_now) = (c, e);
                lambda = (lambda * 0.3).max(1e-6);
                normal = self.normal_equations(&win, t_table_part, &theta, &cov_now)?;
            } else {
                lambda *= 10.0;
            }
        }
        let jtj = normal.0;
        let n = win.pixels.len() as f64;
        let sigma2 = err_now / (n - 5.0).max(1.0);
        let cov = jtj.try_inverse()?;
        let k = theta[4];
        Some(Alignment {
            placement: placement_of(&theta),
            yaw_sigma_rad: (sigma2 * cov[(2, 2)]).max(0.0).sqrt(),
            position_sigma_m: (sigma2 * cov[(0, 0)].max(cov[(1, 1)])).max(0.0).sqrt(),
            rms_coverage: (err_now / n.max(1.0)).sqrt() / k.abs().max(1e-9),
            contrast: k,
            converged,
            second_ratio: scan.second_ssd / err_now.max(1e-9),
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
        let c0 = self.coverage(win, t_table_part, start)?;
        let turn = ImageTurn::of(self.view, win, pivot_m, height_m)?;
        let n = (std::f64::consts::PI / SCAN_STEP_RAD).round() as i64;
        let profile: Vec<(f64, f64)> = (-n..n)
            .map(|i| {
                let d = i as f64 * SCAN_STEP_RAD;
                (d, turn.ssd(win, &c0, d))
            })
            .collect();
        let minima = separate_minima(&profile);
        let exact = |d: f64| -> Option<(f64, Placement, Vec<f32>, f64, f64)> {
            let p = turned_about(start, pivot_m, d);
            let c = self.coverage(win, t_table_part, &p)?;
            let (b, k) = linear_fit(win, &c)?;
            let e = ssd(win, &Params::new(p.x_m, p.y_m, p.yaw_rad, b, k), &c);
            Some((e, p, c, b, k))
        };
        let first = exact(minima.0)?;
        let second = minima.1.and_then(exact);
        let (best, other) = match second {
            Some(s) if s.0 < first.0 => (s, Some(first.0)),
            s => (first, s.map(|s| s.0)),
        };
        Some(YawScan {
            best: (best.1, best.2, best.3, best.4),
            second_ssd: other.unwrap_or(f64::INFINITY),
        })
    }

    /// The window around the blob and the first render, its fitted pixels (those near
    /// either) and a renderer of it. `None` when it leaves the image.
    fn window(&self, obs: &LocalMask, render: &LocalMask) -> Option<Window> {
        let m = WINDOW_MARGIN_PX;
        let u0 = obs.u0.min(render.u0) - m;
        let v0 = obs.v0.min(render.v0) - m;
        let u1 = (obs.u0 + obs.width as i64).max(render.u0 + render.width as i64) + m;
        let v1 = (obs.v0 + obs.height as i64).max(render.v0 + render.height as i64) + m;
        let (iw, ih) = (
            i64::from(self.image.width()),
            i64::from(self.image.height()),
        );
        if u0 < 0 || v0 < 0 || u1 > iw || v1 > ih || u1 <= u0 || v1 <= v0 {
            return None;
        }
        let (width, height) = ((u1 - u0) as usize, (v1 - v0) as usize);
        let near = near_mask(u0, v0, width, height, |u, v| {
            obs.get(u, v) || render.get(u, v)
        });
        let mut pixels = Vec::new();
        for j in 0..height {
            let row = self.image.row((v0 + j as i64) as u32);
            for i in 0..width {
                if near[j * width + i] {
                    pixels.push((j * width + i, f64::from(row[(u0 + i as i64) as usize])));
                }
            }
        }
        let camera = crop_supersampled(&self.view.camera, u0, v0, width, height);
        Some(Window {
            u0,
            v0,
            width,
            height,
            pixels,
            renderer: Renderer::new(&camera),
        })
    }

    /// The share of each window pixel the part at `p` covers, blurred as the lens does.
    /// `None` when the part cannot be rendered there.
    fn coverage(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        p: &Placement,
    ) -> Option<Vec<f32>> {
        let t_camera_part = self.view.t_table_camera.inverse() * p.t_table_place() * t_table_part;
        let m = win.renderer.render_silhouette(self.mesh, &t_camera_part)?;
        let f = SUPERSAMPLE as usize;
        let mut c = vec![0f32; win.width * win.height];
        let unit = 1.0 / (f * f) as f32;
        for j in 0..m.height as usize {
            let v = (m.v0 as usize + j) / f;
            if v >= win.height {
                break;
            }
            let row = &m.hit[j * m.width as usize..(j + 1) * m.width as usize];
            for (i, _) in row.iter().enumerate().filter(|(_, h)| **h) {
                let u = (m.u0 as usize + i) / f;
                if u < win.width {
                    c[v * win.width + u] += unit;
                }
            }
        }
        Some(blurred(&c, win.width, win.height, BLUR_SIGMA_PX))
    }

    /// `J^T J` and `J^T r` of the residuals at `theta` (whose coverage is `c0`), the place's
    /// columns by forward differences of renders.
    fn normal_equations(
        &self,
        win: &Window,
        t_table_part: &Isometry3<f64>,
        theta: &Params,
        c0: &[f32],
    ) -> Option<(SMatrix<f64, 5, 5>, Params)> {
        let p = placement_of(theta);
        let steps = [STEP_M, STEP_M, STEP_RAD];
        let mut moved: Vec<Vec<f32>> = Vec::with_capacity(3);
        for (axis, h) in steps.iter().enumerate() {
            let mut q = p;
            match axis {
                0 => q.x_m += h,
                1 => q.y_m += h,
                _ => q.yaw_rad += h,
            }
            moved.push(self.coverage(win, t_table_part, &q)?);
        }
        let (b, k) = (theta[3], theta[4]);
        let mut jtj = SMatrix::<f64, 5, 5>::zeros();
        let mut jtr = Params::zeros();
        for &(idx, grey) in &win.pixels {
            let c = f64::from(c0[idx]);
            let model = b - k * c;
            if grey >= SATURATED && model >= SATURATED {
                continue;
            }
            let r = grey - model;
            // r = I - B + k c: d/dB = -1, d/dk = c, d/dplace = k dc/dplace
            let mut j = Params::zeros();
            for (axis, h) in steps.iter().enumerate() {
                j[axis] = k * (f64::from(moved[axis][idx]) - c) / h;
            }
            j[3] = -1.0;
            j[4] = c;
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

fn is_small(step: &Params) -> bool {
    step[0].abs() < CONVERGED_M && step[1].abs() < CONVERGED_M && step[2].abs() < CONVERGED_RAD
}

/// `camera` cropped to the window of `width x height` pixels from `(u0, v0)` and made
/// `SUPERSAMPLE` times finer: sub-pixel `(U, V)` covers `[U, U + 1) / SUPERSAMPLE` of the
/// window's pixel coordinates (the distortion acts on normalised coordinates, so shifting
/// the principal point crops exactly).
fn crop_supersampled(
    camera: &PinholeCamera,
    u0: i64,
    v0: i64,
    width: usize,
    height: usize,
) -> PinholeCamera {
    let f = f64::from(SUPERSAMPLE);
    PinholeCamera {
        width_px: width as u32 * SUPERSAMPLE,
        height_px: height as u32 * SUPERSAMPLE,
        fx: camera.fx * f,
        fy: camera.fy * f,
        cx: (camera.cx - u0 as f64) * f,
        cy: (camera.cy - v0 as f64) * f,
        skew: camera.skew * f,
        d: camera.d,
    }
}

/// The window pixels within `NEAR_PX` (Chebyshev) of a pixel where `set(u, v)` holds.
fn near_mask(
    u0: i64,
    v0: i64,
    width: usize,
    height: usize,
    set: impl Fn(i64, i64) -> bool,
) -> Vec<bool> {
    let r = NEAR_PX;
    let (w, h) = (width as i64, height as i64);
    // rows first, then columns: a square dilation
    let mut rows = vec![false; width * height];
    for j in 0..h {
        for i in 0..w {
            if set(u0 + i, v0 + j) {
                for di in (i - r).max(0)..=(i + r).min(w - 1) {
                    rows[(j * w + di) as usize] = true;
                }
            }
        }
    }
    let mut out = vec![false; width * height];
    for j in 0..h {
        for i in 0..w {
            if rows[(j * w + i) as usize] {
                for dj in (j - r).max(0)..=(j + r).min(h - 1) {
                    out[(dj * w + i) as usize] = true;
                }
            }
        }
    }
    out
}

/// Separable Gaussian blur of standard deviation `sigma_px` (kernel to 3 sigma, zero
/// outside the window: the part's coverage is zero there).
fn blurred(c: &[f32], width: usize, height: usize, sigma_px: f64) -> Vec<f32> {
    let r = (3.0 * sigma_px).ceil() as i64;
    let mut kernel: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp() as f32)
        .collect();
    let s: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|x| *x /= s);
    let (w, h) = (width as i64, height as i64);
    let mut tmp = vec![0f32; c.len()];
    for j in 0..h {
        for i in 0..w {
            let mut acc = 0.0;
            for (t, kv) in (-r..=r).zip(&kernel) {
                let x = i + t;
                if x >= 0 && x < w {
                    acc += kv * c[(j * w + x) as usize];
                }
            }
            tmp[(j * w + i) as usize] = acc;
        }
    }
    let mut out = vec![0f32; c.len()];
    for j in 0..h {
        for i in 0..w {
            let mut acc = 0.0;
            for (t, kv) in (-r..=r).zip(&kernel) {
                let y = j + t;
                if y >= 0 && y < h {
                    acc += kv * tmp[(y * w + i) as usize];
                }
            }
            out[(j * w + i) as usize] = acc;
        }
    }
    out
}
