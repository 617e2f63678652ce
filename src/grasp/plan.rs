//! Grasp plans (paper 5.3): for each graspable stable pose, where the TCP goes on the part,
//! the finger openings, and the near poses GP* and PP* as short straight offsets.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::cell::Cell;
use crate::config::iso_from_pose;

/// One grasp plan, resolved against the cell: the stable pose it is for and its offsets in
/// metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspPlan {
    pub name: String,
    /// Index in the cell file's `grasps`.
    pub spec_index: usize,
    /// Index of the stable pose (in `PartModel::stable_poses`) the grasp is for.
    pub stable_pose: usize,
    /// `T_part_tcp` when the fingers close on the part.
    pub t_part_tcp: Isometry3<f64>,
    /// Finger opening on the way in (GP* -> GP) and out of the fixture (PP -> PP*), metres.
    pub pregrasp_opening_m: f64,
    /// Finger opening while the part is held, metres.
    pub grasp_opening_m: f64,
    /// GP* is GP moved by this vector of the light-table frame, metres.
    pub pick_retreat_table_m: Vector3<f64>,
    /// PP* is PP moved by this vector of the fixture frame, metres.
    pub place_retreat_fixture_m: Vector3<f64>,
}

impl GraspPlan {
    /// The plans of every grasp in the cell file, in file order. Each grasp's stable pose
    /// was matched when the cell was built.
    pub fn all(cell: &Cell) -> Vec<GraspPlan> {
        cell.file
            .grasps
            .iter()
            .zip(&cell.part.grasp_poses)
            .enumerate()
            .map(|(i, (g, &pose))| GraspPlan {
                name: g.name.clone(),
                spec_index: i,
                stable_pose: pose,
                t_part_tcp: iso_from_pose(&g.t_part_tcp),
                pregrasp_opening_m: g.pregrasp_opening_mm * 1e-3,
                grasp_opening_m: g.grasp_opening_mm * 1e-3,
                pick_retreat_table_m: Vector3::from(g.pick_retreat_mm) * 1e-3,
                place_retreat_fixture_m: Vector3::from(g.place_retreat_mm) * 1e-3,
            })
            .collect()
    }

    /// `T_base_tool0` at GP for a part lying at `t_base_part`.
    pub fn tool0_at_gp(&self, cell: &Cell, t_base_part: &Isometry3<f64>) -> Isometry3<f64> {
        cell.tool0_for_tcp(&(t_base_part * self.t_part_tcp))
    }

    /// The pick retreat (GP -> GP*) as a vector of the base frame, metres.
    pub fn pick_retreat_base_m(&self, cell: &Cell) -> Vector3<f64> {
        cell.t_base_table.rotation * self.pick_retreat_table_m
    }

    /// `T_base_tool0` at GP* for a part lying at `t_base_part`.
    pub fn tool0_at_gp_near(&self, cell: &Cell, t_base_part: &Isometry3<f64>) -> Isometry3<f64> {
        Translation3::from(self.pick_retreat_base_m(cell)) * self.tool0_at_gp(cell, t_base_part)
    }

    /// `T_base_part` of the part in the fixture (PP).
    pub fn part_at_pp(cell: &Cell) -> Isometry3<f64> {
        cell.t_base_fixture * cell.t_fixture_part_pp
    }

    /// `T_base_tool0` at PP.
    pub fn tool0_at_pp(&self, cell: &Cell) -> Isometry3<f64> {
        self.tool0_at_gp(cell, &Self::part_at_pp(cell))
    }

    /// The place retreat (PP -> PP*) as a vector of the base frame, metres.
    pub fn place_retreat_base_m(&self, cell: &Cell) -> Vector3<f64> {
        cell.t_base_fixture.rotation * self.place_retreat_fixture_m
    }

    /// `T_base_tool0` at PP*.
    pub fn tool0_at_pp_near(&self, cell: &Cell) -> Isometry3<f64> {
        Translation3::from(self.place_retreat_base_m(cell)) * self.tool0_at_pp(cell)
    }

    /// `T_tcp_part` while the part is held.
    pub fn t_tcp_part(&self) -> Isometry3<f64> {
        self.t_part_tcp.inverse()
    }
}
