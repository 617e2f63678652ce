//! The reference database (paper 5.2) against independent references: windowed silhouettes
//! against whole rendered frames, entry centroids and areas against the frame's labels, the
//! lookup against a linear scan, the ring terminal's stud hole against a circle fitted to
//! its mesh's rim vertices, principal axes against closed-form moments of prisms, and the
//! config checks and the CLI as a user meets them.

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use pickcell::cell::Cell;
use pickcell::config::load_cell_file;
use pickcell::config::schema::ReferenceDbSpec;
use pickcell::geometry::{StablePose, TriMesh};
use pickcell::vision::PinholeCamera;
use pickcell::vision::reference::{
    AxisSign, BlobSummary, Grid, ReferenceDb, ReferenceError, SilhouetteRenderer, cell_inputs,
    cell_stable_poses, deviation, pose_features,
};
use pickcell::vision::render::{LabelImage, Renderer, Scene, TableGeometry};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A table far behind the camera: the background is `outside` at infinite depth, so a part
/// anywhere in view is drawn, even beyond the real table (near the image edge).
fn no_table() -> TableGeometry {
    TableGeometry {
        t_base_table: Isometry3::translation(0.0, 0.0, 100.0),
        inner_size_m: [0.1, 0.1],
        wall_height_m: 0.0,
        wall_thickness_m: 0.0,
        markers_m: vec![],
        marker_radius_m: 0.0,
    }
}

struct Setup {
    cell: Cell,
    poses: Vec<StablePose>,
    renderer: Renderer,
}

fn setup() -> Setup {
    let cell = Cell::default_cell().unwrap();
    let poses = cell_stable_poses(&cell).unwrap();
    let renderer = Renderer::new(&PinholeCamera::from_spec(&cell.file.camera));
    Setup {
        cell,
        poses,
        renderer,
    }
}

fn coarse_spec() -> ReferenceDbSpec {
    ReferenceDbSpec {
        position_step_mm: 120.0,
        yaw_step_deg: 30.0,
        ..ReferenceDbSpec::default()
    }
}

/// The whole frame of one part alone at `t_base_part`.
fn full_frame(s: &Setup, t_base_part: Isometry3<f64>) -> LabelImage {
    let scene = Scene {
        t_base_camera: s.cell.t_base_tool0_icp * s.cell.t_tool0_camera,
        camera: *s.renderer.camera(),
        table: no_table(),
        parts: vec![(&s.cell.part.mesh, t_base_part)],
    };
    s.renderer.render_mask(&scene)
}

#[test]
fn windowed_part_masks_equal_the_whole_frame_exactly() {
    let s = setup();
    let t_base_camera = s.cell.t_base_tool0_icp * s.cell.t_tool0_camera;
    let t_camera_base = t_base_camera.inverse();
    // table-frame places: the centre, off-centre, and where the rays of pixels on each image
    // edge and a corner meet the table (so those parts are cut by the edge)
    let cam = *s.renderer.camera();
    let t_table_camera = s.cell.t_base_table.inverse() * t_base_camera;
    let on_table = |u: f64, v: f64| {
        let d = t_table_camera.rotation * cam.ray(&nalgebra::Point2::new(u, v));
        let o = t_table_camera.translation.vector;
        let t = -o.z / d.z;
        (o.x + t * d.x, o.y + t * d.y)
    };
    let (w, h) = (f64::from(cam.width_px), f64::from(cam.height_px));
    let places = [
        (0.0, 0.0),
        (0.11, -0.07),
        on_table(2.0, 0.5 * h),
        on_table(w - 2.0, 0.4 * h),
        on_table(0.3 * w, 2.0),
        on_table(0.6 * w, h - 2.0),
        on_table(w - 2.0, h - 2.0),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cut = 0;
    for (k, &(x, y)) in places.iter().enumerate() {
        let pose = &s.poses[k % s.poses.len()];
        let yaw = rng.random_range(0.0..TAU);
        let t_base_part = s.cell.t_base_table
            * Isometry3::from_parts(
                Translation3::new(x, y, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            )
            * pose.t_table_part;
        let full = full_frame(&s, t_base_part);
        let part = s
            .renderer
            .render_part(&s.cell.part.mesh, &(t_camera_base * t_base_part))
            .expect("in view");
        let (mut n, mut differ) = (0, 0);
        for v in 0..full.height {
            for u in 0..full.width {
                let f = full.label(u, v) == 1;
                n += usize::from(f);
                differ += usize::from(f != part.hit_at(u, v));
            }
        }
        assert!(n > 100, "place {k}: only {n} pixels");
        assert_eq!(
            differ, 0,
            "place {k} ({x}, {y}): {differ} of {n} pixels differ"
        );
        let touches = part.u0 == 0
            || part.v0 == 0
            || part.u0 + part.width == full.width
            || part.v0 + part.height == full.height;
        cut += usize::from(touches);
    }
    assert!(cut >= 4, "only {cut} places reach the image edge");
}

#[test]
fn a_coarse_database_holds_every_pose_and_its_entries_match_the_frame() {
    let s = setup();
    let inputs = cell_inputs(&s.cell, &s.renderer, &s.poses);
    let spec = coarse_spec();
    let mut calls = Vec::new();
    let db = ReferenceDb::build(&inputs, &spec, |d, t| calls.push((d, t))).unwrap();
    // 4 x 3 positions (120 mm apart inside 20 mm margins of 400 x 300), 12 yaws, every pose
    let grid = Grid::new(&spec, [400.0, 300.0]).unwrap();
    assert_eq!(
        (grid.xs_m.len(), grid.ys_m.len(), grid.yaws_rad.len()),
        (4, 3, 12)
    );
    assert_eq!(db.poses.len(), s.poses.len());
    assert_eq!(db.entries.len(), s.poses.len() * 144);
    let total = db.entries.len();
    assert_eq!(calls.last(), Some(&(total, total)));
    assert!(calls.windows(2).all(|w| w[0].0 < w[1].0));
    for (x, ok) in [(grid.xs_m[0], -0.180), (grid.xs_m[3], 0.180)] {
        assert!((x - ok).abs() < 1e-12, "{x}");
    }
    // a few entries against the whole frame: area, centroid, box, every pixel
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..4 {
        let e = &db.entries[rng.random_range(0..total)];
        let t_base_part = s.cell.t_base_table
            * Isometry3::from_parts(
                Translation3::new(e.x_m, e.y_m, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e.yaw_rad),
            )
            * s.poses[usize::from(e.pose)].t_table_part;
        let full = full_frame(&s, t_base_part);
        let (mut n, mut su, mut sv) = (0u32, 0.0, 0.0);
        let (mut u0, mut v0, mut u1, mut v1) = (u32::MAX, u32::MAX, 0, 0);
        for v in 0..full.height {
            for u in 0..full.width {
                if full.label(u, v) == 1 {
                    n += 1;
                    su += f64::from(u) + 0.5;
                    sv += f64::from(v) + 0.5;
                    (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v));
                }
                let m = &e.silhouette;
                let inside = m.mask.get(
                    i64::from(u) - i64::from(m.bbox.u0),
                    i64::from(v) - i64::from(m.bbox.v0),
                );
                assert_eq!(inside, full.label(u, v) == 1, "pixel ({u}, {v})");
            }
        }
        let sil = &e.silhouette;
        assert_eq!(sil.area_px, n);
        assert_eq!(sil.mask.count_ones(), n);
        assert_eq!(
            [sil.bbox.u0, sil.bbox.v0, sil.bbox.width, sil.bbox.height],
            [u0, v0, u1 - u0 + 1, v1 - v0 + 1]
        );
        let c = [su / f64::from(n), sv / f64::from(n)];
        assert!((sil.centre_px[0] - c[0]).abs() < 1e-9 && (sil.centre_px[1] - c[1]).abs() < 1e-9);
    }
    // serde: the database survives a round trip (serde_json may round the last bit of an
    // f64, so floats to 1e-12, everything else exactly)
    let text = serde_json::to_string(&db).unwrap();
    let back: ReferenceDb = serde_json::from_str(&text).unwrap();
    assert_eq!(back.entries.len(), db.entries.len());
    for (a, b) in db.entries.iter().zip(&back.entries) {
        let (sa, sb) = (&a.silhouette, &b.silhouette);
        assert!(a.pose == b.pose && sa.mask == sb.mask && sa.bbox == sb.bbox);
        assert!(
            (a.yaw_rad - b.yaw_rad).abs() < 1e-12
                && (sa.centre_px[0] - sb.centre_px[0]).abs() < 1e-9
        );
    }
    assert_eq!(back.index, db.index);
    assert_eq!(back.poses.len(), db.poses.len());
    assert_eq!(
        back.poses[0].features.holes.len(),
        db.poses[0].features.holes.len()
    );
    // a corrupt mask is refused, not a panic later
    let bad = text.replacen("\"words_per_row\":2", "\"words_per_row\":3", 1);
    assert!(serde_json::from_str::<ReferenceDb>(&bad).is_err());
}

#[test]
fn lookup_equals_a_linear_scan_and_finds_the_true_pose() {
    let s = setup();
    let inputs = cell_inputs(&s.cell, &s.renderer, &s.poses);
    let spec = ReferenceDbSpec {
        position_step_mm: 80.0,
        yaw_step_deg: 10.0,
        ..ReferenceDbSpec::default()
    };
    let db = ReferenceDb::build(&inputs, &spec, |_, _| {}).unwrap();
    let sil = SilhouetteRenderer {
        renderer: &s.renderer,
        mesh: &s.cell.part.mesh,
        t_camera_table: inputs.t_base_camera.inverse() * inputs.t_base_table,
        t_table_part: s.poses.iter().map(|p| p.t_table_part).collect(),
    };
    let g = &db.grid;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for k in 0..12 {
        let pose = k % s.poses.len();
        let (x, y, yaw) = (
            rng.random_range(g.xs_m[0]..g.xs_m[g.xs_m.len() - 1]),
            rng.random_range(g.ys_m[0]..g.ys_m[g.ys_m.len() - 1]),
            rng.random_range(0.0..TAU),
        );
        let blob = sil.render(pose, x, y, yaw);
        let summary = BlobSummary {
            centre_px: blob.centre_px,
            width_px: blob.bbox.width,
            height_px: blob.bbox.height,
        };
        let found = db.candidates(&summary);
        let t = &db.tolerance;
        let scan: Vec<usize> = (0..db.entries.len())
            .filter(|&i| {
                let e = &db.entries[i].silhouette;
                let d = ((e.centre_px[0] - blob.centre_px[0]).powi(2)
                    + (e.centre_px[1] - blob.centre_px[1]).powi(2))
                .sqrt();
                d <= t.centre_px
                    && (f64::from(e.bbox.width) - f64::from(blob.bbox.width)).abs() <= t.box_px
                    && (f64::from(e.bbox.height) - f64::from(blob.bbox.height)).abs() <= t.box_px
            })
            .collect();
        assert_eq!(found, scan, "blob {k}");
        let (ix, iy, iyaw) = g.nearest(x, y, yaw);
        let nearest = g.index(pose, ix, iy, iyaw);
        assert!(
            found.contains(&nearest),
            "blob {k}: nearest entry not a candidate"
        );
        assert!(
            found.len() < db.entries.len() / 10,
            "blob {k}: {} candidates",
            found.len()
        );
        // and the nearest entry resembles it: its deviation is what the study measures
        assert!(deviation(&blob, &db.entries[nearest].silhouette) < 0.6);
    }
}

/// A prism over the convex polygon `xy` (counter-clockwise) from z0 to z1.
fn prism(xy: &[[f64; 2]], z0: f64, z1: f64) -> TriMesh {
    let n = xy.len() as u32;
    let mut vertices: Vec<Point3<f64>> = xy.iter().map(|p| Point3::new(p[0], p[1], z0)).collect();
    vertices.extend(xy.iter().map(|p| Point3::new(p[0], p[1], z1)));
    let mut triangles = Vec::new();
    for i in 1..n - 1 {
        triangles.push([0, i + 1, i]);
        triangles.push([n, n + i, n + i + 1]);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        triangles.push([i, j, n + j]);
        triangles.push([i, n + j, n + i]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

fn union(meshes: &[TriMesh]) -> TriMesh {
    let mut out = TriMesh {
        vertices: vec![],
        triangles: vec![],
    };
    for m in meshes {
        let base = out.vertices.len() as u32;
        out.vertices.extend(m.vertices.iter().copied());
        out.triangles
            .extend(m.triangles.iter().map(|t| t.map(|i| i + base)));
    }
    out
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64, h: f64) -> TriMesh {
    prism(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]], 0.0, h)
}

#[test]
fn a_box_has_the_closed_form_principal_axis_and_no_hole() {
    // 24 x 6 mm, turned by 0.4 rad: the axis is its long side, elongation a / b
    let (a, b, theta) = (0.024, 0.006, 0.4);
    let mesh = rect(-0.012, -0.003, 0.012, 0.003, 0.002);
    let pose = Isometry3::rotation(Vector3::z() * theta);
    let f = pose_features(&mesh, &pose, 2e-5).unwrap();
    assert!(f.holes.is_empty());
    assert!((f.area_m2 - a * b).abs() < 0.01 * a * b, "{}", f.area_m2);
    let d = f.axis.direction_table;
    let angle = d[1].atan2(d[0]);
    // a symmetric box: no sign rule applies, x >= 0 is taken
    assert_eq!(f.axis.sign, AxisSign::Ambiguous);
    assert!((angle - theta).abs() < 1e-3, "{angle}");
    assert!(
        (f.axis.elongation - a / b).abs() < 0.01 * a / b,
        "{}",
        f.axis.elongation
    );
    // in the part frame the axis is the box's x
    assert!((f.axis.direction_part[0] - 1.0).abs() < 1e-6);
    assert!(f.axis.centroid_table_m.iter().all(|c| c.abs() < 2e-5));
    assert!((f.outline_height_m - 0.002).abs() < 1e-6);
}

#[test]
fn a_trapezoid_prism_has_the_closed_form_centroid_and_third_moment_sign() {
    // parallel sides wa at x = 0 and wb at x = l; w(x) = wa + (wb - wa) x / l
    let (l, wa, wb) = (0.030, 0.012, 0.004);
    let mesh = prism(
        &[
            [0.0, -wa / 2.0],
            [l, -wb / 2.0],
            [l, wb / 2.0],
            [0.0, wa / 2.0],
        ],
        0.0,
        0.001,
    );
    // closed-form moments of the width profile about x = 0
    let m = |k: i32| {
        wa * l.powi(k + 1) / f64::from(k + 1) + (wb - wa) * l.powi(k + 1) / f64::from(k + 2)
    };
    let mean = m(1) / m(0);
    let third = m(3) / m(0) - 3.0 * mean * m(2) / m(0) + 2.0 * mean.powi(3);
    let f = pose_features(&mesh, &Isometry3::identity(), 2e-5).unwrap();
    assert!(
        (f.axis.centroid_table_m[0] - mean).abs() < 2e-5,
        "{:?}",
        f.axis.centroid_table_m
    );
    assert!(f.axis.centroid_table_m[1].abs() < 2e-5);
    assert_eq!(f.axis.sign, AxisSign::ThirdMoment);
    // the axis points where the third moment is positive: the narrow end here (third > 0)
    assert!(third > 0.0);
    assert!(
        (f.axis.direction_table[0] - 1.0).abs() < 1e-6,
        "{:?}",
        f.axis.direction_table
    );
}

#[test]
fn a_plate_with_an_off_centre_square_hole_points_at_it() {
    // 30 x 10 mm plate with a 4 mm square hole centred at (8, 1) mm
    let (hx, hy, s) = (0.008, 0.001, 0.004);
    let (x0, x1, y0, y1) = (-0.015, 0.015, -0.005, 0.005);
    let h = 0.0015;
    let plate = union(&[
        rect(x0, y0, hx - s / 2.0, y1, h),
        rect(hx + s / 2.0, y0, x1, y1, h),
        rect(hx - s / 2.0, y0, hx + s / 2.0, hy - s / 2.0, h),
        rect(hx - s / 2.0, hy + s / 2.0, hx + s / 2.0, y1, h),
    ]);
    let f = pose_features(&plate, &Isometry3::identity(), 2e-5).unwrap();
    assert_eq!(f.holes.len(), 1, "{:?}", f.holes);
    let hole = &f.holes[0];
    assert!(
        (hole.centre_table_m[0] - hx).abs() < 2e-5 && (hole.centre_table_m[1] - hy).abs() < 2e-5
    );
    assert!(
        (hole.radius_m - s / PI.sqrt()).abs() < 2e-5,
        "{}",
        hole.radius_m
    );
    assert!((hole.height_m - h).abs() < 1e-6);
    // a square: inradius over circumradius 1 / sqrt 2
    assert!(
        (hole.roundness - 0.5f64.sqrt()).abs() < 0.02,
        "{}",
        hole.roundness
    );
    assert_eq!(f.axis.sign, AxisSign::TowardsHole);
    assert!(f.axis.direction_table[0] > 0.999);
}

/// Kasa's algebraic circle fit: the least-squares `x^2 + y^2 + D x + E y + F = 0`.
fn fit_circle(p: &[[f64; 2]]) -> ([f64; 2], f64) {
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for q in p {
        let row = nalgebra::Vector3::new(q[0], q[1], 1.0);
        let z = -(q[0] * q[0] + q[1] * q[1]);
        a += row * row.transpose();
        r += row * z;
    }
    let s = a.lu().solve(&r).unwrap();
    let c = [-s[0] / 2.0, -s[1] / 2.0];
    (c, (c[0] * c[0] + c[1] * c[1] - s[2]).sqrt())
}

#[test]
fn the_ring_terminals_stud_hole_matches_a_circle_fitted_to_its_rim_vertices() {
    let cell = Cell::default_cell().unwrap();
    let poses = cell_stable_poses(&cell).unwrap();
    let res = cell.file.reference_db.feature_resolution_mm * 1e-3;
    // pose 0: flat on the tongue
    assert!(poses[0].down_normal_part.z < -0.999);
    let f = pose_features(&cell.part.mesh, &poses[0].t_table_part, res).unwrap();
    assert_eq!(f.holes.len(), 1, "{:?}", f.holes);
    let hole = &f.holes[0];
    // the reference: vertices of the mesh on the rim the camera sees (the tongue's top face,
    // within 0.1 mm of the found circle), fitted with a circle in the part frame
    let top = cell
        .part
        .mesh
        .vertices
        .iter()
        .filter(|v| (v.z - hole.centre_part_m[2]).abs() < 1e-6)
        .filter(|v| {
            let d = ((v.x - hole.centre_part_m[0]).powi(2) + (v.y - hole.centre_part_m[1]).powi(2))
                .sqrt();
            (d - hole.radius_m).abs() < 1e-4
        })
        .map(|v| [v.x, v.y])
        .collect::<Vec<_>>();
    assert!(top.len() >= 32, "{} rim vertices", top.len());
    let (c, r) = fit_circle(&top);
    println!(
        "stud hole: found centre ({:.4}, {:.4}) mm r {:.4} mm at {:.4} mm; vertex fit ({:.4}, {:.4}) r {:.4} from {} vertices",
        hole.centre_part_m[0] * 1e3,
        hole.centre_part_m[1] * 1e3,
        hole.radius_m * 1e3,
        hole.height_m * 1e3,
        c[0] * 1e3,
        c[1] * 1e3,
        r * 1e3,
        top.len()
    );
    // the centre within 2 um (a tenth of a feature pixel); the radius is that of the circle
    // of the opening's area, which for the mesh's regular N-gon (N rim vertices) of
    // circumradius r is r sqrt(N sin(2 pi / N) / (2 pi))
    assert!(
        (hole.centre_part_m[0] - c[0]).abs() < 2e-6 && (hole.centre_part_m[1] - c[1]).abs() < 2e-6
    );
    let n = top.len() as f64;
    let r_area = r * (n * (TAU / n).sin() / TAU).sqrt();
    assert!(
        (hole.radius_m - r_area).abs() < 2e-6,
        "{} vs {r_area}",
        hole.radius_m
    );
    let zmax_near = cell
        .part
        .mesh
        .vertices
        .iter()
        .filter(|v| (v.x.powi(2) + v.y.powi(2)).sqrt() < 4.9e-3)
        .map(|v| v.z)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (hole.height_m - zmax_near).abs() < 1e-6,
        "{} vs {zmax_near}",
        hole.height_m
    );
    // the principal axis is the barrel axis (+x of the mesh, from the ring to the barrel
    // end), pointing towards the hole
    assert_eq!(f.axis.sign, AxisSign::TowardsHole);
    let far = cell.part.mesh.vertices.iter().fold(
        Point3::origin(),
        |a: Point3<f64>, v| if v.x > a.x { *v } else { a },
    );
    let barrel = Vector3::new(far.x - c[0], 0.0, 0.0).normalize();
    let d = Vector3::from(f.axis.direction_part);
    assert!(d.dot(&barrel) < -0.9999, "{d:?}");
    // every pose with the ring open to the camera shows the hole
    let with_hole = poses
        .iter()
        .filter(|p| {
            !pose_features(&cell.part.mesh, &p.t_table_part, 5e-5)
                .unwrap()
                .holes
                .is_empty()
        })
        .count();
    assert!(with_hole >= 5, "{with_hole}");
}

#[test]
fn the_default_grid_keeps_the_nearest_entry_close() {
    use pickcell::vision::reference::study::nearest_entry_deviation;
    let s = setup();
    let inputs = cell_inputs(&s.cell, &s.renderer, &s.poses);
    let grid = Grid::new(&s.cell.file.reference_db, [400.0, 300.0]).unwrap();
    let near = nearest_entry_deviation(&inputs, &grid, 6);
    for (i, n) in near.iter().enumerate() {
        // the bounds the module doc states (pose 6 stands 21 mm tall: perspective)
        let bound = match i {
            4 | 5 => 0.14,
            6 => 0.20,
            _ => 0.09,
        };
        assert!(n.max < bound, "pose {i}: {n:?}");
    }
}

fn default_text() -> String {
    pickcell::config::EmbeddedResources::default_cell_text().to_string()
}

#[test]
fn bad_reference_db_values_name_their_key() {
    let text = default_text();
    for (from, to, key) in [
        (
            "position_step_mm: 40.0",
            "position_step_mm: 0.0",
            "reference_db.position_step_mm",
        ),
        (
            "position_step_mm: 40.0",
            "position_step_mm: .nan",
            "reference_db.position_step_mm",
        ),
        (
            "yaw_step_deg: 2.0",
            "yaw_step_deg: -1.0",
            "reference_db.yaw_step_deg",
        ),
        (
            "wall_margin_mm: 20.0",
            "wall_margin_mm: 150.0",
            "reference_db.wall_margin_mm",
        ),
        (
            "feature_resolution_mm: 0.02",
            "feature_resolution_mm: 5.0",
            "reference_db.feature_resolution_mm",
        ),
        (
            "lookup_box_slack_px: 4.0",
            "lookup_box_slack_px: -1.0",
            "reference_db.lookup_box_slack_px",
        ),
        // fine enough to exceed the entry limit: 361 x 261 positions x 360 yaws
        (
            "position_step_mm: 40.0",
            "position_step_mm: 1.0",
            "entries per stable pose",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let err = load_cell_file(&bad, "cell.yaml").unwrap_err().to_string();
        assert!(err.contains(key), "{to}: {err}");
    }
    let unknown = text.replacen(
        "wall_margin_mm: 20.0",
        "wall_margin_mm: 20.0\n  colour: red",
        1,
    );
    assert!(load_cell_file(&unknown, "cell.yaml").is_err());
    // in code, a grid beyond the limit is an error too
    let spec = ReferenceDbSpec {
        position_step_mm: 1.0,
        ..ReferenceDbSpec::default()
    };
    assert!(matches!(
        Grid::new(&spec, [400.0, 300.0]),
        Err(ReferenceError::Grid(_))
    ));
}

#[test]
fn the_cli_builds_prints_progress_and_a_summary_and_writes_the_sheet() {
    let dir = std::env::temp_dir().join(format!("pickcell-refdb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let manifest = env!("CARGO_MANIFEST_DIR");
    let text = default_text()
        .replace("../data/", &format!("{manifest}/data/"))
        .replacen("position_step_mm: 40.0", "position_step_mm: 120.0", 1)
        .replacen("yaw_step_deg: 2.0", "yaw_step_deg: 45.0", 1);
    let cfg = dir.join("coarse.yaml");
    std::fs::write(&cfg, text).unwrap();
    let sheet = dir.join("sheet.png");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pickcell"))
        .args(["reference-db", "--config"])
        .arg(&cfg)
        .arg("--sheet")
        .arg(&sheet)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    for expected in [
        "poses: 9",
        "entries: 864",
        "bytes:",
        "build time:",
        "#0 p=0.429",
        "hole r 2.6",
    ] {
        assert!(
            stdout.contains(expected),
            "missing `{expected}` in\n{stdout}"
        );
    }
    assert!(stderr.contains("864/864 entries (100%)"), "{stderr}");
    let img = image::open(&sheet).unwrap();
    assert!(img.width() > 1000 && img.height() > 1000);
    // a bad file names itself
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pickcell"))
        .args(["reference-db", "--config", "nowhere.yaml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nowhere.yaml"));
}
