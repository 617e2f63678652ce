//! The share of each pixel of a window that a part covers, for the photometric fits: the
//! part's triangles projected through the camera (its distortion applied at the vertices)
//! and filled at `SUPERSAMPLE x SUPERSAMPLE` sub-pixel centres per pixel.
//!
//! A sub-pixel is covered when its centre lies in a triangle, as the renderer's rays decide
//! ([`crate::vision::render`]); the edges between projected vertices are taken straight (over
//! a triangle a few pixels long the distortion bends an edge by far less than 1e-3 px), and
//! the triangles facing away from the camera are skipped (a closed mesh's front faces cover
//! its silhouette). Filling triangles costs about their area in sub-pixels, a fraction of
//! casting a ray through every sub-pixel of their boxes, and needs no table of rays.
//!
//! The same sub-pixel mask, summed one sub-pixel to either side, gives the coverage of the
//! part moved by a quarter of a pixel along `u` or `v`: the derivatives of the coverage with
//! respect to an image shift, at no further cost.

use nalgebra::{Isometry3, Point2};

use crate::geometry::TriMesh;
use crate::vision::PinholeCamera;

/// Sub-pixels per pixel and axis.
pub(crate) const SUPERSAMPLE: usize = 4;

/// A window of the image: pixels `[u0, u0 + width) x [v0, v0 + height)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PixelWindow {
    pub u0: i64,
    pub v0: i64,
    pub width: usize,
    pub height: usize,
}

/// The coverage of a window's pixels (row-major, in `[0, 1]`) and its derivatives with
/// respect to moving the part's image by one pixel along `u` and along `v`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Coverage {
    pub value: Vec<f32>,
    pub d_du: Vec<f32>,
    pub d_dv: Vec<f32>,
}

/// The coverage of `window` by `mesh` at `t_camera_part` seen by `camera`. `None` when a
/// vertex is behind the camera or does not project (the part is not in front of it).
pub(crate) fn coverage(
    camera: &PinholeCamera,
    window: &PixelWindow,
    mesh: &TriMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<Coverage> {
    let projected = Projected::of(camera, mesh, t_camera_part)?;
    // one sub-pixel of margin on each side, for the shifted sums
    let (sw, sh) = (
        window.width * SUPERSAMPLE + 2,
        window.height * SUPERSAMPLE + 2,
    );
    let mut mask = vec![0u8; sw * sh];
    let filled = projected.fill(mesh, &mut mask, sw, [window.u0, window.v0], SUPERSAMPLE);
    Some(block_sums(&mask, sw, window, filled))
}

/// The pixels of `camera`'s image whose centres `mesh` at `t_camera_part` covers, in the box
/// of its projected vertices (cut to the image): `(u0, v0, width, height, set)`, `set`
/// row-major. The same pixels as [`crate::vision::render::Renderer::render_silhouette`]
/// but for centres within about 1e-3 px of an edge. `None` when a vertex is behind the
/// camera or the part is not in the image.
pub(crate) fn silhouette(
    camera: &PinholeCamera,
    mesh: &TriMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<(i64, i64, usize, usize, Vec<bool>)> {
    let projected = Projected::of(camera, mesh, t_camera_part)?;
    let (lo, hi) = projected.px.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), p| {
            (
                [lo[0].min(p.x), lo[1].min(p.y)],
                [hi[0].max(p.x), hi[1].max(p.y)],
            )
        },
    );
    let u0 = floor_i(lo[0]).max(0);
    let v0 = floor_i(lo[1]).max(0);
    let u1 = floor_i(hi[0]).min(i64::from(camera.width_px) - 1);
    let v1 = floor_i(hi[1]).min(i64::from(camera.height_px) - 1);
    if u1 < u0 || v1 < v0 {
        return None;
    }
    let (w, h) = ((u1 - u0 + 1) as usize, (v1 - v0 + 1) as usize);
    let (sw, sh) = (w + 2, h + 2);
    let mut mask = vec![0u8; sw * sh];
    projected.fill(mesh, &mut mask, sw, [u0, v0], 1);
    let set = (0..h)
        .flat_map(|j| {
            mask[(j + 1) * sw + 1..(j + 1) * sw + 1 + w]
                .iter()
                .map(|&m| m != 0)
        })
        .collect();
    Some((u0, v0, w, h, set))
}

/// A mesh's vertices in the camera frame and in pixels.
struct Projected {
    cam: Vec<nalgebra::Point3<f64>>,
    px: Vec<Point2<f64>>,
}

impl Projected {
    fn of(
        camera: &PinholeCamera,
        mesh: &TriMesh,
        t_camera_part: &Isometry3<f64>,
    ) -> Option<Projected> {
        let mut cam = Vec::with_capacity(mesh.vertices.len());
        let mut px = Vec::with_capacity(mesh.vertices.len());
        for v in &mesh.vertices {
            let p = t_camera_part * v;
            let q = camera.project(&p)?;
            if !(q.x.is_finite() && q.y.is_finite()) {
                return None;
            }
            cam.push(p);
            px.push(q);
        }
        Some(Projected { cam, px })
    }

    /// Fills the front faces into `mask` (`sw` wide, one cell of margin around), whose cell
    /// `(U, V)` is the sub-pixel `[U, U + 1) / f` from pixel `origin`; a box holding the cells
    /// set, `[u_lo, u_hi, v_lo, v_hi]` (empty when `u_lo > u_hi`).
    fn fill(
        &self,
        mesh: &TriMesh,
        mask: &mut [u8],
        sw: usize,
        origin: [i64; 2],
        f: usize,
    ) -> [i64; 4] {
        let sh = mask.len() / sw;
        let scale = f as f64;
        let sub: Vec<Point2<f64>> = self
            .px
            .iter()
            .map(|p| {
                // sub-pixel (U, V) has its centre at U + 0.5
                Point2::new(
                    (p.x - origin[0] as f64) * scale,
                    (p.y - origin[1] as f64) * scale,
                )
            })
            .collect();
        let cam = &self.cam;
        let mut filled = [i64::MAX, i64::MIN, i64::MAX, i64::MIN];
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| i as usize);
            if a.max(b).max(c) >= cam.len() {
                continue;
            }
            let n = (cam[b] - cam[a]).cross(&(cam[c] - cam[a]));
            // counter-clockwise seen from outside: facing the camera when the normal points
            // at it
            if n.dot(&cam[a].coords) >= 0.0 {
                continue;
            }
            if let Some(b) = fill_triangle(mask, sw, sh, [sub[a], sub[b], sub[c]]) {
                filled = [
                    filled[0].min(b[0]),
                    filled[1].max(b[1]),
                    filled[2].min(b[2]),
                    filled[3].max(b[3]),
                ];
            }
        }
        filled
    }
}

/// Sets the sub-pixels of `mask` (`sw x sh`, sub-pixel `(U, V)` at index `(V + 1) * sw + U +
/// 1`, one of margin around) whose centres lie in the triangle `p` (edges included); a box
/// holding the sub-pixels set, `[u_lo, u_hi, v_lo, v_hi]`, unless no row is crossed.
fn fill_triangle(mask: &mut [u8], sw: usize, sh: usize, p: [Point2<f64>; 3]) -> Option<[i64; 4]> {
    // scanlines between the lowest and highest vertex: the long edge on one side, the two
    // short ones on the other
    let mut v = p;
    v.sort_by(|a, b| a.y.total_cmp(&b.y));
    let [a, b, c] = v;
    if !(a.y.is_finite() && c.y.is_finite()) {
        return None;
    }
    // rows V whose centre V + 0.5 lies in [a.y, c.y], within the mask (margin included)
    let first = ceil_i(a.y - 0.5).max(-1);
    let last = floor_i(c.y - 0.5).min(sh as i64 - 2);
    let slope = |s: Point2<f64>, e: Point2<f64>| {
        if e.y - s.y > 1e-12 {
            (e.x - s.x) / (e.y - s.y)
        } else {
            0.0
        }
    };
    let (long, upper, lower) = (slope(a, c), slope(a, b), slope(b, c));
    if first > last {
        return None;
    }
    for row_v in first..=last {
        let yc = row_v as f64 + 0.5;
        let x_long = a.x + (yc - a.y) * long;
        let x_short = if yc < b.y {
            a.x + (yc - a.y) * upper
        } else {
            b.x + (yc - b.y) * lower
        };
        let (x_lo, x_hi) = (x_long.min(x_short), x_long.max(x_short));
        let c0 = ceil_i(x_lo - 0.5).max(-1);
        let c1 = floor_i(x_hi - 0.5).min(sw as i64 - 2);
        if c0 > c1 {
            continue;
        }
        let row = (row_v + 1) as usize * sw;
        mask[row + (c0 + 1) as usize..=row + (c1 + 1) as usize].fill(1);
    }
    // the rows' box and the vertices' columns: a box holding every cell set
    let x_lo = a.x.min(b.x).min(c.x);
    let x_hi = a.x.max(b.x).max(c.x);
    Some([
        ceil_i(x_lo - 0.5).max(-1),
        floor_i(x_hi - 0.5).min(sw as i64 - 2),
        first,
        last,
    ])
}

/// `x.floor()` as an integer, by truncation (a call to the C library otherwise, on the
/// baseline x86-64 target); `x` well within `i64` (NaN gives 0, as `as` does).
pub(crate) fn floor_i(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

/// `x.ceil()` as an integer, as [`floor_i`].
pub(crate) fn ceil_i(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) < x { t + 1 } else { t }
}

/// The coverage of each window pixel from the sub-pixel mask, and its change when the mask
/// moves one sub-pixel either way along each axis (a central difference, per pixel of
/// motion).
///
/// Moved by +1 sub-pixel along `u`, the block of pixel `i` (sub-pixel columns `[f i, f i +
/// f)`) gains column `f i - 1` and loses `f i + f - 1`; moved by -1 it gains `f i + f` and
/// loses `f i`. The difference of the two over two sub-pixels of motion involves only the
/// two columns on each side of the block's edges; likewise along `v`.
fn block_sums(mask: &[u8], sw: usize, window: &PixelWindow, filled: [i64; 4]) -> Coverage {
    let f = SUPERSAMPLE;
    let (w, h) = (window.width, window.height);
    let sh = mask.len() / sw;
    let n = w * h;
    let (mut value, mut d_du, mut d_dv) = (vec![0f32; n], vec![0f32; n], vec![0f32; n]);
    if filled[0] > filled[1] || w == 0 || h == 0 {
        return Coverage { value, d_du, d_dv };
    }
    // the pixels whose block or its neighbouring sub-pixels hold a filled one
    let px = |sub: i64, len: usize| (sub.div_euclid(f as i64)).clamp(0, len as i64 - 1) as usize;
    let (i0, i1) = (px(filled[0] - 1, w), px(filled[1] + 1, w));
    let (j0, j1) = (px(filled[2] - 1, h), px(filled[3] + 1, h));
    // per sub-pixel row: the sum over each pixel's block of columns, and the two columns
    // on either side of each block's left and right edges
    let mut inner = vec![0u16; sh * w];
    let mut left = vec![0u16; sh * w];
    let mut right = vec![0u16; sh * w];
    for sv in j0 * f..(j1 * f + f + 2).min(sh) {
        let row = &mask[sv * sw..(sv + 1) * sw];
        for i in i0..=i1 {
            // sub-pixel U sits at index U + 1
            let b = &row[i * f..i * f + f + 2];
            inner[sv * w + i] = b[1..=f].iter().map(|&x| u16::from(x)).sum();
            left[sv * w + i] = u16::from(b[0]) + u16::from(b[1]);
            right[sv * w + i] = u16::from(b[f]) + u16::from(b[f + 1]);
        }
    }
    let unit = 1.0 / (f * f) as f32;
    let per_px = f as f32 / 2.0;
    for j in j0..=j1 {
        // sub-pixel rows of the block: indices j f + 1 ..= j f + f
        let rows = j * f + 1..j * f + f + 1;
        for i in i0..=i1 {
            let at = |a: &[u16], sv: usize| f32::from(a[sv * w + i]);
            let s: f32 = rows.clone().map(|sv| at(&inner, sv)).sum();
            let l: f32 = rows.clone().map(|sv| at(&left, sv)).sum();
            let r: f32 = rows.clone().map(|sv| at(&right, sv)).sum();
            let top = at(&inner, j * f) + at(&inner, j * f + 1);
            let bottom = at(&inner, j * f + f) + at(&inner, j * f + f + 1);
            let idx = j * w + i;
            value[idx] = s * unit;
            d_du[idx] = (l - r) * unit * per_px;
            d_dv[idx] = (top - bottom) * unit * per_px;
        }
    }
    Coverage { value, d_du, d_dv }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

    fn camera() -> PinholeCamera {
        PinholeCamera {
            width_px: 200,
            height_px: 200,
            fx: 1000.0,
            fy: 1000.0,
            cx: 100.0,
            cy: 100.0,
            skew: 0.0,
            d: [0.0; 5],
        }
    }

    /// A square plate `side` metres wide, 1 mm thick, centred on the origin in x and y.
    fn plate(side: f64) -> TriMesh {
        let h = side / 2.0;
        let mut vertices = Vec::new();
        for z in [0.0, 1e-3] {
            for (x, y) in [(-h, -h), (h, -h), (h, h), (-h, h)] {
                vertices.push(Point3::new(x, y, z));
            }
        }
        // bottom (0..4) seen from below, top (4..8) from above, then the sides
        let triangles = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// The plate seen from 1 m above (top towards the camera), its centre at pixel `c`.
    fn pose(c: [f64; 2]) -> Isometry3<f64> {
        // camera looks down +z: turn the plate over so its top faces the camera
        Isometry3::from_parts(
            Translation3::new((c[0] - 100.0) / 1000.0, (c[1] - 100.0) / 1000.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    #[test]
    fn a_square_covers_its_area_and_fractions_at_its_edges() {
        // 10.3 mm at 1 m and f = 1000 px: 10.3 px wide (top face at 0.999 m: 10.31 px)
        let win = PixelWindow {
            u0: 80,
            v0: 80,
            width: 40,
            height: 40,
        };
        let c = coverage(&camera(), &win, &plate(0.0103), &pose([100.0, 100.0])).unwrap();
        let total: f32 = c.value.iter().sum();
        let side = 10.3 / 0.999;
        // sub-pixel sampling: the area is within a sub-pixel row and column of the exact
        assert!(
            (f64::from(total) - side * side).abs() < 2.0 * side / SUPERSAMPLE as f64,
            "{total} vs {}",
            side * side
        );
        // the pixel at the centre is covered, one far away is not
        assert_eq!(c.value[20 * 40 + 20], 1.0);
        assert_eq!(c.value[2 * 40 + 2], 0.0);
    }

    #[test]
    fn the_shift_derivatives_are_the_edges_length() {
        // moving the square's image by du along u uncovers its left edge and covers pixels
        // past its right edge: the coverage of each half changes by the edge length times du
        let win = PixelWindow {
            u0: 70,
            v0: 70,
            width: 60,
            height: 60,
        };
        let c = coverage(&camera(), &win, &plate(0.0203), &pose([100.1, 99.8])).unwrap();
        let side = 20.3 / 0.999;
        let half_sum = |d: &[f32], left: bool, along_u: bool| -> f64 {
            let mut s = 0.0;
            for j in 0..60 {
                for i in 0..60 {
                    let k = if along_u { i } else { j };
                    if (k < 30) == left {
                        s += f64::from(d[j * 60 + i]);
                    }
                }
            }
            s
        };
        // sub-pixel rows: the edge's sampled length is within half a sub-pixel per end
        let tol = 1.0 / SUPERSAMPLE as f64;
        for along_u in [true, false] {
            let d = if along_u { &c.d_du } else { &c.d_dv };
            let (l, r) = (half_sum(d, true, along_u), half_sum(d, false, along_u));
            assert!((l + side).abs() < tol, "{along_u}: {l} vs -{side}");
            assert!((r - side).abs() < tol, "{along_u}: {r} vs {side}");
        }
        // and a motion along u changes nothing along v's halves in sum
        let cross = half_sum(&c.d_du, true, false);
        assert!(cross.abs() < 1e-6, "{cross}");
    }

    #[test]
    fn the_coverage_is_the_ray_casters_at_sub_pixels() {
        // a plate turned and tilted, seen off-centre through a distorting lens: the filled
        // sub-pixels are those whose rays the renderer finds the part on
        let cam = PinholeCamera {
            d: [-0.08, 0.05, 0.0004, -0.0003, 0.0],
            ..camera()
        };
        let t = Isometry3::from_parts(
            Translation3::new(0.035, -0.03, 0.5),
            UnitQuaternion::from_euler_angles(2.8, 0.3, 0.7),
        );
        let mesh = plate(0.012);
        let fine = crate::sim::optics::supersampled(&cam, SUPERSAMPLE as u32);
        let hits = crate::vision::render::Renderer::new(&fine)
            .render_silhouette(&mesh, &t)
            .unwrap();
        let win = PixelWindow {
            u0: 150,
            v0: 20,
            width: 50,
            height: 50,
        };
        let c = coverage(&cam, &win, &mesh, &t).unwrap();
        let f = SUPERSAMPLE as u32;
        let (mut differ, mut edge) = (0.0f32, 0.0f32);
        for j in 0..win.height {
            for i in 0..win.width {
                let mut n = 0u32;
                for t in 0..f {
                    for q in 0..f {
                        let (u, v) = (
                            (win.u0 as u32 + i as u32) * f + q,
                            (win.v0 as u32 + j as u32) * f + t,
                        );
                        n += u32::from(hits.hit_at(u, v));
                    }
                }
                let ray_cast = n as f32 / (f * f) as f32;
                let filled = c.value[j * win.width + i];
                differ += (ray_cast - filled).abs() * (f * f) as f32;
                if ray_cast > 0.0 && ray_cast < 1.0 {
                    edge += 1.0;
                }
            }
        }
        // the part is in the window, and the two agree but for sub-pixels on an edge
        assert!(edge > 50.0, "{edge} edge pixels");
        assert!(
            differ <= 0.02 * edge,
            "{differ} sub-pixels differ, {edge} edge pixels"
        );
    }
}
