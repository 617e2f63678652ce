//! The cell configuration: a YAML file (schema in [`schema`]) read with serde, checked for
//! values that cannot be right (wrong units, NaN, inconsistent sizes) by [`validate`], and the
//! default cell of the paper's section 7 embedded in the binary.
//!
//! Loading a cell is two steps: [`load_cell_file`] parses and checks the YAML on its own;
//! [`crate::cell::Cell::build`] then loads the URDFs and meshes it names and checks the cell as
//! a whole (reachability of the key poses, collisions of the static layout).

mod error;
mod pose;
mod resources;
pub mod schema;
pub mod validate;

pub use error::{ConfigError, Problem};
pub use pose::{iso_from_pose, rpy_from_rotation};
pub use resources::{
    DEFAULT_CELL_FILE, DigestResources, EmbeddedResources, FileResources, Resources, digest_hex,
    file_resources_for, join_relative,
};
pub use schema::{CELL_FORMAT_VERSION, CellFile};

/// Parses a cell file and checks its values. `source` names the file in every error.
///
/// # Errors
/// [`ConfigError::Parse`] for YAML that does not fit the schema (unknown key, missing key,
/// wrong type; the message shows the line), [`ConfigError::Version`] for another format
/// version, [`ConfigError::Invalid`] listing every value that cannot be right.
pub fn load_cell_file(text: &str, source: &str) -> Result<CellFile, ConfigError> {
    let cell: CellFile = serde_saphyr::from_str(text).map_err(|e| ConfigError::Parse {
        file: source.to_string(),
        message: e.to_string().replace("<input>", source),
    })?;
    if cell.format_version != CELL_FORMAT_VERSION {
        return Err(ConfigError::Version {
            file: source.to_string(),
            found: cell.format_version,
            expected: CELL_FORMAT_VERSION,
        });
    }
    let problems = validate::check_values(&cell);
    if problems.is_empty() {
        Ok(cell)
    } else {
        Err(ConfigError::Invalid {
            file: source.to_string(),
            problems,
        })
    }
}

/// The embedded default cell, parsed and checked.
///
/// # Errors
/// Only if the embedded file is broken, which a test rules out.
pub fn default_cell_file() -> Result<CellFile, ConfigError> {
    load_cell_file(
        EmbeddedResources::default_cell_text(),
        &EmbeddedResources.display(DEFAULT_CELL_FILE),
    )
}
