//! The objects on the table: the dark blobs, cut to what the camera sees of the table.
//!
//! The walls and whatever lies outside the table are dark too, and form one large blob along
//! the image border; a part lying by a wall or leaning on it joins it, and a part touching a
//! marker merges with the marker's disc. So the runs of every blob are clipped to the
//! [`InnerArea`] (the floor rectangle shrunk by a millimetre, through the marker-fixed camera
//! pose, less the markers' discs) and labelled again: such a part becomes an object of its
//! own, marked as cut (some of it is hidden), and the matcher compares it on what is seen.
//! A ray that meets a wall's inner face meets the floor plane beyond the wall, so no wall
//! pixel survives the clip.

use nalgebra::Vector2;

use crate::geometry::hull2d::convex_hull_2d;
use crate::vision::TableView;
use crate::vision::markers::MarkerLayout;
use crate::vision::markers::detect::rim;
use crate::vision::segment::{Run, Segmentation};

/// The floor rectangle is shrunk by this before clipping, metres.
const CLIP_INSET_M: f64 = 0.001;
/// The markers' discs are grown by this before clipping, pixels (the blur and the mount's
/// residual).
const MARKER_MARGIN_PX: f64 = 2.0;
/// Points per side of the floor rectangle when projecting it.
const SIDE_SAMPLES: usize = 64;

/// One object: its runs (image pixels) and whether clipping cut it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TableBlob {
    pub runs: Vec<Run>,
    pub area_px: u64,
    /// `[u_min, v_min, u_max, v_max]`, inclusive.
    pub bbox: [u32; 4],
    /// Part of the dark region it belongs to lies outside the inner area: it touches a wall
    /// (or reaches within [`CLIP_INSET_M`] of one), and only the inner part is seen.
    pub cut: bool,
    /// It reaches the image border: what lies beyond is not seen at all.
    pub at_border: bool,
}

/// What of the table the camera sees: for every image row, the columns `[lo, hi)` whose pixel
/// centres see the inner floor (shrunk by [`CLIP_INSET_M`]), less the markers' discs (grown
/// by [`MARKER_MARGIN_PX`]). A part touching a wall or a marker merges with its image; cut to
/// this area, it becomes an object of its own with a hidden part.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct InnerArea {
    rows: Vec<Option<(u32, u32)>>,
    /// The markers' discs: centre and radius, pixels.
    discs: Vec<([f64; 2], f64)>,
}

impl InnerArea {
    /// The inner area of a table of `inner_size_m` with `markers`, seen through `view` in a
    /// `w` x `h` image (empty when the floor's outline does not project).
    pub fn new(
        view: &TableView,
        inner_size_m: [f64; 2],
        markers: &MarkerLayout,
        w: u32,
        h: u32,
    ) -> InnerArea {
        let discs = markers
            .centres_table_m
            .iter()
            .filter_map(|&c| {
                let centre = view.table_to_pixel([c[0], c[1], 0.0])?;
                let radius = rim(view, c, markers.radius_m, 16)?
                    .iter()
                    .map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1]))
                    .fold(0.0, f64::max);
                (radius.is_finite() && radius > 0.0).then_some((centre, radius + MARKER_MARGIN_PX))
            })
            .collect();
        InnerArea {
            rows: row_spans(view, inner_size_m, w, h),
            discs,
        }
    }

    /// The columns `[lo, hi)` of row `v` that see the inner floor (markers not left out).
    fn row(&self, v: i64) -> Option<(i64, i64)> {
        let (lo, hi) = (*self.rows.get(usize::try_from(v).ok()?)?)?;
        Some((i64::from(lo), i64::from(hi)))
    }

    /// Whether image pixel `(u, v)` sees the inner floor, off the markers.
    pub fn contains(&self, u: i64, v: i64) -> bool {
        let in_row = self.row(v).is_some_and(|(lo, hi)| u >= lo && u < hi);
        let (x, y) = (u as f64 + 0.5, v as f64 + 0.5);
        in_row
            && self
                .discs
                .iter()
                .all(|(c, r)| (x - c[0]).powi(2) + (y - c[1]).powi(2) > r * r)
    }

    /// Whether every pixel of the box `[u0, u1) x [v0, v1)` is inside (a quick test that
    /// spares the per-pixel one for the many renders far from walls and markers).
    pub fn contains_box(&self, u0: i64, v0: i64, u1: i64, v1: i64) -> bool {
        let rows_inside =
            (v0..v1).all(|v| self.row(v).is_some_and(|(lo, hi)| u0 >= lo && u1 <= hi));
        // a disc is clear of the box when its centre is farther than its radius from it
        let clear = |(c, r): &([f64; 2], f64)| {
            let dx = (u0 as f64 - c[0]).max(c[0] - u1 as f64).max(0.0);
            let dy = (v0 as f64 - c[1]).max(c[1] - v1 as f64).max(0.0);
            dx.hypot(dy) > *r
        };
        rows_inside && self.discs.iter().all(clear)
    }

    /// The column intervals `[a, b)` of row `v` inside, in order.
    fn spans(&self, v: u32) -> Vec<(u32, u32)> {
        let Some((lo, hi)) = self.rows.get(v as usize).copied().flatten() else {
            return Vec::new();
        };
        let y = f64::from(v) + 0.5;
        // the discs' columns on this row (pixel centres inside), sorted
        let mut holes: Vec<(u32, u32)> = self
            .discs
            .iter()
            .filter_map(|(c, r)| {
                let dy = y - c[1];
                let half = (r * r - dy * dy).sqrt();
                half.is_finite().then(|| {
                    let a = (c[0] - half - 0.5).ceil().max(0.0) as u32;
                    let b = ((c[0] + half - 0.5).floor() + 1.0).max(0.0) as u32;
                    (a, b)
                })
            })
            .collect();
        holes.sort_unstable();
        let mut out = Vec::new();
        let mut start = lo;
        for (a, b) in holes {
            if a > start {
                out.push((start, a.min(hi)));
            }
            start = start.max(b);
        }
        if start < hi {
            out.push((start, hi));
        }
        out.retain(|(a, b)| a < b);
        out
    }
}

/// The blobs of `seg` except `skip_labels`, clipped to `area`. A blob is cut when any pixel of
/// the dark region it was part of lies outside: a part touching a wall or a marker merges
/// with its image into one region, and a part that reaches past the inset by itself is cut
/// too.
pub(crate) fn table_blobs(
    seg: &Segmentation,
    area: &InnerArea,
    skip_labels: &[u32],
) -> Vec<TableBlob> {
    let labels = seg.runs.iter().map(|r| r.label as usize).max().unwrap_or(0);
    let mut outside = vec![false; labels + 1];
    let mut clipped: Vec<(Run, bool)> = Vec::new();
    let mut row_v = u32::MAX;
    let mut spans = Vec::new();
    for r in &seg.runs {
        if r.v != row_v {
            row_v = r.v;
            spans = area.spans(r.v);
        }
        let mut inside_px = 0;
        for &(lo, hi) in &spans {
            let (u0, u1) = (r.u0.max(lo), r.u1.min(hi));
            if u0 < u1 {
                inside_px += u1 - u0;
                if !skip_labels.contains(&r.label) {
                    let border = u0 == 0 || u1 == seg.width || r.v == 0 || r.v + 1 == seg.height;
                    clipped.push((Run { u0, u1, ..*r }, border));
                }
            }
        }
        outside[r.label as usize] |= inside_px < r.u1 - r.u0;
    }
    let runs: Vec<(Run, bool, bool)> = clipped
        .into_iter()
        .map(|(r, border)| (r, outside[r.label as usize] || border, border))
        .collect();
    label_runs(&runs, seg.height)
}

/// Whether another blob comes within `gap_px` empty pixels of blob `i` (along a row, a column
/// or a diagonal): a part that close to another may rest on it, so its silhouette is not a
/// settled part's.
pub(crate) fn near_another(blobs: &[TableBlob], i: usize, gap_px: u32) -> bool {
    let reach = gap_px as usize + 1;
    let g = reach as i64;
    let b = blobs[i].bbox.map(i64::from);
    let win = [b[0] - g, b[1] - g, b[2] + g, b[3] + g];
    let (w, h) = (
        (win[2] - win[0] + 1) as usize,
        (win[3] - win[1] + 1) as usize,
    );
    let mut other = vec![false; w * h];
    let mut any = false;
    for (j, o) in blobs.iter().enumerate() {
        let ob = o.bbox.map(i64::from);
        if j == i || ob[0] > win[2] || ob[2] < win[0] || ob[1] > win[3] || ob[3] < win[1] {
            continue;
        }
        for r in &o.runs {
            let v = i64::from(r.v);
            if v < win[1] || v > win[3] {
                continue;
            }
            let (u0, u1) = (
                i64::from(r.u0).max(win[0]),
                (i64::from(r.u1) - 1).min(win[2]),
            );
            if u0 > u1 {
                continue;
            }
            let row = (v - win[1]) as usize * w;
            other[row + (u0 - win[0]) as usize..=row + (u1 - win[0]) as usize].fill(true);
            any = true;
        }
    }
    if !any {
        return false;
    }
    // dilate by the gap: along rows, then along columns
    let dilate = |src: &[bool], len: usize, stride: usize, count: usize, out: &mut [bool]| {
        for line in 0..count {
            let at = |k: usize| line * if stride == 1 { len } else { 1 } + k * stride;
            let mut last: Option<usize> = None;
            let mut next_set: Vec<Option<usize>> = vec![None; len];
            let mut nx = None;
            for k in (0..len).rev() {
                if src[at(k)] {
                    nx = Some(k);
                }
                next_set[k] = nx;
            }
            for k in 0..len {
                if src[at(k)] {
                    last = Some(k);
                }
                let near_prev = last.is_some_and(|l| k - l <= reach);
                let near_next = next_set[k].is_some_and(|n| n - k <= reach);
                out[at(k)] = near_prev || near_next;
            }
        }
    };
    let mut rows = vec![false; w * h];
    dilate(&other, w, 1, h, &mut rows);
    let mut both = vec![false; w * h];
    dilate(&rows, h, w, w, &mut both);
    blobs[i].runs.iter().any(|r| {
        let row = (i64::from(r.v) - win[1]) as usize * w;
        (r.u0..r.u1).any(|u| both[row + (i64::from(u) - win[0]) as usize])
    })
}

/// For every image row, the columns `[lo, hi)` whose pixel centres see the inner floor.
fn row_spans(view: &TableView, inner_size_m: [f64; 2], w: u32, h: u32) -> Vec<Option<(u32, u32)>> {
    let (hx, hy) = (
        0.5 * inner_size_m[0] - CLIP_INSET_M,
        0.5 * inner_size_m[1] - CLIP_INSET_M,
    );
    let corners = [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]];
    let mut poly: Vec<[f64; 2]> = Vec::with_capacity(4 * SIDE_SAMPLES);
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        for s in 0..SIDE_SAMPLES {
            let t = s as f64 / SIDE_SAMPLES as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), 0.0];
            match view.table_to_pixel(p) {
                Some(px) if px[0].is_finite() && px[1].is_finite() => poly.push(px),
                _ => return vec![None; h as usize],
            }
        }
    }
    // each edge's crossings with the rows' centre lines y = v + 0.5 it spans, widening
    // those rows' intervals: the work of the edges' lengths, not rows times edges
    let mut bounds = vec![(f64::INFINITY, f64::NEG_INFINITY); h as usize];
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        // rows with a[1] <= y < b[1] or b[1] <= y < a[1]
        let (top, bottom) = (a[1].min(b[1]), a[1].max(b[1]));
        let first = (top - 0.5).ceil().max(0.0);
        let last = ((bottom - 0.5).ceil() - 1.0).min(f64::from(h) - 1.0);
        let mut v = first;
        while v <= last {
            let y = v + 0.5;
            let x = a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            let row = &mut bounds[v as usize];
            *row = (row.0.min(x), row.1.max(x));
            v += 1.0;
        }
    }
    bounds
        .into_iter()
        .map(|(lo, hi)| {
            // columns whose centre u + 0.5 lies in [lo, hi]
            (lo <= hi).then(|| {
                let a = (lo - 0.5).ceil().clamp(0.0, f64::from(w)) as u32;
                let b = ((hi - 0.5).floor() + 1.0).clamp(0.0, f64::from(w)) as u32;
                (a, b)
            })
        })
        .collect()
}

/// 8-connected components of runs given in raster order.
fn label_runs(runs: &[(Run, bool, bool)], height: u32) -> Vec<TableBlob> {
    let n = runs.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    // row starts
    let mut start = vec![n; height as usize + 1];
    for (i, (r, _, _)) in runs.iter().enumerate().rev() {
        start[r.v as usize] = i;
    }
    for v in (0..height as usize).rev() {
        if start[v] == n {
            start[v] = start[v + 1];
        }
    }
    for v in 1..height as usize {
        let (above, here, end) = (start[v - 1]..start[v], start[v], start[v + 1]);
        let mut j = above.start;
        for i in here..end {
            let r = runs[i].0;
            while j < above.end && runs[j].0.u1 < r.u0 {
                j += 1;
            }
            let mut k = j;
            while k < above.end && runs[k].0.u0 <= r.u1 {
                let (a, b) = (find(&mut parent, i), find(&mut parent, k));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
                k += 1;
            }
        }
    }
    let mut index = vec![usize::MAX; n];
    let mut out: Vec<TableBlob> = Vec::new();
    for (i, &(r, cut, border)) in runs.iter().enumerate() {
        let root = find(&mut parent, i);
        if index[root] == usize::MAX {
            index[root] = out.len();
            out.push(TableBlob {
                runs: Vec::new(),
                area_px: 0,
                bbox: [u32::MAX, u32::MAX, 0, 0],
                cut: false,
                at_border: false,
            });
        }
        let b = &mut out[index[root]];
        b.runs.push(r);
        b.area_px += u64::from(r.u1 - r.u0);
        b.bbox = [
            b.bbox[0].min(r.u0),
            b.bbox[1].min(r.v),
            b.bbox[2].max(r.u1 - 1),
            b.bbox[3].max(r.v),
        ];
        b.cut |= cut;
        b.at_border |= border;
    }
    out
}

/// The convex outline on the table (table frame, metres) of what `blob` shows, from the floor
/// up to `height_m`: the pixel outline's hull carried to the floor and to that height (a point
/// above the floor is seen where the floor shows farther out), hulled again.
pub(crate) fn obstacle_outline(blob: &TableBlob, view: &TableView, height_m: f64) -> Vec<[f64; 2]> {
    let mut px = Vec::with_capacity(4 * blob.runs.len());
    for r in &blob.runs {
        let (u0, u1, v) = (f64::from(r.u0), f64::from(r.u1), f64::from(r.v));
        px.extend([
            Vector2::new(u0, v),
            Vector2::new(u1, v),
            Vector2::new(u0, v + 1.0),
            Vector2::new(u1, v + 1.0),
        ]);
    }
    let hull = convex_hull_2d(px);
    let mut table = Vec::with_capacity(2 * hull.len());
    for p in &hull {
        for z in [0.0, height_m] {
            if let Some(t) = view.pixel_to_table([p.x, p.y], z) {
                table.push(Vector2::new(t[0], t[1]));
            }
        }
    }
    convex_hull_2d(table).iter().map(|p| [p.x, p.y]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(v: u32, u0: u32, u1: u32) -> (Run, bool, bool) {
        (
            Run {
                v,
                u0,
                u1,
                label: 1,
            },
            false,
            false,
        )
    }

    #[test]
    fn a_blob_two_pixels_from_another_is_near_it_and_four_pixels_is_not() {
        let blob = |v: u32, u0: u32, u1: u32| {
            let runs = vec![run(v, u0, u1).0];
            TableBlob {
                area_px: u64::from(u1 - u0),
                bbox: [u0, v, u1 - 1, v],
                runs,
                cut: false,
                at_border: false,
            }
        };
        // a gap of 2 pixels between columns 5 and 8 (6 and 7 empty), then one of 4 rows
        let blobs = [blob(10, 0, 6), blob(10, 8, 12), blob(15, 8, 12)];
        assert!(near_another(&blobs, 0, 2));
        assert!(!near_another(&blobs, 0, 1));
        assert!(near_another(&blobs, 2, 4));
        assert!(!near_another(&blobs, 2, 3));
    }

    /// Rows 0..3 outside the table (a wall), 3..30 inside over columns 0..100, and one
    /// marker disc of radius 5 px at (70, 20).
    fn area() -> InnerArea {
        InnerArea {
            rows: (0..30).map(|v| (v >= 3).then_some((0, 100))).collect(),
            discs: vec![([70.0, 20.0], 5.0)],
        }
    }

    #[test]
    fn the_rows_spans_and_the_pixel_test_agree_and_leave_out_the_marker_disc() {
        let a = area();
        assert_eq!(a.spans(20), vec![(0, 65), (75, 100)]);
        assert!(a.spans(1).is_empty());
        for v in 0..30 {
            let spans = a.spans(v);
            for u in 0..100 {
                let in_spans = spans.iter().any(|&(lo, hi)| u >= lo && u < hi);
                assert_eq!(
                    in_spans,
                    a.contains(i64::from(u), i64::from(v)),
                    "({u}, {v})"
                );
                // the disc test by the pixel centre
                let d = (f64::from(u) + 0.5 - 70.0).hypot(f64::from(v) + 0.5 - 20.0);
                if v >= 3 {
                    assert_eq!(in_spans, d > 5.0, "({u}, {v})");
                }
            }
        }
        assert!(a.contains_box(0, 3, 60, 30));
        assert!(!a.contains_box(0, 2, 10, 10), "a row outside");
        assert!(!a.contains_box(60, 15, 66, 25), "across the disc's rim");
        assert!(a.contains_box(60, 10, 66, 12), "near the disc, clear of it");
    }

    #[test]
    fn a_part_touching_the_wall_or_a_marker_is_cut_and_one_apart_is_not() {
        let run = |v: u32, u0: u32, u1: u32, label: u32| Run { v, u0, u1, label };
        let mut runs = Vec::new();
        // label 1: the wall's rows and a part hanging from them down to row 8
        for v in 0..3 {
            runs.push(run(v, 0, 100, 1));
        }
        for v in 3..9 {
            runs.push(run(v, 10, 20, 1));
        }
        // label 2: a part on its own; label 3: a part touching the marker disc from the left
        for v in 12..16 {
            runs.push(run(v, 30, 40, 2));
        }
        for v in 18..23 {
            runs.push(run(v, 50, 68, 3));
        }
        runs.sort_by_key(|r| (r.v, r.u0));
        let seg = Segmentation {
            width: 100,
            height: 30,
            threshold: crate::vision::segment::Threshold {
                backlight: 200,
                level: 100,
            },
            blobs: Vec::new(),
            runs,
        };
        let blobs = table_blobs(&seg, &area(), &[]);
        assert_eq!(blobs.len(), 3);
        let by_box = |u0: u32| blobs.iter().find(|b| b.bbox[0] == u0).unwrap();
        let hanging = by_box(10);
        assert!(hanging.cut && !hanging.at_border);
        assert_eq!(
            hanging.bbox,
            [10, 3, 19, 8],
            "only the rows inside are kept"
        );
        assert!(!by_box(30).cut);
        let by_marker = by_box(50);
        assert!(by_marker.cut, "it merged with the marker's disc");
        assert!(by_marker.area_px < 5 * 18, "the disc's pixels are left out");
        assert_eq!(by_marker.bbox[0], 50);
    }

    #[test]
    fn runs_touching_diagonally_are_one_object() {
        let runs = [run(0, 0, 2), run(0, 5, 6), run(1, 2, 3), run(2, 9, 10)];
        let blobs = label_runs(&runs, 3);
        assert_eq!(blobs.len(), 3);
        assert_eq!(blobs[0].area_px, 3);
        assert_eq!(blobs[0].bbox, [0, 0, 2, 1]);
    }
}
