//! Grasp validation (paper 5.4): the gripper alone clears the light table (an infinite plane,
//! since GP is not known in advance) at GP and through GP* <-> GP, and the fixture at PP and
//! through PP* <-> PP; the robot reaches PP, PP* and, for a part at the table centre, GP and
//! GP* in at least one collision-free configuration, with a straight tool motion between
//! them.
//!
//! The sequence checked is the cycle's: the open fingers (pregrasp opening) come down from
//! GP* to GP, close on the part (grasp opening), carry it up to GP*; at the press the part
//! goes in from PP* to PP, the fingers open, and the open gripper leaves from PP to PP*.

use nalgebra::Vector3;

use super::GraspError;
use super::plan::GraspPlan;
use super::tool::ToolSolids;
use super::tool_line::{ToolLineFault, check_tool_line, tool_line_configs};
use crate::cell::selfcheck::{PoseReach, reach};
use crate::cell::tool_bodies::PART;
use crate::cell::{Cell, CollisionPair, CollisionWorld};

/// Yaws of the part at the table centre at which GP is checked (the reach of a grasp on the
/// table depends on where the part lies; the statistics of [`super::statistics`] cover the
/// rest).
pub const CENTRE_YAWS: usize = 8;

/// What the validation of one grasp plan found.
#[derive(Debug, Clone)]
pub struct GraspValidation {
    pub name: String,
    /// Lowest point of the gripper above the table plane at GP, open (approach) and closed
    /// (retreat), metres, and the solid it belongs to.
    pub gp_plane_clearance_m: (f64, Option<String>),
    /// Whether the gripper clears the plane along GP -> GP* (the retreat must not go down).
    pub retreat_goes_up: bool,
    /// The first solid pair too close while the held part goes into the fixture (PP* -> PP).
    pub pp_insert_collision: Option<CollisionPair>,
    /// The first solid pair too close while the open gripper leaves the fixture (PP -> PP*).
    pub pp_leave_collision: Option<CollisionPair>,
    /// Reach of PP and PP*, and of GP and GP* at the table centre for each checked yaw.
    pub reach: Vec<PoseReach>,
    /// Configurations at PP from which the straight motion to PP* is free.
    pub pp_lines_free: usize,
    /// Yaws (of [`CENTRE_YAWS`]) at the table centre with a collision-free GP, GP* and line.
    pub centre_yaws_pickable: usize,
    /// Everything that makes the plan invalid; empty when it is valid.
    pub problems: Vec<String>,
}

impl GraspValidation {
    /// Whether the plan passed every check.
    pub fn is_valid(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Validates `plan` in `cell`.
///
/// # Errors
/// When a collision world of the grasp cannot be built (an opening outside the stroke).
pub fn validate_plan(cell: &Cell, plan: &GraspPlan) -> Result<GraspValidation, GraspError> {
    let wrap = |source| GraspError::World {
        index: plan.spec_index,
        name: plan.name.clone(),
        source: Box::new(source),
    };
    let open = cell
        .world_with(plan.pregrasp_opening_m, None)
        .map_err(wrap)?;
    let carrying = cell
        .world_with(plan.grasp_opening_m, Some(&plan.t_tcp_part()))
        .map_err(wrap)?;
    let mut placing = carrying.clone();
    for block in &cell.file.press.fixture {
        placing.allow(PART, &block.name);
    }
    let mut problems = Vec::new();
    let contact = cell.contact_clearance_m;
    let safety = cell.safety_distance_m;

    // GP against the infinite table plane, open and closed.
    let t_base_part = cell.part_at(0.0, 0.0, 0.0, plan.stable_pose);
    let tool0_gp = plan.tool0_at_gp(cell, &t_base_part);
    let open_tool = ToolSolids::of_world(&open).only(crate::cell::tool_bodies::GRIPPER);
    let closed_tool = ToolSolids::of_world(&carrying).only(crate::cell::tool_bodies::GRIPPER);
    let (h_open, s_open) = open_tool.height_above(&tool0_gp, &cell.t_base_table);
    let (h_closed, s_closed) = closed_tool.height_above(&tool0_gp, &cell.t_base_table);
    let gp_plane_clearance_m = if h_open <= h_closed {
        (h_open, s_open)
    } else {
        (h_closed, s_closed)
    };
    if gp_plane_clearance_m.0 < contact {
        problems.push(format!(
            "at GP the gripper ({}) is {:.2} mm above the table plane, less than the contact \
             clearance {:.2} mm",
            gp_plane_clearance_m.1.as_deref().unwrap_or("?"),
            gp_plane_clearance_m.0 * 1e3,
            contact * 1e3
        ));
    }
    let up = cell.t_base_table.rotation * Vector3::z();
    let retreat_goes_up = plan.pick_retreat_base_m(cell).dot(&up) > 0.0;
    if !retreat_goes_up {
        problems.push("the pick retreat GP -> GP* does not lead away from the table".into());
    }

    // PP against the fixture and the rest of the press, through the transitions.
    let obstacles = cell.world.obstacles();
    let tool0_pp = plan.tool0_at_pp(cell);
    let tool0_pp_near = plan.tool0_at_pp_near(cell);
    let into = plan.place_retreat_base_m(cell);
    let carried_tool = ToolSolids::of_world(&carrying);
    let part_in_fixture = |group: &str, name: &str| {
        group == PART && cell.file.press.fixture.iter().any(|b| b.name == name)
    };
    let pp_insert_collision =
        carried_tool.first_collision_along(&tool0_pp_near, &-into, obstacles, contact, &|g, n| {
            part_in_fixture(g, n)
        });
    if let Some(pair) = &pp_insert_collision {
        problems.push(format!("placing (PP* -> PP): {pair}"));
    }
    let open_all = ToolSolids::of_world(&open);
    let pp_leave_collision =
        open_all.first_collision_along(&tool0_pp, &into, obstacles, contact, &|_, _| false);
    if let Some(pair) = &pp_leave_collision {
        problems.push(format!("leaving the fixture (PP -> PP*): {pair}"));
    }

    // The robot at PP and PP*, and a straight line between them.
    let mut reaches = Vec::new();
    let pp = reach(
        cell,
        &placing,
        &format!("PP ({})", plan.name),
        &tool0_pp,
        contact,
    );
    let pp_near = reach(
        cell,
        &carrying,
        &format!("PP* ({})", plan.name),
        &tool0_pp_near,
        safety,
    );
    let pp_lines_free = pp
        .free()
        .iter()
        .filter(|q| {
            line_free(cell, &placing, q, &tool0_pp, &into, contact).is_ok()
                && line_free(cell, &open, q, &tool0_pp, &into, contact).is_ok()
        })
        .count();
    if pp_lines_free == 0 {
        problems.push(format!(
            "no collision-free configuration at PP with a free straight motion to PP* \
             ({} of {} configurations at PP free, {} at PP*)",
            pp.free().len(),
            pp.branches.len(),
            pp_near.free().len()
        ));
    }
    reaches.push(pp);
    reaches.push(pp_near);

    // GP and GP* at the table centre, for several yaws.
    let retreat = plan.pick_retreat_base_m(cell);
    let mut centre_yaws_pickable = 0;
    for k in 0..CENTRE_YAWS {
        let yaw = std::f64::consts::TAU * k as f64 / CENTRE_YAWS as f64;
        let t_base_part = cell.part_at(0.0, 0.0, yaw, plan.stable_pose);
        let tool0_gp = plan.tool0_at_gp(cell, &t_base_part);
        let gp = reach(
            cell,
            &open,
            &format!("GP centre yaw {:.0} deg ({})", yaw.to_degrees(), plan.name),
            &tool0_gp,
            contact,
        );
        let any = gp
            .free()
            .iter()
            .any(|q| line_free(cell, &open, q, &tool0_gp, &retreat, contact).is_ok());
        centre_yaws_pickable += usize::from(any);
        reaches.push(gp);
    }
    if centre_yaws_pickable == 0 {
        problems.push(
            "no yaw at the table centre has a collision-free GP with a free line to GP*".into(),
        );
    }

    Ok(GraspValidation {
        name: plan.name.clone(),
        gp_plane_clearance_m,
        retreat_goes_up,
        pp_insert_collision,
        pp_leave_collision,
        reach: reaches,
        pp_lines_free,
        centre_yaws_pickable,
        problems,
    })
}

/// Whether the straight flange motion from `tool0` (arm at `q`) by `shift` is free in `world`.
fn line_free(
    cell: &Cell,
    world: &CollisionWorld,
    q: &crate::kinematics::JointVector,
    tool0: &nalgebra::Isometry3<f64>,
    shift: &Vector3<f64>,
    margin_m: f64,
) -> Result<(), ToolLineFault> {
    let configs = tool_line_configs(cell, q, tool0, shift)?;
    check_tool_line(world, &configs, shift.norm(), margin_m)
}
