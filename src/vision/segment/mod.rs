//! The first stage of perception (paper 6.1): the backlit frame is cut into dark and bright
//! pixels against the lamp's own level, and the dark pixels are grouped into 8-connected
//! blobs with their area, pixel box, sub-pixel centroid and whether they reach the image
//! border. The blobs' boxes and centres are what filters the reference database before
//! silhouette matching; border blobs (walls, the outside of the table, parts cut by the
//! field of view) are not whole parts.
//!
//! The frame comes from outside, so [`Mono8Image`] checks its size once and nothing here
//! panics on any size or content.

mod error;
mod image;
mod label;
mod threshold;

pub use error::SegmentError;
pub use image::{MAX_PIXELS, Mono8Image};
pub use label::{Blob, PixelBox, Run, Segmentation, label_dark};
pub use threshold::{FRACTION, MIN_BACKLIGHT, MODE_HALF_WIDTH, Threshold, histogram, otsu};

/// Thresholds `img` against its backlight ([`Threshold::of_image`]) and labels the dark
/// pixels ([`label_dark`]); errors only when the frame shows no backlight.
pub fn segment(img: &Mono8Image) -> Result<Segmentation, SegmentError> {
    Ok(label_dark(img, Threshold::of_image(img)?))
}
