//! Pictures people look at rather than read: a small z-buffered rasteriser for shaded meshes,
//! and the pictures built on it (the stable poses of a part, like the paper's Figure 5).

pub mod perception;
mod raster;
pub mod reference_sheet;
pub mod stable_poses;
pub mod vision_score_svg;

pub use raster::Canvas;
