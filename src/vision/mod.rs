//! Vision: the camera model now; thresholding, markers, matching and localisation come with
//! the perception pipeline (paper 6.1).

pub mod camera;
pub mod reference;
pub mod render;

pub use camera::PinholeCamera;
