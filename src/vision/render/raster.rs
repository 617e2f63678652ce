//! Part triangles: clip to `z >= NEAR_M`, bound in pixels, test each candidate pixel's ray.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{Background, LABEL_MARKER, LabelImage, NEAR_M, Renderer, TILE};
use crate::geometry::TriMesh;

/// Draws one part (mesh in the part frame, `t_camera_part` to the optical frame).
pub(super) fn draw_part(
    r: &Renderer,
    bg: &Background,
    img: &mut LabelImage,
    mesh: &TriMesh,
    t_camera_part: &Isometry3<f64>,
    label: u16,
) {
    let pose_ok = t_camera_part
        .translation
        .vector
        .iter()
        .all(|v| v.is_finite())
        && t_camera_part.rotation.coords.iter().all(|v| v.is_finite());
    if !pose_ok || mesh.triangles.is_empty() {
        return;
    }
    let verts: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| t_camera_part * v).collect();
    if !verts.iter().any(|v| v.z > NEAR_M) {
        return; // wholly behind the camera (or NaN)
    }
    for tri in &mesh.triangles {
        let Some(p) = tri
            .iter()
            .map(|&i| {
                verts
                    .get(i as usize)
                    .copied()
                    .filter(|v| v.iter().all(|c| c.is_finite()))
            })
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let (poly, n) = clip_near(&[p[0], p[1], p[2]]);
        for k in 1..n.saturating_sub(1) {
            draw_triangle(r, bg, img, &poly[0], &poly[k], &poly[k + 1], label);
        }
    }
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

/// One triangle with every vertex at `z >= NEAR_M`.
fn draw_triangle(
    r: &Renderer,
    bg: &Background,
    img: &mut LabelImage,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
    label: u16,
) {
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
        return; // seen edge-on (or degenerate): covers no ray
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
        let Some([u0, u1, v0, v1]) = pixel_bounds(r, &q) else {
            return;
        };
        let (u0, u1) = (u0.max(0.0) as usize, (u1.min(w as f64 - 1.0)) as usize);
        let (v0, v1) = (v0.max(0.0) as usize, (v1.min(h as f64 - 1.0)) as usize);
        for v in v0..=v1 {
            shade_span(r, bg, img, &tri, v * w + u0, v * w + u1, label);
        }
    } else {
        // far off-axis or huge in the image: search the tiles by their rays' bounds
        let xmin = q.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min) as f32;
        let xmax = q.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max) as f32;
        let ymin = q.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min) as f32;
        let ymax = q.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max) as f32;
        let f = &r.field;
        if f[1] < xmin || f[0] > xmax || f[3] < ymin || f[2] > ymax {
            return; // wholly outside the field of view
        }
        for (k, t) in r.tiles.iter().enumerate() {
            if t[1] < xmin || t[0] > xmax || t[3] < ymin || t[2] > ymax {
                continue;
            }
            let (tu, tv) = ((k % r.tiles_x) * TILE, (k / r.tiles_x) * TILE);
            let u1 = (tu + TILE).min(w) - 1;
            for v in tv..(tv + TILE).min(h) {
                shade_span(r, bg, img, &tri, v * w + tu, v * w + u1, label);
            }
        }
    }
}

struct Tri {
    e: [[f64; 3]; 3],
    n: [f64; 3],
    nd: f64,
}

/// Pixels `k0..=k1` of one row.
#[inline]
fn shade_span(
    r: &Renderer,
    bg: &Background,
    img: &mut LabelImage,
    t: &Tri,
    k0: usize,
    k1: usize,
    label: u16,
) {
    for k in k0..=k1 {
        let [x, y] = r.lut[k];
        let (x, y) = (f64::from(x), f64::from(y));
        let inside = t.e.iter().all(|e| e[0] * x + e[1] * y + e[2] >= 0.0);
        if inside {
            let z = t.nd / (t.n[0] * x + t.n[1] * y + t.n[2]);
            let seen = img.labels[k];
            let nearer = if (1..LABEL_MARKER).contains(&seen) {
                z < f64::from(img.depth[k])
            } else {
                z < bg.depth(seen, x, y)
            };
            if z > 0.0 && nearer {
                img.depth[k] = z as f32;
                img.labels[k] = label;
            }
        }
    }
}

/// Inclusive pixel index bounds `[u0, u1, v0, v1]` (unclamped) of a triangle given in the
/// normalised plane, from its corners and edge midpoints through the distortion, padded by
/// one pixel plus twice the largest bulge of an edge's image off its chord.
fn pixel_bounds(r: &Renderer, q: &[[f64; 2]; 3]) -> Option<[f64; 4]> {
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
    for i in 0..3 {
        let j = (i + 1) % 3;
        let m = px(0.5 * (q[i][0] + q[j][0]), 0.5 * (q[i][1] + q[j][1]));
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
    ok.then_some(out)
}
