//! Where the files a cell refers to come from: the file system, or the copies embedded in the
//! binary for the default cell, so that `pickcell` runs with no files of its own.

use std::path::{Path, PathBuf};

use super::ConfigError;

/// Reads the files a cell file names (URDFs, meshes). Paths are `/`-separated and already
/// resolved against the file that named them (see [`join_relative`]).
pub trait Resources: Send + Sync {
    /// The bytes of `path`, or an error that names it.
    fn read(&self, path: &str) -> Result<Vec<u8>, ConfigError>;
    /// How the source is shown to people (`config/default_cell.yaml`, `<embedded>/...`).
    fn display(&self, path: &str) -> String;
}

/// Files on disk, relative paths resolved against the directory of the cell file.
#[derive(Debug, Clone)]
pub struct FileResources {
    pub root: PathBuf,
}

impl Resources for FileResources {
    fn read(&self, path: &str) -> Result<Vec<u8>, ConfigError> {
        let full = self.root.join(path);
        std::fs::read(&full).map_err(|source| ConfigError::Io {
            path: full.display().to_string(),
            source,
        })
    }

    fn display(&self, path: &str) -> String {
        self.root.join(path).display().to_string()
    }
}

/// The default cell and its data, compiled into the binary. Keys are paths relative to
/// `config/`, as the default cell file writes them.
pub struct EmbeddedResources;

macro_rules! embed {
    ($($path:literal),* $(,)?) => {
        &[$(($path, include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/config/", $path)) as &[u8])),*]
    };
}

/// Every file the default cell needs, keyed as the cell file names it.
static EMBEDDED_FILES: &[(&str, &[u8])] = embed!(
    "default_cell.yaml",
    "../data/robots/ur10/ur10.urdf",
    "../data/robots/ur10/meshes/base.stl",
    "../data/robots/ur10/meshes/shoulder.stl",
    "../data/robots/ur10/meshes/upperarm.stl",
    "../data/robots/ur10/meshes/forearm.stl",
    "../data/robots/ur10/meshes/wrist1.stl",
    "../data/robots/ur10/meshes/wrist2.stl",
    "../data/robots/ur10/meshes/wrist3.stl",
    "../data/robots/robotiq_2f85/robotiq_2f85.urdf",
    "../data/robots/robotiq_2f85/meshes/robotiq_arg2f_85_base_link.stl",
    "../data/robots/robotiq_2f85/meshes/robotiq_arg2f_85_inner_finger.stl",
    "../data/robots/robotiq_2f85/meshes/robotiq_arg2f_85_inner_knuckle.stl",
    "../data/robots/robotiq_2f85/meshes/robotiq_arg2f_85_outer_finger.stl",
    "../data/robots/robotiq_2f85/meshes/robotiq_arg2f_85_outer_knuckle.stl",
    "../data/parts/ring_terminal_m5_6mm2.stl",
);

/// The name of the embedded default cell file.
pub const DEFAULT_CELL_FILE: &str = "default_cell.yaml";

impl EmbeddedResources {
    /// The text of the embedded default cell file.
    pub fn default_cell_text() -> &'static str {
        let bytes = EMBEDDED_FILES
            .iter()
            .find(|(p, _)| *p == DEFAULT_CELL_FILE)
            .map(|(_, b)| *b)
            .unwrap_or_default();
        std::str::from_utf8(bytes).unwrap_or_default()
    }
}

impl Resources for EmbeddedResources {
    fn read(&self, path: &str) -> Result<Vec<u8>, ConfigError> {
        EMBEDDED_FILES
            .iter()
            .find(|(p, _)| *p == path)
            .map(|(_, b)| b.to_vec())
            .ok_or_else(|| ConfigError::NotEmbedded {
                path: path.to_string(),
            })
    }

    fn display(&self, path: &str) -> String {
        format!("<embedded>/config/{path}")
    }
}

/// Resolves `relative` against the directory of the file `base` (both `/`-separated),
/// collapsing `.` and `..` lexically so that the same file always gets the same key.
///
/// ```
/// use pickcell::config::join_relative;
/// assert_eq!(join_relative("../data/ur10/ur10.urdf", "meshes/base.stl"), "../data/ur10/meshes/base.stl");
/// assert_eq!(join_relative("cell.yaml", "../x/../y.stl"), "../y.stl");
/// assert_eq!(join_relative("a/cell.yaml", "/abs/m.stl"), "/abs/m.stl");
/// ```
pub fn join_relative(base: &str, relative: &str) -> String {
    let relative = relative.strip_prefix("file://").unwrap_or(relative);
    if relative.starts_with('/') {
        return normalise(relative);
    }
    let dir = match base.rfind('/') {
        Some(i) => &base[..i],
        None => "",
    };
    if dir.is_empty() {
        normalise(relative)
    } else {
        normalise(&format!("{dir}/{relative}"))
    }
}

fn normalise(path: &str) -> String {
    let absolute = path.starts_with('/');
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "" | "." => {}
            ".." => match parts.last() {
                Some(&last) if last != ".." => {
                    parts.pop();
                }
                _ if absolute => {}
                _ => parts.push(".."),
            },
            p => parts.push(p),
        }
    }
    let joined = parts.join("/");
    if absolute {
        format!("/{joined}")
    } else {
        joined
    }
}

/// Splits a cell file path into the [`FileResources`] root and the file's own key.
pub fn file_resources_for(cell_path: &Path) -> (FileResources, String) {
    let root = cell_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let name = cell_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (FileResources { root }, name)
}

/// Passes reads through to another source and keeps a SHA-256 digest of the bytes read, in
/// read order: with the parsed cell file, it identifies everything a cell was built from
/// (see [`cell_digest`]), wherever the files came from.
pub struct DigestResources<'a> {
    inner: &'a dyn Resources,
    hasher: std::sync::Mutex<sha2::Sha256>,
}

impl<'a> DigestResources<'a> {
    /// Starts a digest over `inner`, seeded with the cell file's content.
    pub fn new(inner: &'a dyn Resources, file: &super::CellFile) -> Self {
        use sha2::Digest;
        let mut hasher = sha2::Sha256::new();
        hasher.update(b"pickcell cell digest 1\n");
        // serde_json writes struct fields in declaration order: a stable text of the file's
        // meaning, blind to comments and formatting
        let text = serde_json::to_vec(file).unwrap_or_default();
        hasher.update((text.len() as u64).to_le_bytes());
        hasher.update(&text);
        DigestResources {
            inner,
            hasher: std::sync::Mutex::new(hasher),
        }
    }

    /// The digest of the file and of everything read so far.
    pub fn finish(self) -> [u8; 32] {
        use sha2::Digest;
        let hasher = self
            .hasher
            .into_inner()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        hasher.finalize().into()
    }
}

impl Resources for DigestResources<'_> {
    fn read(&self, path: &str) -> Result<Vec<u8>, ConfigError> {
        use sha2::Digest;
        let bytes = self.inner.read(path)?;
        let mut h = self
            .hasher
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
        Ok(bytes)
    }

    fn display(&self, path: &str) -> String {
        self.inner.display(path)
    }
}

/// The digest as lowercase hex.
pub fn digest_hex(digest: &[u8; 32]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}
