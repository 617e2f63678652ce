//! The grid of reference entries (positions on the table and yaws), and the lookup of the
//! entries a blob may be (paper 6.1: "based on [bounding box and centre], the reference
//! database is filtered to reduce the number of comparisons").

use serde::{Deserialize, Serialize};

use super::{ReferenceEntry, ReferenceError};
use crate::config::schema::ReferenceDbSpec;
use crate::config::validate::{MAX_REFERENCE_ENTRIES_PER_POSE, reference_grid_counts};

/// Positions (table frame, metres, centred on the table) and yaws (radians, from 0, a whole
/// number of steps per turn) of the entries of every stable pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub xs_m: Vec<f64>,
    pub ys_m: Vec<f64>,
    pub yaws_rad: Vec<f64>,
}

impl Grid {
    /// The grid of `spec` on a table of `inner_size_mm`.
    ///
    /// # Errors
    /// [`ReferenceError::Grid`] when the values make no grid or more than
    /// [`MAX_REFERENCE_ENTRIES_PER_POSE`] entries per pose.
    pub fn new(spec: &ReferenceDbSpec, inner_size_mm: [f64; 2]) -> Result<Grid, ReferenceError> {
        let [nx, ny, nyaw] = reference_grid_counts(spec, inner_size_mm).ok_or_else(|| {
            ReferenceError::Grid(format!(
                "position_step_mm {}, yaw_step_deg {}, wall_margin_mm {} make no grid on a \
                 {inner_size_mm:?} mm table",
                spec.position_step_mm, spec.yaw_step_deg, spec.wall_margin_mm
            ))
        })?;
        if nx * ny * nyaw > MAX_REFERENCE_ENTRIES_PER_POSE {
            return Err(ReferenceError::Grid(format!(
                "{nx} x {ny} x {nyaw} entries per pose, more than \
                 {MAX_REFERENCE_ENTRIES_PER_POSE}"
            )));
        }
        let step = spec.position_step_mm * 1e-3;
        let centred = |n: usize| {
            (0..n)
                .map(|i| (i as f64 - 0.5 * (n as f64 - 1.0)) * step)
                .collect()
        };
        Ok(Grid {
            xs_m: centred(nx),
            ys_m: centred(ny),
            yaws_rad: (0..nyaw)
                .map(|i| std::f64::consts::TAU * i as f64 / nyaw as f64)
                .collect(),
        })
    }

    /// Entries per stable pose.
    pub fn len_per_pose(&self) -> usize {
        self.xs_m.len() * self.ys_m.len() * self.yaws_rad.len()
    }

    /// The index of an entry among all entries: pose-major, then x, y, yaw.
    pub fn index(&self, pose: usize, ix: usize, iy: usize, iyaw: usize) -> usize {
        ((pose * self.xs_m.len() + ix) * self.ys_m.len() + iy) * self.yaws_rad.len() + iyaw
    }

    /// The grid point nearest to a pose: `(ix, iy, iyaw)`.
    pub fn nearest(&self, x_m: f64, y_m: f64, yaw_rad: f64) -> (usize, usize, usize) {
        let near = |v: &[f64], x: f64| {
            let step = if v.len() > 1 { v[1] - v[0] } else { 1.0 };
            (((x - v[0]) / step).round().max(0.0) as usize).min(v.len() - 1)
        };
        let n = self.yaws_rad.len();
        let k = (yaw_rad.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * n as f64)
            .round() as usize
            % n;
        (near(&self.xs_m, x_m), near(&self.ys_m, y_m), k)
    }
}

/// What the online detector knows of a blob: its centroid and bounding-box size (pixels,
/// same conventions as [`super::Silhouette`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlobSummary {
    pub centre_px: [f64; 2],
    pub width_px: u32,
    pub height_px: u32,
}

/// How far an entry may be from a blob to be compared with it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LookupTolerance {
    /// Distance between the centroids.
    pub centre_px: f64,
    /// Difference of the bounding-box widths, and of the heights.
    pub box_px: f64,
}

/// Entries bucketed by the image cell their centroid falls in (compressed rows: the ids of
/// cell `c` are `ids[start[c]..start[c + 1]]`), so a lookup reads only the cells within the
/// centre tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LookupIndex {
    cell_px: f64,
    cols: usize,
    rows: usize,
    start: Vec<u32>,
    ids: Vec<u32>,
}

/// Side of a lookup cell. A third of a typical centre tolerance: a lookup reads about 50
/// cells, most of whose entries are then within the tolerance.
const CELL_PX: f64 = 32.0;

impl LookupIndex {
    /// Indexes the non-empty entries of an image of `width` x `height` pixels.
    pub fn new(entries: &[ReferenceEntry], width: u32, height: u32) -> LookupIndex {
        let cols = (f64::from(width) / CELL_PX).ceil().max(1.0) as usize;
        let rows = (f64::from(height) / CELL_PX).ceil().max(1.0) as usize;
        let cell_of = |e: &ReferenceEntry| {
            let c = e.silhouette.centre_px;
            (e.silhouette.area_px > 0 && c.iter().all(|v| v.is_finite())).then(|| {
                let i = ((c[0] / CELL_PX).floor().max(0.0) as usize).min(cols - 1);
                let j = ((c[1] / CELL_PX).floor().max(0.0) as usize).min(rows - 1);
                j * cols + i
            })
        };
        let mut count = vec![0u32; cols * rows + 1];
        for e in entries {
            if let Some(c) = cell_of(e) {
                count[c + 1] += 1;
            }
        }
        for c in 0..cols * rows {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut ids = vec![0u32; count[cols * rows] as usize];
        for (k, e) in entries.iter().enumerate() {
            if let Some(c) = cell_of(e) {
                ids[fill[c] as usize] = k as u32;
                fill[c] += 1;
            }
        }
        LookupIndex {
            cell_px: CELL_PX,
            cols,
            rows,
            start: count,
            ids,
        }
    }

    /// Indices of the entries whose centroid lies within `tol.centre_px` of the blob's and
    /// whose box width and height each lie within `tol.box_px` of the blob's, in index order.
    pub fn candidates(
        &self,
        entries: &[ReferenceEntry],
        blob: &BlobSummary,
        tol: &LookupTolerance,
    ) -> Vec<usize> {
        let c = blob.centre_px;
        let r = tol.centre_px;
        let mut out = Vec::new();
        let ok = c.iter().all(|v| v.is_finite()) && r.is_finite() && r >= 0.0;
        if !(ok && tol.box_px >= 0.0 && self.cols > 0 && self.rows > 0) {
            return out;
        }
        let span = |lo: f64, hi: f64, n: usize| {
            let a = (lo / self.cell_px).floor().clamp(0.0, n as f64 - 1.0) as usize;
            let b = (hi / self.cell_px).floor().clamp(0.0, n as f64 - 1.0) as usize;
            a..=b
        };
        for j in span(c[1] - r, c[1] + r, self.rows) {
            for i in span(c[0] - r, c[0] + r, self.cols) {
                let cell = j * self.cols + i;
                // get(): a deserialised index is not trusted not to be corrupt
                let (Some(&s), Some(&e)) = (self.start.get(cell), self.start.get(cell + 1)) else {
                    continue;
                };
                let Some(ids) = self.ids.get(s as usize..e as usize) else {
                    continue;
                };
                for &id in ids {
                    let Some(en) = entries.get(id as usize) else {
                        continue;
                    };
                    let sil = &en.silhouette;
                    let d2 = (sil.centre_px[0] - c[0]).powi(2) + (sil.centre_px[1] - c[1]).powi(2);
                    if d2 <= r * r
                        && (f64::from(sil.bbox.width) - f64::from(blob.width_px)).abs()
                            <= tol.box_px
                        && (f64::from(sil.bbox.height) - f64::from(blob.height_px)).abs()
                            <= tol.box_px
                    {
                        out.push(id as usize);
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// Heap bytes of the index.
    pub fn heap_bytes(&self) -> usize {
        (self.start.len() + self.ids.len()) * 4
    }
}
