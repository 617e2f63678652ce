//! STL reader, binary and ASCII.
//!
//! Written here rather than taken from `stl_io` 0.11 because that crate (a) decides ASCII vs
//! binary by the first word alone, so binary files whose 80-byte header begins with "solid "
//! (SolidWorks writes those; `data/parts/idler_riser.STL` is one) fail to load; (b) trusts
//! the declared triangle count, reporting a truncated file only as an I/O "unexpected EOF";
//! and (c) gives no line numbers for ASCII errors. Here the format is told apart by size
//! consistency first, and every error names the file and the place.

use nalgebra::Point3;

use super::GeometryError;

/// Binary STL: 80-byte header, u32 little-endian triangle count.
const HEADER: usize = 84;
/// Binary STL: normal, 3 corners (12 x f32) and a u16 attribute.
const RECORD: usize = 50;

/// Parses STL bytes into triangle corners (3 per triangle, scaled to metres, all finite).
pub(crate) fn parse_stl(
    bytes: &[u8],
    file: &str,
    scale: f64,
) -> Result<Vec<Point3<f64>>, GeometryError> {
    if bytes.is_empty() {
        return Err(GeometryError::EmptyFile {
            file: file.to_owned(),
        });
    }
    let declared = declared_count(bytes);
    if let Some(count) = declared {
        // A binary file whose length matches its count is binary, even if its header starts
        // with "solid".
        if HEADER as u64 + RECORD as u64 * u64::from(count) == bytes.len() as u64 {
            return parse_binary(bytes, count as usize, file, scale);
        }
    }
    // ASCII STL is text: it never holds a NUL byte (except as padding at the end, which some
    // tools add), while any binary file with fewer than 2^24 triangles has one in its count.
    let text_end = bytes
        .iter()
        .rposition(|&b| b != 0 && !b.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    let text = bytes.get(..text_end).unwrap_or_default();
    let solid = starts_with_solid(bytes);
    if solid && !text.contains(&0) {
        return parse_ascii(text, file, scale);
    }
    let Some(count) = declared else {
        let why = if solid {
            "starts with 'solid' but holds NUL bytes, so it is not ASCII STL either"
        } else {
            "does not start with 'solid', so it is not ASCII STL either"
        };
        return Err(GeometryError::Syntax {
            file: file.to_owned(),
            line: None,
            message: format!(
                "only {} bytes: too short for a binary STL (84-byte header); it {why}",
                bytes.len()
            ),
        });
    };
    let held = ((bytes.len() - HEADER) / RECORD) as u64;
    let extra = (bytes.len() - HEADER) % RECORD;
    if held == u64::from(count) && extra > 0 {
        // Some exporters pad the end; the declared triangles are all there.
        tracing::warn!(
            file,
            extra,
            "binary STL has trailing bytes after its last triangle; ignored"
        );
        return parse_binary(bytes, count as usize, file, scale);
    }
    Err(GeometryError::StlCountMismatch {
        file: file.to_owned(),
        declared: count,
        held,
        file_len: bytes.len() as u64,
    })
}

fn declared_count(bytes: &[u8]) -> Option<u32> {
    match bytes.get(80..HEADER)? {
        &[a, b, c, d] => Some(u32::from_le_bytes([a, b, c, d])),
        _ => None,
    }
}

fn starts_with_solid(bytes: &[u8]) -> bool {
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let start = body
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(body.len());
    body.get(start..start + 5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
        && body.get(start + 5).is_none_or(|b| b.is_ascii_whitespace())
}

fn parse_binary(
    bytes: &[u8],
    count: usize,
    file: &str,
    scale: f64,
) -> Result<Vec<Point3<f64>>, GeometryError> {
    let body = bytes.get(HEADER..).unwrap_or_default();
    let mut corners = Vec::with_capacity(count.min(body.len() / RECORD) * 3);
    for rec in body.chunks_exact(RECORD).take(count) {
        let f = |o: usize| {
            f64::from(f32::from_le_bytes([
                rec[o],
                rec[o + 1],
                rec[o + 2],
                rec[o + 3],
            ]))
        };
        for corner in 0..3 {
            let o = 12 + 12 * corner;
            let p = Point3::new(f(o) * scale, f(o + 4) * scale, f(o + 8) * scale);
            check_finite(&p, corners.len(), None, file)?;
            corners.push(p);
        }
    }
    Ok(corners)
}

fn check_finite(
    p: &Point3<f64>,
    vertex: usize,
    line: Option<usize>,
    file: &str,
) -> Result<(), GeometryError> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(GeometryError::NonFiniteVertex {
            file: file.to_owned(),
            line,
            vertex,
            x: p.x,
            y: p.y,
            z: p.z,
        })
    }
}

type LineIter<'a> = std::iter::Enumerate<std::slice::Split<'a, u8, fn(&u8) -> bool>>;

/// Non-empty lines as whitespace-separated tokens, with 1-based line numbers.
struct Lines<'a> {
    rest: LineIter<'a>,
    file: &'a str,
    last_line: usize,
}

type Tokens<'a> = Vec<&'a [u8]>;

impl<'a> Lines<'a> {
    fn new(bytes: &'a [u8], file: &'a str) -> Self {
        let newline: fn(&u8) -> bool = |b| *b == b'\n';
        Lines {
            rest: bytes.split(newline).enumerate(),
            file,
            last_line: 0,
        }
    }

    fn next_tokens(&mut self) -> Option<(usize, Tokens<'a>)> {
        for (i, line) in self.rest.by_ref() {
            self.last_line = i + 1;
            let tokens: Tokens<'a> = line
                .split(|b| b.is_ascii_whitespace())
                .filter(|t| !t.is_empty())
                .collect();
            if !tokens.is_empty() {
                return Some((i + 1, tokens));
            }
        }
        None
    }

    fn error(&self, line: usize, message: String) -> GeometryError {
        GeometryError::Syntax {
            file: self.file.to_owned(),
            line: Some(line),
            message,
        }
    }

    /// The next line must start with `words`; returns its number and tokens.
    fn expect(&mut self, words: &[&str]) -> Result<(usize, Tokens<'a>), GeometryError> {
        let want = words.join(" ");
        let Some((line, tokens)) = self.next_tokens() else {
            return Err(self.error(
                self.last_line,
                format!("expected '{want}', found end of file (file truncated?)"),
            ));
        };
        let matches = words.len() <= tokens.len()
            && words
                .iter()
                .zip(&tokens)
                .all(|(w, t)| t.eq_ignore_ascii_case(w.as_bytes()));
        if matches {
            Ok((line, tokens))
        } else {
            Err(self.error(
                line,
                format!("expected '{want}', found '{}'", show(&tokens)),
            ))
        }
    }
}

fn show(tokens: &[&[u8]]) -> String {
    let joined = tokens
        .iter()
        .map(|t| String::from_utf8_lossy(t))
        .collect::<Vec<_>>()
        .join(" ");
    if joined.chars().count() > 60 {
        let cut: String = joined.chars().take(60).collect();
        format!("{cut}...")
    } else {
        joined
    }
}

fn is_word(token: Option<&&[u8]>, word: &str) -> bool {
    token.is_some_and(|t| t.eq_ignore_ascii_case(word.as_bytes()))
}

fn parse_ascii(bytes: &[u8], file: &str, scale: f64) -> Result<Vec<Point3<f64>>, GeometryError> {
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut lines = Lines::new(body, file);
    let mut corners = Vec::new();
    let mut solids = 0usize;
    // Between solids: a file may hold several `solid ... endsolid` blocks.
    while let Some((line, tokens)) = lines.next_tokens() {
        if !is_word(tokens.first(), "solid") {
            return Err(lines.error(line, format!("expected 'solid', found '{}'", show(&tokens))));
        }
        solids += 1;
        loop {
            let Some((line, tokens)) = lines.next_tokens() else {
                return Err(lines.error(
                    lines.last_line,
                    "expected 'facet' or 'endsolid', found end of file (file truncated?)".into(),
                ));
            };
            if is_word(tokens.first(), "endsolid") {
                break;
            }
            if !is_word(tokens.first(), "facet") {
                return Err(lines.error(
                    line,
                    format!("expected 'facet' or 'endsolid', found '{}'", show(&tokens)),
                ));
            }
            // The facet normal is ignored: many exporters write zeros or junk, and the
            // corner order defines the orientation anyway.
            lines.expect(&["outer", "loop"])?;
            for _ in 0..3 {
                let (line, tokens) = lines.expect(&["vertex"])?;
                let p = parse_vertex(&tokens, line, &lines, scale)?;
                check_finite(&p, corners.len(), Some(line), file)?;
                corners.push(p);
            }
            let (line, tokens) = match lines.expect(&["endloop"]) {
                Ok(ok) => ok,
                Err(GeometryError::Syntax { line, message, .. }) => {
                    let hint = " (a facet must have exactly 3 vertices)";
                    return Err(lines.error(line.unwrap_or(0), message + hint));
                }
                Err(e) => return Err(e),
            };
            if tokens.len() > 1 {
                return Err(lines.error(line, format!("unexpected '{}'", show(&tokens))));
            }
            lines.expect(&["endfacet"])?;
        }
    }
    if solids == 0 {
        return Err(lines.error(1, "expected 'solid', found only whitespace".into()));
    }
    Ok(corners)
}

fn parse_vertex(
    tokens: &[&[u8]],
    line: usize,
    lines: &Lines<'_>,
    scale: f64,
) -> Result<Point3<f64>, GeometryError> {
    if tokens.len() != 4 {
        return Err(lines.error(
            line,
            format!("expected 'vertex x y z', found '{}'", show(tokens)),
        ));
    }
    let mut xyz = [0.0f64; 3];
    for (out, token) in xyz.iter_mut().zip(&tokens[1..]) {
        *out = parse_number(token).ok_or_else(|| {
            lines.error(
                line,
                format!("cannot read '{}' as a number", show(&[token])),
            )
        })? * scale;
    }
    Ok(Point3::new(xyz[0], xyz[1], xyz[2]))
}

/// A decimal number (Rust's float syntax, which also accepts `nan` and `inf`: those are
/// reported later as non-finite, with a clearer message than "not a number").
pub(crate) fn parse_number(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse::<f64>().ok()
}
