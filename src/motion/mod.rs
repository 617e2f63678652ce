//! Motion in joint space. For now the paper's time model (section 6.4): per joint a
//! trapezoidal (or triangular) speed profile, all joints synchronised so that the slowest one
//! decides. The planner, smoothing and the last safety gate come with the motion-planning work.

pub mod time_model;

pub use time_model::{JointProfile, SyncedMotion, joint_time_s, motion_time_s};
