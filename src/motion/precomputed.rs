//! Offline path precomputation (paper 5.6 and 7): the roadmap extended with the paths of
//! parts at a grid of places and yaws on the table (ICP -> GP*, GP* -> PP*, PP* -> GP*), and
//! the paths whose ends are known in advance (between the ICP and PP* configurations) stored
//! whole.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::cell::Cell;
use crate::cell::selfcheck::reach;
use crate::grasp::Analyser;
use crate::kinematics::JointVector;

use super::plan::{PlanBudget, plan_motion};
use super::planner::SpaceInformation;
use super::prm::Roadmap;
use super::problem::{JointPath, ProblemDefinition};
use super::queries::pickable_at;
use super::simplify::SimplifyParams;
use super::space::JointSpace;
use super::validity::WorldValidity;

/// The grid of part places of the precomputed paths (the paper: 4 x 5 places, 8 yaws).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrecomputeGrid {
    pub x_count: usize,
    pub y_count: usize,
    pub yaw_count: usize,
    /// Places keep this far from the inner walls, metres (parts nearer cannot be picked).
    pub wall_margin_m: f64,
}

impl Default for PrecomputeGrid {
    fn default() -> Self {
        PrecomputeGrid {
            x_count: 4,
            y_count: 5,
            yaw_count: 8,
            wall_margin_m: 0.04,
        }
    }
}

/// A path stored whole, with its ends named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredPath {
    /// `ICP#0 -> PP*#1 (carrying barrel pinch)`, ...
    pub name: String,
    pub carrying: Option<usize>,
    pub path: JointPath,
    /// Its stop-and-go trajectory's duration, seconds.
    pub duration_s: f64,
}

/// What the precomputation added.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PrecomputeReport {
    pub cases: usize,
    pub pickable_cases: usize,
    pub paths_added: usize,
    pub paths_failed: usize,
    pub stored: Vec<StoredPath>,
}

/// Plans the grid's cases and the fixed paths and adds them to `roadmap`, whose worlds are
/// `worlds` (those of [`super::cell_roadmap::roadmap_worlds`]); `analyser` is the grasp
/// analysis of the cell's plans. `progress(stage, done, total)`.
pub fn extend_roadmap(
    cell: &Cell,
    analyser: &Analyser,
    worlds: &[WorldValidity],
    roadmap: &mut Roadmap,
    grid: &PrecomputeGrid,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> PrecomputeReport {
    let mut report = PrecomputeReport::default();
    let Some(plan) = analyser.plans().next() else {
        return report;
    };
    if worlds.len() < 2 {
        return report;
    }
    let space = JointSpace::new(&cell.robot.limits);
    let margin = cell.safety_distance_m;
    let icp = reach(
        cell,
        &worlds[0].world,
        "ICP",
        &cell.t_base_tool0_icp,
        margin,
    )
    .free();
    let pp = reach(
        cell,
        &worlds[1].world,
        "PP*",
        &plan.tool0_at_pp_near(cell),
        margin,
    )
    .free();
    // Budgets far beyond what the searches take, so that they end by their own counts (20
    // shortcut attempts failed in a row, the RRT-Connect iterations), not by the clock: the
    // same cell gives the same paths however loaded the machine is.
    let budget = PlanBudget {
        query: Duration::from_secs(30),
        smoothing: Duration::from_secs(30),
    };
    let smoothing = SimplifyParams {
        max_failures: 20,
        ..Default::default()
    };
    let half = [
        cell.file.light_table.inner_size_mm[0] * 0.5e-3 - grid.wall_margin_m,
        cell.file.light_table.inner_size_mm[1] * 0.5e-3 - grid.wall_margin_m,
    ];
    let at = |i: usize, n: usize, h: f64| {
        if n <= 1 {
            0.0
        } else {
            -h + 2.0 * h * i as f64 / (n - 1) as f64
        }
    };
    let total = grid.x_count * grid.y_count * grid.yaw_count;
    let mut planned: Vec<(JointPath, usize)> = Vec::new();
    let solve = |rm: &Roadmap,
                 world: &WorldValidity,
                 start: JointVector,
                 goals: Vec<JointVector>,
                 carrying: Option<usize>,
                 report: &mut PrecomputeReport|
     -> Option<JointPath> {
        let problem = ProblemDefinition {
            start,
            goals,
            carrying,
        };
        let p = plan_motion(rm, world, &problem, &budget, &smoothing);
        match (p.approved().is_some(), p.path) {
            (true, Some(path)) => Some(path),
            _ => {
                report.paths_failed += 1;
                None
            }
        }
    };
    for ix in 0..grid.x_count {
        for iy in 0..grid.y_count {
            for k in 0..grid.yaw_count {
                let done = (ix * grid.y_count + iy) * grid.yaw_count + k;
                progress("precomputed paths", done, total);
                report.cases += 1;
                let yaw = std::f64::consts::TAU * k as f64 / grid.yaw_count as f64;
                let (x, y) = (at(ix, grid.x_count, half[0]), at(iy, grid.y_count, half[1]));
                let Some(part) = pickable_at(cell, analyser, 0, x, y, yaw) else {
                    continue;
                };
                report.pickable_cases += 1;
                let mut on_table = worlds[0].world.clone();
                super::queries::put_part_on_table(cell, &mut on_table, &part.t_base_part);
                let on_table = WorldValidity::new(on_table, margin);
                let gp = part.gp_near[0];
                if let Some(p) = solve(
                    roadmap,
                    &on_table,
                    icp[0],
                    part.gp_near.clone(),
                    None,
                    &mut report,
                ) {
                    planned.push((p, 0));
                }
                if let Some(p) = solve(roadmap, &worlds[1], gp, pp.clone(), Some(0), &mut report) {
                    planned.push((p, 1));
                }
                if let Some(p) = solve(
                    roadmap,
                    &on_table,
                    pp[0],
                    part.gp_near.clone(),
                    None,
                    &mut report,
                ) {
                    planned.push((p, 0));
                }
                // keep what was learnt for the next cases
                for (p, w) in planned.drain(..) {
                    let si = SpaceInformation::of_world(&space, &worlds[w]);
                    roadmap.add_path(&si, &p, w);
                    report.paths_added += 1;
                }
            }
        }
    }
    progress("precomputed paths", total, total);
    // the new nodes' other edges, checked in every world so the roadmap stays fully known
    for (w, world) in worlds.iter().enumerate() {
        // one after another, in a fixed order: the solids' support searches start from where
        // the last one ended, so checking in parallel would make borderline verdicts, and with
        // them the roadmap, depend on the threads' timing
        let si = SpaceInformation::of_world(&space, world);
        roadmap.check_edges(&si, w, &mut |d, t| progress("new edges", d, t));
    }
    // the fixed paths: ICP <-> PP* for every pair of configurations
    for (i, a) in icp.iter().enumerate() {
        for (j, b) in pp.iter().enumerate() {
            for (name, start, goal, w, carrying) in [
                (
                    format!("ICP#{i} -> PP*#{j} (carrying {})", plan.name),
                    a,
                    b,
                    1,
                    Some(0),
                ),
                (format!("PP*#{j} -> ICP#{i}"), b, a, 0, None),
            ] {
                if let Some(path) = solve(
                    roadmap,
                    &worlds[w],
                    *start,
                    vec![*goal],
                    carrying,
                    &mut report,
                ) {
                    let duration_s =
                        super::trajectory::Trajectory::stop_and_go(&path, &cell.robot.limits)
                            .duration_s();
                    report.stored.push(StoredPath {
                        name,
                        carrying,
                        path,
                        duration_s,
                    });
                }
            }
        }
    }
    report
}
