//! Vision: the camera model, the renderer, and the reference database of silhouettes (paper
//! 5.2); thresholding, markers, matching and localisation come with the perception pipeline
//! (paper 6.1).

pub mod camera;
pub mod perceive;
pub mod reference;
pub mod render;
pub mod segment;
pub mod table_view;

pub use camera::PinholeCamera;
pub use table_view::TableView;
