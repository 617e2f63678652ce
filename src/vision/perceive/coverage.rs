//! The share of each pixel of a window that a part covers, for the photometric fits: the
//! part's triangles projected through the camera (its distortion applied at the vertices)
//! and filled at `SUPERSAMPLE x SUPERSAMPLE` sub-pixel centres per pixel.
//!
//! A sub-pixel is covered when its centre lies in a triangle, as the renderer's rays decide
//! ([`crate::vision::render`]); the edges between projected vertices are taken straight (over
//! a triangle a few pixels long the distortion bends an edge by far less than 1e-3 px), and
//! the triangles facing away from the camera are skipped (a closed mesh's front faces cover
//! its silhouette). The front faces' union is filled by scanlines from the edges that are
//! not shared by two of them (the outline and the folds), by the winding of those edges: a
//! few crossings per row, however many triangles the part has, and no table of rays.
//!
//! The same sub-pixel mask, summed one sub-pixel to either side, gives the coverage of the
//! part moved by a quarter of a pixel along `u` or `v`: the derivatives of the coverage with
//! respect to an image shift, at no further cost.

use nalgebra::{Isometry3, Point2};

use crate::geometry::{NO_NEIGHBOUR, TriMesh};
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
    part: PartMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<Coverage> {
    let (mask, sw, filled) = sub_pixel_mask(camera, window, part, t_camera_part)?;
    Some(block_sums(&mask, sw, window, filled))
}

/// The coverage of `window` alone, without its derivatives (a third of the summing).
pub(crate) fn coverage_value(
    camera: &PinholeCamera,
    window: &PixelWindow,
    part: PartMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<Vec<f32>> {
    let (mask, sw, filled) = sub_pixel_mask(camera, window, part, t_camera_part)?;
    Some(block_values(&mask, sw, window, filled))
}

/// The window's sub-pixels that the part covers, with one sub-pixel of margin on each side
/// (for the shifted sums): the mask, its width, and the box of the cells set (see
/// [`Projected::fill`]).
fn sub_pixel_mask(
    camera: &PinholeCamera,
    window: &PixelWindow,
    part: PartMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<(Vec<u8>, usize, [i64; 4])> {
    let projected = Projected::of(camera, part.mesh, t_camera_part)?;
    let (sw, sh) = (
        window.width * SUPERSAMPLE + 2,
        window.height * SUPERSAMPLE + 2,
    );
    let mut mask = vec![0u8; sw * sh];
    let filled = projected.fill(part, &mut mask, sw, [window.u0, window.v0], SUPERSAMPLE);
    Some((mask, sw, filled))
}

/// The pixels of `camera`'s image whose centres `mesh` at `t_camera_part` covers, in the box
/// of its projected vertices (cut to the image): `(u0, v0, width, height, set)`, `set`
/// row-major. The same pixels as [`crate::vision::render::Renderer::render_silhouette`]
/// but for centres within about 1e-3 px of an edge. `None` when a vertex is behind the
/// camera or the part is not in the image.
pub(crate) fn silhouette(
    camera: &PinholeCamera,
    part: PartMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<(i64, i64, usize, usize, Vec<bool>)> {
    let projected = Projected::of(camera, part.mesh, t_camera_part)?;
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
    projected.fill(part, &mut mask, sw, [u0, v0], 1);
    let set = (0..h)
        .flat_map(|j| {
            mask[(j + 1) * sw + 1..(j + 1) * sw + 1 + w]
                .iter()
                .map(|&m| m != 0)
        })
        .collect();
    Some((u0, v0, w, h, set))
}

/// A part's mesh and the triangle across each of its triangles' edges
/// ([`TriMesh::edge_neighbours`]), to fill its image from its outline.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PartMesh<'a> {
    pub mesh: &'a TriMesh,
    pub neighbours: &'a [[u32; 3]],
}

/// A mesh's vertices in pixels.
struct Projected {
    px: Vec<Point2<f64>>,
}

impl Projected {
    fn of(
        camera: &PinholeCamera,
        mesh: &TriMesh,
        t_camera_part: &Isometry3<f64>,
    ) -> Option<Projected> {
        let mut px = Vec::with_capacity(mesh.vertices.len());
        for v in &mesh.vertices {
            let q = camera.project(&(t_camera_part * v))?;
            if !(q.x.is_finite() && q.y.is_finite()) {
                return None;
            }
            px.push(q);
        }
        Some(Projected { px })
    }

    /// Fills the image of the front faces into `mask` (`sw` wide, one cell of margin
    /// around), whose cell `(U, V)` is the sub-pixel `[U, U + 1) / f` from pixel `origin`; a
    /// box holding the cells set, `[u_lo, u_hi, v_lo, v_hi]` (empty when `u_lo > u_hi`).
    ///
    /// The front faces are those whose images keep the orientation a face towards the
    /// camera has (clockwise on the image, whose `v` points down); all of them turn the same
    /// way, so a point of the image lies in one of them exactly when their edges wind
    /// around it. An edge between two front faces is crossed once each way and adds
    /// nothing: only the others (the outline, and the folds where a front face meets a back
    /// one) are scanned, a few per row instead of every triangle's two.
    fn fill(
        &self,
        part: PartMesh,
        mask: &mut [u8],
        sw: usize,
        origin: [i64; 2],
        f: usize,
    ) -> [i64; 4] {
        let sh = mask.len() / sw;
        let scale = f as f64;
        // sub-pixel (U, V) has its centre at U + 0.5
        let sub: Vec<Point2<f64>> = self
            .px
            .iter()
            .map(|p| {
                Point2::new(
                    (p.x - origin[0] as f64) * scale,
                    (p.y - origin[1] as f64) * scale,
                )
            })
            .collect();
        let triangles = &part.mesh.triangles;
        let corners = |t: &[u32; 3]| -> Option<[Point2<f64>; 3]> {
            Some([
                *sub.get(t[0] as usize)?,
                *sub.get(t[1] as usize)?,
                *sub.get(t[2] as usize)?,
            ])
        };
        let front: Vec<bool> = triangles
            .iter()
            .map(|t| corners(t).is_some_and(|[a, b, c]| (b - a).perp(&(c - a)) < 0.0))
            .collect();
        let mut edges = Vec::new();
        for (i, t) in triangles.iter().enumerate() {
            let (true, Some(p)) = (front[i], corners(t)) else {
                continue;
            };
            let across = part.neighbours.get(i).copied().unwrap_or([NO_NEIGHBOUR; 3]);
            for k in 0..3 {
                if !front.get(across[k] as usize).copied().unwrap_or(false) {
                    edges.push((p[k], p[(k + 1) % 3]));
                }
            }
        }
        let crossings = RowCrossings::of(&edges, sh);
        let mut filled = [i64::MAX, i64::MIN, i64::MAX, i64::MIN];
        for (r, row) in crossings.rows() {
            let row_v = r as i64 - 1;
            let mut winding = 0;
            for pair in row.windows(2) {
                winding += pair[0].1;
                if winding == 0 {
                    continue;
                }
                // the cells whose centres lie in [x_i, x_i+1)
                let c0 = ceil_i(pair[0].0 - 0.5).max(-1);
                let c1 = (ceil_i(pair[1].0 - 0.5) - 1).min(sw as i64 - 2);
                if c0 > c1 {
                    continue;
                }
                mask[r * sw + (c0 + 1) as usize..=r * sw + (c1 + 1) as usize].fill(1);
                filled = [
                    filled[0].min(c0),
                    filled[1].max(c1),
                    filled[2].min(row_v),
                    filled[3].max(row_v),
                ];
            }
        }
        filled
    }
}

/// Where the edges cross each cell row's centre line, sorted along the row: `(x, +1)` for
/// an edge running down the image (`v` growing), `(x, -1)` for one running up.
struct RowCrossings {
    /// Row `r` (cell row `V = r - 1`) holds `at[start[r]..start[r + 1]]`.
    start: Vec<usize>,
    at: Vec<(f64, i32)>,
}

impl RowCrossings {
    /// The crossings of `edges` (in cells) with the centre lines of the `sh` rows of a
    /// mask with one row of margin. An edge crosses the rows whose centres lie in `[top,
    /// bottom)`, so that where two edges meet the row is crossed once.
    fn of(edges: &[(Point2<f64>, Point2<f64>)], sh: usize) -> RowCrossings {
        // cell rows V in [first, last] of each edge, cut to the mask's
        let rows = |(p, q): &(Point2<f64>, Point2<f64>)| {
            let (top, bottom) = if p.y < q.y { (p.y, q.y) } else { (q.y, p.y) };
            let first = ceil_i(top - 0.5).max(-1);
            let last = (ceil_i(bottom - 0.5) - 1).min(sh as i64 - 2);
            (first, last)
        };
        let mut start = vec![0usize; sh + 1];
        for e in edges {
            let (first, last) = rows(e);
            for r in first..=last {
                start[(r + 1) as usize + 1] += 1;
            }
        }
        for r in 1..=sh {
            start[r] += start[r - 1];
        }
        let mut at = vec![(0.0, 0); start[sh]];
        let mut next = start.clone();
        for e @ (p, q) in edges {
            let (first, last) = rows(e);
            let slope = (q.x - p.x) / (q.y - p.y);
            let w = if q.y > p.y { 1 } else { -1 };
            for v in first..=last {
                let r = (v + 1) as usize;
                at[next[r]] = (p.x + (v as f64 + 0.5 - p.y) * slope, w);
                next[r] += 1;
            }
        }
        for r in 0..sh {
            at[start[r]..start[r + 1]].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        }
        RowCrossings { start, at }
    }

    /// The rows with crossings: `(r, crossings)`.
    fn rows(&self) -> impl Iterator<Item = (usize, &[(f64, i32)])> {
        (0..self.start.len() - 1)
            .map(|r| (r, &self.at[self.start[r]..self.start[r + 1]]))
            .filter(|(_, row)| !row.is_empty())
    }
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

/// The coverage of each window pixel from the sub-pixel mask (one cell of margin around).
fn block_values(mask: &[u8], sw: usize, window: &PixelWindow, filled: [i64; 4]) -> Vec<f32> {
    let f = SUPERSAMPLE;
    let (w, h) = (window.width, window.height);
    let mut value = vec![0f32; w * h];
    if filled[0] > filled[1] || w == 0 || h == 0 {
        return value;
    }
    let px = |sub: i64, len: usize| (sub.div_euclid(f as i64)).clamp(0, len as i64 - 1) as usize;
    let (i0, i1) = (px(filled[0], w), px(filled[1], w));
    let (j0, j1) = (px(filled[2], h), px(filled[3], h));
    let unit = 1.0 / (f * f) as f32;
    let mut sums = vec![0u16; w];
    for j in j0..=j1 {
        sums[i0..=i1].fill(0);
        // sub-pixel rows j f .. j f + f at indices + 1, columns likewise
        for sv in j * f + 1..j * f + f + 1 {
            let row = &mask[sv * sw + 1..sv * sw + 1 + w * f];
            for i in i0..=i1 {
                sums[i] += row[i * f..i * f + f]
                    .iter()
                    .map(|&x| u16::from(x))
                    .sum::<u16>();
            }
        }
        for i in i0..=i1 {
            value[j * w + i] = f32::from(sums[i]) * unit;
        }
    }
    value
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

    fn coverage_of(
        cam: &PinholeCamera,
        win: &PixelWindow,
        mesh: &TriMesh,
        t: &Isometry3<f64>,
    ) -> Coverage {
        let neighbours = mesh.edge_neighbours();
        coverage(
            cam,
            win,
            PartMesh {
                mesh,
                neighbours: &neighbours,
            },
            t,
        )
        .unwrap()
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
        let c = coverage_of(&camera(), &win, &plate(0.0103), &pose([100.0, 100.0]));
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
    fn the_coverage_alone_is_the_coverage_with_derivatives() {
        let win = PixelWindow {
            u0: 83,
            v0: 81,
            width: 37,
            height: 29,
        };
        let mesh = plate(0.0203);
        let neighbours = mesh.edge_neighbours();
        let part = PartMesh {
            mesh: &mesh,
            neighbours: &neighbours,
        };
        let t = pose([100.3, 99.6]);
        let full = coverage(&camera(), &win, part, &t).unwrap();
        let value = coverage_value(&camera(), &win, part, &t).unwrap();
        assert!(full.value.iter().any(|&c| c > 0.0 && c < 1.0));
        assert_eq!(value, full.value);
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
        let c = coverage_of(&camera(), &win, &plate(0.0203), &pose([100.1, 99.8]));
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

    /// How many sub-pixels of `win` the coverage and the ray caster (on a camera of
    /// `SUPERSAMPLE` times the resolution) disagree on, and how many pixels are partly
    /// covered (edge pixels) by the ray caster's count.
    fn disagreement(
        cam: &PinholeCamera,
        win: &PixelWindow,
        mesh: &TriMesh,
        t: &Isometry3<f64>,
    ) -> (f32, f32) {
        let fine = crate::sim::optics::supersampled(cam, SUPERSAMPLE as u32);
        let hits = crate::vision::render::Renderer::new(&fine)
            .render_silhouette(mesh, t)
            .unwrap();
        let c = coverage_of(cam, win, mesh, t);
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
        (differ, edge)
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
        let win = PixelWindow {
            u0: 150,
            v0: 20,
            width: 50,
            height: 50,
        };
        let (differ, edge) = disagreement(&cam, &win, &plate(0.012), &t);
        // the part is in the window, and the two agree but for sub-pixels on an edge
        assert!(edge > 50.0, "{edge} edge pixels");
        assert!(
            differ <= 0.02 * edge,
            "{differ} sub-pixels differ, {edge} edge pixels"
        );
    }

    #[test]
    fn a_ring_terminal_with_its_hole_and_folds_is_the_ray_casters() {
        // the real part, tilted so that its barrel, its tongue's sides and its ring's hole
        // all show: outline edges, fold edges and an inner outline around the hole
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/parts/ring_terminal_m5_6mm2.stl");
        let mesh = crate::geometry::load_mesh(&path, 1e-3).unwrap();
        let cam = PinholeCamera {
            width_px: 400,
            height_px: 400,
            fx: 3000.0,
            fy: 3000.0,
            cx: 200.0,
            cy: 200.0,
            d: [-0.08, 0.05, 0.0004, -0.0003, 0.0],
            ..camera()
        };
        for (k, euler) in [(0.0, 0.0, 0.4), (0.5, 0.2, 1.3), (2.9, -0.6, -0.8)]
            .into_iter()
            .enumerate()
        {
            let t = Isometry3::from_parts(
                Translation3::new(0.002, -0.001, 0.3),
                UnitQuaternion::from_euler_angles(euler.0, euler.1, euler.2),
            );
            let win = PixelWindow {
                u0: 40,
                v0: 40,
                width: 320,
                height: 320,
            };
            let c = coverage_of(&cam, &win, &mesh, &t);
            let area: f32 = c.value.iter().sum();
            let (differ, edge) = disagreement(&cam, &win, &mesh, &t);
            assert!(area > 2000.0 && edge > 300.0, "pose {k}: {area} px, {edge}");
            assert!(
                differ <= 0.02 * edge,
                "pose {k}: {differ} sub-pixels differ, {edge} edge pixels"
            );
        }
    }
}
