//! Why an image could not be perceived at all (a scene without markers is not an error: it is
//! a scene whose objects are all obstacles, "no markers on image").

use thiserror::Error;

use crate::vision::segment::SegmentError;

/// Errors of [`super::perceive`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PerceiveError {
    /// The frame is not one of this camera: a different size.
    #[error(
        "perceive: the image is {image:?} pixels (width, height) but the cell camera takes {camera:?}"
    )]
    SizeMismatch {
        image: (u32, u32),
        camera: (u32, u32),
    },
    /// The frame has no backlight to threshold against.
    #[error("perceive: {0}")]
    Segment(#[from] SegmentError),
}
