//! Image moments carried onto a horizontal plane of the table frame, where they are free of
//! perspective: a blob's centroid, principal axis and roundness in metres, at the height the
//! silhouette's outline (or a hole's rim) lies at.

use super::local_mask::Moments;
use crate::vision::TableView;

/// Half the step of the numerical Jacobian of the pixel-to-plane map, pixels.
const JACOBIAN_STEP_PX: f64 = 1.0;

/// The moments of a pixel set on the plane `z = height_m` of the table frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PlaneMoments {
    pub area_m2: f64,
    pub centre_m: [f64; 2],
    /// `[xx, xy, yy]`, square metres.
    pub cov_m2: [f64; 3],
}

impl PlaneMoments {
    /// Maps `m` (pixels of `view`) onto the plane at `height_m` through the local linear map
    /// at its centre; `None` when the rays miss the plane.
    pub fn of(m: &Moments, view: &TableView, height_m: f64) -> Option<PlaneMoments> {
        let (c, j) = local_jacobian(view, m.centre_px, height_m)?;
        let [a, b, d] = m.cov_px2;
        // J S J^T with S = [[a, b], [b, d]]
        let s = [[a, b], [b, d]];
        let mut js = [[0.0; 2]; 2];
        for r in 0..2 {
            for k in 0..2 {
                js[r][k] = j[r][0] * s[0][k] + j[r][1] * s[1][k];
            }
        }
        let cov = |r: usize, k: usize| js[r][0] * j[k][0] + js[r][1] * j[k][1];
        let det = (j[0][0] * j[1][1] - j[0][1] * j[1][0]).abs();
        Some(PlaneMoments {
            area_m2: m.area_px * det,
            centre_m: c,
            cov_m2: [cov(0, 0), cov(0, 1), cov(1, 1)],
        })
    }

    /// The direction of the largest second moment, radians in `(-pi/2, pi/2]`.
    pub fn axis_angle_rad(&self) -> f64 {
        let [a, b, d] = self.cov_m2;
        0.5 * (2.0 * b).atan2(a - d)
    }

    /// `(largest, smallest)` eigenvalue of the second moments.
    pub fn principal_m2(&self) -> (f64, f64) {
        let [a, b, d] = self.cov_m2;
        let mean = 0.5 * (a + d);
        let r = (0.25 * (a - d).powi(2) + b * b).sqrt();
        (mean + r, (mean - r).max(0.0))
    }

    /// `sqrt(largest / smallest)` second moment: 1 for a disc, a box's side ratio.
    pub fn elongation(&self) -> f64 {
        let (l, s) = self.principal_m2();
        if s > 0.0 {
            (l / s).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// `sqrt(smallest / largest)`: an ellipse's minor over major axis.
    pub fn roundness(&self) -> f64 {
        let (l, s) = self.principal_m2();
        if l > 0.0 { (s / l).sqrt() } else { 0.0 }
    }
}

/// The plane point of pixel `px` and the Jacobian `d(x, y) / d(u, v)` there.
pub(crate) fn local_jacobian(
    view: &TableView,
    px: [f64; 2],
    height_m: f64,
) -> Option<([f64; 2], [[f64; 2]; 2])> {
    let h = JACOBIAN_STEP_PX;
    let c = view.pixel_to_table(px, height_m)?;
    let up = view.pixel_to_table([px[0] + h, px[1]], height_m)?;
    let um = view.pixel_to_table([px[0] - h, px[1]], height_m)?;
    let vp = view.pixel_to_table([px[0], px[1] + h], height_m)?;
    let vm = view.pixel_to_table([px[0], px[1] - h], height_m)?;
    let j = [
        [(up[0] - um[0]) / (2.0 * h), (vp[0] - vm[0]) / (2.0 * h)],
        [(up[1] - um[1]) / (2.0 * h), (vp[1] - vm[1]) / (2.0 * h)],
    ];
    Some((c, j))
}

/// `a - b` wrapped into `(-pi/2, pi/2]`: the difference of two axis directions (lines).
pub(crate) fn axis_difference_rad(a: f64, b: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut d = (a - b) % pi;
    if d > pi / 2.0 {
        d -= pi;
    } else if d <= -pi / 2.0 {
        d += pi;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_differences_wrap_to_a_half_turn() {
        let pi = std::f64::consts::PI;
        assert!((axis_difference_rad(0.1, pi - 0.1) - 0.2).abs() < 1e-12);
        assert!((axis_difference_rad(-1.5, 1.5) - (pi - 3.0)).abs() < 1e-12);
        assert!(axis_difference_rad(0.3, 0.3).abs() < 1e-12);
    }

    #[test]
    fn an_ellipse_has_its_axis_and_roundness() {
        // semi-axes 2 and 1 turned by 0.4 rad: cov = R diag(4, 1) R^T / 4
        let (c, s) = (0.4f64.cos(), 0.4f64.sin());
        let (l1, l2) = (1.0, 0.25);
        let m = PlaneMoments {
            area_m2: 1.0,
            centre_m: [0.0, 0.0],
            cov_m2: [
                l1 * c * c + l2 * s * s,
                (l1 - l2) * c * s,
                l1 * s * s + l2 * c * c,
            ],
        };
        assert!((m.axis_angle_rad() - 0.4).abs() < 1e-12);
        assert!((m.roundness() - 0.5).abs() < 1e-12);
        assert!((m.elongation() - 2.0).abs() < 1e-12);
    }
}
