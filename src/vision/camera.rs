//! A pinhole camera with Brown-Conrady (plumb_bob) distortion, exactly as ROS'
//! sensor_msgs/CameraInfo and OpenCV define it.
//!
//! A point `(X, Y, Z)` in the optical frame (z forward, x right, y down) goes to normalised
//! coordinates `x = X/Z, y = Y/Z`, is distorted with `r^2 = x^2 + y^2`:
//! `x' = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)`,
//! `y' = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y`,
//! and lands on pixel `u = fx x' + s y' + cx, v = fy y' + cy`.

use nalgebra::{Point2, Point3, Vector3};

use crate::config::schema::CameraSpec;

/// Newton iterations when undistorting; converges to 1e-12 px well within this for lenses
/// whose distortion is invertible over the image.
const UNDISTORT_ITERATIONS: usize = 20;

/// Intrinsics and distortion of one camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    pub width_px: u32,
    pub height_px: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub skew: f64,
    /// `[k1, k2, p1, p2, k3]` (CameraInfo `D`, plumb_bob).
    pub d: [f64; 5],
}

impl PinholeCamera {
    /// The camera of a cell file (already validated).
    pub fn from_spec(spec: &CameraSpec) -> PinholeCamera {
        let k = spec.k_px;
        PinholeCamera {
            width_px: spec.width_px,
            height_px: spec.height_px,
            fx: k[0],
            skew: k[1],
            cx: k[2],
            fy: k[4],
            cy: k[5],
            d: spec.d,
        }
    }

    /// Distorts normalised coordinates.
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.d;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// The pixel of a point in the optical frame, or `None` behind the camera.
    ///
    /// ```
    /// use pickcell::vision::PinholeCamera;
    /// let cam = PinholeCamera { width_px: 640, height_px: 480, fx: 500.0, fy: 500.0, cx: 320.0, cy: 240.0, skew: 0.0, d: [0.0; 5] };
    /// let px = cam.project(&nalgebra::Point3::new(0.1, 0.0, 1.0)).unwrap();
    /// assert!((px.x - 370.0).abs() < 1e-12 && (px.y - 240.0).abs() < 1e-12);
    /// ```
    pub fn project(&self, p_cam: &Point3<f64>) -> Option<Point2<f64>> {
        if p_cam.z.is_nan() || p_cam.z <= 0.0 {
            return None;
        }
        let (xd, yd) = self.distort(p_cam.x / p_cam.z, p_cam.y / p_cam.z);
        Some(Point2::new(
            self.fx * xd + self.skew * yd + self.cx,
            self.fy * yd + self.cy,
        ))
    }

    /// Normalised undistorted coordinates of a pixel (inverse of [`Self::project`] up to
    /// depth), by Newton's method on the distortion.
    pub fn undistort_pixel(&self, px: &Point2<f64>) -> (f64, f64) {
        let yd = (px.y - self.cy) / self.fy;
        let xd = (px.x - self.cx - self.skew * yd) / self.fx;
        let [k1, k2, p1, p2, k3] = self.d;
        let (mut x, mut y) = (xd, yd);
        for _ in 0..UNDISTORT_ITERATIONS {
            let (fx, fy) = self.distort(x, y);
            let (ex, ey) = (fx - xd, fy - yd);
            // 1e-13 of normalised coordinates is ~2e-10 px at any focal length in use
            if ex.abs() < 1e-13 && ey.abs() < 1e-13 {
                break;
            }
            // the distortion's Jacobian, in closed form
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2); // d radial / d r2
            let j11 = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
            let j12 = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
            let j21 = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
            let j22 = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
            let det = j11 * j22 - j12 * j21;
            if det.abs() < 1e-12 {
                break;
            }
            x -= (j22 * ex - j12 * ey) / det;
            y -= (-j21 * ex + j11 * ey) / det;
        }
        (x, y)
    }

    /// The unit ray (optical frame) through a pixel.
    pub fn ray(&self, px: &Point2<f64>) -> Vector3<f64> {
        let (x, y) = self.undistort_pixel(px);
        Vector3::new(x, y, 1.0).normalize()
    }

    /// Whether a pixel lies inside the image, at least `border_px` from its edges.
    pub fn contains(&self, px: &Point2<f64>, border_px: f64) -> bool {
        px.x >= border_px
            && px.y >= border_px
            && px.x <= f64::from(self.width_px) - border_px
            && px.y <= f64::from(self.height_px) - border_px
    }
}
