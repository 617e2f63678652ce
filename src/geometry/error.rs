//! The one error type of the geometry module.
//!
//! Meshes come from users (CAD exports, hand-edited OBJ files, downloads), so every variant
//! that can stem from a file carries the file's name and, where the format has lines, the line
//! number: the message alone must let a person find and fix the problem.

use std::fmt;

/// Everything that can go wrong while loading, checking or measuring a mesh.
///
/// Variants that come from a file carry `file`, the name the caller gave ([`super::load_mesh`]
/// uses the path; [`super::parse_mesh`] takes it explicitly, e.g. for meshes embedded in the
/// binary). Line numbers are 1-based, triangle and vertex numbers 0-based (as in the mesh).
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// The file could not be read at all.
    #[error("{file}: cannot read: {error}")]
    Io {
        /// File name or path.
        file: String,
        /// What the operating system said.
        #[source]
        error: std::io::Error,
    },

    /// The file name has no extension we can read.
    #[error("{file}: unsupported mesh format {}: expected .stl or .obj", describe_ext(.extension))]
    UnsupportedFormat {
        /// File name or path.
        file: String,
        /// The extension found, if any.
        extension: Option<String>,
    },

    /// The unit conversion factor is unusable.
    #[error("scale_to_m must be finite and > 0, got {value}")]
    InvalidScale {
        /// The offending factor.
        value: f64,
    },

    /// The file is empty.
    #[error("{file}: empty file")]
    EmptyFile {
        /// File name or path.
        file: String,
    },

    /// A binary STL whose triangle count does not match its length.
    #[error(
        "{file}: binary STL declares {declared} triangles but holds {held} ({} bytes, need {}){}",
        .file_len, 84u64 + 50 * u64::from(*.declared),
        if *.held < u64::from(*.declared) { " (file truncated?)" } else { " (corrupt triangle count?)" }
    )]
    StlCountMismatch {
        /// File name or path.
        file: String,
        /// The count in the header.
        declared: u32,
        /// Whole 50-byte triangle records actually present.
        held: u64,
        /// Length of the file in bytes.
        file_len: u64,
    },

    /// Malformed text (ASCII STL or OBJ), or a binary file too short to hold a header.
    #[error("{file}{}: {message}", line_suffix(*.line))]
    Syntax {
        /// File name or path.
        file: String,
        /// 1-based line, when the format has lines.
        line: Option<usize>,
        /// What is wrong, in words.
        message: String,
    },

    /// An OBJ face refers to a vertex that does not exist.
    #[error("{file} line {line}: face index {index} out of range ({vertex_count} vertices)")]
    FaceIndexOutOfRange {
        /// File name or path.
        file: String,
        /// 1-based line of the `f` statement.
        line: usize,
        /// The index as written (1-based, or negative = relative).
        index: i64,
        /// Vertices available to that face.
        vertex_count: usize,
    },

    /// A coordinate is NaN or infinite (as read, or after scaling).
    #[error("{file}{}: vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})", line_suffix(*.line))]
    NonFiniteVertex {
        /// File name or path.
        file: String,
        /// 1-based line, for text formats.
        line: Option<usize>,
        /// 0-based vertex number as read (for STL: 3 x triangle + corner).
        vertex: usize,
        /// The coordinates after scaling.
        x: f64,
        /// See `x`.
        y: f64,
        /// See `x`.
        z: f64,
    },

    /// Nothing usable in the file.
    #[error("{file}: no triangles{}", if *.degenerate > 0 {
        format!(" left after dropping {} degenerate (zero-area) ones", .degenerate)
    } else { String::new() })]
    NoTriangles {
        /// File name or path.
        file: String,
        /// How many zero-area triangles were read and dropped.
        degenerate: usize,
    },

    /// More vertices than a `u32` index can address.
    #[error("{file}: {count} vertices, more than a u32 index can address")]
    TooManyVertices {
        /// File name or path.
        file: String,
        /// Vertex count after welding.
        count: usize,
    },

    /// A [`super::TriMesh`] triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {index}, but the mesh has {vertex_count} vertices"
    )]
    InvalidIndex {
        /// 0-based triangle number.
        triangle: usize,
        /// The bad index.
        index: u32,
        /// Vertices in the mesh.
        vertex_count: usize,
    },

    /// A mesh that must bound a solid does not.
    #[error(
        "mesh is not closed: {boundary_edges} edges are used by one triangle only, \
         {bad_edges} by more than two or with inconsistent orientation \
         (first bad edge between vertices {first_edge:?}); \
         mass properties need a watertight, consistently oriented surface"
    )]
    NotClosed {
        /// Edges on a hole's rim.
        boundary_edges: usize,
        /// Edges shared by 3+ triangles, or by two with the same direction (flipped triangle).
        bad_edges: usize,
        /// Welded vertex indices of one offending edge.
        first_edge: (u32, u32),
    },

    /// The enclosed volume is zero or negative.
    #[error(
        "signed volume is {volume_m3:e} m^3 (<= 0): the triangles are wound clockwise seen from \
         outside (inverted normals), or the mesh encloses no volume"
    )]
    NonPositiveVolume {
        /// The signed volume found.
        volume_m3: f64,
    },

    /// Coordinates so large that the integrals overflow.
    #[error("mass properties overflow ({what} is not finite): coordinates too large?")]
    NonFiniteResult {
        /// Which quantity overflowed.
        what: &'static str,
    },

    /// Density must be a positive finite number.
    #[error("density must be finite and > 0 kg/m^3, got {value}")]
    InvalidDensity {
        /// The offending density.
        value: f64,
    },

    /// A convex hull needs at least four points.
    #[error("convex hull needs at least 4 points, got {count}")]
    HullTooFewPoints {
        /// Points given.
        count: usize,
    },

    /// A point given to the hull, or a vertex of a hand-built mesh, is NaN or infinite.
    #[error("point {index} has a non-finite coordinate")]
    NonFinitePoint {
        /// 0-based index of the point.
        index: usize,
    },

    /// The points span no volume (all equal, collinear or coplanar).
    #[error("convex hull input is degenerate: all points are {what} (within {tolerance:e} m)")]
    HullDegenerate {
        /// "coincident", "collinear" or "coplanar".
        what: &'static str,
        /// Distance tolerance used.
        tolerance: f64,
    },

    /// The hull algorithm lost consistency (numerically hostile input); should not happen.
    #[error("convex hull failed: {reason}")]
    HullFailed {
        /// What check failed.
        reason: String,
    },

    /// The centre of gravity given to [`super::stable_poses`] is NaN or infinite.
    #[error("centre of gravity has a non-finite coordinate")]
    NonFiniteCog,

    /// The centre of gravity is not strictly inside the convex hull, so no resting pose is
    /// stable (a wrong unit, density or mesh frame).
    #[error(
        "centre of gravity is not strictly inside the convex hull ({distance_m:e} m outside \
         the nearest face plane): check the mesh units and the CoG's frame"
    )]
    CogOutsideHull {
        /// Signed distance outside the nearest hull face plane (>= 0 means on or outside).
        distance_m: f64,
    },

    /// [`super::StablePoseParams`] out of range.
    #[error("invalid stable-pose parameters: {reason}")]
    InvalidStableParams {
        /// What is wrong.
        reason: String,
    },
}

fn line_suffix(line: Option<usize>) -> String {
    match line {
        Some(l) => format!(" line {l}"),
        None => String::new(),
    }
}

fn describe_ext(ext: &Option<String>) -> impl fmt::Display + '_ {
    struct D<'a>(&'a Option<String>);
    impl fmt::Display for D<'_> {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            match self.0 {
                Some(e) => write!(f, "'.{e}'"),
                None => write!(f, "(no file extension)"),
            }
        }
    }
    D(ext)
}
