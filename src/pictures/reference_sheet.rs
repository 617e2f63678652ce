//! The contact sheet of a reference database, for a person to check it: one row per stable
//! pose, with the pose's silhouettes at the table centre over a sample of yaws, then at the
//! grid's four corners (yaw 0); each with its centroid (red), the holes found from the
//! geometry (blue rings) and the principal axis from the centroid (green), projected through
//! the camera, so a wrong feature or a misplaced silhouette shows at a glance. Labels: pose
//! number and probability (%) at the row's start, the yaw (degrees) or the position (mm,
//! table frame) under each silhouette. `pickcell reference-db --sheet OUT.png`.

use image::{Rgb, RgbImage};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

use super::raster::Canvas;
use crate::vision::PinholeCamera;
use crate::vision::reference::{ReferenceDb, ReferenceEntry};

/// Side of one silhouette's square, pixels.
const CELL_PX: u32 = 150;
/// Height of the label under it.
const LABEL_PX: u32 = 16;
/// Width of the row heading.
const HEAD_PX: u32 = 70;
/// Yaws shown at the table centre.
const YAWS: usize = 8;

/// The sheet of `db`.
pub fn draw_reference_sheet(db: &ReferenceDb) -> RgbImage {
    let g = &db.grid;
    let (nx, ny, nyaw) = (g.xs_m.len(), g.ys_m.len(), g.yaws_rad.len());
    let centre = g.nearest(0.0, 0.0, 0.0);
    let mut picks: Vec<(usize, usize, usize)> = (0..YAWS.min(nyaw))
        .map(|k| (centre.0, centre.1, k * nyaw / YAWS.min(nyaw)))
        .collect();
    for (ix, iy) in [(0, 0), (nx - 1, 0), (0, ny - 1), (nx - 1, ny - 1)] {
        picks.push((ix, iy, 0));
    }
    let rows = db.poses.len().max(1) as u32;
    let cols = picks.len() as u32;
    let mut canvas = Canvas::new(
        HEAD_PX + cols * CELL_PX,
        rows * (CELL_PX + LABEL_PX),
        [255, 255, 255],
    );
    // one scale for the whole sheet: the largest box of the shown silhouettes fits a cell
    let shown = |pose| {
        picks
            .iter()
            .filter_map(move |&(ix, iy, k)| db.entry(pose, ix, iy, k))
    };
    let largest = (0..db.poses.len())
        .flat_map(shown)
        .map(|e| e.silhouette.bbox.width.max(e.silhouette.bbox.height))
        .max()
        .unwrap_or(1);
    let scale = (f64::from(CELL_PX - 12) / f64::from(largest.max(1))).min(1.0);
    let camera = PinholeCamera::from(&db.camera);
    for (pose, info) in db.poses.iter().enumerate() {
        let y0 = pose as i64 * i64::from(CELL_PX + LABEL_PX);
        canvas.text(6, y0 + 20, &format!("#{pose}"), 3, [0, 0, 0]);
        let pct = format!("{:.0}%", 100.0 * info.probability);
        canvas.text(6, y0 + 50, &pct, 2, [90, 90, 90]);
        for (c, &(ix, iy, k)) in picks.iter().enumerate() {
            let Some(e) = db.entry(pose, ix, iy, k) else {
                continue;
            };
            let x0 = i64::from(HEAD_PX) + c as i64 * i64::from(CELL_PX);
            let shade = if c < YAWS {
                [236, 240, 248]
            } else {
                [248, 240, 230]
            };
            canvas.rect(
                x0 + 1,
                y0 + 1,
                i64::from(CELL_PX) - 2,
                i64::from(CELL_PX) - 2,
                shade,
            );
            draw_entry(&mut canvas.image, db, &camera, e, (x0, y0), scale);
            if c < YAWS {
                let deg = format!("{:.0}", e.yaw_rad.to_degrees());
                canvas.text(x0 + 6, y0 + i64::from(CELL_PX) + 2, &deg, 2, [0, 0, 120]);
            } else {
                let x = signed(&mut canvas, x0 + 6, y0, e.x_m * 1e3);
                signed(&mut canvas, x + 10, y0, e.y_m * 1e3);
            }
        }
    }
    canvas.image
}

/// A signed integer label (the font has no minus: a bar is drawn); returns where it ends.
fn signed(canvas: &mut Canvas, x: i64, y0: i64, v: f64) -> i64 {
    let y = y0 + i64::from(CELL_PX) + 2;
    let mut x = x;
    if v.round() < 0.0 {
        canvas.rect(x, y + 4, 6, 2, [120, 60, 0]);
        x += 8;
    }
    let t = format!("{:.0}", v.abs());
    canvas.text(x, y, &t, 2, [120, 60, 0]);
    x + 8 * t.len() as i64
}

/// One silhouette, centred on its centroid in a cell at `origin`, `scale` cell pixels per
/// image pixel, with its features.
fn draw_entry(
    img: &mut RgbImage,
    db: &ReferenceDb,
    camera: &PinholeCamera,
    e: &ReferenceEntry,
    origin: (i64, i64),
    scale: f64,
) {
    let s = &e.silhouette;
    if s.area_px == 0 {
        return;
    }
    let half = f64::from(CELL_PX) / 2.0;
    let to_cell = |u: f64, v: f64| {
        (
            origin.0 as f64 + half + (u - s.centre_px[0]) * scale,
            origin.1 as f64 + half + (v - s.centre_px[1]) * scale,
        )
    };
    for j in 2..CELL_PX - 2 {
        for i in 2..CELL_PX - 2 {
            let u = s.centre_px[0] + (f64::from(i) + 0.5 - half) / scale;
            let v = s.centre_px[1] + (f64::from(j) + 0.5 - half) / scale;
            let (mu, mv) = (
                u.floor() as i64 - i64::from(s.bbox.u0),
                v.floor() as i64 - i64::from(s.bbox.v0),
            );
            if s.mask.get(mu, mv) {
                put(
                    img,
                    origin.0 + i64::from(i),
                    origin.1 + i64::from(j),
                    [40, 40, 40],
                );
            }
        }
    }
    // features, through the camera: table frame of this entry -> base -> camera -> pixel
    let place = nalgebra::Isometry3::from_parts(
        Translation3::new(e.x_m, e.y_m, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e.yaw_rad),
    );
    let t_camera_table = db.t_base_camera.inverse() * db.t_base_table * place;
    let pixel = |p: Point3<f64>| {
        camera
            .project(&(t_camera_table * p))
            .map(|q| to_cell(q.x, q.y))
    };
    let features = &db.poses[usize::from(e.pose)].features;
    for h in &features.holes {
        let c = h.centre_table_m;
        for k in 0..48 {
            let a = std::f64::consts::TAU * f64::from(k) / 48.0;
            let p = Point3::new(
                c[0] + h.radius_m * a.cos(),
                c[1] + h.radius_m * a.sin(),
                h.height_m,
            );
            if let Some((x, y)) = pixel(p) {
                put(img, x as i64, y as i64, [30, 90, 255]);
            }
        }
    }
    let a = &features.axis;
    let c = a.centroid_table_m;
    let len = 0.012;
    for k in 0..=60 {
        let t = len * f64::from(k) / 60.0;
        let p = Point3::new(
            c[0] + t * a.direction_table[0],
            c[1] + t * a.direction_table[1],
            features.outline_height_m,
        );
        if let Some((x, y)) = pixel(p) {
            put(img, x as i64, y as i64, [0, 170, 0]);
        }
    }
    let (cx, cy) = to_cell(s.centre_px[0], s.centre_px[1]);
    for d in -3..=3 {
        put(img, cx as i64 + d, cy as i64, [220, 0, 0]);
        put(img, cx as i64, cy as i64 + d, [220, 0, 0]);
    }
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && x < i64::from(img.width()) && y < i64::from(img.height()) {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}
