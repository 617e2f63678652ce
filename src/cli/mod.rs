//! Subcommands of the `pickcell` binary that do more than a few lines.

pub mod evaluate_vision;
pub mod grasps;
pub mod perceive;
pub mod precompute;
pub mod progress;
pub mod sim_images;
