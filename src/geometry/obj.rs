//! Wavefront OBJ reader: `v` and `f` statements only.
//!
//! Written here rather than via `tobj` because tobj's errors (e.g. `FaceVertexOutOfBounds`)
//! carry neither the line nor the index, and user files need both. Everything but geometry
//! (`vt`, `vn`, `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p`, ...) is ignored: a rigid part's
//! collision and mass model needs positions only.

use nalgebra::Point3;

use super::GeometryError;
use super::stl::parse_number;

/// Raw vertices (scaled, finite) and fan-triangulated faces with in-range raw indices.
pub(crate) type RawMesh = (Vec<Point3<f64>>, Vec<[usize; 3]>);

pub(crate) fn parse_obj(bytes: &[u8], file: &str, scale: f64) -> Result<RawMesh, GeometryError> {
    let syntax = |line: usize, message: String| GeometryError::Syntax {
        file: file.to_owned(),
        line: Some(line),
        message,
    };
    let mut vertices: Vec<Point3<f64>> = Vec::new();
    // (line, written index, resolved 0-based index); positive indices may refer forward (many
    // readers allow it), so they are range-checked once all vertices are known.
    let mut refs: Vec<(usize, i64, usize)> = Vec::new();
    let mut triangles: Vec<[usize; 3]> = Vec::new();
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    for (i, raw_line) in body.split(|b| *b == b'\n').enumerate() {
        let line = i + 1;
        let content = match raw_line.iter().position(|b| *b == b'#') {
            Some(hash) => &raw_line[..hash],
            None => raw_line,
        };
        let mut tokens = content
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        match tokens.next() {
            Some(b"v") => {
                // `v x y z [w]` or `v x y z r g b` (vertex colours): the first three count.
                let mut xyz = [0.0f64; 3];
                for (k, out) in xyz.iter_mut().enumerate() {
                    let Some(token) = tokens.next() else {
                        return Err(syntax(
                            line,
                            format!("vertex needs 3 coordinates, found {k}"),
                        ));
                    };
                    *out = parse_number(token).ok_or_else(|| {
                        syntax(
                            line,
                            format!(
                                "cannot read '{}' as a number",
                                String::from_utf8_lossy(token)
                            ),
                        )
                    })? * scale;
                }
                let p = Point3::new(xyz[0], xyz[1], xyz[2]);
                if !p.iter().all(|c| c.is_finite()) {
                    return Err(GeometryError::NonFiniteVertex {
                        file: file.to_owned(),
                        line: Some(line),
                        vertex: vertices.len(),
                        x: p.x,
                        y: p.y,
                        z: p.z,
                    });
                }
                vertices.push(p);
            }
            Some(b"f") => {
                let first_ref = refs.len();
                for token in tokens {
                    // `i`, `i/t`, `i//n` or `i/t/n`: only the position index matters.
                    let index_text = token.split(|b| *b == b'/').next().unwrap_or_default();
                    let written = std::str::from_utf8(index_text)
                        .ok()
                        .and_then(|s| s.parse::<i64>().ok())
                        .ok_or_else(|| {
                            syntax(
                                line,
                                format!(
                                    "cannot read face vertex '{}' as an index",
                                    String::from_utf8_lossy(token)
                                ),
                            )
                        })?;
                    let resolved = if written > 0 {
                        usize::try_from(written - 1).unwrap_or(usize::MAX)
                    } else if written < 0 {
                        // Relative: -1 is the last vertex defined so far.
                        let back = usize::try_from(written.unsigned_abs()).unwrap_or(usize::MAX);
                        vertices.len().checked_sub(back).ok_or(
                            GeometryError::FaceIndexOutOfRange {
                                file: file.to_owned(),
                                line,
                                index: written,
                                vertex_count: vertices.len(),
                            },
                        )?
                    } else {
                        return Err(syntax(
                            line,
                            "face index 0 is invalid (OBJ indices start at 1)".into(),
                        ));
                    };
                    refs.push((line, written, resolved));
                }
                let corners = refs.len() - first_ref;
                if corners < 3 {
                    return Err(syntax(
                        line,
                        format!("face needs at least 3 vertices, found {corners}"),
                    ));
                }
                // Fan triangulation: exact for the convex planar polygons exporters write.
                for k in 1..corners - 1 {
                    triangles.push([first_ref, first_ref + k, first_ref + k + 1]);
                }
            }
            _ => {}
        }
    }
    for &(line, index, resolved) in &refs {
        if resolved >= vertices.len() {
            return Err(GeometryError::FaceIndexOutOfRange {
                file: file.to_owned(),
                line,
                index,
                vertex_count: vertices.len(),
            });
        }
    }
    let resolve = |r: usize| refs.get(r).map_or(0, |&(_, _, v)| v);
    let triangles = triangles
        .into_iter()
        .map(|[a, b, c]| [resolve(a), resolve(b), resolve(c)])
        .collect();
    Ok((vertices, triangles))
}
