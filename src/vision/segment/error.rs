//! Why a frame cannot be segmented.

use thiserror::Error;

/// Errors of [`super`]: bad frame buffers and frames without a usable backlight.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SegmentError {
    #[error("segment: image has a zero dimension ({width}x{height})")]
    ZeroSize { width: u32, height: u32 },
    #[error("segment: image of {width}x{height} exceeds the {max} pixel limit")]
    TooLarge { width: u32, height: u32, max: u64 },
    #[error("segment: {width}x{height} image needs {expected} bytes, got {got}")]
    LengthMismatch {
        width: u32,
        height: u32,
        expected: u64,
        got: usize,
    },
    /// An image file (PNG or PGM) that cannot be decoded.
    #[error("segment: not a readable PNG or PGM image: {0}")]
    Decode(String),
    /// An image message whose pixels are not 8-bit single-channel.
    #[error("segment: image encoding {encoding:?} is not mono8 (8-bit single channel)")]
    Encoding { encoding: String },
    /// An image message whose row stride is shorter than a row, or whose data does not hold
    /// `height` rows of it.
    #[error(
        "segment: {width}x{height} {encoding} image with a {step}-byte row step needs {expected} bytes, got {got}"
    )]
    StepMismatch {
        encoding: String,
        width: u32,
        height: u32,
        step: u32,
        expected: u64,
        got: usize,
    },
    /// The brightest populated part of the histogram is too dark to be the lamp (lamp off,
    /// lens cap on, camera pointed away from the table): thresholding would be meaningless.
    #[error("segment: no backlight (bright mode at grey level {level}, need >= {min})")]
    NoBacklight { level: u8, min: u8 },
}
