//! Grasp and configuration analysis (paper 6.2-6.3): which of the parts on the table can be
//! picked now, in which arm configurations, and which must be picked before which.
//!
//! For each identified part in a pose that has a grasp plan:
//! 1. the gripper alone (with the camera), open, coming down from GP* to GP, and closed with
//!    the part going back up, against the static cell: a collision means "not pickable"
//!    (typically a light-table wall);
//! 2. the same against the other objects: a graspable part in the way must be picked first
//!    (a precedence); anything else in the way (an unidentified object, a part in a pose
//!    without a grasp) makes the part not pickable;
//! 3. every IK branch at GP: collision-free at GP (contact clearance), at GP* (safety
//!    distance) and along the straight tool motion between them, with the other objects as
//!    obstacles except those that must be picked before;
//! 4. parts in a precedence cycle, or preceded by a part that cannot be picked, are blocked.
//!
//! Everything here is a plain function of the cell and the objects: no I/O, no clocks.

use std::sync::Arc;

use nalgebra::{Isometry3, Vector3};

use super::GraspError;
use super::plan::GraspPlan;
use super::tool::ToolSolids;
use super::tool_line::{ToolLineFault, check_tool_line, tool_line_configs};
use crate::cell::selfcheck::reach;
use crate::cell::tool_bodies::PART;
use crate::cell::{Cell, CollisionPair, CollisionWorld, ConvexShape, Obstacle};
use crate::kinematics::JointVector;

/// Name prefix of the objects on the table in collision worlds.
pub const OBJECT_PREFIX: &str = "object_";
/// The obstacle the part rests on (allowed to touch the carried part as it lifts off).
const TABLE_SURFACE: &str = "light_table_body";

/// Something lying on the light table.
#[derive(Debug, Clone)]
pub struct TableObject {
    /// Caller's id, reported back.
    pub id: usize,
    pub kind: ObjectKind,
}

/// What the vision (or the simulator) made of an object.
#[derive(Debug, Clone)]
pub enum ObjectKind {
    /// Identified in stable pose `stable_pose` (an index in `PartModel::stable_poses`) at
    /// `t_base_part`.
    Part {
        stable_pose: usize,
        t_base_part: Isometry3<f64>,
    },
    /// Not identified: a convex solid that bounds it, at `t_base_obstacle`.
    Obstacle {
        shape: Arc<ConvexShape>,
        t_base_obstacle: Isometry3<f64>,
    },
}

/// Why a part cannot be picked now (the paper's Table IV categories of this stage).
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// Its stable pose has no grasp plan.
    NotGraspable,
    /// The gripper collides with the static cell (light-table walls...).
    GripperHitsCell(CollisionPair),
    /// The gripper collides with an object that cannot be removed first.
    GripperHitsObjects(CollisionPair),
    /// No arm configuration reaches GP and GP* collision-free.
    NoCollisionFreeConfiguration(String),
    /// In a precedence cycle, or preceded by a part that cannot be picked.
    BlockedByPrecedence,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::NotGraspable => write!(f, "not graspable (no grasp plan for its pose)"),
            Rejection::GripperHitsCell(p) => write!(f, "gripper collides with the cell: {p}"),
            Rejection::GripperHitsObjects(p) => {
                write!(f, "gripper collides with other parts: {p}")
            }
            Rejection::NoCollisionFreeConfiguration(why) => {
                write!(f, "no collision-free configuration: {why}")
            }
            Rejection::BlockedByPrecedence => write!(f, "blocked by precedence"),
        }
    }
}

/// One arm configuration for picking a part: at GP, then along the straight tool motion,
/// ending at GP*.
#[derive(Debug, Clone, PartialEq)]
pub struct PickConfiguration {
    pub q_gp: JointVector,
    /// From `q_gp` (first) to the configuration at GP* (last).
    pub line: Vec<JointVector>,
}

impl PickConfiguration {
    /// The configuration at GP*.
    pub fn q_gp_near(&self) -> JointVector {
        *self.line.last().unwrap_or(&self.q_gp)
    }
}

/// A part that can be picked.
#[derive(Debug, Clone, PartialEq)]
pub struct PickCandidate {
    pub id: usize,
    /// Index of the grasp plan used.
    pub plan: usize,
    pub tool0_gp: Isometry3<f64>,
    pub tool0_gp_near: Isometry3<f64>,
    pub configurations: Vec<PickConfiguration>,
    /// Ids of the parts that must be picked before this one.
    pub after: Vec<usize>,
}

/// The outcome for one object.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Pickable(PickCandidate),
    Rejected(Rejection),
    /// An unidentified object: an obstacle, not a part to pick.
    Obstacle,
}

/// The analysis of one arrangement, in the order of the objects given.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    pub outcomes: Vec<(usize, Outcome)>,
}

impl Candidates {
    /// The pickable parts.
    pub fn pickable(&self) -> impl Iterator<Item = &PickCandidate> {
        self.outcomes.iter().filter_map(|(_, o)| match o {
            Outcome::Pickable(c) => Some(c),
            _ => None,
        })
    }
}

/// The worlds and tool models of one grasp plan, built once.
#[derive(Debug, Clone)]
struct PlanWorlds {
    plan: GraspPlan,
    /// The gripper at the pregrasp opening, nothing carried.
    open: CollisionWorld,
    /// The gripper at the grasp opening holding the part, which may touch the table surface.
    carrying: CollisionWorld,
    open_tool: ToolSolids,
    carrying_tool: ToolSolids,
}

/// The analysis of a cell's grasp plans, ready to run on arrangements of parts.
#[derive(Debug, Clone)]
pub struct Analyser {
    plans: Vec<PlanWorlds>,
    contact_m: f64,
    safety_m: f64,
}

impl Analyser {
    /// Prepares the collision worlds of every plan.
    ///
    /// # Errors
    /// When a plan's world cannot be built (an opening outside the gripper's stroke).
    pub fn new(cell: &Cell, plans: &[GraspPlan]) -> Result<Analyser, GraspError> {
        let plans = plans
            .iter()
            .map(|plan| {
                let wrap = |source| GraspError::World {
                    index: plan.spec_index,
                    name: plan.name.clone(),
                    source: Box::new(source),
                };
                let open = cell
                    .world_with(plan.pregrasp_opening_m, None)
                    .map_err(wrap)?;
                let mut carrying = cell
                    .world_with(plan.grasp_opening_m, Some(&plan.t_tcp_part()))
                    .map_err(wrap)?;
                carrying.allow(PART, TABLE_SURFACE);
                Ok(PlanWorlds {
                    plan: plan.clone(),
                    open_tool: ToolSolids::of_world(&open),
                    carrying_tool: ToolSolids::of_world(&carrying),
                    open,
                    carrying,
                })
            })
            .collect::<Result<Vec<_>, GraspError>>()?;
        Ok(Analyser {
            plans,
            contact_m: cell.contact_clearance_m,
            safety_m: cell.safety_distance_m,
        })
    }

    /// The grasp plans, in the order given to [`Analyser::new`].
    pub fn plans(&self) -> impl Iterator<Item = &GraspPlan> {
        self.plans.iter().map(|p| &p.plan)
    }

    /// Analyses one arrangement of objects on the table.
    pub fn analyse(&self, cell: &Cell, objects: &[TableObject]) -> Candidates {
        let solids: Vec<Obstacle> = objects.iter().map(|o| object_obstacle(cell, o)).collect();
        let graspable: Vec<Option<usize>> = objects.iter().map(|o| self.plan_for(o)).collect();
        let mut outcomes: Vec<(usize, Outcome)> = Vec::with_capacity(objects.len());
        for (i, object) in objects.iter().enumerate() {
            let outcome = match (&object.kind, graspable[i]) {
                (ObjectKind::Obstacle { .. }, _) => Outcome::Obstacle,
                (ObjectKind::Part { .. }, None) => Outcome::Rejected(Rejection::NotGraspable),
                (ObjectKind::Part { t_base_part, .. }, Some(p)) => {
                    self.analyse_part(cell, objects, &solids, &graspable, i, p, t_base_part)
                }
            };
            outcomes.push((object.id, outcome));
        }
        block_by_precedence(&mut outcomes);
        Candidates { outcomes }
    }

    fn plan_for(&self, object: &TableObject) -> Option<usize> {
        match object.kind {
            ObjectKind::Part { stable_pose, .. } => self
                .plans
                .iter()
                .position(|p| p.plan.stable_pose == stable_pose),
            ObjectKind::Obstacle { .. } => None,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn analyse_part(
        &self,
        cell: &Cell,
        objects: &[TableObject],
        solids: &[Obstacle],
        graspable: &[Option<usize>],
        index: usize,
        plan_index: usize,
        t_base_part: &Isometry3<f64>,
    ) -> Outcome {
        let pw = &self.plans[plan_index];
        let plan = &pw.plan;
        let tool0_gp = plan.tool0_at_gp(cell, t_base_part);
        let tool0_gp_near = plan.tool0_at_gp_near(cell, t_base_part);
        let up = plan.pick_retreat_base_m(cell);
        let down: Vector3<f64> = -up;

        // 1. The tool alone against the static cell.
        let statics = cell.world.obstacles();
        let hit = pw
            .open_tool
            .first_collision_along(&tool0_gp_near, &down, statics, self.contact_m, &|_, _| {
                false
            })
            .or_else(|| {
                pw.carrying_tool.first_collision_along(
                    &tool0_gp,
                    &up,
                    statics,
                    self.contact_m,
                    &|g, n| g == PART && n == TABLE_SURFACE,
                )
            });
        if let Some(pair) = hit {
            return Outcome::Rejected(Rejection::GripperHitsCell(pair));
        }

        // 2. The tool alone against the other objects: precedences or a rejection.
        let mut after = Vec::new();
        for (j, other) in solids.iter().enumerate() {
            if j == index {
                continue;
            }
            let one = std::slice::from_ref(other);
            let hit = pw
                .open_tool
                .first_collision_along(&tool0_gp_near, &down, one, self.contact_m, &|_, _| false)
                .or_else(|| {
                    pw.carrying_tool.first_collision_along(
                        &tool0_gp,
                        &up,
                        one,
                        self.contact_m,
                        &|_, _| false,
                    )
                });
            if let Some(pair) = hit {
                if graspable[j].is_some() {
                    after.push(objects[j].id);
                } else {
                    return Outcome::Rejected(Rejection::GripperHitsObjects(pair));
                }
            }
        }

        // 3. Arm configurations, with the other objects (but those picked before) in place.
        let others: Vec<Obstacle> = solids
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != index && !after.contains(&objects[*j].id))
            .map(|(_, o)| o.clone())
            .collect();
        let mut open = pw.open.clone();
        open.replace_obstacles(OBJECT_PREFIX, others.clone());
        let mut carrying = pw.carrying.clone();
        carrying.replace_obstacles(OBJECT_PREFIX, others);
        let gp = reach(cell, &open, "GP", &tool0_gp, self.contact_m);
        if gp.branches.is_empty() {
            return Outcome::Rejected(Rejection::NoCollisionFreeConfiguration(
                "GP is out of reach".into(),
            ));
        }
        let mut configurations = Vec::new();
        let mut last_fault = None;
        for q in gp.free() {
            match self.pick_line(cell, &open, &carrying, &q, &tool0_gp, &up) {
                Ok(line) => configurations.push(PickConfiguration { q_gp: q, line }),
                Err(fault) => last_fault = Some(fault.to_string()),
            }
        }
        if configurations.is_empty() {
            let why = match last_fault {
                Some(f) => format!("every free configuration at GP fails on the way up ({f})"),
                None => {
                    let first = gp.branches.iter().find_map(|(_, c)| c.clone());
                    match first {
                        Some(p) => format!("every configuration at GP collides (e.g. {p})"),
                        None => "every configuration at GP collides".into(),
                    }
                }
            };
            return Outcome::Rejected(Rejection::NoCollisionFreeConfiguration(why));
        }
        Outcome::Pickable(PickCandidate {
            id: objects[index].id,
            plan: plan_index,
            tool0_gp,
            tool0_gp_near,
            configurations,
            after,
        })
    }

    /// The straight tool motion GP -> GP* from `q`: free with the open gripper (coming down)
    /// and with the part held (going up), and GP* free with the safety distance.
    fn pick_line(
        &self,
        cell: &Cell,
        open: &CollisionWorld,
        carrying: &CollisionWorld,
        q: &JointVector,
        tool0_gp: &Isometry3<f64>,
        up: &Vector3<f64>,
    ) -> Result<Vec<JointVector>, ToolLineFault> {
        let line = tool_line_configs(cell, q, tool0_gp, up)?;
        let length = up.norm();
        let end = *line.last().unwrap_or(q);
        if let Some(pair) = carrying.first_collision(&end, self.safety_m) {
            return Err(ToolLineFault::Collides { at_m: length, pair });
        }
        check_tool_line(open, &line, length, self.contact_m)?;
        check_tool_line(carrying, &line, length, self.contact_m)?;
        Ok(line)
    }
}

/// An object as an obstacle of the collision world (a part by its convex hull).
fn object_obstacle(cell: &Cell, object: &TableObject) -> Obstacle {
    let name = format!("{OBJECT_PREFIX}{}", object.id);
    match &object.kind {
        ObjectKind::Part { t_base_part, .. } => {
            Obstacle::new(name, (*cell.part.hull).clone(), t_base_part)
        }
        ObjectKind::Obstacle {
            shape,
            t_base_obstacle,
        } => Obstacle::new(name, (**shape).clone(), t_base_obstacle),
    }
}

/// Marks as blocked every pickable part in a precedence cycle or preceded (directly or
/// through others) by a part that cannot be picked.
fn block_by_precedence(outcomes: &mut [(usize, Outcome)]) {
    // A part is clear when every part it waits for is pickable and clear; growing the set
    // until it stops leaves out exactly the cycles and what hangs on an unpickable part.
    let mut clear: Vec<usize> = Vec::new();
    loop {
        let before = clear.len();
        for (id, o) in outcomes.iter() {
            if let Outcome::Pickable(c) = o
                && !clear.contains(id)
                && c.after.iter().all(|a| clear.contains(a))
            {
                clear.push(*id);
            }
        }
        if clear.len() == before {
            break;
        }
    }
    for (id, o) in outcomes.iter_mut() {
        if matches!(o, Outcome::Pickable(_)) && !clear.contains(id) {
            *o = Outcome::Rejected(Rejection::BlockedByPrecedence);
        }
    }
}
