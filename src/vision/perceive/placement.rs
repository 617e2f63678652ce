//! A part's place on the table (position and yaw of a stable pose, as the reference database
//! grids it), and the image-to-image map between two places seen by two views: what lets an
//! observed blob be laid over a reference silhouette rendered elsewhere, by another camera.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::vision::TableView;

/// Position (table frame, metres) and yaw about the vertical of a stable pose:
/// `T_table_part = Translation(x, y, 0) * Rz(yaw) * T_table_part(stable pose)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
}

impl Placement {
    /// `Translation(x, y, 0) * Rz(yaw)`: what carries a stable pose's `T_table_part` here.
    pub fn t_table_place(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x_m, self.y_m, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw_rad),
        )
    }

    /// Where the point `p` (table frame) of a part placed at `self` lies when the part is
    /// placed at `to` instead.
    pub fn carry(&self, to: &Placement, p: [f64; 2]) -> [f64; 2] {
        let (s0, c0) = self.yaw_rad.sin_cos();
        let (dx, dy) = (p[0] - self.x_m, p[1] - self.y_m);
        let q = [c0 * dx + s0 * dy, -s0 * dx + c0 * dy];
        let (s1, c1) = to.yaw_rad.sin_cos();
        [
            to.x_m + c1 * q[0] - s1 * q[1],
            to.y_m + s1 * q[0] + c1 * q[1],
        ]
    }
}

/// An affine map of pixels, `p' = A p + b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Affine2 {
    pub a: [[f64; 2]; 2],
    pub b: [f64; 2],
}

impl Affine2 {
    #[inline]
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.a[0][0] * p[0] + self.a[0][1] * p[1] + self.b[0],
            self.a[1][0] * p[0] + self.a[1][1] * p[1] + self.b[1],
        ]
    }

    /// The least-squares affine map of `from[i]` to `to[i]` (at least three points not on
    /// a line); `None` when they are degenerate.
    pub fn fit(from: &[[f64; 2]], to: &[[f64; 2]]) -> Option<Affine2> {
        if from.len() < 3 || from.len() != to.len() {
            return None;
        }
        // centre for conditioning
        let n = from.len() as f64;
        let c = from
            .iter()
            .fold([0.0, 0.0], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
        let mut m = Matrix3::zeros();
        let mut rx = Vector3::zeros();
        let mut ry = Vector3::zeros();
        for (p, q) in from.iter().zip(to) {
            let x = Vector3::new(p[0] - c[0], p[1] - c[1], 1.0);
            m += x * x.transpose();
            rx += x * q[0];
            ry += x * q[1];
        }
        let inv = m.try_inverse()?;
        let (sx, sy) = (inv * rx, inv * ry);
        let a = [[sx[0], sx[1]], [sy[0], sy[1]]];
        let b = [
            sx[2] - a[0][0] * c[0] - a[0][1] * c[1],
            sy[2] - a[1][0] * c[0] - a[1][1] * c[1],
        ];
        Some(Affine2 { a, b })
    }
}

/// The map from pixels of `from_view` showing a part placed at `from` to the pixels of
/// `to_view` showing the same part placed at `to`, for points on the plane `z = height_m`;
/// fitted as an affine map over a square of `half_size_px` around `centre_px` (the exact map
/// is a composition of two lens models and two plane homographies, near-affine over a part).
pub(crate) fn pixel_map(
    from_view: &TableView,
    from: &Placement,
    to_view: &TableView,
    to: &Placement,
    height_m: f64,
    centre_px: [f64; 2],
    half_size_px: f64,
) -> Option<Affine2> {
    let h = half_size_px.max(2.0);
    let mut src = Vec::with_capacity(9);
    let mut dst = Vec::with_capacity(9);
    for (i, j) in [
        (0.0, 0.0),
        (-1.0, -1.0),
        (1.0, -1.0),
        (-1.0, 1.0),
        (1.0, 1.0),
        (0.0, -1.0),
        (0.0, 1.0),
        (-1.0, 0.0),
        (1.0, 0.0),
    ] {
        let p = [centre_px[0] + i * h, centre_px[1] + j * h];
        let t = from_view.pixel_to_table(p, height_m)?;
        let t2 = from.carry(to, t);
        let q = to_view.table_to_pixel([t2[0], t2[1], height_m])?;
        src.push(p);
        dst.push(q);
    }
    Affine2::fit(&src, &dst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_affine_map_is_recovered_from_its_points() {
        let truth = Affine2 {
            a: [[0.99, -0.02], [0.03, 1.01]],
            b: [12.5, -3.25],
        };
        let from = [[0.0, 0.0], [100.0, 5.0], [20.0, 80.0], [55.0, 60.0]];
        let to: Vec<_> = from.iter().map(|p| truth.apply(*p)).collect();
        let fit = Affine2::fit(&from, &to).unwrap();
        for p in [[10.0, 10.0], [1000.0, -400.0]] {
            let (a, b) = (fit.apply(p), truth.apply(p));
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
        }
        assert!(Affine2::fit(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], &to[..3]).is_none());
    }

    #[test]
    fn carrying_a_point_turns_it_with_the_part() {
        let from = Placement {
            x_m: 0.1,
            y_m: 0.0,
            yaw_rad: 0.0,
        };
        let to = Placement {
            x_m: 0.0,
            y_m: 0.2,
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        let p = from.carry(&to, [0.11, 0.0]);
        assert!((p[0] - 0.0).abs() < 1e-12 && (p[1] - 0.21).abs() < 1e-12);
    }
}
