//! The last word on a pose: the part is rendered where the localiser put it, by the camera
//! the markers fixed, and compared with the blob pixel for pixel.
//!
//! The database's silhouettes were rendered at grid places by the nominal camera, so laying
//! them over a blob leaves a residue of perspective (a 20 mm tall pose seen from 20 mm
//! further along parallaxes by a pixel) and of the grid. Rendering the part at the estimate
//! removes both: the place is refined until the rendered silhouette's moments equal the
//! blob's (two or three renders converge to well under a pixel), and the XOR that remains is
//! the sub-pixel floor for the right pose and the true difference for a wrong one.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::local_mask::{LocalMask, Moments};
use super::placement::Placement;
use super::plane_moments::{PlaneMoments, axis_difference_rad};
use crate::geometry::TriMesh;
use crate::vision::TableView;
use crate::vision::render::Renderer;

/// Moment-matching iterations (each one render).
const REFINE_ITERATIONS: usize = 3;
/// Stop refining once the place moves less than this (metres, radians).
const CONVERGED_M: f64 = 2e-6;
const CONVERGED_RAD: f64 = 2e-5;

/// Renders the part as the actual camera sees it.
pub(crate) struct RenderCheck<'a> {
    pub renderer: &'a Renderer,
    pub mesh: &'a TriMesh,
    pub view: TableView,
}

/// A refined place and how well it explains the blob.
#[derive(Debug, Clone)]
pub(crate) struct Refined {
    pub placement: Placement,
    /// XOR of rendered and observed pixels over the observed area.
    pub deviation: f64,
    /// The last correction applied (metres, radians): large means not converged.
    pub last_step: (f64, f64),
    /// The silhouette rendered at `placement`.
    pub mask: LocalMask,
}

impl RenderCheck<'_> {
    /// The silhouette of stable pose `t_table_part` placed at `p`.
    pub fn render(&self, t_table_part: &Isometry3<f64>, p: &Placement) -> Option<LocalMask> {
        let place = Isometry3::from_parts(
            Translation3::new(p.x_m, p.y_m, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw_rad),
        );
        let t_camera_part = self.view.t_table_camera.inverse() * place * t_table_part;
        let m = self.renderer.render_part(self.mesh, &t_camera_part)?;
        Some(LocalMask {
            u0: i64::from(m.u0),
            v0: i64::from(m.v0),
            width: m.width as usize,
            height: m.height as usize,
            set: m.hit,
        })
    }

    /// Moves `start` until the rendered silhouette's centroid and principal axis (on the
    /// plane at `height_m`) are the blob's; the yaw only when `fix_yaw` (an elongated
    /// silhouette). `None` when the part cannot be rendered there.
    pub fn refine(
        &self,
        t_table_part: &Isometry3<f64>,
        start: Placement,
        obs_mask: &LocalMask,
        obs: &Moments,
        height_m: f64,
        fix_yaw: bool,
    ) -> Option<Refined> {
        let target = PlaneMoments::of(obs, &self.view, height_m)?;
        let mut p = start;
        let mut last_step = (f64::INFINITY, f64::INFINITY);
        let mut rendered = self.render(t_table_part, &p)?;
        for _ in 0..REFINE_ITERATIONS {
            let r = PlaneMoments::of(&rendered.moments()?, &self.view, height_m)?;
            let dyaw = if fix_yaw {
                axis_difference_rad(target.axis_angle_rad(), r.axis_angle_rad())
            } else {
                0.0
            };
            // turning about the part's origin carries the rendered centroid along
            let turned = Placement {
                yaw_rad: p.yaw_rad + dyaw,
                ..p
            };
            let c = p.carry(&turned, r.centre_m);
            let (dx, dy) = (target.centre_m[0] - c[0], target.centre_m[1] - c[1]);
            p = Placement {
                x_m: p.x_m + dx,
                y_m: p.y_m + dy,
                yaw_rad: p.yaw_rad + dyaw,
            };
            last_step = (dx.hypot(dy), dyaw.abs());
            rendered = self.render(t_table_part, &p)?;
            if last_step.0 < CONVERGED_M && last_step.1 < CONVERGED_RAD {
                break;
            }
        }
        Some(Refined {
            placement: p,
            deviation: xor_count(obs_mask, &rendered) as f64 / obs.area_px.max(1.0),
            last_step,
            mask: rendered,
        })
    }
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
            if a.get(u, v) != b.get(u, v) {
                n += 1;
            }
        }
    }
    n
}
