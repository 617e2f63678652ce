//! Building the database: render every entry, measure the lookup tolerances from the
//! neighbours, compute each pose's features.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use nalgebra::Isometry3;

use super::features::pose_features;
use super::grid::{Grid, LookupIndex, LookupTolerance};
use super::silhouette::SilhouetteRenderer;
use super::{CameraModel, PoseInfo, ReferenceDb, ReferenceEntry, ReferenceError};
use crate::config::schema::ReferenceDbSpec;
use crate::geometry::{StablePose, TriMesh};
use crate::vision::render::Renderer;

/// What a database is built from. `renderer` is built for the camera once by the caller
/// (0.5 s) so that tests and tools can reuse it.
pub struct ReferenceInputs<'a> {
    pub renderer: &'a Renderer,
    /// The camera (optical frame) at the image capture pose.
    pub t_base_camera: Isometry3<f64>,
    pub t_base_table: Isometry3<f64>,
    /// Inner size of the light table, x by y.
    pub inner_size_mm: [f64; 2],
    /// The part, part frame, metres.
    pub mesh: &'a TriMesh,
    /// Every stable pose (identification needs all of them, graspable or not).
    pub poses: &'a [StablePose],
}

impl ReferenceInputs<'_> {
    pub(super) fn silhouettes(&self) -> SilhouetteRenderer<'_> {
        SilhouetteRenderer {
            renderer: self.renderer,
            mesh: self.mesh,
            t_camera_table: self.t_base_camera.inverse() * self.t_base_table,
            t_table_part: self.poses.iter().map(|p| p.t_table_part).collect(),
        }
    }
}

/// Builds the database; `progress(done, total)` is called after each entry.
pub(super) fn build(
    inputs: &ReferenceInputs,
    spec: &ReferenceDbSpec,
    mut progress: impl FnMut(usize, usize),
) -> Result<ReferenceDb, ReferenceError> {
    let start = Instant::now();
    let finite = |t: &Isometry3<f64>| {
        t.translation.vector.iter().all(|v| v.is_finite())
            && t.rotation.coords.iter().all(|v| v.is_finite())
    };
    if !finite(&inputs.t_base_camera) || !finite(&inputs.t_base_table) {
        return Err(ReferenceError::Input(
            "a non-finite camera or table pose".into(),
        ));
    }
    if inputs.mesh.triangles.is_empty() || inputs.poses.is_empty() {
        return Err(ReferenceError::Input(
            "no part mesh or no stable pose".into(),
        ));
    }
    if inputs.poses.len() > usize::from(u16::MAX) {
        return Err(ReferenceError::Input("more stable poses than 65535".into()));
    }
    let grid = Grid::new(spec, inputs.inner_size_mm)?;
    let sil = inputs.silhouettes();
    let entries = render_entries(&sil, &grid, inputs.poses.len(), &mut progress);
    let render_s = start.elapsed().as_secs_f64();
    let tolerance = measured_tolerance(&grid, &entries, inputs.poses.len(), spec);
    let poses = inputs
        .poses
        .iter()
        .map(|p| {
            Ok(PoseInfo {
                t_table_part: p.t_table_part,
                probability: p.probability,
                features: pose_features(
                    inputs.mesh,
                    &p.t_table_part,
                    spec.feature_resolution_mm * 1e-3,
                )?,
            })
        })
        .collect::<Result<Vec<_>, ReferenceError>>()?;
    let cam = inputs.renderer.camera();
    let index = LookupIndex::new(&entries, cam.width_px, cam.height_px);
    let db = ReferenceDb {
        spec: spec.clone(),
        camera: CameraModel::from(cam),
        t_base_camera: inputs.t_base_camera,
        t_base_table: inputs.t_base_table,
        grid,
        poses,
        entries,
        index,
        tolerance,
        build_s: start.elapsed().as_secs_f64(),
    };
    let empty = db
        .entries
        .iter()
        .filter(|e| e.silhouette.area_px == 0)
        .count();
    let cut = db
        .entries
        .iter()
        .filter(|e| e.silhouette.touches_border)
        .count();
    tracing::info!(
        poses = db.poses.len(),
        entries = db.entries.len(),
        empty,
        touching_border = cut,
        bytes = db.heap_bytes(),
        render_s,
        total_s = db.build_s,
        centre_tolerance_px = db.tolerance.centre_px,
        box_tolerance_px = db.tolerance.box_px,
        "reference database built"
    );
    if empty > 0 {
        tracing::warn!(empty, "reference entries the camera does not see");
    }
    Ok(db)
}

/// Every entry, pose-major then x, y, yaw. The rows of one pose and x are jobs shared out to
/// one thread per core; this thread collects them in order and reports progress.
fn render_entries(
    sil: &SilhouetteRenderer,
    grid: &Grid,
    n_poses: usize,
    progress: &mut impl FnMut(usize, usize),
) -> Vec<ReferenceEntry> {
    let nx = grid.xs_m.len();
    let jobs = n_poses * nx;
    let per_job = grid.ys_m.len() * grid.yaws_rad.len();
    let total = jobs * per_job;
    let job = |j: usize| {
        let (pose, x) = (j / nx, grid.xs_m[j % nx]);
        let mut out = Vec::with_capacity(per_job);
        for &y in &grid.ys_m {
            for &yaw in &grid.yaws_rad {
                out.push(ReferenceEntry {
                    pose: pose as u16,
                    x_m: x,
                    y_m: y,
                    yaw_rad: yaw,
                    silhouette: sil.render(pose, x, y, yaw),
                });
            }
        }
        out
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.max(1));
    let mut done: Vec<Option<Vec<ReferenceEntry>>> = (0..jobs).map(|_| None).collect();
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel();
        for _ in 0..threads {
            let tx = tx.clone();
            let (next, job) = (&next, &job);
            scope.spawn(move || {
                loop {
                    let j = next.fetch_add(1, Ordering::Relaxed);
                    if j >= jobs || tx.send((j, job(j))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut n = 0;
        for (j, rows) in rx {
            n += rows.len();
            done[j] = Some(rows);
            progress(n, total);
        }
    });
    done.into_iter().flatten().flatten().collect()
}

/// The lookup tolerances: how far the centroid and the box size of a part can be from those
/// of the nearest entry: half the change to the next entry along x, y and yaw (the nearest
/// entry is at most half a step away on each) added in quadrature, the maximum over all
/// entries, plus the configured slack for what the grid does not model (segmentation, noise).
fn measured_tolerance(
    grid: &Grid,
    entries: &[ReferenceEntry],
    n_poses: usize,
    spec: &ReferenceDbSpec,
) -> LookupTolerance {
    let (nx, ny, nyaw) = (grid.xs_m.len(), grid.ys_m.len(), grid.yaws_rad.len());
    let (mut centre, mut size) = (0.0f64, 0.0f64);
    for pose in 0..n_poses {
        for ix in 0..nx {
            for iy in 0..ny {
                for k in 0..nyaw {
                    let e = &entries[grid.index(pose, ix, iy, k)].silhouette;
                    if e.area_px == 0 {
                        continue;
                    }
                    let mut neighbours = vec![grid.index(pose, ix, iy, (k + 1) % nyaw)];
                    if ix + 1 < nx {
                        neighbours.push(grid.index(pose, ix + 1, iy, k));
                    }
                    if iy + 1 < ny {
                        neighbours.push(grid.index(pose, ix, iy + 1, k));
                    }
                    // half-steps along x, y and yaw move the image nearly orthogonally:
                    // their changes add in quadrature
                    let (mut c, mut w, mut h) = (0.0, 0.0, 0.0);
                    for n in neighbours {
                        let o = &entries[n].silhouette;
                        if o.area_px == 0 {
                            continue;
                        }
                        c += 0.25
                            * ((o.centre_px[0] - e.centre_px[0]).powi(2)
                                + (o.centre_px[1] - e.centre_px[1]).powi(2));
                        w += 0.25 * (f64::from(o.bbox.width) - f64::from(e.bbox.width)).powi(2);
                        h += 0.25 * (f64::from(o.bbox.height) - f64::from(e.bbox.height)).powi(2);
                    }
                    centre = centre.max(c.sqrt());
                    size = size.max(w.sqrt()).max(h.sqrt());
                }
            }
        }
    }
    LookupTolerance {
        centre_px: centre + spec.lookup_centre_slack_px,
        box_px: size + spec.lookup_box_slack_px,
    }
}
