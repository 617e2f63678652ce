//! One reference silhouette: the part in one stable pose at one place and yaw on the table,
//! as the camera at the ICP sees it, cropped to its pixel box and packed; and the deviation
//! between two silhouettes that the resolution study (and the matcher) measure.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::BitMask;
use crate::geometry::TriMesh;
use crate::vision::render::Renderer;

/// An inclusive-exclusive pixel box: columns `u0..u0 + width`, rows `v0..v0 + height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelBox {
    pub u0: u32,
    pub v0: u32,
    pub width: u32,
    pub height: u32,
}

/// A silhouette: its tight pixel box, the mask cropped to it, the centroid and area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Silhouette {
    pub bbox: PixelBox,
    /// Centroid of the set pixels' centres, image pixel coordinates (pixel `(u, v)` has its
    /// centre at `(u + 0.5, v + 0.5)`, as in `PinholeCamera::project`).
    pub centre_px: [f64; 2],
    pub area_px: u32,
    /// The set pixels, `bbox.width` x `bbox.height`, pixel `(0, 0)` at `(bbox.u0, bbox.v0)`.
    pub mask: BitMask,
    /// The box touches the image border: part of the silhouette may be cut off.
    pub touches_border: bool,
}

impl Silhouette {
    /// The empty silhouette (a part out of view).
    pub fn empty() -> Silhouette {
        Silhouette {
            bbox: PixelBox {
                u0: 0,
                v0: 0,
                width: 0,
                height: 0,
            },
            centre_px: [f64::NAN; 2],
            area_px: 0,
            mask: BitMask::from_fn(0, 0, |_, _| false),
            touches_border: false,
        }
    }

    /// The pixels `set(i, j)` of a `width` x `height` window whose pixel `(0, 0)` is image
    /// pixel `(u0, v0)`, cropped to their tight box, with their centroid and area; empty
    /// when none is set. `touches_border` is left false for the caller to decide.
    pub fn from_window(
        u0: u32,
        v0: u32,
        width: u32,
        height: u32,
        set: impl Fn(u32, u32) -> bool,
    ) -> Silhouette {
        let (mut b, mut n, mut su, mut sv) = ([u32::MAX, 0, u32::MAX, 0], 0u64, 0.0, 0.0);
        for j in 0..height {
            for i in 0..width {
                if set(i, j) {
                    b = [b[0].min(i), b[1].max(i), b[2].min(j), b[3].max(j)];
                    n += 1;
                    su += f64::from(i);
                    sv += f64::from(j);
                }
            }
        }
        if n == 0 {
            return Silhouette::empty();
        }
        let (bw, bh) = (b[1] - b[0] + 1, b[3] - b[2] + 1);
        Silhouette {
            bbox: PixelBox {
                u0: u0 + b[0],
                v0: v0 + b[2],
                width: bw,
                height: bh,
            },
            centre_px: [
                f64::from(u0) + su / n as f64 + 0.5,
                f64::from(v0) + sv / n as f64 + 0.5,
            ],
            area_px: n as u32,
            mask: BitMask::from_fn(bw, bh, |x, y| set(b[0] + x, b[2] + y)),
            touches_border: false,
        }
    }
}

/// What is needed to render silhouettes: the camera (its renderer), the part, the camera's
/// pose relative to the table, and the stable poses' `T_table_part`.
pub struct SilhouetteRenderer<'a> {
    pub renderer: &'a Renderer,
    pub mesh: &'a TriMesh,
    pub t_camera_table: Isometry3<f64>,
    pub t_table_part: Vec<Isometry3<f64>>,
}

impl SilhouetteRenderer<'_> {
    /// `T_table_part` of stable pose `pose` at `(x, y)` (table frame, metres), turned by
    /// `yaw` about the vertical: `Translation(x, y, 0) * Rz(yaw) * T_table_part(stable)`.
    pub fn placed(&self, pose: usize, x_m: f64, y_m: f64, yaw_rad: f64) -> Isometry3<f64> {
        let place = Isometry3::from_parts(
            Translation3::new(x_m, y_m, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad),
        );
        place * self.t_table_part[pose]
    }

    /// The silhouette of stable pose `pose` placed so; empty when out of view.
    pub fn render(&self, pose: usize, x_m: f64, y_m: f64, yaw_rad: f64) -> Silhouette {
        let t = self.t_camera_table * self.placed(pose, x_m, y_m, yaw_rad);
        let Some(m) = self.renderer.render_part(self.mesh, &t) else {
            return Silhouette::empty();
        };
        let w = m.width;
        let mut sil = Silhouette::from_window(m.u0, m.v0, m.width, m.height, |i, j| {
            m.hit[(j * w + i) as usize]
        });
        let cam = self.renderer.camera();
        let b = &sil.bbox;
        sil.touches_border = sil.area_px > 0
            && (b.u0 == 0
                || b.v0 == 0
                || b.u0 + b.width >= cam.width_px
                || b.v0 + b.height >= cam.height_px);
        sil
    }
}

/// The offset of `b`'s mask in `a`'s mask (the `dx, dy` of [`BitMask::xor_count`]) that moves
/// `b`'s centroid to `a`'s, to the nearest pixel: `b`'s mask pixel `(i, j)` lies at image
/// `b.u0 + s + i` after the shift `s`, which is `a`'s mask pixel `b.u0 + s - a.u0 + i`.
pub fn centroid_offset(a: &Silhouette, b: &Silhouette) -> [i64; 2] {
    let s = [
        (a.centre_px[0] - b.centre_px[0]).round() as i64,
        (a.centre_px[1] - b.centre_px[1]).round() as i64,
    ];
    [
        i64::from(b.bbox.u0) + s[0] - i64::from(a.bbox.u0),
        i64::from(b.bbox.v0) + s[1] - i64::from(a.bbox.v0),
    ]
}

/// How much `b` differs from `a`: the fewest pixels set in exactly one of them, over the
/// integer shifts of `b` within one pixel of the shift that best aligns the centroids,
/// relative to `a`'s area. This is what a matcher computes after centring a reference on a
/// blob; the one-pixel search absorbs the rounding of the centroid shift. 1 when `a` is empty.
pub fn deviation(a: &Silhouette, b: &Silhouette) -> f64 {
    if a.area_px == 0 {
        return 1.0;
    }
    if b.area_px == 0 {
        return 1.0;
    }
    let [dx, dy] = centroid_offset(a, b);
    let mut best = u32::MAX;
    for ey in -1..=1 {
        for ex in -1..=1 {
            best = best.min(a.mask.xor_count(&b.mask, dx + ex, dy + ey));
        }
    }
    f64::from(best) / f64::from(a.area_px)
}
