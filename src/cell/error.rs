//! The one error type of the cell module: building the cell model from its files.

use crate::config::ConfigError;
use crate::geometry::GeometryError;
use crate::kinematics::KinematicsError;

/// Why a cell could not be built from its (already parsed) configuration. Each variant names
/// the file or the config key at fault.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum CellError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{file}: {message}")]
    Urdf { file: String, message: String },
    #[error("{key}: {source}")]
    Kinematics {
        key: String,
        #[source]
        source: KinematicsError,
    },
    #[error("{key}: {source}")]
    Geometry {
        key: String,
        #[source]
        source: GeometryError,
    },
    #[error("{key}: {reason}")]
    Invalid { key: String, reason: String },
    #[error("{file}: {source}")]
    InFile {
        file: String,
        #[source]
        source: Box<CellError>,
    },
}

impl CellError {
    pub(crate) fn invalid(key: impl Into<String>, reason: impl Into<String>) -> CellError {
        CellError::Invalid {
            key: key.into(),
            reason: reason.into(),
        }
    }
}
