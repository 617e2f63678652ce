//! The one error type of the precompute module: making, writing and reading cell bundles.

use crate::grasp::GraspError;

/// Why a bundle could not be made, written or used. Each variant names the file.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum BundleError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a pickcell cell bundle (it does not start with the bundle signature)")]
    NotABundle { path: String },
    #[error(
        "{path}: bundle format version {found}, this pickcell reads version {expected}: \
         run `pickcell precompute` again"
    )]
    Version {
        path: String,
        found: u32,
        expected: u32,
    },
    #[error(
        "{path}: made for another cell configuration (cell digest {found}), this cell's \
         digest is {expected}: run `pickcell precompute` for this cell"
    )]
    OtherCell {
        path: String,
        found: String,
        expected: String,
    },
    #[error("{path}: truncated: {found} bytes of content where the header announces {expected}")]
    Truncated {
        path: String,
        found: u64,
        expected: u64,
    },
    #[error("{path}: corrupt: {reason}")]
    Corrupt { path: String, reason: String },
    #[error("precomputing the grasps: {0}")]
    Grasp(#[from] GraspError),
    #[error("precomputing the reference database: {0}")]
    Reference(#[from] crate::vision::reference::ReferenceError),
    #[error("precomputing the roadmap: {0}")]
    Motion(#[from] crate::motion::MotionError),
}
