//! The last word on a pose: the part is rendered where the localiser put it, by the camera
//! the markers fixed, and compared with the blob pixel for pixel.
//!
//! The database's silhouettes were rendered at grid places by the nominal camera, so laying
//! them over a blob leaves a residue of perspective (a 20 mm tall pose seen from 20 mm
//! further along parallaxes by a pixel) and of the grid. Rendering the part at the estimate
//! removes both: the place is refined until the rendered silhouette's moments equal the
//! blob's (two or three renders converge to well under a pixel), and the XOR that remains is
//! the sub-pixel floor for the right pose and the true difference for a wrong one.

use std::cell::Cell;

use nalgebra::Isometry3;

use super::coverage;
use super::local_mask::{LocalMask, Moments};
use super::objects::InnerArea;
use super::photometric::{BLUR_SIGMA_PX, blurred};
use super::placement::Placement;
use super::plane_moments::{PlaneMoments, axis_difference_rad};
use crate::vision::TableView;
use crate::vision::segment::Mono8Image;

/// Moment-matching iterations at most (each one render).
const REFINE_ITERATIONS: usize = 5;
/// Stop refining once the moments agree within this fraction of the accepted residual.
const CONVERGED_FRACTION: f64 = 0.3;

/// A render cut to the inner area, and how many of its pixels lay outside.
type ClippedRender = (LocalMask, usize);

/// Renders the part as the actual camera sees it, inside the table's inner area (the
/// observed blobs are cut to it, so a part by a wall is compared on what of it is seen).
pub(crate) struct RenderCheck<'a> {
    pub part: coverage::PartMesh<'a>,
    pub view: TableView,
    pub area: &'a InnerArea,
    /// The table's inner size (between the walls), metres.
    pub inner_size_m: [f64; 2],
    /// The grey image, for the photometric fits.
    pub image: &'a Mono8Image,
    /// The segmentation's threshold: pixels at or below it are dark.
    pub dark_level: u8,
    /// The image's lens blur, pixels: the markers' or, without them, the first photometric
    /// fit's.
    pub lens_blur_px: Cell<Option<f64>>,
}

/// How to refine: on which plane to compare the moments, whether the silhouette fixes the
/// yaw, and the residual (metres, radians) that is accepted.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RefineGoal {
    pub height_m: f64,
    pub fix_yaw: bool,
    pub tolerance: (f64, f64),
}

/// One refinement iterate: its cost, place, residual, and render with its hidden pixels.
type Iterate = (f64, Placement, (f64, f64), ClippedRender);

/// A refined place and how well it explains the blob.
#[derive(Debug, Clone)]
pub(crate) struct Refined {
    pub placement: Placement,
    /// XOR of rendered and observed pixels over the observed area.
    pub deviation: f64,
    /// XOR pixels per outline pixel of the render: the mean offset of the outline in pixels,
    /// which (unlike the XOR over the area) does not grow for thin silhouettes, whose
    /// outline is long for their area.
    pub edge_deviation_px: f64,
    /// The share of the rendered silhouette outside the inner area (hidden by a wall).
    pub hidden_fraction: f64,
    /// How far the part at `placement` stays inside the walls, metres (negative: it would
    /// stand in a wall, which no part lying on the table does).
    pub wall_clearance_m: f64,
    /// How far the rendered silhouette's centroid (metres) and axis (radians) still are from
    /// the blob's at `placement`: large means the refinement did not converge.
    pub residual: (f64, f64),
    /// The silhouette rendered at `placement`.
    pub mask: LocalMask,
}

impl RenderCheck<'_> {
    /// The silhouette of stable pose `t_table_part` placed at `p`, inside the inner area, and
    /// how many of its pixels lie outside.
    pub fn render(&self, t_table_part: &Isometry3<f64>, p: &Placement) -> Option<ClippedRender> {
        let t_camera_part = self.view.t_table_camera.inverse() * p.t_table_place() * t_table_part;
        let (u0, v0, width, height, set) =
            coverage::silhouette(&self.view.camera, self.part, &t_camera_part)?;
        let whole = LocalMask {
            u0,
            v0,
            width,
            height,
            set,
        };
        Some(whole.clipped(self.area))
    }

    /// The smallest distance of a vertex of the part at `t_table_part` from the walls' inner
    /// faces, metres (negative inside a wall).
    pub fn wall_clearance_m(&self, t_table_part: &Isometry3<f64>) -> f64 {
        let [hx, hy] = self.inner_size_m.map(|s| 0.5 * s);
        self.part
            .mesh
            .vertices
            .iter()
            .map(|v| {
                let p = t_table_part * v;
                (hx - p.x.abs()).min(hy - p.y.abs())
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Moves `start` until the rendered silhouette's centroid and principal axis (on the
    /// plane at `height_m`) are the blob's; the yaw only when `fix_yaw` (an elongated
    /// silhouette). Returns the iterate with the smallest residual relative to `tolerance`
    /// (metres, radians). `None` when the part cannot be rendered there.
    pub fn refine(
        &self,
        t_table_part: &Isometry3<f64>,
        start: Placement,
        obs_mask: &LocalMask,
        obs: &Moments,
        how: &RefineGoal,
    ) -> Option<Refined> {
        let RefineGoal {
            height_m,
            fix_yaw,
            tolerance,
        } = *how;
        let target = PlaneMoments::of(obs, &self.view, height_m)?;
        let mut p = start;
        let mut best: Option<Iterate> = None;
        let mut previous: Option<f64> = None;
        for _ in 0..REFINE_ITERATIONS {
            let render = self.render(t_table_part, &p)?;
            let rendered = &render.0;
            let r = PlaneMoments::of(&rendered.moments()?, &self.view, height_m)?;
            let axis = if fix_yaw {
                axis_difference_rad(target.axis_angle_rad(), r.axis_angle_rad())
            } else {
                0.0
            };
            let centre = centre_distance_m(&target, &r);
            let residual = (centre, axis.abs());
            // the residual in units of what is accepted
            let cost = (centre / tolerance.0).max(axis.abs() / tolerance.1);
            let done = cost < CONVERGED_FRACTION;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, p, residual, render));
            }
            if done {
                break;
            }
            // the axis turns with the yaw at a rate near 1; the binary silhouettes' moments are
            // noisy at the 1e-3 rad level, so a step that overshot (the residual changed sign)
            // is halved next time instead of oscillating
            let overshot = previous.is_some_and(|a0| a0 * axis < 0.0);
            let dyaw = if overshot { 0.5 * axis } else { axis };
            previous = Some(axis);
            // turning about the part's origin carries the rendered centroid along
            let turned = Placement {
                yaw_rad: p.yaw_rad + dyaw,
                ..p
            };
            let c = p.carry(&turned, r.centre_m);
            p = Placement {
                x_m: p.x_m + target.centre_m[0] - c[0],
                y_m: p.y_m + target.centre_m[1] - c[1],
                yaw_rad: p.yaw_rad + dyaw,
            };
        }
        let (_, placement, residual, (mask, hidden)) = best?;
        Some(self.scored(
            t_table_part,
            placement,
            (obs_mask, obs),
            residual,
            (mask, hidden),
        ))
    }

    /// How well the part at `p` (not moved) explains the blob: the same measures as
    /// [`Self::refine`] gives, the residual the rendered centroid's distance from the blob's
    /// on the plane at `height_m` (the axis is not compared: this is for a compact
    /// silhouette, placed by other means). `None` when the part cannot be rendered there.
    pub fn measure(
        &self,
        t_table_part: &Isometry3<f64>,
        p: Placement,
        obs_mask: &LocalMask,
        obs: &Moments,
        height_m: f64,
    ) -> Option<Refined> {
        let target = PlaneMoments::of(obs, &self.view, height_m)?;
        let (rendered, hidden) = self.render(t_table_part, &p)?;
        let r = PlaneMoments::of(&rendered.moments()?, &self.view, height_m)?;
        Some(self.scored(
            t_table_part,
            p,
            (obs_mask, obs),
            (centre_distance_m(&target, &r), 0.0),
            (rendered, hidden),
        ))
    }

    /// The blob the part of stable pose `t_table_part` at `at` leaves in the image, as the
    /// blob `obs_mask` was cut (see [`LocalMask::rethreshold`]): where the coverage, blurred
    /// by the lens blur, reaches half of its upper decile over the blob (the threshold lies
    /// halfway between the backlight and the blob's darkest tenth). A binary render cut at
    /// pixel centres keeps the corners and the features thinner than the blur that the
    /// image rounds off and loses; this keeps only what the image shows. `render` is the
    /// binary render at `at`, for the window. `None` when the part cannot be rendered.
    fn imaged(
        &self,
        t_table_part: &Isometry3<f64>,
        at: Placement,
        obs_mask: &LocalMask,
        render: &LocalMask,
    ) -> Option<LocalMask> {
        let sigma = self.lens_blur_px.get().unwrap_or(BLUR_SIGMA_PX);
        // the blur's reach around the blob and the render
        let frame = obs_mask.window_around(render, (3.0 * sigma).ceil() as i64 + 1);
        let (u0, v0) = (frame.u0, frame.v0);
        let t_camera_part = self.view.t_table_camera.inverse() * at.t_table_place() * t_table_part;
        let sharp = coverage::coverage_value(&self.view.camera, &frame, self.part, &t_camera_part)?;
        let c = blurred(&sharp, frame.width, frame.height, sigma);
        let mut on_blob: Vec<f32> = (0..c.len())
            .filter(|&k| obs_mask.get(u0 + (k % frame.width) as i64, v0 + (k / frame.width) as i64))
            .map(|k| c[k])
            .collect();
        if on_blob.is_empty() {
            return None;
        }
        let decile = on_blob.len() * 9 / 10;
        let (_, &mut upper, _) = on_blob.select_nth_unstable_by(decile, f32::total_cmp);
        let cut = 0.5 * upper;
        Some(LocalMask {
            u0,
            v0,
            width: frame.width,
            height: frame.height,
            set: c.iter().map(|&x| x >= cut && x > 0.0).collect(),
        })
    }

    /// The measures of the part at `placement` against the blob (`obs_mask`, its moments):
    /// its imaged silhouette (the blob it would leave in the image) against the blob; the
    /// binary render `mask` (with `hidden` pixels outside the inner area) stands in where
    /// no imaged one can be made (the window would not project, or misses the blob).
    fn scored(
        &self,
        t_table_part: &Isometry3<f64>,
        placement: Placement,
        (obs_mask, obs): (&LocalMask, &Moments),
        residual: (f64, f64),
        (mask, hidden): ClippedRender,
    ) -> Refined {
        let shown = mask.set.iter().filter(|&&x| x).count();
        let imaged = self
            .imaged(t_table_part, placement, obs_mask, &mask)
            .map_or(mask, |m| m.clipped(self.area).0);
        let xor = xor_count(obs_mask, &imaged);
        Refined {
            placement,
            deviation: xor as f64 / obs.area_px.max(1.0),
            edge_deviation_px: xor as f64 / outline_pixels(&imaged).max(1) as f64,
            hidden_fraction: hidden as f64 / (shown + hidden).max(1) as f64,
            wall_clearance_m: self.wall_clearance_m(&(placement.t_table_place() * t_table_part)),
            residual,
            mask: imaged,
        }
    }
}

/// How far apart two silhouettes' centroids are on their plane, metres.
fn centre_distance_m(a: &PlaneMoments, b: &PlaneMoments) -> f64 {
    (a.centre_m[0] - b.centre_m[0]).hypot(a.centre_m[1] - b.centre_m[1])
}

/// Set pixels with an unset 4-neighbour: the outline's length in pixels, near enough.
pub(crate) fn outline_pixels(m: &LocalMask) -> u64 {
    let mut n = 0;
    for j in 0..m.height as i64 {
        for i in 0..m.width as i64 {
            let (u, v) = (m.u0 + i, m.v0 + j);
            if m.get(u, v)
                && !(m.get(u - 1, v) && m.get(u + 1, v) && m.get(u, v - 1) && m.get(u, v + 1))
            {
                n += 1;
            }
        }
    }
    n
}

/// Pixels set in exactly one of the two masks (both in image coordinates).
pub(crate) fn xor_count(a: &LocalMask, b: &LocalMask) -> u64 {
    let u0 = a.u0.min(b.u0);
    let v0 = a.v0.min(b.v0);
    let u1 = (a.u0 + a.width as i64).max(b.u0 + b.width as i64);
    let v1 = (a.v0 + a.height as i64).max(b.v0 + b.height as i64);
    let mut n = 0;
    for v in v0..v1 {
        for u in u0..u1 {
            n += u64::from(a.get(u, v) != b.get(u, v));
        }
    }
    n
}
