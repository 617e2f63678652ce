//! The one error type of the motion module: what keeps the offline roadmap from being built.
//! (Planning outcomes are statuses, [`super::PlannerStatus`], not errors.)

use crate::cell::CellError;
use crate::grasp::GraspError;

#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A collision world of the roadmap (e.g. carrying a grasp plan's part) cannot be built.
    #[error("roadmap world: {0}")]
    World(Box<CellError>),
    /// The grasp analysis behind the precomputed paths cannot be prepared.
    #[error("precomputed paths: {0}")]
    Grasp(Box<GraspError>),
}

impl From<CellError> for MotionError {
    fn from(e: CellError) -> Self {
        MotionError::World(Box::new(e))
    }
}

impl From<GraspError> for MotionError {
    fn from(e: GraspError) -> Self {
        MotionError::Grasp(Box::new(e))
    }
}
