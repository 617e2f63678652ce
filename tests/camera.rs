//! The pinhole camera with plumb_bob distortion against its defining formulas.

use nalgebra::{Point2, Point3};
use pickcell::config::default_cell_file;
use pickcell::vision::PinholeCamera;

fn camera() -> PinholeCamera {
    PinholeCamera::from_spec(&default_cell_file().unwrap().camera)
}

#[test]
fn projection_follows_the_camera_info_formulas() {
    let cam = camera();
    // on the optical axis: the principal point, whatever the distortion
    let c = cam.project(&Point3::new(0.0, 0.0, 0.5)).unwrap();
    assert!((c.x - cam.cx).abs() < 1e-12 && (c.y - cam.cy).abs() < 1e-12);
    // off axis: the formula written out by hand
    let (x, y) = (0.12, -0.07);
    let [k1, k2, p1, p2, k3] = cam.d;
    let r2: f64 = x * x + y * y;
    let radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
    let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    let px = cam.project(&Point3::new(x * 2.0, y * 2.0, 2.0)).unwrap();
    assert!((px.x - (cam.fx * xd + cam.cx)).abs() < 1e-9);
    assert!((px.y - (cam.fy * yd + cam.cy)).abs() < 1e-9);
    assert!(cam.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
}

#[test]
fn undistortion_inverts_projection_over_the_whole_image() {
    let cam = camera();
    for i in 0..=24 {
        for j in 0..=20 {
            let px = Point2::new(
                f64::from(cam.width_px) * i as f64 / 24.0,
                f64::from(cam.height_px) * j as f64 / 20.0,
            );
            let ray = cam.ray(&px);
            let back = cam.project(&Point3::from(ray * 0.7)).unwrap();
            assert!(
                (back - px).norm() < 1e-6,
                "pixel {px:?} came back as {back:?}"
            );
        }
    }
}
