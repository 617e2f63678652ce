//! [`BitMask`]: a binary silhouette packed 64 pixels to a word, so that comparing two
//! silhouettes (the matcher's inner loop, paper 6.1) is a few AND + popcount per row instead of
//! a byte per pixel.

use serde::{Deserialize, Serialize};

use super::ReferenceError;

/// A `width` x `height` binary image. Row `y` is `words_per_row` words; pixel `x` is bit
/// `x % 64` (least significant first) of word `x / 64`. Bits beyond `width` are zero, which
/// the shifted comparisons rely on, and the count of set pixels is kept.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawBitMask")]
pub struct BitMask {
    width: u32,
    height: u32,
    words_per_row: u32,
    words: Vec<u64>,
    ones: u32,
}

/// The serialised form, checked on the way in so that a corrupt file cannot make a mask
/// whose rows are short (which would panic on access).
#[derive(Deserialize)]
struct RawBitMask {
    width: u32,
    height: u32,
    words_per_row: u32,
    words: Vec<u64>,
    ones: u32,
}

impl TryFrom<RawBitMask> for BitMask {
    type Error = ReferenceError;

    fn try_from(r: RawBitMask) -> Result<BitMask, ReferenceError> {
        let wpr = r.width.div_ceil(64);
        if r.words_per_row != wpr || r.words.len() as u64 != u64::from(wpr) * u64::from(r.height) {
            return Err(ReferenceError::Mask(format!(
                "{} words for {} x {} pixels",
                r.words.len(),
                r.width,
                r.height
            )));
        }
        let m = BitMask {
            width: r.width,
            height: r.height,
            words_per_row: wpr,
            words: r.words,
            ones: 0,
        };
        let pad = m.width % 64;
        if pad != 0 {
            let extra = !0u64 << pad;
            if m.rows().any(|row| row[wpr as usize - 1] & extra != 0) {
                return Err(ReferenceError::Mask("bits set beyond the width".into()));
            }
        }
        let ones = m.recount();
        if ones != r.ones {
            return Err(ReferenceError::Mask(format!(
                "{} pixels set, {} recorded",
                ones, r.ones
            )));
        }
        Ok(BitMask { ones, ..m })
    }
}

impl BitMask {
    /// A mask whose pixel `(x, y)` is `f(x, y)`.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(u32, u32) -> bool) -> BitMask {
        let wpr = width.div_ceil(64);
        let mut words = vec![0u64; wpr as usize * height as usize];
        for y in 0..height {
            for x in 0..width {
                if f(x, y) {
                    words[(y * wpr + x / 64) as usize] |= 1 << (x % 64);
                }
            }
        }
        let mut m = BitMask {
            width,
            height,
            words_per_row: wpr,
            words,
            ones: 0,
        };
        m.ones = m.recount();
        m
    }

    fn recount(&self) -> u32 {
        self.words.iter().map(|w| w.count_ones()).sum()
    }

    fn rows(&self) -> impl Iterator<Item = &[u64]> {
        // max(1): chunks_exact(0) panics; a zero-width mask has no words anyway
        self.words.chunks_exact(self.words_per_row.max(1) as usize)
    }

    fn row(&self, y: u32) -> &[u64] {
        let w = self.words_per_row as usize;
        &self.words[y as usize * w..(y as usize + 1) * w]
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The number of set pixels.
    pub fn count_ones(&self) -> u32 {
        self.ones
    }

    /// Pixel `(x, y)`; false outside the mask.
    pub fn get(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return false;
        }
        (self.row(y as u32)[(x / 64) as usize] >> (x % 64)) & 1 == 1
    }

    /// Heap bytes of the packed pixels.
    pub fn heap_bytes(&self) -> usize {
        self.words.len() * 8
    }

    /// The number of pixels set in both masks when `other`'s pixel `(x, y)` lies on this
    /// mask's pixel `(x + dx, y + dy)`. Each row costs one shifted word pair, an AND and a
    /// popcount per 64 pixels of overlap.
    pub fn and_count(&self, other: &BitMask, dx: i64, dy: i64) -> u32 {
        let y0 = dy.max(0);
        let y1 = (i64::from(self.height)).min(i64::from(other.height) + dy);
        let x0 = dx.max(0);
        let x1 = (i64::from(self.width)).min(i64::from(other.width) + dx);
        if y0 >= y1 || x0 >= x1 {
            return 0;
        }
        let (k0, k1) = (x0 / 64, (x1 + 63) / 64);
        let mut n = 0;
        for y in y0..y1 {
            let a = self.row(y as u32);
            let b = other.row((y - dy) as u32);
            for k in k0..k1 {
                n += (a[k as usize] & bits_from(b, 64 * k - dx)).count_ones();
            }
        }
        n
    }

    /// The number of pixels set in exactly one of the masks, `other` placed as in
    /// [`Self::and_count`] (pixels of either mask outside the other count as differences).
    pub fn xor_count(&self, other: &BitMask, dx: i64, dy: i64) -> u32 {
        self.ones + other.ones - 2 * self.and_count(other, dx, dy)
    }
}

/// 64 pixels of a row from pixel `start` on (pixels outside the row are zero).
#[inline]
fn bits_from(row: &[u64], start: i64) -> u64 {
    let word = |i: i64| {
        if i >= 0 && (i as usize) < row.len() {
            row[i as usize]
        } else {
            0
        }
    };
    let (q, r) = (start.div_euclid(64), start.rem_euclid(64));
    if r == 0 {
        word(q)
    } else {
        (word(q) >> r) | (word(q + 1) << (64 - r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(w: u32, h: u32, seed: u32) -> BitMask {
        BitMask::from_fn(w, h, |x, y| {
            (x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503) ^ seed) % 7 < 3
        })
    }

    #[test]
    fn shifted_counts_equal_a_pixel_by_pixel_count() {
        let a = pattern(150, 37, 1);
        let b = pattern(70, 41, 2);
        for (dx, dy) in [
            (0, 0),
            (1, 0),
            (-1, 3),
            (63, -5),
            (64, 2),
            (65, 1),
            (-70, 0),
            (149, 36),
        ] {
            let mut and = 0;
            for y in 0..41 {
                for x in 0..70 {
                    if b.get(x, y) && a.get(x + dx, y + dy) {
                        and += 1;
                    }
                }
            }
            assert_eq!(a.and_count(&b, dx, dy), and, "{dx} {dy}");
            assert_eq!(
                a.xor_count(&b, dx, dy),
                a.count_ones() + b.count_ones() - 2 * and
            );
        }
        assert_eq!(a.xor_count(&a, 0, 0), 0);
    }

    #[test]
    fn corrupt_serialised_masks_are_refused() {
        let raw = |w, h, words: Vec<u64>, ones| RawBitMask {
            width: w,
            height: h,
            words_per_row: u32::div_ceil(w, 64),
            words,
            ones,
        };
        assert!(BitMask::try_from(raw(10, 2, vec![1, 2], 2)).is_ok());
        assert!(BitMask::try_from(raw(10, 2, vec![1], 1)).is_err());
        assert!(BitMask::try_from(raw(10, 2, vec![1 << 12, 0], 1)).is_err());
        assert!(BitMask::try_from(raw(10, 2, vec![3, 0], 1)).is_err());
    }
}
