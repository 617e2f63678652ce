//! The stable poses of a part side by side, each resting on a grey table and seen from above
//! at an angle, with its number, probability and margin underneath: the paper's Figure 5, as
//! `pickcell stable-poses MESH --png OUT`.

use nalgebra::{Point3, Rotation3, Vector3};

use super::raster::{Canvas, shade};
use crate::geometry::{StablePose, TriMesh};

/// Panel size in pixels.
const PANEL_PX: u32 = 300;
/// Panels per row.
const PER_ROW: u32 = 4;
/// Height of the caption under each panel.
const CAPTION_PX: u32 = 40;

/// A picture of `poses` of `mesh` (part frame, metres).
pub fn draw_stable_poses(mesh: &TriMesh, poses: &[StablePose]) -> image::RgbImage {
    let n = poses.len().max(1) as u32;
    let cols = n.min(PER_ROW);
    let rows = n.div_ceil(PER_ROW);
    let mut canvas = Canvas::new(
        cols * PANEL_PX,
        rows * (PANEL_PX + CAPTION_PX),
        [255, 255, 255],
    );
    // one scale for all panels, from the part's size, so the poses compare
    let (lo, hi) = mesh.aabb();
    let size = (hi - lo).norm().max(1e-9);
    let scale = 0.62 * f64::from(PANEL_PX) / size;
    // view: 35 degrees down from the horizon, 30 degrees round
    let view = Rotation3::from_euler_angles(-(90.0f64 - 35.0).to_radians(), 0.0, 0.0)
        * Rotation3::from_euler_angles(0.0, 0.0, 30.0f64.to_radians());
    let light = Vector3::new(0.3, -0.5, 0.8).normalize();
    for (k, pose) in poses.iter().enumerate() {
        let (col, row) = (k as u32 % PER_ROW, k as u32 / PER_ROW);
        let (ox, oy) = (
            f64::from(col * PANEL_PX),
            f64::from(row * (PANEL_PX + CAPTION_PX)),
        );
        let (px0, py0) = (ox as i64, oy as i64);
        canvas.set_clip(
            px0 + 2,
            py0 + 2,
            px0 + i64::from(PANEL_PX) - 2,
            py0 + i64::from(PANEL_PX),
        );
        let centre_of = |p: &Point3<f64>| pose.t_table_part * p;
        let placed: Vec<Point3<f64>> = mesh.vertices.iter().map(centre_of).collect();
        let mid =
            placed.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / placed.len().max(1) as f64;
        let to_screen = |p: &Point3<f64>| {
            let v = view * (p.coords - Vector3::new(mid.x, mid.y, 0.0));
            Point3::new(
                ox + f64::from(PANEL_PX) / 2.0 + v.x * scale,
                oy + f64::from(PANEL_PX) * 0.62 - v.y * scale,
                -v.z,
            )
        };
        // the table: a square around the part at z = 0
        let half = size * 0.75;
        let corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
            .map(|(x, y)| to_screen(&Point3::new(mid.x + x, mid.y + y, 0.0)));
        let table = [215, 215, 215];
        canvas.triangle([corners[0], corners[1], corners[2]], table);
        canvas.triangle([corners[0], corners[2], corners[3]], table);
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| placed[i as usize]);
            let normal = (b - a).cross(&(c - a));
            let Some(normal) = normal.try_normalize(1e-18) else {
                continue;
            };
            let colour = shade([184, 115, 51], &(view * normal), &light);
            // nudge towards the viewer so faces on the table win the depth test
            let lift = |p: Point3<f64>| {
                let mut s = to_screen(&p);
                s.z -= 1e-6;
                s
            };
            canvas.triangle([lift(a), lift(b), lift(c)], colour);
        }
        let caption_y = (oy + f64::from(PANEL_PX)) as i64 + 4;
        let x0 = ox as i64 + 10;
        canvas.text(x0, caption_y, &format!("#{k}"), 3, [0, 0, 0]);
        canvas.text(
            x0 + 50,
            caption_y,
            &format!("{:.1}%", pose.probability * 100.0),
            3,
            [0, 0, 120],
        );
        canvas.text(
            x0 + 150,
            caption_y,
            &format!("{:.2}mm", pose.margin_m * 1e3),
            3,
            [90, 90, 90],
        );
        // probability bar
        let bar = (pose.probability * f64::from(PANEL_PX - 20)).round() as i64;
        canvas.rect(x0, caption_y + 22, bar.max(1), 8, [0, 0, 160]);
    }
    canvas.image
}
