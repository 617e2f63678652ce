//! The camera pose relative to the table from the four marker centres.
//!
//! **Method.** The centres are undistorted with the known intrinsics, and the normalised DLT
//! (Hartley: both point sets centred and scaled to a mean distance of sqrt 2, so the
//! 8x9 system is well conditioned) gives the homography `H ~ K [r1 r2 t]` from the table
//! plane to undistorted pixels. `K^-1 H`, scaled so that `r1` and `r2` have unit length on
//! average and the table lies in front of the camera, gives a rotation (made orthonormal by
//! SVD, `R = U V^T`) and the translation. That pose is only as good as the four points
//! and the linear fit allow, and it ignores that the noise lives in *distorted* pixels, so it
//! is refined by Levenberg-Marquardt on the reprojection error through the full distortion
//! model (six parameters, eight residuals, a forward-difference Jacobian: a few dozen
//! projections per iteration, microseconds).
//!
//! **Perspective bias.** The centroid of a projected disc is not the projection of its
//! centre (the near half of a tilted disc, or the half a lens stretches more, looks larger).
//! [`disc_centroid_px`] computes, for the current pose, the centroid of the disc's image,
//! which is what the grey-level centre measures; the difference to the projected centre is
//! subtracted from the measurement before the pose is estimated again.

use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Point2, Point3, Rotation3, SMatrix, SVector,
    Translation3, UnitQuaternion, Vector3,
};

use crate::vision::{PinholeCamera, TableView};

/// Iterations of Levenberg-Marquardt (it converges in a handful from the DLT pose).
const LM_ITERATIONS: usize = 50;

/// The homography mapping `src[i]` to `dst[i]` (normalised DLT), `None` when the points are
/// degenerate (three nearly collinear on either side, or not finite).
pub(crate) fn homography_dlt(src: &[[f64; 2]; 4], dst: &[[f64; 2]; 4]) -> Option<Matrix3<f64>> {
    let (ts, s) = normalise(src)?;
    let (td, d) = normalise(dst)?;
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    for i in 0..4 {
        let ([x, y], [xp, yp]) = (s[i], d[i]);
        let r0 = [-x, -y, -1.0, 0.0, 0.0, 0.0, xp * x, xp * y, xp];
        let r1 = [0.0, 0.0, 0.0, -x, -y, -1.0, yp * x, yp * y, yp];
        for j in 0..9 {
            a[(2 * i, j)] = r0[j];
            a[(2 * i + 1, j)] = r1[j];
        }
    }
    // row 8 stays zero: the 9x9 SVD then has the null vector of the 8x9 system in V
    let svd = a.try_svd(false, true, 1e-14, 200)?;
    let v_t = svd.v_t?;
    let sv = svd.singular_values;
    let mut order: Vec<usize> = (0..9).collect();
    order.sort_by(|&i, &j| sv[i].total_cmp(&sv[j]));
    // a second (near) zero singular value: a family of homographies fits (collinear points)
    let unique = sv[order[1]] > 1e-8 * sv[order[8]];
    if !unique {
        return None;
    }
    let h = v_t.row(order[0]);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    // a singular H maps the plane onto a line: the best fit to points that no homography
    // relates (three collinear on one side only)
    let regular = hn.determinant().abs() > 1e-8 * hn.norm().powi(3);
    if !regular {
        return None;
    }
    let out = td.try_inverse()? * hn * ts;
    (out[(2, 2)].abs() > 1e-300 && out.iter().all(|v| v.is_finite())).then(|| out / out[(2, 2)])
}

/// Hartley normalisation: the similarity taking the points to centroid 0 and mean distance
/// sqrt 2, and the normalised points.
fn normalise(p: &[[f64; 2]; 4]) -> Option<(Matrix3<f64>, [[f64; 2]; 4])> {
    let c = [
        p.iter().map(|q| q[0]).sum::<f64>() / 4.0,
        p.iter().map(|q| q[1]).sum::<f64>() / 4.0,
    ];
    let md = p
        .iter()
        .map(|q| (q[0] - c[0]).hypot(q[1] - c[1]))
        .sum::<f64>()
        / 4.0;
    if !(md > 1e-300 && md.is_finite()) {
        return None;
    }
    let s = std::f64::consts::SQRT_2 / md;
    let t = Matrix3::new(s, 0.0, -s * c[0], 0.0, s, -s * c[1], 0.0, 0.0, 1.0);
    Some((t, p.map(|q| [s * (q[0] - c[0]), s * (q[1] - c[1])])))
}

/// The camera matrix `K`.
pub(crate) fn k_matrix(c: &PinholeCamera) -> Matrix3<f64> {
    Matrix3::new(c.fx, c.skew, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0)
}

/// `T_camera_table` from the homography `H ~ K [r1 r2 t]` (table metres to undistorted
/// pixels), or `None` when it is not a view of a plane in front of the camera.
pub(crate) fn pose_from_homography(
    k: &Matrix3<f64>,
    h_px_from_table: &Matrix3<f64>,
) -> Option<Isometry3<f64>> {
    let m = k.try_inverse()? * h_px_from_table;
    let (m1, m2, m3) = (m.column(0), m.column(1), m.column(2));
    let n = 0.5 * (m1.norm() + m2.norm());
    if !(n > 1e-300 && n.is_finite()) {
        return None;
    }
    // the table origin must be in front of the camera (z > 0 in the optical frame)
    let lambda = if m3[2] >= 0.0 { 1.0 / n } else { -1.0 / n };
    let (r1, r2, t) = (m1 * lambda, m2 * lambda, m3 * lambda);
    let r3 = r1.cross(&r2);
    let r = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = r.try_svd(true, true, 1e-15, 200)?;
    let mut q = svd.u? * svd.v_t?;
    if q.determinant() < 0.0 {
        return None;
    }
    let in_front = t.z > 0.0;
    if !q.iter().all(|v| v.is_finite()) || !in_front {
        return None;
    }
    // guard against SVD round-off before wrapping it as a rotation
    q = Rotation3::from_matrix_eps(&q, 1e-12, 100, Rotation3::identity()).into_inner();
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(q));
    Some(Isometry3::from_parts(Translation3::from(t), rot))
}

/// Reprojection residuals (distorted pixels) of table points `p` against `px`, under
/// `T_camera_table`; `None` when a point falls behind the camera.
fn residuals(
    camera: &PinholeCamera,
    t_camera_table: &Isometry3<f64>,
    p: &[[f64; 2]],
    px: &[[f64; 2]],
) -> Option<DVector<f64>> {
    let mut r = DVector::<f64>::zeros(2 * p.len());
    for (i, (p, px)) in p.iter().zip(px).enumerate() {
        let q = camera.project(&(t_camera_table * Point3::new(p[0], p[1], 0.0)))?;
        r[2 * i] = q.x - px[0];
        r[2 * i + 1] = q.y - px[1];
    }
    r.iter().all(|v| v.is_finite()).then_some(r)
}

/// A small motion of the camera: rotation vector `d[0..3]`, translation `d[3..6]`, applied
/// on the left of `T_camera_table` (in the optical frame).
fn perturb(t: &Isometry3<f64>, d: &SVector<f64, 6>) -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(d[3], d[4], d[5]),
        Vector3::new(d[0], d[1], d[2]),
    ) * t
}

/// Levenberg-Marquardt on the reprojection error from `t0` (three or more points: three fix
/// the pose exactly, from a start near enough to pick the right one of P3P's solutions); the
/// refined `T_camera_table` and its residuals. `None` when even `t0` does not project all
/// points, or fewer than three are given.
pub(crate) fn refine(
    camera: &PinholeCamera,
    t0: &Isometry3<f64>,
    p: &[[f64; 2]],
    px: &[[f64; 2]],
) -> Option<(Isometry3<f64>, DVector<f64>)> {
    if p.len() < 3 || p.len() != px.len() {
        return None;
    }
    let mut t = *t0;
    let mut r = residuals(camera, &t, p, px)?;
    let mut cost = r.norm_squared();
    let mut mu = 1e-3;
    for _ in 0..LM_ITERATIONS {
        let mut j = DMatrix::<f64>::zeros(2 * p.len(), 6);
        let h = 1e-7;
        for k in 0..6 {
            let mut d = SVector::<f64, 6>::zeros();
            d[k] = h;
            let rk = residuals(camera, &perturb(&t, &d), p, px)?;
            j.set_column(k, &((rk - &r) / h));
        }
        let jtj: SMatrix<f64, 6, 6> = (j.transpose() * &j).fixed_view::<6, 6>(0, 0).into_owned();
        let g: SVector<f64, 6> = (j.transpose() * &r).fixed_view::<6, 1>(0, 0).into_owned();
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj;
            for k in 0..6 {
                a[(k, k)] += mu * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-g))) else {
                mu *= 10.0;
                continue;
            };
            let tn = perturb(&t, &step);
            match residuals(camera, &tn, p, px) {
                Some(rn) if rn.norm_squared() < cost => {
                    let small = step.norm() < 1e-13;
                    cost = rn.norm_squared();
                    (t, r) = (tn, rn);
                    mu = (mu * 0.1).max(1e-12);
                    improved = !small;
                    break;
                }
                _ => mu *= 10.0,
            }
        }
        if !improved {
            break;
        }
    }
    Some((t, r))
}

/// The pose from four (distorted) pixel centres of the table points `p`: undistort, DLT,
/// decompose, refine. `T_camera_table` and the residuals.
pub(crate) fn estimate(
    camera: &PinholeCamera,
    p: &[[f64; 2]; 4],
    px: &[[f64; 2]; 4],
) -> Option<(Isometry3<f64>, DVector<f64>)> {
    let und = px.map(|q| {
        let (x, y) = camera.undistort_pixel(&Point2::new(q[0], q[1]));
        [
            camera.fx * x + camera.skew * y + camera.cx,
            camera.fy * y + camera.cy,
        ]
    });
    let h = homography_dlt(p, &und)?;
    let t0 = pose_from_homography(&k_matrix(camera), &h)?;
    refine(camera, &t0, p, px)
}

/// The centroid (distorted pixels) of the image of the table disc of centre `c` and radius
/// `r` through `view`: the area centroid of its projected rim polygon (64 points: the
/// chords' error is symmetric about the centre, so the centroid's error is far below the
/// correction itself, which is ~0.01 px). `None` if the rim does not project.
pub(crate) fn disc_centroid_px(view: &TableView, c: [f64; 2], r: f64) -> Option<[f64; 2]> {
    let poly = super::detect::rim(view, c, r, 64)?;
    let o = poly[0];
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let (p, q) = ([p[0] - o[0], p[1] - o[1]], [q[0] - o[0], q[1] - o[1]]);
        let cr = p[0] * q[1] - q[0] * p[1];
        a += cr;
        cx += (p[0] + q[0]) * cr;
        cy += (p[1] + q[1]) * cr;
    }
    (a.abs() > 1e-12).then(|| [o[0] + cx / (3.0 * a), o[1] + cy / (3.0 * a)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dlt_recovers_a_homography_exactly() {
        let h = Matrix3::new(1200.0, 30.0, 1224.0, -20.0, 1150.0, 1024.0, 0.1, -0.05, 1.0);
        let src = [[-0.18, -0.13], [0.18, -0.13], [0.18, 0.13], [-0.18, 0.13]];
        let dst = src.map(|p| {
            let q = h * Vector3::new(p[0], p[1], 1.0);
            [q.x / q.z, q.y / q.z]
        });
        let e = homography_dlt(&src, &dst).unwrap();
        assert!((e - h).abs().max() < 1e-6 * h.abs().max(), "{e} vs {h}");
        // three collinear points: no homography to a quadrilateral, and a family of them to
        // an image of the same points
        let bad = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.0, 1.0]];
        assert!(homography_dlt(&bad, &dst).is_none());
        let bad_img = bad.map(|p| {
            let q = h * Vector3::new(p[0], p[1], 1.0);
            [q.x / q.z, q.y / q.z]
        });
        assert!(homography_dlt(&bad, &bad_img).is_none());
    }

    #[test]
    fn disc_centroid_of_a_fronto_parallel_undistorted_disc_is_its_centre() {
        let camera = PinholeCamera {
            width_px: 640,
            height_px: 480,
            fx: 500.0,
            fy: 500.0,
            cx: 320.0,
            cy: 240.0,
            skew: 0.0,
            d: [0.0; 5],
        };
        let view = TableView {
            camera,
            t_table_camera: Isometry3::new(
                Vector3::new(0.0, 0.0, 0.5),
                Vector3::new(std::f64::consts::PI, 0.0, 0.0),
            ),
        };
        let c = disc_centroid_px(&view, [0.05, 0.02], 0.005).unwrap();
        let p = view.table_to_pixel([0.05, 0.02, 0.0]).unwrap();
        assert!((c[0] - p[0]).abs() < 1e-9 && (c[1] - p[1]).abs() < 1e-9);
    }
}
