//! Simulation of the cell's inputs: camera frames of parts lying flat on the light table
//! with the defects of a real backlit frame ([`frames`], for the segmentation benchmark), and
//! the simulated light table ([`light_table`]: drops, stacking, leaning
//! and unsettled parts, realistic images with ground truth), and the scoring of perception
//! against that truth ([`vision_score`]).

pub mod frames;
pub mod light_table;
pub mod optics;
pub mod vision_score;
