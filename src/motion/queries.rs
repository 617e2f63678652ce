//! The cycle's motion queries for parts lying on the table (paper 6.5): ICP -> GP*, GP* ->
//! PP* (carrying), PP* -> GP* of the next part, each with the goal set of every
//! collision-free configuration the grasp analysis found. Used by the offline precomputed
//! paths, the benchmarks and the comparison with OMPL, all from a seed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cell::Cell;
use crate::cell::selfcheck::reach;
use crate::grasp::{Analyser, ObjectKind, Outcome, TableObject};
use crate::kinematics::JointVector;

/// Which motion of the cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum QueryKind {
    IcpToPick,
    PickToPlace,
    PlaceToPick,
}

impl QueryKind {
    pub const ALL: [QueryKind; 3] = [
        QueryKind::IcpToPick,
        QueryKind::PickToPlace,
        QueryKind::PlaceToPick,
    ];

    /// `ICP->GP*`, ...
    pub fn label(&self) -> &'static str {
        match self {
            QueryKind::IcpToPick => "ICP->GP*",
            QueryKind::PickToPlace => "GP*->PP*",
            QueryKind::PlaceToPick => "PP*->GP*",
        }
    }
}

/// One query: the part it is for, the start and the goal set, and whether the part is
/// carried (then the world is the carrying world of plan `carrying`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CycleQuery {
    pub kind: QueryKind,
    /// `T_base_part` of the part picked (row-major 4x4).
    pub t_base_part: [[f64; 4]; 4],
    pub start: JointVector,
    pub goals: Vec<JointVector>,
    pub carrying: Option<usize>,
}

/// A pickable part and its GP* configurations.
#[derive(Debug, Clone)]
pub struct PickablePart {
    pub t_base_part: nalgebra::Isometry3<f64>,
    pub plan: usize,
    pub gp_near: Vec<JointVector>,
}

/// The part lying alone at `(x, y, yaw)` of the table in the pose of plan `plan`, if it can
/// be picked.
pub fn pickable_at(
    cell: &Cell,
    analyser: &Analyser,
    plan: usize,
    x_m: f64,
    y_m: f64,
    yaw_rad: f64,
) -> Option<PickablePart> {
    let p = analyser.plans().nth(plan)?;
    let t_base_part = cell.part_at(x_m, y_m, yaw_rad, p.stable_pose);
    let objects = [TableObject {
        id: 0,
        kind: ObjectKind::Part {
            stable_pose: p.stable_pose,
            t_base_part,
        },
    }];
    match &analyser.analyse(cell, &objects).outcomes[0].1 {
        Outcome::Pickable(c) => Some(PickablePart {
            t_base_part,
            plan: c.plan,
            gp_near: c.configurations.iter().map(|k| k.q_gp_near()).collect(),
        }),
        _ => None,
    }
}

/// `count` pickable parts at seeded random places and yaws on the table (plan 0's pose),
/// and the three queries of each: from a free ICP configuration, from one of its GP*
/// configurations to every PP*, and from a PP* configuration back to every GP*.
pub fn cycle_queries(cell: &Cell, analyser: &Analyser, count: usize, seed: u64) -> Vec<CycleQuery> {
    let Some(plan) = analyser.plans().next().cloned() else {
        return Vec::new();
    };
    let icp = reach(
        cell,
        &cell.world,
        "ICP",
        &cell.t_base_tool0_icp,
        cell.safety_distance_m,
    )
    .free();
    let Ok(carrying) = cell.world_with(plan.grasp_opening_m, Some(&plan.t_tcp_part())) else {
        return Vec::new();
    };
    let pp = reach(
        cell,
        &carrying,
        "PP*",
        &plan.tool0_at_pp_near(cell),
        cell.safety_distance_m,
    )
    .free();
    if icp.is_empty() || pp.is_empty() {
        return Vec::new();
    }
    let half = [
        cell.file.light_table.inner_size_mm[0] * 0.5e-3,
        cell.file.light_table.inner_size_mm[1] * 0.5e-3,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut tries = 0;
    while out.len() < 3 * count && tries < 100 * count.max(1) {
        tries += 1;
        let (x, y) = (
            rng.random_range(-half[0]..half[0]),
            rng.random_range(-half[1]..half[1]),
        );
        let yaw = rng.random_range(0.0..std::f64::consts::TAU);
        let Some(part) = pickable_at(cell, analyser, 0, x, y, yaw) else {
            continue;
        };
        let m = part.t_base_part.to_homogeneous();
        let t: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        let gp_start = part.gp_near[rng.random_range(0..part.gp_near.len())];
        out.push(CycleQuery {
            kind: QueryKind::IcpToPick,
            t_base_part: t,
            start: icp[rng.random_range(0..icp.len())],
            goals: part.gp_near.clone(),
            carrying: None,
        });
        out.push(CycleQuery {
            kind: QueryKind::PickToPlace,
            t_base_part: t,
            start: gp_start,
            goals: pp.clone(),
            carrying: Some(part.plan),
        });
        out.push(CycleQuery {
            kind: QueryKind::PlaceToPick,
            t_base_part: t,
            start: pp[rng.random_range(0..pp.len())],
            goals: part.gp_near,
            carrying: None,
        });
    }
    out
}

impl CycleQuery {
    /// `T_base_part` of the part picked.
    pub fn t_base_part(&self) -> nalgebra::Isometry3<f64> {
        let m = nalgebra::Matrix4::from_fn(|i, j| self.t_base_part[i][j]);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
            nalgebra::UnitQuaternion::from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned()),
        )
    }

    /// The planning problem.
    pub fn problem(&self) -> super::ProblemDefinition {
        super::ProblemDefinition {
            start: self.start,
            goals: self.goals.clone(),
            carrying: self.carrying,
        }
    }

    /// The world of the query, from the cell's worlds built once
    /// ([`super::cell_roadmap::roadmap_worlds`]: empty-handed, then carrying each plan's
    /// part, so that their collision caches are shared): carrying the part, or empty-handed
    /// with the part lying on the table as an obstacle.
    pub fn world(&self, cell: &Cell, worlds: &[super::WorldValidity]) -> super::WorldValidity {
        match self.carrying.and_then(|p| worlds.get(p + 1)) {
            Some(w) => w.clone(),
            None => {
                let base = &worlds[0];
                let mut w = base.world.clone();
                put_part_on_table(cell, &mut w, &self.t_base_part());
                super::WorldValidity::new(w, base.margin_m)
            }
        }
    }
}

/// Puts one part lying at `t_base_part` into `world` (its hull, named as the grasp analysis
/// names objects), replacing any objects there were.
pub fn put_part_on_table(
    cell: &Cell,
    world: &mut crate::cell::CollisionWorld,
    t_base_part: &nalgebra::Isometry3<f64>,
) {
    world.replace_obstacles(
        crate::grasp::OBJECT_PREFIX,
        vec![crate::cell::Obstacle::new(
            format!("{}0", crate::grasp::OBJECT_PREFIX),
            (*cell.part.hull).clone(),
            t_base_part,
        )],
    );
}
