//! A canvas with a depth buffer, flat-shaded triangles under an orthographic view, rectangles
//! and a 3x5 pixel font for numbers. Enough for debug pictures; nothing here is on a hot path.

use image::{Rgb, RgbImage};
use nalgebra::{Point3, Vector3};

/// An RGB picture with a depth buffer (larger depth is farther from the viewer).
pub struct Canvas {
    pub image: RgbImage,
    depth: Vec<f64>,
    /// Triangles are drawn only inside this rectangle: x0, y0, x1, y1 (exclusive).
    clip: (i64, i64, i64, i64),
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Canvas {
        Canvas {
            image: RgbImage::from_pixel(width, height, Rgb(background)),
            depth: vec![f64::INFINITY; (width as usize) * (height as usize)],
            clip: (0, 0, i64::from(width), i64::from(height)),
        }
    }

    /// Restricts triangles to the rectangle from (x0, y0) to (x1, y1), exclusive.
    pub fn set_clip(&mut self, x0: i64, y0: i64, x1: i64, y1: i64) {
        let (w, h) = (
            i64::from(self.image.width()),
            i64::from(self.image.height()),
        );
        self.clip = (
            x0.clamp(0, w),
            y0.clamp(0, h),
            x1.clamp(0, w),
            y1.clamp(0, h),
        );
    }

    /// A filled rectangle (clipped to the canvas), drawn over everything.
    pub fn rect(&mut self, x0: i64, y0: i64, w: i64, h: i64, colour: [u8; 3]) {
        let (width, height) = (
            i64::from(self.image.width()),
            i64::from(self.image.height()),
        );
        for y in y0.max(0)..(y0 + h).min(height) {
            for x in x0.max(0)..(x0 + w).min(width) {
                self.image.put_pixel(x as u32, y as u32, Rgb(colour));
            }
        }
    }

    /// A triangle given in screen coordinates (x right, y down, z depth), filled with
    /// `colour` where it is nearer than what is already drawn.
    pub fn triangle(&mut self, p: [Point3<f64>; 3], colour: [u8; 3]) {
        let width = i64::from(self.image.width());
        if p.iter()
            .any(|v| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()))
        {
            return;
        }
        let (cx0, cy0, cx1, cy1) = self.clip;
        let lo = |f: fn(&Point3<f64>) -> f64| {
            p.iter().map(f).fold(f64::INFINITY, f64::min).floor() as i64
        };
        let hi = |f: fn(&Point3<f64>) -> f64| {
            p.iter().map(f).fold(f64::NEG_INFINITY, f64::max).ceil() as i64
        };
        let (min_x, max_x) = (lo(|v| v.x).max(cx0), hi(|v| v.x).min(cx1 - 1));
        let (min_y, max_y) = (lo(|v| v.y).max(cy0), hi(|v| v.y).min(cy1 - 1));
        let area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
        if area.abs() < 1e-12 {
            return;
        }
        for y in min_y..=max_y {
            for x in min_x..=max_x {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((p[1].x - px) * (p[2].y - py) - (p[2].x - px) * (p[1].y - py)) / area;
                let w1 = ((p[2].x - px) * (p[0].y - py) - (p[0].x - px) * (p[2].y - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p[0].z + w1 * p[1].z + w2 * p[2].z;
                let i = (y * width + x) as usize;
                if z < self.depth[i] {
                    self.depth[i] = z;
                    self.image.put_pixel(x as u32, y as u32, Rgb(colour));
                }
            }
        }
    }

    /// A line from `a` to `b` (pixel coordinates), `width` pixels thick, drawn over
    /// everything and clipped to the canvas.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], width: i64, colour: [u8; 3]) {
        if !(a.iter().chain(&b).all(|v| v.is_finite())) {
            return;
        }
        let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as i64).clamp(1, 100_000);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            self.rect(
                x as i64 - width / 2,
                y as i64 - width / 2,
                width,
                width,
                colour,
            );
        }
    }

    /// `text` (digits, `.`, `%`, `#`, space) at (x, y), each font pixel `scale` pixels wide.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: i64, colour: [u8; 3]) {
        for (k, c) in text.chars().enumerate() {
            let glyph = glyph(c);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..3 {
                    if bits & (0b100 >> col) != 0 {
                        self.rect(
                            x + (k as i64 * 4 + col) * scale,
                            y + row as i64 * scale,
                            scale,
                            scale,
                            colour,
                        );
                    }
                }
            }
        }
    }
}

/// Lambert shade of a face with unit `normal` under a light from `light` (unit), as a colour.
pub fn shade(base: [u8; 3], normal: &Vector3<f64>, light: &Vector3<f64>) -> [u8; 3] {
    let k = 0.35 + 0.65 * normal.dot(light).abs();
    base.map(|c| (f64::from(c) * k).round().clamp(0.0, 255.0) as u8)
}

/// 3x5 bitmaps, rows top to bottom, bit 2 = left column.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        '.' => [0b000, 0b000, 0b000, 0b000, 0b010],
        '%' => [0b101, 0b001, 0b010, 0b100, 0b101],
        '#' => [0b101, 0b111, 0b101, 0b111, 0b101],
        'm' => [0b000, 0b000, 0b111, 0b111, 0b101],
        _ => [0; 5],
    }
}
