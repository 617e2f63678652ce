//! Facts about the parts read from the rendered label image, the truth of what the camera
//! sees: which parts' pixels touch, how many pixels each one shows, which reach the image
//! border.

use crate::vision::render::MAX_PARTS;

/// Whether label `l` is a part (`1 + index`).
fn part(l: u16) -> bool {
    l >= 1 && usize::from(l) <= MAX_PARTS
}

/// Per part (of `n`): the pixel count, whether it touches the image border, and the other
/// parts whose pixels come within `radius` pixels of its own (Chebyshev distance: the
/// 8-neighbourhood after dilating by `radius`).
pub struct LabelFacts {
    pub area: Vec<u64>,
    pub on_border: Vec<bool>,
    pub touching: Vec<Vec<usize>>,
}

/// Reads [`LabelFacts`] from row-major labels of `w` x `h` pixels.
pub fn label_facts(labels: &[u16], w: usize, h: usize, n: usize, radius: usize) -> LabelFacts {
    let mut f = LabelFacts {
        area: vec![0; n],
        on_border: vec![false; n],
        touching: vec![Vec::new(); n],
    };
    let mark = |a: usize, b: usize, f: &mut LabelFacts| {
        if !f.touching[a].contains(&b) {
            f.touching[a].push(b);
            f.touching[b].push(a);
        }
    };
    for v in 0..h {
        let row = &labels[v * w..(v + 1) * w];
        for (u, &l) in row.iter().enumerate() {
            if !part(l) || usize::from(l) > n {
                continue;
            }
            let a = usize::from(l) - 1;
            f.area[a] += 1;
            if u == 0 || v == 0 || u + 1 == w || v + 1 == h {
                f.on_border[a] = true;
            }
            // half of the window (right on this row, then the rows below): each pair once
            for &m in &row[u + 1..(u + radius + 1).min(w)] {
                if m != l && part(m) && usize::from(m) <= n {
                    mark(a, usize::from(m) - 1, &mut f);
                }
            }
            for vv in v + 1..(v + radius + 1).min(h) {
                let below = &labels[vv * w..(vv + 1) * w];
                for &m in &below[u.saturating_sub(radius)..(u + radius + 1).min(w)] {
                    if m != l && part(m) && usize::from(m) <= n {
                        mark(a, usize::from(m) - 1, &mut f);
                    }
                }
            }
        }
    }
    for t in &mut f.touching {
        t.sort_unstable();
    }
    f
}

/// Labels at `1 / factor` the resolution: a pixel takes the part label most of its
/// sub-pixels show if any shows a part (ties to the lower label), else the label most of
/// them show. A part thus keeps every pixel it covers at all.
pub fn downsample(labels: &[u16], w: usize, h: usize, factor: usize) -> Vec<u16> {
    let (wo, ho) = (w / factor, h / factor);
    let mut out = vec![0u16; wo * ho];
    let mut seen: Vec<(u16, usize)> = Vec::with_capacity(factor * factor);
    for v in 0..ho {
        for u in 0..wo {
            seen.clear();
            for j in 0..factor {
                for &l in &labels[(v * factor + j) * w + u * factor..][..factor] {
                    match seen.iter_mut().find(|s| s.0 == l) {
                        Some(s) => s.1 += 1,
                        None => seen.push((l, 1)),
                    }
                }
            }
            let best = |parts: bool| {
                seen.iter()
                    .filter(|s| part(s.0) == parts)
                    .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
                    .map(|s| s.0)
            };
            out[v * wo + u] = best(true).or_else(|| best(false)).unwrap_or(0);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_within_radius_only() {
        // parts 1 and 2 two pixels apart on a row; part 3 far away
        let (w, h) = (10, 4);
        let mut l = vec![0u16; w * h];
        l[w + 1] = 1;
        l[w + 4] = 2;
        l[3 * w + 9] = 3;
        let f = label_facts(&l, w, h, 3, 2);
        assert!(f.touching[0].is_empty() && f.touching[1].is_empty());
        let f = label_facts(&l, w, h, 3, 3);
        assert_eq!(f.touching[0], vec![1]);
        assert_eq!(f.touching[1], vec![0]);
        assert!(f.touching[2].is_empty() && f.on_border[2] && !f.on_border[0]);
        assert_eq!(f.area, vec![1, 1, 1]);
    }

    #[test]
    fn downsample_keeps_parts() {
        let l = vec![0, 0, 5, 0, 0, 0, 0, 0xFFFE];
        assert_eq!(downsample(&l, 4, 2, 2), vec![0, 5]);
    }
}
