//! Forward kinematics from a URDF and analytic inverse kinematics of the UR family.
//!
//! # Frames and conventions
//! - Joint order everywhere: shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3
//!   ([`JointVector`]); SI units (m, rad).
//! - Poses are named `T_<parent>_<child>` (`t_dh0_tool0`: `tool0` in DH frame 0).
//! - pickcell's cell frame is URDF `base_link` (REP-103). The UR controller "Base" frame is
//!   DH frame 0 = URDF link `base`, turned by pi about z: [`t_base_link_dh0`].
//! - [`UrModel::fk`] / [`UrModel::ik`] work in DH frame 0 with `tool0` as the tool frame (the
//!   pendant's pose with a zero TCP).
//!
//! # Contents
//! - [`SerialChain`]: a URDF root->tip chain with fixed joints folded in, for the collision
//!   checker's inner loop (no allocation).
//! - [`KinematicTree`]: FK of a whole URDF with mimic joints (the Robotiq 2F-85), offline use.
//! - [`UrModel`]: nominal DH tables, closed-form FK and all-solutions IK
//!   ([`IkSolutions`], [`UrModel::ik_within_limits`]).
//! - [`check_joint_limits_plausible`]: catches limits given in degrees.

mod chain;
mod error;
mod limits;
mod tree;
mod ur_ik;
mod ur_model;
mod urdf_util;

pub use chain::SerialChain;
pub use error::KinematicsError;
pub use limits::{JointLimit, MAX_PLAUSIBLE_REVOLUTE_LIMIT_RAD, check_joint_limits_plausible};
pub use tree::KinematicTree;
pub use ur_ik::{FAMILY_TOL, IkSolution, IkSolutions, MERGE_EPS, WRIST_SINGULAR_EPS};
pub use ur_model::{JointVector, UrModel, t_base_link_dh0};
