//! Tests of `pickcell::geometry` against independent references: closed-form solids, a
//! trimesh reference for the real part meshes (tests/data/part_mass_reference.json, made by
//! tests/reference/part_mass_reference.py), and hostile input.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use pickcell::geometry::{
    ConvexHull, GeometryError, HULL_TOLERANCE_REL, MeshFormat, TriMesh, convex_hull, load_mesh,
    mass_properties, parse_mesh, parse_mesh_with_report,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------- helpers

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A scratch file unique to this process and test.
fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("pickcell-geometry-{}-{name}", std::process::id()))
}

fn rel_err(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// max |got - want| over entries, relative to the largest entry of `want`.
fn mat_rel_err(got: &Matrix3<f64>, want: &Matrix3<f64>) -> f64 {
    (got - want).amax() / want.amax()
}

/// Prism over a simple counter-clockwise polygon in the xy-plane, z in [z0, z1]. Caps are
/// fans from polygon vertex `fan_from`, which must see the whole polygon (star-shaped).
fn extrude(poly: &[(f64, f64)], fan_from: usize, z0: f64, z1: f64) -> TriMesh {
    let n = poly.len();
    let mut vertices = Vec::new();
    for &z in &[z0, z1] {
        vertices.extend(poly.iter().map(|&(x, y)| Point3::new(x, y, z)));
    }
    let (b, t) = (|i: usize| (i % n) as u32, |i: usize| (n + i % n) as u32);
    let mut triangles = Vec::new();
    for k in 1..n - 1 {
        let (i, j) = (fan_from + k, fan_from + k + 1);
        triangles.push([t(fan_from), t(i), t(j)]); // top, +z
        triangles.push([b(fan_from), b(j), b(i)]); // bottom, -z
    }
    for i in 0..n {
        // CCW polygon: the outside is to the right of each edge, so (bi, bj, tj) faces out.
        triangles.push([b(i), b(i + 1), t(i + 1)]);
        triangles.push([b(i), t(i + 1), t(i)]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

fn cuboid(a: f64, b: f64, c: f64) -> TriMesh {
    extrude(&[(0.0, 0.0), (a, 0.0), (a, b), (0.0, b)], 0, 0.0, c)
}

fn regular_polygon(n: usize, r: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / n as f64;
            (r * t.cos(), r * t.sin())
        })
        .collect()
}

/// Every point is inside or on every face plane (to `tol` metres).
fn assert_contains(hull: &ConvexHull, points: &[Point3<f64>], tol: f64) {
    for (t, n) in hull.triangles.iter().zip(hull.face_normals()) {
        let a = hull.vertices[t[0] as usize];
        for p in points {
            let d = n.dot(&(p - a));
            assert!(d <= tol, "point {p:?} is {d:e} m outside hull face {t:?}");
        }
    }
}

/// Closed, genus 0, and convex: every vertex is behind every face (to 1e-10 of the size).
fn assert_valid_hull(hull: &ConvexHull) {
    assert_valid_hull_to(hull, 1e-10);
}

fn assert_valid_hull_to(hull: &ConvexHull, rel_tol: f64) {
    assert!(hull.as_trimesh().is_closed());
    // Euler for a triangulated sphere: V - E + F = 2 with E = 3F/2.
    assert_eq!(2 * hull.vertices.len(), 4 + hull.triangles.len());
    let (lo, hi) = hull.as_trimesh().aabb();
    assert_contains(hull, &hull.vertices, rel_tol * (hi - lo).amax());
}

// ---------------------------------------------------------------- closed form: boxes

#[test]
fn box_mass_properties_closed_form() {
    let (a, b, c, rho) = (0.03, 0.02, 0.01, 7850.0);
    let mesh = cuboid(a, b, c);
    assert!(mesh.is_closed());
    let mp = mass_properties(&mesh, rho).unwrap();
    let m = rho * a * b * c;
    assert!(rel_err(mp.volume_m3, a * b * c) < 1e-14);
    assert!(rel_err(mp.mass_kg, m) < 1e-14);
    assert!((mp.centre_of_gravity - Point3::new(a / 2.0, b / 2.0, c / 2.0)).norm() < 1e-17);
    let want = Matrix3::from_diagonal(&Vector3::new(
        m / 12.0 * (b * b + c * c),
        m / 12.0 * (a * a + c * c),
        m / 12.0 * (a * a + b * b),
    ));
    assert!(mat_rel_err(&mp.inertia_about_cog_kg_m2, &want) < 1e-12);
}

#[test]
fn box_rotated_and_far_from_origin() {
    // 1 km away: summing tetrahedra from the origin would lose ~10 of 16 digits here.
    let (a, b, c, rho) = (0.03, 0.02, 0.01, 2700.0);
    let local = cuboid(a, b, c);
    let rot = UnitQuaternion::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)),
        0.7,
    );
    let iso = Isometry3::from_parts(Translation3::new(1000.0, -700.0, 300.0), rot);
    let mesh = local.transformed(&iso);
    assert!(mesh.is_closed());
    let mp = mass_properties(&mesh, rho).unwrap();
    let m = rho * a * b * c;
    let i0 = Matrix3::from_diagonal(&Vector3::new(
        m / 12.0 * (b * b + c * c),
        m / 12.0 * (a * a + c * c),
        m / 12.0 * (a * a + b * b),
    ));
    let r = rot.to_rotation_matrix().into_inner();
    let want_inertia = r * i0 * r.transpose();
    let want_cog = iso * Point3::new(a / 2.0, b / 2.0, c / 2.0);
    assert!(rel_err(mp.volume_m3, a * b * c) < 1e-9);
    assert!((mp.centre_of_gravity - want_cog).norm() < 1e-12);
    assert!(mat_rel_err(&mp.inertia_about_cog_kg_m2, &want_inertia) < 1e-8);
    assert!(rel_err(mesh.signed_volume(), a * b * c) < 1e-9);
    // The AABB of the moved box: its corners moved by the same isometry.
    let (lo, hi) = mesh.aabb();
    let corners: Vec<Point3<f64>> = local.vertices.iter().map(|v| iso * v).collect();
    let want_lo = corners.iter().fold(corners[0], |m, p| m.inf(p));
    let want_hi = corners.iter().fold(corners[0], |m, p| m.sup(p));
    assert_eq!((lo, hi), (want_lo, want_hi));
}

// ---------------------------------------------------------------- closed form: prisms

/// Exact mass properties of a regular N-gon prism (circumradius r, height h, axis z from 0),
/// derived independently of the code: split the polygon into N triangles (0, p, q) with
/// |p| = |q| = r and angle t = 2 pi / N between them. A triangle's area second moment is
/// (A_t / 12) (p p^T + q q^T + s s^T), s = p + q, whose trace is A_t r^2 (2 + cos t) / 6.
/// Summed, the polar moment is J = A r^2 (2 + cos t) / 6 with A = (N/2) r^2 sin t, and N-fold
/// symmetry (N >= 3) makes the in-plane tensor isotropic: J_xx = J_yy = J / 2. Hence
/// I_zz = m r^2 (2 + cos t) / 6 and I_xx = I_yy = m (r^2 (2 + cos t) / 12 + h^2 / 12).
/// (N -> inf: m r^2 / 2 and m (r^2/4 + h^2/12), the cylinder.)
fn ngon_prism_reference(n: usize, r: f64, h: f64, rho: f64) -> (f64, Matrix3<f64>) {
    let t = 2.0 * PI / n as f64;
    let volume = n as f64 / 2.0 * r * r * t.sin() * h;
    let m = rho * volume;
    let ixx = m * (r * r * (2.0 + t.cos()) / 12.0 + h * h / 12.0);
    let izz = m * r * r * (2.0 + t.cos()) / 6.0;
    (volume, Matrix3::from_diagonal(&Vector3::new(ixx, ixx, izz)))
}

#[test]
fn ngon_prism_matches_exact_polygon_prism() {
    let (r, h, rho) = (0.012, 0.02, 1000.0);
    for n in [3, 5, 7, 12, 64] {
        let mesh = extrude(&regular_polygon(n, r), 0, 0.0, h);
        assert!(mesh.is_closed(), "N = {n}");
        let mp = mass_properties(&mesh, rho).unwrap();
        let (volume, inertia) = ngon_prism_reference(n, r, h, rho);
        assert!(rel_err(mp.volume_m3, volume) < 1e-13, "N = {n}");
        assert!(
            (mp.centre_of_gravity - Point3::new(0.0, 0.0, h / 2.0)).norm() < 1e-16 * (n as f64)
        );
        assert!(
            mat_rel_err(&mp.inertia_about_cog_kg_m2, &inertia) < 1e-12,
            "N = {n}: {} vs {inertia}",
            mp.inertia_about_cog_kg_m2
        );
    }
}

#[test]
fn fine_cylinder_approaches_continuous_cylinder() {
    let (n, r, h, rho) = (4000, 0.01, 0.03, 8960.0);
    let mesh = extrude(&regular_polygon(n, r), 0, -h / 2.0, h / 2.0);
    let mp = mass_properties(&mesh, rho).unwrap();
    let (volume, inertia) = ngon_prism_reference(n, r, h, rho);
    assert!(rel_err(mp.volume_m3, volume) < 1e-12);
    assert!(mat_rel_err(&mp.inertia_about_cog_kg_m2, &inertia) < 1e-11);
    // Continuous cylinder: the polygon's area deficit is 1 - sin(t)/t ~ t^2/6 = 4e-7.
    let v_cyl = PI * r * r * h;
    let m = rho * v_cyl;
    assert!(rel_err(mp.volume_m3, v_cyl) < 5e-7);
    let cyl = Matrix3::from_diagonal(&Vector3::new(
        m * (r * r / 4.0 + h * h / 12.0),
        m * (r * r / 4.0 + h * h / 12.0),
        m * r * r / 2.0,
    ));
    assert!(mat_rel_err(&mp.inertia_about_cog_kg_m2, &cyl) < 2e-6);
    assert!(mp.centre_of_gravity.coords.norm() < 1e-15);
}

#[test]
fn l_shape_mass_properties_and_hull_excess() {
    // L = [0,2]^2 minus [1,2]^2 (three unit squares), extruded 1, all times s.
    let s = 0.01;
    let l: Vec<(f64, f64)> = [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ]
    .iter()
    .map(|&(x, y)| (x * s, y * s))
    .collect();
    let mesh = extrude(&l, 3, 0.0, s); // fan from the reflex corner (1, 1): star-shaped
    assert!(mesh.is_closed());
    let mp = mass_properties(&mesh, 1000.0).unwrap();
    let v = 3.0 * s * s * s;
    assert!(rel_err(mp.volume_m3, v) < 1e-14);
    // Centroid of three unit squares at (0.5,0.5), (1.5,0.5), (0.5,1.5): (5/6, 5/6).
    let want = Point3::new(5.0 / 6.0 * s, 5.0 / 6.0 * s, 0.5 * s);
    assert!((mp.centre_of_gravity - want).norm() < 1e-17);
    // Hull: the pentagon (0,0), (2,0), (2,1), (1,2), (0,2) of area 3.5, so the hull adds the
    // triangle (2,1), (1,2), (1,1) of area 1/2 times the depth: 0.5 s^3.
    let hull = mesh.convex_hull().unwrap();
    assert_valid_hull(&hull);
    assert_eq!(hull.vertices.len(), 10); // the reflex corner, top and bottom, is inside
    assert!(rel_err(hull.volume() - mp.volume_m3, 0.5 * s * s * s) < 1e-12);
    assert_eq!(hull.coplanar_facets(1e-9).len(), 7); // pentagonal prism
}

// ---------------------------------------------------------------- hulls

#[test]
fn hull_of_cube_with_interior_face_and_edge_points_is_the_cube() {
    let a = 0.05;
    let h = a / 2.0;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut pts = Vec::new();
    for _ in 0..500 {
        pts.push(Point3::new(
            rng.random_range(-h..h),
            rng.random_range(-h..h),
            rng.random_range(-h..h),
        ));
    }
    // Points exactly on faces and edges: coplanar with hull faces, must not become vertices.
    for k in 0..150 {
        let mut p = [
            rng.random_range(-h..h),
            rng.random_range(-h..h),
            rng.random_range(-h..h),
        ];
        p[k % 3] = if k % 2 == 0 { h } else { -h };
        if k % 5 == 0 {
            p[(k + 1) % 3] = h;
        }
        pts.push(Point3::from(p));
    }
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            let sign = |bit: usize| if i >> bit & 1 == 1 { h } else { -h };
            Point3::new(sign(0), sign(1), sign(2))
        })
        .collect();
    pts.extend(&corners);
    let hull = convex_hull(&pts).unwrap();
    assert_eq!(hull.vertices.len(), 8);
    assert_eq!(hull.triangles.len(), 12);
    for v in &hull.vertices {
        assert!(corners.contains(v), "{v:?} is not a cube corner");
    }
    assert!(rel_err(hull.volume(), a * a * a) < 1e-14);
    assert_valid_hull(&hull);
    assert_contains(&hull, &pts, 1e-15);
    // Outward: each normal points away from the cube's centre, along an axis.
    for (t, n) in hull.triangles.iter().zip(hull.face_normals()) {
        assert!(n.dot(&hull.vertices[t[0] as usize].coords) > 0.0);
        assert!((n.amax() - 1.0).abs() < 1e-15);
    }
    assert_eq!(hull.coplanar_facets(1e-9).len(), 6);
}

#[test]
fn hull_of_integer_grid_is_its_bounding_cube() {
    // Maximally degenerate: 125 points, 98 of them on the surface, many collinear/coplanar.
    let mut pts = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                pts.push(Point3::new(i as f64, j as f64, k as f64) * 0.001);
            }
        }
    }
    let hull = convex_hull(&pts).unwrap();
    assert_eq!((hull.vertices.len(), hull.triangles.len()), (8, 12));
    assert!(rel_err(hull.volume(), 0.004f64.powi(3)) < 1e-14);
    assert_valid_hull(&hull);
}

#[test]
fn hull_of_sphere_cloud_contains_every_point() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let centre = Vector3::new(0.5, -0.3, 1.2);
    let r = 0.02;
    let mut pts = Vec::new();
    while pts.len() < 3000 {
        let d = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if d.norm() > 1.0 || d.norm() < 0.1 {
            continue;
        }
        let radius = r * rng.random_range(0.9..1.0);
        pts.push(Point3::from(centre + d.normalize() * radius));
    }
    let hull = convex_hull(&pts).unwrap();
    assert_valid_hull(&hull);
    assert_contains(&hull, &pts, 1e-15);
    for v in &hull.vertices {
        assert!(pts.contains(v), "hull vertex {v:?} is not an input point");
    }
    let v_ball = 4.0 / 3.0 * PI * r * r * r;
    assert!(hull.volume() < v_ball && hull.volume() > 0.9f64.powi(3) * v_ball * 0.95);
}

#[test]
fn hull_rejects_degenerate_input() {
    let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
    let err = convex_hull(&[p(0.0, 0.0, 0.0); 3]).unwrap_err();
    assert!(matches!(err, GeometryError::HullTooFewPoints { count: 3 }));
    let same = vec![p(1.0, 2.0, 3.0); 10];
    assert!(
        convex_hull(&same)
            .unwrap_err()
            .to_string()
            .contains("coincident")
    );
    let line: Vec<_> = (0..10).map(|i| p(i as f64, 2.0 * i as f64, 1.0)).collect();
    assert!(
        convex_hull(&line)
            .unwrap_err()
            .to_string()
            .contains("collinear")
    );
    let plane: Vec<_> = (0..30)
        .map(|i| p((i % 7) as f64, (i / 7) as f64, 0.5))
        .collect();
    assert!(
        convex_hull(&plane)
            .unwrap_err()
            .to_string()
            .contains("coplanar")
    );
    let mut nan = line.clone();
    nan.push(p(0.0, f64::NAN, 0.0));
    assert!(matches!(
        convex_hull(&nan).unwrap_err(),
        GeometryError::NonFinitePoint { index: 10 }
    ));
}

// ---------------------------------------------------------------- writers for round trips

fn write_binary_stl(mesh: &TriMesh, header: &[u8]) -> Vec<u8> {
    // stl_io's writer: an implementation independent of ours.
    let tris: Vec<stl_io::Triangle> = mesh
        .triangles
        .iter()
        .map(|t| stl_io::Triangle {
            normal: stl_io::Normal::new([0.0, 0.0, 0.0]),
            vertices: t.map(|i| {
                let v = mesh.vertices[i as usize];
                stl_io::Vertex::new([v.x as f32, v.y as f32, v.z as f32])
            }),
        })
        .collect();
    let mut out = Vec::new();
    stl_io::write_stl(&mut out, tris.iter()).unwrap();
    // Space-padded, as SolidWorks writes it.
    for (i, b) in out[..80].iter_mut().enumerate() {
        *b = header.get(i).copied().unwrap_or(b' ');
    }
    out
}

fn write_ascii_stl(mesh: &TriMesh) -> String {
    let mut s = String::from("solid test\n");
    for t in &mesh.triangles {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for &i in t {
            let v = mesh.vertices[i as usize];
            s += &format!("      vertex {:?} {:?} {:?}\n", v.x, v.y, v.z);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid test\n"
}

fn write_obj(mesh: &TriMesh) -> String {
    let mut s = String::from("# round trip\no part\n");
    for v in &mesh.vertices {
        s += &format!("v {:?} {:?} {:?}\n", v.x, v.y, v.z);
    }
    for t in &mesh.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// Triangles as corner positions: what "identical after welding" means, independent of how
/// the loader numbers its vertices.
fn corner_soup(mesh: &TriMesh) -> Vec<[Point3<f64>; 3]> {
    mesh.triangles
        .iter()
        .map(|t| t.map(|i| mesh.vertices[i as usize]))
        .collect()
}

#[test]
fn round_trip_binary_ascii_stl_and_obj() {
    // A closed mesh with f32-representable coordinates (binary STL stores f32).
    let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.05), Vector3::new(0.3, 0.2, -0.4));
    let mut mesh = extrude(&regular_polygon(9, 0.013), 0, 0.0, 0.004).transformed(&iso);
    for v in &mut mesh.vertices {
        *v = v.map(|c| f64::from(c as f32));
    }
    let want = corner_soup(&mesh);
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("rt_bin.stl", write_binary_stl(&mesh, b"exported by a test")),
        (
            "rt_solid_header.STL",
            write_binary_stl(&mesh, b"solid part exported like SolidWorks"),
        ),
        ("rt_ascii.stl", write_ascii_stl(&mesh).into_bytes()),
        (
            "rt_crlf_ascii.stl",
            write_ascii_stl(&mesh).replace('\n', "\r\n").into_bytes(),
        ),
        ("rt.obj", write_obj(&mesh).into_bytes()),
    ];
    for (name, bytes) in cases {
        let path = temp_path(name);
        std::fs::write(&path, &bytes).unwrap();
        let loaded = load_mesh(&path, 1.0);
        std::fs::remove_file(&path).unwrap();
        let loaded = loaded.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(loaded.vertices.len(), mesh.vertices.len(), "{name}");
        assert_eq!(corner_soup(&loaded), want, "{name}");
        assert!(loaded.is_closed(), "{name}");
        // Scaling is applied on load: the same file read as millimetres.
        let mm = parse_mesh(
            &bytes,
            MeshFormat::from_path(Path::new(name)).unwrap(),
            name,
            1e-3,
        )
        .unwrap();
        assert!(
            rel_err(mm.signed_volume(), mesh.signed_volume() * 1e-9) < 1e-12,
            "{name}"
        );
    }
}

#[test]
fn binary_stl_with_solid_header_and_text_like_body() {
    // SolidWorks-style header "solid ..." and coordinates whose bytes are all < 0x80 (0, 0.5,
    // 2, 3 as f32), so the whole file is valid UTF-8 without a newline: stl_io 0.11 takes it
    // for ASCII and fails; the size (84 + 50 n) says binary.
    let mesh = cuboid(2.0, 3.0, 0.5);
    let bytes = write_binary_stl(&mesh, b"solid box");
    assert!(std::str::from_utf8(&bytes).is_ok() && !bytes.contains(&b'\n'));
    let loaded = parse_mesh(&bytes, MeshFormat::Stl, "box.STL", 1.0).unwrap();
    assert_eq!(corner_soup(&loaded), corner_soup(&mesh));
    assert!(rel_err(mass_properties(&loaded, 1.0).unwrap().volume_m3, 3.0) < 1e-15);
}

#[test]
fn obj_polygons_relative_indices_and_attributes() {
    // A 2 x 2 x 2 cube as quads in three index styles, with normals/texcoords and comments.
    let obj = "mtllib x.mtl\n\
        v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n\
        v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1 # top\n\
        vt 0 0\nvn 0 0 1\ng box\nusemtl steel\ns off\n\
        f 1 4 3 2\nf 5/1 6/1 7/1 8/1\nf 1//1 2//1 6//1 5//1\n\
        f -7 -6 -2 -3\nf 3 4 8 7\nf 4 1 5 8\n";
    let (mesh, report) =
        parse_mesh_with_report(obj.as_bytes(), MeshFormat::Obj, "cube.obj", 0.01).unwrap();
    assert_eq!(mesh.triangles.len(), 12);
    assert_eq!(report.triangles_read, 12);
    assert!(mesh.is_closed());
    let mp = mass_properties(&mesh, 1000.0).unwrap();
    assert!(rel_err(mp.volume_m3, 8e-6) < 1e-14);
    let i = mp.mass_kg / 12.0 * (2.0 * 0.02 * 0.02);
    assert!(mat_rel_err(&mp.inertia_about_cog_kg_m2, &(Matrix3::identity() * i)) < 1e-13);
}

#[test]
fn welding_makes_stl_topology_and_drops_degenerate() {
    let mut mesh = cuboid(1.0, 2.0, 3.0);
    // A needle (repeated corner) and a sliver (collinear corners) on top of the closed box.
    mesh.triangles.push([0, 0, 5]);
    mesh.vertices.push(Point3::new(0.5, 0.0, 0.0));
    mesh.triangles.push([0, 1, 8]);
    let bytes = write_binary_stl(&mesh, b"x");
    let (loaded, report) = parse_mesh_with_report(&bytes, MeshFormat::Stl, "box.stl", 1.0).unwrap();
    assert_eq!(report.triangles_read, 14);
    assert_eq!(report.degenerate_dropped, 2);
    assert_eq!(report.vertices_read, 42);
    assert_eq!((loaded.vertices.len(), loaded.triangles.len()), (8, 12));
    assert!(loaded.is_closed());
    // -0.0 and 0.0 are the same position.
    let mut signed = cuboid(1.0, 1.0, 1.0);
    assert_eq!(signed.vertices[0], Point3::origin());
    signed.vertices.push(Point3::new(-0.0, -0.0, -0.0));
    let t0 = signed
        .triangles
        .iter()
        .position(|t| t.contains(&0))
        .unwrap();
    for i in &mut signed.triangles[t0] {
        if *i == 0 {
            *i = 8;
        }
    }
    assert!(signed.is_closed());
    let loaded = parse_mesh(
        write_ascii_stl(&signed).as_bytes(),
        MeshFormat::Stl,
        "z.stl",
        1.0,
    )
    .unwrap();
    assert_eq!(loaded.vertices.len(), 8);
}

// ---------------------------------------------------------------- the part meshes vs trimesh

fn json_vec3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::from_iterator((0..3).map(|i| v[i].as_f64().unwrap()))
}

#[test]
fn parts_match_trimesh_reference() {
    let text = std::fs::read_to_string(manifest("tests/data/part_mass_reference.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let parts = reference["parts"].as_array().unwrap();
    assert_eq!(parts.len(), 3);
    for part in parts {
        let file = part["file"].as_str().unwrap();
        let scale = part["scale_to_m"].as_f64().unwrap();
        let density = part["density_kg_m3"].as_f64().unwrap();
        let (mesh, report) = {
            let bytes = std::fs::read(manifest(file)).unwrap();
            parse_mesh_with_report(&bytes, MeshFormat::Stl, file, scale).unwrap()
        };
        assert_eq!(report.degenerate_dropped, 0, "{file}");
        assert_eq!(
            mesh.triangles.len() as u64,
            part["triangles"].as_u64().unwrap(),
            "{file}"
        );
        assert_eq!(
            mesh.vertices.len() as u64,
            part["vertices_after_merge"].as_u64().unwrap(),
            "{file}"
        );
        assert!(mesh.is_closed(), "{file}");
        let mp = mass_properties(&mesh, density).unwrap();
        let volume = part["volume_m3"].as_f64().unwrap();
        assert!(
            rel_err(mp.volume_m3, volume) < 1e-9,
            "{file}: volume {} vs {volume}",
            mp.volume_m3
        );
        assert!(
            rel_err(mp.mass_kg, part["mass_kg"].as_f64().unwrap()) < 1e-9,
            "{file}"
        );
        // CoG relative to the part's size: a coordinate near 0 has no relative precision.
        let size = (json_vec3(&part["aabb_max_m"]) - json_vec3(&part["aabb_min_m"])).norm();
        let cog = json_vec3(&part["centre_of_gravity_m"]);
        let dc = (mp.centre_of_gravity.coords - cog).amax();
        assert!(
            dc < 1e-9 * size,
            "{file}: CoG {} vs {cog}, off by {dc:e} m",
            mp.centre_of_gravity
        );
        let inertia =
            Matrix3::from_fn(|r, c| part["inertia_about_cog_kg_m2"][r][c].as_f64().unwrap());
        let di = mat_rel_err(&mp.inertia_about_cog_kg_m2, &inertia);
        assert!(di < 1e-7, "{file}: inertia off by {di:e} relative");

        let hull = mesh.convex_hull().unwrap();
        assert_valid_hull(&hull);
        // points within the hull's own tolerance of a face plane count as on it
        assert_contains(
            &hull,
            &mesh.vertices,
            pickcell::geometry::HULL_TOLERANCE_REL * size,
        );
        let want_hull = &part["hull"];
        let hv = want_hull["volume_m3"].as_f64().unwrap();
        assert!(
            rel_err(hull.volume(), hv) < 1e-9,
            "{file}: hull volume {} vs {hv}",
            hull.volume()
        );
        assert_eq!(
            hull.vertices.len() as u64,
            want_hull["vertices"].as_u64().unwrap(),
            "{file}"
        );
        assert_eq!(
            hull.triangles.len() as u64,
            want_hull["triangles"].as_u64().unwrap(),
            "{file}"
        );
        // Planar facets: trimesh groups coplanar hull triangles with its own heuristic, so
        // the count is compared only where it is well defined, i.e. the same over a wide
        // range of angle tolerances. featuretype (11) and the ring terminal (160, the 64-gon
        // rims give facets 5.6 degrees apart) have a plateau from 1e-7 to 1e-3 rad;
        // idler_riser does not (246 at 1e-9 rad, 217 at 1e-6, 182 at 1e-4, 178 at 1e-2: its
        // arcs are tessellated finely and rounded to f32), so there only the hull volume,
        // vertex and triangle counts above are compared.
        let facets: Vec<usize> = [1e-7, 1e-6, 1e-5, 1e-4, 1e-3]
            .iter()
            .map(|&tol| hull.coplanar_facets(tol).len())
            .collect();
        let well_defined = facets.iter().all(|&n| n == facets[0]);
        assert_eq!(
            well_defined,
            !file.ends_with("idler_riser.STL"),
            "{file}: {facets:?}"
        );
        if well_defined {
            assert_eq!(
                facets[0] as u64,
                want_hull["facets"].as_u64().unwrap(),
                "{file}"
            );
        }
    }
}

#[test]
fn near_duplicate_vertices_weld_but_real_gaps_stay_open() {
    // CAD noise: a coordinate that should be 0 written as 1e-16 in one triangle, -3e-17 in
    // the next. Closed after loading; a gap of one f32 step at 1.0 (1.2e-7) stays a gap.
    let cube = cuboid(1.0, 1.0, 1.0);
    // Nudge the x of triangle 0's first corner, which is 0.
    assert_eq!(cube.vertices[cube.triangles[0][0] as usize].x, 0.0);
    let noisy = |eps: f32| -> Vec<u8> {
        let mut bytes = write_binary_stl(&cube, b"noisy");
        bytes[84 + 12..84 + 16].copy_from_slice(&eps.to_le_bytes());
        bytes
    };
    let closed = parse_mesh(&noisy(1e-16), MeshFormat::Stl, "noisy.stl", 1.0).unwrap();
    assert!(closed.is_closed());
    assert_eq!(closed.vertices.len(), 8);
    let (gap, report) =
        parse_mesh_with_report(&noisy(1.2e-7), MeshFormat::Stl, "gap.stl", 1.0).unwrap();
    assert!(report.weld_tolerance_m < 1.2e-7 && report.weld_tolerance_m > 1e-12);
    assert_eq!(gap.vertices.len(), 9);
    assert!(!gap.is_closed());
    let err = mass_properties(&gap, 1000.0).unwrap_err().to_string();
    assert!(err.starts_with("mesh is not closed"), "{err}");
}

#[test]
fn hull_survives_degenerate_clouds() {
    // Small integer lattices (massively coplanar and collinear), points on a few planes,
    // points on three stacked 12-gons (a tessellated barrel): every hull that comes back
    // must be valid and contain all points.
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut built = 0;
    for case in 0..600 {
        let n = rng.random_range(4..60);
        let pts: Vec<Point3<f64>> = (0..n)
            .map(|_| match case % 3 {
                0 => {
                    Point3::new(
                        f64::from(rng.random_range(0..3u8)),
                        f64::from(rng.random_range(0..3u8)),
                        f64::from(rng.random_range(0..3u8)),
                    ) * 0.001
                }
                1 => {
                    let (u, v): (f64, f64) = (rng.random(), rng.random());
                    match rng.random_range(0..3) {
                        0 => Point3::new(u, v, 0.0),
                        1 => Point3::new(u, 0.0, v),
                        _ => Point3::new(u, v, 1.0 - u),
                    }
                }
                _ => {
                    let k = f64::from(rng.random_range(0..12u8)) * PI / 6.0;
                    let z = f64::from(rng.random_range(0..3u8)) - 1.0;
                    let r = (1.0f64 - z * z * 0.5).sqrt();
                    Point3::new(r * k.cos(), r * k.sin(), z) * 0.01 + Vector3::new(3.0, 2.0, 1.0)
                }
            })
            .collect();
        match convex_hull(&pts) {
            Ok(hull) => {
                built += 1;
                assert_valid_hull(&hull);
                let (lo, hi) = hull.as_trimesh().aabb();
                assert_contains(&hull, &pts, 1e-10 * (hi - lo).amax());
            }
            Err(GeometryError::HullDegenerate { .. }) => {}
            Err(e) => panic!("case {case}: {e}"),
        }
    }
    assert!(built > 400, "{built}");
}

// ---------------------------------------------------------------- bad input

fn stl_err(bytes: &[u8], name: &str) -> GeometryError {
    parse_mesh(bytes, MeshFormat::Stl, name, 1.0).unwrap_err()
}

fn obj_err(text: &str) -> String {
    parse_mesh(text.as_bytes(), MeshFormat::Obj, "part.obj", 1.0)
        .unwrap_err()
        .to_string()
}

#[test]
fn truncated_binary_stl_is_reported_with_counts() {
    let bytes = std::fs::read(manifest("data/parts/ring_terminal_m5_6mm2.stl")).unwrap();
    let cut = &bytes[..84 + 50 * 804 + 17];
    let err = stl_err(cut, "ring.stl");
    assert!(matches!(
        err,
        GeometryError::StlCountMismatch {
            declared: 1010,
            held: 804,
            ..
        }
    ));
    assert!(
        err.to_string()
            .starts_with("ring.stl: binary STL declares 1010 triangles but holds 804"),
        "{err}"
    );
    assert!(err.to_string().ends_with("(file truncated?)"));
    // Truncated through a file on disk: the path is in the message.
    let path = temp_path("truncated.stl");
    std::fs::write(&path, cut).unwrap();
    let err = load_mesh(&path, 0.001).unwrap_err().to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(err.contains(&path.display().to_string()), "{err}");
}

#[test]
fn empty_and_header_only_files() {
    assert_eq!(stl_err(b"", "e.stl").to_string(), "e.stl: empty file");
    assert_eq!(obj_err(""), "part.obj: no triangles");
    let mut header = vec![b' '; 80];
    header.extend(0u32.to_le_bytes());
    assert_eq!(stl_err(&header, "h.stl").to_string(), "h.stl: no triangles");
    header[80] = 12;
    assert!(matches!(
        stl_err(&header, "h.stl"),
        GeometryError::StlCountMismatch {
            declared: 12,
            held: 0,
            ..
        }
    ));
    let short = stl_err(&header[..60], "short.stl").to_string();
    assert!(short.starts_with("short.stl: only 60 bytes"), "{short}");
    assert!(short.ends_with("does not start with 'solid', so it is not ASCII STL either"));
    // ASCII padded with NULs at the end (some tools do) is still ASCII.
    let mut padded = ASCII_TRIANGLE.as_bytes().to_vec();
    padded.extend([0u8; 37]);
    assert!(parse_mesh(&padded, MeshFormat::Stl, "p.stl", 1.0).is_ok());
    assert_eq!(
        stl_err(b"solid empty\nendsolid empty\n", "s.stl").to_string(),
        "s.stl: no triangles"
    );
}

const ASCII_TRIANGLE: &str = "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid t\n";

#[test]
fn ascii_stl_errors_name_the_line() {
    assert!(parse_mesh(ASCII_TRIANGLE.as_bytes(), MeshFormat::Stl, "t.stl", 1.0).is_ok());
    let nan = ASCII_TRIANGLE.replace("vertex 1 0 0", "vertex 1 nan 0");
    let err = stl_err(nan.as_bytes(), "mesh.stl");
    assert!(matches!(
        err,
        GeometryError::NonFiniteVertex {
            line: Some(5),
            vertex: 1,
            ..
        }
    ));
    assert!(
        err.to_string()
            .starts_with("mesh.stl line 5: vertex 1 has a non-finite coordinate"),
        "{err}"
    );
    let inf = ASCII_TRIANGLE.replace("vertex 0 1 0", "vertex 0 1e400 0");
    assert!(
        stl_err(inf.as_bytes(), "mesh.stl")
            .to_string()
            .contains("line 6: vertex 2 has a non-finite")
    );
    let no_endloop = ASCII_TRIANGLE.replace("  endloop\n", "");
    let err = stl_err(no_endloop.as_bytes(), "mesh.stl").to_string();
    assert!(
        err.starts_with("mesh.stl line 7: expected 'endloop', found 'endfacet'"),
        "{err}"
    );
    let four = ASCII_TRIANGLE.replace("  endloop", "   vertex 1 1 0\n  endloop");
    assert!(
        stl_err(four.as_bytes(), "m.stl")
            .to_string()
            .contains("exactly 3 vertices")
    );
    let cut = &ASCII_TRIANGLE[..ASCII_TRIANGLE.find("endfacet").unwrap()];
    let err = stl_err(cut.as_bytes(), "m.stl").to_string();
    assert!(err.contains("found end of file (file truncated?)"), "{err}");
    let junk = ASCII_TRIANGLE.replace("vertex 1 0 0", "vertex 1 0 zero");
    assert!(
        stl_err(junk.as_bytes(), "m.stl")
            .to_string()
            .contains("line 5: cannot read 'zero' as a number")
    );
    // A huge scale overflows a finite coordinate: reported like a NaN in the file.
    let fine = parse_mesh(ASCII_TRIANGLE.as_bytes(), MeshFormat::Stl, "t.stl", 1e308).unwrap();
    assert_eq!(fine.triangles.len(), 1);
    let big = ASCII_TRIANGLE.replace("vertex 1 0 0", "vertex 10 0 0");
    assert!(parse_mesh(big.as_bytes(), MeshFormat::Stl, "t.stl", 1e308).is_err());
}

#[test]
fn binary_stl_with_nan_vertex() {
    let mut mesh = cuboid(1.0, 1.0, 1.0);
    mesh.vertices[3].y = f64::NAN;
    let bytes = write_binary_stl(&mesh, b"x");
    let err = stl_err(&bytes, "mesh.stl");
    let GeometryError::NonFiniteVertex {
        vertex, line: None, ..
    } = err
    else {
        panic!("{err}");
    };
    let first_use = mesh
        .triangles
        .iter()
        .flatten()
        .position(|&i| i == 3)
        .unwrap();
    assert_eq!(vertex, first_use);
    assert!(err.to_string().starts_with(&format!(
        "mesh.stl: vertex {vertex} has a non-finite coordinate"
    )));
}

#[test]
fn obj_bad_indices() {
    let verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    assert_eq!(
        obj_err(&format!("{verts}f 1 2 40\n")),
        "part.obj line 4: face index 40 out of range (3 vertices)"
    );
    assert_eq!(
        obj_err(&format!("{verts}f 1 0 2\n")),
        "part.obj line 4: face index 0 is invalid (OBJ indices start at 1)"
    );
    assert_eq!(
        obj_err(&format!("{verts}f -1 -2 -4\n")),
        "part.obj line 4: face index -4 out of range (3 vertices)"
    );
    assert_eq!(
        obj_err(&format!("{verts}f 1 2\n")),
        "part.obj line 4: face needs at least 3 vertices, found 2"
    );
    assert_eq!(
        obj_err(&format!("{verts}f 1 x 2\n")),
        "part.obj line 4: cannot read face vertex 'x' as an index"
    );
    assert_eq!(
        obj_err("v 0 0\n"),
        "part.obj line 1: vertex needs 3 coordinates, found 2"
    );
    assert!(
        obj_err("v 0 inf 0\n").starts_with("part.obj line 1: vertex 0 has a non-finite coordinate")
    );
}

#[test]
fn only_degenerate_triangles() {
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n";
    let err = parse_mesh(obj.as_bytes(), MeshFormat::Obj, "flat.obj", 1.0).unwrap_err();
    assert!(matches!(
        err,
        GeometryError::NoTriangles { degenerate: 2, .. }
    ));
    assert_eq!(
        err.to_string(),
        "flat.obj: no triangles left after dropping 2 degenerate (zero-area) ones"
    );
    let stl = ASCII_TRIANGLE.replace("vertex 0 1 0", "vertex 0 0 0");
    assert!(
        stl_err(stl.as_bytes(), "d.stl")
            .to_string()
            .contains("no triangles left after dropping 1")
    );
}

#[test]
fn mass_properties_rejects_open_inverted_and_bad_density() {
    let mut open = cuboid(1.0, 1.0, 1.0);
    open.triangles.pop();
    assert!(!open.is_closed());
    let err = mass_properties(&open, 1000.0).unwrap_err();
    assert!(
        matches!(
            err,
            GeometryError::NotClosed {
                boundary_edges: 3,
                bad_edges: 0,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with("mesh is not closed: 3 edges are used by one triangle only")
    );
    // One triangle flipped: all edges used twice, but two of them in the same direction.
    let mut flipped = cuboid(1.0, 1.0, 1.0);
    flipped.triangles[4].swap(0, 1);
    assert!(!flipped.is_closed());
    assert!(matches!(
        mass_properties(&flipped, 1.0),
        Err(GeometryError::NotClosed {
            boundary_edges: 0,
            bad_edges: 3,
            ..
        })
    ));
    // All flipped: closed, but negative volume.
    let mut inverted = cuboid(1.0, 1.0, 1.0);
    for t in &mut inverted.triangles {
        t.swap(1, 2);
    }
    assert!(inverted.is_closed());
    assert!((inverted.signed_volume() + 1.0).abs() < 1e-15);
    let err = mass_properties(&inverted, 1000.0).unwrap_err();
    assert!(err.to_string().contains("inverted normals"), "{err}");
    let cube = cuboid(1.0, 1.0, 1.0);
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            mass_properties(&cube, d),
            Err(GeometryError::InvalidDensity { .. })
        ));
    }
    let mut bad_index = cube.clone();
    bad_index.triangles[0][2] = 99;
    assert!(!bad_index.is_closed());
    assert!(bad_index.signed_volume().is_nan());
    assert!(matches!(
        mass_properties(&bad_index, 1.0),
        Err(GeometryError::InvalidIndex { index: 99, .. })
    ));
    let empty = mass_properties(&TriMesh::default(), 1.0).unwrap_err();
    assert_eq!(empty.to_string(), "mesh: no triangles");
}

#[test]
fn scale_format_and_io_errors() {
    for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = parse_mesh(ASCII_TRIANGLE.as_bytes(), MeshFormat::Stl, "t.stl", s).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("scale_to_m must be finite and > 0"),
            "{err}"
        );
    }
    assert_eq!(
        MeshFormat::from_path(Path::new("a/B.StL")).unwrap(),
        MeshFormat::Stl
    );
    assert_eq!(
        MeshFormat::from_path(Path::new("x.OBJ")).unwrap(),
        MeshFormat::Obj
    );
    let err = MeshFormat::from_path(Path::new("x.ply"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "x.ply: unsupported mesh format '.ply': expected .stl or .obj"
    );
    assert!(
        MeshFormat::from_path(Path::new("stl"))
            .unwrap_err()
            .to_string()
            .contains("no file extension")
    );
    let err = load_mesh(Path::new("/nonexistent/part.stl"), 1.0)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("/nonexistent/part.stl: cannot read"),
        "{err}"
    );
}

// ---------------------------------------------------------------- fuzz: never panic

/// Random bytes of a few shapes that reach deep into each parser.
fn hostile_bytes(rng: &mut ChaCha8Rng, case: usize) -> Vec<u8> {
    let len = rng.random_range(0..2000usize);
    let words: [&[u8]; 16] = [
        b"solid",
        b"facet",
        b"normal",
        b"outer",
        b"loop",
        b"vertex",
        b"endloop",
        b"endfacet",
        b"endsolid",
        b"1.5",
        b"-0",
        b"nan",
        b"1e39",
        b"v",
        b"f",
        b"3/1/2",
    ];
    match case % 6 {
        0 => (0..len).map(|_| rng.random()).collect(),
        1 => {
            let mut out = b"solid x\n".to_vec();
            while out.len() < len {
                if rng.random_bool(0.8) {
                    out.extend_from_slice(words[rng.random_range(0..words.len())]);
                } else {
                    out.push(rng.random());
                }
                out.push(if rng.random_bool(0.3) { b'\n' } else { b' ' });
            }
            out
        }
        2 => {
            // Valid binary header; the count matches the length half of the time.
            let body = len / 50 * 50;
            let count = if rng.random_bool(0.5) {
                (body / 50) as u32
            } else {
                rng.random()
            };
            let mut out = vec![0u8; 80];
            out.extend(count.to_le_bytes());
            out.extend((0..body).map(|_| rng.random::<u8>()));
            out
        }
        4 | 5 => {
            // A valid ASCII STL or OBJ cube, cut short and with a few bytes changed: most of
            // it parses, so the errors come from deep inside.
            let cube = cuboid(0.01, 0.02, 0.03);
            let mut text = if case % 6 == 4 {
                write_ascii_stl(&cube).into_bytes()
            } else {
                write_obj(&cube).into_bytes()
            };
            text.truncate(len.max(text.len() / 2));
            for _ in 0..rng.random_range(0..4) {
                if !text.is_empty() {
                    let i = rng.random_range(0..text.len());
                    text[i] = *b"0123456789.-e /\nfv#"
                        .get(rng.random_range(0..20))
                        .unwrap_or(&b' ');
                }
            }
            text
        }
        _ => {
            // Binary with small coordinates (finite, mostly non-degenerate) and garbage tail.
            let n = len / 50;
            let mut out = b"solid but binary".to_vec();
            out.resize(80, 0);
            out.extend((n as u32).to_le_bytes());
            for _ in 0..n {
                out.extend([0u8; 12]);
                for _ in 0..9 {
                    out.extend(f32::from(rng.random_range(0u8..4)).to_le_bytes());
                }
                out.extend([0u8; 2]);
            }
            if rng.random_bool(0.3) {
                out.extend((0..rng.random_range(0..120)).map(|_| rng.random::<u8>()));
            }
            out
        }
    }
}

#[test]
fn random_byte_strings_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (mut ok, mut err) = (0, 0);
    for case in 0..2000 {
        let bytes = hostile_bytes(&mut rng, case);
        for format in [MeshFormat::Stl, MeshFormat::Obj] {
            match parse_mesh(&bytes, format, "fuzz", 0.001) {
                Ok(mesh) => {
                    ok += 1;
                    // Whatever loaded must also survive the rest of the module.
                    let _ = mesh.is_closed();
                    let _ = mesh.signed_volume();
                    let _ = mesh.aabb();
                    let _ = mass_properties(&mesh, 1000.0);
                    if let Ok(hull) = mesh.convex_hull() {
                        // Random f32 coordinates span up to 70 orders of magnitude; the hull
                        // then promises only its documented 1e-8 of the size.
                        assert_valid_hull_to(&hull, 100.0 * HULL_TOLERANCE_REL);
                        let _ = hull.coplanar_facets(1e-6);
                    }
                }
                Err(e) => {
                    err += 1;
                    assert!(e.to_string().starts_with("fuzz"), "{e}");
                }
            }
        }
    }
    assert!(
        ok > 100 && err > 1000,
        "ok {ok}, err {err}: the generator lost its reach"
    );
}

#[test]
fn mesh_parts_keep_their_rotation() {
    // transformed() with a pure rotation keeps volume and turns the inertia as R I R^T.
    let mesh = load_mesh(&manifest("data/parts/idler_riser.STL"), 0.0254).unwrap();
    let rot = Rotation3::from_euler_angles(0.3, -1.1, 2.0);
    let moved = mesh.transformed(&Isometry3::from_parts(Translation3::identity(), rot.into()));
    let (a, b) = (
        mass_properties(&mesh, 1.0).unwrap(),
        mass_properties(&moved, 1.0).unwrap(),
    );
    assert!(rel_err(b.volume_m3, a.volume_m3) < 1e-12);
    let r = rot.into_inner();
    let want = r * a.inertia_about_cog_kg_m2 * r.transpose();
    assert!(mat_rel_err(&b.inertia_about_cog_kg_m2, &want) < 1e-10);
    assert!((b.centre_of_gravity - rot * a.centre_of_gravity).norm() < 1e-15);
}
