//! Welding of the corners a file lists into shared vertices, and dropping of what has no
//! area, so that topology (closedness, edge adjacency) can be read off the indices.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use super::{GeometryError, LoadReport, TriMesh};

/// Vertices closer than this times the bounding-box diagonal are one vertex. CAD exporters
/// write a coordinate that should be 0 as 1e-16 here and -4e-16 there (both exact in f32, so
/// they do not weld exactly; `data/parts/idler_riser.STL` has 21 such pairs and is open
/// without this). 1e-9 is far below any meaningful feature (0.1 nm on a 100 mm part) and below
/// f32 resolution relative to the part's size, so it never merges vertices a file meant apart.
pub const WELD_TOLERANCE_REL: f64 = 1e-9;

/// Welding by a grid of cells one tolerance wide: a point's twin, if any, is in one of the
/// 27 cells around it.
struct Welder {
    tol: f64,
    cells: HashMap<[i64; 3], Vec<usize>>,
    points: Vec<Point3<f64>>,
}

impl Welder {
    fn cell(&self, p: &Point3<f64>) -> [i64; 3] {
        // `as` saturates; absurd coordinate/tolerance ratios share a cell and still compare
        // by distance below.
        p.coords.map(|c| (c / self.tol).floor() as i64).into()
    }

    fn index_of(&mut self, p: Point3<f64>) -> usize {
        let [x, y, z] = self.cell(&p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = [
                        x.saturating_add(dx),
                        y.saturating_add(dy),
                        z.saturating_add(dz),
                    ];
                    for &i in self.cells.get(&key).into_iter().flatten() {
                        if (self.points[i] - p).amax() <= self.tol {
                            return i;
                        }
                    }
                }
            }
        }
        self.points.push(p);
        self.cells
            .entry([x, y, z])
            .or_default()
            .push(self.points.len() - 1);
        self.points.len() - 1
    }
}

/// Welds the referenced raw vertices (within [`WELD_TOLERANCE_REL`]), drops zero-area
/// triangles and unreferenced vertices, and builds the mesh. Raw indices must be in range
/// (the readers check them).
pub(crate) fn assemble(
    file: &str,
    raw_vertices: &[Point3<f64>],
    raw_triangles: &[[usize; 3]],
) -> Result<(TriMesh, LoadReport), GeometryError> {
    let corner = |r: usize| raw_vertices.get(r).copied().unwrap_or(Point3::origin());
    let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut hi = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &r in raw_triangles.iter().flatten() {
        lo = lo.inf(&corner(r));
        hi = hi.sup(&corner(r));
    }
    let diagonal = (hi - lo).norm();
    let tol = WELD_TOLERANCE_REL * diagonal;
    let mut report = LoadReport {
        triangles_read: raw_triangles.len(),
        vertices_read: raw_vertices.len(),
        weld_tolerance_m: tol,
        ..LoadReport::default()
    };
    let mut welder = Welder {
        // Zero (all corners equal: every triangle is degenerate) or overflow: weld exactly.
        tol: if tol > 0.0 && tol.is_finite() {
            tol
        } else {
            f64::MIN_POSITIVE
        },
        cells: HashMap::new(),
        points: Vec::new(),
    };
    let mut kept: Vec<[usize; 3]> = Vec::with_capacity(raw_triangles.len());
    for raw in raw_triangles {
        let w = raw.map(|r| welder.index_of(corner(r)));
        let [a, b, c] = w.map(|i| welder.points[i]);
        // Repeated corners (after welding) or collinear ones: no area, no orientation.
        if w[0] == w[1]
            || w[1] == w[2]
            || w[2] == w[0]
            || (b - a).cross(&(c - a)) == Vector3::zeros()
        {
            report.degenerate_dropped += 1;
        } else {
            kept.push(w);
        }
    }
    if kept.is_empty() {
        return Err(GeometryError::NoTriangles {
            file: file.to_owned(),
            degenerate: report.degenerate_dropped,
        });
    }
    if welder.points.len() >= u32::MAX as usize {
        return Err(GeometryError::TooManyVertices {
            file: file.to_owned(),
            count: welder.points.len(),
        });
    }
    // Renumber in order of first use, leaving out vertices only dropped triangles used.
    let mut new_index = vec![u32::MAX; welder.points.len()];
    let mut vertices = Vec::new();
    let triangles = kept
        .iter()
        .map(|w| {
            w.map(|i| {
                if new_index[i] == u32::MAX {
                    new_index[i] = vertices.len() as u32;
                    vertices.push(welder.points[i]);
                }
                new_index[i]
            })
        })
        .collect();
    report.vertices_kept = vertices.len();
    Ok((
        TriMesh {
            vertices,
            triangles,
        },
        report,
    ))
}
