//! The roadmap of a cell (paper 5.6): sampled over the joint space, seeded with the key
//! configurations (every collision-free branch of the ICP, PP* and a GP* at the table
//! centre), its edges checked for every world the cell knows in advance: empty-handed, and
//! carrying the part of each grasp plan.

use crate::cell::Cell;
use crate::cell::selfcheck::reach;
use crate::grasp::GraspPlan;
use crate::kinematics::JointVector;

use super::planner::SpaceInformation;
use super::prm::{PrmParams, Roadmap};
use super::space::JointSpace;
use super::validity::WorldValidity;

/// The worlds a roadmap's verdicts are for: index 0 empty-handed (the gripper at the travel
/// opening), 1 + i carrying the part of `plans[i]`.
pub fn roadmap_worlds(
    cell: &Cell,
    plans: &[GraspPlan],
) -> Result<Vec<WorldValidity>, crate::cell::CellError> {
    let mut out = vec![WorldValidity::new(
        cell.world.clone(),
        cell.safety_distance_m,
    )];
    for p in plans {
        let w = cell.world_with(p.grasp_opening_m, Some(&p.t_tcp_part()))?;
        out.push(WorldValidity::new(w, cell.safety_distance_m));
    }
    Ok(out)
}

/// The key configurations of the cycle: every collision-free branch at the ICP, at PP* of
/// each plan (carrying), and at GP* over a part at the table centre.
pub fn key_configurations(
    cell: &Cell,
    plans: &[GraspPlan],
    worlds: &[WorldValidity],
) -> Vec<JointVector> {
    let mut out = reach(
        cell,
        &worlds[0].world,
        "ICP",
        &cell.t_base_tool0_icp,
        cell.safety_distance_m,
    )
    .free();
    for (i, p) in plans.iter().enumerate() {
        out.extend(
            reach(
                cell,
                &worlds[i + 1].world,
                "PP*",
                &p.tool0_at_pp_near(cell),
                cell.safety_distance_m,
            )
            .free(),
        );
        let part = cell.part_at(0.0, 0.0, 0.0, p.stable_pose);
        out.extend(
            reach(
                cell,
                &worlds[i + 1].world,
                "GP*",
                &p.tool0_at_gp_near(cell, &part),
                cell.safety_distance_m,
            )
            .free(),
        );
    }
    out
}

/// Builds the roadmap: nodes valid empty-handed, each edge checked in every world of
/// `worlds` (those of [`roadmap_worlds`], built once by the caller so that their collision
/// caches serve every later stage too). `progress(stage, done, total)`.
pub fn build_roadmap(
    cell: &Cell,
    plans: &[GraspPlan],
    worlds: &[WorldValidity],
    params: &PrmParams,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Roadmap {
    let space = JointSpace::new(&cell.robot.limits);
    let seeds = key_configurations(cell, plans, worlds);
    let mut roadmap = Roadmap::new(*params, &cell.robot.limits, worlds.len());
    let si = |w| SpaceInformation::of_world(&space, w);
    roadmap.sample(&si(&worlds[0]), &seeds, &mut |d, t| {
        progress("roadmap nodes", d, t)
    });
    for (i, w) in worlds.iter().enumerate() {
        let stage = if i == 0 {
            "roadmap edges".to_string()
        } else {
            format!("roadmap edges, carrying ({})", plans[i - 1].name)
        };
        roadmap.check_edges(&si(w), i, &mut |d, t| progress(&stage, d, t));
    }
    roadmap
}
