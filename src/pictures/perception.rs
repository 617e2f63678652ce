//! The perception debug picture, like the paper's Figure 7: the camera image in grey with
//! every object classified by colour, the identified parts' silhouettes as the localiser
//! placed them, their frames, the through-holes found, and the markers.
//!
//! Colours: identified parts green (outline of the part rendered at the found pose, a cross at
//! its origin, a line along its x axis, the stable pose number beside it); obstacles outlined
//! by their reason: tangled red, on a wall orange, not settled magenta, similar-looking poses
//! yellow, localisation failed blue, no markers grey; markers cyan crosses (turned 45 degrees for a marker recovered from its rim); holes found in a
//! blob small white crosses.

use image::RgbImage;

use crate::pictures::Canvas;
use crate::vision::perceive::{ObjectClass, PerceptionModel, Reason, Scene};
use crate::vision::segment::Mono8Image;

const GREEN: [u8; 3] = [40, 220, 60];
const CYAN: [u8; 3] = [0, 220, 255];

/// The colour of an obstacle's reason.
pub fn reason_colour(r: Option<Reason>) -> [u8; 3] {
    match r {
        None => GREEN,
        Some(Reason::Tangled) => [235, 40, 40],
        Some(Reason::OnWall) => [255, 150, 0],
        Some(Reason::NotSettled) => [230, 40, 230],
        Some(Reason::SimilarPoses) => [250, 230, 0],
        Some(Reason::LocalisationFailed) => [60, 110, 255],
        Some(Reason::NoMarkers) => [150, 150, 150],
    }
}

/// The debug picture of `scene`, perceived in `img` with `model`: the identified parts'
/// silhouettes drawn where they were found, through the camera pose the markers fixed (the
/// nominal one without markers).
pub fn perception_picture(img: &Mono8Image, scene: &Scene, model: &PerceptionModel) -> RgbImage {
    let view = &scene.markers.as_ref().map_or(model.nominal, |m| m.view);
    let (w, h) = (img.width(), img.height());
    let mut canvas = Canvas::new(w, h, [0, 0, 0]);
    for (p, &g) in canvas.image.pixels_mut().zip(img.pixels()) {
        // darkened so the annotations stand out
        let g = (u16::from(g) * 3 / 4) as u8;
        *p = image::Rgb([g, g, g]);
    }
    let thick = i64::from(w.max(h) / 800).max(2);
    for o in &scene.objects {
        let colour = reason_colour(o.reason);
        match &o.class {
            ObjectClass::Identified {
                stable_pose,
                placement,
                ..
            } => {
                let place = placement.t_table_place();
                if let Some(pose) = model.db.poses.get(*stable_pose)
                    && let Some((u0, v0, width, height, set)) =
                        model.part_pixels(view, &(place * pose.t_table_part))
                {
                    draw_outline(&mut canvas, &set, [u0, v0], [width, height], colour);
                }
                let origin = [placement.x_m, placement.y_m];
                let (s, c) = placement.yaw_rad.sin_cos();
                let tip = [origin[0] + 0.01 * c, origin[1] + 0.01 * s];
                if let (Some(a), Some(b)) = (
                    view.table_to_pixel([origin[0], origin[1], 0.0]),
                    view.table_to_pixel([tip[0], tip[1], 0.0]),
                ) {
                    cross(&mut canvas, a, 4 * thick, thick, colour);
                    canvas.line(a, b, thick, colour);
                }
                let x = i64::from(o.bbox_px[2]) + 4 * thick;
                let y = i64::from(o.bbox_px[1]);
                canvas.text(x, y, &format!("#{stable_pose}"), 2 * thick, colour);
            }
            ObjectClass::Obstacle {
                outline_table_m, ..
            } => {
                let px: Vec<[f64; 2]> = outline_table_m
                    .iter()
                    .filter_map(|p| view.table_to_pixel([p[0], p[1], 0.0]))
                    .collect();
                for k in 0..px.len() {
                    canvas.line(px[k], px[(k + 1) % px.len()], thick, colour);
                }
            }
        }
        for hole in &o.holes_px {
            cross(&mut canvas, *hole, 2 * thick, 1, [255, 255, 255]);
        }
    }
    if let Some(m) = &scene.markers {
        for (c, recovered) in m.centres_px.iter().zip(m.recovered) {
            if let Some(c) = c {
                // a marker recovered from its rim is drawn as a cross turned 45 degrees
                let turn = if recovered { 45f64 } else { 0.0 };
                turned_cross(&mut canvas, *c, 8 * thick, thick, turn.to_radians(), CYAN);
            }
        }
    }
    canvas.image
}

fn cross(canvas: &mut Canvas, c: [f64; 2], half: i64, thick: i64, colour: [u8; 3]) {
    turned_cross(canvas, c, half, thick, 0.0, colour);
}

/// Two strokes of half-length `half` through `c`, turned by `turn_rad` from the image axes.
fn turned_cross(
    canvas: &mut Canvas,
    c: [f64; 2],
    half: i64,
    thick: i64,
    turn_rad: f64,
    colour: [u8; 3],
) {
    let (s, co) = turn_rad.sin_cos();
    let h = half as f64;
    let (a, b) = ([h * co, h * s], [-h * s, h * co]);
    for d in [a, b] {
        canvas.line(
            [c[0] - d[0], c[1] - d[1]],
            [c[0] + d[0], c[1] + d[1]],
            thick,
            colour,
        );
    }
}

/// Marks the set pixels of a window mask that have an unset 4-neighbour.
fn draw_outline(
    canvas: &mut Canvas,
    set: &[bool],
    [u0, v0]: [i64; 2],
    [w, h]: [usize; 2],
    colour: [u8; 3],
) {
    let at = |i: i64, j: i64| {
        i >= 0 && j >= 0 && (i as usize) < w && (j as usize) < h && set[j as usize * w + i as usize]
    };
    for j in 0..h as i64 {
        for i in 0..w as i64 {
            if at(i, j) && !(at(i - 1, j) && at(i + 1, j) && at(i, j - 1) && at(i, j + 1)) {
                canvas.rect(u0 + i, v0 + j, 1, 1, colour);
            }
        }
    }
}
