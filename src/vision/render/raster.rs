//! Part triangles: clip to `z >= NEAR_M`, bound in pixels, test each candidate pixel's ray.
//!
//! Drawing is two steps, so that one part can be drawn alone into a small window exactly as
//! it is drawn into a whole frame: [`prepare`] turns a triangle into its edge functions and
//! the pixels that may see it ([`Candidates`]), then [`fill`] tests those of the candidates
//! that lie in a [`Target`]'s window. A window that holds every candidate of every triangle
//! therefore gets, pixel for pixel, what the whole frame gets.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{Background, LABEL_MARKER, NEAR_M, Renderer, TILE};
use crate::geometry::TriMesh;

/// Where triangles are drawn: an inclusive window `[u0, u1, v0, v1]` of the image, with its
/// own row-major labels and depths (`(u1 - u0 + 1) * (v1 - v0 + 1)` of each).
pub(super) struct Target<'a> {
    pub(super) labels: &'a mut [u16],
    pub(super) depth: &'a mut [f32],
    pub(super) win: [usize; 4],
    /// The background behind the parts (its depth hides parts behind walls); `None` for a
    /// part alone, where any hit in front of the camera counts.
    pub(super) bg: Option<&'a Background>,
}

/// The pixels whose rays may hit a triangle.
#[derive(Debug, Clone, Copy)]
pub(super) enum Candidates {
    /// An inclusive pixel box `[u0, u1, v0, v1]`, inside the image, and within it, per row,
    /// the pixels within `pad` of the polygon `poly` (the triangle's corners and edge
    /// midpoints through the distortion, in pixel coordinates): thin diagonal triangles (a
    /// barrel's facets seen at 45 degrees) have boxes tens of times their area.
    Rect {
        b: [usize; 4],
        poly: [[f64; 2]; 6],
        pad: f64,
    },
    /// Every 16x16 tile whose rays' bounds meet this box of the normalised plane
    /// (`xmin, xmax, ymin, ymax`): triangles far off-axis or huge in the image.
    Tiles([f32; 4]),
}

/// A triangle ready to be tested against rays `(x, y, 1)`.
pub(super) struct Tri {
    /// Edge functions: inside when `e[0] x + e[1] y + e[2] >= 0` for all three.
    e: [[f64; 3]; 3],
    /// The plane `n . p = nd`, for the depth along a ray.
    n: [f64; 3],
    nd: f64,
}

/// The part's vertices in the optical frame, or `None` when nothing can be drawn
/// (non-finite pose, empty mesh, wholly behind the camera).
pub(super) fn camera_vertices(
    mesh: &TriMesh,
    t_camera_part: &Isometry3<f64>,
) -> Option<Vec<Point3<f64>>> {
    let pose_ok = t_camera_part
        .translation
        .vector
        .iter()
        .all(|v| v.is_finite())
        && t_camera_part.rotation.coords.iter().all(|v| v.is_finite());
    if !pose_ok || mesh.triangles.is_empty() {
        return None;
    }
    let verts: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| t_camera_part * v).collect();
    verts.iter().any(|v| v.z > NEAR_M).then_some(verts)
}

/// Calls `f` with every drawable (clipped) triangle of the mesh and its candidate pixels.
pub(super) fn for_each_triangle(
    r: &Renderer,
    mesh: &TriMesh,
    verts: &[Point3<f64>],
    f: impl FnMut(Tri, Candidates),
) {
    for_each_facing_triangle(r, mesh, verts, false, f);
}

/// As [`for_each_triangle`]; with `one_side`, only the triangles whose winding faces the
/// camera. Every ray that meets a closed mesh crosses it once each way, so those alone give
/// the same silhouette whichever way the mesh is wound, for half the work.
pub(super) fn for_each_facing_triangle(
    r: &Renderer,
    mesh: &TriMesh,
    verts: &[Point3<f64>],
    one_side: bool,
    mut f: impl FnMut(Tri, Candidates),
) {
    let vertex = |i: u32| {
        verts
            .get(i as usize)
            .copied()
            .filter(|v| v.iter().all(|c| c.is_finite()))
    };
    for tri in &mesh.triangles {
        let (Some(a), Some(b), Some(c)) = (vertex(tri[0]), vertex(tri[1]), vertex(tri[2])) else {
            continue;
        };
        if one_side && (b - a).cross(&(c - a)).dot(&a.coords) > 0.0 {
            continue;
        }
        let p = [a, b, c];
        let (poly, n) = clip_near(&[p[0], p[1], p[2]]);
        for k in 1..n.saturating_sub(1) {
            if let Some((t, c)) = prepare(r, &poly[0], &poly[k], &poly[k + 1]) {
                f(t, c);
            }
        }
    }
}

/// Draws one part (mesh in the part frame, `t_camera_part` to the optical frame).
pub(super) fn draw_part(
    r: &Renderer,
    target: &mut Target,
    mesh: &TriMesh,
    t_camera_part: &Isometry3<f64>,
    label: u16,
) {
    let Some(verts) = camera_vertices(mesh, t_camera_part) else {
        return;
    };
    for_each_triangle(r, mesh, &verts, |t, c| fill(r, target, &t, &c, label));
}

/// Sutherland-Hodgman against the half-space `z >= NEAR_M`: up to 4 vertices.
fn clip_near(t: &[Point3<f64>; 3]) -> ([Point3<f64>; 4], usize) {
    let mut out = [Point3::origin(); 4];
    let mut n = 0;
    for i in 0..3 {
        let (a, b) = (t[i], t[(i + 1) % 3]);
        let (ina, inb) = (a.z >= NEAR_M, b.z >= NEAR_M);
        if ina {
            out[n] = a;
            n += 1;
        }
        if ina != inb {
            let s = (NEAR_M - a.z) / (b.z - a.z);
            let mut q = a + (b - a) * s;
            q.z = NEAR_M;
            out[n] = q;
            n += 1;
        }
    }
    (out, n)
}

/// One triangle with every vertex at `z >= NEAR_M`: its edge functions and candidate
/// pixels, or `None` if it covers no pixel's ray.
fn prepare(
    r: &Renderer,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
) -> Option<(Tri, Candidates)> {
    // the triangle's plane, for the depth along a ray (x, y, 1): t = nd / (n . (x, y, 1))
    let nrm: Vector3<f64> = (b - a).cross(&(c - a));
    let nd = nrm.dot(&a.coords);
    let q = [
        [a.x / a.z, a.y / a.z],
        [b.x / b.z, b.y / b.z],
        [c.x / c.z, c.y / c.z],
    ];
    let area2 =
        (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
    if area2.is_nan() || area2.abs() <= 1e-20 {
        return None; // seen edge-on (or degenerate): covers no ray
    }
    let s = area2.signum();
    // edge i from q[i] to q[i+1]: inside when s * cross(q[i+1] - q[i], p - q[i]) >= 0
    let mut e = [[0.0f64; 3]; 3];
    for i in 0..3 {
        let (p0, p1) = (q[i], q[(i + 1) % 3]);
        let (ex, ey) = (p1[0] - p0[0], p1[1] - p0[1]);
        // cross = ex * (y - p0y) - ey * (x - p0x) = -ey x + ex y + (ey p0x - ex p0y)
        e[i] = [-ey * s, ex * s, (ey * p0[0] - ex * p0[1]) * s];
    }
    let tri = Tri {
        e,
        n: [nrm.x, nrm.y, nrm.z],
        nd,
    };
    let (w, h) = (r.camera.width_px as usize, r.camera.height_px as usize);
    if q.iter().all(|p| p[0] * p[0] + p[1] * p[1] <= r.trusted_r2) {
        let ([u0, u1, v0, v1], poly, pad) = pixel_bounds(r, &q)?;
        let (u0, u1) = (u0.max(0.0) as usize, (u1.min(w as f64 - 1.0)) as usize);
        let (v0, v1) = (v0.max(0.0) as usize, (v1.min(h as f64 - 1.0)) as usize);
        let b = [u0, u1, v0, v1];
        Some((tri, Candidates::Rect { b, poly, pad }))
    } else {
        // far off-axis or huge in the image: search the tiles by their rays' bounds
        let xmin = q.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min) as f32;
        let xmax = q.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max) as f32;
        let ymin = q.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min) as f32;
        let ymax = q.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max) as f32;
        let f = &r.field;
        if f[1] < xmin || f[0] > xmax || f[3] < ymin || f[2] > ymax {
            return None; // wholly outside the field of view
        }
        Some((tri, Candidates::Tiles([xmin, xmax, ymin, ymax])))
    }
}

/// Calls `f` with each inclusive pixel box `[u0, u1, v0, v1]` of a triangle's candidates.
pub(super) fn candidate_boxes(r: &Renderer, c: &Candidates, mut f: impl FnMut([usize; 4])) {
    match *c {
        Candidates::Rect { b, .. } => f(b),
        Candidates::Tiles([xmin, xmax, ymin, ymax]) => {
            let (w, h) = (r.camera.width_px as usize, r.camera.height_px as usize);
            for (k, t) in r.tiles.iter().enumerate() {
                if t[1] < xmin || t[0] > xmax || t[3] < ymin || t[2] > ymax {
                    continue;
                }
                let (tu, tv) = ((k % r.tiles_x) * TILE, (k / r.tiles_x) * TILE);
                f([tu, (tu + TILE).min(w) - 1, tv, (tv + TILE).min(h) - 1]);
            }
        }
    }
}

/// Boxes narrower than this are scanned whole: a row's span costs more than it saves.
const SPAN_MIN_PX: usize = 24;

/// Tests the candidates of one triangle that lie inside the target's window.
pub(super) fn fill(r: &Renderer, target: &mut Target, t: &Tri, c: &Candidates, label: u16) {
    let [wu0, wu1, wv0, wv1] = target.win;
    if let Candidates::Rect { b, poly, pad } = c {
        let (u0, u1, v0, v1) = (b[0].max(wu0), b[1].min(wu1), b[2].max(wv0), b[3].min(wv1));
        if u0 > u1 || v0 > v1 {
            return;
        }
        if u1 - u0 < SPAN_MIN_PX {
            for v in v0..=v1 {
                shade_span(r, target, t, v, u0, u1, label);
            }
            return;
        }
        // per edge: start, direction, 1 / dy
        let edges = std::array::from_fn::<_, 6, _>(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % 6]);
            let dy = q[1] - p[1];
            (p, [q[0] - p[0], dy], if dy != 0.0 { 1.0 / dy } else { 0.0 })
        });
        for v in v0..=v1 {
            // the polygon's x-extent within the padded row, padded: pixels whose rays may hit
            let (y0, y1) = (v as f64 - pad, v as f64 + 1.0 + pad);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (p, d, inv) in &edges {
                let (ta, tb) = if *inv != 0.0 {
                    let (a, b) = ((y0 - p[1]) * inv, (y1 - p[1]) * inv);
                    (a.min(b).max(0.0), a.max(b).min(1.0))
                } else if p[1] >= y0 && p[1] <= y1 {
                    (0.0, 1.0)
                } else {
                    continue;
                };
                if ta <= tb {
                    let (xa, xb) = (p[0] + ta * d[0], p[0] + tb * d[0]);
                    lo = lo.min(xa.min(xb));
                    hi = hi.max(xa.max(xb));
                }
            }
            if lo > hi {
                continue;
            }
            let a = (lo - pad).floor().max(u0 as f64) as usize;
            let z = (hi + pad).floor().min(u1 as f64);
            if z >= a as f64 {
                shade_span(r, target, t, v, a, z as usize, label);
            }
        }
        return;
    }
    candidate_boxes(r, c, |[u0, u1, v0, v1]| {
        let (u0, u1, v0, v1) = (u0.max(wu0), u1.min(wu1), v0.max(wv0), v1.min(wv1));
        if u0 > u1 || v0 > v1 {
            return;
        }
        for v in v0..=v1 {
            shade_span(r, target, t, v, u0, u1, label);
        }
    });
}

/// Pixels `u0..=u1` of row `v` (all inside the target's window).
#[inline]
fn shade_span(
    r: &Renderer,
    target: &mut Target,
    t: &Tri,
    v: usize,
    u0: usize,
    u1: usize,
    label: u16,
) {
    let w = r.camera.width_px as usize;
    let [wu0, wu1, wv0, _] = target.win;
    let local = (v - wv0) * (wu1 - wu0 + 1) + u0 - wu0;
    let lut = &r.lut[v * w + u0..=v * w + u1];
    let [e0, e1, e2] = t.e;
    for (i, &[x, y]) in lut.iter().enumerate() {
        let (x, y) = (f64::from(x), f64::from(y));
        // `&`, not `&&`: three compares and one branch (most tested pixels are outside)
        let inside = (e0[0] * x + e0[1] * y + e0[2] >= 0.0)
            & (e1[0] * x + e1[1] * y + e1[2] >= 0.0)
            & (e2[0] * x + e2[1] * y + e2[2] >= 0.0);
        if inside {
            let k = local + i;
            let z = t.nd / (t.n[0] * x + t.n[1] * y + t.n[2]);
            let seen = target.labels[k];
            let nearer = if (1..LABEL_MARKER).contains(&seen) {
                z < f64::from(target.depth[k])
            } else {
                match target.bg {
                    Some(bg) => z < bg.depth(seen, x, y),
                    None => true,
                }
            };
            if z > 0.0 && nearer {
                target.depth[k] = z as f32;
                target.labels[k] = label;
            }
        }
    }
}

/// Inclusive pixel index bounds `[u0, u1, v0, v1]` (unclamped) of a triangle given in the
/// normalised plane, from its corners and edge midpoints through the distortion, padded by
/// one pixel plus twice the largest bulge of an edge's image off its chord; with those six
/// points (corner, midpoint, corner...) and the pad.
fn pixel_bounds(r: &Renderer, q: &[[f64; 2]; 3]) -> Option<([f64; 4], [[f64; 2]; 6], f64)> {
    let cam = &r.camera;
    let px = |x: f64, y: f64| {
        let (xd, yd) = cam.distort(x, y);
        [cam.fx * xd + cam.skew * yd + cam.cx, cam.fy * yd + cam.cy]
    };
    let corners = [
        px(q[0][0], q[0][1]),
        px(q[1][0], q[1][1]),
        px(q[2][0], q[2][1]),
    ];
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut bulge = 0.0f64;
    let mut poly = [[0.0; 2]; 6];
    for i in 0..3 {
        let j = (i + 1) % 3;
        let m = px(0.5 * (q[i][0] + q[j][0]), 0.5 * (q[i][1] + q[j][1]));
        poly[2 * i] = corners[i];
        poly[2 * i + 1] = m;
        let chord = [
            0.5 * (corners[i][0] + corners[j][0]),
            0.5 * (corners[i][1] + corners[j][1]),
        ];
        bulge = bulge
            .max((m[0] - chord[0]).abs())
            .max((m[1] - chord[1]).abs());
        for p in [corners[i], m] {
            b = [
                b[0].min(p[0]),
                b[1].max(p[0]),
                b[2].min(p[1]),
                b[3].max(p[1]),
            ];
        }
    }
    let pad = 1.0 + 2.0 * bulge;
    let out = [
        (b[0] - pad).floor(),
        (b[1] + pad).floor(),
        (b[2] - pad).floor(),
        (b[3] + pad).floor(),
    ];
    let (w, h) = (f64::from(cam.width_px), f64::from(cam.height_px));
    let ok = out.iter().all(|v| v.is_finite())
        && out[1] >= 0.0
        && out[0] < w
        && out[3] >= 0.0
        && out[2] < h;
    ok.then_some((out, poly, pad))
}
