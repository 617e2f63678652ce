//! Errors of the reference database.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum ReferenceError {
    /// The grid keys make no grid, or too many entries (the config checks catch this first
    /// for a cell file; this is for specs built in code).
    #[error("reference_db: {0}")]
    Grid(String),
    /// The part's stable poses could not be computed.
    #[error("reference_db: stable poses of the part: {0}")]
    StablePoses(#[from] crate::geometry::GeometryError),
    /// A pose, mesh or camera that cannot be rendered (non-finite, empty).
    #[error("reference_db: {0}")]
    Input(String),
    /// A deserialised mask whose words do not fit its size.
    #[error("bit mask: {0}")]
    Mask(String),
}
