//! The one error type of the grasp module.

use crate::cell::CellError;

/// Why grasp plans could not be made or checked. Each variant names the grasp (by its index
/// in the cell file's `grasps` and its name) or the parameter at fault.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum GraspError {
    /// The collision world of a grasp could not be built (e.g. an opening outside the
    /// gripper's stroke).
    #[error("grasps[{index}] ({name}): {source}")]
    World {
        index: usize,
        name: String,
        #[source]
        source: Box<CellError>,
    },
    /// A parameter of a statistical run is out of range.
    #[error("{key}: {reason}")]
    Parameter { key: &'static str, reason: String },
}
