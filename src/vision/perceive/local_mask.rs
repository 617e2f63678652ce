//! One blob's pixels in a small raster of its own (its box plus a border of unset pixels),
//! with the measurements the matcher and the localiser need: area moments and through-holes.
//! Observed blobs (from the segmentation's runs) and reference silhouettes (from their bit
//! masks) go through the same code, so both are measured alike.

use super::coverage::PixelWindow;
use super::objects::InnerArea;
use crate::vision::reference::Silhouette;
use crate::vision::segment::{Mono8Image, Run};

/// A binary raster whose pixel `(i, j)` is image pixel `(u0 + i, v0 + j)`.
#[derive(Debug, Clone)]
pub(crate) struct LocalMask {
    pub u0: i64,
    pub v0: i64,
    pub width: usize,
    pub height: usize,
    pub set: Vec<bool>,
}

/// Zeroth, first and second moments of a set of pixels (image coordinates, pixel `(u, v)`
/// centred at `(u + 0.5, v + 0.5)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Moments {
    pub area_px: f64,
    pub centre_px: [f64; 2],
    /// Central second moments over the area, `[uu, uv, vv]`, each pixel counted as a unit
    /// square (its own 1/12 added), so a straight edge's moments do not depend on the phase.
    pub cov_px2: [f64; 3],
}

/// Integer sums over pixels `(i, j)` of a raster: count, first and second powers. Summed in
/// the raster's own coordinates, exactly, so that no large image offset cancels digits in
/// the central moments.
#[derive(Debug, Clone, Copy, Default)]
struct PixelSums {
    n: u64,
    si: u64,
    sj: u64,
    sii: u64,
    sij: u64,
    sjj: u64,
}

impl PixelSums {
    #[inline]
    fn add(&mut self, i: usize, j: usize) {
        let (i, j) = (i as u64, j as u64);
        self.n += 1;
        self.si += i;
        self.sj += j;
        self.sii += i * i;
        self.sij += i * j;
        self.sjj += j * j;
    }

    /// The moments of the pixels, raster pixel `(0, 0)` being image pixel `origin`.
    fn moments(&self, origin: [i64; 2]) -> Option<Moments> {
        (self.n > 0).then(|| {
            let n = self.n as f64;
            let (mi, mj) = (self.si as f64 / n, self.sj as f64 / n);
            Moments {
                area_px: n,
                centre_px: [origin[0] as f64 + 0.5 + mi, origin[1] as f64 + 0.5 + mj],
                cov_px2: [
                    self.sii as f64 / n - mi * mi + 1.0 / 12.0,
                    self.sij as f64 / n - mi * mj,
                    self.sjj as f64 / n - mj * mj + 1.0 / 12.0,
                ],
            }
        })
    }
}

/// A blob must be at least this much darker than its surroundings to be cut again.
const MIN_CONTRAST: f64 = 20.0;
const NEIGHBOURS_8: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Unset pixels that are not reachable from the border: a hole's id, or none.
const OUTSIDE: u32 = u32::MAX;

impl LocalMask {
    /// The runs of one blob (all with the same label) inside `box_px` = `[u_min, v_min,
    /// u_max, v_max]` (inclusive), with `pad` unset pixels around.
    pub fn from_runs<'a>(
        runs: impl Iterator<Item = &'a Run>,
        box_px: [u32; 4],
        pad: usize,
    ) -> Self {
        let p = pad as i64;
        let (u0, v0) = (i64::from(box_px[0]) - p, i64::from(box_px[1]) - p);
        let width = (box_px[2] - box_px[0]) as usize + 1 + 2 * pad;
        let height = (box_px[3] - box_px[1]) as usize + 1 + 2 * pad;
        let mut set = vec![false; width * height];
        for r in runs {
            let j = i64::from(r.v) - v0;
            let (a, b) = (i64::from(r.u0) - u0, i64::from(r.u1) - u0);
            if j < 0 || j >= height as i64 || a < 0 || b > width as i64 || a >= b {
                continue;
            }
            let o = j as usize * width;
            set[o + a as usize..o + b as usize].fill(true);
        }
        LocalMask {
            u0,
            v0,
            width,
            height,
            set,
        }
    }

    /// The blob cut again against its own surroundings: the backlight around it (the median
    /// of the grey levels brighter than `global_level` on a ring `ring_px` outside its box,
    /// at least a quarter of the ring) and its own dark level
    /// (the lower decile of its pixels) set a threshold halfway between, where a rendered
    /// silhouette's edge lies (the ray through a pixel centre is the edge of half coverage);
    /// the pixels at or below it that are 8-connected to the blob make the new mask. This
    /// takes out the uneven backlight and exposure that a single global threshold leaves in
    /// the outline. `None` when the surroundings are not brighter than the blob.
    pub fn rethreshold(
        &self,
        img: &Mono8Image,
        ring_px: usize,
        global_level: u8,
    ) -> Option<LocalMask> {
        let (iw, ih) = (i64::from(img.width()), i64::from(img.height()));
        let r = ring_px as i64;
        let (u0, v0) = ((self.u0 - r).max(0), (self.v0 - r).max(0));
        let u1 = (self.u0 + self.width as i64 + r).min(iw);
        let v1 = (self.v0 + self.height as i64 + r).min(ih);
        if u1 <= u0 || v1 <= v0 {
            return None;
        }
        let px = |u: i64, v: i64| img.get(u as u32, v as u32).unwrap_or(0);
        let mut ring: Vec<u8> = Vec::new();
        for u in u0..u1 {
            ring.push(px(u, v0));
            ring.push(px(u, v1 - 1));
        }
        for v in v0..v1 {
            ring.push(px(u0, v));
            ring.push(px(u1 - 1, v));
        }
        let mut dark: Vec<u8> = self
            .set
            .iter()
            .enumerate()
            .filter(|(_, s)| **s)
            .map(|(k, _)| {
                px(
                    self.u0 + (k % self.width) as i64,
                    self.v0 + (k / self.width) as i64,
                )
            })
            .collect();
        // the backlight is what of the ring is bright: near a wall or another part, some of
        // it is not
        let all = ring.len();
        ring.retain(|&g| g > global_level);
        if 4 * ring.len() < all || dark.is_empty() {
            return None;
        }
        ring.sort_unstable();
        dark.sort_unstable();
        let b = f64::from(ring[ring.len() / 2]);
        let d = f64::from(dark[dark.len() / 10]);
        if b - d < MIN_CONTRAST {
            return None;
        }
        let level = 0.5 * (b + d);
        let (w, h) = ((u1 - u0) as usize, (v1 - v0) as usize);
        let dark_at = |i: usize, j: usize| f64::from(px(u0 + i as i64, v0 + j as i64)) <= level;
        let mut set = vec![false; w * h];
        let mut stack: Vec<usize> = Vec::new();
        for (k, s) in self.set.iter().enumerate() {
            if !*s {
                continue;
            }
            let (i, j) = (
                self.u0 + (k % self.width) as i64 - u0,
                self.v0 + (k / self.width) as i64 - v0,
            );
            let q = j as usize * w + i as usize;
            if dark_at(i as usize, j as usize) && !set[q] {
                set[q] = true;
                stack.push(q);
            }
        }
        while let Some(q) = stack.pop() {
            let (i, j) = ((q % w) as i64, (q / w) as i64);
            for (di, dj) in NEIGHBOURS_8 {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= w as i64 || b >= h as i64 {
                    continue;
                }
                let n = b as usize * w + a as usize;
                if !set[n] && dark_at(a as usize, b as usize) {
                    set[n] = true;
                    stack.push(n);
                }
            }
        }
        Some(LocalMask {
            u0,
            v0,
            width: w,
            height: h,
            set,
        })
    }

    /// The pixels inside `area`, and how many were outside.
    pub fn clipped(&self, area: &InnerArea) -> (LocalMask, usize) {
        let mut out = self.clone();
        let (u1, v1) = (self.u0 + self.width as i64, self.v0 + self.height as i64);
        if area.contains_box(self.u0, self.v0, u1, v1) {
            return (out, 0);
        }
        let mut hidden = 0;
        for (k, s) in out.set.iter_mut().enumerate() {
            let (u, v) = (
                self.u0 + (k % self.width) as i64,
                self.v0 + (k / self.width) as i64,
            );
            if *s && !area.contains(u, v) {
                *s = false;
                hidden += 1;
            }
        }
        (out, hidden)
    }

    /// The box holding this raster and `other`'s, `margin` pixels wider on every side.
    pub fn window_around(&self, other: &LocalMask, margin: i64) -> PixelWindow {
        let u0 = self.u0.min(other.u0) - margin;
        let v0 = self.v0.min(other.v0) - margin;
        let u1 = (self.u0 + self.width as i64).max(other.u0 + other.width as i64) + margin;
        let v1 = (self.v0 + self.height as i64).max(other.v0 + other.height as i64) + margin;
        PixelWindow {
            u0,
            v0,
            width: (u1 - u0).max(0) as usize,
            height: (v1 - v0).max(0) as usize,
        }
    }

    /// The same pixels with `pad` more unset pixels around.
    pub fn padded(&self, pad: usize) -> LocalMask {
        let (w, h) = (self.width + 2 * pad, self.height + 2 * pad);
        let mut set = vec![false; w * h];
        for j in 0..self.height {
            let o = (j + pad) * w + pad;
            set[o..o + self.width].copy_from_slice(&self.set[j * self.width..(j + 1) * self.width]);
        }
        LocalMask {
            u0: self.u0 - pad as i64,
            v0: self.v0 - pad as i64,
            width: w,
            height: h,
            set,
        }
    }

    /// A reference silhouette, with `pad` unset pixels around.
    pub fn from_silhouette(s: &Silhouette, pad: usize) -> Self {
        let p = pad as i64;
        let width = s.bbox.width as usize + 2 * pad;
        let height = s.bbox.height as usize + 2 * pad;
        let mut set = vec![false; width * height];
        for j in 0..s.bbox.height as usize {
            for i in 0..s.bbox.width as usize {
                set[(j + pad) * width + i + pad] = s.mask.get(i as i64, j as i64);
            }
        }
        LocalMask {
            u0: i64::from(s.bbox.u0) - p,
            v0: i64::from(s.bbox.v0) - p,
            width,
            height,
            set,
        }
    }

    /// Whether image pixel `(u, v)` is set (false outside the raster).
    #[inline]
    pub fn get(&self, u: i64, v: i64) -> bool {
        let (i, j) = (u - self.u0, v - self.v0);
        i >= 0
            && j >= 0
            && (i as usize) < self.width
            && (j as usize) < self.height
            && self.set[j as usize * self.width + i as usize]
    }

    /// Moments of the set pixels; `None` when there are none.
    pub fn moments(&self) -> Option<Moments> {
        let mut sums = PixelSums::default();
        for (j, row) in self.set.chunks_exact(self.width.max(1)).enumerate() {
            for (i, _) in row.iter().enumerate().filter(|(_, s)| **s) {
                sums.add(i, j);
            }
        }
        sums.moments([self.u0, self.v0])
    }

    /// The through-holes: 4-connected sets of unset pixels that do not reach the raster's
    /// border (the blob is 8-connected, so its background is 4-connected), of at least
    /// `min_area_px` pixels, largest first.
    pub fn holes(&self, min_area_px: usize) -> Vec<Moments> {
        let (w, h) = (self.width, self.height);
        let mut id = vec![0u32; w * h];
        let mut stack = Vec::new();
        // the outside: every unset pixel reachable from the border
        let border = (0..w)
            .flat_map(|i| [i, (h.max(1) - 1) * w + i])
            .chain((0..h).flat_map(|j| [j * w, j * w + w.max(1) - 1]));
        for k in border {
            if k < w * h && !self.set[k] && id[k] == 0 {
                self.flood(k, OUTSIDE, &mut id, &mut stack);
            }
        }
        let mut holes = Vec::new();
        let mut next = 1;
        for k in 0..w * h {
            if !self.set[k] && id[k] == 0 {
                let n = self.flood(k, next, &mut id, &mut stack);
                if n >= min_area_px {
                    holes.push(next);
                }
                next += 1;
            }
        }
        // one pass over the raster for all the holes' sums
        let mut sums = vec![PixelSums::default(); next as usize];
        for (j, row) in id.chunks_exact(w.max(1)).enumerate() {
            for (i, &x) in row.iter().enumerate() {
                if x != 0 && x != OUTSIDE {
                    sums[x as usize].add(i, j);
                }
            }
        }
        let mut out: Vec<Moments> = holes
            .into_iter()
            .filter_map(|hole| sums[hole as usize].moments([self.u0, self.v0]))
            .collect();
        out.sort_by(|a, b| b.area_px.total_cmp(&a.area_px));
        out
    }

    /// Gives `value` to the 4-connected unset pixels around `start`; returns how many.
    fn flood(
        &self,
        start: usize,
        value: u32,
        id: &mut [u32],
        stack: &mut Vec<(usize, usize)>,
    ) -> usize {
        let (w, h) = (self.width, self.height);
        id[start] = value;
        stack.clear();
        // pixels are stacked with their column and row: no division per pixel
        stack.push((start % w, start / w));
        let mut n = 0;
        while let Some((i, j)) = stack.pop() {
            n += 1;
            let near = [
                (i > 0).then(|| (i - 1, j)),
                (i + 1 < w).then(|| (i + 1, j)),
                (j > 0).then(|| (i, j - 1)),
                (j + 1 < h).then(|| (i, j + 1)),
            ];
            for (a, b) in near.into_iter().flatten() {
                let q = b * w + a;
                if !self.set[q] && id[q] == 0 {
                    id[q] = value;
                    stack.push((a, b));
                }
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ring (disc with a round hole) of radii `r1 > r0` centred at `c`.
    fn ring(c: [f64; 2], r0: f64, r1: f64) -> LocalMask {
        let runs: Vec<Run> = (0..60u32)
            .flat_map(|v| {
                (0..60u32).filter_map(move |u| {
                    let d = ((f64::from(u) + 0.5 - c[0]).powi(2)
                        + (f64::from(v) + 0.5 - c[1]).powi(2))
                    .sqrt();
                    (d >= r0 && d <= r1).then_some(Run {
                        v,
                        u0: u,
                        u1: u + 1,
                        label: 1,
                    })
                })
            })
            .collect();
        LocalMask::from_runs(runs.iter(), [0, 0, 59, 59], 1)
    }

    #[test]
    fn a_ring_has_one_round_hole_at_its_centre() {
        let (c, r0) = ([30.3, 29.8], 8.0);
        let m = ring(c, r0, 20.0);
        let holes = m.holes(4);
        assert_eq!(holes.len(), 1);
        let h = holes[0];
        // the pixels strictly inside the inner radius, counted directly
        let inside: Vec<(f64, f64)> = (0..60)
            .flat_map(|v| (0..60).map(move |u| (f64::from(u) + 0.5, f64::from(v) + 0.5)))
            .filter(|(x, y)| ((x - c[0]).powi(2) + (y - c[1]).powi(2)).sqrt() < r0)
            .collect();
        let n = inside.len() as f64;
        let (mx, my) = inside
            .iter()
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
        assert_eq!(h.area_px, n);
        assert!((h.centre_px[0] - mx).abs() < 1e-9 && (h.centre_px[1] - my).abs() < 1e-9);
        // and the digital disc is near the true one: centre within 0.2 px, pi r^2 within a
        // perimeter's worth, second moments r^2 / 4 along every axis
        assert!((h.centre_px[0] - c[0]).abs() < 0.2 && (h.centre_px[1] - c[1]).abs() < 0.2);
        let pi = std::f64::consts::PI;
        assert!((h.area_px - pi * r0 * r0).abs() < 2.0 * pi * r0 * 0.3);
        assert!((h.cov_px2[0] - 16.0).abs() < 0.8 && (h.cov_px2[2] - 16.0).abs() < 0.8);
        let all = m.moments().unwrap();
        assert!((all.centre_px[0] - c[0]).abs() < 0.1 && (all.centre_px[1] - c[1]).abs() < 0.1);
    }

    #[test]
    fn small_holes_and_the_outside_are_not_holes() {
        let m = ring([30.0, 30.0], 1.2, 20.0);
        assert!(m.holes(8).is_empty());
        assert_eq!(ring([30.0, 30.0], 0.0, 20.0).holes(1).len(), 0);
    }
}
