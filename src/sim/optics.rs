//! What a real camera adds to the renderer's exact, point-sampled frames: a mount a little off
//! its nominal pose, pixels that integrate light over their area (rendering at `factor`
//! times the resolution and box-averaging), lens blur and exposure. Used to test and bench
//! the marker detection against the true projections of the marker centres.

use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::vision::PinholeCamera;

/// The camera `factor` times finer: pixel `(U, V)` of it covers `[U, U + 1) / factor` of the
/// original's pixel coordinates (the same convention scaled, so the sub-pixel centres of a
/// `factor x factor` block average to the original pixel's centre), same distortion.
pub fn supersampled(camera: &PinholeCamera, factor: u32) -> PinholeCamera {
    let f = f64::from(factor);
    PinholeCamera {
        width_px: camera.width_px * factor,
        height_px: camera.height_px * factor,
        fx: camera.fx * f,
        fy: camera.fy * f,
        cx: camera.cx * f,
        cy: camera.cy * f,
        skew: camera.skew * f,
        d: camera.d,
    }
}

/// Averages `factor x factor` blocks of a `w x h` (fine) mono8 image: the coarse image,
/// `(w / factor) x (h / factor)`, in grey levels as `f32`.
pub fn box_down(pixels: &[u8], w: u32, h: u32, factor: u32) -> Vec<f32> {
    let (f, w, h) = (factor.max(1) as usize, w as usize, h as usize);
    let (cw, ch) = (w / f, h / f);
    let mut out = vec![0.0f32; cw * ch];
    for v in 0..ch * f {
        let row = &pixels[v * w..v * w + cw * f];
        let o = &mut out[(v / f) * cw..(v / f + 1) * cw];
        for (k, px) in row.chunks_exact(f).enumerate() {
            o[k] += px.iter().map(|&p| f32::from(p)).sum::<f32>();
        }
    }
    let n = (f * f) as f32;
    out.iter_mut().for_each(|p| *p /= n);
    out
}

/// Separable Gaussian blur of standard deviation `sigma_px` (kernel to 3 sigma, edges
/// clamped), in place.
pub fn gaussian_blur(img: &mut [f32], w: u32, h: u32, sigma_px: f64) {
    let (w, h) = (w as usize, h as usize);
    if sigma_px <= 0.0 || w == 0 || h == 0 {
        return;
    }
    let r = (3.0 * sigma_px).ceil() as isize;
    let mut k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp() as f32)
        .collect();
    let s: f32 = k.iter().sum();
    k.iter_mut().for_each(|x| *x /= s);
    let mut tmp = vec![0.0f32; w * h];
    for v in 0..h {
        for u in 0..w {
            tmp[v * w + u] = (-r..=r)
                .zip(&k)
                .map(|(i, kk)| kk * img[v * w + (u as isize + i).clamp(0, w as isize - 1) as usize])
                .sum();
        }
    }
    for v in 0..h {
        for u in 0..w {
            img[v * w + u] = (-r..=r)
                .zip(&k)
                .map(|(i, kk)| kk * tmp[(v as isize + i).clamp(0, h as isize - 1) as usize * w + u])
                .sum();
        }
    }
}

/// Grey levels times an exposure `gain`, rounded and clamped to mono8.
pub fn expose(img: &[f32], gain: f64) -> Vec<u8> {
    img.iter()
        .map(|&p| (f64::from(p) * gain).round().clamp(0.0, 255.0) as u8)
        .collect()
}

/// A mount error: a translation of uniformly random direction and length up to
/// `max_translation_m`, and a rotation about a uniformly random axis by up to
/// `max_rotation_rad` (to be applied as `T_tool0_camera * error`).
pub fn mount_error(
    rng: &mut ChaCha8Rng,
    max_translation_m: f64,
    max_rotation_rad: f64,
) -> Isometry3<f64> {
    let mut dir = || loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            break v / n;
        }
    };
    let (t, a) = (dir(), dir());
    let (lt, la) = (
        rng.random_range(0.0..=max_translation_m),
        rng.random_range(0.0..=max_rotation_rad),
    );
    Isometry3::new(t * lt, a * la)
}
