//! Vision: the camera model, the renderer, and the reference database of silhouettes (paper
//! 5.2); thresholding and segmentation, the table markers and the camera pose they fix
//! (paper 6.1); matching and localisation in the perception pipeline (`perceive`).

pub mod camera;
pub mod markers;
pub mod perceive;
pub mod reference;
pub mod render;
pub mod segment;
pub mod table_view;

pub use camera::PinholeCamera;
pub use table_view::TableView;
