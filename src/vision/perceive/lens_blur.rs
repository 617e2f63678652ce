//! The image's lens blur, measured on the markers before any part is looked at.
//!
//! The grey-level fits model the image as the part's coverage blurred by the lens
//! ([`super::photometric`]), so they need the blur. Measured on the first part fitted, it
//! is off when that part is not what it was taken for (an unsettled part gave 0.63 px for
//! a true 0.59). The markers are the one thing of known shape and place in every image:
//! flat discs on the table, centred on their grey-level centroids, which the blur does not
//! move. The blur that makes their coverage explain their grey levels is the lens's,
//! whatever the parts are (within 0.015 px of the simulator's over 0.9-1.3 px).

use std::cell::Cell;

use nalgebra::{Isometry3, Point3};

use super::coverage::PartMesh;
use super::local_mask::LocalMask;
use super::photometric::PhotometricFit;
use super::placement::Placement;
use crate::geometry::TriMesh;
use crate::vision::TableView;
use crate::vision::markers::Marker;
use crate::vision::segment::{Mono8Image, Segmentation};

/// Sides of the polygon that stands for a marker's disc (its area is the disc's to 4e-4).
const DISC_SIDES: usize = 128;
/// Thickness of the modelled disc, metres: flat, but closed so that only its top shows.
const DISC_THICKNESS_M: f64 = 1e-5;

/// A marker's disc as a mesh, with its edges' neighbours: built once per cell.
#[derive(Debug, Clone)]
pub(crate) struct MarkerDisc {
    mesh: TriMesh,
    neighbours: Vec<[u32; 3]>,
}

impl MarkerDisc {
    pub fn new(radius_m: f64) -> MarkerDisc {
        let mesh = disc_mesh(radius_m);
        let neighbours = mesh.edge_neighbours();
        MarkerDisc { mesh, neighbours }
    }
}

/// The median of the lens blur (pixels) measured on each marker seen whole (a marker
/// recovered from its rim shares its blob with a part); `None` when none could be measured.
pub(crate) fn from_markers(
    img: &Mono8Image,
    seg: &Segmentation,
    view: &TableView,
    markers: &[Marker],
    disc: &MarkerDisc,
) -> Option<f64> {
    let unmeasured = Cell::new(None);
    let fit = PhotometricFit {
        image: img,
        view,
        part: PartMesh {
            mesh: &disc.mesh,
            neighbours: &disc.neighbours,
        },
        dark_level: seg.threshold.level,
        seen: None,
        lens_blur_px: &unmeasured,
    };
    let mut blurs: Vec<f64> = markers
        .iter()
        .filter(|m| m.blob_label != 0)
        .filter_map(|m| {
            let blob = seg.blobs.get(m.blob_label as usize - 1)?;
            let b = &blob.bbox;
            // the runs are in raster order: those of the blob's rows
            let first = seg.runs.partition_point(|r| r.v < b.v_min);
            let runs = seg.runs[first..]
                .iter()
                .take_while(|r| r.v <= b.v_max)
                .filter(|r| r.label == m.blob_label);
            let mask = LocalMask::from_runs(runs, [b.u_min, b.v_min, b.u_max, b.v_max], 1);
            let [x_m, y_m] = view.pixel_to_table(m.centre_px, 0.0)?;
            let at = Placement {
                x_m,
                y_m,
                yaw_rad: 0.0,
            };
            fit.measure_blur(&Isometry3::identity(), at, &mask, 0.0)
        })
        .collect();
    blurs.sort_by(f64::total_cmp);
    let n = blurs.len();
    (n > 0).then(|| 0.5 * (blurs[(n - 1) / 2] + blurs[n / 2]))
}

/// A flat disc of `radius_m` centred on the origin, its top on `z = 0`: a closed prism over
/// a regular polygon, counter-clockwise seen from outside.
fn disc_mesh(radius_m: f64) -> TriMesh {
    let n = DISC_SIDES;
    let mut vertices = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.0, 0.0, -DISC_THICKNESS_M),
    ];
    for z in [0.0, -DISC_THICKNESS_M] {
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            vertices.push(Point3::new(radius_m * a.cos(), radius_m * a.sin(), z));
        }
    }
    let (top, bottom) = (
        |k: usize| (2 + k % n) as u32,
        |k: usize| (2 + n + k % n) as u32,
    );
    let mut triangles = Vec::with_capacity(4 * n);
    for k in 0..n {
        triangles.push([0, top(k), top(k + 1)]);
        triangles.push([1, bottom(k + 1), bottom(k)]);
        triangles.push([top(k), bottom(k), bottom(k + 1)]);
        triangles.push([top(k), bottom(k + 1), top(k + 1)]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_disc_is_closed_and_of_the_discs_area_facing_up() {
        let m = disc_mesh(0.01);
        assert!(m.is_closed());
        let area = std::f64::consts::PI * 1e-4;
        let volume = area * DISC_THICKNESS_M;
        assert!((m.signed_volume() - volume).abs() < 1e-3 * volume);
        // the top fan's normals point up
        let [a, b, c] = m.triangles[0].map(|i| m.vertices[i as usize]);
        assert!((b - a).cross(&(c - a)).z > 0.0);
    }
}
