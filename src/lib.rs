//! pickcell: a cell controller for 2D-vision-guided robotic pick-and-place.
//!
//! Parts tipped in bulk onto a backlit vibratory light table are recognised by their stable
//! resting pose, localised, picked by a UR arm with a two-finger gripper and placed into a
//! press fixture behind an obstacle wall. The method follows the paper in
//! `shared/paper/pick-and-place-planning.txt`; `shared/docs/architecture.md` maps its steps to
//! the modules below. The modules before `cell` do no I/O beyond reading the files they are
//! handed, so the daemon, the simulator, the tests and the benchmarks all run the same code.
//!
//! - [`geometry`]: triangle meshes (STL, OBJ), mass properties, convex hulls, stable poses.
//! - [`kinematics`]: forward kinematics from a URDF, analytic inverse kinematics of the UR family.
//! - [`config`]: the serde schema of a cell, its validation, the embedded default cell.
//! - [`cell`]: the collision world (robot links, gripper, static cell, parts) on parry3d-f64.
//! - [`grasp`]: grasp plans, their validation, pickability analysis and statistics.
//! - [`motion`]: the joint-space time model and motion primitives.
//! - [`precompute`]: the offline stage and the versioned cell bundle it writes.
//! - [`sim`]: simulated inputs (camera frames with the defects of real ones; the simulated
//!   light table: drops, stacking, leaning and unsettled parts, images with ground truth).
//! - [`pictures`]: pictures for people (stable poses, reference sheet, perception debug).
//! - [`vision`]: camera model, renderer, reference database, segmentation, markers and
//!   the perception pipeline (paper 5.2 and 6.1).

pub mod cell;
pub mod config;
pub mod geometry;
pub mod grasp;
pub mod kinematics;
pub mod motion;
pub mod pictures;
pub mod precompute;
pub mod sim;
pub mod vision;
