//! Connected components of the dark pixels (8-connectivity) over run-lengths.
//!
//! **Method.** One pass over the rows finds the runs of dark pixels (skipping 32 bright or
//! dark bytes at a time with a min/max reduction the compiler vectorises) and joins each run
//! to the runs of the row above that it touches, including diagonally, in a union-find over
//! run indices whose roots are always the earliest run; a second pass over the runs (not the
//! pixels) numbers the roots in order and sums the statistics. A backlit frame has a few
//! thousand runs against millions of pixels, so the cost is one read of the image; no binary
//! or label image is written.

use super::{Mono8Image, Threshold};

/// Bytes tested at a time when skipping over a long bright or dark stretch of a row.
const CHUNK: usize = 32;

/// A horizontal run of dark pixels: row `v`, columns `u0..u1` (end exclusive), of blob
/// `label`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    pub v: u32,
    pub u0: u32,
    pub u1: u32,
    pub label: u32,
}

/// Inclusive pixel bounds of a blob.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelBox {
    pub u_min: u32,
    pub v_min: u32,
    pub u_max: u32,
    pub v_max: u32,
}

impl PixelBox {
    pub fn width(&self) -> u32 {
        self.u_max - self.u_min + 1
    }

    pub fn height(&self) -> u32 {
        self.v_max - self.v_min + 1
    }
}

/// One 8-connected component of dark pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Blob {
    /// `1 + index` in [`Segmentation::blobs`] (0 is the background in [`Segmentation::label_image`]);
    /// blobs are numbered in raster order of their first (top, then leftmost) pixel.
    pub label: u32,
    /// Number of pixels.
    pub area: u64,
    pub bbox: PixelBox,
    /// Mean of the pixel centres `(u + 0.5, v + 0.5)`, in the coordinates of
    /// [`crate::vision::PinholeCamera::project`] (see [`crate::vision::render`]).
    pub centroid: [f64; 2],
    /// Whether a pixel lies in the first or last row or column: the blob may be cut off by
    /// the field of view (or be the walls / outside of the table), so it is not a whole part.
    pub touches_border: bool,
}

/// The blobs of one frame, with the runs that make them up (enough to rebuild any blob's
/// mask for matching without a label image).
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    pub width: u32,
    pub height: u32,
    pub threshold: Threshold,
    pub blobs: Vec<Blob>,
    /// In raster order.
    pub runs: Vec<Run>,
}

impl Segmentation {
    /// Per-pixel labels, row-major (0 for bright pixels), for inspection and tests.
    pub fn label_image(&self) -> Vec<u32> {
        let w = self.width as usize;
        let mut out = vec![0u32; w * self.height as usize];
        for r in &self.runs {
            let o = r.v as usize * w;
            out[o + r.u0 as usize..o + r.u1 as usize].fill(r.label);
        }
        out
    }
}

/// Labels the pixels `<= threshold.level` of `img`.
pub fn label_dark(img: &Mono8Image, threshold: Threshold) -> Segmentation {
    let (w, h) = (img.width(), img.height());
    let level = threshold.level;
    let mut runs: Vec<Run> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    let mut prev = 0..0usize;
    for v in 0..h {
        let start = runs.len();
        let mut j = prev.start;
        row_runs(img.row(v), level, |u0, u1| {
            let i = runs.len() as u32;
            runs.push(Run {
                v,
                u0,
                u1,
                label: 0,
            });
            parent.push(i);
            // runs above that end before column u0 - 1 cannot touch this or later runs
            while j < prev.end && runs[j].u1 < u0 {
                j += 1;
            }
            let mut k = j;
            while k < prev.end && runs[k].u0 <= u1 {
                union(&mut parent, i, k as u32);
                k += 1;
            }
        });
        prev = start..runs.len();
    }

    let mut blobs: Vec<Blob> = Vec::new();
    let mut sums: Vec<[u64; 2]> = Vec::new();
    for i in 0..runs.len() {
        let root = find(&mut parent, i as u32) as usize;
        let r = runs[i];
        let label = if root == i {
            blobs.push(Blob {
                label: blobs.len() as u32 + 1,
                area: 0,
                bbox: PixelBox {
                    u_min: r.u0,
                    v_min: r.v,
                    u_max: r.u1 - 1,
                    v_max: r.v,
                },
                centroid: [0.0; 2],
                touches_border: false,
            });
            sums.push([0; 2]);
            blobs.len() as u32
        } else {
            // roots are the earliest run of their set, so already numbered
            runs[root].label
        };
        runs[i].label = label;
        let b = &mut blobs[label as usize - 1];
        let len = u64::from(r.u1 - r.u0);
        b.area += len;
        b.bbox.u_min = b.bbox.u_min.min(r.u0);
        b.bbox.u_max = b.bbox.u_max.max(r.u1 - 1);
        b.bbox.v_max = r.v;
        b.touches_border |= r.v == 0 || r.v == h - 1 || r.u0 == 0 || r.u1 == w;
        let s = &mut sums[label as usize - 1];
        // sum of u0..u1 (len * (u0 + u1 - 1) is always even)
        s[0] += len * (u64::from(r.u0) + u64::from(r.u1) - 1) / 2;
        s[1] += len * u64::from(r.v);
    }
    for (b, s) in blobs.iter_mut().zip(&sums) {
        let a = b.area as f64;
        b.centroid = [s[0] as f64 / a + 0.5, s[1] as f64 / a + 0.5];
    }
    Segmentation {
        width: w,
        height: h,
        threshold,
        blobs,
        runs,
    }
}

/// Calls `push(u0, u1)` for each run of pixels `<= level` in `row`, left to right.
fn row_runs(row: &[u8], level: u8, mut push: impl FnMut(u32, u32)) {
    let n = row.len();
    let mut i = 0;
    while i < n {
        while i + CHUNK <= n && row[i..i + CHUNK].iter().fold(u8::MAX, |m, &p| m.min(p)) > level {
            i += CHUNK;
        }
        while i < n && row[i] > level {
            i += 1;
        }
        if i == n {
            break;
        }
        let s = i;
        while i + CHUNK <= n && row[i..i + CHUNK].iter().fold(0, |m, &p| m.max(p)) <= level {
            i += CHUNK;
        }
        while i < n && row[i] <= level {
            i += 1;
        }
        push(s as u32, i as u32);
    }
}

/// The root of `x`, halving the path on the way.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = parent[x as usize];
    }
    x
}

/// Joins the sets of `a` and `b` under the smaller (earlier) root.
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra < rb {
        parent[rb as usize] = ra;
    } else if rb < ra {
        parent[ra as usize] = rb;
    }
}
