//! The dark/bright decision against the backlight, from the frame's histogram.
//!
//! **Rule.** `dark <=> grey <= level`, with `level = floor(FRACTION * backlight)` and
//! `backlight` the mode of the bright class: the histogram (smoothed over
//! `2 * MODE_HALF_WIDTH + 1` levels) is split in two by Otsu's criterion, and the most
//! populated smoothed level above the split is the lamp's grey.
//!
//! **Why not plain Otsu.** Otsu splits *any* histogram in two, so on a frame with nothing but
//! (noisy, vignetted) backlight it cuts through the lamp's own noise and returns thousands of
//! speckle "parts"; and its level moves with the share of dark pixels in view (walls, outside
//! of the table, how many parts lie there). The lamp itself is the stable reference: parts
//! block it (~0.1 of it in the rendered and real frames), the backlight falls off by at most
//! ~20 % towards the corners (vignetting), and sensor noise is a few grey levels, so a cut at
//! half of the lamp's level has a margin of tens of levels on both sides and does not depend
//! on what else is in view. Otsu is used only to find *which* mode is the lamp, where an
//! error of a few levels does not matter. The mode (not a high percentile) is used because
//! it ignores hot pixels and specular glints, and the smoothing keeps a broad vignetted
//! backlight from being represented by one noisy bin.

use super::{Mono8Image, SegmentError};

/// The cut, as a fraction of the backlight level (see the module doc).
pub const FRACTION: f64 = 0.5;
/// Below this the bright mode cannot be a working lamp (a quarter of full scale): error.
pub const MIN_BACKLIGHT: u8 = 64;
/// Half width (grey levels) of the box filter applied to the histogram before the mode.
pub const MODE_HALF_WIDTH: usize = 2;

/// The chosen cut of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Threshold {
    /// Grey level of the lamp (bright mode of the histogram).
    pub backlight: u8,
    /// Pixels at or below this grey level are dark (part, marker, wall, outside).
    pub level: u8,
}

impl Threshold {
    /// The cut for a histogram of grey levels (see the module doc); errors when the bright
    /// mode is below [`MIN_BACKLIGHT`] (including the empty histogram).
    pub fn from_histogram(hist: &[u64; 256]) -> Result<Threshold, SegmentError> {
        let split = otsu(hist);
        let mut smooth = [0u64; 256];
        for (l, s) in smooth.iter_mut().enumerate() {
            let lo = l.saturating_sub(MODE_HALF_WIDTH);
            let hi = (l + MODE_HALF_WIDTH).min(255);
            *s = hist[lo..=hi].iter().sum();
        }
        // the mode above the split; a one-level histogram has no split: its mode is the level
        let from = split.map_or(0, |t| t as usize + 1);
        let (mut backlight, mut best) = (0usize, 0u64);
        for (l, &s) in smooth.iter().enumerate().skip(from) {
            if s > best && hist[l] > 0 {
                (backlight, best) = (l, s);
            }
        }
        let backlight = backlight as u8;
        if best == 0 || backlight < MIN_BACKLIGHT {
            return Err(SegmentError::NoBacklight {
                level: backlight,
                min: MIN_BACKLIGHT,
            });
        }
        Ok(Threshold {
            backlight,
            level: (FRACTION * f64::from(backlight)).floor() as u8,
        })
    }

    /// [`Self::from_histogram`] of an image.
    pub fn of_image(img: &Mono8Image) -> Result<Threshold, SegmentError> {
        Threshold::from_histogram(&histogram(img.pixels()))
    }
}

/// Counts of each grey level. Four interleaved tables so consecutive equal pixels (most of
/// a backlit frame) do not serialise on one counter.
pub fn histogram(pixels: &[u8]) -> [u64; 256] {
    let mut h = [[0u32; 256]; 4];
    let mut out = [0u64; 256];
    // u32 counters are flushed every 2^30 chunks of 4 so they cannot overflow
    for block in pixels.chunks(1 << 30) {
        let mut chunks = block.chunks_exact(4);
        for c in &mut chunks {
            h[0][c[0] as usize] += 1;
            h[1][c[1] as usize] += 1;
            h[2][c[2] as usize] += 1;
            h[3][c[3] as usize] += 1;
        }
        for &p in chunks.remainder() {
            h[0][p as usize] += 1;
        }
        for (l, o) in out.iter_mut().enumerate() {
            *o += h.iter().map(|t| u64::from(t[l])).sum::<u64>();
        }
        h = [[0u32; 256]; 4];
    }
    out
}

/// Otsu's split: the level `t` maximising the between-class variance of `[0, t]` against
/// `(t, 255]` (the first maximum); `None` when no `t` leaves both classes populated.
pub fn otsu(hist: &[u64; 256]) -> Option<u8> {
    let n: u64 = hist.iter().sum();
    let total: f64 = hist
        .iter()
        .enumerate()
        .map(|(l, &c)| l as f64 * c as f64)
        .sum();
    let (mut n0, mut s0) = (0u64, 0.0f64);
    let mut best: Option<(u8, f64)> = None;
    for (t, &c) in hist.iter().enumerate().take(255) {
        n0 += c;
        s0 += t as f64 * c as f64;
        let n1 = n - n0;
        if n0 == 0 || n1 == 0 {
            continue;
        }
        let (w0, w1) = (n0 as f64, n1 as f64);
        let d = s0 / w0 - (total - s0) / w1;
        let var = w0 * w1 * d * d;
        if best.is_none_or(|(_, b)| var > b) {
            best = Some((t as u8, var));
        }
    }
    best.map(|(t, _)| t)
}
