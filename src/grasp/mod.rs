//! Grasps (paper 5.3-5.4, 6.2-6.3): the grasp plans of the graspable stable poses, their
//! validation against the table plane and the fixture, the analysis of which parts on the
//! table can be picked now and in what order, and the statistics of pickability over many
//! random arrangements.

mod analysis;
mod error;
mod plan;
mod statistics;
mod tool;
mod tool_line;
mod validate;

pub use analysis::{
    Analyser, Candidates, OBJECT_PREFIX, ObjectKind, Outcome, PickCandidate, PickConfiguration,
    Rejection, TableObject,
};
pub use error::GraspError;
pub use plan::GraspPlan;
pub use statistics::{
    DropParams, PickStatistics, PoseCounts, drop_statistics, random_arrangement, random_drops,
};
pub use tool::ToolSolids;
pub use tool_line::{TOOL_LINE_STEP_M, ToolLineFault, check_tool_line, tool_line_configs};
pub use validate::{CENTRE_YAWS, GraspValidation, validate_plan};
