//! The light table as one camera sees it: which pixel a table point lands on, and where the
//! ray through a pixel meets a horizontal plane at a known height above the table.
//!
//! Perception never trusts the camera's nominal mount (hand-eye calibration drifts, the paper's
//! cell had none): the four markers fix the camera's pose relative to the table frame, and
//! every image measurement goes to the table through that pose. Points above the table (a
//! hole's rim, a part's outline) are mapped at their own height, so perspective does not bias
//! them.

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector3};

use crate::cell::Cell;
use crate::vision::PinholeCamera;

/// One camera's view of the table frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableView {
    pub camera: PinholeCamera,
    /// The camera's optical frame in the table frame.
    pub t_table_camera: Isometry3<f64>,
}

impl TableView {
    /// The view of the camera on its nominal mount, with the robot at the image capture pose.
    pub fn nominal(cell: &Cell) -> TableView {
        TableView {
            camera: PinholeCamera::from_spec(&cell.file.camera),
            t_table_camera: cell.t_base_table.inverse()
                * cell.t_base_tool0_icp
                * cell.t_tool0_camera,
        }
    }

    /// The pixel (coordinates of [`PinholeCamera::project`]: pixel `(u, v)` spans
    /// `[u, u + 1) x [v, v + 1)`) of a table-frame point, or `None` behind the camera.
    pub fn table_to_pixel(&self, p_table_m: [f64; 3]) -> Option<[f64; 2]> {
        let p = Point3::from(p_table_m);
        let px = self
            .camera
            .project(&self.t_table_camera.inverse_transform_point(&p))?;
        Some([px.x, px.y])
    }

    /// Where the ray through pixel `px` meets the plane `z = height_m` of the table frame,
    /// or `None` when the ray runs parallel to it or meets it behind the camera.
    pub fn pixel_to_table(&self, px: [f64; 2], height_m: f64) -> Option<[f64; 2]> {
        let (x, y) = self.camera.undistort_pixel(&Point2::new(px[0], px[1]));
        let d = self.t_table_camera.rotation * Vector3::new(x, y, 1.0);
        let o = self.t_table_camera.translation.vector;
        if d.z.abs() < 1e-12 {
            return None;
        }
        let t = (height_m - o.z) / d.z;
        (t > 0.0 && t.is_finite()).then(|| [o.x + t * d.x, o.y + t * d.y])
    }

    /// The homography from undistorted pixels (`K` times normalised coordinates, the pixels
    /// a distortion-free lens would give) to table-frame metres on the plane `z = 0`,
    /// scaled so that its last entry is 1. `None` when the camera looks along the plane.
    pub fn homography_table_from_undistorted_px(&self) -> Option<Matrix3<f64>> {
        let t_camera_table = self.t_table_camera.inverse();
        let r = t_camera_table.rotation.to_rotation_matrix();
        let t = t_camera_table.translation.vector;
        let c = &self.camera;
        let k = Matrix3::new(c.fx, c.skew, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0);
        let m = Matrix3::from_columns(&[
            r.matrix().column(0).into_owned(),
            r.matrix().column(1).into_owned(),
            t,
        ]);
        let h = (k * m).try_inverse()?;
        (h[(2, 2)].abs() > 1e-15).then(|| h / h[(2, 2)])
    }

    /// The undistorted pixel of a distorted one (see
    /// [`Self::homography_table_from_undistorted_px`]).
    pub fn undistorted_pixel(&self, px: [f64; 2]) -> [f64; 2] {
        let c = &self.camera;
        let (x, y) = c.undistort_pixel(&Point2::new(px[0], px[1]));
        [c.fx * x + c.skew * y + c.cx, c.fy * y + c.cy]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view() -> TableView {
        let camera = PinholeCamera {
            width_px: 2448,
            height_px: 2048,
            fx: 2320.0,
            fy: 2320.0,
            cx: 1224.0,
            cy: 1024.0,
            skew: 0.0,
            d: [-0.08, 0.05, 0.0004, -0.0003, 0.0],
        };
        // looking down from 0.6 m, slightly tilted and turned
        let t_table_camera = Isometry3::new(
            Vector3::new(0.01, -0.02, 0.6),
            Vector3::new(std::f64::consts::PI + 0.02, 0.01, 0.3),
        );
        TableView {
            camera,
            t_table_camera,
        }
    }

    #[test]
    fn pixel_and_table_round_trip_at_any_height() {
        let v = view();
        for (p, h) in [
            ([0.1, 0.05], 0.0),
            ([-0.15, 0.12], 0.004),
            ([0.0, 0.0], 0.02),
        ] {
            let px = v.table_to_pixel([p[0], p[1], h]).unwrap();
            let back = v.pixel_to_table(px, h).unwrap();
            assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn homography_maps_undistorted_pixels_to_the_floor() {
        let v = view();
        let h = v.homography_table_from_undistorted_px().unwrap();
        for p in [[0.1, 0.05], [-0.18, -0.13], [0.18, 0.13]] {
            let px = v.undistorted_pixel(v.table_to_pixel([p[0], p[1], 0.0]).unwrap());
            let q = h * Vector3::new(px[0], px[1], 1.0);
            assert!((q.x / q.z - p[0]).abs() < 1e-9 && (q.y / q.z - p[1]).abs() < 1e-9);
        }
    }
}
