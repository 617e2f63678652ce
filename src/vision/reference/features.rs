//! Localisation features of each stable pose, measured from the geometry (paper 6.1: "well
//! distinguishable (groups of) geometrical elements, e.g., holes or edges ... for each
//! [stable pose]"): the through-holes the camera sees from above, and the principal axis of
//! the silhouette.
//!
//! Both come from an orthographic top view of the posed mesh, rasterised at a fine pixel
//! (`feature_resolution_mm`) with the height of the top surface kept per pixel. A hole is a
//! region of background that is not connected to the outside (4-connected, so a diagonal gap
//! between two covered pixels does not open a hole to the outside): the table seen through
//! the part. What the camera measures of a hole is its opening at the rim it sees, so the
//! hole's height is the mean top height of the covered pixels around it. An orthographic
//! view is the camera's view up to perspective (0.5 m away, a 6 mm tall part is seen from
//! within 20 degrees of vertical), which the localiser corrects with the known height.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::ReferenceError;
use crate::geometry::TriMesh;

/// The most pixels of a top view (64 M, 256 MB of heights): a finer resolution for the part's
/// size is refused rather than exhausting memory.
const MAX_TOP_VIEW_PX: usize = 1 << 26;
/// Holes smaller than this many pixels are rasterisation noise, not features.
const MIN_HOLE_PX: usize = 16;
/// The sign of the axis is taken from a rule only when that rule's quantity is clearly off
/// zero: the hole's offset along the axis beyond this fraction of the silhouette's RMS
/// extent along it, or the skewness beyond this.
const SIGN_THRESHOLD: f64 = 0.05;

/// A through-hole seen from above.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HoleFeature {
    /// Centre of the opening at the rim the camera sees, part frame, metres.
    pub centre_part_m: [f64; 3],
    /// The same centre in the table frame with the part at position 0, yaw 0 (`x, y`).
    pub centre_table_m: [f64; 2],
    /// Height of that rim above the table.
    pub height_m: f64,
    /// Radius of the circle of the opening's area.
    pub radius_m: f64,
    /// Smallest over largest distance from the centre to the opening's edge: near 1 for a
    /// round hole, lower for a slot.
    pub roundness: f64,
}

/// How the direction of the principal axis was chosen (its line is always well defined when
/// the silhouette is elongated; its sign needs a rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AxisSign {
    /// Pointing from the centroid towards the largest hole.
    TowardsHole,
    /// Pointing to where the silhouette's third central moment along it is positive (its
    /// longer tail).
    ThirdMoment,
    /// Neither is clearly off zero (a symmetric silhouette): x of the table frame >= 0.
    Ambiguous,
}

/// The principal axis of the silhouette from above (largest second moment of area).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisFeature {
    /// Centroid of the silhouette, table frame with the part at position 0, yaw 0.
    pub centroid_table_m: [f64; 2],
    /// The axis, table frame (unit, horizontal).
    pub direction_table: [f64; 2],
    /// The axis in the part frame (unit).
    pub direction_part: [f64; 3],
    /// sqrt(major / minor second moment): 1 for a disc or a square, where the axis means
    /// nothing; a box's side ratio.
    pub elongation: f64,
    pub sign: AxisSign,
}

/// The features of one stable pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseFeatures {
    /// Area of the silhouette from above.
    pub area_m2: f64,
    /// Mean top height of the silhouette's outer edge.
    pub outline_height_m: f64,
    /// Through-holes, largest first.
    pub holes: Vec<HoleFeature>,
    pub axis: AxisFeature,
}

/// The top view: pixel `(i, j)` has its centre at `(x0 + (i + 0.5) res, y0 + (j + 0.5) res)`;
/// `top` is the highest surface there, NaN where the table is seen.
struct TopView {
    x0: f64,
    y0: f64,
    res: f64,
    nx: usize,
    ny: usize,
    top: Vec<f32>,
}

impl TopView {
    fn centre(&self, k: usize) -> [f64; 2] {
        [
            self.x0 + ((k % self.nx) as f64 + 0.5) * self.res,
            self.y0 + ((k / self.nx) as f64 + 0.5) * self.res,
        ]
    }

    /// The 4-neighbours of pixel `k` inside the view.
    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> + use<> {
        let (i, j, nx, ny) = (k % self.nx, k / self.nx, self.nx, self.ny);
        [
            (i > 0).then(|| k - 1),
            (i + 1 < nx).then(|| k + 1),
            (j > 0).then(|| k - nx),
            (j + 1 < ny).then(|| k + nx),
        ]
        .into_iter()
        .flatten()
    }
}

/// The features of `mesh` (part frame, metres) resting as `t_table_part`, measured in a top
/// view of `resolution_m` pixels.
///
/// # Errors
/// [`ReferenceError::Input`] for a non-finite pose or resolution, an empty mesh, or a view
/// that would exceed [`MAX_TOP_VIEW_PX`].
pub fn pose_features(
    mesh: &TriMesh,
    t_table_part: &Isometry3<f64>,
    resolution_m: f64,
) -> Result<PoseFeatures, ReferenceError> {
    let view = top_view(mesh, t_table_part, resolution_m)?;
    let n = view.top.len();
    // the outside: background reached from the border
    let mut region = vec![0u32; n]; // 0 unvisited background, 1 outside, 2.. holes; MAX part
    const PART: u32 = u32::MAX;
    for (k, t) in view.top.iter().enumerate() {
        if !t.is_nan() {
            region[k] = PART;
        }
    }
    let border: Vec<usize> = (0..n)
        .filter(|&k| {
            let (i, j) = (k % view.nx, k / view.nx);
            i == 0 || j == 0 || i + 1 == view.nx || j + 1 == view.ny
        })
        .collect();
    flood(&view, &mut region, &border, 1);
    let mut holes = Vec::new();
    let mut next = 2;
    for k in 0..n {
        if region[k] == 0 {
            let pixels = flood(&view, &mut region, &[k], next);
            next += 1;
            if pixels.len() >= MIN_HOLE_PX {
                holes.push(hole_feature(&view, &region, &pixels, t_table_part));
            }
        }
    }
    holes.sort_by(|a, b| b.radius_m.total_cmp(&a.radius_m));
    let mut outline = (0.0, 0usize);
    for k in 0..n {
        if region[k] == PART && view.neighbours(k).any(|q| region[q] == 1) {
            outline.0 += f64::from(view.top[k]);
            outline.1 += 1;
        }
    }
    let axis = principal_axis(&view, &region, PART, holes.first(), t_table_part);
    let covered = region.iter().filter(|&&r| r == PART).count();
    Ok(PoseFeatures {
        area_m2: covered as f64 * view.res * view.res,
        outline_height_m: outline.0 / outline.1.max(1) as f64,
        holes,
        axis,
    })
}

/// Rasterises the posed mesh from above, keeping the highest surface per pixel.
fn top_view(
    mesh: &TriMesh,
    t_table_part: &Isometry3<f64>,
    res: f64,
) -> Result<TopView, ReferenceError> {
    if !(res.is_finite() && res > 0.0) {
        return Err(ReferenceError::Input(format!(
            "feature resolution {res} m must be finite and > 0"
        )));
    }
    let verts: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| t_table_part * v).collect();
    if mesh.triangles.is_empty() || verts.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(ReferenceError::Input(
            "the part mesh is empty or its posed vertices are not finite".into(),
        ));
    }
    let lo = verts
        .iter()
        .fold([f64::INFINITY; 2], |a, v| [a[0].min(v.x), a[1].min(v.y)]);
    let hi = verts.iter().fold([f64::NEG_INFINITY; 2], |a, v| {
        [a[0].max(v.x), a[1].max(v.y)]
    });
    // two pixels of table all round, so the outside is connected along the border
    let (x0, y0) = (lo[0] - 2.0 * res, lo[1] - 2.0 * res);
    let nx = ((hi[0] - lo[0]) / res).ceil() + 5.0;
    let ny = ((hi[1] - lo[1]) / res).ceil() + 5.0;
    if nx * ny > MAX_TOP_VIEW_PX as f64 {
        return Err(ReferenceError::Input(format!(
            "a {:.0} x {:.0} pixel top view at {:.4} mm is too fine for this part",
            nx,
            ny,
            res * 1e3
        )));
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let mut top = vec![f32::NAN; nx * ny];
    for tri in &mesh.triangles {
        let Some(p) = tri
            .iter()
            .map(|&i| verts.get(i as usize).copied())
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        // pixel units: pixel (i, j)'s centre is at (i, j)
        let q: Vec<[f64; 3]> = p
            .iter()
            .map(|v| [(v.x - x0) / res - 0.5, (v.y - y0) / res - 0.5, v.z])
            .collect();
        fill_triangle(&mut top, nx, ny, [q[0], q[1], q[2]]);
    }
    Ok(TopView {
        x0,
        y0,
        res,
        nx,
        ny,
        top,
    })
}

/// Keeps the highest z of the triangle at every pixel centre it covers (edges inclusive, so
/// triangles sharing an edge leave no crack).
fn fill_triangle(top: &mut [f32], nx: usize, ny: usize, q: [[f64; 3]; 3]) {
    let area2 =
        (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
    if area2.abs() < 1e-12 {
        return; // vertical: seen edge-on from above
    }
    let s = area2.signum();
    // edge i (opposite vertex i+2): s * cross(q[i+1] - q[i], p - q[i]) >= 0 inside
    let e: Vec<[f64; 3]> = (0..3)
        .map(|i| {
            let (a, b) = (q[i], q[(i + 1) % 3]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            [-ey * s, ex * s, (ey * a[0] - ex * a[1]) * s]
        })
        .collect();
    let ymin = q
        .iter()
        .map(|v| v[1])
        .fold(f64::INFINITY, f64::min)
        .ceil()
        .max(0.0);
    let ymax = q
        .iter()
        .map(|v| v[1])
        .fold(f64::NEG_INFINITY, f64::max)
        .floor()
        .min(ny as f64 - 1.0);
    let xmin = q
        .iter()
        .map(|v| v[0])
        .fold(f64::INFINITY, f64::min)
        .ceil()
        .max(0.0);
    let xmax = q
        .iter()
        .map(|v| v[0])
        .fold(f64::NEG_INFINITY, f64::max)
        .floor()
        .min(nx as f64 - 1.0);
    if ymin > ymax || xmin > xmax {
        return;
    }
    for j in ymin as usize..=ymax as usize {
        let y = j as f64;
        // the row's span from the edge functions, widened by a pixel and then tested exactly
        let (mut lo, mut hi) = (xmin, xmax);
        for ei in &e {
            let c = ei[1] * y + ei[2];
            if ei[0] > 0.0 {
                lo = lo.max((-c / ei[0]).floor() - 1.0);
            } else if ei[0] < 0.0 {
                hi = hi.min((-c / ei[0]).ceil() + 1.0);
            } else if c < 0.0 {
                lo = f64::INFINITY;
            }
        }
        let (lo, hi) = (lo.max(xmin), hi.min(xmax));
        if lo > hi {
            continue;
        }
        for i in lo as usize..=hi as usize {
            let x = i as f64;
            let w: Vec<f64> = e.iter().map(|ei| ei[0] * x + ei[1] * y + ei[2]).collect();
            if w.iter().all(|&v| v >= 0.0) {
                // w[i] is twice the area opposite vertex (i + 2) % 3
                let total = (w[0] + w[1] + w[2]).max(f64::MIN_POSITIVE);
                let z = (w[1] * q[0][2] + w[2] * q[1][2] + w[0] * q[2][2]) / total;
                let t = &mut top[j * nx + i];
                if t.is_nan() || z as f32 > *t {
                    *t = z as f32;
                }
            }
        }
    }
}

/// Marks the background connected (4-neighbours) to `seeds` as `id`; returns its pixels.
fn flood(view: &TopView, region: &mut [u32], seeds: &[usize], id: u32) -> Vec<usize> {
    let mut stack: Vec<usize> = seeds.iter().copied().filter(|&k| region[k] == 0).collect();
    for &k in &stack {
        region[k] = id;
    }
    let mut out = Vec::new();
    while let Some(k) = stack.pop() {
        out.push(k);
        for q in view.neighbours(k) {
            if region[q] == 0 {
                region[q] = id;
                stack.push(q);
            }
        }
    }
    out
}

fn hole_feature(
    view: &TopView,
    region: &[u32],
    pixels: &[usize],
    t_table_part: &Isometry3<f64>,
) -> HoleFeature {
    let n = pixels.len() as f64;
    let c = pixels.iter().fold([0.0; 2], |a, &k| {
        let p = view.centre(k);
        [a[0] + p[0] / n, a[1] + p[1] / n]
    });
    let id = region[pixels[0]];
    // the rim: covered pixels next to the hole; the edge: hole pixels next to the part
    let (mut rim, mut rim_n) = (0.0, 0usize);
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    for &k in pixels {
        let mut edge = false;
        for q in view.neighbours(k) {
            if region[q] != id {
                edge = true;
                rim += f64::from(view.top[q]);
                rim_n += 1;
            }
        }
        if edge {
            let p = view.centre(k);
            // half a pixel: the edge lies between the hole pixel and the covered one
            let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() + 0.5 * view.res;
            rmin = rmin.min(d);
            rmax = rmax.max(d);
        }
    }
    let height = rim / rim_n.max(1) as f64;
    let centre_part = t_table_part.inverse() * Point3::new(c[0], c[1], height);
    HoleFeature {
        centre_part_m: [centre_part.x, centre_part.y, centre_part.z],
        centre_table_m: c,
        height_m: height,
        radius_m: (n * view.res * view.res / std::f64::consts::PI).sqrt(),
        roundness: if rmax > 0.0 { rmin / rmax } else { 0.0 },
    }
}

/// Second moments of the covered pixels: the major axis, signed by [`AxisSign`]'s rules.
fn principal_axis(
    view: &TopView,
    region: &[u32],
    part: u32,
    hole: Option<&HoleFeature>,
    t_table_part: &Isometry3<f64>,
) -> AxisFeature {
    let pts: Vec<[f64; 2]> = (0..region.len())
        .filter(|&k| region[k] == part)
        .map(|k| view.centre(k))
        .collect();
    let n = pts.len().max(1) as f64;
    let c = pts
        .iter()
        .fold([0.0; 2], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in &pts {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx / n;
        syy += dy * dy / n;
        sxy += dx * dy / n;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let mean = 0.5 * (sxx + syy);
    let root = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    let (l1, l2) = (mean + root, (mean - root).max(0.0));
    let mut d = [theta.cos(), theta.sin()];
    let along = |p: &[f64; 2], d: &[f64; 2]| (p[0] - c[0]) * d[0] + (p[1] - c[1]) * d[1];
    let spread = l1.sqrt().max(f64::MIN_POSITIVE);
    let skew = pts.iter().map(|p| along(p, &d).powi(3)).sum::<f64>() / n / spread.powi(3);
    let towards = hole.map(|h| along(&h.centre_table_m, &d) / spread);
    let sign = match towards {
        Some(t) if t.abs() > SIGN_THRESHOLD => {
            if t < 0.0 {
                d = [-d[0], -d[1]];
            }
            AxisSign::TowardsHole
        }
        _ if skew.abs() > SIGN_THRESHOLD => {
            if skew < 0.0 {
                d = [-d[0], -d[1]];
            }
            AxisSign::ThirdMoment
        }
        _ => {
            if d[0] < 0.0 || (d[0] == 0.0 && d[1] < 0.0) {
                d = [-d[0], -d[1]];
            }
            AxisSign::Ambiguous
        }
    };
    let dp = t_table_part.inverse() * Vector3::new(d[0], d[1], 0.0);
    AxisFeature {
        centroid_table_m: c,
        direction_table: d,
        direction_part: [dp.x, dp.y, dp.z],
        elongation: if l2 > 0.0 {
            (l1 / l2).sqrt()
        } else {
            f64::INFINITY
        },
        sign,
    }
}
