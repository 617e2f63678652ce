//! The offline stage (paper 5.1-5.4, 5.6's storage side): everything that can be computed
//! before a part is seen, run once per cell configuration and stored in a cell bundle
//! ([`bundle`]), so that the online cycle only looks things up.

pub mod bundle;
mod error;

use std::time::Instant;

pub use bundle::{
    BUNDLE_FORMAT_VERSION, BundleContent, BundleHeader, CellBundle, GraspCheck, StageTimes,
    read_bundle_header,
};
pub use error::BundleError;

use crate::cell::Cell;
use crate::grasp::{Analyser, DropParams, GraspPlan, drop_statistics, validate_plan};
use crate::motion::PrmParams;
use crate::motion::cell_roadmap::{build_roadmap, roadmap_worlds};
use crate::motion::precomputed::{PrecomputeGrid, extend_roadmap};
use crate::vision::reference::ReferenceDb;

/// Settings of a precompute run that are not part of the cell file (the roadmap, the grid of
/// precomputed paths and the reference database are: `planning` and `reference_db`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PrecomputeParams {
    /// The random drops of the pickability statistics.
    pub drops: DropParams,
}

/// Progress of a precompute run: the stage's name, steps done, steps in all.
pub type Progress<'a> = &'a mut dyn FnMut(&str, usize, usize);

/// Runs every offline stage for `cell` and returns the bundle.
///
/// # Errors
/// When a grasp plan's collision world cannot be built or a parameter is out of range.
pub fn precompute(
    cell: &Cell,
    params: &PrecomputeParams,
    progress: Progress,
) -> Result<CellBundle, BundleError> {
    let mut times = StageTimes::default();
    let mut clock = Instant::now();
    let mut lap = |name: &str, times: &mut StageTimes| {
        times
            .stages
            .push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };

    let plans = GraspPlan::all(cell);
    let mut grasp_checks = Vec::new();
    for (i, plan) in plans.iter().enumerate() {
        progress("grasp validation", i, plans.len());
        let v = validate_plan(cell, plan)?;
        grasp_checks.push(GraspCheck {
            name: v.name.clone(),
            valid: v.is_valid(),
            problems: v.problems.clone(),
            gp_plane_clearance_m: v.gp_plane_clearance_m.0,
            pp_lines_free: v.pp_lines_free,
            centre_yaws_pickable: v.centre_yaws_pickable,
        });
    }
    progress("grasp validation", plans.len(), plans.len());
    lap("grasp validation", &mut times);

    let analyser = Analyser::new(cell, &plans)?;
    let pick_statistics = drop_statistics(cell, &analyser, &params.drops, &mut |done, total| {
        progress("pickability statistics", done, total)
    })?;
    lap("pickability statistics", &mut times);
    tracing::info!(
        pickable = pick_statistics.pickable,
        total = pick_statistics.total,
        "pickability statistics"
    );

    let spec = &cell.file.planning;
    let prm = PrmParams {
        nodes: spec.roadmap_nodes,
        neighbours: spec.roadmap_neighbours,
        seed: spec.roadmap_seed,
    };
    let grid = PrecomputeGrid {
        x_count: spec.precomputed_grid[0],
        y_count: spec.precomputed_grid[1],
        yaw_count: spec.precomputed_grid[2],
        wall_margin_m: spec.precomputed_wall_margin_mm * 1e-3,
    };
    let worlds = roadmap_worlds(cell, &plans).map_err(crate::motion::MotionError::from)?;
    let mut roadmap = build_roadmap(cell, &plans, &worlds, &prm, &mut |s, d, t| {
        progress(s, d, t)
    });
    lap("roadmap", &mut times);
    let precomputed = extend_roadmap(cell, &analyser, &worlds, &mut roadmap, &grid, progress);
    lap("precomputed paths", &mut times);
    tracing::info!(
        nodes = roadmap.nodes.len(),
        edges = roadmap.edges.len(),
        paths = precomputed.paths_added,
        failed = precomputed.paths_failed,
        "roadmap"
    );

    let reference = ReferenceDb::for_cell(cell, |d, t| progress("reference database", d, t))?;
    lap("reference database", &mut times);

    Ok(CellBundle {
        cell_digest: cell.digest,
        content: BundleContent {
            made_by: format!("pickcell {}", env!("CARGO_PKG_VERSION")),
            stable_poses: cell.part.stable_poses.clone(),
            grasp_plans: plans,
            grasp_checks,
            pick_statistics,
            roadmap,
            precomputed,
            reference,
            times,
        },
    })
}
