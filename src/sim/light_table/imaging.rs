//! What makes a real backlit image hard, applied to the supersampled labels of a scene:
//! a camera mount that is not where the hand-eye calibration says, anti-aliased edges (box
//! average of the supersampled render), an uneven backlight (vignetting and a smooth gain
//! field), an exposure that drifts from image to image, a slight blur, sensor noise, and
//! quantisation to `u8` (with clipping where the exposure saturates the backlight).

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::SimParams;
use super::arrangement::uniform;
use crate::vision::PinholeCamera;
use crate::vision::render::{LABEL_BACKLIGHT, LABEL_MARKER, LABEL_OUTSIDE, LABEL_WALL, Shading};

pub use crate::sim::optics::supersampled;

/// A random error of the camera mount, as a transform in the nominal optical frame:
/// `T_base_camera = T_base_tool0 * T_tool0_camera * error`.
pub fn mount_error(rng: &mut ChaCha8Rng, params: &SimParams) -> Isometry3<f64> {
    let t = params.mount_error_mm * 1e-3;
    let r = params.mount_error_deg.to_radians();
    let mut d = || uniform(rng, [-1.0, 1.0]);
    let xyz = [d() * t, d() * t, d() * t];
    let rpy = [d() * r, d() * r, d() * r];
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The per-image lighting and sensor state.
#[derive(Debug, Clone, PartialEq)]
pub struct Exposure {
    /// Global gain (changing daylight with the auto-gain off).
    pub gain: f64,
    /// Coefficients of the backlight's gain field over `x, y, x y, 2x^2-1, 2y^2-1` on the
    /// image normalised to `[-1, 1]^2`; their absolute sum is at most the field amplitude.
    pub field: [f64; 5],
    pub blur_sigma_px: f64,
    pub noise_sigma: f64,
}

impl Exposure {
    pub fn draw(rng: &mut ChaCha8Rng, params: &SimParams) -> Exposure {
        let gain = uniform(rng, params.exposure_gain);
        let c: [f64; 5] = std::array::from_fn(|_| uniform(rng, [-1.0, 1.0]));
        let sum: f64 = c.iter().map(|v| v.abs()).sum::<f64>().max(1e-12);
        let amp = params.backlight_field * uniform(rng, [0.5, 1.0]);
        Exposure {
            gain,
            field: c.map(|v| v * amp / sum),
            blur_sigma_px: uniform(rng, params.blur_sigma_px),
            noise_sigma: uniform(rng, params.noise_sigma),
        }
    }
}

/// The mono8 image of supersampled labels (`factor` x the image size): each pixel the mean
/// radiance of its sub-pixels (the backlight's modulated by the gain field), times the
/// exposure and the vignetting about the principal point, blurred, noisy, quantised.
pub fn develop(
    labels: &[u16],
    camera: &PinholeCamera,
    factor: usize,
    shading: &Shading,
    vignette: f64,
    e: &Exposure,
    rng: &mut ChaCha8Rng,
) -> Vec<u8> {
    let (w, h) = (camera.width_px as usize, camera.height_px as usize);
    let ws = w * factor;
    let level = |l: u16| -> f32 {
        f32::from(match l {
            LABEL_MARKER => shading.marker,
            LABEL_WALL => shading.wall_top,
            LABEL_OUTSIDE => shading.outside,
            _ => shading.part,
        })
    };
    let norm = 1.0 / (factor * factor) as f32;
    let bl = f32::from(shading.backlight);
    let (r0, cx, cy) = (0.5 * w as f64, camera.cx, camera.cy);
    // separable parts of the gain field and the vignetting
    let xs: Vec<(f64, f64, f64)> = (0..w)
        .map(|u| {
            let x = (u as f64 + 0.5) / w as f64 * 2.0 - 1.0;
            let dx = (u as f64 + 0.5 - cx) / r0;
            (x, 2.0 * x * x - 1.0, dx * dx)
        })
        .collect();
    let mut img = vec![0f32; w * h];
    for v in 0..h {
        let y = (v as f64 + 0.5) / h as f64 * 2.0 - 1.0;
        let dy = (v as f64 + 0.5 - cy) / r0;
        let (fy, dy2) = (e.field[1] * y + e.field[4] * (2.0 * y * y - 1.0), dy * dy);
        let row = &mut img[v * w..(v + 1) * w];
        for (u, out) in row.iter_mut().enumerate() {
            let (mut n_bl, mut other) = (0u32, 0f32);
            for j in 0..factor {
                let base = (v * factor + j) * ws + u * factor;
                for &l in &labels[base..base + factor] {
                    if l == LABEL_BACKLIGHT {
                        n_bl += 1;
                    } else {
                        other += level(l);
                    }
                }
            }
            let (x, x2, dx2) = xs[u];
            let field = 1.0 + e.field[0] * x + e.field[2] * x * y + e.field[3] * x2 + fy;
            let light = e.gain * (1.0 - vignette * (dx2 + dy2)).max(0.0);
            *out = ((n_bl as f32 * bl * field as f32 + other) * norm) * light as f32;
        }
    }
    blur_noise_quantise(&img, w, h, e, rng)
}

/// Separable Gaussian blur (kernel to 3 sigma, edges clamped), additive Gaussian noise
/// (Box-Muller), rounding and clipping to `0..=255`.
fn blur_noise_quantise(
    img: &[f32],
    w: usize,
    h: usize,
    e: &Exposure,
    rng: &mut ChaCha8Rng,
) -> Vec<u8> {
    let kernel = gaussian_kernel(e.blur_sigma_px);
    let r = kernel.len() / 2;
    let mut tmp = vec![0f32; w * h];
    for v in 0..h {
        let (src, dst) = (&img[v * w..(v + 1) * w], &mut tmp[v * w..(v + 1) * w]);
        for (u, d) in dst.iter_mut().enumerate() {
            let mut acc = 0.0;
            if u >= r && u + r < w {
                for (k, c) in kernel.iter().enumerate() {
                    acc += c * src[u + k - r];
                }
            } else {
                for (k, c) in kernel.iter().enumerate() {
                    acc += c * src[(u + k).saturating_sub(r).min(w - 1)];
                }
            }
            *d = acc;
        }
    }
    let sigma = e.noise_sigma as f32;
    let mut noise = NormalPairs::default();
    let mut out = vec![0u8; w * h];
    for v in 0..h {
        let rows: Vec<&[f32]> = (0..kernel.len())
            .map(|k| {
                let vv = (v + k).saturating_sub(r).min(h - 1);
                &tmp[vv * w..(vv + 1) * w]
            })
            .collect();
        let dst = &mut out[v * w..(v + 1) * w];
        for (u, d) in dst.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (c, row) in kernel.iter().zip(&rows) {
                acc += c * row[u];
            }
            // clamped first, so adding 0.5 and truncating rounds (and skips `roundf`)
            *d = ((acc + sigma * noise.next(rng)).clamp(0.0, 255.0) + 0.5) as u8;
        }
    }
    out
}

/// Normalised Gaussian weights out to `ceil(3 sigma)` (a single 1 for sigma <= 0).
fn gaussian_kernel(sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 || !sigma.is_finite() {
        return vec![1.0];
    }
    let r = (3.0 * sigma).ceil() as i64;
    let w: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f64 = w.iter().sum();
    w.iter().map(|v| (v / s) as f32).collect()
}

/// Standard normal samples two at a time (Box-Muller on 32-bit uniforms: plenty for sensor
/// noise, and half the RNG output of 64-bit ones).
#[derive(Default)]
struct NormalPairs {
    spare: Option<f32>,
}

impl NormalPairs {
    fn next(&mut self, rng: &mut ChaCha8Rng) -> f32 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let bits: u64 = rng.random();
        let a = ((bits >> 40) as f32 + 0.5) * (1.0 / (1u32 << 24) as f32);
        let b = ((bits & 0xFF_FFFF) as f32) * (1.0 / (1u32 << 24) as f32);
        let m = (-2.0 * a.ln()).sqrt();
        let (s, c) = (std::f32::consts::TAU * b).sin_cos();
        self.spare = Some(m * s);
        m * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn subpixel_centres_average_to_the_pixel_centre() {
        let cam = PinholeCamera {
            width_px: 64,
            height_px: 48,
            fx: 50.0,
            fy: 52.0,
            cx: 31.3,
            cy: 24.1,
            skew: 0.2,
            d: [-0.1, 0.02, 0.001, -0.001, 0.0],
        };
        let fine = supersampled(&cam, 2);
        for (u, v) in [(0u32, 0u32), (10, 7), (63, 47)] {
            let (x0, y0) = cam.undistort_pixel(&nalgebra::Point2::new(
                f64::from(u) + 0.5,
                f64::from(v) + 0.5,
            ));
            // the same ray, through the fine camera, lands on the centre of the 2x2 block
            let p = fine.project(&nalgebra::Point3::new(x0, y0, 1.0)).unwrap();
            assert!((p.x - f64::from(2 * u + 1)).abs() < 1e-9, "{p}");
            assert!((p.y - f64::from(2 * v + 1)).abs() < 1e-9, "{p}");
        }
    }

    #[test]
    fn noise_has_the_asked_spread() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut n = NormalPairs::default();
        let xs: Vec<f64> = (0..200_000).map(|_| f64::from(n.next(&mut rng))).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var.sqrt() - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
    }

    #[test]
    fn kernel_is_normalised() {
        let k = gaussian_kernel(0.7);
        assert_eq!(k.len(), 7);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }
}
