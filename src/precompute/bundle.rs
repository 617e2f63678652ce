//! The cell bundle: everything precomputed for one cell configuration, in one versioned file
//! keyed by the cell's digest.
//!
//! Layout (little-endian): the 16-byte signature `PICKCELL BUNDLE\n`, the format version
//! (u32), the cell digest (32 bytes, [`crate::cell::Cell::digest`]), the content length
//! (u64), the SHA-256 of the content (32 bytes), then the content: [`BundleContent`] in
//! postcard. The header is read and checked before the content, so a bundle of another
//! format or cell is refused at once, whatever its size; the checksum catches truncation
//! and corruption before postcard sees a byte.
//!
//! [`BUNDLE_FORMAT_VERSION`] changes whenever the content's layout or the meaning of
//! anything in it changes (an algorithm that would compute different values), so an old
//! bundle is never silently used.

use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::BundleError;
use crate::config::digest_hex;
use crate::geometry::StablePose;
use crate::grasp::{GraspPlan, PickStatistics};
use crate::motion::Roadmap;
use crate::motion::precomputed::PrecomputeReport;
use crate::vision::reference::ReferenceDb;

/// The file signature.
pub const BUNDLE_SIGNATURE: &[u8; 16] = b"PICKCELL BUNDLE\n";
/// The format version this pickcell writes and reads.
pub const BUNDLE_FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 16 + 4 + 32 + 8 + 32;

/// What the validation of one grasp plan found (paper 5.4), as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspCheck {
    pub name: String,
    pub valid: bool,
    pub problems: Vec<String>,
    /// Lowest gripper point above the table plane at GP, metres.
    pub gp_plane_clearance_m: f64,
    /// Configurations at PP with a free straight line to PP*.
    pub pp_lines_free: usize,
    /// Yaws at the table centre (of [`crate::grasp::CENTRE_YAWS`]) that can be picked.
    pub centre_yaws_pickable: usize,
}

/// Seconds each precompute stage took (shown by `check-config --bundle`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    pub stages: Vec<(String, f64)>,
}

/// The content of a bundle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BundleContent {
    /// The pickcell version that made it.
    pub made_by: String,
    /// The part's stable poses (paper 5.1), most probable first: the indices every other
    /// item and the vision refer to.
    pub stable_poses: Vec<StablePose>,
    /// The grasp plans (paper 5.3) and their validation (5.4).
    pub grasp_plans: Vec<GraspPlan>,
    pub grasp_checks: Vec<GraspCheck>,
    /// Pickability over random drops (5.4, the paper's Table IV).
    pub pick_statistics: PickStatistics,
    /// The PRM roadmap (paper 5.6) with its build parameters and edge verdicts per world,
    /// extended with the precomputed paths.
    pub roadmap: Roadmap,
    /// What the path precomputation added, and the fixed paths stored whole.
    pub precomputed: PrecomputeReport,
    /// The reference database of silhouettes (paper 5.2).
    pub reference: ReferenceDb,
    pub times: StageTimes,
}

/// A bundle: its content and the digest of the cell it was made for.
#[derive(Debug, Clone, PartialEq)]
pub struct CellBundle {
    pub cell_digest: [u8; 32],
    pub content: BundleContent,
}

/// The header of a bundle file, read without its content.
#[derive(Debug, Clone, PartialEq)]
pub struct BundleHeader {
    pub format_version: u32,
    pub cell_digest: [u8; 32],
    pub content_len: u64,
    pub content_sha256: [u8; 32],
}

impl CellBundle {
    /// The file's bytes.
    ///
    /// # Errors
    /// Only if the content cannot be encoded (it always can: plain data).
    pub fn to_bytes(&self) -> Result<Vec<u8>, BundleError> {
        let content = postcard::to_stdvec(&self.content).map_err(|e| BundleError::Corrupt {
            path: "<bundle being written>".into(),
            reason: e.to_string(),
        })?;
        let mut out = Vec::with_capacity(HEADER_LEN + content.len());
        out.extend_from_slice(BUNDLE_SIGNATURE);
        out.extend_from_slice(&BUNDLE_FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&self.cell_digest);
        out.extend_from_slice(&(content.len() as u64).to_le_bytes());
        out.extend_from_slice(&Sha256::digest(&content));
        out.extend_from_slice(&content);
        Ok(out)
    }

    /// Writes the bundle to `path` (through a temporary file beside it, renamed into place,
    /// so a crash never leaves a half-written bundle under the name).
    ///
    /// # Errors
    /// When the file cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), BundleError> {
        let shown = path.display().to_string();
        let io = |source| BundleError::Io {
            path: shown.clone(),
            source,
        };
        let bytes = self.to_bytes()?;
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".partial");
        std::fs::write(&tmp, &bytes).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads the bundle at `path` and checks it was made for the cell with `expected_digest`.
    ///
    /// # Errors
    /// A [`BundleError`] naming `path`: not a bundle, another format version, another cell,
    /// truncated, corrupt.
    pub fn read(path: &Path, expected_digest: &[u8; 32]) -> Result<CellBundle, BundleError> {
        let shown = path.display().to_string();
        let mut file = std::fs::File::open(path).map_err(|source| BundleError::Io {
            path: shown.clone(),
            source,
        })?;
        let header = read_header(&mut file, &shown)?;
        check_header(&header, expected_digest, &shown)?;
        let mut content = Vec::new();
        // read at most one byte more than announced: a longer file is corrupt too
        file.take(header.content_len.saturating_add(1))
            .read_to_end(&mut content)
            .map_err(|source| BundleError::Io {
                path: shown.clone(),
                source,
            })?;
        decode_content(&header, &content, &shown)
    }

    /// Decodes a bundle from bytes (as [`CellBundle::read`], `name` naming the source).
    ///
    /// # Errors
    /// As [`CellBundle::read`].
    pub fn from_bytes(
        bytes: &[u8],
        expected_digest: &[u8; 32],
        name: &str,
    ) -> Result<CellBundle, BundleError> {
        let mut reader = bytes;
        let header = read_header(&mut reader, name)?;
        check_header(&header, expected_digest, name)?;
        decode_content(&header, reader, name)
    }
}

/// Reads and parses the header of the bundle at `path` (no content, no checks of the cell).
///
/// # Errors
/// When the file cannot be read or does not start like a bundle.
pub fn read_bundle_header(path: &Path) -> Result<BundleHeader, BundleError> {
    let shown = path.display().to_string();
    let mut file = std::fs::File::open(path).map_err(|source| BundleError::Io {
        path: shown.clone(),
        source,
    })?;
    read_header(&mut file, &shown)
}

fn read_header(reader: &mut dyn Read, name: &str) -> Result<BundleHeader, BundleError> {
    let mut head = [0u8; HEADER_LEN];
    let mut got = 0;
    while got < HEADER_LEN {
        match reader.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(source) => {
                return Err(BundleError::Io {
                    path: name.to_string(),
                    source,
                });
            }
        }
    }
    if got < 16 || &head[..16] != BUNDLE_SIGNATURE {
        return Err(BundleError::NotABundle {
            path: name.to_string(),
        });
    }
    if got < HEADER_LEN {
        return Err(BundleError::Truncated {
            path: name.to_string(),
            found: 0,
            expected: HEADER_LEN as u64,
        });
    }
    let take = |at: usize, n: usize| &head[at..at + n];
    let mut cell_digest = [0u8; 32];
    cell_digest.copy_from_slice(take(20, 32));
    let mut content_sha256 = [0u8; 32];
    content_sha256.copy_from_slice(take(60, 32));
    Ok(BundleHeader {
        format_version: u32::from_le_bytes(take(16, 4).try_into().unwrap_or_default()),
        cell_digest,
        content_len: u64::from_le_bytes(take(52, 8).try_into().unwrap_or_default()),
        content_sha256,
    })
}

fn check_header(
    header: &BundleHeader,
    expected_digest: &[u8; 32],
    name: &str,
) -> Result<(), BundleError> {
    if header.format_version != BUNDLE_FORMAT_VERSION {
        return Err(BundleError::Version {
            path: name.to_string(),
            found: header.format_version,
            expected: BUNDLE_FORMAT_VERSION,
        });
    }
    if &header.cell_digest != expected_digest {
        return Err(BundleError::OtherCell {
            path: name.to_string(),
            found: digest_hex(&header.cell_digest),
            expected: digest_hex(expected_digest),
        });
    }
    Ok(())
}

fn decode_content(
    header: &BundleHeader,
    content: &[u8],
    name: &str,
) -> Result<CellBundle, BundleError> {
    let found = content.len() as u64;
    if found < header.content_len {
        return Err(BundleError::Truncated {
            path: name.to_string(),
            found,
            expected: header.content_len,
        });
    }
    if found > header.content_len {
        return Err(BundleError::Corrupt {
            path: name.to_string(),
            reason: format!(
                "more bytes after the {} the header announces",
                header.content_len
            ),
        });
    }
    if Sha256::digest(content).as_slice() != header.content_sha256 {
        return Err(BundleError::Corrupt {
            path: name.to_string(),
            reason: "the content does not match its checksum".into(),
        });
    }
    let mut content: BundleContent =
        postcard::from_bytes(content).map_err(|e| BundleError::Corrupt {
            path: name.to_string(),
            reason: format!("undecodable content: {e}"),
        })?;
    content.roadmap.reindex();
    Ok(CellBundle {
        cell_digest: header.cell_digest,
        content,
    })
}
