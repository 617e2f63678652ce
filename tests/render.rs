//! The renderer against independent references: closed-form sphere silhouettes (a conic),
//! `PinholeCamera::project` of known boundary points, analytic ray-plane hits, and the
//! default cell's markers and parts.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use pickcell::cell::Cell;
use pickcell::geometry::TriMesh;
use pickcell::vision::PinholeCamera;
use pickcell::vision::render::{
    LABEL_BACKLIGHT, LABEL_MARKER, LABEL_OUTSIDE, LABEL_WALL, LabelImage, Renderer, Scene, Shading,
    TableGeometry,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn plain_camera() -> PinholeCamera {
    PinholeCamera {
        width_px: 640,
        height_px: 480,
        fx: 500.0,
        fy: 500.0,
        cx: 320.0,
        cy: 240.0,
        skew: 0.0,
        d: [0.0; 5],
    }
}

/// A table far away (behind the camera), so only the parts matter.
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

/// A unit icosphere subdivided `levels` times, scaled to `radius`, centred at `centre`.
fn icosphere(levels: usize, radius: f64, centre: Point3<f64>) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3<f64>> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vector3::new(p[0], p[1], p[2]).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut m = |a: u32, b: u32, v: &mut Vec<Vector3<f64>>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        let mut g = Vec::with_capacity(f.len() * 4);
        for [a, b, c] in f {
            let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
            g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    TriMesh {
        vertices: v.iter().map(|p| centre + p * radius).collect(),
        triangles: f,
    }
}

/// An axis-aligned box `[-a, a] x [-b, b] x [0, c]`.
fn box_mesh(a: f64, b: f64, c: f64) -> TriMesh {
    let vertices = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { -a } else { a },
                if i & 2 == 0 { -b } else { b },
                if i & 4 == 0 { 0.0 } else { c },
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    TriMesh {
        vertices,
        triangles,
    }
}

fn scene<'a>(
    camera: PinholeCamera,
    table: TableGeometry,
    parts: Vec<(&'a TriMesh, Isometry3<f64>)>,
) -> Scene<'a> {
    Scene {
        t_base_camera: Isometry3::identity(),
        camera,
        table,
        parts,
    }
}

fn count(img: &LabelImage, label: u16) -> usize {
    img.labels.iter().filter(|&&l| l == label).count()
}

/// Angle between the ray through a pixel centre and the sphere centre, minus the cone's
/// half-angle: negative inside the silhouette. The image distance of a direction from the
/// cone is at least `f` times this angle (pinhole magnification is `f / cos^2 >= f`).
fn cone_angle(cam: &PinholeCamera, u: usize, v: usize, c: &Vector3<f64>, r: f64) -> f64 {
    let d = cam.ray(&Point2::new(u as f64 + 0.5, v as f64 + 0.5));
    d.angle(c) - (r / c.norm()).asin()
}

#[test]
fn a_sphere_without_distortion_is_the_closed_form_conic() {
    let cam = plain_camera();
    let renderer = Renderer::new(&cam);
    for (centre, r) in [
        (Vector3::new(0.0, 0.0, 0.5), 0.04),
        (Vector3::new(0.12, -0.07, 0.45), 0.05),
        (Vector3::new(-0.2, 0.15, 0.6), 0.03),
    ] {
        let mesh = icosphere(6, r, Point3::from(centre));
        let img = renderer.render_mask(&scene(
            cam,
            no_table(),
            vec![(&mesh, Isometry3::identity())],
        ));
        // inside/outside by more than one pixel (tessellation error here is ~0.002 px)
        let margin = 1.0 / cam.fx;
        let mut checked = 0;
        for v in 0..cam.height_px as usize {
            for u in 0..cam.width_px as usize {
                let a = cone_angle(&cam, u, v, &centre, r);
                let l = img.labels[v * 640 + u];
                if a < -margin {
                    assert_eq!(l, 1, "pixel ({u}, {v}) inside the conic is not dark");
                    checked += 1;
                } else if a > margin {
                    assert_ne!(l, 1, "pixel ({u}, {v}) outside the conic is dark");
                }
            }
        }
        assert!(checked > 1000);
        // the area of the conic (d^T M d = 0 with M = c c^T - (|c|^2 - r^2) I, in pixels)
        let k = Matrix3::new(cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0);
        let ki = k.try_inverse().unwrap();
        let m = centre * centre.transpose() - Matrix3::identity() * (centre.norm_squared() - r * r);
        let q = ki.transpose() * m * ki;
        let q2 = q.fixed_view::<2, 2>(0, 0).determinant();
        let area = std::f64::consts::PI * q.determinant().abs() / q2.abs().powf(1.5);
        let dark = count(&img, 1) as f64;
        assert!(
            (dark / area - 1.0).abs() < 0.005,
            "dark {dark} px vs conic {area:.1} px"
        );
    }
}

#[test]
fn a_sphere_with_distortion_is_bounded_by_its_projected_tangent_rays() {
    let cell = Cell::default_cell().unwrap();
    let cam = PinholeCamera::from_spec(&cell.file.camera);
    let renderer = Renderer::new(&cam);
    // in the middle, and towards a corner where the distortion is strongest
    for (centre, r) in [
        (Vector3::new(0.0, 0.0, 0.5), 0.03),
        (Vector3::new(0.22, 0.17, 0.5), 0.025),
    ] {
        let mesh = icosphere(6, r, Point3::from(centre));
        let img = renderer.render_mask(&scene(
            cam,
            no_table(),
            vec![(&mesh, Isometry3::identity())],
        ));
        let alpha = (r / centre.norm()).asin();
        let axis = centre.normalize();
        let e1 = axis.cross(&Vector3::x()).normalize();
        let e2 = axis.cross(&e1);
        let at = |phi: f64, ang: f64| {
            let dir = axis * ang.cos() + (e1 * phi.cos() + e2 * phi.sin()) * ang.sin();
            cam.project(&Point3::from(dir)).unwrap()
        };
        for i in 0..360 {
            let phi = (i as f64).to_radians();
            let edge = at(phi, alpha);
            // points at 2 px (image distance checked) inside and outside of the boundary
            let delta = 2.5 / cam.fx;
            for (p, dark) in [
                (at(phi, alpha - delta), true),
                (at(phi, alpha + delta), false),
            ] {
                assert!((p - edge).norm() > 1.5);
                let l = img.label(p.x.floor() as u32, p.y.floor() as u32);
                assert_eq!(l == 1, dark, "at {p:?} near the boundary point {edge:?}");
            }
        }
    }
}

#[test]
fn a_box_seen_straight_down_lands_where_project_puts_its_corners() {
    let cam = plain_camera();
    let renderer = Renderer::new(&cam);
    let mesh = box_mesh(0.03, 0.02, 0.01);
    // the camera looks down (optical z = -z of the box frame) from 0.4 m above the box top
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let t_camera_box = Isometry3::from_parts(Translation3::new(0.0013, -0.0021, 0.41), down);
    let img = renderer.render_mask(&scene(cam, no_table(), vec![(&mesh, t_camera_box)]));
    // the top face (z = 0.01, nearest) is the silhouette: its corners through `project`
    let corners: Vec<Point2<f64>> = [(-0.03, -0.02), (0.03, 0.02)]
        .iter()
        .map(|&(x, y)| {
            cam.project(&(t_camera_box * Point3::new(x, y, 0.01)))
                .unwrap()
        })
        .collect();
    let (u0, u1) = (
        corners[0].x.min(corners[1].x),
        corners[0].x.max(corners[1].x),
    );
    let (v0, v1) = (
        corners[0].y.min(corners[1].y),
        corners[0].y.max(corners[1].y),
    );
    for v in 0..480 {
        for u in 0..640 {
            let (pu, pv) = (u as f64 + 0.5, v as f64 + 0.5);
            let inside = pu > u0 && pu < u1 && pv > v0 && pv < v1;
            assert_eq!(img.labels[v * 640 + u] == 1, inside, "pixel ({u}, {v})");
        }
    }
}

#[test]
fn a_distorted_tilted_box_top_matches_exact_ray_plane_hits() {
    let cell = Cell::default_cell().unwrap();
    let cam = PinholeCamera::from_spec(&cell.file.camera);
    let renderer = Renderer::new(&cam);
    let (a, b, c) = (0.05, 0.03, 0.002);
    let mesh = box_mesh(a, b, c);
    // off-axis near a corner of the image, tilted, seen from above (top face towards the camera)
    let rot = UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.2, 0.15, 0.4);
    let t_camera_box = Isometry3::from_parts(Translation3::new(0.17, 0.12, 0.45), rot);
    let img = renderer.render_mask(&scene(cam, no_table(), vec![(&mesh, t_camera_box)]));
    let t_box_camera = t_camera_box.inverse();
    let mut dark = 0;
    for v in (0..cam.height_px).step_by(3) {
        for u in (0..cam.width_px).step_by(3) {
            // the pixel centre's ray, by the camera's own undistortion, hits the top plane?
            let d = t_box_camera.rotation
                * cam.ray(&Point2::new(f64::from(u) + 0.5, f64::from(v) + 0.5));
            let o = t_box_camera.translation.vector;
            let t = (c - o.z) / d.z;
            let p = o + d * t;
            // 0.05 mm from an edge is ~0.25 px here: the LUT's f32 error is far below
            let m = (a - p.x.abs()).min(b - p.y.abs());
            if m.abs() < 5e-5 {
                continue;
            }
            // the thin sides show beyond the top edges only by < 2 mm * tilt: skip that band
            if m < 0.0 && m > -1e-3 {
                continue;
            }
            let inside = t > 0.0 && m > 0.0;
            assert_eq!(img.label(u, v) == 1, inside, "pixel ({u}, {v}), margin {m}");
            dark += inside as usize;
        }
    }
    assert!(dark > 1000);
}

fn default_scene<'a>(cell: &Cell, parts: Vec<(&'a TriMesh, Isometry3<f64>)>) -> Scene<'a> {
    Scene {
        t_base_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
        camera: PinholeCamera::from_spec(&cell.file.camera),
        table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
        parts,
    }
}

/// Projected polygon of a disc on the table plane (table frame), through `project`.
fn disc_polygon(s: &Scene, centre: [f64; 2], r: f64) -> Vec<Point2<f64>> {
    let t_camera_table = s.t_base_camera.inverse() * s.table.t_base_table;
    (0..2000)
        .map(|i| {
            let phi = std::f64::consts::TAU * i as f64 / 2000.0;
            let p = Point3::new(centre[0] + r * phi.cos(), centre[1] + r * phi.sin(), 0.0);
            s.camera.project(&(t_camera_table * p)).unwrap()
        })
        .collect()
}

fn shoelace(p: &[Point2<f64>]) -> f64 {
    0.5 * (0..p.len())
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            a.x * b.y - a.y * b.x
        })
        .sum::<f64>()
        .abs()
}

fn markers_are_where_project_puts_them(s: &Scene, img: &LabelImage) {
    for m in &s.table.markers_m {
        let poly = disc_polygon(s, *m, s.table.marker_radius_m);
        let t_camera_table = s.t_base_camera.inverse() * s.table.t_base_table;
        let c = s
            .camera
            .project(&(t_camera_table * Point3::new(m[0], m[1], 0.0)))
            .unwrap();
        assert_eq!(
            img.label(c.x as u32, c.y as u32),
            LABEL_MARKER,
            "marker at {m:?}"
        );
        let (u0, u1) = (
            poly.iter().map(|p| p.x).fold(f64::MAX, f64::min) as u32 - 2,
            poly.iter().map(|p| p.x).fold(0.0, f64::max) as u32 + 2,
        );
        let (v0, v1) = (
            poly.iter().map(|p| p.y).fold(f64::MAX, f64::min) as u32 - 2,
            poly.iter().map(|p| p.y).fold(0.0, f64::max) as u32 + 2,
        );
        let n = (v0..=v1)
            .flat_map(|v| (u0..=u1).map(move |u| (u, v)))
            .filter(|&(u, v)| img.label(u, v) == LABEL_MARKER)
            .count();
        let area = shoelace(&poly);
        assert!(
            (n as f64 / area - 1.0).abs() < 0.02,
            "marker {m:?}: {n} px vs {area:.1}"
        );
    }
}

#[test]
fn markers_walls_and_backlight_from_the_image_capture_pose() {
    let cell = Cell::default_cell().unwrap();
    let s = default_scene(&cell, vec![]);
    let renderer = Renderer::new(&s.camera);
    let img = renderer.render_mask(&s);
    markers_are_where_project_puts_them(&s, &img);
    let t_camera_table = s.t_base_camera.inverse() * s.table.t_base_table;
    let px = |x: f64, y: f64, z: f64| {
        s.camera
            .project(&(t_camera_table * Point3::new(x, y, z)))
            .unwrap()
    };
    let at = |p: Point2<f64>| img.label(p.x as u32, p.y as u32);
    assert_eq!(at(px(0.05, 0.03, 0.0)), LABEL_BACKLIGHT);
    // the middle of the top of the +x wall, and beyond it the worktable
    let (hx, th, wh) = (
        0.5 * s.table.inner_size_m[0],
        s.table.wall_thickness_m,
        s.table.wall_height_m,
    );
    assert_eq!(at(px(hx + 0.5 * th, 0.0, wh)), LABEL_WALL);
    assert_eq!(at(px(hx + th + 0.04, 0.0, 0.0)), LABEL_OUTSIDE);
    // just beyond the wall, the worktable is hidden by the 40 mm wall (the ray passes through it)
    assert_eq!(at(px(hx + th + 0.005, 0.0, 0.0)), LABEL_WALL);
    // and just inside it, the wall hides the edge of the backlit surface
    assert_eq!(at(px(hx - 0.002, 0.0, 0.0)), LABEL_BACKLIGHT);
    // mono8 is the shading of the labels
    let sh = Shading::default();
    let mono = renderer.render_mono8(&s, &sh);
    assert_eq!(mono.len(), img.labels.len());
    assert_eq!(
        mono.iter().filter(|&&g| g == sh.backlight).count(),
        count(&img, LABEL_BACKLIGHT)
    );
}

#[test]
fn ten_ring_terminals_on_the_default_cell() {
    let cell = Cell::default_cell().unwrap();
    let normal = Vector3::from(cell.file.grasps[0].rest_normal_part);
    let seed = 20261214u64;
    println!("seed {seed}");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut poses: Vec<Isometry3<f64>> = Vec::new();
    let mut xy: Vec<(f64, f64)> = Vec::new();
    while poses.len() < 10 {
        let (x, y) = (rng.random_range(-0.15..0.15), rng.random_range(-0.1..0.1));
        // apart from each other (no overlap), and away from the markers
        if xy.iter().any(|&(a, b)| (a - x).hypot(b - y) < 0.05) {
            continue;
        }
        xy.push((x, y));
        poses.push(cell.part_on_table(x, y, rng.random_range(0.0..std::f64::consts::TAU), &normal));
    }
    let mesh = &cell.part.mesh;
    let s = default_scene(&cell, poses.iter().map(|p| (mesh, *p)).collect());
    let renderer = Renderer::new(&s.camera);
    let img = renderer.render_mask(&s);
    markers_are_where_project_puts_them(&s, &img);
    let t_camera_base = s.t_base_camera.inverse();
    for (i, pose) in poses.iter().enumerate() {
        let n = count(&img, 1 + i as u16);
        // bounded by the projected vertices' bounding box, and at least a fifth of it
        let pts: Vec<Point2<f64>> = mesh
            .vertices
            .iter()
            .map(|v| s.camera.project(&(t_camera_base * pose * v)).unwrap())
            .collect();
        let w = pts.iter().map(|p| p.x).fold(f64::MIN, f64::max)
            - pts.iter().map(|p| p.x).fold(f64::MAX, f64::min);
        let h = pts.iter().map(|p| p.y).fold(f64::MIN, f64::max)
            - pts.iter().map(|p| p.y).fold(f64::MAX, f64::min);
        let bbox = (w + 1.0) * (h + 1.0);
        assert!(
            (n as f64) < bbox && (n as f64) > 0.2 * bbox,
            "part {i}: {n} px, bbox {bbox:.0}"
        );
        // the part's reference point on the table is dark... if the mesh covers it; its
        // vertices' centroid in the image is inside the bounding box at least
    }
}

#[test]
fn bad_input_draws_nothing_or_something_sensible_without_panicking() {
    let cam = plain_camera();
    let renderer = Renderer::new(&cam);
    let sphere = icosphere(3, 0.05, Point3::new(0.0, 0.0, 0.0));
    let empty = TriMesh::default();
    let broken = TriMesh {
        vertices: vec![Point3::origin()],
        triangles: vec![[0, 1, 7]],
    };
    let behind = Isometry3::translation(0.0, 0.0, -0.5);
    let crossing = Isometry3::translation(0.0, 0.0, 0.02);
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
    // behind the camera: nothing
    let img = renderer.render_mask(&scene(cam, no_table(), vec![(&sphere, behind)]));
    assert_eq!(count(&img, 1), 0);
    // empty, broken and NaN: nothing, and the other parts still drawn
    let ok = Isometry3::translation(0.0, 0.0, 0.5);
    let img = renderer.render_mask(&scene(
        cam,
        no_table(),
        vec![(&empty, ok), (&broken, ok), (&sphere, nan), (&sphere, ok)],
    ));
    assert_eq!(count(&img, 1) + count(&img, 2) + count(&img, 3), 0);
    assert!(count(&img, 4) > 1000);
    // crossing the camera plane (the camera inside the sphere): its front half fills the view
    let img = renderer.render_mask(&scene(cam, no_table(), vec![(&sphere, crossing)]));
    assert_eq!(count(&img, 1), img.labels.len());
    // a sphere straddling the camera plane off to the side: drawn where it is in front
    let side = Isometry3::translation(0.08, 0.0, 0.0);
    let img = renderer.render_mask(&scene(cam, no_table(), vec![(&sphere, side)]));
    let p = cam.project(&Point3::new(0.08, 0.0, 0.04)).unwrap();
    assert!(p.x > 640.0 || img.label(p.x as u32, p.y as u32) == 1);
    // far outside the field of view (beyond where the distortion is trusted): nothing
    let fine = icosphere(6, 0.05, Point3::origin());
    let aside = Isometry3::translation(5.0, 0.0, 0.5);
    let t0 = std::time::Instant::now();
    let img = renderer.render_mask(&scene(cam, no_table(), vec![(&fine, aside)]));
    assert_eq!(count(&img, 1), 0);
    assert!(t0.elapsed().as_secs_f64() < 1.0, "{:?}", t0.elapsed());
    // NaN camera pose: everything outside
    let mut s = scene(cam, no_table(), vec![(&sphere, ok)]);
    s.t_base_camera = nan;
    let img = renderer.render_mask(&s);
    assert_eq!(count(&img, LABEL_OUTSIDE), img.labels.len());
    // a scene with another camera still renders (through a renderer built for it)
    let mut small = cam;
    small.width_px = 64;
    small.height_px = 48;
    let img = renderer.render_mask(&scene(small, no_table(), vec![(&sphere, ok)]));
    assert_eq!(img.labels.len(), 64 * 48);
}

#[test]
fn the_nearest_part_wins_where_parts_overlap() {
    let cam = plain_camera();
    let renderer = Renderer::new(&cam);
    let near = icosphere(4, 0.02, Point3::new(0.0, 0.0, 0.4));
    let far = icosphere(4, 0.06, Point3::new(0.0, 0.0, 0.8));
    // listed far first, then near, and the other way round: the same mask
    for parts in [
        vec![
            (&far, Isometry3::identity()),
            (&near, Isometry3::identity()),
        ],
        vec![
            (&near, Isometry3::identity()),
            (&far, Isometry3::identity()),
        ],
    ] {
        let first_is_near = std::ptr::eq(parts[0].0, &near);
        let img = renderer.render_mask(&scene(cam, no_table(), parts));
        let centre = img.label(320, 240);
        assert_eq!(centre, if first_is_near { 1 } else { 2 });
        assert!((img.depth[240 * 640 + 320] - 0.38).abs() < 1e-4);
        assert!(count(&img, 1) > 100 && count(&img, 2) > 100);
    }
}

/// A camera low beyond the -x wall, looking across the table: the floor just behind the near
/// wall is hidden by it, the inner face of the far wall and the far markers are seen.
#[test]
fn an_oblique_view_sees_walls_hide_the_floor_behind_them() {
    let cell = Cell::default_cell().unwrap();
    let table = TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table);
    let (half_x, h) = (table.inner_size_m[0] / 2.0, table.wall_height_m);
    // optical frame in the table frame: z towards the target, x right, y down
    let eye = Vector3::new(-0.45, 0.0, 0.25);
    let z = (Vector3::new(0.1, 0.0, 0.0) - eye).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let y = z.cross(&x);
    let r = UnitQuaternion::from_matrix(&Matrix3::from_columns(&[x, y, z]));
    let t_table_camera = Isometry3::from_parts(Translation3::from(eye), r);
    let s = Scene {
        t_base_camera: cell.t_base_table * t_table_camera,
        camera: PinholeCamera::from_spec(&cell.file.camera),
        table,
        parts: vec![],
    };
    let img = Renderer::new(&s.camera).render_mask(&s);
    let label_of = |p_table: Point3<f64>| {
        let px = s
            .camera
            .project(&(t_table_camera.inverse() * p_table))
            .expect("in front");
        assert!(
            s.camera.contains(&px, 2.0),
            "{p_table:?} projects outside the image: {px:?}"
        );
        img.label(px.x.floor() as u32, px.y.floor() as u32)
    };
    // the ray to the floor 2 mm inside the near wall passes through the wall (at its x it is
    // 12 mm above the floor, the wall is 40 mm high)
    assert_eq!(label_of(Point3::new(-half_x + 0.002, 0.0, 0.0)), LABEL_WALL);
    // the far wall's inner face, half way up, is in plain view
    assert_eq!(label_of(Point3::new(half_x, 0.0, h / 2.0)), LABEL_WALL);
    // the floor in the middle is backlit, the far markers are seen
    assert_eq!(label_of(Point3::new(0.05, 0.0, 0.0)), LABEL_BACKLIGHT);
    for m in cell
        .file
        .light_table
        .markers_mm
        .iter()
        .filter(|m| m[0] > 0.0)
    {
        assert_eq!(
            label_of(Point3::new(m[0] * 1e-3, m[1] * 1e-3, 0.0)),
            LABEL_MARKER,
            "marker {m:?}"
        );
    }
}
